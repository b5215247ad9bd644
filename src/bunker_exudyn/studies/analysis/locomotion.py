"""The locomotion numbers a study reports (issue 35): slip per side, lateral drift and heading
change, the chassis' height change and the deepest sinkages, labelled by side, computed from the
result's channels only (the run summary's ``locomotion`` block and the sweep metrics use these
functions; docs/results.md lists them).
"""
from __future__ import annotations

import math

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.params.vehicle import TRACK_SIDES
from bunker_exudyn.physics.skid_steer import track_slip
from bunker_exudyn.studies.analysis.compaction import GroundMemory

#: Slip is not defined where the sprocket's surface speed |r omega_s| is below this. [m/s]
MIN_TRACK_SPEED_M_PER_S = 1e-3


def steady_slip(result: Result, mask: np.ndarray, side: str, gauge_m: float, rolling_radius_m: float) -> float:
    """Longitudinal slip i = 1 - v_track / (r omega_s) of the ``side`` track over the samples
    ``mask``: the means of the forward speed (vehicle x), the yaw rate (IMU z) and the sprocket's
    speed relative to the chassis in :func:`~bunker_exudyn.physics.skid_steer.track_slip` (the
    speeds averaged before the ratio), the track at y = +-gauge / 2 (left positive). Positive:
    driving slip, negative: skid; NaN where |r omega_s| < 1 mm/s. [-]"""
    y_track = (0.5 if side == "left" else -0.5) * gauge_m
    v_x = float(np.mean(result["chassis/velocity_vehicle_m_per_s"][mask, 0]))
    omega_z = float(np.mean(result["imu/angular_rate_rad_per_s"][mask, 2]))
    sprocket = float(np.mean(result[f"{side}/sprocket_speed_rad_per_s"][mask]))
    if abs(rolling_radius_m * sprocket) < MIN_TRACK_SPEED_M_PER_S:
        return float("nan")
    return float(track_slip(v_x, omega_z, y_track, rolling_radius_m, sprocket))


def travel(result: Result) -> dict[str, float]:
    """How the chassis moved from the first sample (t = 0, after settling) to the last, in the
    frame of its initial heading: ``forward_travel_m`` along it, ``lateral_drift_m`` across it
    (left positive: on a side slope, a robot drifting downhill to its right has a negative
    drift), ``heading_change_deg`` (yaw, unwrapped; counter-clockwise positive). [m], [deg]"""
    position = np.asarray(result["chassis/position_m"])
    yaw = np.unwrap(np.asarray(result["chassis/rpy_rad"])[:, 2])
    dx, dy = position[-1, 0] - position[0, 0], position[-1, 1] - position[0, 1]
    c, s = math.cos(yaw[0]), math.sin(yaw[0])
    return {"forward_travel_m": float(c * dx + s * dy), "lateral_drift_m": float(-s * dx + c * dy),
            "heading_change_deg": float(math.degrees(yaw[-1] - yaw[0]))}


def deepest_sinkages(result: Result) -> dict[str, float]:
    """Over the whole run and both tracks: ``deepest_soil_sinkage_m`` (the deepest contact point
    of any element, grouser tips included: `element_soil_sinkage_m`) and
    ``deepest_grouser_tip_sinkage_m`` (`element_grouser_sinkage_m`; NaN without grousers). 0 on
    a rigid floor. [m]"""
    out = {}
    for key, channel in (("deepest_soil_sinkage_m", "element_soil_sinkage_m"),
                         ("deepest_grouser_tip_sinkage_m", "element_grouser_sinkage_m")):
        values = [np.asarray(result[f"track_{side}/{channel}"]) for side in TRACK_SIDES
                  if f"track_{side}/{channel}" in result.channels]
        finite = [v[np.isfinite(v)] for v in values]
        out[key] = float(max((v.max(initial=0.0) for v in finite), default=float("nan"))) if values else float("nan")
    return out


def locomotion_summary(result: Result, mask: np.ndarray, gauge_m: float, rolling_radius_m: float) -> dict:
    """The run summary's ``locomotion`` block: ``slip`` {right, left} over the steady window
    ``mask`` (:func:`steady_slip`), ``steady_lateral_speed_m_per_s`` (vehicle y, left positive),
    :func:`travel` over the run, ``chassis_height_change_m`` (the steady window's mean chassis
    height less the height at t = 0: how far it sank after settling; meaningful on level ground)
    and :func:`deepest_sinkages` when the run recorded the element fields. NaN where a number is
    not defined (written as null)."""
    out: dict = {"slip": {side: steady_slip(result, mask, side, gauge_m, rolling_radius_m) for side in ("right", "left")},
                 "steady_lateral_speed_m_per_s": float(np.mean(result["chassis/velocity_vehicle_m_per_s"][mask, 1]))}
    out.update(travel(result))
    z = np.asarray(result["chassis/position_m"])[:, 2]
    out["chassis_height_change_m"] = float(np.mean(z[mask]) - z[0])
    if all(f"track_{side}/element_soil_sinkage_m" in result.channels for side in TRACK_SIDES):
        out.update(deepest_sinkages(result))
    ground = GroundMemory.of(result)
    if ground is not None:  # a soil with memory: the rut the run left
        out["rut_depth_m"] = ground.metrics()["permanent_rut_max_m"]
    return _json_numbers(out)


def _json_numbers(value):
    """``value`` with NaN and inf as None (strict JSON), recursively."""
    if isinstance(value, dict):
        return {k: _json_numbers(v) for k, v in value.items()}
    return None if isinstance(value, float) and not math.isfinite(value) else value
