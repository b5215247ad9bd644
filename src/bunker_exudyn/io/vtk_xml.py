"""VTK XML files written without VTK: PolyData pieces (``.vtp``) and a ParaView collection (``.pvd``).

A :class:`Mesh` holds points, polygon or vertex cells and their data arrays. :func:`write_polydata`
writes it as a VTK XML PolyData file with inline base64 binary arrays (little-endian, UInt32
headers: the format of the VTK file format documentation, "XML File Formats", binary inline
data), atomically. :func:`write_collection` writes the ``.pvd`` that ParaView opens as one time
series: for every time step one dataset per part.
"""
from __future__ import annotations

import base64
import html
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

from bunker_exudyn.io.safe_files import write_text_atomic

#: numpy dtype -> VTK XML type name of the arrays written. [-]
_VTK_TYPES = {np.dtype("<f4"): "Float32", np.dtype("<f8"): "Float64", np.dtype("<i4"): "Int32",
              np.dtype("<i8"): "Int64", np.dtype("u1"): "UInt8"}


@dataclass
class Mesh:
    """Points and cells of one PolyData piece.

    Attributes
    ----------
    points : ndarray (P, 3)
        Point coordinates. [m]
    connectivity : ndarray (int)
        Point indices of all cells, one after the other. [-]
    offsets : ndarray (int)
        End of each cell in ``connectivity`` (VTK's convention). [-]
    vertices : bool
        The cells are vertices (one point each) instead of polygons. [-]
    cell_data, point_data : dict of ndarray
        Arrays per cell (first axis = cells) and per point. [their units in the names]
    """

    points: np.ndarray
    connectivity: np.ndarray
    offsets: np.ndarray
    vertices: bool = False
    cell_data: dict[str, np.ndarray] = field(default_factory=dict)
    point_data: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n_cells(self) -> int:
        return len(self.offsets)

    @classmethod
    def point_cloud(cls, points: np.ndarray, point_data: dict[str, np.ndarray] | None = None) -> "Mesh":
        """One vertex cell per point."""
        n = len(points)
        return cls(np.asarray(points, float).reshape(-1, 3), np.arange(n), np.arange(1, n + 1), vertices=True,
                   point_data=dict(point_data or {}))

    @classmethod
    def polygons(cls, points: np.ndarray, faces: np.ndarray, cell_data: dict[str, np.ndarray] | None = None
                 ) -> "Mesh":
        """Polygons of equal size: ``faces`` (F, k) point indices."""
        faces = np.asarray(faces, dtype=np.int64)
        return cls(np.asarray(points, float).reshape(-1, 3), faces.ravel(),
                   np.arange(1, len(faces) + 1) * faces.shape[1], cell_data=dict(cell_data or {}))


def merge(meshes: Iterable[Mesh]) -> Mesh:
    """One polygon mesh of several (the cell and point arrays they all have are kept)."""
    meshes = [m for m in meshes if m.n_cells]
    if not meshes:
        return Mesh(np.zeros((0, 3)), np.zeros(0, np.int64), np.zeros(0, np.int64))
    if any(m.vertices for m in meshes):
        raise ValueError("merge: polygon meshes only")
    shift = np.cumsum([0] + [len(m.points) for m in meshes[:-1]])
    ends = np.cumsum([0] + [len(m.connectivity) for m in meshes[:-1]])
    cell_keys = set.intersection(*(set(m.cell_data) for m in meshes))
    point_keys = set.intersection(*(set(m.point_data) for m in meshes))
    return Mesh(np.concatenate([m.points for m in meshes]),
                np.concatenate([m.connectivity + s for m, s in zip(meshes, shift)]),
                np.concatenate([m.offsets + e for m, e in zip(meshes, ends)]),
                cell_data={k: np.concatenate([m.cell_data[k] for m in meshes]) for k in sorted(cell_keys)},
                point_data={k: np.concatenate([m.point_data[k] for m in meshes]) for k in sorted(point_keys)})


def _array(values: np.ndarray, name: str = "", components: int | None = None) -> str:
    values = np.ascontiguousarray(values)
    if values.dtype.kind == "f":
        values = values.astype("<f4")  # visualisation: float32 keeps 0.1 mm at 1 km
    elif values.dtype.kind in "iub" and values.dtype != np.dtype("u1"):
        values = values.astype("<i8")
    raw = values.tobytes()
    payload = base64.b64encode(np.uint32(len(raw)).tobytes() + raw).decode("ascii")
    if components is None:
        components = 1 if values.ndim == 1 else int(np.prod(values.shape[1:]))
    label = f' Name="{html.escape(name, quote=True)}"' if name else ""
    return (f'<DataArray type="{_VTK_TYPES[values.dtype]}"{label} NumberOfComponents="{components}" '
            f'format="binary">{payload}</DataArray>')


def polydata_text(mesh: Mesh) -> str:
    """The VTK XML PolyData document of ``mesh``."""
    kind = "Verts" if mesh.vertices else "Polys"
    counts = {"Verts": 0, "Lines": 0, "Strips": 0, "Polys": 0}
    counts[kind] = mesh.n_cells
    count_attrs = " ".join(f'NumberOf{k}="{v}"' for k, v in counts.items())
    cells = "".join(_array(v, name) for name, v in mesh.cell_data.items())
    points = "".join(_array(v, name) for name, v in mesh.point_data.items())
    return ('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
            'header_type="UInt32">\n<PolyData>\n'
            f'<Piece NumberOfPoints="{len(mesh.points)}" {count_attrs}>\n'
            f"<Points>{_array(mesh.points, components=3)}</Points>\n"
            f"<CellData>{cells}</CellData>\n<PointData>{points}</PointData>\n"
            f"<{kind}>{_array(mesh.connectivity, 'connectivity')}{_array(mesh.offsets, 'offsets')}</{kind}>\n"
            "</Piece>\n</PolyData>\n</VTKFile>\n")


def write_polydata(path: str | Path, mesh: Mesh) -> Path:
    """Write ``mesh`` as a ``.vtp`` file (atomically); returns the path."""
    return write_text_atomic(Path(path), polydata_text(mesh))


def write_collection(path: str | Path, entries: Iterable[tuple[float, int, str]]) -> Path:
    """Write a ParaView ``.pvd`` collection of (time [s], part, file name relative to it) entries."""
    rows = "\n".join(f'    <DataSet timestep="{t:.6f}" group="" part="{part}" file="{html.escape(name, quote=True)}"/>'
                     for t, part, name in entries)
    return write_text_atomic(Path(path), '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                             f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n")
