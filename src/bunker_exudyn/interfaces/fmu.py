"""FMI 2.0 co-simulation FMU of the reduced or the full model (``bunker-exudyn export-fmu``).

Built with ``pythonfmu`` (``pip install 'bunker-exudyn[fmu]'``): the FMU holds a small Python
script whose slave class subclasses :class:`BunkerFmuSlave`, and pythonfmu's binary, which runs
it through the Python C API of the process that loads it. So at run time the FMU needs **Python
with this package installed**: a Python master (fmpy) runs it as it is; a C/C++/ROS master,
Simulink or OpenModelica must load a shared libpython of such a Python first (docs/controllers.md;
not tested here). Platforms: what pythonfmu ships binaries for (Linux x86_64, Windows x86_64).
A pythonfmu FMU cannot be instantiated again in a process after its first instance was freed
(pythonfmu issue #228): one simulation per process, or keep the instance.

Interface (names carry their SI units; the descriptions in ``modelDescription.xml`` too):

* parameters: ``terrain`` (string: reduced = an identified parameter set or its TOML path; full =
  a terrain or soil name or TOML), ``start_x_m``, ``start_y_m``, ``start_yaw_rad``,
  ``sprocket_command`` (false: the inputs ``v_cmd``/``omega_cmd`` are used; true:
  ``sprocket_*_cmd``); full model also ``elements`` and ``settle_s``;
* inputs: ``v_cmd_m_per_s``, ``omega_cmd_rad_per_s``, ``sprocket_right_cmd_rad_per_s``,
  ``sprocket_left_cmd_rad_per_s``, held over each communication step (zero-order hold, as the
  stepping API);
* outputs: :data:`OUTPUTS` (pose, velocities, IMU, sprocket speeds and torques, track slip).

Not supported: rollback (``canGetAndSetFMUstate`` is false, so no step rejection by the master),
model exchange, changing a parameter after initialisation. The full model settles when the FMU
leaves initialisation (seconds to a minute; a settle cache in the system's temporary folder makes
later instantiations of the same terrain and pose fast).
"""
from __future__ import annotations

import math
import sys
import tempfile
import textwrap
from pathlib import Path
from typing import Callable

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from bunker_exudyn.interfaces import MODELS
from bunker_exudyn.model.reduced import load_reduced_parameters
from bunker_exudyn.params.profiles import DEFAULT_PROFILE, MODEL_PROFILES, check_profile_name
from bunker_exudyn.params.terrain_files import load_terrain
from bunker_exudyn.io.safe_files import write_bytes_atomic
from bunker_exudyn.schema import InputError
from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation
from bunker_exudyn.simulation.settling import SettleCache
from bunker_exudyn.simulation.solver import SimulationDiverged
from bunker_exudyn.simulation.stepping import Observation, Simulation
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK



def _component(field: str, index: int) -> Callable[[Observation], float]:
    return lambda obs: float(getattr(obs, field)[index])


def _slip(index: int) -> Callable[[Observation], float]:
    # undefined (NaN) while the sprocket stands: 0 for masters that cannot take NaN
    return lambda obs: float(obs.track_slip[index]) if math.isfinite(obs.track_slip[index]) else 0.0


def _xyz(prefix: str, field: str, unit: str, what: str) -> list[tuple[str, str, Callable[[Observation], float]]]:
    return [(f"{prefix}_{axis}_{unit}", f"{what}, {axis} [{unit.replace('_per_', '/')}]", _component(field, i))
            for i, axis in enumerate("xyz")]


#: FMU outputs: (name, description, value from the Observation).
OUTPUTS: list[tuple[str, str, Callable[[Observation], float]]] = [
    *_xyz("position", "position_m", "m", "chassis reference point, world (REP 103)"),
    ("roll_rad", "roll [rad]", _component("rpy_rad", 0)),
    ("pitch_rad", "pitch [rad] (nose up is negative, REP 103)", _component("rpy_rad", 1)),
    ("yaw_rad", "heading [rad]", _component("rpy_rad", 2)),
    *_xyz("velocity", "velocity_m_per_s", "m_per_s", "velocity, world"),
    *_xyz("velocity_vehicle", "velocity_vehicle_m_per_s", "m_per_s", "velocity, vehicle frame"),
    *_xyz("angular_velocity", "angular_velocity_rad_per_s", "rad_per_s", "angular velocity, world"),
    *_xyz("imu_specific_force", "imu_specific_force_m_per_s2", "m_per_s2", "IMU specific force (+g up at rest)"),
    *_xyz("imu_angular_rate", "imu_angular_rate_rad_per_s", "rad_per_s", "IMU angular rate"),
    ("sprocket_speed_right_rad_per_s", "right sprocket speed relative to the chassis [rad/s]",
     _component("sprocket_speed_rad_per_s", 0)),
    ("sprocket_speed_left_rad_per_s", "left sprocket speed relative to the chassis [rad/s]",
     _component("sprocket_speed_rad_per_s", 1)),
    ("sprocket_torque_right_N_m", "right chain torque [N m]", _component("sprocket_torque_N_m", 0)),
    ("sprocket_torque_left_N_m", "left chain torque [N m]", _component("sprocket_torque_N_m", 1)),
    ("track_slip_right", "right track longitudinal slip [-] (0 while the sprocket stands)", _slip(0)),
    ("track_slip_left", "left track longitudinal slip [-] (0 while the sprocket stands)", _slip(1)),
]
INPUTS = (("v_cmd_m_per_s", "commanded forward speed V [m/s]"),
          ("omega_cmd_rad_per_s", "commanded yaw rate omega [rad/s]"),
          ("sprocket_right_cmd_rad_per_s", "right sprocket speed command [rad/s] (with sprocket_command)"),
          ("sprocket_left_cmd_rad_per_s", "left sprocket speed command [rad/s] (with sprocket_command)"))


class BunkerFmuSlave(Fmi2Slave):
    """The stepping API as an FMI 2.0 co-simulation slave (module docstring: the interface).

    The exported script subclasses it and sets ``model_kind`` and ``default_terrain``.
    """

    author = "bunker-exudyn"
    description = "AgileX BUNKER PRO tracked robot (bunker-exudyn)"
    model_kind = "reduced"
    default_terrain = "linoleum"
    default_profile = DEFAULT_PROFILE

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.terrain = self.default_terrain
        self.profile = self.default_profile
        self.start_x_m = self.start_y_m = self.start_yaw_rad = 0.0
        self.sprocket_command = False
        self.elements, self.settle_s = DEFAULT_ELEMENTS_PER_TRACK, 0.0
        self.sim: Simulation | ReducedSimulation | None = None
        self._values = {name: 0.0 for name, _, _ in OUTPUTS}
        self._inputs = {name: 0.0 for name, _ in INPUTS}
        fixed = {"causality": Fmi2Causality.parameter, "variability": Fmi2Variability.fixed}
        self.register_variable(String("terrain", description="terrain (reduced: identified parameter set)", **fixed))
        for name, what in (("start_x_m", "start x [m]"), ("start_y_m", "start y [m]"),
                           ("start_yaw_rad", "start heading [rad]")):
            self.register_variable(Real(name, description=what, **fixed))
        self.register_variable(Boolean("sprocket_command", description="inputs are sprocket speeds, not (V, omega)",
                                       **fixed))
        if self.model_kind == "full":
            self.register_variable(Integer("elements", description="elements per track [-]", **fixed))
            self.register_variable(String("profile", description=f"model profile ({', '.join(MODEL_PROFILES)})",
                                          **fixed))
            self.register_variable(Real("settle_s", description="settling time before t = 0 [s] (0: default)", **fixed))
        for name, what in INPUTS:
            self.register_variable(Real(name, description=what, causality=Fmi2Causality.input,
                                        getter=self._getter(self._inputs, name), setter=self._setter(name)))
        for name, what, _ in OUTPUTS:
            self.register_variable(Real(name, description=what, causality=Fmi2Causality.output,
                                        getter=self._getter(self._values, name)))

    @staticmethod
    def _getter(table: dict, name: str) -> Callable[[], float]:
        return lambda: table[name]

    def _setter(self, name: str) -> Callable[[float], None]:
        def setter(value: float) -> None:
            self._inputs[name] = float(value)
        return setter

    def _make_sim(self) -> Simulation | ReducedSimulation:
        pose = (float(self.start_x_m), float(self.start_y_m), float(self.start_yaw_rad))
        if self.model_kind == "reduced":
            return ReducedSimulation(load_reduced_parameters(self.terrain), pose)
        cache = SettleCache(Path(tempfile.gettempdir()) / "bunker_exudyn_fmu_settle_cache")
        return Simulation.create(terrain=self.terrain, elements=int(self.elements), profile=str(self.profile),
                                 x_m=pose[0], y_m=pose[1],
                                 yaw_deg=math.degrees(pose[2]), settle_s=float(self.settle_s) or None,
                                 settle_cache=cache)

    def _publish(self) -> None:
        obs = self.sim.observe()
        for name, _, value in OUTPUTS:
            self._values[name] = value(obs)

    def exit_initialization_mode(self) -> None:
        self.sim = self._make_sim()
        self._publish()

    def do_step(self, current_time: float, step_size: float) -> bool:
        i = self._inputs
        try:
            if self.sprocket_command:
                self.sim.step(step_size, sprocket_rad_per_s=(i["sprocket_right_cmd_rad_per_s"],
                                                             i["sprocket_left_cmd_rad_per_s"]))
            else:
                self.sim.step(step_size, v_m_per_s=i["v_cmd_m_per_s"], omega_rad_per_s=i["omega_cmd_rad_per_s"])
        except (SimulationDiverged, ValueError) as exc:
            self.log(f"bunker-exudyn: {exc}", Fmi2Status.error)
            return False
        self._publish()
        return True

    def terminate(self) -> None:
        if isinstance(self.sim, Simulation):
            self.sim.close()


def slave_script(model: str, terrain: str, profile: str = DEFAULT_PROFILE) -> str:
    """The Python script packed into the FMU: a subclass of :class:`BunkerFmuSlave` fixing the model
    kind, the default terrain and (full model) the default model profile."""
    class_name = "BunkerExudynReduced" if model == "reduced" else "BunkerExudynFull"
    return textwrap.dedent(f'''\
        """FMU slave of bunker-exudyn ({model} model); needs Python with bunker-exudyn installed."""
        from bunker_exudyn.interfaces.fmu import BunkerFmuSlave


        class {class_name}(BunkerFmuSlave):
            model_kind = {model!r}
            default_terrain = {terrain!r}
            default_profile = {profile!r}
        ''')


class FmuExportError(InputError):
    """The model or the FMU file asked for cannot be exported (one line)."""


def export_fmu(model: str, out: str | Path, terrain: str | None = None, profile: str = DEFAULT_PROFILE) -> Path:
    """Write the FMU of ``model`` (``reduced`` or ``full``) to ``out`` (a ``.fmu`` path) with
    ``terrain`` as the default of its ``terrain`` parameter and ``profile`` (full model only) as
    the default of its ``profile`` parameter (both checked now). Returns the path.
    Raises :class:`FmuExportError` for the model or the file, the terrain reader's InputError for
    the terrain."""
    from pythonfmu.builder import FmuBuilder

    if model not in MODELS:
        raise FmuExportError(f"model must be one of {', '.join(MODELS)} (got {model!r})")
    out = Path(out)
    if out.suffix.lower() != ".fmu":
        raise FmuExportError(f"{out}: the FMU file name must end in .fmu")
    if out.is_dir():
        raise FmuExportError(f"{out}: is a directory; give the .fmu file to write")
    terrain = terrain or "linoleum"
    check_profile_name(profile)
    if model == "reduced" and profile != DEFAULT_PROFILE:
        raise FmuExportError(f"--profile {profile} applies to the full model only (the reduced model is identified "
                             f"from {DEFAULT_PROFILE}-profile runs)")
    if model == "reduced":  # a bad name or file fails now, with the reader's one-line error
        load_reduced_parameters(terrain)
    else:
        load_terrain(terrain)
    stem = f"bunker_exudyn_{model}_fmu"
    with tempfile.TemporaryDirectory(prefix="bunker_fmu_") as folder:
        script = Path(folder) / f"{stem}.py"
        script.write_text(slave_script(model, terrain, profile))
        sys.modules.pop(stem, None)  # the builder imports the script by name: not a stale one
        try:  # built in the private folder, then put in place by the safe writer (never through a link)
            built = Path(FmuBuilder.build_FMU(script, dest=Path(folder) / out.name))
        finally:
            sys.modules.pop(stem, None)
            if folder in sys.path:
                sys.path.remove(folder)
        out.parent.mkdir(parents=True, exist_ok=True)
        return write_bytes_atomic(out, built.read_bytes())
