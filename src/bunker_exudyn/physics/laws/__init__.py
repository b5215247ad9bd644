"""Point-wise track-terrain contact laws of the BUNKER PRO model.

Restates the laws of Febbraro, Dutto, Bascetta, Ferretti, "Object-oriented modelling of a
tracked vehicle for agricultural applications", Comput. Electron. Agric. 230 (2025) 109921,
Section 2.4 ("Track-terrain interaction"), in the form used by the authors' Modelica code
(model ``contact_terrain_grouser``; docs/authors_model.md §6 and §11).

The laws, by what they describe: :mod:`.pressure` (Bekker pressure-sinkage in series with the
rubber), :mod:`.shear` (friction cap, Janosi-Hanamoto, slip direction), :mod:`.soil_thrust`
(bulldozing, grouser traction, the 1 mm rule); the soil with memory (Wong's repetitive-loading
response, unloading and reloading along a line of slope k_u = k_0 + A_u z_u) is in :mod:`.memory`. This package gathers them. Two flavours of every law:

* scalar functions (``bekker_pressure``, ``series_sinkage_split``, ...) take and return floats
  and use :mod:`math` only. They are compiled by numba (:func:`bunker_exudyn.jit.compiled`) and
  called, compiled, by the contact kernels inside the implicit solve; Python code calls them
  like plain functions, and ``.py_func`` is the uncompiled definition.
* ``*_array`` are the same laws over numpy arrays (broadcast against each other), made from the
  scalar definitions by :func:`bunker_exudyn.jit.vectorised`; meant for soil test rigs,
  post-processing and plots. Each law is written once.

Conventions and units (SI throughout)
-------------------------------------
* Sinkages are positive into the ground [m]. Pressures are positive in compression [Pa].
* ``k_soil = k_c / b + k_phi`` is the Bekker modulus of a plate of width ``b`` [N/m^(n+2)],
  i.e. [Pa/m^n]. The authors' code uses ``b = 0.15 m`` (the full belt width) for every point.
* ``k_c`` [N/m^(n+1)], ``k_phi`` [N/m^(n+2)]. Tables that print kN values (Wong Table 2.3, the
  paper's Table 1) must be multiplied by 1e3 first; :mod:`.soils` does that at load time.
* ``cos_theta`` is the cosine of the angle between world up and the element normal. Like the
  authors' code, the series laws clamp it to ``COS_THETA_MIN = 1e-6``.
"""
from __future__ import annotations

import numpy as np

from bunker_exudyn.jit import vectorised
from bunker_exudyn.physics.laws.memory import (
    memory_soil_pressure, memory_stored_energy_per_area, permanent_sinkage, series_pressure_with_memory,
    series_split_with_memory, unloading_stiffness)
from bunker_exudyn.physics.laws.pressure import (
    COS_THETA_MIN, bekker_modulus, bekker_pressure, series_damping, series_pressure, series_pressure_parts,
    series_sinkage_split, series_stiffness, series_stored_energy_per_area)
from bunker_exudyn.physics.laws.shear import (
    SLIP_SPEED_MIN_M_PER_S, displacement_direction, hardening_shear_mobilisation, janosi_shear_stress, plastic_return,
    shear_strength_cap, slip_direction, speed_ramp)
from bunker_exudyn.physics.laws.soil_thrust import (
    RIGID_SINKAGE_THRESHOLD_M, SWITCH_GAIN_S_PER_M, bulldozing_force_per_length, face_onset_weight, face_sinkage,
    grouser_traction_force, is_soil_deformed, passive_earth_factor, side_shear_force, tanh_switch)

__all__ = [
    "COS_THETA_MIN", "RIGID_SINKAGE_THRESHOLD_M", "SLIP_SPEED_MIN_M_PER_S", "SWITCH_GAIN_S_PER_M",
    "bekker_modulus", "bekker_pressure", "bulldozing_force_per_length", "displacement_direction",
    "face_onset_weight", "face_sinkage", "hardening_shear_mobilisation", "plastic_return", "side_shear_force",
    "grouser_traction_force", "is_soil_deformed", "janosi_shear_stress", "memory_soil_pressure",
    "memory_stored_energy_per_area", "passive_earth_factor", "permanent_sinkage", "series_pressure_with_memory",
    "series_split_with_memory", "unloading_stiffness", "memory_soil_pressure_array", "series_damping", "series_pressure", "series_pressure_parts", "series_sinkage_split", "series_stiffness",
    "series_stored_energy_per_area", "shear_strength_cap", "slip_direction", "speed_ramp", "tanh_switch",
    "bekker_pressure_array", "bulldozing_force_per_length_array", "grouser_traction_force_array",
    "is_soil_deformed_array", "janosi_shear_stress_array", "passive_earth_factor_array",
    "series_damping_array", "series_pressure_array", "series_sinkage_split_array", "series_stiffness_array",
    "shear_strength_cap_array", "slip_direction_array"]

# Array forms (numpy broadcasting) of the laws, for rigs, post-processing and plots
bekker_pressure_array = vectorised(bekker_pressure)
series_sinkage_split_array = vectorised(series_sinkage_split, outputs=3)
series_stiffness_array = vectorised(series_stiffness)
series_damping_array = vectorised(series_damping)
series_pressure_array = vectorised(series_pressure, outputs=3)
memory_soil_pressure_array = vectorised(memory_soil_pressure)
shear_strength_cap_array = vectorised(shear_strength_cap)
janosi_shear_stress_array = vectorised(janosi_shear_stress)
slip_direction_array = vectorised(slip_direction, outputs=2)
passive_earth_factor_array = vectorised(passive_earth_factor)
bulldozing_force_per_length_array = vectorised(bulldozing_force_per_length)
grouser_traction_force_array = vectorised(grouser_traction_force)
is_soil_deformed_array = vectorised(is_soil_deformed, dtype=np.bool_)
