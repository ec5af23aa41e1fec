"""Large-data mode: local thin-plate splines blended by a smooth partition of unity
(Wang & Wang, Computational Geometry, §6.5; the blending is beyond the book)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from ..core.validation import as_query_points, as_scattered_data, as_smoothing, finite_surface_values
from . import _tps_kernel as _tk
from .quadtree import DEPTH, MAX_NESTING, quadtree_leaves
from .tps import normalisation

__all__ = ["PartitionOfUnityTPS", "OutOfReach"]


class OutOfReach(Exception):
    """A patch of a :meth:`PartitionOfUnityTPS.piece` needs sites beyond its reach."""

    def __init__(self, patch, radius, sites=None):
        super().__init__(f"patch {patch} needs the sites within {radius:.6g} quadtree units")
        self.patch, self.radius, self.sites = patch, radius, sites

    def __reduce__(self):  # raised on a dask worker
        return type(self), (self.patch, self.radius, self.sites)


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

    Raises
    ------
    ValueError
        As :class:`ThinPlateSpline`, and for options out of range.

    Examples
    --------
    >>> import numpy as np
    >>> from geomspline.scattered import PartitionOfUnityTPS, franke
    >>> xy = np.random.default_rng(1).random((200, 2))
    >>> pou = PartitionOfUnityTPS(xy, franke(xy), leaf_size=16)
    >>> pou.n_patches > 1, bool(np.abs(pou(xy) - franke(xy)).max() < 1e-12)
    (True, True)
    >>> bool(abs(pou([0.5, 0.5]) - franke(0.5, 0.5)) < 1e-3)
    True
    """

    # border treatment (see the class docstring)
    _border_leaf_factor = 4   # border leaves hold at most leaf_size / this
    _border_depth = 1.0       # inward depth of a border fit region / weight support
    _border_margin = 2.5      # lateral extent of a border fit region / weight support

    def __init__(self, xy, f, *, smoothing=0.0, leaf_size: int = 48, overlap: float = 1.5,
                 margin: float = 1.6, min_points: int = 24, _level: int = 0):
        self.xy, self.f = as_scattered_data(xy, f, min_points=3)
        n = self.xy.shape[0]
        self.smoothing = as_smoothing(smoothing, n)
        self._set_options(leaf_size, overlap, margin, min_points, n)
        shift, scale = normalisation(self.xy)
        u = (self.xy - shift) / scale
        _tk.pick_pivots(u)  # ValueError if all sites are collinear
        self._set_box(shift, scale, u.min(axis=0), u.max(axis=0))
        z = self.quadtree_coordinates(self.xy)
        leaves = quadtree_leaves(self.cells(z), self._mx, self._my, self.leaf_size, self.border_leaf_size)
        geometry = self.patch_geometry(leaves)
        self._fit(geometry, np.arange(len(leaves[0]), dtype=np.intp), z, u, self.f, n, int(_level))

    @classmethod
    def piece(cls, layout, leaves, ids, xy, f, reach):
        """Patches ``ids`` of a partition (``layout`` = :meth:`layout` of the whole, its
        quadtree ``leaves``), fitted to sites ``xy``, ``f`` that hold every site of the
        box ``reach`` (quadtree coordinates (x0, x1, y0, y1), +-inf where it ends at the
        data's box): the same local fits as the whole partition's, or
        :class:`OutOfReach` when one needs a site beyond ``reach``.  The pieces of a
        partition sum (:meth:`accumulate`) to the whole (the tiles of ``TiledSurface``)."""
        self = cls.frame(layout)
        self.xy, self.f = np.ascontiguousarray(xy, dtype=float), np.ascontiguousarray(f, dtype=float)
        z = self.quadtree_coordinates(self.xy)
        u = (self.xy - self._shift) / self._scale
        self._reach = np.asarray(reach, dtype=float)
        self._fit(self.patch_geometry(leaves), np.asarray(ids, dtype=np.intp), z, u, self.f, layout["n"], 0)
        return self

    @classmethod
    def frame(cls, layout):
        """The options, box and quadtree coordinates of a partition (a :meth:`layout`),
        no patches: what the workers of ``TiledSurface`` bin and count sites with."""
        self = cls.__new__(cls)
        self.smoothing = layout["smoothing"]
        self._set_options(layout["leaf_size"], layout["overlap"], layout["margin"], layout["min_points"],
                          layout["n"])
        self._set_box(layout["shift"], layout["scale"], layout["umin"], layout["umax"])
        return self

    def layout(self):
        """What :meth:`piece` needs of this partition besides its leaves (a dict)."""
        return dict(smoothing=self.smoothing, leaf_size=self.leaf_size, overlap=self.overlap,
                    margin=self.margin, min_points=self.min_points, n=self._n_all,
                    shift=self._shift, scale=self._scale, umin=self._umin, umax=self._umax)

    def _set_options(self, leaf_size, overlap, margin, min_points, n):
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
        self.min_points = min(min_points, n)
        self.border_leaf_size = max(1, leaf_size // self._border_leaf_factor)
        self._n_all = n

    def _set_box(self, shift, scale, umin, umax):
        """The box: the bounding box (umin, umax in normalised coordinates), a hair
        larger, cut into mx x my nearly square top cells."""
        self._shift, self._scale = np.asarray(shift, dtype=float), float(scale)
        self._umin, self._umax = np.asarray(umin, dtype=float), np.asarray(umax, dtype=float)
        lo = self._umin
        width = self._umax - lo
        pad = 1e-9 * float(width.max())
        lo = lo - pad
        width = width + 2 * pad
        ratio = float(width[0] / width[1])
        mx = int(min(1024, max(1, round(ratio))))
        my = int(min(1024, max(1, round(1.0 / ratio))))
        self._lo = lo
        self._unit = width / (np.array([mx, my], dtype=float) * (1 << DEPTH))
        self._mx, self._my = mx, my
        self._zmax = np.array([mx << DEPTH, my << DEPTH], dtype=float)
        self._reach = None

    def quadtree_coordinates(self, xy):
        """Sites (N, 2) in the caller's coordinates -> quadtree coordinates (cells are
        integer squares, the box is [0, zmax])."""
        return ((np.asarray(xy, dtype=float) - self._shift) / self._scale - self._lo) / self._unit

    def cells(self, z):
        """Integer quadtree cells of quadtree coordinates z (clipped into the box)."""
        ic = np.floor(z).astype(np.int64)
        ic[:, 0] = np.clip(ic[:, 0], 0, (self._mx << DEPTH) - 1)
        ic[:, 1] = np.clip(ic[:, 1], 0, (self._my << DEPTH) - 1)
        return ic

    def patch_geometry(self, leaves):
        """Centres cz, weight supports R, fit regions Rf, inward depths and border flags
        (-x, +x, -y, +y) of the patches on quadtree ``leaves`` (level, ix, iy)."""
        lev, ix, iy = leaves
        mx, my = self._mx, self._my
        w = np.int64(1) << (DEPTH - lev)
        cz = np.column_stack([ix + 0.5 * w, iy + 0.5 * w])
        half = 0.5 * w.astype(float)
        border = np.column_stack([ix == 0, ix + w == (mx << DEPTH), iy == 0, iy + w == (my << DEPTH)])
        R = self.overlap * half  # weight supports (Chebyshev half-widths, z units)
        Rf = self.margin * R     # fit regions
        onb = border.any(axis=1)
        Rf[onb] = max(self.margin, self._border_margin) * R[onb]
        depth = np.where(onb, max(1.0, self._border_depth) * R, np.inf)
        return cz, R, Rf, depth, border

    def _room(self, c):
        """How far (Chebyshev, z units) a square around c may reach inside ``_reach``."""
        if self._reach is None:
            return np.inf
        x0, x1, y0, y1 = self._reach
        return min(c[0] - x0, x1 - c[0], c[1] - y0, y1 - c[1])

    def _need(self, k, r):
        """OutOfReach unless patch k's square of half-width r lies within reach."""
        if r > self._room(self._cz[k]):
            raise OutOfReach(int(self._ids[k]), float(r))

    def _fit(self, geometry, ids, z, u, f, n, level):
        """Fit the patches ``ids`` of ``geometry`` to the sites z/u (quadtree / normalised
        coordinates), values f; n sites in the whole partition."""
        cz, R, Rf, depth, border = (a[ids] for a in geometry)
        leaf_size, min_points, scale = self.leaf_size, self.min_points, self._scale
        tree = cKDTree(z)
        K = cz.shape[0]
        self._ids = ids
        self._tree_z, self._z, self._u, self._n = tree, z, u, n
        self._cz, self._R, self._Rf, self._depth, self._border = cz, R, Rf, depth, border
        for k in range(K):
            self._need(k, Rf[k])
        lists = tree.query_ball_point(cz, Rf, p=np.inf, return_sorted=True) if K else []

        lam = np.asarray(self.smoothing)
        local_rtol = 1e-2
        cap = max(8 * leaf_size, 4 * min_points)
        cu = cz * self._unit + self._lo

        sites, coefs = [], []
        gs, su, vc = np.empty((K, 3)), np.empty(K), np.empty((K, 2))
        self._nested = {}
        self._level = level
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
                    model = self._local_fit(u[idx], f[idx], lam_k, scale)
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
                    model = self._local_fit(u[idx], f[idx], lam_k, scale)
                    if model is None:
                        model = self._nested_fit(u[idx], f[idx], lam_k, scale, level, k)
                v, e, g, c_k, s_k = model
                sites.append(v)
                coefs.append(e)
                gs[k], vc[k], su[k] = g, c_k, s_k
        for group in self._overlapping(overflow, cz, R):
            idx = np.unique(np.concatenate([overflow[i][1] for i in group]))
            lam_k = lam[idx] if lam_is_array else float(lam)
            with _tk.blas_single_thread():
                self._nested_fit(u[idx], f[idx], lam_k, scale, level, overflow[group[0]][0])
            for i in group[1:]:
                self._nested[overflow[i][0]] = self._nested[overflow[group[0]][0]]
        if empty:
            empty = np.array(empty, dtype=np.intp)
            dist, near = tree.query(cz[empty], k=min_points)
            for k, d in zip(empty.tolist(), np.max(dist.reshape(len(empty), -1), axis=1).tolist()):
                self._need(k, d)
            gs[empty], vc[empty], su[empty] = self._planes(u, f, near)
        del self._tree_z, self._z, self._u, self._n, self._Rf, self._depth
        self._cz, self._cu, self._R, self._su, self._vc, self._border = cz, cu, R, su, vc, border
        sizes = np.array([len(v) for v in sites], dtype=np.intp)
        self._off = np.concatenate([[0], np.cumsum(sizes)])
        self._sites = np.concatenate(sites)  # local coordinates, patch after patch
        self._coefs = np.concatenate(coefs)
        self._g = gs
        self.n_patches = K
        self.patch_ids = ids
        self.patch_centers = cu * scale + self._shift
        self.patch_half_widths = R[:, None] * self._unit[None, :] * scale
        self.overflow_ids = ids[[k for k, _ in overflow]]  # patches fitted by shared nested fits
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
        if level >= MAX_NESTING or uu.shape[0] < 3:
            raise _tk.SingularSystemError(
                f"PartitionOfUnityTPS: patch {self._ids[k]} ({uu.shape[0]} sites) cannot be fitted even "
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
            self._need(k, rf)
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
        q, lead = as_query_points(xy)
        m_all = q.shape[0]
        out = np.empty(m_all)
        chunk = 1 << 18
        with _tk.blas_single_thread():  # many small products
            for a in range(0, m_all, chunk):
                b = min(m_all, a + chunk)
                out[a:b] = self._eval(q[a:b])
        return finite_surface_values(out, q).reshape(lead)

    def accumulate(self, q):
        """Sums of w_k F_k and of w_k over this partition's patches at query points q
        (M, 2): (num, den), F = num / den (for a :meth:`piece`, its share of both)."""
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
        return num, den

    def _eval(self, q):
        num, den = self.accumulate(q)
        bad = den <= 0
        if bad.any():  # pragma: no cover - the cover argument says this cannot happen
            u = (q - self._shift) / self._scale
            z = (u - self._lo) / self._unit
            sel_all = np.flatnonzero(bad)
            kk_all = np.argmin(cdist(z[bad], self._cz, "chebyshev"), axis=1)
            for kk in np.unique(kk_all):
                sel = sel_all[kk_all == kk]
                num[sel] = self._local(kk, u[sel])
                den[sel] = 1.0
        return num / den
