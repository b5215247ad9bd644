"""The parameters of a run as one object: the vehicle and the terrain with its soil, changed
together by dotted paths, as PyBaMM's ``ParameterValues(...).update({...})``.

``ParameterSet.load(profile="physical", terrain="sandy_loam_paper").updated({"belt.bushing_loss_factor":
0.2, "wheels.sprocket.radius_m": 0.082, "soil.k_phi_N_per_m_n2": 1.0e6})``: a vehicle path names a
field of :class:`~bunker_exudyn.params.vehicle.VehicleParameters` (``path[i]`` one component of a
list parameter), a ``soil.<field>`` path a field of the terrain's soil (every soil of a gridded
terrain; :func:`~bunker_exudyn.params.soils.with_soil_values`). The same paths serve ``--set``,
a sweep's ``[[vary]]`` and Python; each value is checked against its field's declared range (a
one-line error naming the path).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from bunker_exudyn.params.profiles import DEFAULT_PROFILE
from bunker_exudyn.params.soils import soil_overrides, with_soil_values
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.params.vehicle import ParameterError, VehicleParameters, load_vehicle, parse_overrides

#: A path to one component of a list parameter, ``dotted.path[i]``.
_INDEXED = re.compile(r"^(?P<path>[A-Za-z0-9_.]+)\[(?P<index>\d+)\]$")
#: The terrain of a parameter set (and of a study) that names none: the indoor floor of the
#: paper's Sec. 3.1.
DEFAULT_TERRAIN = "linoleum"


def vehicle_with_values(vehicle: VehicleParameters, values: Mapping[str, Any]) -> VehicleParameters:
    """``vehicle`` with the dotted-path ``values`` (``path[i]`` replaces one component of a list
    parameter): the plain paths in one :meth:`~VehicleParameters.replace_values`, then each
    component. Raises ParameterError (one line) for an unknown path or a value outside its range."""
    plain = {path: value for path, value in values.items() if _INDEXED.match(path) is None}
    vehicle = vehicle.replace_values(plain)
    for path, value in values.items():
        match = _INDEXED.match(path)
        if match is None:
            continue
        current: Any = vehicle
        for part in match["path"].split("."):
            current = getattr(current, part, None)
        index = int(match["index"])
        if not isinstance(current, tuple) or index >= len(current):
            raise ParameterError(f"override '{path}': not a component of a list parameter")
        components = list(current)
        components[index] = value
        vehicle = vehicle.replace_values({match["path"]: components})
    return vehicle


def split_values(values: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Dotted-path ``values`` as (vehicle paths -> value, soil field -> value): the ``soil.<field>``
    paths are the soil's (SoilError, one line, for a field the soil does not have), every other
    path the vehicle's."""
    return ({path: value for path, value in values.items() if not path.startswith("soil.")},
            soil_overrides(values))


@dataclass(frozen=True)
class ParameterSet:
    """The vehicle parameters and the terrain (with its soil) of a run.

    Attributes
    ----------
    vehicle : VehicleParameters
        With its model profile and every vehicle override applied.
    terrain : terrain object
        :func:`~bunker_exudyn.params.terrain_files.load_terrain`'s, with the soil overrides applied.
    """

    vehicle: VehicleParameters
    terrain: Any

    @classmethod
    def load(cls, vehicle: str | None = None, profile: str = DEFAULT_PROFILE, terrain: str | None = None,
             overrides: Sequence[str] = ()) -> "ParameterSet":
        """The vehicle file ``vehicle`` (default: the built-in BUNKER PRO) with the model
        ``profile``, on the built-in terrain or soil name or terrain TOML ``terrain`` (default
        the indoor floor), then the ``--set`` items ``overrides`` (``"dotted.path=value"``,
        :func:`~bunker_exudyn.params.vehicle.parse_overrides`) applied by :meth:`updated`."""
        loaded = cls(load_vehicle(vehicle).with_profile(profile), load_terrain(terrain or DEFAULT_TERRAIN))
        return loaded.updated(parse_overrides(list(overrides)))

    def updated(self, values: Mapping[str, Any]) -> "ParameterSet":
        """A copy with the dotted-path ``values``: vehicle paths (:func:`vehicle_with_values`) and
        ``soil.<field>`` paths (the terrain's soil); the vehicle's provenance records them."""
        vehicle, soil = split_values(values)
        return ParameterSet(vehicle_with_values(self.vehicle, vehicle), with_soil_values(self.terrain, soil))
