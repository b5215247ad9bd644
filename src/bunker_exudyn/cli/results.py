"""``bunker-exudyn plot``, ``export`` and ``animate``: everything made from a result file alone."""
from __future__ import annotations

import json

from bunker_exudyn.cli.common import UsageError, load_result, output_folder, path_arg, number_in_range
from bunker_exudyn.io.results import export_csv, export_mat
from bunker_exudyn.studies.views.animation import AnimationError, animate
from bunker_exudyn.studies.views.scene import SceneError, export_vtk_scene
from bunker_exudyn.studies.views.scene_render import render_scene_animation
from bunker_exudyn.studies.views.plots import FIGURE_FORMATS, FigureFormat
from bunker_exudyn.studies.runs.registry import figures_from_attributes, params_of, terrain_of


def _add_plot_parser(sub) -> None:
    """``plot RESULT.h5``: every figure the study would have made, from the file alone."""
    pl = sub.add_parser("plot", help="make every figure of a result.h5 from the file alone")
    pl.add_argument("result", type=path_arg("RESULT"), help="result.h5 of a run or of the stepping API's save()")
    pl.add_argument("--out", type=path_arg("--out"), default=None, help="output folder (default: the file's folder)")
    pl.add_argument("--format", choices=FIGURE_FORMATS, default="png", help="file format (default png)")
    pl.add_argument("--dpi", type=number_in_range("--dpi", 10, 1200, integer=True, closed=True), default=110,
                    help="resolution of raster output, 10-1200 (default 110)")


def _add_export_parser(sub) -> None:
    """``export RESULT.h5 --csv DIR | --mat FILE | --vtk DIR``."""
    ex = sub.add_parser("export", help="write a result.h5 as CSV files, a MATLAB file or a ParaView series")
    ex.add_argument("result", type=path_arg("RESULT"), help="result.h5")
    to = ex.add_mutually_exclusive_group(required=True)
    to.add_argument("--csv", type=path_arg("--csv"), metavar="DIR", help="folder for timeseries.csv and the per-element CSVs")
    to.add_argument("--mat", type=path_arg("--mat"), metavar="FILE", help="MATLAB .mat file to write")
    to.add_argument("--vtk", type=path_arg("--vtk"), metavar="DIR",
                    help="folder for the 3-D scene as a ParaView time series (open DIR/series.pvd): belt elements "
                         "with grousers, wheels, chassis, contact points and the terrain with its ruts")
    ex.add_argument("--every", type=number_in_range("--every", 1, 100000, integer=True, closed=True), default=None,
                    help="--csv: one row every K samples (default 1); --vtk: one frame every K samples (default "
                         "10: 10 frames per simulated second); not with --mat")


def cmd_export(args) -> int:
    """Export a result file; print what was written (and what a CSV cannot hold) as JSON."""
    if args.mat is not None and args.every is not None:
        raise UsageError("--every: applies to --csv and --vtk, not to --mat (the MAT file holds every sample)")
    result = load_result("RESULT", args.result)
    if args.csv is not None:
        output_folder("--csv", args.csv)
        print(json.dumps(export_csv(result, args.csv, args.every or 1), indent=2))
    elif args.vtk is not None:
        output_folder("--vtk", args.vtk)
        try:
            pvd = export_vtk_scene(result, args.vtk, params_of(result), terrain_of(result), args.every or 10)
        except SceneError as exc:
            raise UsageError(str(exc)) from None
        frames = len(range(0, len(result["time_s"]), args.every or 10))  # the samples export_vtk_scene wrote
        print(json.dumps({"files": [str(pvd)], "frames": frames}, indent=2))
    else:
        if args.mat.is_dir():
            raise UsageError(f"--mat {args.mat}: is a directory; give the .mat file to write")
        print(json.dumps({"files": [str(export_mat(result, args.mat))]}, indent=2))
    return 0


def _add_animate_parser(sub) -> None:
    """``animate RESULT.h5 --out FILE``."""
    an = sub.add_parser("animate", help="animate a result.h5 (side view following the vehicle, top view) as GIF or MP4")
    an.add_argument("result", type=path_arg("RESULT"), help="result.h5 of a run with element fields")
    an.add_argument("--out", required=True, type=path_arg("--out"), help="FILE.gif or FILE.mp4 (MP4 needs ffmpeg)")
    an.add_argument("--fps", type=number_in_range("--fps", 1, 60, closed=True), default=20.0, help="frames per second (1-60)")
    an.add_argument("--speed", type=number_in_range("--speed", 0.0, 100.0), default=1.0,
                    help="simulated seconds per second of video (default 1)")
    an.add_argument("--max-frames", type=number_in_range("--max-frames", 2, 5000, integer=True, closed=True), default=600,
                    help="frames at most (evenly thinned; default 600)")
    an.add_argument("--view", choices=("2d", "3d"), default="2d",
                    help="2d: side and top views (matplotlib); 3d: the rendered 3-D scene following the vehicle, "
                         "GIF only (needs the vtk extra: pip install 'bunker-exudyn[vtk]')")


def cmd_animate(args) -> int:
    """Write the animation of a result file; print the file as JSON."""
    result = load_result("RESULT", args.result)
    draw = render_scene_animation if args.view == "3d" else animate
    try:
        path = draw(result, args.out, params_of(result), terrain_of(result), args.fps, args.speed, args.max_frames)
    except (AnimationError, SceneError) as exc:
        raise UsageError(str(exc)) from None
    print(json.dumps({"animation": str(path)}))
    return 0


def cmd_plot(args) -> int:
    """Write the figures of a result file; print the files written as JSON."""
    result = load_result("RESULT", args.result)
    out = args.out if args.out is not None else args.result.parent
    output_folder("--out", out)
    files = figures_from_attributes(result, out, FigureFormat(args.format, args.dpi))
    print(json.dumps({"figures": [str(f) for f in files]}, indent=2))
    return 0


def add_parser(sub) -> None:
    """``plot``, ``export`` and ``animate``."""
    _add_plot_parser(sub)
    _add_export_parser(sub)
    _add_animate_parser(sub)
