"""Scattered-data surfaces (Wang & Wang, Computational Geometry, §6.5): F(x_i, y_i) = f_i  (6.5.1).

Interpolators in scipy's style: the constructor fits, a call evaluates
``(..., 2) -> (...)``.

* :class:`ShepardInterpolator` -- inverse-distance weighting (6.5.2), optionally
  restricted to data within a radius R (found with a KD-tree, never a dense matrix).
* :class:`ThinPlateSpline` -- the thin-plate spline (6.5.3)-(6.5.5), solved by the
  book's elimination (6.5.8)-(6.5.12) with coordinate scaling and a Cholesky
  factorisation of the reduced symmetric system; ``smoothing > 0`` gives the
  smoothing spline.  Dense: O(N^2) memory, O(N^3) time, for N up to ~10^4.
* :class:`PartitionOfUnityTPS` -- the large-data mode (10^5 .. 10^6 points and more):
  local thin-plate splines on the cells of an adaptive quadtree, blended by a smooth
  (C^2) partition of unity, so that the surface is C^1 everywhere -- unlike
  ``scipy.interpolate.RBFInterpolator(neighbors=k)``, whose result jumps wherever the
  neighbour set changes.  It still interpolates every data value.
* :class:`TiledSurface` -- the same partition of unity fitted and evaluated tile by
  tile on a dask.distributed cluster, for clouds beyond one process (dask is imported
  only when one is made).
* :func:`sample_grid` -- evaluate any interpolator on a regular grid in bounded memory.
* :func:`franke` -- Franke's test function (the usual benchmark for these methods).
"""


import numpy as np

from ._tps_kernel import SingularSystemError
from .partition import PartitionOfUnityTPS
from .shepard import ShepardInterpolator
from .surface import MAX_COEFFICIENTS, SurfaceFit, SurfaceToleranceError, fit_bspline_surface, sample_grid
from .tiled import TiledSurface, TileError
from .tps import DENSE_MAX_POINTS, ThinPlateSpline

__all__ = [
    "ShepardInterpolator",
    "ThinPlateSpline",
    "PartitionOfUnityTPS",
    "TiledSurface",
    "TileError",
    "DENSE_MAX_POINTS",
    "LARGE_DATA",
    "make_interpolator",
    "sample_grid",
    "fit_bspline_surface",
    "SurfaceFit",
    "SurfaceToleranceError",
    "MAX_COEFFICIENTS",
    "SingularSystemError",
    "franke",
]


def franke(x, y=None):
    """Franke's bivariate test function on [0, 1]^2 (Franke 1979).

    Parameters
    ----------
    x : array_like
        x coordinates, or points of shape (..., 2) when ``y`` is None.
    y : array_like, optional
        y coordinates (broadcast with ``x``).

    Returns
    -------
    ndarray
        F(x, y), the usual benchmark of scattered-data methods.

    Examples
    --------
    >>> round(float(franke(0.5, 0.5)), 6)
    0.325762
    >>> franke([[0, 0], [1, 1]]).round(6).tolist()
    [0.766421, 0.03587]
    """
    if y is None:
        a = np.asarray(x, dtype=float)
        x, y = a[..., 0], a[..., 1]
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    return (0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
            + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
            + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
            - 0.2 * np.exp(-(9 * x - 4) ** 2 - (9 * y - 7) ** 2))


#: above this many points ``make_interpolator(..., "tps")`` fits local thin-plate
#: splines blended by a partition of unity instead of one dense thin-plate spline
LARGE_DATA = 8000


def make_interpolator(xyz, method="tps", *, power=2.0, radius=None, smoothing=0.0):
    """The scattered-data interpolator ``method`` names, fitted to ``xyz``.

    Parameters
    ----------
    xyz : (N, 3) array_like
        Data points x, y, z: sites (x, y) and values z.
    method : {"tps", "shepard"}
        ``"shepard"``: :class:`ShepardInterpolator` (6.5.2).  ``"tps"``: a
        :class:`ThinPlateSpline` (6.5.4), or a :class:`PartitionOfUnityTPS` above
        ``LARGE_DATA`` points.
    power, radius : float, keyword-only
        Shepard's exponent mu and cut-off R (see :class:`ShepardInterpolator`).
    smoothing : float, keyword-only
        Thin-plate smoothing (see :class:`ThinPlateSpline`).

    Returns
    -------
    ShepardInterpolator or ThinPlateSpline or PartitionOfUnityTPS
        Fitted; call it with (..., 2) query points.

    Raises
    ------
    ValueError
        For an unknown method or bad data (see the classes).

    Examples
    --------
    >>> import numpy as np
    >>> from geomspline.scattered import make_interpolator
    >>> xyz = np.array([[0, 0, 1.0], [1, 0, 2.0], [0, 1, 3.0], [1, 1, 5.0]])
    >>> interp = make_interpolator(xyz)
    >>> type(interp).__name__
    'ThinPlateSpline'
    >>> np.allclose(interp(xyz[:, :2]), xyz[:, 2])
    True
    """
    xyz = np.asarray(xyz, dtype=float)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise ValueError(f"xyz must have shape (N, 3), got shape {xyz.shape}")
    xy, z = xyz[:, :2], xyz[:, 2]
    if method == "shepard":
        return ShepardInterpolator(xy, z, power=power, radius=radius)
    if method != "tps":
        raise ValueError(f"unknown method {method!r}; use 'tps' or 'shepard'")
    if len(xy) > LARGE_DATA:
        return PartitionOfUnityTPS(xy, z, smoothing=smoothing)
    return ThinPlateSpline(xy, z, smoothing=smoothing)
