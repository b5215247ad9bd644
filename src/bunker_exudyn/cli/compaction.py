"""``bunker-exudyn compaction``: the soil compaction assessment of a run on deformable soil."""
from __future__ import annotations

import json
import sys

from bunker_exudyn.cli.common import UsageError, path_arg, number_in_range
from bunker_exudyn.studies.analysis.compaction import DEFAULT_CELL_M, DEFAULT_DEPTHS_M, DEFAULT_XI, run_assessment
from bunker_exudyn.studies.analysis.compaction.assessment import DEPTH_RANGE
from bunker_exudyn.studies.analysis.compaction.geotiff import Placement


def add_parser(sub) -> None:
    """``compaction RESULT.h5``: footprint, rut and soil stress at depth of a run on deformable soil."""
    c = sub.add_parser("compaction", help="soil compaction assessment of a run: plots and CSV in DIR, "
                                          "one JSON summary on stdout")
    c.add_argument("result", type=path_arg("RESULT"), help="result file of a run (DIR/result.h5)")
    c.add_argument("--out", required=True, type=path_arg("--out"), help="output directory")
    c.add_argument("--xi", type=number_in_range("--xi", 0.0, 20.0), default=DEFAULT_XI,
                   help=f"concentration factor (3 Boussinesq, 4 hard, 5 normal, 6 soft soil; default {DEFAULT_XI:g})")
    c.add_argument("--depths-m", nargs="+", type=number_in_range("--depths-m", DEPTH_RANGE.lo, DEPTH_RANGE.hi, closed=True),
                   default=list(DEFAULT_DEPTHS_M),
                   help="depths below the contact for the stress maps, 0.01 to 100 [m] (default 0.1 0.2 0.3 0.5)")
    c.add_argument("--precompression-kPa", dest="precompression_kPa", type=number_in_range("--precompression-kPa", 0.0, 1e5),
                   default=None, help="soil precompression stress for the risk maps [kPa] (default: no risk map)")
    c.add_argument("--cell-m", type=number_in_range("--cell-m", 0.0, 1.0), default=DEFAULT_CELL_M,
                   help=f"footprint ground cell [m] (default {DEFAULT_CELL_M:g})")
    c.add_argument("--previous", type=path_arg("--previous"), default=None, metavar="EARLIER.h5",
                   help="the pass before on the same ground: judge the risk against the precompression stress "
                        "raised by its stresses (needs --precompression-kPa)")
    c.add_argument("--every", type=number_in_range("--every", 1, 10**6, integer=True, closed=True), default=None,
                   help="evaluate the soil stress at every K-th sample (default: automatic per depth)")
    c.add_argument("--crs", default=None, metavar="CRS",
                   help="also write the maps as GeoTIFF layers in this projected CRS, e.g. EPSG:32632, or "
                        "'terrain': where the run's DEM terrain lies (needs the gis extra: pip install "
                        "'bunker-exudyn[gis]'; docs/compaction.md)")
    c.add_argument("--origin-en", nargs=2, type=number_in_range("--origin-en", -1e8, 1e8, closed=True), default=None,
                   metavar=("EASTING", "NORTHING"),
                   help="with --crs: the run's world origin in that CRS [m] (default 0 0)")
    c.add_argument("--x-azimuth-deg", type=number_in_range("--x-azimuth-deg", -360.0, 360.0, closed=True), default=0.0,
                   help="with --crs: direction of the run's world x axis, counter-clockwise from east [deg] "
                        "(default 0: x east, y north)")


def command(args) -> int:
    """Assess a result file, write plots and CSV into ``--out`` and print one JSON summary (exit 0)."""
    pc = None if args.precompression_kPa is None else 1e3 * args.precompression_kPa
    if args.crs is None and (args.origin_en is not None or args.x_azimuth_deg != 0.0):
        raise UsageError("--origin-en and --x-azimuth-deg place the GeoTIFF layers: give --crs too")
    placement = None
    if args.crs == "terrain":  # a run on a DEM terrain: its CRS and origin (read with the result)
        if args.origin_en is not None or args.x_azimuth_deg != 0.0:
            raise UsageError("--crs terrain: the run's terrain gives the origin and axes; drop --origin-en and "
                             "--x-azimuth-deg")
        placement = "terrain"
    elif args.crs is not None:
        easting, northing = args.origin_en or (0.0, 0.0)
        placement = Placement(args.crs, easting, northing, args.x_azimuth_deg)
        placement.checked_crs()  # no extra or a bad CRS: one line now, before the assessment runs
    summary = run_assessment(args.result, args.out, xi=args.xi, depths_m=args.depths_m, precompression_Pa=pc,
                             cell_m=args.cell_m, time_stride=args.every, previous_path=args.previous,
                             placement=placement)
    print(json.dumps(summary, indent=2))
    for line in summary["verdict"]:  # the verdict a reader looks for first, one line per depth
        print(f"compaction {line}", file=sys.stderr)
    return 0
