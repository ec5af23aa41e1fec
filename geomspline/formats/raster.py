"""Gridded elevation models: a GeoTIFF (through ``rasterio``, imported when writing), or
where rasterio is not installed a ``.npy`` array with an ESRI world file (``.wld``)
beside it, which GIS programs (GDAL, QGIS) read as the grid's georeferencing."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from .files import atomic_path

__all__ = ["write_elevation", "world_file_lines", "RASTER_SUFFIXES"]

RASTER_SUFFIXES = (".tif", ".tiff", ".npy")


def world_file_lines(x, y):
    """The six lines of the world file of a grid whose pixel centres are the nodes
    x (nx,) by y (ny,), both increasing and evenly spaced, stored north row first.

    Examples
    --------
    >>> world_file_lines([10.0, 11.0, 12.0], [5.0, 7.0])
    ['1', '0', '0', '-2', '10', '7']
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    dx = (x[-1] - x[0]) / (len(x) - 1)
    dy = (y[-1] - y[0]) / (len(y) - 1)
    return [f"{v:.17g}" for v in (dx, 0.0, 0.0, -dy, x[0], y[-1])]


def write_elevation(path, x, y, Z, *, crs=None):
    """Write Z (ny, nx; row i at y[i], increasing y) with pixel centres at the nodes
    x, y (at least 2 each, evenly spaced).

    ``.tif``/``.tiff``: a one-band float64 GeoTIFF (rasterio), north row first, with
    ``crs`` (WKT or ``"EPSG:n"``, rasterio's ``CRS.from_user_input``) if given, or
    without rasterio ``STEM.npy`` + ``STEM.wld`` (no CRS); ``.npy``: always those two.

    Returns
    -------
    list of the files written.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in RASTER_SUFFIXES:
        raise ValueError(f"{path}: unknown raster format {ext or '(none)'!r}; use one of {', '.join(RASTER_SUFFIXES)}")
    x, y, Z = np.asarray(x, float), np.asarray(y, float), np.asarray(Z, float)
    if len(x) < 2 or len(y) < 2 or Z.shape != (len(y), len(x)):
        raise ValueError(f"an elevation grid needs at least 2 x 2 nodes and Z of shape (ny, nx), got {Z.shape}")
    north_up = Z[::-1]
    if ext != ".npy":
        try:
            import rasterio
            from rasterio.transform import from_origin
        except ImportError:
            ext = ".npy"
        else:
            from rasterio.crs import CRS
            from rasterio.errors import CRSError

            try:
                crs = None if crs is None else CRS.from_user_input(crs)
            except CRSError as exc:
                raise ValueError(f"its coordinate reference system is not one rasterio knows ({exc})") from None
            dx = (x[-1] - x[0]) / (len(x) - 1)
            dy = (y[-1] - y[0]) / (len(y) - 1)
            with atomic_path(path) as tmp, warnings.catch_warnings():
                warnings.filterwarnings("ignore", message="Use `@` matmul")  # affine 3, inside rasterio 1.4
                with rasterio.open(tmp, "w", driver="GTiff", height=len(y), width=len(x), count=1,
                                   dtype="float64", transform=from_origin(x[0] - dx / 2, y[-1] + dy / 2, dx, dy),
                                   crs=crs) as dst:
                    dst.write(north_up, 1)
            return [path]
    npy, wld = path.with_suffix(".npy"), path.with_suffix(".wld")
    with atomic_path(npy) as tmp:
        with open(tmp, "wb") as f:
            np.save(f, north_up)
    with atomic_path(wld) as tmp:
        Path(tmp).write_text("\n".join(world_file_lines(x, y)) + "\n")
    return [npy, wld]
