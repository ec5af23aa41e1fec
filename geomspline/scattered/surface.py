"""Adaptive least-squares bicubic B-spline surfaces and grid sampling of interpolators."""

from __future__ import annotations

import numpy as np

from ..core.validation import as_query_points, as_sites, finite_surface_values, shown
from . import _tps_kernel as _tk

__all__ = ["SurfaceFit", "SurfaceToleranceError", "MAX_COEFFICIENTS", "fit_bspline_surface", "sample_grid",
           "data_scale_of"]


class SurfaceFit:
    """Result of :func:`fit_bspline_surface`: a bicubic B-spline z = S(x, y).

    Call it with (..., 2) points.

    Attributes
    ----------
    tx, ty : ndarray
        Full knot vectors (end knots repeated 4 times).
    c : (len(tx) - 4, len(ty) - 4) ndarray
        Coefficients, in scipy's FITPACK layout.
    deviation : float
        Achieved max |S(x_i, y_i) - z_i| over the points checked.
    tol : float
        The tolerance asked for.
    rounds : int
        Refinement rounds taken.
    """

    def __init__(self, tx, ty, c, deviation, tol, rounds):
        self.tx, self.ty, self.c = tx, ty, c
        self.deviation, self.tol, self.rounds = float(deviation), float(tol), rounds

    def __call__(self, xy):
        q, lead = as_query_points(xy)
        return finite_surface_values(_bspline_rows(self.tx, self.ty, q) @ self.c.ravel(), q).reshape(lead)

    def poles(self):
        """(nx, ny, 3) control points (x_i, y_j, c_ij): x, y at the Greville abscissae,
        so that the surface (x, y, S(x, y)) has parameters (u, v) = (x, y) exactly."""
        gx = np.convolve(self.tx[1:-1], np.ones(3) / 3, mode="valid")
        gy = np.convolve(self.ty[1:-1], np.ones(3) / 3, mode="valid")
        X, Y = np.meshgrid(gx, gy, indexing="ij")
        return np.stack([X, Y, self.c], axis=-1)

    def knots(self):
        """(u knots, u multiplicities, v knots, v multiplicities): the distinct knots of
        tx and ty with their multiplicities (end knots 4), as CAD B-spline surfaces take
        them (with the poles, degree 3 in both directions)."""
        ux, mx = np.unique(self.tx, return_counts=True)
        uy, my = np.unique(self.ty, return_counts=True)
        return ux, mx, uy, my

    def __repr__(self):
        return (f"SurfaceFit({len(self.tx) - 4}x{len(self.ty) - 4} coefficients, "
                f"deviation {self.deviation:.3g}, tol {self.tol:.3g})")


def _bspline_rows(tx, ty, q):
    """Sparse (M, nx*ny) matrix of the tensor-product cubic B-splines at points q."""
    from scipy.interpolate import BSpline
    from scipy.sparse import csr_matrix

    x = np.clip(q[:, 0], tx[3], tx[-4])
    y = np.clip(q[:, 1], ty[3], ty[-4])
    bx = BSpline.design_matrix(x, tx, 3).tocsr()
    by = BSpline.design_matrix(y, ty, 3).tocsr()
    ny = len(ty) - 4
    # each row has 4 x-splines times 4 y-splines
    cx = bx.indices.reshape(-1, 4)
    vx = bx.data.reshape(-1, 4)
    cy = by.indices.reshape(-1, 4)
    vy = by.data.reshape(-1, 4)
    cols = (cx[:, :, None] * ny + cy[:, None, :]).reshape(-1, 16)
    vals = (vx[:, :, None] * vy[:, None, :]).reshape(-1, 16)
    m = q.shape[0]
    return csr_matrix((vals.ravel(), cols.ravel(), np.arange(0, 16 * m + 1, 16)),
                      shape=(m, (len(tx) - 4) * ny))


def _second_differences(n):
    from scipy.sparse import diags

    return diags([1.0, -2.0, 1.0], [0, 1, 2], shape=(max(n - 2, 1), n))


def _grid_points(xs, ys):
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel()])


def _halves(k):
    """Knots and the midpoints of their intervals."""
    return np.sort(np.r_[k, 0.5 * (k[:-1] + k[1:])])


def _quarters(k):
    """The points 1/4 and 3/4 into each knot interval (none of them a sample)."""
    d = np.diff(k)
    return np.sort(np.r_[k[:-1] + 0.25 * d, k[:-1] + 0.75 * d])


def _lsq_surface(xy, z, kx, ky):
    """Least-squares bicubic spline with interior knot lines kx, ky (end knots included),
    plus a tiny second-difference penalty (smooth where no sample constrains it)."""
    from scipy.sparse import identity, kron
    from scipy.sparse.linalg import spsolve

    tx = np.r_[[kx[0]] * 3, kx, [kx[-1]] * 3]
    ty = np.r_[[ky[0]] * 3, ky, [ky[-1]] * 3]
    nx, ny = len(tx) - 4, len(ty) - 4
    A = _bspline_rows(tx, ty, xy)
    D = kron(_second_differences(nx), identity(ny))
    E = kron(identity(nx), _second_differences(ny))
    N = (A.T @ A).tocsc()
    lam = 1e-9 * N.diagonal().max()
    c = spsolve((N + lam * (D.T @ D + E.T @ E)).tocsc(), A.T @ z)
    return tx, ty, c.reshape(nx, ny), A


#: most coefficients of a fitted surface by default: the sparse solve of 2**16 takes ~25 s here
MAX_COEFFICIENTS = 1 << 16
_WORK = 4  # all rounds together solve at most this many times max_coefficients
_HOPELESS = 64  # stop early when the rate predicts this many times max_coefficients, twice running


class SurfaceToleranceError(ValueError):
    """``fit_bspline_surface`` stopped short of ``tol``: ``deviation`` is what it reached
    with ``knots`` = (nx, ny) knot lines, ``reason`` why it stopped; the message says
    what to change."""

    def __init__(self, deviation, tol, knots, reason, relief):
        self.deviation, self.tol, self.knots, self.reason = deviation, tol, knots, reason
        super().__init__(f"the B-spline surface is still {deviation:.3g} ({deviation / relief:.2g} of the relief) "
                         f"from the data with {knots[0]}x{knots[1]} knot lines (tol {tol:g}): {reason}; "
                         f"raise tol to {deviation:.2g} or more, or smooth the data")


def _hopeless(history, tol):
    """Coefficients the last two rounds' rate predicts for ``tol`` (inf without progress),
    from ``history`` [(coefficients, error), ...]."""
    (n0, e0), (n1, e1) = history[-2:]
    if not e1 < 0.95 * e0:
        return np.inf
    rounds = np.log(e1 / tol) / np.log(e0 / e1)
    return n1 * (n1 / n0) ** rounds


def fit_bspline_surface(xy, z, tol, *, bounds=None, start=8, max_knots=1025, rounds=30, function=None,
                        max_coefficients=MAX_COEFFICIENTS, progress=None):
    """Adaptive least-squares bicubic B-spline surface z = S(x, y) within ``tol`` of samples.

    Parameters
    ----------
    xy : (N, 2) array_like
        Sample sites.
    z : (N,) array_like
        Sample values (N >= 16 unless ``function`` is given).
    tol : float
        Largest deviation allowed, > 0.
    bounds : (xmin, xmax, ymin, ymax), optional, keyword-only
        The surface's domain (default: the samples' box).
    start : int, keyword-only
        Uniform knot intervals per side to start with (default 8).
    max_knots : int, keyword-only
        Most knot lines per side.
    rounds : int, keyword-only
        Most refinement rounds.
    function : callable, optional, keyword-only
        (M, 2) -> (M,), e.g. an interpolator: its values on the knot lines and interval
        midpoints join the samples every round, and the error is also checked at the
        quarter points of every knot cell, so the surface follows the function between
        the samples too.
    max_coefficients : int, keyword-only
        Most coefficients (the cost of a round grows with them; default ``MAX_COEFFICIENTS``);
        all rounds together solve for at most 4 times as many.
    progress : callable, optional, keyword-only
        Called after each round as ``progress(round, (nx, ny), deviation)``.

    Returns
    -------
    SurfaceFit
        Its ``deviation`` is the achieved maximum error over all points checked.

    Raises
    ------
    SurfaceToleranceError
        A ``ValueError``: ``tol`` not reached within ``max_knots`` or ``max_coefficients``,
        or not reachable within them at the rate the error falls (naming the deviation
        achieved and what to change).
    ValueError
        For bad samples or options.

    Notes
    -----
    Each round solves the least-squares problem (with a tiny second-difference penalty, so
    that cells without samples stay smooth) and halves every knot interval, in x and in y,
    that holds a point missed by more than ``tol``: knots go where the error is.  With a
    ``function`` the fit stops early, in bounded time, when the rate of convergence of the
    last rounds predicts far more than ``max_coefficients`` for ``tol``, twice running: a
    function with kinks, cusps or flat spots at its data points (Shepard's) converges too
    slowly for a tight ``tol``.  The CAD adapters turn the result into a B-spline face of
    the surfaces of §6.5.

    Examples
    --------
    >>> import numpy as np
    >>> g = np.linspace(0, 1, 9)
    >>> xy = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    >>> fit = fit_bspline_surface(xy, xy[:, 0] ** 2 + xy[:, 1], 1e-6)
    >>> fit.deviation < 1e-6, fit([0.5, 0.25]).round(6).item()  # at a sample
    (True, 0.5)
    """
    xy = as_sites(xy)
    z = np.asarray(z, dtype=float).reshape(-1)
    if z.shape[0] != xy.shape[0] or (function is None and xy.shape[0] < 16):
        raise ValueError(f"need matching xy (N, 2) and z (N,) with N >= 16, got {xy.shape} and {z.shape}")
    if not (np.isfinite(xy).all() and np.isfinite(z).all()):
        raise ValueError("samples contain NaN or inf")
    tol = float(tol)
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a finite number > 0, got {shown(tol)}")
    max_knots, max_coefficients = int(max_knots), int(max_coefficients)
    if max_knots < 2:
        raise ValueError(f"max_knots must be >= 2, got {max_knots}")
    if bounds is None:
        if xy.shape[0] == 0:
            raise ValueError("bounds are needed without samples")
        bounds = (xy[:, 0].min(), xy[:, 0].max(), xy[:, 1].min(), xy[:, 1].max())
    x0, x1, y0, y1 = (float(b) for b in bounds)
    if not (np.isfinite([x0, x1, y0, y1]).all() and x0 < x1 and y0 < y1):
        raise ValueError(f"bounds must be finite with xmin < xmax and ymin < ymax, got {shown(bounds)}")
    inside = (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)
    xy, z = xy[inside], z[inside]

    def values(q):
        v = np.asarray(function(q), dtype=float).reshape(-1)
        if v.shape[0] != q.shape[0] or not np.isfinite(v).all():
            raise ValueError("the function returned non-finite values (or not one per point)")
        return v

    def coefficients(kx, ky):
        return (len(kx) + 2) * (len(ky) + 2)

    nstart = max(1, min(int(start), max_knots - 1))
    kx, ky = np.linspace(x0, x1, nstart + 1), np.linspace(y0, y1, nstart + 1)
    if coefficients(kx, ky) > max_coefficients:
        raise ValueError(f"max_coefficients {max_coefficients:,} is below the first grid's "
                         f"{coefficients(kx, ky):,}: lower start or raise max_coefficients")
    relief = data_scale_of(z) if z.size else 1.0
    history, strikes, spent, why = [], 0, 0, f"max_knots (now {max_knots}) reached"
    for r in range(1, int(rounds) + 1):
        pts, vals, check, cvals = xy, z, xy, z
        if function is not None:
            grid = _grid_points(_halves(kx), _halves(ky))
            pts, vals = np.vstack([xy, grid]), np.concatenate([z, values(grid)])
            quarter = _grid_points(_quarters(kx), _quarters(ky))
            check, cvals = np.vstack([pts, quarter]), np.concatenate([vals, values(quarter)])
        tx, ty, c, A = _lsq_surface(pts, vals, kx, ky)
        if function is not None:
            A = _bspline_rows(tx, ty, check)
        err = np.abs(A @ c.ravel() - cvals)
        worst, solved = (float(err.max()) if err.size else 0.0), (len(kx), len(ky))
        if progress is not None:
            progress(r, solved, worst)
        if worst <= tol:
            return SurfaceFit(tx, ty, c, worst, tol, r)
        history.append((c.size, worst))
        bad = err > tol  # refine where the error is: every interval holding a miss
        ix = np.unique(np.clip(np.searchsorted(kx, check[bad, 0], side="right") - 1, 0, len(kx) - 2))
        iy = np.unique(np.clip(np.searchsorted(ky, check[bad, 1], side="right") - 1, 0, len(ky) - 2))
        new_x, new_y = 0.5 * (kx[ix] + kx[ix + 1]), 0.5 * (ky[iy] + ky[iy + 1])
        grow_x, grow_y = len(kx) + len(new_x) <= max_knots, len(ky) + len(new_y) <= max_knots
        if not (grow_x or grow_y):
            break
        nkx = np.union1d(kx, new_x) if grow_x else kx
        nky = np.union1d(ky, new_y) if grow_y else ky
        spent += c.size
        if function is not None and len(history) >= 2:  # samples alone are met once knots isolate them
            need = _hopeless(history, tol)
            strikes = strikes + 1 if need > _HOPELESS * max_coefficients else 0
            if strikes >= 2:
                (_, e0), (_, e1) = history[-2:]
                why = (f"the error fell {e0 / e1:.2g}x a round: tol would need "
                       + (f"~{need:.2g}" if np.isfinite(need) else "unbounded") + " coefficients, "
                       + f"far above max_coefficients {max_coefficients:,}")
                break
        if coefficients(nkx, nky) > max_coefficients:
            why = f"the next round would exceed max_coefficients {max_coefficients:,}"
            break
        if spent + coefficients(nkx, nky) > _WORK * max_coefficients:
            why = f"the rounds have used their work, {_WORK} x max_coefficients {max_coefficients:,}"
            break
        kx, ky = nkx, nky
    else:
        why = f"all {int(rounds)} rounds used"
    raise SurfaceToleranceError(worst, tol, solved, why, relief)


def data_scale_of(z):
    """Relief of the values z: their range; max |z| if flat; 1 if all zero.

    Examples
    --------
    >>> data_scale_of([1, 4]), data_scale_of([2, 2]), data_scale_of([0, 0])
    (3.0, 2.0, 1.0)
    """
    return _tk.data_scale(z)


def sample_grid(interpolator, bounds, shape, *, max_points: int = 1 << 18):
    """Evaluate ``interpolator`` on a regular grid, in bounded memory.

    Parameters
    ----------
    interpolator : callable
        Maps (M, 2) points to (M,) values (any interpolator here, or scipy's).
    bounds : (xmin, xmax, ymin, ymax)
        The grid's box.
    shape : int or (ny, nx)
        The grid's array shape (rows follow y, columns x).
    max_points : int, keyword-only
        Most points passed to ``interpolator`` in one call.

    Returns
    -------
    X, Y, Z : (ny, nx) ndarray
        ``X[i, j] = x_j``, ``Y[i, j] = y_i``, ``Z[i, j] = interpolator((x_j, y_i))``.

    Raises
    ------
    ValueError
        For bounds that are not four finite numbers or a shape that is not positive.

    Examples
    --------
    >>> import numpy as np
    >>> X, Y, Z = sample_grid(lambda q: q[:, 0] + 10 * q[:, 1], (0, 1, 0, 1), (3, 4))
    >>> X.shape, Y[:, 0].tolist(), Z[-1].round(6).tolist()
    ((3, 4), [0.0, 0.5, 1.0], [10.0, 10.333333, 10.666667, 11.0])
    """
    try:
        xmin, xmax, ymin, ymax = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError("bounds must be (xmin, xmax, ymin, ymax)") from None
    if not all(np.isfinite([xmin, xmax, ymin, ymax])):
        raise ValueError("bounds must be finite")
    if np.ndim(shape) == 0:
        ny = nx = int(shape)
    else:
        if len(shape) != 2:
            raise ValueError(f"shape must be an int or (ny, nx), got {shown(shape)}")
        ny, nx = (int(s) for s in shape)
    if ny < 1 or nx < 1:
        raise ValueError(f"shape must be positive, got {(ny, nx)}")
    x = np.linspace(xmin, xmax, nx)
    y = np.linspace(ymin, ymax, ny)
    X, Y = np.meshgrid(x, y)
    Z = np.empty((ny, nx))
    rows = max(1, int(max_points) // nx)
    for r0 in range(0, ny, rows):
        r1 = min(ny, r0 + rows)
        pts = np.column_stack([X[r0:r1].ravel(), Y[r0:r1].ravel()])
        Z[r0:r1] = np.asarray(interpolator(pts), dtype=float).reshape(r1 - r0, nx)
    return X, Y, Z
