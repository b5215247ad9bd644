"""``bunker-exudyn export-fmu``: the reduced or the full model as an FMI 2.0 co-simulation FMU."""
from __future__ import annotations

import importlib.util

from bunker_exudyn.cli.common import UsageError, output_folder, path_arg
from bunker_exudyn.params.profiles import DEFAULT_PROFILE, MODEL_PROFILES
from bunker_exudyn.schema import InputError


def add_parser(sub) -> None:
    """``export-fmu --model reduced|full --out FILE.fmu [--terrain T] [--profile P]``."""
    e = sub.add_parser("export-fmu", help="export the reduced or the full model as an FMI 2.0 co-simulation FMU "
                                          "(needs: pip install 'bunker-exudyn[fmu]'; docs/controllers.md)")
    e.add_argument("--model", choices=("reduced", "full"), default="reduced", help="which model (default reduced)")
    e.add_argument("--out", required=True, type=path_arg("--out"), help="the .fmu file to write")
    e.add_argument("--terrain", default=None,
                   help="default of the FMU's terrain parameter (reduced: an identified parameter set, built-in "
                        "linoleum or sandy_loam_paper, or a TOML of `identify`; full: a terrain or soil name or TOML; "
                        "default linoleum)")
    e.add_argument("--profile", choices=MODEL_PROFILES, default=DEFAULT_PROFILE,
                   help=f"full model: default of the FMU's profile parameter (default {DEFAULT_PROFILE}; "
                        f"docs/modelling.md)")


def command(args) -> int:
    """Write the FMU; print where and what it needs at run time."""
    if importlib.util.find_spec("pythonfmu") is None:
        raise UsageError("export-fmu needs pythonfmu: pip install 'bunker-exudyn[fmu]'")
    output_folder("--out", args.out.parent)
    # pythonfmu is an optional extra: imported when used
    from bunker_exudyn.interfaces.fmu import FmuExportError, export_fmu
    try:
        path = export_fmu(args.model, args.out, args.terrain, args.profile)
    except FmuExportError as exc:
        raise UsageError(str(exc) if str(exc).startswith("--") else f"--out {exc}") from None
    except InputError as exc:
        raise UsageError(f"--terrain {exc}") from None
    print(f"wrote {path} ({args.model} model, FMI 2.0 co-simulation; runs where Python has bunker-exudyn installed)")
    return 0
