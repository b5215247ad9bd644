"""The tiny sweep the CLI, checkpoint, signal and write-failure tests run: points (rest unless
said) of 0.02 s after 0.02 s of settling with 40 elements per track, one parameter varied."""
from __future__ import annotations

from typing import Sequence


def tiny_rest_sweep(path: str, values: Sequence[float], metrics: Sequence[str] = ("max_sinkage",),
                    study: str = "rest") -> str:
    """A sweep specification (TOML text) of ``study`` varying ``path`` (a vehicle parameter or a
    run option) over ``values``."""
    listed = ", ".join(f'"{m}"' for m in metrics)
    return (f"schema_version = 1\nmetrics = [{listed}]\n[base]\nstudy = \"{study}\"\nduration_s = 0.02\n"
            f"settle_s = 0.02\nelements = 40\n[[vary]]\npath = \"{path}\"\nvalues = [{', '.join(map(repr, values))}]\n")
