"""A digital elevation model (GeoTIFF) as the heights of a grid terrain (issue 33, its input side).

A grid terrain file may name a GeoTIFF as its ``heights`` (docs/formats.md §1); rasterio (the
``gis`` extra) reads it. The raster must be north up (no rotation terms) with heights in metres
in band 1 and no nodata inside. A DEM in a projected CRS is used on its own grid; one in a
geographic CRS (degrees) is reprojected first, bilinearly, to the UTM zone of its centre at its
own resolution (about the pixel size at the centre).

The run's world frame is local, ENU (x east, y north, z up, REP 103): node positions are the pixel
centres' easting and northing less the origin (``origin_en`` of the terrain file, default the
DEM's centre rounded to the metre), so the start pose (0, 0) lies in the middle of the field;
heights are less the median elevation rounded to the metre (world z = 0 there).
:class:`Georeference` keeps the CRS and the origin; results record it (the attribute
``terrain_georeference``) and the compaction layers can be placed by it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from bunker_exudyn.params.terrain import TerrainError
from bunker_exudyn.schema import check_input_file

GIS_EXTRA = "pip install 'bunker-exudyn[gis]'"


@dataclass(frozen=True)
class Georeference:
    """Where a terrain's local world frame lies: ``crs`` (projected, metres; as
    ``EPSG:NNNNN`` where it has a code, else WKT), the world origin's easting, northing and
    elevation (world z = 0; the DEM's heights less it), and the CRS the DEM came in (it was
    reprojected when the two differ). [m]"""

    crs: str
    origin_easting_m: float
    origin_northing_m: float
    origin_elevation_m: float
    source_crs: str


def import_rasterio(error: Callable[[str], Exception], needed_by: str):
    """rasterio with the submodules the toolkit uses (crs, errors, warp) imported, or
    ``error("<needed_by> needs rasterio (<how to install the gis extra>)")`` raised."""
    try:
        import rasterio
        import rasterio.crs
        import rasterio.errors
        import rasterio.warp
    except ImportError:
        raise error(f"{needed_by} needs rasterio ({GIS_EXTRA})") from None
    return rasterio


def _crs_text(crs) -> str:
    epsg = crs.to_epsg()
    return f"EPSG:{epsg}" if epsg is not None else crs.to_wkt()


def utm_crs_of(longitude_deg: float, latitude_deg: float) -> str:
    """The WGS 84 UTM zone of a point, e.g. ``EPSG:32632`` (north) or ``EPSG:32733`` (south)."""
    zone = min(max(int(math.floor((longitude_deg + 180.0) / 6.0)) + 1, 1), 60)
    return f"EPSG:{(32600 if latitude_deg >= 0.0 else 32700) + zone}"


#: Largest raster file read (a DEM or a map of a field: 64 GiB). [B]
MAX_RASTER_BYTES = 64 * 2 ** 30


def check_raster_file(path: str | Path, error: Callable[[str], Exception], what: str) -> None:
    """Refuse, before GDAL opens it, a raster path that is missing or no regular file (a pipe
    would block the reader): ``error("<what> <path>: <reason>")``."""
    try:
        check_input_file(path, MAX_RASTER_BYTES)
    except OSError as exc:
        raise error(f"{what} {path}: {exc.strerror or exc}") from None


def read_dem(path: Path, origin: str, origin_en: tuple[float, float] | None = None
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, Georeference]:
    """Node axes x (nx), y (ny), increasing, heights (ny, nx) [m] of the local frame, and the
    :class:`Georeference`; TerrainError (one line naming ``origin``) for a file rasterio cannot
    read, a rotated raster, nodata inside it or a CRS without a metric projection."""
    rasterio = import_rasterio(TerrainError, f"{origin}: key 'heights': reading a GeoTIFF")
    check_raster_file(path, TerrainError, f"{origin}: key 'heights':")
    try:
        with rasterio.open(path) as src:
            if src.crs is None:
                raise TerrainError(f"{origin}: key 'heights': {path} has no coordinate reference system")
            if src.transform.b != 0.0 or src.transform.d != 0.0:
                raise TerrainError(f"{origin}: key 'heights': {path} is rotated; warp it north up first "
                                   f"(e.g. gdalwarp)")
            heights = src.read(1, masked=True).astype(float)
            crs, transform, source_crs = src.crs, src.transform, src.crs
            if crs.is_geographic:
                heights, crs, transform = _to_utm(rasterio, src, heights)
    except rasterio.errors.RasterioIOError as exc:
        raise TerrainError(f"{origin}: key 'heights': cannot read {path} as a raster ({exc})") from None
    if np.ma.count_masked(heights):
        raise TerrainError(f"{origin}: key 'heights': {path} has {np.ma.count_masked(heights)} nodata cells; "
                           f"fill them first (e.g. gdal_fillnodata)")
    heights = np.asarray(heights, dtype=float)[::-1]  # rows south to north: y increasing
    ny, nx = heights.shape
    east = transform.c + transform.a * (np.arange(nx) + 0.5)
    north = transform.f + transform.e * (np.arange(ny) + 0.5)[::-1]
    if origin_en is None:
        origin_en = (round(float(east.mean())), round(float(north.mean())))
    # world z = 0 at the median height, rounded to the metre: the model's coordinates stay near 0
    # (its solver and its plausibility checks work in metres about the vehicle, not in altitudes)
    elevation = float(round(float(np.median(heights))))
    georeference = Georeference(_crs_text(crs), float(origin_en[0]), float(origin_en[1]), elevation,
                                _crs_text(source_crs))
    return east - origin_en[0], north - origin_en[1], heights - elevation, georeference


def _to_utm(rasterio, src, heights):
    """``src`` reprojected (bilinear) to the UTM zone of its centre, at about its resolution."""
    left, bottom, right, top = src.bounds
    target = rasterio.crs.CRS.from_user_input(utm_crs_of(0.5 * (left + right), 0.5 * (bottom + top)))
    transform, width, height = rasterio.warp.calculate_default_transform(src.crs, target, src.width, src.height,
                                                                         *src.bounds)
    out = np.full((height, width), np.nan)
    rasterio.warp.reproject(np.ma.filled(heights, np.nan), out, src_transform=src.transform, src_crs=src.crs,
                            dst_transform=transform, dst_crs=target, resampling=rasterio.warp.Resampling.bilinear,
                            src_nodata=np.nan, dst_nodata=np.nan)
    values, transform = _trimmed(out, transform)
    return values, target, transform


def _trimmed(values: np.ndarray, transform):
    """The reprojected grid without its edge rows and columns that hold nodata (the slivers a
    reprojection leaves at the corners), and its transform; masked where nodata remains inside."""
    from affine import Affine
    top, bottom, left, right = 0, values.shape[0], 0, values.shape[1]
    while bottom - top > 2 and right - left > 2:
        block = values[top:bottom, left:right]
        if np.isnan(block[0]).any():
            top += 1
        elif np.isnan(block[-1]).any():
            bottom -= 1
        elif np.isnan(block[:, 0]).any():
            left += 1
        elif np.isnan(block[:, -1]).any():
            right -= 1
        else:
            break
    shifted = transform @ Affine.translation(left, top)
    return np.ma.masked_invalid(values[top:bottom, left:right]), shifted
