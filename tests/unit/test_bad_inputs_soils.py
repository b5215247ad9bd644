"""Bad soil files and soil names: table-driven.

Every case must raise :class:`SoilError` with a one-line message naming the file (or the name
given), the key and what is allowed. A soil file given as a terrain (``--terrain my_soil.toml``)
must raise :class:`TerrainError` with the same information.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Callable

import pytest

from bunker_exudyn.params.vehicle import default_vehicle_path
from bunker_exudyn.params.soils import SoilError, load_soil
from bunker_exudyn.params.terrain import TerrainError
from bunker_exudyn.params.terrain_files import load_terrain

DATA = default_vehicle_path().parents[1]
ORIGINAL = (DATA / "soils" / "sandy_loam_paper.toml").read_text(encoding="utf-8")


def line(key: str, new: str | None) -> Callable[[str], str]:
    """Replace (None: delete) the top-level line ``key = ...``."""
    def apply(text: str) -> str:
        lines = text.splitlines(keepends=True)
        for i, current in enumerate(lines):
            if current.startswith("["):
                break
            if current.startswith(f"{key} ="):
                if new is None:
                    del lines[i]
                else:
                    lines[i] = new + "\n"
                return "".join(lines)
        raise AssertionError(key)
    return apply


def add(text_to_add: str) -> Callable[[str], str]:
    """Insert top-level lines before the [source] table."""
    return lambda text: text.replace("\n[source]", text_to_add + "\n[source]", 1)


def set_(key: str, value: str) -> Callable[[str], str]:
    return line(key, f"{key} = {value}")


# (id, transformation of the file text, key named, what is allowed / what is wrong)
CASES = [
    ("k_c negative", set_("k_c_N_per_m_n1", "-1.0"), "k_c_N_per_m_n1", "in [0, 1e+15] N/m^(n+1)"),
    ("k_phi negative", set_("k_phi_N_per_m_n2", "-5.0"), "k_phi_N_per_m_n2", "in [0, 1e+15] N/m^(n+2)"),
    ("both moduli zero", lambda t: set_("k_phi_N_per_m_n2", "0")(set_("k_c_N_per_m_n1", "0")(t)), "k_phi_N_per_m_n2",
     "must not both be 0"),
    ("n zero", set_("n", "0.0"), "n", "in (0, 10]"),
    ("n negative", set_("n", "-0.9"), "n", "in (0, 10]"),
    ("n nan", set_("n", "nan"), "n", "finite"),
    ("cohesion negative", set_("cohesion_Pa", "-1.0"), "cohesion_Pa", "in [0, 1e+12] Pa"),
    ("phi 90", set_("friction_angle_deg", "90.0"), "friction_angle_deg", "in [0, 90) deg"),
    ("phi negative", set_("friction_angle_deg", "-1.0"), "friction_angle_deg", "in [0, 90) deg"),
    ("phi in rad would pass, phi 1000 not", set_("friction_angle_deg", "1000.0"), "friction_angle_deg",
     "in [0, 90) deg"),
    ("K zero", set_("shear_modulus_K_m", "0.0"), "shear_modulus_K_m", "in (0, 10] m"),
    ("K inf", set_("shear_modulus_K_m", "inf"), "shear_modulus_K_m", "finite"),
    ("mu negative", set_("friction_coefficient_mu_s", "-0.1"), "friction_coefficient_mu_s", "in [0, 10]"),
    ("damping negative", set_("damping_k_vt_Pa_s_per_m", "-1"), "damping_k_vt_Pa_s_per_m", "in [0, 1e+15] Pa s/m"),
    ("gamma -inf", set_("specific_weight_N_per_m3", "-inf"), "specific_weight_N_per_m3", "finite"),
    ("400-digit integer", set_("k_phi_N_per_m_n2", "1" + "0" * 400), "k_phi_N_per_m_n2", "finite"),
    ("k_c absurd (overflows k_c / b)", set_("k_c_N_per_m_n1", "1e308"), "k_c_N_per_m_n1", "in [0, 1e+15]"),
    ("n absurd", set_("n", "20.0"), "n", "in (0, 10]"),
    ("mu absurd", set_("friction_coefficient_mu_s", "90.0"), "friction_coefficient_mu_s", "in [0, 10]"),
    ("K in mm", set_("shear_modulus_K_m", "25.0"), "shear_modulus_K_m", "in (0, 10] m"),
    ("gamma in N/mm^3 x 1e9", set_("specific_weight_N_per_m3", "1.1e10"), "specific_weight_N_per_m3", "in [0, 1e+06] N/m^3"),
    ("cohesion absurd", set_("cohesion_Pa", "1e20"), "cohesion_Pa", "in [0, 1e+12] Pa"),
    ("text for a number", set_("n", '"0.9"'), "n", "must be a number"),
    ("boolean for a number", set_("n", "true"), "n", "must be a number"),
    ("list for a number", set_("n", "[0.9]"), "n", "must be a number"),
    ("date for a number", set_("n", "2020-01-01"), "n", "must be a number"),
    ("is_rigid integer", set_("is_rigid", "1"), "is_rigid", "true or false"),
    ("is_rigid text", set_("is_rigid", '"yes"'), "is_rigid", "true or false"),
    ("missing modulus", line("k_phi_N_per_m_n2", None), "k_phi_N_per_m_n2", "or 'k_phi_kN_per_m_n2'"),
    ("missing exponent", line("n", None), "n", "missing"),
    ("unknown key", add("k_phi_N_per_m = 1.0"), "k_phi_N_per_m", "did you mean 'k_phi_N_per_m_n2'"),
    ("key without unit", line("k_c_N_per_m_n1", "k_c = 52.53"), "k_c", "units are in the key"),
    ("kN and N both", add("k_c_kN_per_m_n1 = 52.53"), "k_c_kN_per_m_n1", "use only one"),
    ("kN key text", line("k_c_N_per_m_n1", 'k_c_kN_per_m_n1 = "52"'), "k_c_kN_per_m_n1", "must be a number"),
    ("kN key overflows", line("k_phi_N_per_m_n2", "k_phi_kN_per_m_n2 = 1e306"), "k_phi_N_per_m_n2", "finite"),
    ("kPa key negative", line("cohesion_Pa", "cohesion_kPa = -1"), "cohesion_Pa", "in [0, 1e+12] Pa"),
    ("unit in the wrong key", line("cohesion_Pa", "cohesion_MPa = 0"), "cohesion_MPa", "did you mean"),
    ("schema version 2", set_("schema_version", "2"), "schema_version", "must be 1"),
    ("schema version boolean", set_("schema_version", "true"), "schema_version", "must be 1"),
    ("schema version text", set_("schema_version", '"1"'), "schema_version", "must be 1"),
    ("schema version missing", line("schema_version", None), "schema_version", "missing"),
    ("name empty", set_("name", '" "'), "name", "non-empty string"),
    ("name number", set_("name", "3"), "name", "non-empty string"),
    ("description missing", line("description", None), "description", "missing"),
    ("citation table", set_("citation", "{ a = 1 }"), "citation", "non-empty string"),
    ("source not a table", lambda t: t.split("\n[source]")[0] + '\nsource = "paper"\n', "source", "must be a table"),
    ("source unknown key", lambda t: t + 'kc = "x"\n', "source.kc", "unknown value key"),
    ("source not text", lambda t: t + "is_rigid = 1\n", "source.is_rigid", "must be a string"),
    ("newline in a key", add('"k_c\\nN" = 1.0'), "k_c", "unknown key"),
    ("syntax error", set_("n", "= 0.9"), "invalid TOML", "invalid TOML"),
    ("duplicate key", add("n = 0.8"), "invalid TOML", "invalid TOML"),
]


def _write(tmp_path: Path, content: str | bytes, name: str = "my_soil.toml") -> Path:
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    return path


def _check(exc: BaseException, cls: type, origin: str, key: str, allowed: str) -> None:
    message = str(exc)
    assert type(exc) is cls
    assert len(message.splitlines()) == 1, message
    assert message.startswith(origin), message
    assert key in message and allowed in message, message


@pytest.mark.parametrize("case_id, transform, key, allowed", CASES, ids=[c[0] for c in CASES])
def test_bad_soil_file(tmp_path: Path, case_id: str, transform, key: str, allowed: str) -> None:
    path = _write(tmp_path, transform(ORIGINAL))
    with pytest.raises(SoilError) as info:
        load_soil(path)
    _check(info.value, SoilError, str(path), key, allowed)
    with pytest.raises(TerrainError) as info:
        load_terrain(path)  # the same file as --terrain: a flat terrain of that soil
    _check(info.value, TerrainError, str(path), key, allowed)


@pytest.mark.parametrize("spec, origin, allowed", [
    ("sandy_loam_papr", "sandy_loam_papr", "did you mean 'sandy_loam_paper'"),
    ("nosuch", "nosuch", "unknown soil (available: "),
    ("x" * 300, "x" * 300, "unknown soil"),            # longer than a file name may be
    ("a\0b", "a\0b", "unknown soil"),                  # NUL byte
    ("", "", "unknown soil"),
])
def test_unknown_soil_name_names_what_was_given(spec: str, origin: str, allowed: str) -> None:
    with pytest.raises(SoilError) as info:
        load_soil(spec)
    message = str(info.value)
    assert len(message.splitlines()) == 1 and message.startswith(" ".join(origin.split()) + ":"), message
    assert allowed in message and "data/soils" not in message  # not the package folder


def test_unreadable_soil_files(tmp_path: Path) -> None:
    for path, allowed in ((tmp_path / "missing.toml", "cannot read soil file"),
                          (_write(tmp_path, b"schema_version = 1\nname = \"\xe9\"\n"), "not a UTF-8 text file"),
                          (tmp_path / "a\0b.toml", "cannot read soil file")):
        with pytest.raises(SoilError) as info:
            load_soil(path)
        _check(info.value, SoilError, str(path).split("\0")[0], "", allowed)
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    with pytest.raises(SoilError, match="cannot read soil file"):
        load_soil(folder)


def test_direct_construction_raises_soil_error() -> None:
    soil = load_soil("sandy_loam_paper")
    for key, bad in (("n", -1.0), ("cohesion_Pa", float("nan")), ("is_rigid", "no"), ("k_c_N_per_m_n1", "1")):
        with pytest.raises(SoilError) as info:
            dataclasses.replace(soil, **{key: bad})
        _check(info.value, SoilError, "Soil('sandy_loam_paper')", key, "")
