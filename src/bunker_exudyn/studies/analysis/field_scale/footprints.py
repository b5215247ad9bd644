"""The footprint library: what the full model's tracks press into a soil in steady driving, in the
vehicle frame, computed once per (soil, speed, turn rate) and kept on disk (issue 33).

A footprint is read from a full-model run on deformable soil (:func:`footprint_from_result`): over
the run's steady window every contact point's sub-patches (:class:`~bunker_exudyn.studies.
compaction.field.ContactField`) are moved into the vehicle frame (x forward, y left, origin at
the chassis centre of mass, REP 103) and binned on a grid of ``cell_m``. Per cell it keeps

* ``sample_load_N``: the normal force per cell at every sample of the window (K, ny, nx), and
  its time mean ``load_N`` (sum = the mean ground reaction), [N]
* ``max_soil_sinkage_m``: the deepest soil sinkage reached (the rut's z_u), [m]
* ``contact_fraction``: the share of the window the cell carried load. [-]

Steady motion makes the field the same at every instant up to the belt's element phase and the
chassis' oscillation, which the samples keep: the engine stamps the largest stress at depth over
them (the envelope), as the full model's own maps keep the largest stress over time
(docs/compaction.md, field scale: the mean load's stress is 2.7 x lower at 0.1 m).

Entries are HDF5 files in one folder (:class:`FootprintLibrary`), each validated when read
(schema, shapes, finite and non-negative values): a damaged or foreign file is refused with one
line naming it. :func:`build_footprint` computes a missing entry with the full model
(:class:`~bunker_exudyn.simulation.experiments.StepSteer` at the entry's commanded speed and yaw
rate); :func:`build_library` computes several, on Dask when given a client.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK
from bunker_exudyn.params.profiles import DEFAULT_PROFILE
from bunker_exudyn.io.safe_files import atomic_target, write_text_atomic
from bunker_exudyn.schema import InputError
from bunker_exudyn.studies.analysis.compaction.field import ContactField, Grid, bin_contact, contact_field

#: The schema tag of a footprint file (a file without it is refused).
SCHEMA = "bunker-exudyn footprint 1"
#: Cell of the vehicle-frame grid [m] (an element is 2.8 cm long, a strip 7.5 cm wide).
DEFAULT_FOOTPRINT_CELL_M = 0.02
#: Default duration of a library run after the command [s]: the speed settles within about 1.5 s;
#: the study's steady window (its last 30 %, at least 1 s) is averaged.
DEFAULT_RUN_S = 4.0
#: Time of the command step in a library run [s].
COMMAND_AT_S = 1.0
DATASETS = ("sample_load_N", "max_soil_sinkage_m", "contact_fraction")


class FootprintError(InputError):
    """A footprint file or entry that cannot be used; one line naming it."""


@dataclass(frozen=True)
class FootprintSpec:
    """What a library entry is: soil (built-in name or TOML path), commanded forward speed
    [m/s] and yaw rate [rad/s], model profile, elements per track, and the slope of the ground
    along the direction of travel (positive uphill) [deg]."""

    soil: str
    v_m_per_s: float
    omega_rad_per_s: float
    profile: str = DEFAULT_PROFILE
    elements: int = DEFAULT_ELEMENTS_PER_TRACK
    slope_deg: float = 0.0

    @property
    def file_name(self) -> str:
        soil = Path(self.soil).stem
        v, w = self.v_m_per_s + 0.0, self.omega_rad_per_s + 0.0  # -0.0 names the same entry as 0.0
        slope = f"_s{self.slope_deg + 0.0:+.1f}" if self.slope_deg else ""
        return (f"{soil}_{self.profile}_N{self.elements}_v{v:+.3f}_w{w:+.3f}{slope}"
                .replace("+", "p").replace("-", "m").replace(".", "_") + ".h5")

    def terrain(self, folder: Path) -> str:
        """The terrain of the entry's run: the soil itself on flat ground, else an inclined plane
        of the soil rising along +x (the run's heading) written into ``folder``."""
        if not self.slope_deg:
            return self.soil
        soil = self.soil if Path(self.soil).suffix != ".toml" else str(Path(self.soil).resolve())
        path = folder / "terrains" / (Path(self.file_name).stem + ".toml")
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, f'schema_version = 1\ntype = "inclined"\nname = "{path.stem}"\n'
                                f'description = "footprint ground: {self.slope_deg:g} deg along +x"\n'
                                f'soil = "{soil}"\nlongitudinal_slope_deg = {self.slope_deg!r}\n'
                                f'side_slope_deg = 0.0\nheight_m = 0.0\n')
        return str(path)


@dataclass(frozen=True)
class Footprint:
    """One library entry (module text). Grid cell (j, i) covers vehicle-frame
    x in [x0 + i c, x0 + (i + 1) c), y likewise; arrays are (ny, nx)."""

    spec: FootprintSpec
    cell_m: float
    x0_m: float
    y0_m: float
    sample_load_N: np.ndarray
    max_soil_sinkage_m: np.ndarray
    contact_fraction: np.ndarray
    #: measured over the steady window: forward speed [m/s] and yaw rate [rad/s]
    v_m_per_s: float
    omega_rad_per_s: float
    window_s: tuple[float, float]
    source: str = ""

    @property
    def shape(self) -> tuple[int, int]:
        return self.max_soil_sinkage_m.shape

    @property
    def load_N(self) -> np.ndarray:
        """The time-mean load per cell. [N]"""
        return self.sample_load_N.mean(axis=0)

    @property
    def total_load_N(self) -> float:
        return float(self.load_N.sum())

    def save(self, path: Path) -> Path:
        """Write the entry atomically (HDF5)."""
        import h5py
        with atomic_target(path) as temporary:
            with h5py.File(temporary, "w") as f:
                f.attrs["schema"] = SCHEMA
                f.attrs["spec"] = json.dumps(asdict(self.spec))
                for key in ("cell_m", "x0_m", "y0_m", "v_m_per_s", "omega_rad_per_s"):
                    f.attrs[key] = float(getattr(self, key))
                f.attrs["window_s"] = json.dumps(list(self.window_s))
                f.attrs["source"] = self.source
                for key in DATASETS:
                    f.create_dataset(key, data=np.asarray(getattr(self, key), dtype=float))
        return path

    @classmethod
    def load(cls, path: Path) -> "Footprint":
        """Read and validate an entry (FootprintError naming the file otherwise)."""
        import h5py
        try:
            with h5py.File(path, "r") as f:
                if f.attrs.get("schema") != SCHEMA:
                    raise FootprintError(f"{path}: not a footprint file (schema {f.attrs.get('schema')!r}, "
                                         f"expected {SCHEMA!r})")
                spec = FootprintSpec(**json.loads(f.attrs["spec"]))
                scalars = {k: float(f.attrs[k]) for k in ("cell_m", "x0_m", "y0_m", "v_m_per_s", "omega_rad_per_s")}
                arrays = {k: np.asarray(f[k], dtype=float) for k in DATASETS}
                window = tuple(json.loads(f.attrs["window_s"]))
                source = str(f.attrs.get("source", ""))
        except FootprintError:
            raise
        except (OSError, KeyError, TypeError, ValueError) as exc:
            raise FootprintError(f"{path}: not a readable footprint file ({' '.join(str(exc).split())[:160]})") from None
        shape = arrays["max_soil_sinkage_m"].shape
        if len(shape) != 2 or arrays["contact_fraction"].shape != shape or arrays["sample_load_N"].ndim != 3 \
                or arrays["sample_load_N"].shape[1:] != shape or arrays["sample_load_N"].shape[0] < 1:
            raise FootprintError(f"{path}: datasets max_soil_sinkage_m, contact_fraction (ny, nx) and sample_load_N "
                                 f"(samples, ny, nx) do not fit together")
        if not all(np.isfinite(a).all() and (a >= 0).all() for a in arrays.values()) \
                or not all(math.isfinite(v) for v in scalars.values()) or scalars["cell_m"] <= 0:
            raise FootprintError(f"{path}: holds negative or non-finite values")
        if arrays["contact_fraction"].max(initial=0.0) > 1.0 + 1e-9:
            raise FootprintError(f"{path}: contact_fraction above 1")
        return cls(spec, scalars["cell_m"], scalars["x0_m"], scalars["y0_m"], arrays["sample_load_N"],
                   arrays["max_soil_sinkage_m"], arrays["contact_fraction"], scalars["v_m_per_s"],
                   scalars["omega_rad_per_s"], (float(window[0]), float(window[1])), source)


def steady_window_s(time_s: np.ndarray, command_at_s: float = COMMAND_AT_S) -> tuple[float, float]:
    """The window a library run is averaged over: its last 30 % (at least 1 s), after the
    command. [s]"""
    end = float(time_s[-1])
    return max(command_at_s, end - max(1.0, 0.3 * (end - float(time_s[0])))), end


def steady_motion(path_m: np.ndarray, heading_rad: np.ndarray, time_s: np.ndarray) -> tuple[float, float]:
    """Mean forward speed [m/s] (the path's travel projected on the heading) and yaw rate
    [rad/s] over the samples given."""
    duration = float(time_s[-1] - time_s[0])
    if duration <= 0:
        return 0.0, 0.0
    step = np.diff(path_m, axis=0)
    mid = 0.5 * (heading_rad[1:] + heading_rad[:-1])
    forward = step[:, 0] * np.cos(mid) + step[:, 1] * np.sin(mid)
    return float(forward.sum() / duration), float((np.unwrap(heading_rad)[-1] - heading_rad[0]) / duration)


def to_vehicle_frame(x_m, y_m, origin_m: np.ndarray, heading_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """World (x, y) into the vehicle frame of a pose (origin, yaw): x forward, y left. [m]"""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    dx, dy = np.asarray(x_m) - origin_m[0], np.asarray(y_m) - origin_m[1]
    return c * dx + s * dy, -s * dx + c * dy


def footprint_from_field(field: ContactField, spec: FootprintSpec, window_s: tuple[float, float],
                         cell_m: float = DEFAULT_FOOTPRINT_CELL_M, source: str = "") -> Footprint:
    """The vehicle-frame footprint of a contact field over ``window_s`` (module text)."""
    samples = np.flatnonzero((field.time_s >= window_s[0]) & (field.time_s <= window_s[1]))
    if samples.size < 2 or not field.loaded[samples].any():
        raise FootprintError(f"{source or 'footprint'}: no loaded contact points in the window "
                             f"[{window_s[0]:g}, {window_s[1]:g}] s")
    patches = []
    for k in samples:
        sub = field.sub_patches(int(k), 0.5 * cell_m)
        u, v = to_vehicle_frame(sub.x_m, sub.y_m, field.path_m[k], float(field.heading_rad[k]))
        patches.append((u, v, sub.force_N, sub.area_m2, sub.soil_sinkage_m))
    grid = Grid.covering(np.concatenate([p[0] for p in patches]), np.concatenate([p[1] for p in patches]),
                         cell_m, margin_m=cell_m)
    load = np.zeros((len(patches),) + grid.shape)
    sinkage = np.zeros(grid.shape)
    loaded = np.zeros(grid.shape)
    for k, (u, v, force, area, z) in enumerate(patches):
        load[k], a = bin_contact(u, v, force, area, grid)
        loaded += a > 0
        i, j = grid.cell_index(u, v)
        np.maximum.at(sinkage, (j, i), z)
    v_mean, omega_mean = steady_motion(field.path_m[samples], field.heading_rad[samples], field.time_s[samples])
    return Footprint(spec, cell_m, grid.i0 * cell_m, grid.j0 * cell_m, load, sinkage,
                     loaded / samples.size, v_mean, omega_mean,
                     (float(field.time_s[samples[0]]), float(field.time_s[samples[-1]])), source)


def footprint_from_result(result: Result, spec: FootprintSpec, cell_m: float = DEFAULT_FOOTPRINT_CELL_M,
                          source: str = "") -> Footprint:
    """The footprint of a library run (its steady window, :func:`steady_window_s`)."""
    field = contact_field(result, source or "result")
    return footprint_from_field(field, spec, steady_window_s(field.time_s), cell_m, source)


def build_footprint(spec: FootprintSpec, folder: str | Path, duration_s: float = DEFAULT_RUN_S,
                    cell_m: float = DEFAULT_FOOTPRINT_CELL_M) -> Path:
    """Compute one entry with the full model and write it into ``folder``; returns its path.

    The run is a step steer from rest to the spec's commanded V and omega at
    :data:`COMMAND_AT_S`, on the spec's soil (flat, or the spec's slope along +x),
    ``duration_s`` long.
    """
    from bunker_exudyn.simulation.experiments import StepSteer
    from bunker_exudyn.simulation.options import RunOptions
    experiment = StepSteer(name="footprint", v_m_per_s=spec.v_m_per_s, omega_rad_per_s=spec.omega_rad_per_s,
                           duration_s=duration_s, start_s=COMMAND_AT_S)
    folder = Path(folder)
    study = experiment.study(RunOptions(terrain=spec.terrain(folder), profile=spec.profile, elements=spec.elements))
    result = study.run()
    if result.attributes.get("status") != "completed":
        raise FootprintError(f"footprint {spec.file_name}: the full-model run did not complete "
                             f"({result.attributes.get('status')})")
    path = folder / spec.file_name
    footprint_from_result(result, spec, cell_m, source=f"full model, {study.description}").save(path)
    return path


def build_library(specs: list[FootprintSpec], folder: str | Path, client=None, **kw) -> list[Path]:
    """Compute the entries of ``specs`` not yet in ``folder`` (one full-model run each), on the
    Dask ``client``'s workers when given, else one after the other; returns every spec's path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    missing = [s for s in specs if not (folder / s.file_name).exists()]
    if client is not None and missing:
        futures = client.map(build_footprint, missing, folder=str(folder), pure=False, **kw)
        client.gather(futures)
    else:
        for spec in missing:
            build_footprint(spec, folder, **kw)
    return [folder / s.file_name for s in specs]


@dataclass(frozen=True)
class OnDemand:
    """Build the entries a traffic needs before it is stamped: per soil, its speeds and yaw rates
    rounded to ``speed_step_m_per_s`` and ``turn_step_rad_per_s`` (within the robot's 1.5 m/s and
    2 rad/s), each a :func:`build_footprint` run of ``duration_s`` with ``profile`` and
    ``elements``, on the Dask ``client`` when given."""

    profile: str = DEFAULT_PROFILE
    elements: int = DEFAULT_ELEMENTS_PER_TRACK
    speed_step_m_per_s: float = 0.25
    turn_step_rad_per_s: float = 0.25
    slope_step_deg: float = 5.0
    duration_s: float = DEFAULT_RUN_S
    client: object = None

    def specs(self, soil: str, v_m_per_s: np.ndarray, omega_rad_per_s: np.ndarray,
              slope_deg: np.ndarray | None = None) -> list[FootprintSpec]:
        """The rounded (speed, yaw rate, slope) of every motion sample, each once."""
        def rounded(values, step, lo, hi):
            return np.clip(np.round(np.asarray(values, dtype=float) / step) * step, lo, hi)
        v = rounded(v_m_per_s, self.speed_step_m_per_s, 0.0, 1.5)
        w = rounded(omega_rad_per_s, self.turn_step_rad_per_s, -2.0, 2.0)
        s = rounded(np.zeros(v.size) if slope_deg is None else slope_deg, self.slope_step_deg, -20.0, 20.0)
        keys = sorted({tuple(round(float(c), 6) + 0.0 for c in k) for k in zip(v, w, s)})  # + 0.0: no -0.0
        return [FootprintSpec(soil, a, b, self.profile, self.elements, c) for a, b, c in keys]

    def build(self, specs: list[FootprintSpec], folder: str | Path) -> list[Path]:
        return build_library(specs, folder, client=self.client, duration_s=self.duration_s)


@dataclass(frozen=True)
class FootprintLibrary:
    """The entries of a folder (each validated), and the choice of one for a motion."""

    entries: tuple[Footprint, ...]
    folder: str = ""

    @classmethod
    def load(cls, folder: str | Path) -> "FootprintLibrary":
        path = Path(folder)
        if not path.is_dir():
            raise FootprintError(f"{folder}: no such footprint library folder")
        entries = tuple(Footprint.load(p) for p in sorted(path.glob("*.h5")))
        if not entries:
            raise FootprintError(f"{folder}: holds no footprint files (*.h5); build them with "
                                 f"`bunker-exudyn field library`")
        return cls(entries, str(folder))

    def soils(self) -> set[str]:
        return {Path(e.spec.soil).stem for e in self.entries}

    def for_soil(self, soil: str, model: OnDemand | None = None) -> list[Footprint]:
        """The soil's entries (of ``model``'s profile and elements only, when given)."""
        return [e for e in self.entries if Path(e.spec.soil).stem == Path(soil).stem
                and (model is None or (e.spec.profile, e.spec.elements) == (model.profile, model.elements))]

    def nearest(self, soil: str, v_m_per_s: np.ndarray, omega_rad_per_s: np.ndarray, slope_deg: np.ndarray | None = None,
                speed_scale_m_per_s: float = 0.25, turn_scale_rad_per_s: float = 0.25,
                slope_scale_deg: float = 5.0, model: OnDemand | None = None) -> tuple[list[Footprint], np.ndarray]:
        """The soil's entries (:meth:`for_soil`) and, per motion sample, the index of the nearest
        one in (measured speed / speed_scale, measured yaw rate / turn_scale, slope / slope_scale)
        space."""
        entries = self.for_soil(soil, model)
        if not entries:
            raise FootprintError(f"footprint library {self.folder}: no entry for soil {soil!r} "
                                 f"(it holds {', '.join(sorted(self.soils()))})")
        ev = np.array([e.v_m_per_s for e in entries]) / speed_scale_m_per_s
        ew = np.array([e.omega_rad_per_s for e in entries]) / turn_scale_rad_per_s
        es = np.array([e.spec.slope_deg for e in entries]) / slope_scale_deg
        slope = np.zeros(np.size(v_m_per_s)) if slope_deg is None else np.asarray(slope_deg)
        d = (np.asarray(v_m_per_s)[:, None] / speed_scale_m_per_s - ev) ** 2 \
            + (np.asarray(omega_rad_per_s)[:, None] / turn_scale_rad_per_s - ew) ** 2 \
            + (slope[:, None] / slope_scale_deg - es) ** 2
        return entries, np.argmin(d, axis=1)
