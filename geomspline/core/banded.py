"""Symmetric positive definite band solves, plain or cyclic: the one solver behind the
optimal tangents of §6.1 (the tridiagonal system (6.1.4), cyclic for closed curves) and
the fairing of §6.2 (its normal equations and smoothing fits, half-width 4).

A band is given by its diagonals: ``band[w + o, i] = A[i, (i + o) mod n]`` for
|o| <= w, w = (rows - 1) / 2 (an open curve's band has no entries that wrap).
"""

import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs, dpttrf, dpttrs

__all__ = ["band_solve"]

_LIFT = 1e-100  # keeps the Schur columns of the cyclic solve out of subnormal numbers
_SHIFTS = (0.0, 1e-10, 1e-8, 1e-6)  # added to the unit diagonal when a band does not factorise


def band_solve(band, rhs, closed, pinned=None, value=None, overwrite=False):
    """Solve A x = rhs for the symmetric positive definite A given as a cyclic band
    (see the module).  ``pinned`` (n,) unknowns get x = ``value`` (their rows and
    columns are eliminated, so A stays symmetric).  Equilibrated to a unit diagonal,
    then a banded Cholesky factorisation (LAPACK pbtrf/pbtrs); a cyclic band by its
    Schur complement on the first w unknowns; small systems densely.  ``rhs`` (n,) or
    (n, m): one or m right-hand sides.  ``overwrite``: ``band`` is the caller's to spare
    (it is equilibrated in place instead of copied)."""
    w = (band.shape[0] - 1) // 2
    n = band.shape[1]
    band = band if overwrite else band.copy()
    shape = np.shape(rhs)
    rhs = np.array(rhs, dtype=float).reshape(n, -1)
    if pinned is not None and pinned.any():
        j = np.nonzero(pinned)[0]
        for o in range(-w, w + 1):  # move the pinned columns to the right-hand side, zero them
            i = j - o  # rows whose entry at offset o lies in a pinned column
            keep = (i >= 0) & (i < n)
            i, jj = (i % n, j) if closed else (i[keep], j[keep])
            rhs[i] -= (band[w + o, i] * value[jj])[:, None]
            band[w + o, i] = 0.0
        band[:, pinned] = 0.0
        band[w, pinned] = 1.0
        rhs[pinned] = value[pinned][:, None]
    diag = np.abs(band[w])
    eq = 1.0 / np.sqrt(np.where(diag > 0, diag, 1.0))  # equilibrate: unit diagonal
    if n <= 2 * w:  # the band wraps onto itself
        for o in range(-w, w + 1):
            band[w + o] *= eq * np.roll(eq, -o)
    else:  # A[i, i + o] and A[i + o, i] by eq[i] eq[i + o] (mod n), each product taken once (no rolls)
        band[w] *= eq * eq
        for o in range(1, w + 1):
            inner = eq[:n - o] * eq[o:]
            band[w + o, :n - o] *= inner
            band[w - o, o:] *= inner
            band[w + o, n - o:] *= eq[n - o:] * eq[:o]
            band[w - o, :o] *= eq[:o] * eq[n - o:]
    b = eq[:, None] * rhs

    def dense():
        a = np.zeros((n, n))
        for o in range(-w, w + 1):
            i = np.arange(n) if closed else np.arange(max(0, -o), min(n, n - o))
            np.add.at(a, (i, (i + o) % n), band[w + o, i])
        return a

    def solve(band):
        if n <= 4 * w + 2:  # the band wraps onto itself
            return np.linalg.solve(dense(), b)
        if not closed:
            return _cholesky_solve(band[w:], b)
        return _cyclic_solve(band, b, w)

    free = np.ones(n) if pinned is None else (~pinned).astype(float)
    for shift in _SHIFTS:
        # a factorisation fails once the smallest eigenvalue is below ~n eps (a weak lambda on
        # 1e6 points): raising the free points' diagonal stiffens only the slowest moves
        try:
            x = solve(band if shift == 0 else band + np.outer(np.arange(2 * w + 1) == w, shift * free))
            return (eq[:, None] * x).reshape(shape)
        except (np.linalg.LinAlgError, ValueError):
            continue
    if n <= 2000:
        return (eq[:, None] * np.linalg.lstsq(dense(), b, rcond=None)[0]).reshape(shape)
    raise np.linalg.LinAlgError(f"a band of {n} unknowns could not be factorised")


def _cyclic_solve(band, b, w):
    """The cyclic band's solve: unknowns E = 0..w-1 and I = w..n-1; A_II is a plain band,
    x_E from the Schur complement S = A_EE - A_IE^T A_II^-1 A_IE."""
    n = band.shape[1]
    lower = band[w:, w:].copy()  # lower[k, j] = A[w + j + k, w + j]
    border = np.zeros((n - w, w))  # A_IE
    for o in range(1, w + 1):
        lower[o, n - w - o:] = 0.0  # entries that wrap to E
        for e in range(w):
            i = (e - o) % n  # A[i, e] with i + o = e (mod n), i in I near its end
            if i >= w:
                border[i - w, e] += band[w + o, i]
            i = e + o  # A[i, e] below the diagonal, i in I near its start
            if w <= i < n:
                border[i - w, e] += band[w - o, i]
    a_ee = _corner(band, w)
    # A_II^-1 A_IE decays along the band into subnormal numbers, which are ~100x slower:
    # solve for A_IE + c instead (c = 1e-100; the error c A_II^-1 1 is below 1e-80, as
    # the unit diagonal and the 1e-12 regularisation bound A_II^-1 by ~1e12)
    m = b.shape[1]
    cols = np.empty((n - w, m + w), order="F")
    cols[:, :m] = b[w:]
    cols[:, m:] = border + _LIFT
    sol = _cholesky_solve(lower, cols)
    y, z = sol[:, :m], sol[:, m:]
    x_e = np.linalg.solve(a_ee - border.T @ z, b[:w] - border.T @ y)
    return np.r_[x_e, y - z @ x_e]


def _corner(band, w):
    """The leading (w, w) block of the matrix of a cyclic band (no wrap inside it)."""
    a = np.zeros((w, w))
    for i in range(w):
        for j in range(w):
            a[i, j] = band[w + j - i, i]
    return a


def _cholesky_solve(lower, rhs):
    """Solve with the symmetric positive definite band in LAPACK's lower storage
    ``lower[k, j] = A[j + k, j]`` (tridiagonal: pttrf/pttrs, its L D L^T, whose one call
    per band avoids pbtrf's per-column BLAS calls); ``LinAlgError`` if not positive
    definite."""
    if len(lower) == 2:
        d, e, info = dpttrf(lower[0], lower[1, :-1])
        if info != 0:
            raise np.linalg.LinAlgError("band not positive definite")
        x, info = dpttrs(d, e, rhs)
    else:
        c, info = dpbtrf(lower, lower=1)
        if info != 0:
            raise np.linalg.LinAlgError("band not positive definite")
        x, info = dpbtrs(c, rhs, lower=1)
    if info != 0 or not np.isfinite(x).all():
        raise np.linalg.LinAlgError("band solve failed")
    return x
