"""Closed-loop trajectory tracking: a pure-pursuit skid-steer controller on the stepping API
(the controller and the path it follows: :mod:`bunker_exudyn.simulation.controllers`).

``bunker-exudyn run tracking --path figure-eight --terrain SOIL`` follows a path with the full
model (or, with ``--model reduced``, the identified reduced model) and reports the cross-track
error. The controller sees only what a robot has: its pose (ground truth here, as from a
localisation system) and commands (V, omega) through the robot's own controller map, once per
control period.

"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from bunker_exudyn.io.results import Result
from bunker_exudyn.simulation.controllers import Path2D, PurePursuit
from bunker_exudyn.simulation.solver import SimulationDiverged
from bunker_exudyn.simulation.stopping import StopRequest
from bunker_exudyn.io.safe_files import save_figure, write_text_atomic

#: Built-in paths (names for ``--path``).
PATH_NAMES = ("lane-change", "figure-eight")


def lane_change_path(lateral_offset_m: float = 1.0, lead_m: float = 2.0, change_m: float = 3.0,
                     tail_m: float = 3.0, points: int = 2001) -> Path2D:
    """Straight ``lead_m``, a cosine-shaped lateral shift of ``lateral_offset_m`` to the left over
    ``change_m``, straight ``tail_m`` (x forward from the origin). [m]"""
    x = np.linspace(0.0, lead_m + change_m + tail_m, points)
    phase = np.clip((x - lead_m) / change_m, 0.0, 1.0)
    y = 0.5 * lateral_offset_m * (1.0 - np.cos(math.pi * phase))
    return Path2D.from_points("lane-change", np.column_stack([x, y]))


def figure_eight_path(half_width_m: float = 2.0, points: int = 4001) -> Path2D:
    """Lemniscate of Gerono x = a sin t, y = a sin t cos t, t in [0, 2 pi] (one lap through the
    origin, where it starts heading +x and up). ``half_width_m`` = a. [m]"""
    t = np.linspace(0.0, 2.0 * math.pi, points)
    a = half_width_m
    return Path2D.from_points("figure-eight", np.column_stack([a * np.sin(t), a * np.sin(t) * np.cos(t)]),
                              closed=True)


def builtin_path(name: str) -> Path2D:
    if name == "lane-change":
        return lane_change_path()
    if name == "figure-eight":
        return figure_eight_path()
    raise ValueError(f"--path must be one of {', '.join(PATH_NAMES)} (got {name!r})")


def default_time_limit_s(path: Path2D, speed_m_per_s: float) -> float:
    """Time allowed to follow ``path`` at ``speed_m_per_s``: 1.5 x the path time + 2 s (the slack
    of a tracking controller's speed loss and start-up). [s]"""
    return 1.5 * path.length_m / speed_m_per_s + 2.0


@dataclass
class TrackingOutcome:
    """Result of :func:`track_path`: the run, the per-sample tracking error and the summary."""

    result: Result
    summary: dict


def track_path(sim, path: Path2D, controller: PurePursuit, control_period_s: float = 0.02,
               max_time_s: float | None = None, progress: Callable[[float, float], None] | None = None,
               checkpoint_path: str | Path | None = None, checkpoint_every_s: float = 30.0,
               stop: StopRequest | None = None) -> TrackingOutcome:
    """Drive ``sim`` (any stepping simulation, starting at the path's start pose) along ``path``.

    Stops when the closest path point reaches the end of the path, after ``max_time_s``
    (default: 1.5 x the path time at the commanded speed + 2 s), or when the model diverges (the
    run up to then is kept). The cross-track error is the distance of the chassis reference point
    from the path, per control period. With ``checkpoint_path``, the run so far (status
    ``running: checkpoint at t = ... s``) is written there atomically about every
    ``checkpoint_every_s`` of wall time [s], so a killed run leaves a readable file. A ``stop``
    request (a signal, :func:`~bunker_exudyn.simulation.stopping.stop_on_signals`) ends the run
    after the current control period with status ``interrupted|terminated at t = ... s``.
    """
    limit = max_time_s if max_time_s is not None else default_time_limit_s(path, controller.speed_m_per_s)
    if stop is not None:
        stop.running = True  # from here a signal ends the run after its control period
    s_hint, log = 0.0, []
    wall0, status = time.perf_counter(), "completed"
    last_checkpoint = wall0
    while sim.time_s < limit - 1e-9:
        obs = sim.observe()
        xy = obs.position_m[:2]
        s_hint, error, _ = path.closest(xy, s_hint)
        log.append((obs.time_s, s_hint, error))
        if s_hint >= path.length_m - 1e-3:
            break
        v, omega = controller.command(path, xy, obs.yaw_rad, s_hint)
        try:
            sim.step(control_period_s, v_m_per_s=v, omega_rad_per_s=omega)
        except SimulationDiverged as exc:
            status = str(exc)
            break
        if progress is not None:
            progress(sim.time_s, time.perf_counter() - wall0)
        if stop is not None and stop.reason is not None:
            status = f"{stop.reason} at t = {sim.time_s:.4f} s"
            break
        if checkpoint_path is not None and time.perf_counter() - last_checkpoint >= checkpoint_every_s:
            partial = sim.result()
            partial.attributes["status"] = f"running: checkpoint at t = {sim.time_s:.4f} s"
            if partial.checkpoint(checkpoint_path) is not None:  # warned; the run goes on, its data in memory
                checkpoint_path = None
            last_checkpoint = time.perf_counter()
    wall = time.perf_counter() - wall0
    result = sim.result()
    table = np.array(log)
    t = result["time_s"]
    xy = result["chassis/position_m"][:, :2]
    errors, hint = np.zeros(len(t)), 0.0
    for k in range(len(t)):
        hint, errors[k], _ = path.closest(xy[k], float(np.interp(t[k], table[:, 0], table[:, 1])))
    result.channels["tracking/cross_track_error_m"] = errors
    result.channels["tracking/path_arc_length_m"] = np.interp(t, table[:, 0], table[:, 1])
    reached = bool(table[-1, 1] >= path.length_m - 1e-3)
    if status == "completed" and not reached:
        status = f"path end not reached in {limit:g} s (at s = {table[-1, 1]:.2f} of {path.length_m:.2f} m)"
    result.attributes.update({"study": "tracking", "tracking_path": path.name,
                              "tracking_controller": json.dumps(controller.__dict__),
                              "control_period_s": control_period_s})
    summary = {
        "study": "tracking", "path": path.name, "model": result.attributes.get("model", "full"),
        "status": status if status != "completed" else result.status,
        "path_length_m": round(path.length_m, 4), "reached_path_end": reached,
        "simulated_s": round(float(sim.time_s), 4), "wall_time_s": round(wall, 3),
        "wall_s_per_simulated_s": round(wall / max(sim.time_s, 1e-9), 5),
        "rms_cross_track_error_m": float(np.sqrt(np.mean(errors ** 2))),
        "max_cross_track_error_m": float(errors.max()),
        "final_cross_track_error_m": float(errors[-1]),
        "controller": controller.__dict__, "control_period_s": control_period_s,
    }
    result.attributes["summary"] = json.dumps(summary)
    return TrackingOutcome(result, summary)


def write_tracking_outputs(outcome: TrackingOutcome, path: Path2D, out_dir: str | Path, title: str) -> None:
    """result.h5, summary.json and tracking.png (path and driven trajectory, error over time)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    outcome.result.to_hdf5(out / "result.h5")
    write_text_atomic(out / "summary.json", json.dumps(outcome.summary, indent=2))
    r = outcome.result
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.8))
    draw_path_view(a, path, r["chassis/position_m"][:, :2])
    b.plot(r["time_s"], 1e3 * r["tracking/cross_track_error_m"])
    b.set_xlabel("t [s]")
    b.set_ylabel("cross-track error [mm]")
    b.grid(True)
    s = outcome.summary
    fig.suptitle(f"{title}\nRMS {1e3 * s['rms_cross_track_error_m']:.1f} mm, max {1e3 * s['max_cross_track_error_m']:.1f} mm")
    fig.tight_layout()
    save_figure(fig, out / "tracking.png", dpi=110)
    plt.close(fig)


def draw_path_view(ax, path: Path2D, xy_m: np.ndarray, pose: tuple[float, float, float] | None = None,
                   footprint_m: tuple[float, float] = (1.0, 0.7)) -> None:
    """Top view on ``ax``: the path, the driven trajectory ``xy_m`` (n, 2) [m] with its start and
    end, and with ``pose`` (x [m], y [m], yaw [rad]) the vehicle's footprint (length, width [m])
    there, its nose marked."""
    ax.plot(path.xy_m[:, 0], path.xy_m[:, 1], "k--", lw=1, label="path")
    if len(xy_m):
        ax.plot(xy_m[:, 0], xy_m[:, 1], "C0", label="vehicle")
        ax.plot(xy_m[0, 0], xy_m[0, 1], "go", label="start")
        ax.plot(xy_m[-1, 0], xy_m[-1, 1], "rs", label="end")
    if pose is not None:
        x, y, yaw = pose
        half_l, half_w = 0.5 * footprint_m[0], 0.5 * footprint_m[1]
        corners = np.array([[half_l, half_w], [-half_l, half_w], [-half_l, -half_w], [half_l, -half_w],
                            [half_l, half_w]])
        c, s = math.cos(yaw), math.sin(yaw)
        world = corners @ np.array([[c, s], [-s, c]]) + (x, y)
        ax.plot(world[:, 0], world[:, 1], "C3-", lw=1.5)
        ax.plot([x, x + half_l * c], [y, y + half_l * s], "C3-", lw=1.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best")
    ax.grid(True)
