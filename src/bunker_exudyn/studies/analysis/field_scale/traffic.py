"""Traffic over a field: the robot's paths from GNSS logs (CSV, GPX) or a coverage plan, as poses
in the field's local frame (issue 33).

The local frame is the DEM terrain's (:mod:`bunker_exudyn.params.dem`): x east, y north in metres
from the origin (easting, northing) of the DEM's projected CRS. Latitude and longitude (WGS 84)
are projected into that CRS with rasterio's coordinate transform (the ``gis`` extra).

* **CSV** (:func:`read_gnss_csv`): a header row; a time column (``time_s`` in seconds, or
  ``time`` / ``timestamp`` as ISO 8601) and either ``lat``/``lon`` (or ``latitude``/
  ``longitude``) in degrees, or ``easting_m``/``northing_m`` (or ``easting``/``northing``) in the
  DEM's CRS. A ``segment`` column, where present, separates paths.
* **GPX** (:func:`read_gpx`): the track points (``trkpt`` with ``lat``, ``lon`` and ``time``) of
  every track segment.
* **Coverage plan** (:func:`coverage_plan`): straight passes at a working width across a convex
  field boundary, joined by semicircular headland turns; :func:`drive_with_reduced_model` lets
  the reduced model (:mod:`bunker_exudyn.model.reduced`, identified on the soil) drive it with
  the tracking study's pure pursuit, which gives the time, the path and the heading the robot
  takes (slip, cut corners) instead of the plan's.

:func:`motion_samples` turns the paths into what the engine stamps: poses every ``spacing_m`` of
travel (and every degree of heading), with the forward speed and yaw rate. The heading is the
direction of travel over a baseline of ``baseline_m`` (GNSS noise of a few centimetres over
0.3 m moves it by about 5 deg; a pivot turn on the spot has no travel and is not seen).
"""
from __future__ import annotations

import csv
import datetime
import io
import math
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bunker_exudyn.schema import InputError, read_input
from bunker_exudyn.simulation.inputs import KinematicTrajectory

#: Headers read as each column, first match wins.
TIME_COLUMNS = ("time_s", "time", "timestamp", "utc")
LAT_COLUMNS, LON_COLUMNS = ("lat", "latitude", "lat_deg"), ("lon", "lng", "longitude", "lon_deg")
EAST_COLUMNS, NORTH_COLUMNS = ("easting_m", "easting", "e", "x_m"), ("northing_m", "northing", "n", "y_m")


class TrafficError(InputError):
    """A traffic file or plan that cannot be used; one line naming the file and field."""


@dataclass(frozen=True)
class Path2:
    """One driven path: time [s] and position (x east, y north) in the local frame [m]; the
    chassis heading (yaw from east, counter-clockwise) [rad] where it is known (a model drove it),
    else None (the direction of travel stands for it)."""

    time_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    yaw_rad: np.ndarray | None = None

    @property
    def length_m(self) -> float:
        return float(np.hypot(np.diff(self.x_m), np.diff(self.y_m)).sum())


def _column(header: list[str], names: tuple[str, ...]) -> int | None:
    low = [h.strip().lower() for h in header]
    for name in names:
        if name in low:
            return low.index(name)
    return None


def _seconds(text: str, origin: str, row: int) -> float:
    try:
        return float(text)
    except ValueError:
        pass
    try:
        stamp = datetime.datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    except ValueError:
        raise TrafficError(f"{origin}: row {row}: time {text!r} is neither seconds nor ISO 8601") from None
    if stamp.tzinfo is None:
        stamp = stamp.replace(tzinfo=datetime.timezone.utc)
    return stamp.timestamp()


def project_lonlat(lon_deg, lat_deg, crs: str, origin_en: tuple[float, float], origin: str) -> tuple[np.ndarray, np.ndarray]:
    """WGS 84 longitude and latitude into the local frame of ``crs`` about ``origin_en``. [m]"""
    from bunker_exudyn.params.dem import import_rasterio
    rasterio = import_rasterio(TrafficError, f"{origin}: latitude and longitude")
    lon, lat = np.asarray(lon_deg, dtype=float), np.asarray(lat_deg, dtype=float)
    if not ((np.abs(lat) <= 90).all() and (np.abs(lon) <= 180).all()):
        raise TrafficError(f"{origin}: latitude must lie in [-90, 90] deg and longitude in [-180, 180] deg")
    east, north = rasterio.warp.transform("EPSG:4326", crs, lon.tolist(), lat.tolist())
    return np.asarray(east) - origin_en[0], np.asarray(north) - origin_en[1]


def _split(time_s: np.ndarray, x: np.ndarray, y: np.ndarray, segment: np.ndarray, origin: str) -> list[Path2]:
    paths = []
    for key in dict.fromkeys(segment.tolist()):
        sel = segment == key
        t = time_s[sel]
        if t.size < 2:
            continue
        if not (np.diff(t) > 0).all():
            raise TrafficError(f"{origin}: times must increase within a path (segment {key!r})")
        paths.append(Path2(t, x[sel], y[sel]))
    if not paths:
        raise TrafficError(f"{origin}: no path with two or more points")
    return paths


def read_gnss_csv(path: str | Path, crs: str, origin_en: tuple[float, float]) -> list[Path2]:
    """The paths of a GNSS log CSV (module text) in the local frame of ``crs`` about
    ``origin_en``; times relative to the first point. TrafficError naming the file otherwise."""
    origin = str(path)
    try:
        text = read_input(Path(path))
    except (OSError, UnicodeDecodeError) as exc:
        raise TrafficError(f"{origin}: cannot read the GNSS log ({exc})") from None
    rows = [r for r in csv.reader(io.StringIO(text)) if r and any(c.strip() for c in r)]
    if len(rows) < 3:
        raise TrafficError(f"{origin}: needs a header row and at least two points")
    header, body = rows[0], rows[1:]
    tc = _column(header, TIME_COLUMNS)
    la, lo = _column(header, LAT_COLUMNS), _column(header, LON_COLUMNS)
    ea, no = _column(header, EAST_COLUMNS), _column(header, NORTH_COLUMNS)
    sg = _column(header, ("segment", "pass", "track"))
    if tc is None or not ((la is not None and lo is not None) or (ea is not None and no is not None)):
        raise TrafficError(f"{origin}: header needs a time column ({'/'.join(TIME_COLUMNS)}) and lat/lon or "
                           f"easting_m/northing_m")
    t, a, b, seg = [], [], [], []
    for n, row in enumerate(body, start=2):
        try:
            t.append(_seconds(row[tc], origin, n))
            a.append(float(row[la if la is not None else ea]))
            b.append(float(row[lo if lo is not None else no]))
        except (IndexError, ValueError):
            raise TrafficError(f"{origin}: row {n}: not a time and two coordinates") from None
        seg.append(row[sg] if sg is not None and sg < len(row) else "")
    t, a, b = np.array(t), np.array(a), np.array(b)
    if not (np.isfinite(t).all() and np.isfinite(a).all() and np.isfinite(b).all()):
        raise TrafficError(f"{origin}: holds non-finite times or coordinates")
    if la is not None:
        x, y = project_lonlat(b, a, crs, origin_en, origin)
    else:
        x, y = a - origin_en[0], b - origin_en[1]
    return _split(t - t.min(), x, y, np.array(seg, dtype=object), origin)


def read_gpx(path: str | Path, crs: str, origin_en: tuple[float, float]) -> list[Path2]:
    """The track segments of a GPX file as paths in the local frame (each segment one path)."""
    origin = str(path)
    try:
        root = ElementTree.fromstring(read_input(Path(path), binary=True))
    except (OSError, ElementTree.ParseError) as exc:
        raise TrafficError(f"{origin}: not a readable GPX file ({exc})") from None
    t, lat, lon, seg = [], [], [], []
    segments = [e for e in root.iter() if e.tag.split("}")[-1] == "trkseg"]
    for k, segment in enumerate(segments):
        for point in segment:
            if point.tag.split("}")[-1] != "trkpt":
                continue
            stamp = next((c.text for c in point if c.tag.split("}")[-1] == "time"), None)
            if stamp is None:
                raise TrafficError(f"{origin}: a track point without <time>")
            try:
                lat.append(float(point.attrib["lat"]))
                lon.append(float(point.attrib["lon"]))
            except (KeyError, ValueError):
                raise TrafficError(f"{origin}: a track point without numeric lat and lon") from None
            t.append(_seconds(stamp, origin, len(t) + 1))
            seg.append(k)
    if len(t) < 2:
        raise TrafficError(f"{origin}: no track segment with two or more points (trk/trkseg/trkpt)")
    x, y = project_lonlat(lon, lat, crs, origin_en, origin)
    t = np.array(t)
    return _split(t - t.min(), x, y, np.array(seg), origin)


def read_traffic(path: str | Path, crs: str, origin_en: tuple[float, float]) -> list[Path2]:
    """A GNSS log by its suffix: ``.gpx`` or ``.csv``."""
    suffix = Path(path).suffix.lower()
    if suffix == ".gpx":
        return read_gpx(path, crs, origin_en)
    if suffix == ".csv":
        return read_gnss_csv(path, crs, origin_en)
    raise TrafficError(f"{path}: traffic must be a GNSS log .csv or .gpx")


def coverage_plan(boundary_xy_m, working_width_m: float, speed_m_per_s: float = 1.0, azimuth_deg: float = 0.0,
                  headland_m: float | None = None, turn_speed_m_per_s: float | None = None,
                  point_spacing_m: float = 0.1) -> list[Path2]:
    """Back-and-forth passes across a convex field boundary, as one continuous path.

    Passes run along ``azimuth_deg`` (counter-clockwise from east), ``working_width_m`` apart,
    the first half a width inside the boundary; each ends ``headland_m`` (default: one working
    width) inside the boundary, where a semicircular turn of radius width / 2 at
    ``turn_speed_m_per_s`` (default: half the speed) joins it to the next. [m, m/s]
    """
    poly = np.asarray(boundary_xy_m, dtype=float)
    if poly.ndim != 2 or poly.shape[0] < 3 or poly.shape[1] != 2 or not np.isfinite(poly).all():
        raise TrafficError("coverage plan: the boundary must be three or more (x, y) vertices")
    if not (working_width_m > 0 and speed_m_per_s > 0):
        raise TrafficError("coverage plan: working width and speed must be > 0")
    headland = working_width_m if headland_m is None else headland_m
    turn_speed = 0.5 * speed_m_per_s if turn_speed_m_per_s is None else turn_speed_m_per_s
    a = math.radians(azimuth_deg)
    along, across = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    s_across = poly @ across
    offsets = np.arange(s_across.min() + 0.5 * working_width_m, s_across.max(), working_width_m)
    t0, xs, ys, ts = 0.0, [], [], []
    previous_end = None
    for k, offset in enumerate(offsets):
        lo, hi = _chord(poly, along, across, offset)
        if lo is None or hi - lo <= 2 * headland:
            continue
        a0, a1 = (lo + headland, hi - headland) if k % 2 == 0 else (hi - headland, lo + headland)
        start = a0 * along + offset * across
        if previous_end is not None:  # the headland turn from the last pass's end
            centre = 0.5 * (previous_end + start)
            radius = 0.5 * float(np.linalg.norm(start - previous_end))
            phi0 = math.atan2(*(previous_end - centre)[::-1])
            sweep = math.pi if k % 2 == 1 else -math.pi
            n = max(2, int(math.ceil(abs(sweep) * radius / point_spacing_m)))
            phis = phi0 + sweep * np.linspace(0.0, 1.0, n + 1)[1:-1]
            for phi in phis:
                xs.append(centre[0] + radius * math.cos(phi))
                ys.append(centre[1] + radius * math.sin(phi))
                t0 += abs(sweep) * radius / n / turn_speed
                ts.append(t0)
            t0 += abs(sweep) * radius / n / turn_speed
        n = max(2, int(math.ceil(abs(a1 - a0) / point_spacing_m)))
        for f in np.linspace(0.0, 1.0, n + 1):
            p = (a0 + f * (a1 - a0)) * along + offset * across
            xs.append(p[0])
            ys.append(p[1])
            ts.append(t0 + f * abs(a1 - a0) / speed_m_per_s)
        t0 = ts[-1]
        previous_end = a1 * along + offset * across
    if len(ts) < 2:
        raise TrafficError("coverage plan: the boundary is too small for one pass at this width and headland")
    t = np.array(ts)
    keep = np.concatenate([[True], np.diff(t) > 0])
    return [Path2(t[keep], np.array(xs)[keep], np.array(ys)[keep])]


def drive_with_reduced_model(paths: list[Path2], reduced: str | Path, speed_m_per_s: float,
                             lookahead_m: float = 0.6, control_period_s: float = 0.02) -> list[Path2]:
    """Each planned path as the reduced model drives it (module text): pure pursuit at
    ``speed_m_per_s`` [m/s] throughout (the plan's turn speed is not kept) with ``lookahead_m``
    [m], from the plan's start pose at rest; the realised
    chassis time, position and heading. ``reduced``: a built-in reduced parameter set
    (data/reduced) or a TOML from ``bunker-exudyn identify``. TrafficError where the model does
    not reach a path's end."""
    from bunker_exudyn.model.reduced import ReducedParametersError, load_reduced_parameters
    from bunker_exudyn.simulation.reduced_stepping import ReducedSimulation
    from bunker_exudyn.simulation.controllers import Path2D, PurePursuit
    from bunker_exudyn.studies.runs.tracking import track_path
    try:
        params = load_reduced_parameters(reduced)
    except ReducedParametersError as exc:
        raise TrafficError(f"reduced model: {exc}") from None
    driven = []
    for k, plan in enumerate(paths):
        path = Path2D.from_points(f"plan {k + 1}", np.column_stack([plan.x_m, plan.y_m]))
        outcome = track_path(ReducedSimulation(params, path.start_pose()), path,
                             PurePursuit(speed_m_per_s=speed_m_per_s, lookahead_m=lookahead_m), control_period_s)
        if not outcome.summary["reached_path_end"]:
            raise TrafficError(f"reduced model: did not reach the end of planned path {k + 1} "
                               f"({outcome.summary['status']})")
        r = outcome.result
        driven.append(Path2(plan.time_s[0] + np.asarray(r["time_s"]), np.asarray(r["chassis/position_m"])[:, 0],
                            np.asarray(r["chassis/position_m"])[:, 1], np.asarray(r["chassis/rpy_rad"])[:, 2]))
    return driven


def _chord(poly: np.ndarray, along: np.ndarray, across: np.ndarray, offset: float):
    """Along-coordinates where the line across = offset enters and leaves the convex polygon."""
    hits = []
    for p, q in zip(poly, np.roll(poly, -1, axis=0)):
        sp, sq = p @ across - offset, q @ across - offset
        if sp == sq:
            continue
        f = sp / (sp - sq)
        if 0.0 <= f <= 1.0:
            hits.append(float((p + f * (q - p)) @ along))
    return (min(hits), max(hits)) if len(hits) >= 2 else (None, None)


def motion_samples(paths: list[Path2], spacing_m: float = 0.05, max_turn_rad: float = math.radians(1.0),
                   baseline_m: float = 0.3) -> KinematicTrajectory:
    """Poses every ``spacing_m`` of travel (finer where the heading turns faster than
    ``max_turn_rad`` per sample) along each path, with speed and yaw rate (module text); the
    poses the engine stamps, as a :class:`~bunker_exudyn.simulation.inputs.KinematicTrajectory`
    in the field's local frame."""
    out = [[] for _ in range(6)]
    for path in paths:
        step = np.hypot(np.diff(path.x_m), np.diff(path.y_m))
        s = np.concatenate([[0.0], np.cumsum(step)])
        if s[-1] <= 0.0:
            continue
        keep = np.concatenate([[True], step > 0])  # standing still: no travel, no heading
        s, t, x, y = s[keep], path.time_s[keep], path.x_m[keep], path.y_m[keep]
        if path.yaw_rad is not None:  # the heading a model drove with
            heading = np.unwrap(np.asarray(path.yaw_rad, dtype=float)[keep])
        else:  # the direction of travel over the baseline, centred
            ahead = np.interp(np.minimum(s + 0.5 * baseline_m, s[-1]), s, np.arange(s.size))
            behind = np.interp(np.maximum(s - 0.5 * baseline_m, 0.0), s, np.arange(s.size))
            xa, ya = np.interp(ahead, np.arange(s.size), x), np.interp(ahead, np.arange(s.size), y)
            xb, yb = np.interp(behind, np.arange(s.size), x), np.interp(behind, np.arange(s.size), y)
            heading = np.unwrap(np.arctan2(ya - yb, xa - xb))
        # one sample per unit of q = s / spacing + (heading turned) / max_turn: no interval
        # longer than the spacing or turning more than max_turn, however dense the log
        q = s / spacing_m + np.concatenate([[0.0], np.cumsum(np.abs(np.diff(heading)))]) / max_turn_rad
        grid = np.interp(np.append(np.arange(0.0, q[-1], 1.0), q[-1]), q, s)
        tk = np.interp(grid, s, t)
        yaw = np.interp(grid, s, heading)
        dt = np.gradient(tk) if tk.size > 1 else np.ones(1)
        dt = np.where(dt > 0, dt, np.inf)
        for lst, values in zip(out, (tk, np.interp(grid, s, x), np.interp(grid, s, y), yaw,
                                     np.gradient(grid) / dt, np.gradient(yaw) / dt)):
            lst.append(values)
    if not out[0]:
        raise TrafficError("traffic: no path with any travel")
    return KinematicTrajectory(*(np.concatenate(v) for v in out))
