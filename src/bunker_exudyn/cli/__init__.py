"""The ``bunker-exudyn`` command: one module per subcommand (``cli/run.py``, ``cli/validation.py``,
``cli/results.py``, ``cli/identify.py``, ``cli/rig.py``, ``cli/sweep.py``, ``cli/compaction.py``, ``cli/field.py``,
``cli/fmu.py``),
each with ``add_parser(sub)`` and its command functions; ``cli/common.py`` holds what they share.

Bad input gets one line naming the file, field and allowed range, and exit code 2; a run that
diverges keeps its results, prints its status and exits 1; SIGINT/SIGTERM exit 130/143 with the
results so far. ``--debug`` shows tracebacks.
"""
from __future__ import annotations

import argparse
import sys
import warnings

import bunker_exudyn
from bunker_exudyn.cli import compaction, field, fmu, identify, results, rig, run, sweep, validation
from bunker_exudyn.cli.common import (
    EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERNAL, EXIT_WRITE_FAILED, Parser, UsageError, progress_printer,
    warning_line)
from bunker_exudyn.io.rescue import ResultsLost
from bunker_exudyn.schema import InputError, memory_budget_bytes, one_line
from bunker_exudyn.simulation.stopping import Terminated

__all__ = ["main", "build_parser", "UsageError", "EXIT_BAD_INPUT", "EXIT_DIVERGED", "EXIT_INTERNAL",
           "progress_printer"]

_SUBCOMMAND_MODULES = (validation, results, identify, rig, sweep, compaction, field, fmu)
#: Subcommand -> the function that runs it.
COMMANDS = {"run": run.command, "report": validation.cmd_report, "validate": validation.cmd_validate,
            "rig": rig.command, "sweep": sweep.command, "compaction": compaction.command, "field": field.command,
            "identify": identify.command, "plot": results.cmd_plot, "export": results.cmd_export,
            "animate": results.cmd_animate, "export-fmu": fmu.command}


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="bunker-exudyn", description="AgileX BUNKER PRO multibody simulation on Exudyn")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.add_argument("--version", action="version", version=f"bunker-exudyn {bunker_exudyn.__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    run.add_parser(sub)
    for module in _SUBCOMMAND_MODULES:
        module.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    debug = "--debug" in argv
    previous_format, warnings.formatwarning = warnings.formatwarning, warning_line
    try:
        return _dispatch(argv, debug)
    finally:
        warnings.formatwarning = previous_format


def _dispatch(argv: list[str], debug: bool) -> int:
    try:
        args = build_parser().parse_args(argv)
        memory_budget_bytes()  # a bad BUNKER_EXUDYN_MEMORY_BUDGET_GB is bad input, before anything runs
        return COMMANDS[args.command](args)
    except InputError as exc:  # every reader's bad-input error (bunker_exudyn.schema), UsageError included
        if debug:
            raise
        print(f"error: {one_line(exc) or type(exc).__name__}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ResultsLost as exc:  # a write failed everywhere (validate); run and tracking say so themselves
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    except Terminated:  # SIGTERM in work that keeps its results on an exception (a sweep)
        print("terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # an internal error: say so in one line, never a traceback
        if debug:
            raise
        print(f"internal error: {type(exc).__name__}: {one_line(exc)[:300]} "
              f"(rerun with --debug for a traceback)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
