"""``bunker-exudyn field``: compaction at field scale (docs/compaction.md, field scale).

``field library`` computes footprints with the full model (one run per soil, speed and turn rate;
on Dask with ``--scheduler``); ``field assess`` stamps them along a day's traffic (GNSS log or
coverage plan) over a DEM and soil map and writes GeoTIFF layers, a summary and an HTML report.
"""
from __future__ import annotations

import contextlib
import json
import sys

from bunker_exudyn.cli.common import UsageError, add_run_options, number_in_range, output_folder, path_arg
from bunker_exudyn.model.vehicle import DEFAULT_ELEMENTS_PER_TRACK
from bunker_exudyn.params.profiles import DEFAULT_PROFILE
from bunker_exudyn.simulation.options import RUN_OPTION_FIELDS
from bunker_exudyn.studies.analysis.compaction.assessment import DEPTH_RANGE
from bunker_exudyn.studies.analysis.field_scale.footprints import DEFAULT_RUN_S, FootprintLibrary, FootprintSpec, OnDemand


@contextlib.contextmanager
def _client(address: str | None):
    """A Dask client of the scheduler at ``address`` while the block runs (None: none)."""
    if not address:
        yield None
        return
    from dask.distributed import Client
    with Client(address) as client:
        yield client


def add_parser(sub) -> None:
    """``field library`` and ``field assess``."""
    f = sub.add_parser("field", help="compaction at field scale: footprint library, and the assessment of a day's "
                                     "traffic over a DEM and soil map")
    fs = f.add_subparsers(dest="field_command", required=True, parser_class=type(f))
    lib = fs.add_parser("library", help="compute footprints with the full model (one run each)")
    lib.add_argument("--out", required=True, type=path_arg("--out"), help="library folder")
    lib.add_argument("--soil", required=True, nargs="+", help="soils (built-in names or soil TOML paths)")
    lib.add_argument("--speeds-m-per-s", nargs="+", type=number_in_range("--speeds-m-per-s", 0.0, 1.5, closed=True),
                     default=[1.0], help="commanded forward speeds, 0 to 1.5 [m/s] (default 1)")
    lib.add_argument("--turn-rates-rad-per-s", nargs="+", default=[0.0],
                     type=number_in_range("--turn-rates-rad-per-s", -2.0, 2.0, closed=True),
                     help="commanded yaw rates, -2 to 2 [rad/s] (default 0; a headland turn of radius R at V: V/R)")
    lib.add_argument("--slopes-deg", nargs="+", default=[0.0], type=number_in_range("--slopes-deg", -20.0, 20.0, closed=True),
                     help="ground slopes along the direction of travel, -20 to 20, positive uphill [deg] (default 0)")
    add_run_options(lib, ("profile", "elements"))  # declared once (simulation/options.py), as run's
    lib.add_argument("--duration-s", type=number_in_range("--duration-s", 2.0, 60.0, closed=True), default=DEFAULT_RUN_S,
                     help=f"simulated time of each run, 2 to 60 [s] (default {DEFAULT_RUN_S:g})")
    lib.add_argument("--scheduler", default=None, metavar="ADDRESS",
                     help="a Dask scheduler address: compute the footprints on its workers")
    a = fs.add_parser("assess", help="stamp the library's footprints along the traffic over the field")
    a.add_argument("--dem", required=True, type=path_arg("--dem"), help="the field's DEM, a GeoTIFF (its grid and "
                                                                        "CRS are the outputs')")
    a.add_argument("--soil", default=None, help="one soil for the whole field (built-in name or soil TOML)")
    a.add_argument("--precompression-kPa", dest="precompression_kPa", default=None,
                   type=number_in_range("--precompression-kPa", 1.0, 1e4, closed=True),
                   help="with --soil: its precompression stress, 1 to 10000 [kPa]")
    a.add_argument("--soil-classes", type=path_arg("--soil-classes"), default=None, metavar="TABLE.toml",
                   help="soil class table: class code -> soil, precompression stress, compression law")
    a.add_argument("--soil-raster", type=path_arg("--soil-raster"), default=None, metavar="CLASSES.tif",
                   help="with --soil-classes: the class raster (nodata or unknown codes: outside the field)")
    a.add_argument("--precompression-raster", type=path_arg("--precompression-raster"), default=None,
                   metavar="KPA.tif", help="precompression stress per cell [kPa] (replaces the classes' values)")
    a.add_argument("--traffic", type=path_arg("--traffic"), default=None, metavar="LOG.csv|LOG.gpx",
                   help="GNSS log: CSV (time and lat/lon or easting_m/northing_m) or GPX")
    a.add_argument("--coverage-width-m", type=number_in_range("--coverage-width-m", 0.0, 100.0), default=None,
                   help="instead of a log: a coverage plan over the field's extent at this working width [m]")
    a.add_argument("--coverage-azimuth-deg", type=number_in_range("--coverage-azimuth-deg", -360.0, 360.0, closed=True),
                   default=0.0, help="direction of the plan's passes, counter-clockwise from east [deg] (default 0)")
    a.add_argument("--coverage-speed-m-per-s", type=number_in_range("--coverage-speed-m-per-s", 0.0, 1.5),
                   default=1.0, help="speed of the plan's passes [m/s] (default 1; turns at half)")
    a.add_argument("--drive", choices=("plan", "reduced"), default="plan",
                   help="coverage plan: stamp it as planned (default), or as the reduced model drives it with pure "
                        "pursuit (slip, cut corners, the heading it takes; about 80 x faster than real time)")
    a.add_argument("--reduced-params", default=None,
                   help="--drive reduced: a built-in reduced set (data/reduced) or a TOML from `bunker-exudyn "
                        "identify` (default sandy_loam_paper)")
    a.add_argument("--library", required=True, type=path_arg("--library"), help="footprint library folder")
    a.add_argument("--build-missing", action="store_true",
                   help="first compute the footprints the traffic needs and the library lacks (its speeds, yaw "
                        "rates and slopes to 0.25 m/s, 0.25 rad/s and 5 deg; one full-model run each, about 45-100 s)")
    a.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="with --build-missing: compute them on this Dask scheduler's workers")
    add_run_options(a, ("profile", "elements"), help={
        "profile": f"with --build-missing: the model profile of the footprints to use and build "
                   f"({', '.join(RUN_OPTION_FIELDS['profile'].choices)}; default {DEFAULT_PROFILE})",
        "elements": f"with --build-missing: belt elements per track of the footprints, "
                    f"{RUN_OPTION_FIELDS['elements'].allowed.text()} (default {DEFAULT_ELEMENTS_PER_TRACK})"})
    a.set_defaults(profile=None, elements=None)  # given only with --build-missing (refused otherwise)
    a.add_argument("--depths-m", nargs="+", default=[0.1, 0.3],
                   type=number_in_range("--depths-m", DEPTH_RANGE.lo, 2.0, closed=True),
                   help="depths of the stress and density layers, 0.01 to 2 [m] (default 0.1 0.3)")
    a.add_argument("--out", required=True, type=path_arg("--out"), help="output directory")


def command(args) -> int:
    """Run ``field library`` or ``field assess``; print one JSON summary (exit 0)."""
    output_folder("--out", args.out)
    if args.field_command == "library":
        return _library(args)
    return _assess(args)


def _library(args) -> int:
    from bunker_exudyn.studies.analysis.field_scale.footprints import build_library
    specs = [FootprintSpec(soil, v, w, args.profile, args.elements, slope) for soil in args.soil
             for v in args.speeds_m_per_s for w in args.turn_rates_rad_per_s for slope in args.slopes_deg]
    with _client(args.scheduler) as client:
        paths = build_library(specs, args.out, client=client, duration_s=args.duration_s)
    print(json.dumps({"library": str(args.out), "entries": [str(p) for p in paths]}, indent=2))
    return 0


def _given(**values):
    """The ``values`` given (not None): the rest keep their declared defaults."""
    return {name: value for name, value in values.items() if value is not None}


def _assess(args) -> int:
    from bunker_exudyn.params.field_soils import SoilClassTable
    from bunker_exudyn.studies.analysis.field_scale.assessment import assess_field, dem_frame, field_extent, write_field_outputs
    from bunker_exudyn.studies.analysis.field_scale.traffic import coverage_plan, drive_with_reduced_model, read_traffic
    if (args.soil is None) == (args.soil_classes is None):
        raise UsageError("give the field's soil: --soil NAME --precompression-kPa P, or --soil-classes TABLE.toml")
    if args.soil is not None and args.precompression_kPa is None:
        raise UsageError("--soil needs --precompression-kPa (the soil's precompression stress)")
    if args.soil_raster is not None and args.soil_classes is None:
        raise UsageError("--soil-raster needs --soil-classes (what its codes mean)")
    if (args.traffic is None) == (args.coverage_width_m is None):
        raise UsageError("give the traffic: --traffic LOG.csv|LOG.gpx, or --coverage-width-m W")
    if args.traffic is not None and (args.drive != "plan" or args.reduced_params is not None):
        raise UsageError("--drive and --reduced-params apply to a coverage plan; a GNSS log is the driven path")
    soils = (SoilClassTable.single(args.soil, args.precompression_kPa) if args.soil is not None
             else SoilClassTable.load(args.soil_classes))
    if args.build_missing:
        args.library.mkdir(parents=True, exist_ok=True)
    elif args.scheduler or args.profile or args.elements:
        raise UsageError("--scheduler, --profile and --elements go with --build-missing (they say how missing "
                         "footprints are computed)")
    library = FootprintLibrary(tuple(), str(args.library)) if args.build_missing else FootprintLibrary.load(args.library)
    crs, origin_en = dem_frame(args.dem)
    if args.traffic is not None:
        traffic = read_traffic(args.traffic, crs, origin_en)
    else:
        traffic = coverage_plan(field_extent(args.dem), args.coverage_width_m, args.coverage_speed_m_per_s,
                                args.coverage_azimuth_deg)
        if args.drive == "reduced":
            traffic = drive_with_reduced_model(traffic, args.reduced_params or "sandy_loam_paper",
                                               args.coverage_speed_m_per_s)
    with _client(args.scheduler) as client:
        assessment = assess_field(args.dem, soils, traffic, library, soil_raster=args.soil_raster,
                                  precompression_raster=args.precompression_raster, depths_m=tuple(args.depths_m),
                                  on_demand=OnDemand(**_given(profile=args.profile, elements=args.elements),
                                                     client=client)
                                  if args.build_missing else None)
    write_field_outputs(assessment, args.out)
    for warning in assessment.summary["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    for d in assessment.summary["depths"]:
        share = d["risk_share"]
        print(f"field compaction at {d['depth_m']:g} m: high risk on {100 * share['high']:.2f} % of the field, "
              f"moderate {100 * share['moderate']:.2f} %, compacted {100 * d['compacted_share']:.2f} %",
              file=sys.stderr)
    print(json.dumps(assessment.summary, indent=2))
    return 0
