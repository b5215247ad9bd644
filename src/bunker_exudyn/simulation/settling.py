"""Settled states: the state at the end of a study's settling phase, kept and restored.

Settling (the vehicle dropped onto the terrain with its belts pretensioned, zero input) costs
about 4 CPU s per 0.5 s on linoleum and 3 s per 0.5 s on the sandy loam (bench, N = 80). It is the same
for every study with the same vehicle parameters, element count, terrain, initial pose, belt
pretension, settling time, solver settings and code, however the study then drives. A
:class:`SettleCache` keeps the state reached in a directory, keyed by a hash of all of these
(:func:`settle_key`), and :meth:`Study.run <bunker_exudyn.simulation.study.Study.run>`
restores it instead of settling again.

The state is taken at :func:`capture_time_s`, 10 ms before the end of settling: the last 10 ms
may hold the ramp-in of an input that starts moving at once (``Study.shifted_inputs``), so
before it every study's input is zero and the state does not depend on the input. Every study
run stops its solve there and starts a new one from that state (``Runner.restart``: a freshly
initialised solver, as after a restore), kept or not, so that a restored run takes the steps
of one that settled: measured bitwise equal (N = 40, a step steer after 0.3 s of settling).
Exudyn's generalized-alpha algorithmic accelerations cannot be set from Python, so without the
common restart the two runs would differ by their time-step error (2e-5 m and 2e-3 rad/s in a
step steer's first 0.1 s, measured). :meth:`SettlePlan.run` runs the phases.
"""
from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
import warnings
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import exudyn as exu
import numpy as np

from bunker_exudyn.io.disk_cache import read_regular_file
from bunker_exudyn.io.safe_files import write_bytes_atomic
from bunker_exudyn.model.belt_interactions import STICK_COLUMNS

#: Bumped when the saved fields or their meaning change (part of the key).
STATE_FORMAT_VERSION = 1
#: Time before the end of settling at which the state is taken. [s]
CAPTURE_LEAD_S = 0.01
#: Largest settled-state file read [bytes] (80 elements: about 0.2 MB; 1000: about 3 MB).
MAX_STATE_BYTES = 256 * 1024 * 1024

_CONFIG = exu.ConfigurationType


def capture_time_s(settle_s: float) -> float:
    """Time at which a study's settled state is taken: 10 ms before the end of settling (the
    start of ``Study.shifted_inputs``' ramp, never earlier than half the settling). [s]"""
    return max(settle_s - CAPTURE_LEAD_S, 0.5 * settle_s)


@dataclass
class SettledState:
    """Everything that evolves in a vehicle simulation, at one instant.

    Attributes
    ----------
    time_s : float
        Solver time of the state. [s]
    ode2, ode2_t, ode2_tt : ndarray
        Exudyn's ODE2 coordinates (offsets from the reference), velocities, accelerations. [SI]
    ae : ndarray
        Algebraic coordinates (Lagrange multipliers). [SI]
    data : ndarray
        Data coordinates (object-internal states). [-]
    anchor_m, in_contact : dict of ndarray, by side
        Shear anchors (n_points, 3) [m] and contact flags of all terrain points of each track.
    bushing_anchors : ndarray (n_bushings, 6)
        Anchors of the belt bushings' hysteresis branches (the hysteretic belt law; zeros
        otherwise). [m, rad]
    plastic_slip_m : dict of ndarray, by side
        Plastic shear slip of every terrain point (the elastic-plastic shear; zeros otherwise;
        empty in a state written before it existed: zeros). [m]
    sprocket_stick : ndarray (n_nodes, 7)
        The sprocket stick drive's stuck points (``CompiledForces.sprocket_stick``; zeros without
        that drive, (0, 7) on the connectors path). [-, m]
    """

    time_s: float
    ode2: np.ndarray
    ode2_t: np.ndarray
    ode2_tt: np.ndarray
    ae: np.ndarray
    data: np.ndarray
    anchor_m: dict
    in_contact: dict
    bushing_anchors: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    plastic_slip_m: dict = field(default_factory=dict)
    sprocket_stick: np.ndarray = field(default_factory=lambda: np.zeros((0, STICK_COLUMNS)))

    @classmethod
    def capture(cls, mbs, model, time_s: float) -> "SettledState":
        """The current state of an assembled vehicle simulation (``mbs``, ``model``) between
        two solves, at time ``time_s``. [s]"""
        sd = mbs.systemData
        return cls(float(time_s), np.array(sd.GetODE2Coordinates()), np.array(sd.GetODE2Coordinates_t()),
                   np.array(sd.GetODE2Coordinates_tt()), np.array(sd.GetAECoordinates()),
                   np.array(sd.GetDataCoordinates()),
                   {s: tm.points.state.anchor_m.copy() for s, tm in model.tracks.items()},
                   {s: tm.points.state.in_contact.copy() for s, tm in model.tracks.items()},
                   _bushing_anchors(model).copy(),
                   {s: tm.points.state.plastic_slip_m.copy() for s, tm in model.tracks.items()},
                   _sprocket_stick(model).copy())

    def problem(self, mbs, model, capture_s: float) -> str | None:
        """Why this state cannot be restored into ``mbs`` / ``model`` at ``capture_s`` [s], or None:
        the coordinate counts, the tracks and their point tables' shapes, finite values, and the
        capture time must all be those of the run (a file written by another run, damaged, or
        edited)."""
        if not self.fits(mbs):
            return "its coordinate counts are not those of the system"
        if sorted(self.anchor_m) != sorted(model.tracks) or sorted(self.in_contact) != sorted(model.tracks):
            return f"its tracks {sorted(self.anchor_m)} are not {sorted(model.tracks)}"
        for side, tm in model.tracks.items():
            state = tm.points.state
            if self.anchor_m[side].shape != state.anchor_m.shape or self.in_contact[side].shape != state.in_contact.shape:
                return f"its contact-point tables of the {side} track have the wrong shape"
            if self.in_contact[side].dtype != np.bool_:
                return f"its contact flags of the {side} track are not booleans"
            if side in self.plastic_slip_m and np.shape(self.plastic_slip_m[side]) != state.plastic_slip_m.shape:
                return f"its plastic shear slips of the {side} track have the wrong shape"
        if np.shape(self.bushing_anchors) != _bushing_anchors(model).shape:
            return "its belt hysteresis anchors have the wrong shape"
        if np.shape(self.sprocket_stick) != _sprocket_stick(model).shape:
            return "its sprocket stick points have the wrong shape"
        arrays = (self.ode2, self.ode2_t, self.ode2_tt, self.ae, self.data, *self.anchor_m.values(),
                  self.bushing_anchors, *self.plastic_slip_m.values(), self.sprocket_stick)
        if not all(np.issubdtype(np.asarray(a).dtype, np.floating) and np.all(np.isfinite(a)) for a in arrays):
            return "it holds values that are not finite numbers"
        if not (np.isfinite(self.time_s) and abs(self.time_s - capture_s) <= 1e-9):
            return f"its time {self.time_s!r} s is not the capture time {capture_s:g} s"
        return None

    def fits(self, mbs) -> bool:
        """True if the coordinate counts are those of the assembled system ``mbs``."""
        sd = mbs.systemData
        return (len(self.ode2) == len(self.ode2_t) == len(self.ode2_tt) == len(sd.GetODE2Coordinates())
                and len(self.ae) == len(sd.GetAECoordinates()) and len(self.data) == len(sd.GetDataCoordinates()))

    def restore(self, mbs, model) -> None:
        """Make this state the initial state of a freshly built, assembled system (before its
        :class:`~bunker_exudyn.simulation.runner.Runner` is created, which starts from it)."""
        if not self.fits(mbs):
            raise ValueError("settled state: its coordinate counts are not those of the system")
        sd = mbs.systemData
        sd.SetODE2Coordinates(self.ode2, configuration=_CONFIG.Initial)
        sd.SetODE2Coordinates_t(self.ode2_t, configuration=_CONFIG.Initial)
        sd.SetODE2Coordinates_tt(self.ode2_tt, configuration=_CONFIG.Initial)
        sd.SetAECoordinates(self.ae, configuration=_CONFIG.Initial)
        sd.SetDataCoordinates(self.data, configuration=_CONFIG.Initial)
        for side, tm in model.tracks.items():
            tm.points.state.anchor_m[:] = self.anchor_m[side]
            tm.points.state.in_contact[:] = self.in_contact[side]
            tm.points.state.plastic_slip_m[:] = self.plastic_slip_m.get(side, 0.0)
        _bushing_anchors(model)[:] = self.bushing_anchors
        _sprocket_stick(model)[:] = self.sprocket_stick

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the state to ``path`` (.npz, no pickle), atomically."""
        path = Path(path)
        arrays = {"time_s": np.array(self.time_s), "ode2": self.ode2, "ode2_t": self.ode2_t,
                  "ode2_tt": self.ode2_tt, "ae": self.ae, "data": self.data,
                  "bushing_anchors": np.asarray(self.bushing_anchors), "sprocket_stick": np.asarray(self.sprocket_stick)}
        for side in self.anchor_m:
            arrays[f"anchor_m/{side}"] = self.anchor_m[side]
            arrays[f"in_contact/{side}"] = self.in_contact[side]
        for side in self.plastic_slip_m:
            arrays[f"plastic_slip_m/{side}"] = self.plastic_slip_m[side]
        image = io.BytesIO()
        np.savez(image, **arrays)
        write_bytes_atomic(path, image.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "SettledState":
        """Read a state written by :meth:`save` (raises OSError/ValueError/KeyError if unreadable;
        only from a regular file of at most :data:`MAX_STATE_BYTES`, see
        :func:`~bunker_exudyn.io.disk_cache.read_regular_file`)."""
        with np.load(io.BytesIO(read_regular_file(path, MAX_STATE_BYTES)), allow_pickle=False) as z:
            sides = [k.split("/", 1)[1] for k in z.files if k.startswith("anchor_m/")]
            return cls(float(z["time_s"]), z["ode2"], z["ode2_t"], z["ode2_tt"], z["ae"], z["data"],
                       {s: z[f"anchor_m/{s}"] for s in sides}, {s: z[f"in_contact/{s}"] for s in sides},
                       z["bushing_anchors"],
                       {s: z[f"plastic_slip_m/{s}"] for s in sides if f"plastic_slip_m/{s}" in z.files},
                       z["sprocket_stick"] if "sprocket_stick" in z.files else np.zeros((0, STICK_COLUMNS)))


def _bushing_anchors(model) -> np.ndarray:
    """The run's belt hysteresis anchors (n_bushings, 6), in place; (0, 6) on the connectors path."""
    compiled = model.compiled_forces
    return compiled.hysteresis_anchors if compiled is not None else np.zeros((0, 6))


def _sprocket_stick(model) -> np.ndarray:
    """The run's sprocket stick table (n_nodes, 7), in place; (0, 7) on the connectors path."""
    compiled = model.compiled_forces
    return compiled.sprocket_stick if compiled is not None else np.zeros((0, STICK_COLUMNS))


def terrain_fingerprint(terrain) -> str | None:
    """A string that differs between any two terrains that differ, or None if there is none
    (a terrain defined by a Python function: its code cannot be compared)."""
    if hasattr(terrain, "height_fn"):
        return None
    if hasattr(terrain, "heights_m") and hasattr(terrain, "x_m"):  # grid: its arrays and soils
        digest = hashlib.sha256()
        for a in (terrain.x_m, terrain.y_m, terrain.heights_m,
                  np.zeros(0) if terrain.soil_index is None else terrain.soil_index):
            digest.update(np.ascontiguousarray(a, dtype=float).tobytes())
        return f"grid {digest.hexdigest()} {terrain.soils!r} {terrain.default_soil!r}"
    if dataclasses.is_dataclass(terrain):  # analytic terrains: every field is in the repr
        return repr(terrain)
    return None


def settle_key(study, source_sha256: str) -> str | None:
    """Hash of everything the settled state of ``study`` depends on, or None if it cannot be
    keyed (a function-defined terrain, or no settling)."""
    fingerprint = terrain_fingerprint(study.terrain)
    if fingerprint is None or study.settle_s <= 0.0:
        return None
    p = study.params
    spec = {"format": STATE_FORMAT_VERSION, "vehicle_sha256": p.sha256, "overrides": p.overrides_json,
            "elements": study.elements_per_track, "terrain": fingerprint, "pose": dataclasses.asdict(study.pose),
            "pretension_N": study.pretension_N, "settle_s": study.settle_s,
            "capture_s": capture_time_s(study.settle_s), "solver": dataclasses.asdict(study.solver),
            "source_sha256": source_sha256, "exudyn": exu.__version__}
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=repr).encode()).hexdigest()


class SettleCacheWarning(UserWarning):
    """A settled state could not be kept (the run goes on)."""


class SettleCache:
    """A directory of settled states, one ``<key>.npz`` per key (created when first written).

    An unreadable or mismatching file counts as absent (and is replaced on the next write),
    so a damaged cache costs a settling, never a run.
    """

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)

    def path(self, key: str) -> Path:
        """File of ``key``."""
        return self.directory / f"{key}.npz"

    def get(self, key: str) -> SettledState | None:
        """The state kept under ``key``, or None (also for a file that is not a readable state)."""
        try:
            return SettledState.load(self.path(key))
        except (OSError, ValueError, TypeError, KeyError, EOFError, zipfile.BadZipFile):
            return None

    def discard(self, key: str) -> None:
        """Delete the file of ``key`` (a state that must not be restored); no error if it is gone
        or cannot be deleted (it is then overwritten by the next :meth:`put`)."""
        try:
            self.path(key).unlink()
        except OSError:
            pass

    def put(self, key: str, state: SettledState) -> str | None:
        """Keep ``state`` under ``key``; returns None, or why it could not be written (a
        read-only or full folder only disables keeping: the run goes on)."""
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            path = self.path(key)
            if path.exists() and not path.is_dir() and not path.is_file():
                path.unlink()  # a FIFO or device node in the cache's own folder: not an entry, removed
            state.save(path)
        except OSError as exc:
            return f"{self.path(key)} not written ({type(exc).__name__}: {' '.join(str(exc).split())})"
        return None


@dataclass
class SettlePlan:
    """How one run reaches its settled state (see :func:`plan_settling`).

    Attributes
    ----------
    start_s : float
        Solver time the run starts at: 0, or the time of a restored state. [s]
    capture_s : float or None
        Time to stop the solve at and restart it (keeping the state there if ``key`` is set);
        None when the state was restored or there is no settling. [s]
    description : str
        ``computed``, ``computed, kept in F`` or ``restored from F`` (result attribute
        ``settled_state``).
    """

    start_s: float
    capture_s: float | None
    description: str
    cache: SettleCache | None = None
    key: str | None = None

    def keep(self, mbs, model, time_s: float) -> None:
        """Keep the state reached at ``capture_s`` (call right after the solve stopped there); a
        state that cannot be written leaves the run going, says so in ``description`` and warns
        once (one line)."""
        if self.cache is not None and self.key is not None:
            failure = self.cache.put(self.key, SettledState.capture(mbs, model, time_s))
            if failure is not None:
                self.description = f"computed, not kept: {failure}"
                warnings.warn(f"settle cache: {failure}; the run goes on without keeping its settled state",
                              SettleCacheWarning, stacklevel=2)

    def run(self, runner, mbs, model) -> bool:
        """Settle ``runner`` (a :class:`~bunker_exudyn.simulation.runner.Runner` of ``mbs``, ``model``)
        up to the capture time, keep the state there if keyed, and restart its solve, as a run
        restored from this state starts; a no-op when the state was restored or there is no
        settling. After ``settling_jacobian_reuse_after_s`` of the solver settings the vehicle
        is nearly at rest, and the solver keeps its Jacobian across steps until the capture.
        Returns False once the run has failed."""
        if self.capture_s is None:
            return runner.running
        quiet_s = runner.settings.settling_jacobian_reuse_after_s
        if 0.0 < quiet_s < self.capture_s:
            if not runner.advance(quiet_s):
                return False
            runner.restart(keep_jacobian=True)
        if not runner.advance(self.capture_s):
            return False
        self.keep(mbs, model, runner.time_s)
        runner.restart()
        return runner.running


def plan_settling(study, mbs, model, cache: SettleCache | None, source_sha256: str) -> SettlePlan:
    """Restore the settled state of ``study`` from ``cache`` into the freshly assembled ``mbs``
    if it is kept there, and say how the run goes on (:class:`SettlePlan`). A ground with memory
    (:mod:`bunker_exudyn.physics.soil_memory`) is state a settled-state file does not hold: such
    a run always settles itself."""
    key = settle_key(study, source_sha256) if cache is not None and model.soil_memory is None else None
    kept = cache.get(key) if key is not None else None
    capture_s = capture_time_s(study.settle_s) if study.settle_s > 0.0 else None
    replaced = ""
    if kept is not None:
        problem = kept.problem(mbs, model, capture_s if capture_s is not None else kept.time_s)
        if problem is None:
            kept.restore(mbs, model)
            return SettlePlan(kept.time_s, None, f"restored from {cache.path(key)}")
        # a state that does not fit, is damaged or not finite is never restored: delete it
        cache.discard(key)
        replaced = f" (the file there was discarded: {problem})"
    if key is None:
        return SettlePlan(0.0, capture_s, "computed")
    return SettlePlan(0.0, capture_s, f"computed, kept in {cache.path(key)}{replaced}", cache, key)
