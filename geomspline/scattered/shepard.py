"""Shepard's inverse-distance-weighted interpolant (Wang & Wang, Computational Geometry, §6.5, (6.5.2))."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from ..core.validation import as_query_points, as_scattered_data, finite_surface_values
from . import _tps_kernel as _tk
from .quadtree import morton

__all__ = ["ShepardInterpolator"]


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
        mu > 1 a C^1 surface, flat spots around the sites for large mu; §6.5
        recommends mu = 2 (the default).
    radius : float or None, keyword-only
        The cut-off R of §6.5: only sites with ``|p - p_i| <= R`` count (W_i^mu = 0
        beyond).  They are found with a KD-tree (``scipy.spatial.cKDTree``), so the
        cost is O((N + M) log N + pairs), never N x M.  Note that the cut-off makes
        the surface jump where a site enters or leaves the disc of radius R.
    fallback_neighbors : int, keyword-only
        A query with *no* site within R is given the inverse-distance formula over
        its ``fallback_neighbors`` nearest sites (default 8, at most N), so no query
        is ever left undefined (never a silent NaN).  Ignored without a radius.

    The interpolant is exact at the sites: a query that coincides with a site
    returns its value.  Evaluation works block by block (bounded memory).

    Raises
    ------
    ValueError
        For bad or duplicate sites, non-finite values, or a power / radius that is not > 0.

    Examples
    --------
    >>> import numpy as np
    >>> from geomspline.scattered import ShepardInterpolator, franke
    >>> xy = np.random.default_rng(1).random((200, 2))
    >>> interp = ShepardInterpolator(xy, franke(xy), radius=0.3)
    >>> np.allclose(interp(xy), franke(xy))  # exact at the sites
    True
    >>> interp(np.zeros((4, 5, 2))).shape
    (4, 5)
    """

    def __init__(self, xy, f, *, power: float = 2.0, radius: float | None = None,
                 fallback_neighbors: int = 8):
        self.xy, self.f = as_scattered_data(xy, f, min_points=1)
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
            perm = np.argsort(morton(ic[:, 0], ic[:, 1]), kind="stable")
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

        with ThreadPoolExecutor(max(1, min(_tk.MAX_WORKERS, len(bounds) - 1))) as ex:
            for fu in [ex.submit(job, a, b) for a, b in zip(bounds[:-1], bounds[1:])]:
                fu.result()
        out = np.empty(m)
        out[order] = res
        return out

    def __call__(self, xy):
        """Evaluate at query points of shape (..., 2); returns shape (...)."""
        q, lead = as_query_points(xy)
        if q.shape[0] == 0:
            return np.empty(lead)
        out = self._brute(q) if self.radius is None else self._with_radius(q)
        return finite_surface_values(out, q).reshape(lead)
