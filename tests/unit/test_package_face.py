"""The package root is the face (issue 32): ``import bunker_exudyn as bx`` gives the names a user
needs, each resolving to the object of its module, without importing Exudyn or numba on
``import bunker_exudyn`` itself."""
from __future__ import annotations

import importlib
import subprocess
import sys

import bunker_exudyn as bx


def test_every_face_name_is_its_modules_object():
    for name, module in bx.FACE.items():
        assert getattr(bx, name) is getattr(importlib.import_module(module), name), name
    assert set(bx.FACE) <= set(dir(bx)) and set(bx.FACE) <= set(bx.__all__)


def test_import_stays_light():
    code = "import sys, bunker_exudyn; print(sorted(m for m in ('exudyn', 'numba', 'h5py', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]", out


def test_an_unknown_name_is_an_attribute_error():
    try:
        bx.Simulaton  # noqa: B018
    except AttributeError as exc:
        assert "Simulaton" in str(exc)
    else:
        raise AssertionError("no AttributeError")
