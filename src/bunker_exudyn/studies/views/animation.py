"""Animation of a run from its result file: a side view that follows the vehicle and a
top view of the whole path, the belts' contact points coloured by their ground pressure.

What the result stores and the animation draws (no solve is repeated):

* both belts as the ground-face contact points of every element, ``track_{side}/point_position_m``
  (world), coloured by ``track_{side}/point_pressure_Pa`` (a run with element fields, the
  default of studies);
* the wheels as circles of their radius (vehicle parameters) at ``track_{side}/wheel_position_m``
  (older files without wheel positions are drawn without wheels);
* the chassis as a line through its centre of mass ``chassis/position_m`` at its pitch
  (``chassis/rpy_rad``), as long as the belts (not the CAD shape);
* the terrain's surface height along the side view (a library terrain, by name), else the
  ground line z = 0.

Files: GIF (Pillow, always available) or MP4 (needs ffmpeg on the PATH).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from bunker_exudyn.io.results import Result
from bunker_exudyn.model.track_geometry import WHEEL_NAMES, wheel_parameters
from bunker_exudyn.params.vehicle import TRACK_SIDES
from bunker_exudyn.schema import InputError
from bunker_exudyn.io.safe_files import atomic_target



class AnimationError(InputError):
    """A result that cannot be animated, or an output the machine cannot write; one line."""


def frame_indices(time_s: np.ndarray, fps: float, speed: float, max_frames: int) -> np.ndarray:
    """Sample indices of the frames: one every ``speed / fps`` seconds of simulated time (speed
    = simulated seconds per second of video), at most ``max_frames`` (evenly thinned)."""
    t = np.asarray(time_s)
    wanted = np.arange(t[0], t[-1] + 1e-9, speed / fps)
    indices = np.unique(np.clip(np.searchsorted(t, wanted), 0, len(t) - 1))
    if len(indices) > max_frames:
        indices = indices[np.linspace(0, len(indices) - 1, max_frames).round().astype(int)]
    return indices


def animate(result: Result, out_path: str | Path, params, terrain=None, fps: float = 20.0, speed: float = 1.0,
            max_frames: int = 600) -> Path:
    """Write the animation of ``result`` to ``out_path`` (``.gif`` or ``.mp4``); returns the path.

    Raises :class:`AnimationError` when the result has no belt point channels or the format
    cannot be written here.
    """
    out = Path(out_path)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise AnimationError(f"{out}: the animation is written as .gif or .mp4")
    if suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise AnimationError(f"{out}: MP4 needs ffmpeg on the PATH (not found); write a .gif instead")
    needed = [f"track_{side}/point_position_m" for side in TRACK_SIDES] + ["chassis/position_m", "chassis/rpy_rad"]
    missing = [name for name in needed if name not in result.channels]
    if missing:
        raise AnimationError(f"the result has no channel {missing[0]} (a run recorded without element fields?)")
    t = result["time_s"]
    frames = frame_indices(t, fps, speed, max_frames)
    points = {side: result[f"track_{side}/point_position_m"] for side in TRACK_SIDES}
    pressure = {side: result.channels.get(f"track_{side}/point_pressure_Pa") for side in TRACK_SIDES}
    wheels = {side: result.channels.get(f"track_{side}/wheel_position_m") for side in TRACK_SIDES}
    radii = [wheel_parameters(params, name).radius_m for name in WHEEL_NAMES]
    com, rpy = result["chassis/position_m"], result["chassis/rpy_rad"]
    loaded = np.concatenate([np.ravel(p[frames]) for p in pressure.values() if p is not None] or [np.zeros(1)])
    vmax = max(float(np.nanpercentile(loaded, 99)) if np.any(np.isfinite(loaded)) else 1.0, 1.0)

    fig, (side_ax, top_ax) = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={"width_ratios": [1.3, 1]})
    xy = com[:, :2]
    margin = 1.0
    top_ax.set_xlim(xy[:, 0].min() - margin, xy[:, 0].max() + margin)
    top_ax.set_ylim(xy[:, 1].min() - margin, xy[:, 1].max() + margin)
    top_ax.set_aspect("equal")
    top_ax.set_xlabel("x [m] (world)")
    top_ax.set_ylabel("y [m]")
    top_ax.set_title("top view")
    path_line, = top_ax.plot([], [], "k-", lw=0.8)
    top_points = top_ax.scatter([], [], s=2, c=[], cmap="viridis", vmin=0.0, vmax=vmax)
    side_ax.set_xlabel("along the heading [m] (follows the vehicle)")
    side_ax.set_ylabel("z [m]")
    side_ax.set_aspect("equal")
    side_points = side_ax.scatter([], [], s=4, c=[], cmap="viridis", vmin=0.0, vmax=vmax)
    ground_line, = side_ax.plot([], [], color="saddlebrown", lw=1.5)
    chassis_line, = side_ax.plot([], [], "k-", lw=3)
    circles = [side_ax.add_patch(Circle((0.0, 0.0), r, fill=False, color="0.3", lw=1, visible=wheels["left"] is not None))
               for r in radii * 2]
    fig.colorbar(side_points, ax=[side_ax, top_ax], label="contact pressure [Pa]", shrink=0.8)
    title = fig.suptitle("")

    def draw(k: int):
        i = frames[k]
        heading = np.array([np.cos(rpy[i, 2]), np.sin(rpy[i, 2])])
        origin = com[i]
        side_xy, side_c, top_xy, top_c = [], [], [], []
        for side in TRACK_SIDES:
            pts = points[side][i].reshape(-1, 3)
            c = pressure[side][i].reshape(-1) if pressure[side] is not None else np.zeros(len(pts))
            keep = np.all(np.isfinite(pts), axis=1)
            pts, c = pts[keep], np.nan_to_num(c[keep])
            side_xy.append(np.column_stack([(pts[:, :2] - origin[:2]) @ heading, pts[:, 2]]))
            top_xy.append(pts[:, :2])
            side_c.append(c)
            top_c.append(c)
        side_points.set_offsets(np.concatenate(side_xy))
        side_points.set_array(np.concatenate(side_c))
        top_points.set_offsets(np.concatenate(top_xy))
        top_points.set_array(np.concatenate(top_c))
        path_line.set_data(xy[:i + 1, 0], xy[:i + 1, 1])
        s = np.linspace(-0.9, 0.9, 60)
        ground = np.array([terrain.height(*(origin[:2] + d * heading)) for d in s]) if terrain is not None else 0 * s
        ground_line.set_data(s, ground)
        if wheels["left"] is not None:
            centres = np.concatenate([wheels[side][i] for side in TRACK_SIDES])
            for circle, centre in zip(circles, centres):
                circle.center = (float((centre[:2] - origin[:2]) @ heading), float(centre[2]))
        along = np.concatenate(side_xy)[:, 0]
        ends = np.array([along.min(), along.max()]) if along.size else np.zeros(2)
        # nose up is a negative pitch (REP 103): z rises along the heading by -tan(pitch)
        chassis_line.set_data(ends, origin[2] - np.tan(rpy[i, 1]) * ends)
        side_ax.set_xlim(-0.9, 0.9)
        side_ax.set_ylim(origin[2] - 0.45, origin[2] + 0.3)
        title.set_text(f"{result.attributes.get('study', 'run')} on {result.attributes.get('terrain', '?')}"
                       f"   t = {t[i]:6.2f} s")
        return side_points, top_points, path_line, ground_line, chassis_line, *circles

    movie = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = animation.PillowWriter(fps=fps) if suffix == ".gif" else animation.FFMpegWriter(fps=fps)
    with atomic_target(out) as temporary:  # the writers take the format from the writer, not the name
        movie.save(str(temporary), writer=writer, dpi=80)
    plt.close(fig)
    return out
