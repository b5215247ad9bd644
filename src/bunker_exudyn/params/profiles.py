"""Model profiles: named sets of vehicle-parameter overrides that choose the model's laws.

``authors`` is the authors' model as the paper's studies ran it (the vehicle file as it is);
``physical`` replaces the numerical choices of the authors' model that set the drive's energy
(belt damping, the sprocket's grip, the wheels' point contact) by laws with a physical source
(docs/modelling.md). A profile is data: ``data/profiles/<name>.toml`` holds its overrides, each
``{ value = ..., source = "..." }`` under ``[overrides]`` with the dotted parameter path as key,
so that a profile is applied like ``--set`` and a result's ``vehicle_parameter_overrides`` list
what it changed. User overrides apply on top of the profile.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from bunker_exudyn.schema import InputError, read_input

#: The built-in profiles; the first is the default of every run.
MODEL_PROFILES: tuple[str, ...] = ("authors", "physical")
DEFAULT_PROFILE = MODEL_PROFILES[0]
SCHEMA_VERSION = 1


class ProfileError(InputError):
    """An unknown profile name or a broken profile file (one line naming it)."""


@dataclass(frozen=True)
class ModelProfile:
    """A model profile: its name, description and the parameter overrides it applies.

    Attributes
    ----------
    name : str
    description : str
    overrides : dict
        Dotted parameter path -> value (as ``--set`` gives them).
    sources : dict
        Dotted parameter path -> where the value comes from.
    solver : dict
        Solver settings the profile's laws need (``[solver]``, fields of
        :class:`~bunker_exudyn.simulation.solver.SolverSettings`); run options given explicitly
        win.
    """

    name: str
    description: str
    overrides: dict[str, Any]
    sources: dict[str, str]
    solver: dict[str, Any] = field(default_factory=dict)


def profile_path(name: str) -> Path:
    """File of the built-in profile ``name``."""
    return Path(str(resources.files("bunker_exudyn.data") / "profiles" / f"{name}.toml"))


def check_profile_name(name: Any) -> str:
    """``name`` if it is a built-in profile, else ProfileError naming the allowed ones."""
    if not isinstance(name, str) or name not in MODEL_PROFILES:
        shown = name if isinstance(name, str) and len(name) <= 40 else type(name).__name__
        raise ProfileError(f"model profile {shown!r} is not one of {', '.join(MODEL_PROFILES)}")
    return name


def load_profile(name: str) -> ModelProfile:
    """The built-in profile ``name`` (one of :data:`MODEL_PROFILES`)."""
    path = profile_path(check_profile_name(name))
    try:
        data = tomllib.loads(read_input(path, binary=True).decode("utf-8"))
    except (OSError, ValueError, RecursionError) as exc:
        raise ProfileError(f"{path}: cannot read the profile ({type(exc).__name__})") from None
    if data.get("schema_version") != SCHEMA_VERSION or data.get("name") != name:
        raise ProfileError(f"{path}: schema_version must be {SCHEMA_VERSION} and name {name!r}")
    table = data.get("overrides", {})
    if not isinstance(table, dict):
        raise ProfileError(f"{path}: [overrides] must be a table")
    overrides, sources = {}, {}
    for key, leaf in table.items():
        if not (isinstance(leaf, dict) and set(leaf) == {"value", "source"} and isinstance(leaf["source"], str)
                and leaf["source"].strip()):
            raise ProfileError(f"{path}: overrides.{key!r} must be {{ value = ..., source = \"...\" }}")
        overrides[key], sources[key] = leaf["value"], leaf["source"]
    solver = data.get("solver", {})
    if not isinstance(solver, dict) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                               for v in solver.values()):
        raise ProfileError(f"{path}: [solver] must be a table of numbers")
    return ModelProfile(name=name, description=str(data.get("description", "")), overrides=overrides,
                        sources=sources, solver=dict(solver))
