"""``bunker-exudyn rig``: the soil test rigs on the vehicle's own contact law."""
from __future__ import annotations

import dataclasses
import json

from bunker_exudyn.cli.common import Parser, UsageError, number_in_range
from bunker_exudyn.params.soils import SoilError, load_soil
from bunker_exudyn.studies.runs import rig as soil_rig
from bunker_exudyn.params.profiles import MODEL_PROFILES
from bunker_exudyn.params.vehicle import load_vehicle
from bunker_exudyn.studies.runs import rig_grouser, rig_memory
from bunker_exudyn.studies.runs.rig import DEFAULT_POINTS, MAX_PLATE_SIZE_M, MAX_POINTS, MIN_PLATE_SIZE_M


def add_parser(sub) -> None:
    """``rig plate-sinkage``, ``rig traction``, ``rig passes`` and ``rig grouser-thrust``: soil test rigs on
    the vehicle's contact code."""
    rig = sub.add_parser("rig", help="soil test rigs on the vehicle's contact law; one JSON object on stdout")
    rigs = rig.add_subparsers(dest="rig", required=True, parser_class=Parser)
    plate = rigs.add_parser("plate-sinkage", help="static sinkage of a rigid plate under a vertical load")
    traction = rigs.add_parser("traction", help="steady tractive effort, compaction resistance, drawbar pull at a slip")
    passes = rigs.add_parser("passes", help="soil with memory: a loaded track segment driven several times over the "
                                            "same line (sinkage, compaction resistance and rut per pass)")
    grouser = rigs.add_parser("grouser-thrust", help="thrust of a straight run of the belt's own elements, grousers and "
                                                     "all, at a slip, against Mohr-Coulomb and Bekker's closed form")
    grouser.add_argument("--soil", required=True, help="soil: a built-in name (data/soils) or a path to a soil TOML")
    grouser.add_argument("--load-N", dest="load_N", type=number_in_range("--load-N", 0.0, 1e6), default=883.0,
                         help="vertical load on the run [N] (default 883, half the robot's weight)")
    grouser.add_argument("--length-m", type=number_in_range("--length-m", 0.05, 5.0, closed=True), default=0.6,
                         help="length of the run [m], rounded to whole elements (default 0.6)")
    grouser.add_argument("--slip", type=number_in_range("--slip", 0.0, 1.0), default=1.0,
                         help="slip i in (0, 1] (default 1)")
    grouser.add_argument("--profile", choices=MODEL_PROFILES, default=MODEL_PROFILES[0],
                         help="model profile whose ground law the run uses (default authors: the face law)")
    grouser.add_argument("--elements", type=number_in_range("--elements", 20, 1000, integer=True, closed=True), default=76,
                         help="elements per track: the element length and grouser layout (default 76)")
    for q in (plate, traction, passes):
        q.add_argument("--soil", required=True, help="soil: a built-in name (data/soils) or a path to a soil TOML")
        q.add_argument("--load-N", dest="load_N", required=True, type=number_in_range("--load-N"), help="vertical load [N]")
        q.add_argument("--width-m", required=True,
                       type=number_in_range("--width-m", MIN_PLATE_SIZE_M, MAX_PLATE_SIZE_M, closed=True),
                       help="plate width [m]")
        q.add_argument("--length-m", required=True,
                       type=number_in_range("--length-m", MIN_PLATE_SIZE_M, MAX_PLATE_SIZE_M, closed=True),
                       help="plate (contact) length [m]; passes: the segment's flat part")
    for q in (plate, traction):
        q.add_argument("--points", type=number_in_range("--points", 2, MAX_POINTS, integer=True, closed=True),
                       default=DEFAULT_POINTS,
                       help=f"contact points along the length, edges included (default {DEFAULT_POINTS})")
    traction.add_argument("--slip", required=True, type=number_in_range("--slip", 0.0, 1.0, closed=True),
                          help="slip i = 1 - V/V_t in [0, 1]")
    plate.add_argument("--then-N", dest="then_N", nargs="+", type=number_in_range("--then-N"), default=None,
                       metavar="LOAD", help="soil with memory: after --load-N, press with each of these loads in "
                                            "turn (unload, reload, load beyond) and report the rut left [N]")
    passes.add_argument("--passes", type=number_in_range("--passes", 1, 20, integer=True, closed=True), default=2,
                        help="passes over the same line (default 2)")
    passes.add_argument("--travel-m", type=number_in_range("--travel-m", 0.0, 100.0), default=1.0,
                        help="travel per pass [m] (default 1)")
    passes.add_argument("--ramp-angle-deg", type=number_in_range("--ramp-angle-deg", 1.0, 60.0, closed=True), default=15.0,
                        help="angle of the segment's front and rear ramps [deg] (default 15)")
    passes.add_argument("--step-m", type=number_in_range("--step-m", 1e-4, 0.1, closed=True), default=0.005,
                        help="advance per rig step [m] (default 0.005)")


def command(args) -> int:
    """Run one soil test rig and print its result as one JSON object (exit 0)."""
    try:
        soil = load_soil(args.soil)
    except SoilError as exc:  # the message starts with the name or file given
        raise UsageError(f"--soil {exc}") from None
    try:
        if args.rig == "grouser-thrust":
            thrust = rig_grouser.grouser_thrust(soil, args.load_N, args.length_m, args.slip,
                                                load_vehicle().with_profile(args.profile), args.elements)
            print(json.dumps({"rig": "grouser_thrust", **dataclasses.asdict(thrust)}, indent=2))
            return 0
        if args.rig == "plate-sinkage" and args.then_N:
            result = rig_memory.plate_cycle(soil, (args.load_N, *args.then_N), args.width_m, args.length_m,
                                          points=args.points)
        elif args.rig == "plate-sinkage":
            result = soil_rig.plate_sinkage(soil, args.load_N, args.width_m, args.length_m, points=args.points)
        elif args.rig == "passes":
            result = rig_memory.track_passes(soil, args.load_N, args.width_m, args.length_m, passes=args.passes,
                                           travel_m=args.travel_m, ramp_angle_deg=args.ramp_angle_deg,
                                           step_m=args.step_m)
        else:
            result = soil_rig.traction_at_slip(soil, args.load_N, args.width_m, args.length_m, args.slip, points=args.points)
    except soil_rig.RigError as exc:  # e.g. a load the soil cannot carry: name the option
        raise UsageError(f"--{exc.argument.replace('_', '-')}: {exc.reason}") from None
    print(json.dumps(result.as_dict(), indent=2))
    return 0
