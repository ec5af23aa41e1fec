"""The thin-plate spline (Wang & Wang, Computational Geometry, §6.5, (6.5.3)-(6.5.12)).

The kernel and the reduced Cholesky solve live in the private sibling ``_tps_kernel``.
"""

from __future__ import annotations

import numpy as np

from ..core.validation import as_query_points, as_scattered_data, as_smoothing, finite_surface_values
from . import _tps_kernel as _tk

__all__ = ["ThinPlateSpline", "DENSE_MAX_POINTS", "normalisation"]


def normalisation(xy: np.ndarray):
    """Centre of the bounding box and one isotropic scale (half the larger extent).

    The thin-plate spline is invariant under translation, rotation and *uniform*
    scaling (the r^2 log s term a scaling adds is a quadratic that the orthogonality
    conditions (6.5.5) annihilate), so fitting in these coordinates gives the same
    surface, with a far better conditioned system.

    Examples
    --------
    >>> import numpy as np
    >>> shift, scale = normalisation(np.array([[0.0, 0.0], [4.0, 2.0]]))
    >>> shift.tolist(), scale
    ([2.0, 1.0], 2.0)
    """
    lo = xy.min(axis=0)
    hi = xy.max(axis=0)
    shift = 0.5 * (lo + hi)
    scale = 0.5 * float(np.max(hi - lo))
    if not scale > 0:
        scale = 1.0
    return shift, scale


#: most sites ThinPlateSpline accepts by default (a 1.1 GiB dense matrix)
DENSE_MAX_POINTS = 12000


def _pou_memory_estimate(n: int) -> float:
    """Rough peak bytes of PartitionOfUnityTPS on n points (measured ~4 KiB a point)."""
    return 4096.0 * n + 50e6


class ThinPlateSpline:
    """Thin-plate spline through scattered data, (6.5.3)-(6.5.5), solved as §6.5 does.

    ``F(x, y) = c_1 + c_2 x + c_3 y + sum_i d_i r_i^2 log r_i``  (6.5.4) with
    ``sum d_i = sum d_i x_i = sum d_i y_i = 0``  (6.5.5), minimising the bending
    energy (6.5.3) among all interpolants.

    The fit follows (6.5.7)-(6.5.12): three far-apart, non-collinear sites carry the
    linear polynomial; eliminating it leaves a symmetric (N-3) x (N-3) system that is
    positive definite (the kernel is conditionally positive definite of order 2) and
    is factored by Cholesky.  Coordinates are shifted and uniformly scaled first (the
    spline is invariant under that).  Cost: one (N-3)^2 matrix, N^3/3 flops.

    Parameters
    ----------
    xy : (N, 2) array_like
        Distinct, finite, not all collinear sites, N >= 3.
    f : (N,) array_like
        Data values.
    smoothing : float or (N,) array_like, keyword-only
        0 (default) interpolates.  ``smoothing > 0`` gives the smoothing spline, with
        the convention of ``scipy.interpolate.RBFInterpolator``: ``smoothing`` is
        added to the diagonal of the kernel matrix [r_ij^2 log r_ij].  So F minimises
        ``sum_i (F(p_i) - f_i)^2 / s_i + E(F) / (8 pi)``, E the bending energy (6.5.3)
        (which is 8 pi d^T A d) and s_i the smoothing of point i.
    max_points : int, keyword-only
        Most sites accepted (default ``DENSE_MAX_POINTS`` = 12,000, a 1.1 GiB matrix);
        beyond, ``ValueError`` names the memory needed and points to
        :class:`PartitionOfUnityTPS`.  Above 8,000 sites the factorisation runs on one
        BLAS thread (OpenBLAS's threaded Cholesky crashed on 16,000 sites).

    Every fit is checked at its sites: if F(p_i) (plus the smoothing term) misses f_i by
    more than 1e-6 of the data's range after iterative refinement -- sites 1e-10 apart
    with different values, clusters 1e6 times smaller than the spread of the data --
    :class:`~geomspline._tps_kernel.SingularSystemError` (a ValueError) names the
    nearest sites instead of returning a wrong surface.

    Attributes
    ----------
    c : (3,) ndarray -- c_1, c_2, c_3 of (6.5.4), in the caller's coordinates.
    d : (N,) ndarray -- d_i of (6.5.4), in the caller's coordinates.
    xy, f, smoothing -- the data.

    Raises
    ------
    ValueError
        For bad or duplicate sites, fewer than 3 or all collinear, more than
        ``max_points``, a negative smoothing, or a system too singular to solve
        (:class:`~geomspline.scattered.SingularSystemError`).

    Examples
    --------
    >>> import numpy as np
    >>> from geomspline.scattered import ThinPlateSpline, franke
    >>> xy = np.random.default_rng(1).random((200, 2))
    >>> tps = ThinPlateSpline(xy, franke(xy))
    >>> bool(np.abs(tps(xy) - franke(xy)).max() < 1e-12)  # interpolates
    True
    >>> bool(abs(tps([0.5, 0.5]) - franke(0.5, 0.5)) < 1e-3)  # and approximates between
    True
    >>> plane = ThinPlateSpline([[0, 0], [1, 0], [0, 1], [1, 1]], [1, 3, 4, 6])
    >>> np.round(plane.c, 12).tolist(), np.round(plane.d, 12).tolist()  # a plane: no bending, (6.5.4)
    ([1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 0.0])
    """

    def __init__(self, xy, f, *, smoothing=0.0, max_points: int = DENSE_MAX_POINTS):
        self.xy, self.f = as_scattered_data(xy, f, min_points=3)
        n = self.xy.shape[0]
        if n > int(max_points):
            gib = 8.0 * (n - 3) ** 2 / 2**30
            raise ValueError(
                f"ThinPlateSpline is dense: {n} points need a {n - 3}x{n - 3} matrix ({gib:.3g} GiB) and "
                f"~{n**3 / 3:.2g} flops; above max_points = {int(max_points)} use PartitionOfUnityTPS "
                f"(O(N) memory, about {_pou_memory_estimate(n) / 2**20:.0f} MiB here)")
        self.smoothing = as_smoothing(smoothing, n)
        shift, scale = normalisation(self.xy)
        u = (self.xy - shift) / scale
        piv = _tk.pick_pivots(u)
        lam2 = 2.0 * np.asarray(self.smoothing) / (scale * scale)
        e, g = _tk.tps_solve(u, self.f, lam2, piv=piv)
        self._shift, self._scale = shift, scale
        self._u, self._e, self._g = u, e, g
        self._xat = _tk.evaluation_matrix(u)
        self.pivots = tuple(int(i) for i in piv)
        # (6.5.4) in the caller's coordinates (see normalisation for the algebra)
        dp = 2.0 * e  # coefficients of rho^2 log rho in scaled coordinates
        self.d = dp / (scale * scale)
        k0 = float(dp @ (u * u).sum(axis=1))
        self.c = np.array([
            g[0] - (g[1] * shift[0] + g[2] * shift[1]) / scale - np.log(scale) * k0,
            g[1] / scale,
            g[2] / scale,
        ])

    def __call__(self, xy):
        """Evaluate at query points of shape (..., 2); returns shape (...)."""
        q, lead = as_query_points(xy)
        u = (q - self._shift) / self._scale
        out = _tk.tps_evaluate(self._u, self._e, self._g, u, xat=self._xat)
        return finite_surface_values(out, q).reshape(lead)
