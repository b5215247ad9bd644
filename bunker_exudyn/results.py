"""Result of a run: named, unit-bearing channels plus provenance, stored as HDF5 (h5py).

Datasets are named by path with the unit in the name (``time_s``, ``chassis/position_m``, ...);
attributes on the root carry provenance (parameter hashes, versions, git commit, solver settings,
manoeuvre, wall time, status). No pickle.
"""
from __future__ import annotations

import functools
import hashlib
import importlib
import json
import platform
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

import bunker_exudyn


@dataclass
class Result:
    """Channels (name -> ndarray, first axis = time sample) and provenance attributes."""

    channels: dict[str, np.ndarray]
    attributes: dict[str, object] = field(default_factory=dict)

    @property
    def status(self) -> str:
        return str(self.attributes.get("status", "unknown"))

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name]

    def window(self, start_s: float, end_s: float | None = None) -> np.ndarray:
        """Boolean mask of the samples with start_s <= t <= end_s."""
        t = self.channels["time_s"]
        return (t >= start_s) & (t <= (t[-1] if end_s is None else end_s))

    def to_hdf5(self, path: str | Path) -> Path:
        """Write all channels and attributes; returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        with h5py.File(tmp, "w") as f:
            for name, data in self.channels.items():
                f.create_dataset(name, data=np.asarray(data), compression="gzip", compression_opts=4)
            for key, value in self.attributes.items():
                f.attrs[key] = value if isinstance(value, (int, float, str, np.number)) else json.dumps(value)
        tmp.replace(path)  # atomic: a reader never sees a half-written file
        return path

    @classmethod
    def from_hdf5(cls, path: str | Path) -> "Result":
        channels: dict[str, np.ndarray] = {}
        with h5py.File(path, "r") as f:
            def visit(name, obj):
                if isinstance(obj, h5py.Dataset):
                    channels[name] = obj[()]
            f.visititems(visit)
            attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        return cls(channels, attrs)


@functools.lru_cache(maxsize=1)
def git_commit() -> str:
    """Commit of the installed source tree, or 'unknown' outside a git checkout (asked once per
    process)."""
    try:
        root = Path(bunker_exudyn.__file__).resolve().parents[1]
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


#: The packages whose source :func:`source_sha256` covers.
SOURCE_PACKAGES = ("bunker_exudyn", "bunker_exudyn.studies", "bunker_exudyn.track", "bunker_exudyn.terramechanics")


@functools.lru_cache(maxsize=1)
def source_sha256() -> str:
    """SHA-256 over the Python source of the code that ran (every ``.py`` file of
    :data:`SOURCE_PACKAGES`, by package-relative path and content). Identifies the code also
    where :func:`git_commit` cannot: an installed wheel or an exported tree."""
    digest = hashlib.sha256()
    for name in SOURCE_PACKAGES:
        folder = Path(importlib.import_module(name).__file__).resolve().parent
        for path in sorted(folder.glob("*.py")):
            digest.update(f"{name}/{path.name}\0".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def provenance() -> dict[str, str]:
    """Versions and commit for the result attributes."""
    import exudyn as exu
    return {
        "bunker_exudyn_version": bunker_exudyn.__version__,
        "exudyn_version": exu.config.Version() if hasattr(exu, "config") else "unknown",
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "git_commit": git_commit(),
        "source_sha256": source_sha256(),
    }
