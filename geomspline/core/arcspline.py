"""ArcSpline: a planar G1 chain of straight lines and circular arcs.

Stored in intrinsic form, one row per segment: start point, unit start tangent,
signed curvature (counter-clockwise > 0, exactly 0 for a line) and arc length.
Everything else (end points, centres, radii, breaks) is derived.  This is the
form Kurgla (Wang & Wang, Computational Geometry, §6.3.1) produces and the planar
case (tau = 0) of the helix spline of §6.3.2.
"""

from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from .planar import arc_point, circle_arc_length, circle_offset, perp, rotate
from .turns import sign_changes
from .validation import as_unit_vectors, shown

_NEAR_DISKS = 8  # segments whose bounding disks are tried first for a point's closest point
_ALL_PAIRS = 200_000  # up to this many (point, segment) pairs, every disk is tried against every point
_ALL_DISKS = 128  # ... and so for splines of up to this many segments however many the points (faster than
# the k-d tree's query: ~7 ns a pair against ~1.3 us a point)
_PAIR_BLOCK = 1 << 15  # (point, segment) pairs measured at once (their temporaries stay in cache)
_GROUP = 32  # consecutive points whose candidate disks are found together (``_grouped_pairs``)
_GROUPED = (16, 256)  # ... for splines of this many segments and queries of this many points or more
_BLOCK = 1 << 13  # points per block of a larger query (each point's answer its own: the temporaries stay small,
# in cache and off the fresh pages a larger block's faults in)

__all__ = ["ArcSpline", "SegmentTable", "DEFAULT_LINE_TOL", "arc_spline_from_pieces"]

# An arc is drawn as its chord when its sagitta is at most line_tol (SegmentTable); the
# default is this fraction of the largest coordinate (see ArcSpline.segments)
DEFAULT_LINE_TOL = 1e-8


def _corner_indices(corners, m, closed):
    """Sorted unique corner segment indices, checked against m segments."""
    c = np.asarray(corners if corners is not None else (), dtype=float).reshape(-1)
    if not np.isfinite(c).all() or (c != np.round(c)).any():
        raise ValueError(f"corners: expected segment indices (integers), got {shown(corners)}")
    c = np.unique(c.astype(np.intp))
    lo = 0 if closed else 1
    if len(c) and (c[0] < lo or c[-1] > m - 1):
        raise ValueError(f"corners: segment indices must lie in [{lo}, {m - 1}] "
                         f"({'closed' if closed else 'open'} spline of {m} segments), got {c.tolist()}")
    return c


class ArcSpline:
    """Planar G1 arc spline (lines are segments with curvature 0).

    Parameters
    ----------
    start_points : array_like, shape (m, 2)
        Start of each segment.
    start_tangents : array_like, shape (m, 2)
        Tangent at each start (normalised here).
    curvatures : array_like, shape (m,)
        Signed curvature, counter-clockwise > 0, exactly 0 for a line.
    lengths : array_like, shape (m,)
        Arc length of each segment, > 0.
    closed : bool
        The last segment ends where the first starts.
    corners : sequence of int
        Indices c of segments whose start is a corner: the tangent jumps from segment
        c-1 (the last one for c = 0 of a closed spline) to segment c on purpose.  The
        spline is G1 at every other joint and one contiguous path throughout.

    Attributes
    ----------
    max_deviation : float or None
        The certified distance bound to the input polyline when the spline comes from
        :func:`~geomspline.approximate_arcs`, else ``None``.

    Raises
    ------
    ValueError
        Shapes that do not match, non-finite values, a length <= 0, a zero tangent or
        corner indices out of range.

    Notes
    -----
    Points and tangents are derived exactly from the rows (no sampling): the point at
    arc length s of a segment is a + t sin(ks)/k + N (1 - cos(ks))/k, evaluated without
    1/k (:func:`geomspline.core.planar.arc_point`).

    Examples
    --------
    >>> import numpy as np
    >>> s = ArcSpline.from_intrinsic((0, 0), 0.0, [0.0, 1.0], [2.0, np.pi])  # a line, a half circle
    >>> s
    ArcSpline(2 segments: 1 arcs, 1 lines, length 5.14159)
    >>> s.evaluate(s.total_length).round(12).tolist()
    [2.0, 2.0]
    >>> float(s.distance_to([[2.0, 1.0]])[0])   # the half circle's centre
    1.0
    """

    max_deviation = None

    def __init__(self, start_points, start_tangents, curvatures, lengths, *, closed=False, corners=()):
        p = np.array(start_points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) == 0:
            raise ValueError(f"start_points: expected shape (m, 2) with m >= 1, got {p.shape}")
        m = len(p)
        k = np.array(curvatures, dtype=float).reshape(-1)
        length = np.array(lengths, dtype=float).reshape(-1)
        if k.shape != (m,) or length.shape != (m,):
            raise ValueError(f"curvatures and lengths need shape ({m},), got {k.shape} and {length.shape}")
        for name, a in (("start_points", p), ("curvatures", k), ("lengths", length)):
            bad = ~np.isfinite(a.reshape(m, -1)).all(axis=1)
            if bad.any():
                raise ValueError(f"{name}: non-finite value at segment {int(np.argmax(bad))}")
        if (length <= 0).any():
            raise ValueError(f"lengths: segment {int(np.argmax(length <= 0))} has length <= 0")
        self.start_points = p
        self.start_tangents = as_unit_vectors(start_tangents, m, name="start_tangents")
        self.curvatures = k
        self.lengths = length
        self.closed = bool(closed)
        self.corners = _corner_indices(corners, m, self.closed)

    @classmethod
    def _trusted(cls, start_points, start_tangents, curvatures, lengths, closed, corners=()):
        """Build from arrays already checked and normalised by the caller (hot paths)."""
        self = cls.__new__(cls)
        self.start_points, self.start_tangents = start_points, start_tangents
        self.curvatures, self.lengths, self.closed = curvatures, lengths, bool(closed)
        self.corners = np.asarray(corners, dtype=np.intp)
        return self

    @classmethod
    def from_intrinsic(cls, start, heading, curvatures, lengths, *, closed=False):
        """Chain segments G1 from one start point and heading.

        Parameters
        ----------
        start : array_like, shape (2,)
            The first segment's start.
        heading : float or array_like, shape (2,)
            Start direction, an angle in radians or a non-zero vector.
        curvatures, lengths : array_like, shape (m,)
            Curvature and arc length of each segment (the natural equation k(s) in
            steps, as Kurgla II builds it, §6.3.1).
        closed : bool
            Mark the chain closed (the caller makes sure it returns to ``start``).

        Returns
        -------
        ArcSpline
        """
        k = np.array(curvatures, dtype=float).reshape(-1)
        length = np.array(lengths, dtype=float).reshape(-1)
        if k.shape != length.shape or len(k) == 0:
            raise ValueError(f"curvatures and lengths need equal shapes (m,), got {k.shape}, {length.shape}")
        h = np.asarray(heading, dtype=float)
        t0 = np.array([np.cos(h), np.sin(h)]) if h.ndim == 0 else h / np.linalg.norm(h)
        if not np.isfinite(t0).all():
            raise ValueError(f"heading: not a finite angle or non-zero vector: {shown(heading)}")
        turn = np.concatenate([[0.0], np.cumsum(k * length)[:-1]])
        tangents = rotate(np.broadcast_to(t0, (len(k), 2)), turn)
        steps = arc_point(0.0, tangents, k, length)
        starts = np.asarray(start, dtype=float) + np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)[:-1]])
        return cls(starts, tangents, k, length, closed=closed)

    # -- derived arrays ---------------------------------------------------------
    def __len__(self):
        return len(self.lengths)

    @cached_property
    def breaks(self):
        """(m+1,) arc length at each segment start, and the total at the end."""
        return np.concatenate([[0.0], np.cumsum(self.lengths)])

    @property
    def total_length(self):
        """Arc length of the whole spline."""
        return float(self.breaks[-1])

    @cached_property
    def end_points(self):
        """(m, 2) end of each segment."""
        return arc_point(self.start_points, self.start_tangents, self.curvatures, self.lengths)

    @cached_property
    def end_tangents(self):
        """(m, 2) unit tangent at the end of each segment."""
        return rotate(self.start_tangents, self.curvatures * self.lengths)

    @cached_property
    def radii(self):
        """(m,) radius 1/|k|, inf for lines."""
        with np.errstate(divide="ignore"):
            return 1.0 / np.abs(self.curvatures)

    @cached_property
    def centers(self):
        """(m, 2) arc centres, nan for lines."""
        k = self.curvatures
        with np.errstate(divide="ignore", invalid="ignore"):
            c = self.start_points + perp(self.start_tangents) / k[:, None]
        c[k == 0] = np.nan
        return c

    @property
    def inflections(self):
        """Number of curvature sign changes between segments (lines skipped, cyclic if closed)."""
        return sign_changes(np.sign(self.curvatures), self.closed)

    @property
    def sweep_angles(self):
        """(m,) signed turning angle k*L of each segment."""
        return self.curvatures * self.lengths

    # -- evaluation -------------------------------------------------------------
    def _local(self, s):
        s = np.asarray(s, dtype=float)
        if not np.isfinite(s).all():
            raise ValueError("arc length s must be finite")
        total = self.total_length
        if self.closed:
            s = np.mod(s, total)
        elif ((s < -1e-9 * total) | (s > total * (1 + 1e-9))).any():
            raise ValueError(f"arc length outside [0, {total}]")
        i = self.segment_index(s)
        return i, np.clip(s - self.breaks[i], 0.0, self.lengths[i])

    def segment_index(self, s):
        """Index of the segment holding arc length ``s`` (clipped to the ends)."""
        i = np.searchsorted(self.breaks, s, side="right") - 1
        return np.clip(i, 0, len(self) - 1)

    def evaluate(self, s):
        """Points at arc lengths ``s``.

        Parameters
        ----------
        s : float or array_like
            Arc length from the start, in [0, total_length] (closed: any value, taken
            modulo the length).

        Returns
        -------
        ndarray, shape ``s.shape + (2,)``

        Raises
        ------
        ValueError
            Non-finite ``s``, or outside the length of an open spline.
        """
        i, u = self._local(s)
        return arc_point(self.start_points[i], self.start_tangents[i], self.curvatures[i], u)

    __call__ = evaluate

    def tangent(self, s):
        """Unit tangents at arc lengths ``s`` (as :meth:`evaluate`), shape ``s.shape + (2,)``."""
        i, u = self._local(s)
        return rotate(self.start_tangents[i], self.curvatures[i] * u)

    def curvature(self, s):
        """Signed curvature at arc length ``s`` (that of the segment holding s)."""
        i, _ = self._local(s)
        return self.curvatures[i]

    def sample(self, n=None, *, tol=None):
        """Points on the spline, uniform in arc length or by chord tolerance.

        Parameters
        ----------
        n : int, optional
            Number of points, >= 2, uniform in arc length (both ends included).
        tol : float, optional
            Largest sagitta of the polyline through the points: every segment is split
            into equal pieces whose chord is within ``tol`` of it (lines are not split)
            and all segment ends are included.

        Returns
        -------
        ndarray, shape (k, 2)

        Raises
        ------
        ValueError
            Neither or both of ``n`` and ``tol``, or a bad value.

        Examples
        --------
        >>> import numpy as np
        >>> circle = ArcSpline([[1.0, 0.0]], [[0.0, 1.0]], [1.0], [2 * np.pi], closed=True)
        >>> len(circle.sample(tol=0.01))   # 23 chords of a unit circle sag less than 0.01
        24
        """
        if (n is None) == (tol is None):
            raise ValueError("sample: give exactly one of n or tol")
        if n is not None:
            n = int(n)
            if n < 2:
                raise ValueError(f"sample: n must be >= 2, got {n}")
            return self.evaluate(np.linspace(0.0, self.total_length, n))
        if not tol > 0:
            raise ValueError(f"sample: tol must be > 0, got {tol}")
        r = self.radii
        sweep = np.abs(self.sweep_angles)
        with np.errstate(divide="ignore", invalid="ignore"):
            max_piece = 4.0 * np.arcsin(np.sqrt(np.clip(tol / (2.0 * r), 0.0, 1.0)))  # angle whose sagitta is tol
            pieces = np.where(self.curvatures == 0, 1, np.ceil(sweep / max_piece))
        pieces = np.maximum(pieces, 1).astype(int)
        seg = np.repeat(np.arange(len(self)), pieces)
        first = np.repeat(np.cumsum(pieces) - pieces, pieces)
        frac = (np.arange(len(seg)) - first) / pieces[seg]
        s = np.append(self.breaks[seg] + frac * self.lengths[seg], self.total_length)
        return self.evaluate(s)

    # -- exact distance ---------------------------------------------------------
    def closest(self, points, *, within=None):
        """Exact closest points on the spline.

        Parameters
        ----------
        points : array_like, shape (q, 2)
        within : float, optional
            Wanted only if every point is at most this far from the spline: None is
            returned as soon as a block of the points holds one farther.

        Returns
        -------
        distance : ndarray, shape (q,)
        segment : ndarray of int, shape (q,)
            Index of the segment holding the closest point.
        s : ndarray, shape (q,)
            Arc length of the closest point.

        Notes
        -----
        Vectorised over points and segments; segments far from a point are pruned with
        bounding disks, so large splines and large point sets stay cheap (a large point
        set is answered in blocks, within bounded memory).
        """
        q = np.asarray(points, dtype=float)
        if q.ndim != 2 or q.shape[1] != 2:
            raise ValueError(f"points: expected shape (q, 2), got {q.shape}")
        parts = []
        for b in range(0, max(len(q), 1), _BLOCK):
            parts.append(self._closest(q[b:b + _BLOCK]))
            if within is not None and len(parts[-1][0]) and parts[-1][0].max() > within:
                return None
        return parts[0] if len(parts) == 1 else tuple(np.concatenate(x) for x in zip(*parts))

    def _closest(self, q):
        """``closest`` of the points q (n, 2), in one piece."""
        xy = np.ascontiguousarray(q.T)  # (2, q): contiguous coordinate rows
        pi, sj, by_point = self._candidate_pairs(q, xy)
        d, u = self._pair_distance(xy.take(pi, axis=1), sj)
        if by_point and len(d) and np.isfinite(d).all():
            # the pairs by point: each point's least distance, of ties the lowest segment
            start = np.flatnonzero(np.concatenate([[True], pi[1:] != pi[:-1]]))
            run = np.repeat(np.arange(len(start)), np.diff(np.append(start, len(pi))))
            hit = np.flatnonzero(d == np.minimum.reduceat(d, start)[run])
            if len(hit) > len(start):  # (ties)
                hit = hit[np.lexsort((sj[hit], run[hit]))]
            best = hit[np.concatenate([[True], run[hit[1:]] != run[hit[:-1]]])]
        else:
            order = np.lexsort((sj, d, pi))  # per point, the candidate of least distance first (of ties the first)
            first = np.ones(len(order), dtype=bool)
            first[1:] = pi[order][1:] != pi[order][:-1]
            best = order[first]
        return d[best], sj[best], self.breaks[sj[best]] + u[best]

    def distance_to(self, points):
        """Exact distance from each point (q, 2) to the spline -> (q,)."""
        return self.closest(points)[0]

    @cached_property
    def _bounding_disks(self):
        """Disk (centre, radius) holding each segment: around its mid-arc point."""
        mid = self.evaluate(self.breaks[:-1] + 0.5 * self.lengths)
        half = 0.5 * self.lengths  # every point is within half the arc length of the midpoint
        return mid, half

    @cached_property
    def _disk_tree(self):
        """k-d tree of the bounding disks' centres (shared by the blocks of a query)."""
        return cKDTree(self._bounding_disks[0])

    def _candidate_pairs(self, q, xy):
        """(point, segment) pairs that can hold the closest point, by bounding disks: a
        segment is a candidate unless its disk lies farther from the point than the
        nearest disk centre (a point of the spline).  Returns (points, segments, whether
        the pairs come by point, every point with some).  ``xy``: q's coordinates as rows
        (2, q)."""
        mid, half = self._bounding_disks
        m = len(self)
        if m >= _GROUPED[0] and len(q) >= _GROUPED[1] and m <= _ALL_DISKS:
            pairs = self._grouped_pairs(xy)
            if pairs is not None:
                return pairs
        if m <= _ALL_DISKS or m * len(q) <= _ALL_PAIRS:  # every disk against every point, in blocks (by point)
            step = max(_PAIR_BLOCK // m, 1)
            pi, sj = [], []
            mx, my = np.ascontiguousarray(mid[:, :1]), np.ascontiguousarray(mid[:, 1:])  # (m, 1) each
            for b in range(0, len(q), step):
                D, dy = xy[0, b:b + step] - mx, xy[1, b:b + step] - my
                D *= D
                dy *= dy
                D += dy
                np.sqrt(D, out=D)  # (m, block): fast minima (sqrt of squares in place: ~3x faster than hypot)
                least = np.minimum.reduce(D)
                D -= half[:, None]
                i, j = np.divmod(np.flatnonzero((D <= least).T), m)
                pi.append(i + b)
                sj.append(j)
            return (pi[0], sj[0], True) if len(pi) == 1 else (np.concatenate(pi), np.concatenate(sj), True)
        # the disks of the nearest few centres; for the points that a farther disk might
        # still serve, the disks within reach (a ball query)
        tree = self._disk_tree
        D, J = tree.query(q, k=min(_NEAR_DISKS, m))
        D, J = D.reshape(len(q), -1), J.reshape(len(q), -1)
        upper = D[:, 0]
        far = D[:, -1] - half.max() <= upper if J.shape[1] < m else np.zeros(len(q), dtype=bool)
        pi, sj = np.nonzero((D - half[J] <= upper[:, None]) & ~far[:, None])
        sj = J[pi, sj]
        if not far.any():
            return pi, sj, True
        f = np.flatnonzero(far)
        lists = tree.query_ball_point(q[f], upper[f] + half.max())
        counts = np.fromiter((len(c) for c in lists), dtype=np.intp, count=len(f))
        fp = np.repeat(f, counts)
        fs = np.fromiter((j for c in lists for j in c), dtype=np.intp, count=int(counts.sum()))
        keep = np.hypot(*(q[fp] - mid[fs]).T) - half[fs] <= upper[fp]
        return np.concatenate([pi, fp[keep]]), np.concatenate([sj, fs[keep]]), False

    def _grouped_pairs(self, xy):
        """``_candidate_pairs``' every-disk answer (the same pairs, in the same order), with
        each point measured against the disks that can serve its group of _GROUP
        consecutive points only: a disk farther from the group's centre, less its radius,
        than the nearest disk centre plus twice the group's radius serves none of them
        (each point is within that radius of the centre); None where a coordinate is not
        finite (of a point, or of the spline: a group without disks)."""
        mid, half = self._bounding_disks
        m, n = len(self), xy.shape[1]
        groups = -(-n // _GROUP)
        pad = np.empty((2, groups * _GROUP))
        pad[:, :n] = xy
        pad[:, n:] = xy[:, -1:]  # (the last group filled with its last point)
        box = pad.reshape(2, groups, _GROUP)
        lo, hi = box.min(axis=2), box.max(axis=2)
        if not (np.isfinite(lo).all() and np.isfinite(hi).all()):
            return None
        centre = 0.5 * (lo + hi)
        radius = 0.5 * np.hypot(*(hi - lo))  # (the box's half diagonal: every point of the group within it)
        far = np.hypot(centre[0][:, None] - mid[:, 0], centre[1][:, None] - mid[:, 1])  # (groups, m)
        reach = far.min(axis=1) + 2 * radius
        slack = 1e-9 * (np.abs(pad).max() + reach + half.max())  # (rounding, far below any disk's margin)
        gi, sj = np.nonzero(far - half <= (reach + slack)[:, None])  # by group, then segment
        count = np.bincount(gi, minlength=groups)
        if not count.all():  # (a group with no disk: a spline that is not finite)
            return None
        first = np.cumsum(count) - count  # each group's first pair in sj
        per = np.repeat(count, _GROUP)  # pairs of each (padded) point
        pi = np.repeat(np.arange(groups * _GROUP), per)
        at = np.cumsum(per) - per
        sj = sj[np.repeat(first, _GROUP)[pi] + np.arange(len(pi)) - at[pi]]
        D, dy = pad[0].take(pi) - mid[:, 0].take(sj), pad[1].take(pi) - mid[:, 1].take(sj)
        D *= D  # (as the every-disk measure: the same distances, bit for bit)
        dy *= dy
        D += dy
        np.sqrt(D, out=D)
        least = np.minimum.reduceat(D, at)
        D -= half.take(sj)
        keep = (D <= least.repeat(per)) & (pi < n)
        return pi[keep], sj[keep], True

    @cached_property
    def _pair_table(self):
        """Rows ax, ay, tx, ty, k, L, bx, by of the segments (8, m), for ``_pair_distance``."""
        return np.vstack([self.start_points.T, self.start_tangents.T, self.curvatures, self.lengths,
                          self.end_points.T])

    def _pair_distance(self, xy, j):
        """Distance from points xy[:, i] (2, n) to segment j[i], and the local arc length
        there: ``planar.point_arc``'s arithmetic, on contiguous rows (one gather)."""
        ax, ay, tx, ty, k, length, bx, by = self._pair_table.take(j, axis=1)
        x, y = xy
        dx, dy = x - ax, y - ay
        u, v = dx * tx + dy * ty, dy * tx - dx * ty
        s = circle_arc_length(u, v, k)
        inside = (s >= 0) & (s <= length)
        radial = np.abs(circle_offset(u, v, k))
        ex, ey = x - bx, y - by
        da, db = np.sqrt(dx * dx + dy * dy), np.sqrt(ex * ex + ey * ey)
        dist = np.where(inside, radial, np.minimum(da, db))
        return dist, np.where(inside, s, np.where(da <= db, 0.0, length))

    # -- the segment table every file and CAD back end draws -------------------------------
    def segments(self, *, line_tol=None, max_sweep=np.pi):
        """The :class:`SegmentTable` of this spline: lines and arcs as file formats and CAD
        kernels take them.

        Parameters
        ----------
        line_tol : float, optional
            The one rule for "this arc is a line": an arc (or arc piece) whose sagitta --
            the largest distance between it and its chord -- is at most ``line_tol`` is
            drawn as its chord.  Default: ``DEFAULT_LINE_TOL`` (1e-8) x the largest
            coordinate S, 1e-6 on a 100 mm part, far below what a machine or a CAD
            kernel resolves.  G-code passes its own output resolution.
        max_sweep : float or None
            Arcs sweeping more than this (radians, default 180 degrees; ``None`` for no
            limit) are split into equal pieces.

        Returns
        -------
        SegmentTable

        Notes
        -----
        Every arc kept has radius r < c^2 / (8 line_tol): at most 1.25e7 S for a chord
        c <= S, so writing it as centre and radius costs r x 2^-52 < 0.3 x line_tol
        (about 2 x line_tol for a chord across the whole part): no radius-1e10 circles
        that lose digits.

        Examples
        --------
        >>> import numpy as np
        >>> s = ArcSpline.from_intrinsic((0, 0), 0.0, [0.0, 1.0, 1e-12], [2.0, 2 * np.pi, 1.0])
        >>> s.segments()   # the full circle in two halves, the nearly flat arc as a line
        SegmentTable(4 rows: 2 arcs, 2 lines, 0 corners, line_tol 3e-08)
        """
        return SegmentTable.of(self, line_tol=line_tol, max_sweep=max_sweep)

    def __repr__(self):
        lines = int((self.curvatures == 0).sum())
        corners = f", {len(self.corners)} corners" if len(self.corners) else ""
        return (f"ArcSpline({len(self)} segments: {len(self) - lines} arcs, {lines} lines{corners}, "
                f"length {self.total_length:.6g}{', closed' if self.closed else ''})")


class SegmentTable:
    """Rows of lines and circular arcs, in order, one contiguous path (made by
    :meth:`ArcSpline.segments`).  Consecutive rows share their end points exactly.

    Attributes
    ----------
    start, end : ndarray, shape (n, 2)
        End points of each row.
    centre : ndarray, shape (n, 2)
        Arc centres, nan for lines.
    radius : ndarray, shape (n,)
        Arc radii, inf for lines.
    start_angle : ndarray, shape (n,)
        Polar angle of ``start`` about the centre (radians, nan for lines).
    sweep : ndarray, shape (n,)
        Signed sweep (radians, counter-clockwise > 0, 0 for lines).
    source : ndarray of int, shape (n,)
        The spline segment of each row.
    corner : ndarray of bool, shape (n,)
        True where the row starts at a corner of the spline (a deliberate tangent jump
        from the row before, cyclic when ``closed``).
    closed : bool
    line_tol : float
        The line rule applied.
    chord_error : float
        Largest sagitta of an arc drawn as a line (0 when none was).
    """

    def __init__(self, start, end, centre, radius, start_angle, sweep, source, corner, *,
                 closed, line_tol, chord_error):
        self.start, self.end, self.centre, self.radius = start, end, centre, radius
        self.start_angle, self.sweep, self.source, self.corner = start_angle, sweep, source, corner
        self.closed, self.line_tol, self.chord_error = bool(closed), float(line_tol), float(chord_error)

    @classmethod
    def of(cls, spline, *, line_tol=None, max_sweep=np.pi):
        """Table of an ArcSpline (see :meth:`ArcSpline.segments`)."""
        m = len(spline)
        ends = np.vstack([spline.start_points[1:],
                          spline.start_points[:1] if spline.closed else spline.end_points[-1:]])
        if line_tol is None:
            scale = max(float(np.abs(spline.start_points).max()), float(np.abs(ends).max()))
            line_tol = DEFAULT_LINE_TOL * max(scale, np.finfo(float).tiny)
        line_tol = float(line_tol)
        if not (np.isfinite(line_tol) and line_tol >= 0):
            raise ValueError(f"line_tol must be a finite number >= 0, got {shown(line_tol)}")
        max_sweep = np.inf if max_sweep is None else float(max_sweep)
        if not max_sweep > 0:
            raise ValueError(f"max_sweep must be > 0, got {shown(max_sweep)}")
        sweep = np.asarray(spline.sweep_angles, float)
        parts = np.where(sweep != 0, np.maximum(1, np.ceil(np.abs(sweep) / max_sweep)), 1)
        parts = np.where(np.isfinite(parts), parts, 1).astype(np.intp)
        piece = np.abs(sweep) / parts
        r = spline.radii
        with np.errstate(invalid="ignore"):
            # sagitta of one piece: r (1 - cos(a/2)) = 2 r sin^2(a/4), written without cancellation
            sagitta = np.where(sweep != 0, 2.0 * r * np.sin(np.minimum(piece, np.pi) / 4) ** 2, 0.0)
            sagitta = np.where(piece > np.pi, 2 * r, sagitta)  # pieces over 180 degrees: the diameter
        arc = (sweep != 0) & (sagitta > line_tol)
        chord_error = float(sagitta[(sweep != 0) & ~arc].max(initial=0.0))
        n = np.where(arc, parts, 1)  # a line is one row, whatever its sweep was
        seg = np.repeat(np.arange(m), n)
        part = np.arange(len(seg)) - np.repeat(np.cumsum(n) - n, n)
        first = part == 0
        s = np.minimum(spline.breaks[seg] + part / n[seg] * spline.lengths[seg], spline.total_length)
        starts = np.empty((len(seg), 2))
        starts[first] = spline.start_points
        if not first.all():
            starts[~first] = spline.evaluate(s[~first])
        stops = np.empty_like(starts)
        stops[:-1] = starts[1:]
        stops[part == n[seg] - 1] = ends
        is_arc = arc[seg]
        centre = np.where(is_arc[:, None], spline.centers[seg], np.nan)
        radius = np.where(is_arc, r[seg], np.inf)
        with np.errstate(invalid="ignore"):
            angle = np.where(is_arc, np.arctan2(starts[:, 1] - centre[:, 1], starts[:, 0] - centre[:, 0]), np.nan)
        row_sweep = np.where(is_arc, sweep[seg] / n[seg], 0.0)
        corner = first & np.isin(seg, spline.corners)
        return cls(starts, stops, centre, radius, angle, row_sweep, seg, corner,
                   closed=spline.closed, line_tol=line_tol, chord_error=chord_error)

    def __len__(self):
        return len(self.sweep)

    @property
    def is_arc(self):
        """(n,) True for arc rows."""
        return self.sweep != 0

    @property
    def end_angle(self):
        """(n,) polar angle of ``end`` about the centre along the sweep (nan for lines)."""
        return self.start_angle + self.sweep

    @property
    def corner_rows(self):
        """Indices of the rows that start at a corner."""
        return np.flatnonzero(self.corner)

    def __repr__(self):
        arcs = int(np.count_nonzero(self.is_arc))
        return (f"SegmentTable({len(self)} rows: {arcs} arcs, {len(self) - arcs} lines, "
                f"{int(self.corner.sum())} corners{', closed' if self.closed else ''}, line_tol {self.line_tol:.3g})")


def arc_spline_from_pieces(starts, ends, centres, ccw, *, closed=False, corner_angle=1e-3, name="curve"):
    """ArcSpline of consecutive lines and arcs given by their end points and centres.

    Parameters
    ----------
    starts, ends : (m, 2) array_like
        Start and end point of each piece.
    centres : (m, 2) array_like
        Centre of each arc; nan for a line.
    ccw : (m,) array_like of bool
        True for a counter-clockwise arc (ignored for lines).
    closed : bool, keyword-only
        The chain is closed.
    corner_angle : float, keyword-only
        Joints where the tangent turns by more than this (radians) become corners.
    name : str, keyword-only
        Named in the error messages.

    Returns
    -------
    ArcSpline
        Zero-length pieces dropped; an arc whose start and end coincide is a full circle.

    Raises
    ------
    ValueError
        If the pieces do not join end to end or an arc's end is not on its circle.

    Examples
    --------
    >>> import numpy as np
    >>> s = arc_spline_from_pieces([[0, 0], [1, 0]], [[1, 0], [2, 1]], [[np.nan, np.nan], [1, 1]], [False, True])
    >>> s.curvatures.tolist(), round(s.total_length, 6)
    ([0.0, 1.0], 2.570796)
    """
    p0 = np.asarray(starts, float).reshape(-1, 2)
    p1 = np.asarray(ends, float).reshape(-1, 2)
    c = np.asarray(centres, float).reshape(-1, 2)
    w = np.asarray(ccw, bool).reshape(-1)
    line = np.isnan(c).any(axis=1)
    chord = p1 - p0
    length = np.hypot(chord[:, 0], chord[:, 1])
    tangent = np.divide(chord, length[:, None], out=np.zeros_like(chord), where=length[:, None] > 0)
    k = np.zeros(len(p0))
    radial = np.where(line[:, None], 0.0, p0 - c)
    r = np.hypot(radial[:, 0], radial[:, 1])
    a0 = np.arctan2(radial[:, 1], radial[:, 0])
    a1 = np.arctan2(p1[:, 1] - c[:, 1], p1[:, 0] - c[:, 0])
    with np.errstate(invalid="ignore"):
        sweep = np.where(w, np.mod(a1 - a0, 2 * np.pi), -np.mod(a0 - a1, 2 * np.pi))
    sweep = np.where(~line & (sweep == 0), np.where(w, 2 * np.pi, -2 * np.pi), sweep)  # a full circle
    arc = ~line & (r > 0)
    sign = np.where(w, 1.0, -1.0)
    k[arc] = sign[arc] / r[arc]
    length[arc] = r[arc] * np.abs(sweep[arc])
    tangent[arc] = sign[arc, None] * np.column_stack([-radial[arc, 1], radial[arc, 0]]) / r[arc, None]
    keep = length > 0
    if not keep.any():
        raise ValueError(f"{name}: no piece of non-zero length")
    p0, tangent, k, length = p0[keep], tangent[keep], k[keep], length[keep]
    turn_end = np.column_stack([np.cos(k * length), np.sin(k * length)])
    t_end = np.column_stack([tangent[:, 0] * turn_end[:, 0] - tangent[:, 1] * turn_end[:, 1],
                             tangent[:, 0] * turn_end[:, 1] + tangent[:, 1] * turn_end[:, 0]])
    nxt = np.roll(tangent, -1, axis=0)
    jump = np.arctan2(t_end[:, 0] * nxt[:, 1] - t_end[:, 1] * nxt[:, 0], np.einsum("ij,ij->i", t_end, nxt))
    corner_after = np.abs(jump) > corner_angle
    corners = (np.flatnonzero(corner_after[:-1]) + 1).tolist()
    closed = bool(closed)
    if closed and corner_after[-1]:
        corners = [0] + corners
    return ArcSpline(p0, tangent, k, length, closed=closed, corners=corners)
