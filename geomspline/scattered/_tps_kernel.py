"""Low-level thin-plate-spline machinery of :mod:`geomspline.scattered` (private).

Everything here works in *internal* coordinates (already shifted and scaled so that
the sites lie in about [-1, 1]^2) and with the kernel

    K(r) = r^2 log(r^2) = 2 * (r^2 log r),

which saves one multiplication per kernel value.  With data f and a diagonal
regularisation ``lam2`` the solved system is

    (K + diag(lam2)) e + P^T g = f,      P e = 0,      P = [1; u; v]  (3 x N),

so that the interpolant is ``g0 + g1 u + g2 v + sum_i e_i K(|x - x_i|)``.  The
caller converts (e, g) into the coefficients (c, d) of the book's form (6.5.4)
(``d = 2 e`` in internal coordinates) and passes ``lam2 = 2 * smoothing / scale^2``.

The solve follows §6.5, (6.5.7)-(6.5.12): three far-apart, non-collinear
*pivot* sites carry the polynomial part.  With B1 (3x3) and B2 (3 x N-3) the
columns of P for the pivots and the remaining sites, the orthogonality conditions
(6.5.5) give  Z2 = M Z3  with  M = -B1^{-1} B2,  and eliminating Z1, Z2 leaves the
symmetric (N-3) x (N-3) system

    A~ Z3 = G3 + M^T G2,   A~ = A22 + M^T A12 + A12^T M + M^T A11 M      (6.5.12)

(the book writes M^T = -B2^T (B1^T)^{-1}).  A~ = V^T A V with V = [M; I] a basis
of the null space of P; the TPS kernel is conditionally positive definite of order 2,
so A~ is positive definite (adding lam2 >= 0 keeps it so) and is factored by
Cholesky (LAPACK dpotrf: half the flops of the LU that a general solver uses).
A~ is built in place in one (N-3) x (N-3) array (for N > 1027 only its lower
triangle: the kernel block by block in cache, then a BLAS syr2k rank-6 update).
Finally Z1 = g follows from the three pivot rows, B1^T g = G2 - A11 Z2 - A12 Z3.
If Cholesky breaks down (numerically singular: e.g. near-duplicate sites) the same
reduced system is rebuilt and factored by Bunch-Kaufman LDL^T (dsytrf; LU where scipy
wraps no dsytrs).  Every solve is
checked at the sites and refined with its factorisation; a system that still misses its
data beyond ``RESIDUAL_RTOL`` of their range raises ``SingularSystemError``.
"""

from __future__ import annotations

import contextlib
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.linalg import lapack as _lapack
from scipy.linalg import blas as _blas
from scipy.spatial.distance import cdist

from ..core._blas import blas_single_thread


__all__ = [
    "COLLINEAR_RTOL",
    "RESIDUAL_RTOL",
    "SingularSystemError",
    "blas_single_thread",
    "collinearity",
    "data_scale",
    "evaluation_matrix",
    "kernel_block",
    "pick_pivots",
    "refuse_collinear",
    "tps_evaluate",
    "tps_solve",
]

#: sites whose largest distance from the line through the two farthest-apart sites
#: is below this fraction of that distance count as collinear (no unique TPS).
COLLINEAR_RTOL = 1e-9

_TINY = 1e-300  # log(max(r2, _TINY)) is finite; r2 * log(...) = 0 at r2 = 0

# squared distance (internal coordinates, sites in ~[-1, 1]^2) below which a query's row
# of kernel values is computed from exact differences instead of the expanded product
_NEAR_R2 = 1e-6
# elements per evaluation block (rows x sites): small enough to stay in cache
_EVAL_BLOCK = 1 << 16
# kernel evaluations (queries x sites) above which evaluation uses threads
_THREAD_MIN_WORK = 1 << 22
MAX_WORKERS = max(1, min(8, os.cpu_count() or 1))
# up to this many sites a fit runs BLAS single-threaded: threads gain little there,
# and on a machine shared with other busy processes OpenBLAS's multi-threaded dpotrf
# is erratic (single calls 10-20x slower than usual were seen), single-threaded not
_SMALL_SOLVE = 3500


class SingularSystemError(ValueError):
    """The TPS system is numerically singular (e.g. near-duplicate sites)."""


# --------------------------------------------------------------------------- pivots
def collinearity(u: np.ndarray) -> tuple[float, tuple[int, int, int]]:
    """Pick three far-apart sites and measure how far the set is from collinear.

    Returns ``(ratio, (i1, i2, i3))``: i1 is the site farthest from the centroid,
    i2 the site farthest from i1, i3 the site farthest from the line i1-i2, and
    ratio = dist(i3, line) / |i2 - i1| (0 for collinear sites).  This greedy choice
    makes the triangle (hence B1) well conditioned, as §6.5 asks.
    """
    cen = u.mean(axis=0)
    i1 = int(np.argmax(((u - cen) ** 2).sum(axis=1)))
    d1 = u - u[i1]
    i2 = int(np.argmax((d1 * d1).sum(axis=1)))
    ax = u[i2] - u[i1]
    length = float(np.hypot(ax[0], ax[1]))
    if length == 0.0:
        return 0.0, (i1, i2, i2)
    cross = np.abs(d1[:, 0] * ax[1] - d1[:, 1] * ax[0])
    i3 = int(np.argmax(cross))
    return float(cross[i3]) / (length * length), (i1, i2, i3)


def pick_pivots(u: np.ndarray) -> tuple[int, int, int]:
    """Three far-apart, non-collinear sites; ValueError when all are collinear."""
    ratio, piv = collinearity(u)
    refuse_collinear(ratio)
    return piv


def refuse_collinear(ratio: float) -> None:
    """ValueError when :func:`collinearity`'s ratio says all sites are collinear."""
    if not ratio > COLLINEAR_RTOL:
        raise ValueError(
            "all points are collinear (to a relative tolerance of %g): the thin-plate "
            "spline has no unique solution (its linear part is undetermined)"
            % COLLINEAR_RTOL
        )


# --------------------------------------------------------------------------- kernel
def kernel_block(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exact K(|a_i - b_j|) = r^2 log r^2 (r = 0 gives 0), small inputs."""
    r2 = cdist(a, b, "sqeuclidean")
    tmp = np.maximum(r2, _TINY)
    np.log(tmp, out=tmp)
    r2 *= tmp
    return r2


def _build_lower(u2: np.ndarray, K: np.ndarray) -> None:
    """Fill the lower triangle (C order) of K with K(|u_i - u_j|), blockwise."""
    n = u2.shape[0]
    bs = max(8, min(512, (1 << 17) // max(n, 1)))
    flat = np.empty(bs * n)
    tmpf = np.empty(bs * n)
    for i0 in range(0, n, bs):
        i1 = min(n, i0 + bs)
        m = (i1 - i0) * i1
        buf = flat[:m].reshape(i1 - i0, i1)
        tmp = tmpf[:m].reshape(i1 - i0, i1)
        cdist(u2[i0:i1], u2[:i1], "sqeuclidean", out=buf)
        np.maximum(buf, _TINY, out=tmp)
        np.log(tmp, out=tmp)
        buf *= tmp
        K[i0:i1, :i1] = buf


def _reduced_system(u, f, lam2, piv):
    """Build A~ of (6.5.12) in one (N-3)^2 array, and what the back substitution needs.

    A~ is returned as the Fortran view of a C array; its upper triangle (the C lower
    one) is the valid one.
    """
    n_all = u.shape[0]
    piv = np.asarray(piv, dtype=np.intp)
    rest = np.delete(np.arange(n_all), piv)
    u1 = u[piv]
    u2 = u[rest]
    n = rest.size

    B1 = np.ones((3, 3))
    B1[1:] = u1.T
    B1inv = np.linalg.inv(B1)
    # M = -B1^{-1} B2 with B2 = [1 ... 1; x_4 ... x_N; y_4 ... y_N]
    M = -(B1inv[:, :1] + B1inv[:, 1:] @ u2.T)  # (3, n), C-contiguous

    K1 = kernel_block(u1, u)  # (3, N): pivot rows of the kernel matrix
    K11 = K1[:, piv]
    K12 = K1[:, rest]
    scalar_lam = np.ndim(lam2) == 0
    if scalar_lam:
        K11[np.diag_indices(3)] += float(lam2)
    else:
        lam2 = np.asarray(lam2, dtype=float)
        K11[np.diag_indices(3)] += lam2[piv]

    if n <= 1024:
        K = kernel_block(u2, u2)  # small: the full matrix at once
    else:
        # zeros, not empty: the unused triangle must not hold garbage (denormals or
        # NaN there slow OpenBLAS's blocked kernels down by orders of magnitude)
        K = np.zeros((n, n))
        _build_lower(u2, K)
    if scalar_lam:
        if lam2:
            K.flat[::n + 1] += float(lam2)
    else:
        K.flat[::n + 1] += lam2[rest]

    W = K12 + 0.5 * (K11 @ M)  # (3, n)
    # A~ = K + M^T W + W^T M : a symmetric rank-6 update of one triangle (BLAS syr2k).
    # K.T is the Fortran view of K; its upper triangle is K's lower one.
    KF = K.T
    if n > 0:
        res = _blas.dsyr2k(1.0, M.T, W.T, beta=1.0, c=KF, trans=0, lower=0, overwrite_c=1)
        if not np.shares_memory(res, K):  # pragma: no cover - defensive
            KF = res
    G2 = f[piv]
    rhs = f[rest] + G2 @ M
    return KF, rhs, M, K11, K12, B1inv, G2, rest, piv


#: interpolation residual allowed after a solve, relative to the data's range: the
#: solution is refined (at most REFINE_STEPS steps) until F(x_i) + lam2_i e_i - f_i is
#: within it at every site, else SingularSystemError names the sites that cause it
RESIDUAL_RTOL = 1e-6
REFINE_STEPS = 3
# above this many sites the dense factorisation runs with ONE BLAS thread: OpenBLAS's
# threaded dpotrf crashed the process on a 16,000^2 matrix here, a single thread did not
_THREADED_MAX = 8000


def data_scale(f) -> float:
    """The scale residuals are measured against: the range of f (else max |f|, else 1)."""
    f = np.asarray(f, dtype=float)
    if f.size == 0:
        return 1.0
    span = float(np.ptp(f))
    return span if span > 0 else (float(np.max(np.abs(f))) or 1.0)


def tps_solve(u: np.ndarray, f: np.ndarray, lam2=0.0, piv=None, *, rtol=RESIDUAL_RTOL):
    """Solve the (smoothing) TPS system in internal coordinates, checked at the sites.

    Parameters
    ----------
    u : (N, 2) float array of distinct, non-collinear sites (scaled to ~[-1, 1]^2)
    f : (N,) data
    lam2 : float or (N,) array added to the diagonal of the r^2 log r^2 kernel
    piv : optional pivot triple (else :func:`pick_pivots`)
    rtol : largest residual (F(x_i) + lam2_i e_i - f_i) relative to ``data_scale(f)``;
        the solution is refined with the same factorisation until it holds, else
        :class:`SingularSystemError` (naming the nearest sites) is raised.

    Returns ``(e, g)`` with interpolant ``g0 + g1 u + g2 v + sum e_i r_i^2 log r_i^2``.
    """
    u = np.ascontiguousarray(u, dtype=float)
    f = np.asarray(f, dtype=float)
    if piv is None:
        piv = pick_pivots(u)
    n = u.shape[0]
    single = n <= _SMALL_SOLVE or n > _THREADED_MAX
    with blas_single_thread() if single else contextlib.nullcontext():
        solve = _factor(u, lam2, piv)
        e, g = solve(f)
        lam_diag = np.broadcast_to(np.asarray(lam2, dtype=float), (n,))
        bound = rtol * data_scale(f)
        if n <= 1024:  # small: the exact kernel matrix at once (as the evaluation would)
            K = kernel_block(u, u)

            def at_sites(e, g):
                return K @ e + g[0] + g[1] * u[:, 0] + g[2] * u[:, 1]
        else:
            xat = evaluation_matrix(u)

            def at_sites(e, g):
                return tps_evaluate(u, e, g, u, xat=xat, workers=1 if single else None)
        for step in range(REFINE_STEPS + 1):
            if not (np.isfinite(e).all() and np.isfinite(g).all()):
                worst, r = np.inf, None
                break
            r = at_sites(e, g) + lam_diag * e - f
            worst = float(np.max(np.abs(r)))
            if worst <= bound or step == REFINE_STEPS:
                break
            de, dg = solve(r)
            e, g = e - de, g - dg
    if not worst <= bound:
        raise SingularSystemError(_residual_message(u, r, worst, bound))
    return e, g


def _residual_message(u, r, worst, bound):
    """Which sites the failed solve misses, and the nearest pair of sites near them."""
    from scipy.spatial import cKDTree

    tree = cKDTree(u)
    d, j = tree.query(u, k=2)
    near = int(np.argmin(d[:, 1]))
    i = near if r is None else int(np.argmax(np.abs(r)))
    di, ji = (d[i, 1], j[i, 1])
    span = float(np.max(np.ptp(u, axis=0))) or 1.0
    miss = "gives non-finite coefficients" if r is None else \
        f"misses site {i} by {worst:.3g} (allowed {bound:.3g})"
    return (f"the thin-plate spline system is numerically singular: the solution {miss}; "
            f"site {i} is {di / span:.2g} (relative) from site {int(ji)}, and the nearest sites are "
            f"{near} and {int(j[near, 1])}, {d[near, 1] / span:.2g} apart: merge or average "
            "near-duplicate sites, fit very different scales separately, or use smoothing > 0")


def _factor(u, lam2, piv):
    """Factor the reduced system (6.5.12) once; returns solve(f) -> (e, g).

    Cholesky (dpotrf); if it breaks down, the same system is rebuilt and factored by
    Bunch-Kaufman LDL^T (dsytrf)."""
    KF, _, M, K11, K12, B1inv, _, rest, piv = _reduced_system(u, np.zeros(u.shape[0]), lam2, piv)
    n = rest.size
    kind = "none"
    if n > 0:
        c, info = _lapack.dpotrf(KF, lower=0, overwrite_a=1, clean=0)
        kind = "chol"
        if info != 0:
            del KF, c
            # LDL^T reads the same (Fortran upper = C lower) triangle
            KF = _reduced_system(u, np.zeros(u.shape[0]), lam2, piv)[0]
            if hasattr(_lapack, "dsytrs"):
                c, ipiv, info = _lapack.dsytrf(KF, lower=0, overwrite_a=1)
                kind = "ldl"
            else:  # scipy < 1.11 wraps no dsytrs: LU of the full symmetric matrix
                full = np.triu(KF)
                full += np.triu(full, 1).T
                del KF
                c, ipiv, info = _lapack.dgetrf(full, overwrite_a=1)
                kind = "lu"
            if info != 0:
                raise SingularSystemError(
                    "the thin-plate spline system is numerically singular "
                    "(near-duplicate sites?)")

    def solve(f):
        f = np.asarray(f, dtype=float)
        g2 = f[piv]
        rhs = f[rest] + g2 @ M
        if kind == "chol":
            z3, info = _lapack.dpotrs(c, rhs[:, None], lower=0)
        elif kind == "ldl":
            z3, info = _lapack.dsytrs(c, ipiv, rhs[:, None], lower=0)
        elif kind == "lu":
            z3, info = _lapack.dgetrs(c, ipiv, rhs[:, None])
        else:
            z3, info = np.zeros((0, 1)), 0
        z3 = z3[:, 0]
        z2 = M @ z3
        g = B1inv.T @ (g2 - K11 @ z2 - K12 @ z3)  # B1^T g = G2 - A11 Z2 - A12 Z3
        e = np.empty(u.shape[0])
        e[piv] = z2
        e[rest] = z3
        return e, g

    return solve


# ------------------------------------------------------------------------ evaluate
def _eval_range(xat, e, g, q, out, i0, i1, sites):
    n = xat.shape[1]
    rows = max(1, _EVAL_BLOCK // max(n, 1))
    buf = np.empty((rows, n))
    tmp = np.empty((rows, n))
    qa = np.empty((rows, 4))
    qa[:, 3] = 1.0
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for a in range(i0, i1, rows):
            b = min(i1, a + rows)
            m = b - a
            qq = q[a:b]
            qa[:m, :2] = qq
            qa[:m, 2] = qq[:, 0] * qq[:, 0] + qq[:, 1] * qq[:, 1]
            bb = buf[:m]
            tt = tmp[:m]
            # r^2 = |q|^2 + |x|^2 - 2 q.x as ONE small matrix product (K = 4)
            np.dot(qa[:m], xat, out=bb)
            near = bb.min(axis=1) < _NEAR_R2
            np.log(bb, out=tt)
            np.multiply(tt, bb, out=tt)
            o = out[a:b]
            np.dot(tt, e, out=o)
            bad = near | ~np.isfinite(o)
            if bad.any():
                # r^2 from |q|^2 + |x|^2 - 2 q.x has an absolute error ~1e-16: next to a
                # site (r^2 < _NEAR_R2) that is a large relative error, which the huge
                # coefficients of near-duplicate sites would amplify: redo exactly
                idx = np.flatnonzero(bad)
                o[idx] = kernel_block(qq[idx], sites) @ e
    out[i0:i1] += g[0] + g[1] * q[i0:i1, 0] + g[2] * q[i0:i1, 1]


def evaluation_matrix(sites: np.ndarray) -> np.ndarray:
    """(4, n) matrix [-2x; -2y; 1; |x|^2] used by :func:`tps_evaluate`."""
    s = np.ascontiguousarray(sites, dtype=float)
    xat = np.empty((4, s.shape[0]))
    xat[0] = -2.0 * s[:, 0]
    xat[1] = -2.0 * s[:, 1]
    xat[2] = 1.0
    xat[3] = s[:, 0] * s[:, 0] + s[:, 1] * s[:, 1]
    return xat


def tps_evaluate(sites, e, g, q, xat=None, workers=None):
    """Evaluate ``g0 + g1 u + g2 v + sum e_i K(|q - x_i|)`` at q (m, 2).

    One small matrix product gives a block of r^2, then log, multiply and a single
    matrix-vector product, block by block in cache; large jobs run on threads
    (numpy and BLAS release the GIL).  Rows where cancellation made r^2 <= 0 (a query
    on or extremely close to a site) are recomputed with exact differences.
    """
    sites = np.ascontiguousarray(sites, dtype=float)
    q = np.ascontiguousarray(q, dtype=float)
    e = np.ascontiguousarray(e, dtype=float)
    if xat is None:
        xat = evaluation_matrix(sites)
    m = q.shape[0]
    out = np.empty(m)
    if m == 0:
        return out
    n = sites.shape[0]
    nw = MAX_WORKERS if workers is None else max(1, int(workers))
    nw = min(nw, max(1, (m * n) // _THREAD_MIN_WORK), m)
    if nw <= 1:
        with blas_single_thread():  # small blocks: BLAS threads cannot help
            _eval_range(xat, e, g, q, out, 0, m, sites)
    else:
        bounds = np.linspace(0, m, nw + 1).astype(int)
        with blas_single_thread(), ThreadPoolExecutor(nw) as ex:
            futs = [ex.submit(_eval_range, xat, e, g, q, out, int(bounds[k]),
                              int(bounds[k + 1]), sites) for k in range(nw)]
            for fu in futs:
                fu.result()
    return out

