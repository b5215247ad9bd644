"""Plots of a result, laid out like the paper's figure panels where one exists (Figs. 15/16/18/20)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from bunker_exudyn.io.results import Result
from bunker_exudyn.params.vehicle import TRACK_SIDES
from bunker_exudyn.physics.skid_steer import track_slip
from bunker_exudyn.simulation.commands import DEFAULT_CONTROLLER_MAP
from bunker_exudyn.simulation.inputs import SprocketSpeedProfile, integrate_kinematic_trajectory
from bunker_exudyn.io.safe_files import save_figure

#: File formats of the figures (matplotlib backends that need nothing beyond matplotlib).
FIGURE_FORMATS = ("png", "pdf", "svg")


@dataclass(frozen=True)
class FigureFormat:
    """How figures are written: ``format`` one of :data:`FIGURE_FORMATS`, ``dpi`` for raster
    output (also the resolution of raster parts inside pdf/svg)."""

    format: str = "png"
    dpi: int = 110

    def __post_init__(self) -> None:
        if self.format not in FIGURE_FORMATS:
            raise ValueError(f"figure format must be one of {', '.join(FIGURE_FORMATS)}, got {self.format!r}")
        if not 10 <= self.dpi <= 1200:
            raise ValueError(f"figure dpi must be in [10, 1200], got {self.dpi}")

    def save(self, fig, out_dir: str | Path, stem: str) -> Path:
        """Write ``fig`` as ``out_dir/stem.<format>``, close it, return the path."""
        path = Path(out_dir) / f"{stem}.{self.format}"
        save_figure(fig, path, dpi=self.dpi)
        plt.close(fig)
        return path


def _sensible_limits(a, values: np.ndarray, floor: float) -> None:
    """Y limits of at least +-``floor`` around a near-constant signal's mean, so that a straight
    run's zero lateral speed is not autoscaled to 1e-12 noise."""
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    if finite.size and np.ptp(finite) < floor:
        middle = 0.5 * (finite.max() + finite.min())
        a.set_ylim(middle - floor, middle + floor)


def kinematic_reference(result: Result, rolling_radius_m: float, track_width_m: float):
    """No-slip trajectory from the result's own input channels, starting at the simulated pose."""
    t, keep = np.unique(result["time_s"], return_index=True)
    prof = SprocketSpeedProfile(t - t[0], result["inputs/sprocket_speed_right_rad_per_s"][keep],
                                result["inputs/sprocket_speed_left_rad_per_s"][keep], "result inputs")
    pos = result["chassis/position_m"]
    yaw0 = float(result["chassis/rpy_rad"][0, 2])
    kin = integrate_kinematic_trajectory(prof, rolling_radius_m, track_width_m, dt_s=1e-3,
                                         initial_pose=(float(pos[0, 0]), float(pos[0, 1]), yaw0))
    return kin, t[0]


def plot_manoeuvre(result: Result, out_dir: str | Path, title: str, rolling_radius_m: float,
                   track_width_m: float, figure_format: FigureFormat = FigureFormat(),
                   controller_map=DEFAULT_CONTROLLER_MAP) -> Path:
    """Six panels: (a) CoM trajectory, (b) yaw, (c) vx, (d) vy, (e) linear and (f) angular velocity.

    Each panel shows the simulation and the no-slip kinematic prediction of the same inputs
    (rolling radius and track width as given, named in the legend), so the effect of slip is
    visible; (e) and (f) also the command, the (V, omega) that ``controller_map`` (the robot's
    own, with its effective r and B) turns into the input sprocket speeds.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = result["time_s"]
    pos = result["chassis/position_m"]
    yaw = np.unwrap(result["chassis/rpy_rad"][:, 2])
    vel = result["chassis/velocity_m_per_s"]
    v_body = result["chassis/velocity_vehicle_m_per_s"]
    omega = result["chassis/angular_velocity_rad_per_s"][:, 2]
    kin, t0 = kinematic_reference(result, rolling_radius_m, track_width_m)
    tk = kin.time_s + t0
    kv = np.interp(t, tk, kin.v_m_per_s)
    kyaw = np.interp(t, tk, np.unwrap(kin.yaw_rad))
    kx, ky = np.interp(t, tk, kin.x_m), np.interp(t, tk, kin.y_m)
    kvx, kvy = kv * np.cos(kyaw), kv * np.sin(kyaw)
    kw = np.interp(t, tk, kin.omega_rad_per_s)
    v_cmd, w_cmd = controller_map.command(result["inputs/sprocket_speed_right_rad_per_s"],
                                          result["inputs/sprocket_speed_left_rad_per_s"])
    no_slip = f"no-slip kinematics (r = {rolling_radius_m:.4f} m, B = {track_width_m:.3f} m)"
    command = f"command (controller map r = {controller_map.rolling_radius_m:.4f} m, B = {controller_map.track_width_m:.3f} m)"
    fig, ax = plt.subplots(3, 2, figsize=(11, 11))
    a = ax[0, 0]
    a.plot(pos[:, 0], pos[:, 1], "r-", label="simulation")
    a.plot(kx, ky, "k--", lw=1, label=no_slip)
    a.plot(pos[0, 0], pos[0, 1], "ko", mfc="none", label="start")
    a.plot(pos[-1, 0], pos[-1, 1], "kx", label="end (simulation)")
    a.set_xlabel("x [m]"); a.set_ylabel("y [m]"); a.set_title("(a) centre-of-mass trajectory"); a.axis("equal")
    a.legend(fontsize=8)
    panels = [(ax[0, 1], yaw, kyaw, "yaw [rad]", "(b) yaw"),
              (ax[1, 0], vel[:, 0], kvx, "v_x [m/s]", "(c) velocity along world x"),
              (ax[1, 1], vel[:, 1], kvy, "v_y [m/s]", "(d) velocity along world y"),
              (ax[2, 0], v_body[:, 0], kv, "V [m/s]", "(e) linear (forward) velocity"),
              (ax[2, 1], omega, kw, "omega [rad/s]", "(f) angular velocity (yaw rate)")]
    for a, y, yk, ylabel, ttl in panels:
        a.plot(t, y, "r-", label="simulation")
        a.plot(t, yk, "k--", lw=1, label=no_slip)
        a.set_xlabel("t [s]"); a.set_ylabel(ylabel); a.set_title(ttl); a.grid(alpha=0.3)
        _sensible_limits(a, np.concatenate([y, yk]), 1e-3)
    for a, y in ((ax[2, 0], v_cmd), (ax[2, 1], w_cmd)):
        a.plot(t, y, color="tab:green", ls=":", lw=1.5, label=command)
    ax[0, 1].legend(fontsize=8)
    ax[2, 1].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return figure_format.save(fig, out, "manoeuvre")


def plot_ground_reaction(result: Result, out_dir: str | Path, weight_N: float,
                         figure_format: FigureFormat = FigureFormat(), title: str = "") -> Path:
    """Total vertical ground reaction over time against the weight (``title``: the study's)."""
    out = Path(out_dir)
    t = result["time_s"]
    fig, a = plt.subplots(figsize=(8, 4))
    a.plot(t, result["ground/normal_force_N"], "b-", lw=0.8, label="total vertical ground reaction")
    a.axhline(weight_N, color="k", ls="--", label="m g")
    a.set_xlabel("t [s]"); a.set_ylabel("F_z [N]"); a.grid(alpha=0.3); a.legend()
    _sensible_limits(a, np.append(result["ground/normal_force_N"], weight_N), 0.01 * weight_N)
    a.set_title(_titled(title, "vertical ground reaction of both tracks against the weight"), fontsize=9)
    fig.tight_layout()
    return figure_format.save(fig, out, "ground_reaction")


def _titled(title: str, what: str) -> str:
    """A figure's title: the study's title, then what the figure shows."""
    return f"{title}\n{what}" if title else what


def plot_sprocket_speeds(result: Result, out_dir: str | Path, figure_format: FigureFormat = FigureFormat(),
                         title: str = "") -> Path:
    """Input (filtered reference) and measured sprocket speeds of both sides (``title``: the study's)."""
    out = Path(out_dir)
    t = result["time_s"]
    fig, a = plt.subplots(figsize=(8, 4))
    for side, col in (("right", "r"), ("left", "b")):
        a.plot(t, result[f"inputs/sprocket_speed_{side}_rad_per_s"], col + "--", lw=1, label=f"{side} input")
        a.plot(t, result[f"{side}/sprocket_speed_rad_per_s"], col + "-", lw=0.8, label=f"{side} sprocket")
    a.set_xlabel("t [s]"); a.set_ylabel("sprocket speed [rad/s]"); a.grid(alpha=0.3); a.legend(fontsize=8)
    a.set_title(_titled(title, "sprocket speeds relative to the chassis: input (filtered command) and measured"),
                fontsize=9)
    fig.tight_layout()
    return figure_format.save(fig, out, "sprocket_speeds")


def plot_drive(result: Result, out_dir: str | Path, title: str, rolling_radius_m: float, track_width_m: float,
               figure_format: FigureFormat = FigureFormat()) -> Path:
    """Three panels over time: (a) the drive power of each sprocket and of both (chain torque x
    sprocket speed relative to the chassis), (b) each track's slip 1 - v_track / (r omega_s)
    (:func:`~bunker_exudyn.physics.skid_steer.track_slip`, not shown where |r omega_s| < 1 cm/s),
    (c) the deepest soil sinkage under either track, contact points and grouser tips, and the
    chassis' height change since t = 0 (when the run recorded the element fields)."""
    out = Path(out_dir)
    t = result["time_s"]
    fig, ax = plt.subplots(3, 1, figsize=(9, 10), sharex=True)
    a = ax[0]
    power = {side: result[f"{side}/sprocket_torque_N_m"] * result[f"{side}/sprocket_speed_rad_per_s"]
             for side in ("right", "left")}
    for side, col in (("right", "r"), ("left", "b")):
        a.plot(t, power[side], col + "-", lw=0.8, label=side)
    a.plot(t, power["right"] + power["left"], "k-", lw=1.2, label="both")
    a.set_ylabel("drive power [W]"); a.set_title("(a) drive power (chain torque x sprocket speed)"); a.grid(alpha=0.3)
    a.legend(fontsize=8)
    a = ax[1]
    v_x = result["chassis/velocity_vehicle_m_per_s"][:, 0]
    omega = result["imu/angular_rate_rad_per_s"][:, 2]
    for side, col, y in (("right", "r", -0.5 * track_width_m), ("left", "b", 0.5 * track_width_m)):
        sprocket = result[f"{side}/sprocket_speed_rad_per_s"]
        slip = np.asarray(track_slip(v_x, omega, y, rolling_radius_m, sprocket, min_speed_m_per_s=0.01), dtype=float)
        a.plot(t, slip, col + "-", lw=0.8, label=side)
    a.set_ylabel("slip [-]"); a.set_title(f"(b) track slip 1 - v_track / (r omega_s), r = {rolling_radius_m:.4f} m, "
                                          f"B = {track_width_m:.3f} m"); a.grid(alpha=0.3); a.legend(fontsize=8)
    a = ax[2]
    z = result["chassis/position_m"][:, 2]
    a.plot(t, 1000.0 * (z - z[0]), "k-", lw=1, label="chassis height change")
    for channel, style, label in (("element_soil_sinkage_m", "-", "deepest contact point"),
                                  ("element_grouser_sinkage_m", "--", "deepest grouser tip")):
        names = [f"track_{side}/{channel}" for side in TRACK_SIDES]
        if all(n in result.channels for n in names):
            deepest = np.max([np.nanmax(np.nan_to_num(result[n], nan=0.0), axis=1) for n in names], axis=0)
            a.plot(t, 1000.0 * deepest, "tab:brown", ls=style, lw=1, label=f"soil sinkage, {label}")
    a.set_xlabel("t [s]"); a.set_ylabel("[mm]"); a.set_title("(c) sinkage"); a.grid(alpha=0.3); a.legend(fontsize=8)
    fig.suptitle(_titled(title, "drive power, slip and sinkage"), fontsize=10)
    fig.tight_layout()
    return figure_format.save(fig, out, "drive_slip_sinkage")


def default_kinematics() -> tuple[float, float]:
    """(rolling radius, track width) of the robot's controller map (derived from the data)."""
    return DEFAULT_CONTROLLER_MAP.rolling_radius_m, DEFAULT_CONTROLLER_MAP.track_width_m


def plot_grouser_sinkage(result: Result, out_dir: str | Path, title: str, element_index: int = 12,
                         figure_format: FigureFormat = FigureFormat()) -> Path | None:
    """Paper Fig. 19: soil sinkage of the grouser of one belt element, (a) left and (b) right track.

    No no-slip prediction is drawn: rigid-track kinematics has no sinkage. NaN samples (an
    element without a grouser) leave gaps.

    Parameters
    ----------
    result : Result
        With ``track_{left,right}/element_grouser_sinkage_m`` (T, N). [-]
    out_dir : str or Path
    title : str
    element_index : int
        Column of the element; 12 is the paper's 13th element for N = 80. [-]

    Returns
    -------
    Path or None
        ``fig19.png``, or None if the channels or the element are missing.
    """
    names = [f"track_{side}/element_grouser_sinkage_m" for side in TRACK_SIDES]
    if any(n not in result.channels or result[n].ndim != 2 or result[n].shape[1] <= element_index for n in names):
        return None
    t = result["time_s"]
    n_elements = result[names[0]].shape[1]
    fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for a, name, label in zip(ax, names, ("(a) left track", "(b) right track")):
        a.plot(t, 1e3 * result[name][:, element_index], "r-", lw=1, label="simulation")
        a.set_ylabel("grouser sinkage [mm]"); a.set_title(label); a.grid(alpha=0.3)
    ax[-1].set_xlabel("t [s]")
    ax[0].legend(fontsize=8)
    fig.suptitle(f"{title}\ngrouser sinkage of element {element_index + 1} of {n_elements} (paper Fig. 19)")
    fig.tight_layout()
    return figure_format.save(fig, out_dir, "fig19")


def belt_front_offset_m(result: Result) -> float:
    """Initial distance from the CoM to the front-most belt contact point along world x (0 if unknown). [m]"""
    names = [n for n in ("track_left/point_position_m", "track_right/point_position_m") if n in result.channels]
    if not names:
        return 0.0
    return float(max(np.nanmax(result[n][0, ..., 0]) for n in names) - result["chassis/position_m"][0, 0])


def plot_step_climb(result: Result, out_dir: str | Path, title: str, terrain, rolling_radius_m: float,
                    track_width_m: float, standard_gravity_m_per_s2: float,
                    figure_format: FigureFormat = FigureFormat()) -> Path:
    """Paper Fig. 21 panels in the IMU frame: (b) pitch rate, (c) pitch, (d) longitudinal acceleration.

    Panel (a) (a screenshot in the paper) is a side view of the CoM and IMU paths over the
    terrain profile. Pitch and pitch rate are about the vehicle's left axis (the IMU's x), positive
    = nose down, in deg and deg/s; the acceleration is the IMU's specific force along the
    vehicle's forward axis in g. The no-slip kinematic prediction is flat ground, where these are
    zero; what it predicts is *when* the step is reached: the dashed line marks the time at which
    the front-most belt point reaches the edge without slip (and panel (a) the no-slip CoM
    position at the end).

    Parameters
    ----------
    result : Result
    out_dir : str or Path
    title : str
    terrain : object
        Terrain with ``height`` (and ``edge_x_m`` for the step). [-]
    rolling_radius_m, track_width_m : float
        No-slip kinematics. [m]
    standard_gravity_m_per_s2 : float
        The unit g. [m/s^2]

    Returns
    -------
    Path
        ``fig21.png``.
    """
    t = result["time_s"]
    pos = result["chassis/position_m"]
    imu = result["imu/position_m"] if "imu/position_m" in result.channels else pos
    kin, t0 = kinematic_reference(result, rolling_radius_m, track_width_m)
    edge = getattr(terrain, "edge_x_m", None)
    reach = None
    if edge is not None:
        front = kin.x_m + belt_front_offset_m(result)
        hit = np.flatnonzero(front >= edge)
        reach = float(kin.time_s[hit[0]] + t0) if hit.size else None
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    a = ax[0, 0]
    xs_seen = [pos[:, 0].min(), imu[:, 0].min(), pos[:, 0].max(), imu[:, 0].max()] + ([edge] if edge is not None else [])
    lo, hi = min(xs_seen) - 0.5, max(xs_seen) + 0.5
    xs = np.linspace(lo, hi, 801)
    a.fill_between(xs, [terrain.height(float(x), float(pos[0, 1])) for x in xs], -0.05, color="0.8", label="terrain")
    a.plot(pos[:, 0], pos[:, 2], "r-", label="CoM (simulation)")
    a.plot(imu[:, 0], imu[:, 2], "m-", lw=0.8, label="IMU point (simulation)")
    a.plot(kin.x_m[-1], pos[0, 2], "kx", label="no-slip CoM x at the end")
    a.set_xlabel("x [m]"); a.set_ylabel("z [m]"); a.set_title("(a) side view"); a.set_aspect("equal", "datalim")
    a.legend(fontsize=8)
    panels = [(ax[0, 1], np.degrees(result["imu/angular_rate_rad_per_s"][:, 1]), "pitch rate [deg/s]", "(b) pitch rate"),
              (ax[1, 0], np.degrees(result["chassis/rpy_rad"][:, 1]), "pitch [deg]", "(c) pitch (positive = nose down)"),
              (ax[1, 1], result["imu/specific_force_m_per_s2"][:, 0] / standard_gravity_m_per_s2,
               "a_x [g]", "(d) longitudinal acceleration (specific force)")]
    for a, y, ylabel, ttl in panels:
        a.plot(t, y, "r-", lw=1, label="simulation")
        if reach is not None:
            a.axvline(reach, color="k", ls="--", lw=1, label="no-slip: belt front at the edge")
        a.set_xlabel("t [s]"); a.set_ylabel(ylabel); a.set_title(ttl); a.grid(alpha=0.3)
    ax[0, 1].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return figure_format.save(fig, out_dir, "fig21")


def plot_ruts(result: Result, out_dir: str | Path, figure_format: FigureFormat = FigureFormat()) -> Path | None:
    """The ruts a run on a soil with memory left (``terrain/*`` maps): a map of the permanent
    sinkage with the chassis path, and the surface height across the path half way along the
    loaded ground. None for a run without memory."""
    if "terrain/permanent_sinkage_m" not in result.channels or result["terrain/x_m"].size < 2:
        return None
    x, y, rut = result["terrain/x_m"], result["terrain/y_m"], result["terrain/permanent_sinkage_m"]
    height = result["terrain/height_m"]
    h = 0.5 * (x[1] - x[0])
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    image = a.imshow(np.where(result["terrain/max_soil_sinkage_m"] > 0.0, rut * 1e3, np.nan), origin="lower",
                     extent=(x[0] - h, x[-1] + h, y[0] - h, y[-1] + h), aspect="equal")
    path = result["chassis/position_m"]
    a.plot(path[:, 0], path[:, 1], "k--", lw=0.8, label="chassis path")
    a.set_xlabel("x [m]"); a.set_ylabel("y [m]"); a.set_title("permanent rut", fontsize=9); a.legend(fontsize=8)
    fig.colorbar(image, ax=a, label="rut depth [mm]")
    column = int(np.argmax((rut > 0.0).sum(axis=0) > 0) + 0.5 * np.count_nonzero((rut > 0.0).any(axis=0)))
    column = min(column, x.size - 1)
    b.plot(y, height[:, column] * 1e3, "k-", lw=1)
    b.set_xlabel("y [m]"); b.set_ylabel("surface height [mm]")
    b.set_title(f"surface across the ruts at x = {x[column]:.2f} m", fontsize=9); b.grid(alpha=0.3)
    fig.tight_layout()
    return figure_format.save(fig, Path(out_dir), "ruts")
