"""Scattered-data surfaces (seed section 6.5): F(x_i, y_i) = f_i  (6.5.1).

Interpolators in scipy's style: the constructor fits, a call evaluates
``(..., 2) -> (...)``.

* :class:`ShepardInterpolator` -- inverse-distance weighting (6.5.2), optionally
  restricted to data within a radius R (found with a KD-tree, never a dense matrix).
* :class:`ThinPlateSpline` -- the thin-plate spline (6.5.3)-(6.5.5), solved by the
  seed's elimination (6.5.8)-(6.5.12) with coordinate scaling and a Cholesky
  factorisation of the reduced symmetric system; ``smoothing > 0`` gives the
  smoothing spline.  Dense: O(N^2) memory, O(N^3) time, for N up to ~10^4.
* :class:`PartitionOfUnityTPS` -- the large-data mode (10^5 .. 10^6 points and more):
  local thin-plate splines on the cells of an adaptive quadtree, blended by a smooth
  (C^2) partition of unity, so that the surface is C^1 everywhere -- unlike
  ``scipy.interpolate.RBFInterpolator(neighbors=k)``, whose result jumps wherever the
  neighbour set changes.  It still interpolates every data value.
* :func:`sample_grid` -- evaluate any interpolator on a regular grid in bounded memory.
* :func:`franke` -- Franke's test function (the usual benchmark for these methods).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from . import _tps_kernel as _tk
from .validation import _complex

__all__ = [
    "ShepardInterpolator",
    "ThinPlateSpline",
    "PartitionOfUnityTPS",
    "DENSE_MAX_POINTS",
    "sample_grid",
    "fit_bspline_surface",
    "SurfaceFit",
    "franke",
]


# ------------------------------------------------------------------- validation
def _as_xy(xy, name="xy") -> np.ndarray:
    if _complex(xy):
        raise ValueError(f"{name}: complex numbers are not coordinates")
    try:
        a = np.asarray(xy, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape (N, 2): {exc}") from None
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got shape {a.shape}")
    return a


def _list_indices(idx, limit=8) -> str:
    idx = [int(i) for i in idx]
    s = ", ".join(str(i) for i in idx[:limit])
    return s + (", ..." if len(idx) > limit else "")


def _duplicate_groups(xy: np.ndarray) -> list[list[int]]:
    """Groups (lists of indices, ascending) of exactly coincident sites."""
    ox = np.argsort(xy[:, 0], kind="stable")
    xs = xy[ox, 0]
    eqx = xs[1:] == xs[:-1]
    if not eqx.any():  # the common case: all x distinct, one sort suffices
        return []
    # only sites sharing their x with another site can be duplicates
    cand = np.zeros(len(xs), dtype=bool)
    cand[1:] |= eqx
    cand[:-1] |= eqx
    sub = ox[cand]
    order = sub[np.lexsort((xy[sub, 1], xy[sub, 0]))]
    s = xy[order]
    same = (s[1:, 0] == s[:-1, 0]) & (s[1:, 1] == s[:-1, 1])
    if not same.any():
        return []
    groups: list[list[int]] = []
    k = np.flatnonzero(same)
    starts = k[np.r_[True, np.diff(k) > 1]]  # runs of equal neighbours: one group each
    for st in starts:
        en = st + 1
        while en < len(same) and same[en]:
            en += 1
        groups.append(sorted(int(i) for i in order[st:en + 1]))
    groups.sort()
    return groups


def _check_data(xy, f, *, min_points: int):
    xy = _as_xy(xy)
    if _complex(f):
        raise ValueError("f: complex values (a surface z = F(x, y) takes real values)")
    try:
        f = np.asarray(f, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"f must be a numeric array of shape (N,): {exc}") from None
    if f.ndim != 1:
        raise ValueError(f"f must have shape (N,), got shape {f.shape}")
    n = xy.shape[0]
    if f.shape[0] != n:
        raise ValueError(f"mismatched lengths: xy has {n} points but f has {f.shape[0]} values")
    if n < min_points:
        raise ValueError(f"at least {min_points} data points are needed, got {n}")
    bad = ~np.isfinite(xy).all(axis=1)
    if bad.any():
        raise ValueError("xy contains NaN or inf at index " + _list_indices(np.flatnonzero(bad)))
    bad = ~np.isfinite(f)
    if bad.any():
        raise ValueError("f contains NaN or inf at index " + _list_indices(np.flatnonzero(bad)))
    groups = _duplicate_groups(xy)
    if groups:
        parts = []
        for g in groups[:5]:
            p = xy[g[0]]
            parts.append("points " + " and ".join(str(i) for i in g)
                         + f" are all at ({p[0]:.17g}, {p[1]:.17g})")
        more = f" (and {len(groups) - 5} more groups)" if len(groups) > 5 else ""
        raise ValueError("duplicate sites: " + "; ".join(parts) + more
                         + "; remove or average them")
    return np.ascontiguousarray(xy), np.ascontiguousarray(f)


def _check_smoothing(smoothing, n: int):
    s = np.asarray(smoothing, dtype=float)
    if s.ndim > 1 or (s.ndim == 1 and s.shape[0] != n):
        raise ValueError(f"smoothing must be a scalar or have shape ({n},), got shape {s.shape}")
    if not np.all(np.isfinite(s)) or np.any(s < 0):
        raise ValueError("smoothing must be finite and >= 0")
    return float(s) if s.ndim == 0 else np.ascontiguousarray(s)


def _as_query(xy):
    """(..., 2) -> ((M, 2) array, leading shape)."""
    try:
        q = np.asarray(xy, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"query points must be numeric, shape (..., 2): {exc}") from None
    if q.ndim == 0 or q.shape[-1] != 2:
        raise ValueError(f"query points must have shape (..., 2), got shape {q.shape}")
    lead = q.shape[:-1]
    q = np.ascontiguousarray(q.reshape(-1, 2))
    if not np.isfinite(q).all():
        raise ValueError("query points contain NaN or inf at index "
                         + _list_indices(np.flatnonzero(~np.isfinite(q).all(axis=1))))
    return q, lead


def _normalisation(xy: np.ndarray):
    """Centre of the bounding box and one isotropic scale (half the larger extent).

    The thin-plate spline is invariant under translation, rotation and *uniform*
    scaling (the r^2 log s term a scaling adds is a quadratic that the orthogonality
    conditions (6.5.5) annihilate), so fitting in these coordinates gives the same
    surface, with a far better conditioned system.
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


def _finite_result(out, q):
    """``out``, or ValueError naming the first query whose value is not finite."""
    bad = ~np.isfinite(out)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"the surface is not finite at query point {i} ({q[i, 0]:.6g}, {q[i, 1]:.6g}): "
                         "out of floating-point range")
    return out


# ---------------------------------------------------------------------- franke
def franke(x, y=None):
    """Franke's bivariate test function on [0, 1]^2 (Franke 1979).

    ``franke(x, y)`` or ``franke(xy)`` with ``xy`` of shape (..., 2).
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


# -------------------------------------------------------------------- Shepard
class ShepardInterpolator:
    """Shepard's inverse-distance-weighted interpolant (6.5.2).

    ``F(p) = sum_i f_i W_i^mu / sum_i W_i^mu`` with ``W_i = 1 / |p - p_i|``.

    Parameters
    ----------
    xy : (N, 2) array_like
        Distinct, finite data sites (N >= 1; collinear sites are fine).
    f : (N,) array_like
        Data values.
    power : float, keyword-only
        The exponent mu > 0 of (6.5.2).  mu <= 1 gives cusps and corners at the sites;
        mu > 1 a C^1 surface, flat spots around the sites for large mu; the seed
        recommends mu = 2 (the default).
    radius : float or None, keyword-only
        The seed's cut-off R: only sites with ``|p - p_i| <= R`` count (W_i^mu = 0
        beyond).  They are found with a KD-tree (``scipy.spatial.cKDTree``), so the
        cost is O((N + M) log N + pairs), never N x M.  Note that the cut-off makes
        the surface jump where a site enters or leaves the disc of radius R.
    fallback_neighbors : int, keyword-only
        A query with *no* site within R is given the inverse-distance formula over
        its ``fallback_neighbors`` nearest sites (default 8, at most N), so no query
        is ever left undefined (never a silent NaN).  Ignored without a radius.

    The interpolant is exact at the sites: a query that coincides with a site
    returns its value.  Evaluation works block by block (bounded memory).
    """

    def __init__(self, xy, f, *, power: float = 2.0, radius: float | None = None,
                 fallback_neighbors: int = 8):
        self.xy, self.f = _check_data(xy, f, min_points=1)
        power = float(power)
        if not (np.isfinite(power) and power > 0):
            raise ValueError(f"power must be finite and > 0, got {power}")
        self.power = power
        if radius is not None:
            radius = float(radius)
            if not (np.isfinite(radius) and radius > 0):
                raise ValueError(f"radius must be finite and > 0, got {radius}")
        self.radius = radius
        k = int(fallback_neighbors)
        if k < 1:
            raise ValueError(f"fallback_neighbors must be >= 1, got {fallback_neighbors}")
        self.fallback_neighbors = min(k, self.xy.shape[0])
        self._tree = self._f_tree = None
        if radius is not None:
            # the tree holds the sites in Morton order: gathers of f stay cache-local
            lo = self.xy.min(axis=0)
            span = float(np.max(self.xy.max(axis=0) - lo)) or 1.0
            ic = np.minimum(((self.xy - lo) / span * 65535.0).astype(np.int64), 65535)
            perm = np.argsort(_morton(ic[:, 0], ic[:, 1]), kind="stable")
            self._tree = cKDTree(self.xy[perm], balanced_tree=False, compact_nodes=False)
            self._f_tree = self.f[perm]

    # -- helpers
    def _idw_from_distances(self, dist, idx, fvals):
        """Rows of distances (all > 0, finite) to sites idx -> IDW values."""
        dmin = dist.min(axis=1, keepdims=True)
        w = dmin / dist  # in (0, 1]: no overflow whatever the scale
        if self.power != 1.0:
            np.power(w, self.power, out=w)
        return (w * fvals[idx]).sum(axis=1) / w.sum(axis=1)

    def _brute(self, q, radius=None):
        """Dense blocks of the formula; with a radius, sites beyond it weigh 0."""
        n = self.xy.shape[0]
        out = np.empty(q.shape[0])
        rows = max(1, (1 << 20) // n)
        half = 0.5 * self.power
        r2max = None if radius is None else radius * radius
        with np.errstate(divide="ignore", invalid="ignore"):
            for a in range(0, q.shape[0], rows):
                b = min(q.shape[0], a + rows)
                d2 = cdist(q[a:b], self.xy, "sqeuclidean")
                far = None if r2max is None else d2 > r2max
                jmin = d2.argmin(axis=1)
                m = d2[np.arange(b - a), jmin]
                np.divide(m[:, None], d2, out=d2)  # (dmin/d)^2 in (0, 1]
                if half != 1.0:
                    np.power(d2, half, out=d2)
                if far is not None:
                    d2[far] = 0.0
                val = (d2 @ self.f) / d2.sum(axis=1)
                hit = m == 0.0
                val[hit] = self.f[jmin[hit]]
                if r2max is not None:
                    empty = np.flatnonzero(m > r2max)
                    if empty.size:
                        val[empty] = self._fallback(q[a:b][empty])
                out[a:b] = val
        return out

    def _fallback(self, qq):
        """IDW over the fallback_neighbors nearest sites (queries with none within R)."""
        k = self.fallback_neighbors
        dist, nn = self._tree.query(qq, k=k)
        if k == 1:
            dist, nn = dist[:, None], nn[:, None]
        return self._idw_from_distances(dist, nn, self._f_tree)  # tree order

    def _radius_chunk(self, qq):
        """Radius Shepard for one (spatially compact) block of queries."""
        m = qq.shape[0]
        R = self.radius
        mu = self.power
        fs = self._f_tree
        tq = cKDTree(qq, balanced_tree=False, compact_nodes=False)
        pairs = self._tree.sparse_distance_matrix(tq, R, output_type="ndarray")
        i = pairs["i"]
        j = np.ascontiguousarray(pairs["j"])
        v = pairs["v"]
        with np.errstate(divide="ignore", over="ignore"):
            w = np.divide(R, v)  # >= 1; inf at a site
            if mu == 2.0:
                w *= w
            elif mu != 1.0:
                np.power(w, mu, out=w)
        hit = np.flatnonzero(v == 0.0)
        if hit.size:
            w[hit] = 0.0
        np.minimum(w, 1e200, out=w)  # absurdly near a site: no overflow
        den = np.bincount(j, weights=w, minlength=m)
        fw = fs[i]
        fw *= w
        num = np.bincount(j, weights=fw, minlength=m)
        empty = den == 0.0
        den[empty] = 1.0
        val = num / den
        if hit.size:
            val[j[hit]] = fs[i[hit]]
            empty[j[hit]] = False
        if empty.any():
            e_idx = np.flatnonzero(empty)
            val[e_idx] = self._fallback(qq[e_idx])
        return val

    def _with_radius(self, q):
        m = q.shape[0]
        # pairs per query, estimated on a sample, set the block size (bounded memory);
        # a radius that takes in a large part of the data is done densely
        samp = q[:: max(1, m // 256)][:256]
        mean = float(np.mean(self._tree.query_ball_point(samp, self.radius,
                                                         return_length=True)))
        if mean > 0.25 * self.xy.shape[0]:
            return self._brute(q, radius=self.radius)
        chunk = int(np.clip((1 << 22) / max(1.0, 2.0 * mean), 256, 1 << 17))
        if m <= chunk:
            return self._radius_chunk(q)
        # blocks of queries sorted by x are compact strips: the dual-tree search
        # prunes well, memory stays bounded, and blocks run on threads (cKDTree
        # and numpy release the GIL)
        order = np.argsort(q[:, 0], kind="stable")
        qs = q[order]
        bounds = list(range(0, m, chunk)) + [m]
        res = np.empty(m)

        def job(a, b):
            res[a:b] = self._radius_chunk(qs[a:b])

        with ThreadPoolExecutor(max(1, min(_tk._MAX_WORKERS, len(bounds) - 1))) as ex:
            for fu in [ex.submit(job, a, b) for a, b in zip(bounds[:-1], bounds[1:])]:
                fu.result()
        out = np.empty(m)
        out[order] = res
        return out

    def __call__(self, xy):
        """Evaluate at query points of shape (..., 2); returns shape (...)."""
        q, lead = _as_query(xy)
        if q.shape[0] == 0:
            return np.empty(lead)
        out = self._brute(q) if self.radius is None else self._with_radius(q)
        return _finite_result(out, q).reshape(lead)


# --------------------------------------------------------------- thin plate
class ThinPlateSpline:
    """Thin-plate spline through scattered data, (6.5.3)-(6.5.5), solved as the seed does.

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
    """

    def __init__(self, xy, f, *, smoothing=0.0, max_points: int = DENSE_MAX_POINTS):
        self.xy, self.f = _check_data(xy, f, min_points=3)
        n = self.xy.shape[0]
        if n > int(max_points):
            gib = 8.0 * (n - 3) ** 2 / 2**30
            raise ValueError(
                f"ThinPlateSpline is dense: {n} points need a {n - 3}x{n - 3} matrix ({gib:.3g} GiB) and "
                f"~{n**3 / 3:.2g} flops; above max_points = {int(max_points)} use PartitionOfUnityTPS "
                f"(O(N) memory, about {_pou_memory_estimate(n) / 2**20:.0f} MiB here)")
        self.smoothing = _check_smoothing(smoothing, n)
        shift, scale = _normalisation(self.xy)
        u = (self.xy - shift) / scale
        piv = _tk.pick_pivots(u)
        lam2 = 2.0 * np.asarray(self.smoothing) / (scale * scale)
        e, g = _tk.tps_solve(u, self.f, lam2, piv=piv)
        self._shift, self._scale = shift, scale
        self._u, self._e, self._g = u, e, g
        self._xat = _tk.evaluation_matrix(u)
        self.pivots = tuple(int(i) for i in piv)
        # (6.5.4) in the caller's coordinates (see _normalisation for the algebra)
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
        q, lead = _as_query(xy)
        u = (q - self._shift) / self._scale
        out = _tk.tps_evaluate(self._u, self._e, self._g, u, xat=self._xat)
        return _finite_result(out, q).reshape(lead)


# ------------------------------------------------------- partition of unity
_D = 20  # quadtree depth limit below a top cell (2^20 cells per side)
_MAX_NESTING = 4  # nested partitions of unity (each resolves another 2^20 in scale)
_MASK = (1 << _D) - 1


def _part1by1(x):
    x = x.astype(np.uint64) & np.uint64(0xFFFFFFFF)
    x = (x | (x << np.uint64(16))) & np.uint64(0x0000FFFF0000FFFF)
    x = (x | (x << np.uint64(8))) & np.uint64(0x00FF00FF00FF00FF)
    x = (x | (x << np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    x = (x | (x << np.uint64(2))) & np.uint64(0x3333333333333333)
    x = (x | (x << np.uint64(1))) & np.uint64(0x5555555555555555)
    return x


def _morton(ix, iy):
    """Morton (Z-order) key of integer coordinates below 2^32."""
    return _part1by1(ix) | (_part1by1(iy) << np.uint64(1))


def _code(ix, iy, my):
    """Sortable key of global integer coordinates: top cell, then Morton order.

    Every quadtree cell is then one contiguous key interval."""
    top = ((ix >> _D) * my + (iy >> _D)).astype(np.uint64)
    local = _part1by1(ix & _MASK) | (_part1by1(iy & _MASK) << np.uint64(1))
    return (top << np.uint64(2 * _D)) | local


_CHILD_X = np.array([0, 1, 0, 1])
_CHILD_Y = np.array([0, 0, 1, 1])


def _split(lev, ix, iy):
    h = (np.int64(1) << (_D - lev)) // 2
    return (np.repeat(lev + 1, 4), (ix[:, None] + h[:, None] * _CHILD_X).ravel(),
            (iy[:, None] + h[:, None] * _CHILD_Y).ravel())


def _quadtree_leaves(icoord, mx, my, leaf_size, border_leaf_size):
    """Adaptive, 2:1-balanced quadtree over mx x my square top cells.

    icoord: (N, 2) integer coordinates in [0, mx 2^_D) x [0, my 2^_D).  A cell is
    split while it holds more than leaf_size points (border_leaf_size for cells on
    the border of the whole box).  Returns (level, ix0, iy0) of the leaves, which
    tile the box; a leaf of level L has side 2^(_D - L).
    """
    codes = np.sort(_code(icoord[:, 0], icoord[:, 1], my))
    tx, ty = np.meshgrid(np.arange(mx, dtype=np.int64), np.arange(my, dtype=np.int64),
                         indexing="ij")
    lev = np.zeros(mx * my, dtype=np.int64)
    ix = tx.ravel() << _D
    iy = ty.ravel() << _D
    XT, YT = mx << _D, my << _D
    out = []
    while lev.size:
        w = np.int64(1) << (_D - lev)
        start = _code(ix, iy, my)
        cnt = (np.searchsorted(codes, start + (w * w).astype(np.uint64))
               - np.searchsorted(codes, start))
        border = (ix == 0) | (iy == 0) | (ix + w == XT) | (iy + w == YT)
        limit = np.where(border, border_leaf_size, leaf_size)
        split = (cnt > limit) & (lev < _D)
        out.append((lev[~split], ix[~split], iy[~split]))
        lev, ix, iy = _split(lev[split], ix[split], iy[split])
    lev = np.concatenate([o[0] for o in out])
    ix = np.concatenate([o[1] for o in out])
    iy = np.concatenate([o[2] for o in out])
    # 2:1 balance: no leaf may touch (edge or corner) a leaf more than twice its size
    offs = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])
    for _ in range(4 * _D + 8):
        start = _code(ix, iy, my)
        order = np.argsort(start)
        sstart = start[order]
        w = np.int64(1) << (_D - lev)
        px = ix[:, None] + w[:, None] // 2 + offs[None, :, 0] * w[:, None]
        py = iy[:, None] + w[:, None] // 2 + offs[None, :, 1] * w[:, None]
        ok = (px >= 0) & (px < XT) & (py >= 0) & (py < YT)
        src = np.broadcast_to(np.arange(lev.size)[:, None], px.shape)[ok]
        px, py = px[ok], py[ok]
        hit = order[np.searchsorted(sstart, _code(px, py, my), side="right") - 1]
        big = np.unique(hit[lev[hit] < lev[src] - 1])
        if big.size == 0:
            break
        keep = np.ones(lev.size, dtype=bool)
        keep[big] = False
        nl, nx, ny = _split(lev[big], ix[big], iy[big])
        lev = np.concatenate([lev[keep], nl])
        ix = np.concatenate([ix[keep], nx])
        iy = np.concatenate([iy[keep], ny])
    return lev, ix, iy


def _bump(t):
    """1 - smoothstep5(|t|) on [-1, 1], 0 outside: C^2, with b'(0) = b''(0) = 0."""
    t = np.minimum(np.abs(t), 1.0)
    return 1.0 - t * t * t * (10.0 + t * (-15.0 + 6.0 * t))


class PartitionOfUnityTPS:
    """Large-data thin-plate surface: local TPS blended by a smooth partition of unity.

    For 10^5 .. 10^6 points and more, where a dense solve cannot go.  Fit and memory
    are O(N), evaluation O(M) (times the patch size).

    Construction
        The data's bounding box is cut into nearly square top cells, and an adaptive
        quadtree (2:1 balanced) splits those until each leaf holds at most
        ``leaf_size`` sites.  Leaf k (centre c_k, half-width h_k) gets a weight
        support, the square of half-width R_k = ``overlap`` * h_k, and a larger fit
        region, the square of half-width ``margin`` * R_k, enlarged where needed to
        hold ``min_points`` sites that are not nearly collinear.  A local thin-plate
        spline (the same elimination and Cholesky as :class:`ThinPlateSpline`, in local
        coordinates) interpolates -- or with ``smoothing`` smooths -- the sites of the
        fit region.  Leaves on the border of the box hold at most ``leaf_size``/4
        sites, and their fit regions reach 2.5 R_k along the border but only R_k
        inward: extrapolating to the edge of the box from a wide, shallow set of sites
        is markedly more accurate than from a deep one (measured on Franke's function).

    Blending
        ``F(p) = sum_k w_k(p) F_k(p) / sum_k w_k(p)`` with tensor-product weights
        ``w_k(p) = b((x - c_kx)/R_k) b((y - c_ky)/R_k)``, b(t) = 1 - (10|t|^3 - 15|t|^4
        + 6|t|^5) for |t| < 1 and 0 beyond: C^2, compactly supported.  Every point of
        the box lies in its own leaf, where w_k >= b(1/overlap)^2 > 0, so the sum
        never vanishes; patches on the border of the box keep b = 1 outward
        (b'(0) = b''(0) = 0 keeps that C^2), which covers queries outside the box.
        The weights are C^2 and every local TPS is C^1 (C^inf away from its sites), so
        F is C^1 everywhere and C^2 away from the sites.  A site lies in the fit region
        of every patch whose weight is nonzero there, and each of those interpolates
        it, so F reproduces every data value.

    Parameters
    ----------
    xy, f : as for :class:`ThinPlateSpline` (N >= 3, distinct, not all collinear).
    smoothing : float or (N,) array, scipy's convention (see ThinPlateSpline), applied
        in every patch.
    leaf_size : int -- most sites per quadtree leaf (default 48).
    overlap : float in (1, 2] -- weight support / leaf half-width (default 1.5).
    margin : float >= 1 -- fit region / weight support (default 1.6).
    min_points : int -- fewest sites in a fit region (default 24).

    Attributes
    ----------
    n_patches, patch_centers (K, 2), patch_half_widths (K, 2) (of the weight supports:
    w_k = 0 outside centre +- half-width), patch_sizes (K,) (sites per local TPS); all
    in the caller's coordinates.
    """

    # border treatment (see the class docstring)
    _border_leaf_factor = 4   # border leaves hold at most leaf_size / this
    _border_depth = 1.0       # inward depth of a border fit region / weight support
    _border_margin = 2.5      # lateral extent of a border fit region / weight support

    def __init__(self, xy, f, *, smoothing=0.0, leaf_size: int = 48, overlap: float = 1.5,
                 margin: float = 1.6, min_points: int = 24, _level: int = 0):
        self.xy, self.f = _check_data(xy, f, min_points=3)
        n = self.xy.shape[0]
        self.smoothing = _check_smoothing(smoothing, n)
        leaf_size = int(leaf_size)
        if leaf_size < 1:
            raise ValueError(f"leaf_size must be >= 1, got {leaf_size}")
        overlap = float(overlap)
        if not (1.0 < overlap <= 2.0):
            raise ValueError(f"overlap must be in (1, 2], got {overlap}")
        margin = float(margin)
        if not (margin >= 1.0 and np.isfinite(margin)):
            raise ValueError(f"margin must be >= 1, got {margin}")
        min_points = int(min_points)
        if min_points < 3:
            raise ValueError(f"min_points must be >= 3, got {min_points}")
        self.leaf_size, self.overlap, self.margin = leaf_size, overlap, margin
        self.min_points = min_points = min(min_points, n)

        shift, scale = _normalisation(self.xy)
        u = (self.xy - shift) / scale
        _tk.pick_pivots(u)  # ValueError if all sites are collinear
        self._shift, self._scale = shift, scale

        # the box: the bounding box, a hair larger, cut into mx x my top cells
        lo = u.min(axis=0)
        width = u.max(axis=0) - lo
        pad = 1e-9 * float(width.max())
        lo = lo - pad
        width = width + 2 * pad
        ratio = float(width[0] / width[1])
        mx = int(min(1024, max(1, round(ratio))))
        my = int(min(1024, max(1, round(1.0 / ratio))))
        unit = width / (np.array([mx, my], dtype=float) * (1 << _D))
        self._lo, self._unit = lo, unit
        self._zmax = np.array([mx << _D, my << _D], dtype=float)
        z = (u - lo) / unit  # quadtree coordinates: cells are integer squares
        ic = np.floor(z).astype(np.int64)
        ic[:, 0] = np.clip(ic[:, 0], 0, (mx << _D) - 1)
        ic[:, 1] = np.clip(ic[:, 1], 0, (my << _D) - 1)
        blf = max(1, leaf_size // self._border_leaf_factor)
        lev, ix, iy = _quadtree_leaves(ic, mx, my, leaf_size, blf)
        w = np.int64(1) << (_D - lev)
        cz = np.column_stack([ix + 0.5 * w, iy + 0.5 * w])
        half = 0.5 * w.astype(float)
        # border flags: -x, +x, -y, +y
        border = np.column_stack([ix == 0, ix + w == (mx << _D), iy == 0, iy + w == (my << _D)])

        tree = cKDTree(z)
        R = overlap * half  # weight supports (Chebyshev half-widths, z units)
        Rf = margin * R     # fit regions
        onb = border.any(axis=1)
        Rf[onb] = max(margin, self._border_margin) * R[onb]
        depth = np.where(onb, max(1.0, self._border_depth) * R, np.inf)
        lists = tree.query_ball_point(cz, Rf, p=np.inf, return_sorted=True)

        lam = np.asarray(self.smoothing)
        umax = float(unit.max())
        local_rtol = 1e-2
        cap = max(8 * leaf_size, 4 * min_points)
        K = cz.shape[0]
        cu = cz * unit + lo
        self._tree_z, self._z, self._u, self._n = tree, z, u, n
        self._cz, self._R, self._Rf, self._depth, self._border = cz, R, Rf, depth, border

        sites, coefs = [], []
        gs, su, vc = np.empty((K, 3)), np.empty(K), np.empty((K, 2))
        self._nested = {}
        self._level = level = int(_level)
        lam_is_array = lam.ndim > 0
        empty, overflow = [], []
        with _tk.blas_single_thread():  # thousands of small factorisations
            for k in range(K):
                idx = np.asarray(lists[k], dtype=np.intp)
                if border[k].any() and idx.size:
                    idx = idx[self._depth_mask(z[idx], cz[k], border[k], depth[k])]
                if idx.size > cap:
                    # a much denser neighbourhood: shrink the fit region toward the
                    # weight support (which it must contain), bounding the local size
                    for frac in (0.5, 0.25, 0.0):
                        rf = R[k] * (1.0 + (Rf[k] / R[k] - 1.0) * frac)
                        sub = idx[np.abs(z[idx] - cz[k]).max(axis=1) <= rf]
                        if sub.size <= cap or frac == 0.0:
                            idx, Rf[k], depth[k] = sub, rf, min(depth[k], rf)
                            break
                if idx.size <= cap and not self._support_mask(z[idx], k).any():
                    # no site to interpolate in the weight support (the empty cells around
                    # clusters): the least-squares plane of the nearest sites, no solve
                    empty.append(k)
                    sites.append(np.empty((0, 2)))
                    coefs.append(np.empty(0))
                    continue
                if idx.size <= cap:
                    # at least min_points sites (else grow), not nearly collinear (else
                    # grow, at most to `cap` sites; then ghost sites fix the linear part)
                    idx = self._grow(k, idx, min_points, local_rtol, min(cap, 2 * min_points))
                lam_k = lam[idx] if lam_is_array else float(lam)
                model = None
                if idx.size <= cap:
                    model = self._local_fit(u[idx], self.f[idx], lam_k, scale)
                if model is None:
                    # too many sites in the support (a quadtree leaf at the depth limit) or
                    # a multiscale neighbourhood: the sites of the weight support alone,
                    # by a nested partition of unity when there are many
                    inner = self._support_mask(z[idx], k)
                    if not inner.any():  # no data to interpolate here: a plausible level
                        inner = np.zeros(idx.size, dtype=bool)
                        inner[np.argmin(np.abs(z[idx] - cz[k]).max(axis=1))] = True
                    idx = idx[inner]
                    if idx.size > cap:  # one nested fit per group of overlapping such patches
                        overflow.append((k, idx))
                        sites.append(np.empty((0, 2)))
                        coefs.append(np.empty(0))
                        gs[k], vc[k], su[k] = 0.0, 0.0, 1.0
                        continue
                    lam_k = lam[idx] if lam_is_array else float(lam)
                    model = self._local_fit(u[idx], self.f[idx], lam_k, scale)
                    if model is None:
                        model = self._nested_fit(u[idx], self.f[idx], lam_k, scale, level, k)
                v, e, g, c_k, s_k = model
                sites.append(v)
                coefs.append(e)
                gs[k], vc[k], su[k] = g, c_k, s_k
        for group in self._overlapping(overflow, cz, R):
            idx = np.unique(np.concatenate([overflow[i][1] for i in group]))
            lam_k = lam[idx] if lam_is_array else float(lam)
            with _tk.blas_single_thread():
                self._nested_fit(u[idx], self.f[idx], lam_k, scale, level, overflow[group[0]][0])
            for i in group[1:]:
                self._nested[overflow[i][0]] = self._nested[overflow[group[0]][0]]
        if empty:
            empty = np.array(empty, dtype=np.intp)
            gs[empty], vc[empty], su[empty] = self._planes(u, self.f, tree.query(cz[empty], k=min_points)[1])
        del self._tree_z, self._z, self._u, self._n, self._Rf, self._depth
        self._cz, self._cu, self._R, self._su, self._vc, self._border = cz, cu, R, su, vc, border
        sizes = np.array([len(v) for v in sites], dtype=np.intp)
        self._off = np.concatenate([[0], np.cumsum(sizes)])
        self._sites = np.concatenate(sites)  # local coordinates, patch after patch
        self._coefs = np.concatenate(coefs)
        self._g = gs
        self.n_patches = K
        self.patch_centers = cu * scale + shift
        self.patch_half_widths = R[:, None] * unit[None, :] * scale
        self.patch_sizes = sizes
        for k, nested in self._nested.items():
            self.patch_sizes[k] = nested.xy.shape[0]

    def _support_mask(self, zz, k):
        """Sites (quadtree coordinates zz) where the weight of patch k is > 0: inside its
        square support (a border patch's outward extension holds no site: sites lie in
        the box)."""
        return np.abs(zz - self._cz[k]).max(axis=1) < self._R[k]

    @staticmethod
    def _overlapping(items, cz, R):
        """Groups (lists of positions in ``items`` = [(patch, sites)]) of patches whose
        weight supports overlap, directly or through others."""
        ks = np.array([k for k, _ in items], dtype=np.intp)
        left = list(range(len(ks)))
        groups = []
        while left:
            group, todo = [left.pop(0)], None
            todo = list(group)
            while todo:
                a = ks[todo.pop()]
                rest = np.array(left, dtype=np.intp)
                if rest.size == 0:
                    break
                touch = rest[np.abs(cz[ks[rest]] - cz[a]).max(axis=1) < R[ks[rest]] + R[a]]
                for t in touch.tolist():
                    left.remove(t)
                    group.append(t)
                    todo.append(t)
            groups.append(group)
        return groups

    @staticmethod
    def _planes(u, f, near):
        """Least-squares planes through the sites near[k] (rows of indices), one per
        patch, batched: (g (K, 3), centre (K, 2), scale (K,)) of local models without
        kernel terms (min-norm where the sites are collinear)."""
        near = near.reshape(len(near), -1)
        p = u[near]  # (K, m, 2)
        lo, hi = p.min(axis=1), p.max(axis=1)
        c = 0.5 * (lo + hi)
        s = 0.5 * np.max(hi - lo, axis=1)
        s = np.where(s > 0, s, 1.0)
        v = (p - c[:, None]) / s[:, None, None]
        a = np.concatenate([np.ones(v.shape[:2] + (1,)), v], axis=2)  # (K, m, 3)
        ata = np.swapaxes(a, 1, 2) @ a
        ata += 1e-12 * np.eye(3) * np.trace(ata, axis1=1, axis2=2)[:, None, None]  # collinear: min-norm-like
        g = np.linalg.solve(ata, np.swapaxes(a, 1, 2) @ f[near][:, :, None])
        return g[:, :, 0], c, s

    @staticmethod
    def _local_fit(uu, ff, lam, scale):
        """Local TPS through sites uu (internal coordinates), in coordinates centred and
        scaled on those sites -> (v, e, g, centre, scale); None if the solve fails its
        residual check.  Fewer than 3 sites give their polynomial interpolant (constant /
        linear); (nearly) collinear sites get two ghost sites off their line, valued by
        the line's least-squares fit, which fix the otherwise undetermined linear part."""
        n = uu.shape[0]
        lo, hi = uu.min(axis=0), uu.max(axis=0)
        c = 0.5 * (lo + hi)
        s = 0.5 * float(np.max(hi - lo))
        if not s > 0:
            s = 1.0
        v = (uu - c) / s
        if n <= 2:
            g = np.zeros(3)
            if n == 2:
                d = v[1] - v[0]
                slope = (ff[1] - ff[0]) / float(d @ d) * d  # min-norm linear interpolant
                g[1:] = slope
                g[0] = ff[0] - slope @ v[0]
            elif n == 1:
                g[0] = ff[0]
            return np.empty((0, 2)), np.empty(0), g, c, s
        ratio, piv = _tk.collinearity(v)
        lam2 = 2.0 * np.asarray(lam) / (scale * s) ** 2
        if ratio <= 1e-6:
            i1, i2 = piv[0], piv[1]
            axis = v[i2] - v[i1]
            axis /= np.linalg.norm(axis)
            t = (v - v[i1]) @ axis
            tm, fm = t.mean(), ff.mean()
            dt = t - tm
            slope = float(dt @ (ff - fm)) / max(float(dt @ dt), np.finfo(float).tiny)
            mid = 0.5 * (v[i1] + v[i2])
            normal = np.array([-axis[1], axis[0]])
            ghosts = mid + np.array([normal, -normal])
            v = np.vstack([v, ghosts])
            ff = np.concatenate([ff, fm + slope * ((ghosts - v[i1]) @ axis - tm)])
            if np.ndim(lam2):
                lam2 = np.concatenate([lam2, [0.0, 0.0]])
            piv = _tk.collinearity(v)[1]
        try:
            e, g = _tk.tps_solve(v, ff, lam2, piv=piv)
        except _tk.SingularSystemError:
            return None
        return v, e, g, c, s

    def _nested_fit(self, uu, ff, lam, scale, level, k):
        """A nested PartitionOfUnityTPS on sites too many or too multiscale for one local
        TPS (its own quadtree, normalised to these sites, resolves another 2^20)."""
        if level >= _MAX_NESTING or uu.shape[0] < 3:
            raise _tk.SingularSystemError(
                f"PartitionOfUnityTPS: patch {k} ({uu.shape[0]} sites) cannot be fitted even "
                f"after {level} nested levels: near-duplicate sites with different values?")
        smoothing = np.asarray(lam) / scale**2 if np.ndim(lam) else float(lam) / scale**2
        nested = PartitionOfUnityTPS(uu, ff, smoothing=smoothing, leaf_size=self.leaf_size,
                                     overlap=self.overlap, margin=self.margin,
                                     min_points=self.min_points, _level=level + 1)
        self._nested[k] = nested
        return np.empty((0, 2)), np.empty(0), np.zeros(3), np.zeros(2), 1.0

    def _grow(self, k, idx, min_points, rtol, cap):
        """Enlarge fit region k until it holds min_points sites that are not nearly
        collinear, but past min_points to at most ``cap`` sites; returns the sites."""
        tree, z, n = self._tree_z, self._z, self._n
        u = self._u
        cz, b = self._cz[k], self._border[k]
        rf, dep = self._Rf[k], self._depth[k]
        while True:
            if idx.size >= min_points:
                if idx.size >= min(cap, n) or _tk.collinearity(u[idx])[0] > rtol:
                    break
                rf *= 1.5
                dep *= 1.5
            else:
                dk = float(np.max(tree.query(cz, k=min_points, p=np.inf)[0]))
                rf = max(1.1 * rf, dk * (1 + 1e-9))
                dep = max(1.5 * dep, dk * (1 + 1e-9))
            grown = np.asarray(tree.query_ball_point(cz, rf, p=np.inf, return_sorted=True),
                               dtype=np.intp)
            if b.any() and grown.size:
                grown = grown[self._depth_mask(z[grown], cz, b, dep)]
            if grown.size > cap and idx.size >= min_points:
                break  # growing further would pass the cap: keep what we have
            idx = grown
        self._Rf[k], self._depth[k] = rf, dep
        return idx

    @staticmethod
    def _depth_mask(zz, c, b, depth):
        """Sites of a border patch within `depth` of its centre, inward."""
        m = np.ones(zz.shape[0], dtype=bool)
        if b[0]:
            m &= zz[:, 0] - c[0] <= depth
        if b[1]:
            m &= c[0] - zz[:, 0] <= depth
        if b[2]:
            m &= zz[:, 1] - c[1] <= depth
        if b[3]:
            m &= c[1] - zz[:, 1] <= depth
        return m

    def _local(self, k, uu):
        """Local model k at internal coordinates uu."""
        nested = self._nested.get(k)
        if nested is not None:
            return nested._eval(uu)
        v = (uu - self._vc[k]) / self._su[k]
        a, b = self._off[k], self._off[k + 1]
        if a == b:
            g = self._g[k]
            return g[0] + v @ g[1:]
        return _tk.tps_evaluate(self._sites[a:b], self._coefs[a:b], self._g[k], v, workers=1)

    def _weights(self, k, t):
        wx = _bump(t[:, 0])
        wy = _bump(t[:, 1])
        b = self._border[k]
        if b[0]:
            wx[t[:, 0] < 0] = 1.0
        if b[1]:
            wx[t[:, 0] > 0] = 1.0
        if b[2]:
            wy[t[:, 1] < 0] = 1.0
        if b[3]:
            wy[t[:, 1] > 0] = 1.0
        return wx * wy

    def __call__(self, xy):
        """Evaluate at query points of shape (..., 2); returns shape (...)."""
        q, lead = _as_query(xy)
        m_all = q.shape[0]
        out = np.empty(m_all)
        chunk = 1 << 18
        with _tk.blas_single_thread():  # many small products
            for a in range(0, m_all, chunk):
                b = min(m_all, a + chunk)
                out[a:b] = self._eval(q[a:b])
        return _finite_result(out, q).reshape(lead)

    def _eval(self, q):
        u = (q - self._shift) / self._scale
        z = (u - self._lo) / self._unit
        # candidates from the query clipped into the box (a superset of the patches
        # whose weight is nonzero, border patches' outward extension included)
        zc = np.clip(z, 0.0, self._zmax)
        lists = cKDTree(zc).query_ball_point(self._cz, self._R, p=np.inf,
                                             return_sorted=False)
        m = q.shape[0]
        num = np.zeros(m)
        den = np.zeros(m)
        for k, lst in enumerate(lists):
            if not lst:
                continue
            idx = np.asarray(lst, dtype=np.intp)
            w = self._weights(k, (z[idx] - self._cz[k]) / self._R[k])
            nz = w > 0
            if not nz.all():
                idx, w = idx[nz], w[nz]
                if idx.size == 0:
                    continue
            val = self._local(k, u[idx])
            num[idx] += w * val
            den[idx] += w
        bad = den <= 0
        if bad.any():  # pragma: no cover - the cover argument says this cannot happen
            sel_all = np.flatnonzero(bad)
            kk_all = np.argmin(cdist(z[bad], self._cz, "chebyshev"), axis=1)
            for kk in np.unique(kk_all):
                sel = sel_all[kk_all == kk]
                num[sel] = self._local(kk, u[sel])
                den[sel] = 1.0
        return num / den


# ------------------------------------------------------- B-spline surfaces
class SurfaceFit:
    """Result of :func:`fit_bspline_surface`: the bicubic B-spline z = S(x, y) with full
    knot vectors ``tx``, ``ty`` and coefficients ``c`` (len(tx)-4, len(ty)-4) in scipy's
    FITPACK layout, the achieved ``deviation`` max |S(x_i, y_i) - z_i| over the samples,
    ``tol`` and the number of refinement ``rounds``.  Call it with (..., 2) points."""

    def __init__(self, tx, ty, c, deviation, tol, rounds):
        self.tx, self.ty, self.c = tx, ty, c
        self.deviation, self.tol, self.rounds = float(deviation), float(tol), rounds

    def __call__(self, xy):
        q, lead = _as_query(xy)
        return _finite_result(_bspline_rows(self.tx, self.ty, q) @ self.c.ravel(), q).reshape(lead)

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


def fit_bspline_surface(xy, z, tol, *, bounds=None, start=8, max_knots=1025, rounds=30, function=None):
    """Adaptive least-squares bicubic B-spline surface z = S(x, y) within ``tol`` of samples.

    Starts with ``start`` uniform knot intervals per side over ``bounds`` (default: the
    samples' box), solves the least-squares problem (with a tiny second-difference
    penalty so that cells without samples stay smooth), and halves every knot interval,
    in x and in y, that holds a point missed by more than ``tol``: knots go where the
    error is.  Stops when every point is within ``tol``; ``max_knots`` (knot lines per
    side) caps the refinement, and reaching it without ``tol`` is a ValueError that
    names the deviation achieved.

    ``function`` (a callable (M, 2) -> (M,), e.g. an interpolator) adds, in every round,
    its values on the knot lines and interval midpoints to the samples, and the error is
    also checked at the quarter points of every knot cell, so the surface follows the
    function between the samples too.  Returns a :class:`SurfaceFit` whose ``deviation``
    is the achieved maximum error over all points checked.
    """
    xy = _as_xy(xy)
    z = np.asarray(z, dtype=float).reshape(-1)
    if z.shape[0] != xy.shape[0] or (function is None and xy.shape[0] < 16):
        raise ValueError(f"need matching xy (N, 2) and z (N,) with N >= 16, got {xy.shape} and {z.shape}")
    if not (np.isfinite(xy).all() and np.isfinite(z).all()):
        raise ValueError("samples contain NaN or inf")
    tol = float(tol)
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a finite number > 0, got {tol!r}")
    max_knots = int(max_knots)
    if max_knots < 2:
        raise ValueError(f"max_knots must be >= 2, got {max_knots}")
    if bounds is None:
        if xy.shape[0] == 0:
            raise ValueError("bounds are needed without samples")
        bounds = (xy[:, 0].min(), xy[:, 0].max(), xy[:, 1].min(), xy[:, 1].max())
    x0, x1, y0, y1 = (float(b) for b in bounds)
    if not (np.isfinite([x0, x1, y0, y1]).all() and x0 < x1 and y0 < y1):
        raise ValueError(f"bounds must be finite with xmin < xmax and ymin < ymax, got {bounds!r}")
    inside = (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)
    xy, z = xy[inside], z[inside]

    def values(q):
        v = np.asarray(function(q), dtype=float).reshape(-1)
        if v.shape[0] != q.shape[0] or not np.isfinite(v).all():
            raise ValueError("the function returned non-finite values (or not one per point)")
        return v

    nstart = max(1, min(int(start), max_knots - 1))
    kx, ky = np.linspace(x0, x1, nstart + 1), np.linspace(y0, y1, nstart + 1)
    relief = data_scale_of(z) if z.size else 1.0
    worst = np.inf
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
        worst = float(err.max()) if err.size else 0.0
        if worst <= tol:
            return SurfaceFit(tx, ty, c, worst, tol, r)
        bad = err > tol  # refine where the error is: every interval holding a miss
        ix = np.unique(np.clip(np.searchsorted(kx, check[bad, 0], side="right") - 1, 0, len(kx) - 2))
        iy = np.unique(np.clip(np.searchsorted(ky, check[bad, 1], side="right") - 1, 0, len(ky) - 2))
        new_x, new_y = 0.5 * (kx[ix] + kx[ix + 1]), 0.5 * (ky[iy] + ky[iy + 1])
        grow_x, grow_y = len(kx) + len(new_x) <= max_knots, len(ky) + len(new_y) <= max_knots
        if not (grow_x or grow_y):
            break
        if grow_x:
            kx = np.union1d(kx, new_x)
        if grow_y:
            ky = np.union1d(ky, new_y)
    raise ValueError(f"the B-spline surface is still {worst:.3g} ({worst / relief:.2g} of the relief) from "
                     f"the data with {len(kx)}x{len(ky)} knot lines (tol {tol:g}); raise max_knots "
                     f"(now {max_knots}) or tol")


def data_scale_of(z):
    """Relief of the values z (their range; max |z| if flat; 1 if all zero)."""
    return _tk.data_scale(z)


# ---------------------------------------------------------------- sampling
def sample_grid(interpolator, bounds, shape, *, max_points: int = 1 << 18):
    """Evaluate ``interpolator`` on a regular grid, in bounded memory.

    Parameters
    ----------
    interpolator : callable mapping (M, 2) points to (M,) values (any interpolator
        here, or scipy's).
    bounds : (xmin, xmax, ymin, ymax)
    shape : int or (ny, nx) -- the grid's array shape (rows follow y, columns x).
    max_points : most points passed to ``interpolator`` in one call.

    Returns
    -------
    X, Y, Z : (ny, nx) arrays, ``X[i, j] = x_j``, ``Y[i, j] = y_i``,
        ``Z[i, j] = interpolator((x_j, y_i))``.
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
            raise ValueError(f"shape must be an int or (ny, nx), got {shape!r}")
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
