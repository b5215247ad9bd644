"""The soils of a field (issue 33): a class raster's codes mapped to soil files, each with its
precompression stress and the parameters of its compression law.

A soil class table is a TOML file::

    [source]
    compression = "where the compression parameters come from"

    [classes.1]
    soil = "sandy_loam_paper_plastic"     # a built-in soil or a soil TOML path
    precompression_kPa = 60               # the soil's precompression stress
    [classes.1.compression]               # optional: O'Sullivan and Robertson (1996)
    N = 1.9392                            # specific volume of the VCL at 1 kPa [-]
    lambda = 0.06037                      # slope of the VCL [-]
    kappa = 0.00608                       # slope of the recompression line [-]
    kappa2 = 0.01916                      # slope of the steeper compression line [-]
    m = 1.3                               # yield line offset in ln(stress) [-]
    particle_density_kg_per_m3 = 2670

Class codes are integers >= 1; a cell whose code is not in the table, or 0, or the raster's
nodata, lies outside the field. Without a class raster the field is one soil
(:meth:`SoilClassTable.single`).

The default compression parameters (:data:`DEFAULT_COMPRESSION`) are the worked example of the
law in the R package soilphysics (``soilDeformation``; da Silva and de Lima), an agricultural
topsoil of O'Sullivan and Robertson's kind, not a measurement of any library soil: put your own
soil's (from confined compression tests) in the table.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from bunker_exudyn.params.soils import Soil, SoilError, load_soil
from bunker_exudyn.schema import InputError, Range, checked_number, read_utf8


class FieldSoilError(InputError):
    """A soil class table that cannot be used; one line naming the file and key."""


def _fail(origin: str, key: str | None, message: str) -> FieldSoilError:
    return FieldSoilError(f"{origin}: {'key ' + repr(key) + ': ' if key else ''}{message}")


#: Allowed values of the compression law's parameters.
COMPRESSION_RANGES: dict[str, Range] = {
    "N": Range(1.0, 5.0, unit="-"),
    "lambda": Range(0.0, 1.0, lo_open=True, unit="-"),
    "kappa": Range(0.0, 1.0, lo_open=True, unit="-"),
    "kappa2": Range(0.0, 1.0, lo_open=True, unit="-"),
    "m": Range(0.0, 10.0, unit="-"),
    "particle_density_kg_per_m3": Range(1000.0, 5000.0, unit="kg/m^3"),
}
PRECOMPRESSION_RANGE_KPA = Range(1.0, 10000.0, unit="kPa")


@dataclass(frozen=True)
class CompressionParameters:
    """O'Sullivan and Robertson (1996) compression law
    (:mod:`bunker_exudyn.physics.soil_compression`): N, lambda, kappa, kappa_2, m [-] and the
    particle density rho_s [kg/m^3]."""

    N: float
    lam: float
    kap: float
    kap2: float
    m: float
    particle_density_kg_per_m3: float

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], origin: str, key: str) -> "CompressionParameters":
        unknown = sorted(set(data) - set(COMPRESSION_RANGES))
        if unknown:
            raise _fail(origin, f"{key}.{unknown[0]}", f"unknown (allowed: {', '.join(COMPRESSION_RANGES)})")
        base = {"N": DEFAULT_COMPRESSION.N, "lambda": DEFAULT_COMPRESSION.lam, "kappa": DEFAULT_COMPRESSION.kap,
                "kappa2": DEFAULT_COMPRESSION.kap2, "m": DEFAULT_COMPRESSION.m,
                "particle_density_kg_per_m3": DEFAULT_COMPRESSION.particle_density_kg_per_m3}
        values = {}
        for name, allowed in COMPRESSION_RANGES.items():
            try:
                values[name] = checked_number(data.get(name, base[name]), allowed)
            except ValueError as exc:
                raise _fail(origin, f"{key}.{name}", str(exc)) from None
        if not values["lambda"] > values["kappa"]:
            raise _fail(origin, f"{key}.lambda", "must exceed kappa (the VCL is steeper than the recompression line)")
        if values["m"] > 0 and not values["lambda"] > values["kappa2"] > values["kappa"]:
            raise _fail(origin, f"{key}.kappa2", "must lie between kappa and lambda when m > 0")
        return cls(values["N"], values["lambda"], values["kappa"], values["kappa2"], values["m"],
                   values["particle_density_kg_per_m3"])


#: soilphysics' worked example of the law (module text).
DEFAULT_COMPRESSION = CompressionParameters(N=1.9392, lam=0.06037, kap=0.00608, kap2=0.01916, m=1.3,
                                            particle_density_kg_per_m3=2670.0)
DEFAULT_COMPRESSION_SOURCE = ("O'Sullivan and Robertson, Soil Till. Res. 39 (1996) 161-173, law; values: the worked "
                              "example of soilDeformation in the R package soilphysics (da Silva and de Lima)")


@dataclass(frozen=True)
class SoilClass:
    """One class of the field's soil map."""

    code: int
    soil: Soil
    soil_name: str
    precompression_Pa: float
    compression: CompressionParameters


@dataclass(frozen=True)
class SoilClassTable:
    """Class code -> :class:`SoilClass`; ``origin`` names the file (or the single soil)."""

    classes: dict[int, SoilClass]
    origin: str
    source: str = DEFAULT_COMPRESSION_SOURCE

    @classmethod
    def single(cls, soil: str, precompression_kPa: float,
               compression: CompressionParameters = DEFAULT_COMPRESSION) -> "SoilClassTable":
        """A field of one soil (class 1)."""
        origin = f"soil {soil}"
        try:
            kpa = checked_number(precompression_kPa, PRECOMPRESSION_RANGE_KPA)
        except ValueError as exc:
            raise FieldSoilError(f"precompression stress: {exc}") from None
        return cls({1: SoilClass(1, _load(soil, origin, "soil"), soil, 1000.0 * kpa, compression)}, origin)

    @classmethod
    def load(cls, path: str | Path) -> "SoilClassTable":
        """Read and check a table (module text)."""
        origin = str(path)
        text = read_utf8(Path(path), origin, "soil class table", _fail)
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise _fail(origin, None, f"invalid TOML ({exc})") from None
        unknown = sorted(set(data) - {"classes", "source"})
        if unknown:
            raise _fail(origin, unknown[0], "unknown (allowed: classes, source)")
        raw = data.get("classes")
        if not isinstance(raw, dict) or not raw:
            raise _fail(origin, "classes", "needs at least one [classes.CODE] table")
        classes = {}
        for code_text, entry in raw.items():
            key = f"classes.{code_text}"
            try:
                code = int(code_text)
            except ValueError:
                code = 0
            if code < 1:
                raise _fail(origin, key, "a class code must be an integer >= 1")
            if not isinstance(entry, dict):
                raise _fail(origin, key, "must be a table")
            extra = sorted(set(entry) - {"soil", "precompression_kPa", "compression"})
            if extra:
                raise _fail(origin, f"{key}.{extra[0]}", "unknown (allowed: soil, precompression_kPa, compression)")
            if not isinstance(entry.get("soil"), str):
                raise _fail(origin, f"{key}.soil", "must name a built-in soil or a soil TOML")
            try:
                kpa = checked_number(entry.get("precompression_kPa"), PRECOMPRESSION_RANGE_KPA)
            except ValueError as exc:
                raise _fail(origin, f"{key}.precompression_kPa", str(exc)) from None
            soil_ref = entry["soil"]
            if not Path(soil_ref).is_absolute() and ("/" in soil_ref or soil_ref.endswith(".toml")):
                soil_ref = str(Path(path).parent / soil_ref)
            compression = entry.get("compression", {})
            if not isinstance(compression, dict):
                raise _fail(origin, f"{key}.compression", "must be a table")
            classes[code] = SoilClass(code, _load(soil_ref, origin, f"{key}.soil"), entry["soil"], 1000.0 * kpa,
                                      CompressionParameters.from_mapping(compression, origin, f"{key}.compression"))
        source = data.get("source", {})
        text_source = source.get("compression") if isinstance(source, dict) else None
        return cls(classes, origin, str(text_source) if text_source else DEFAULT_COMPRESSION_SOURCE)


def _load(soil: str, origin: str, key: str) -> Soil:
    try:
        loaded = load_soil(soil)
    except SoilError as exc:
        raise _fail(origin, key, str(exc)) from None
    if loaded.is_rigid:
        raise _fail(origin, key, f"{soil} is a rigid floor; a field's soil must be deformable")
    return loaded
