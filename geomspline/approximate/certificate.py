"""Certified two-sided distance between arcs and stretches of a polyline.

Each segment (arc or line) is measured against the polyline between two of its
vertices, j0 -> j1, as consecutive pieces:

* polyline -> segment: every edge against the whole segment (exact maximum of the
  distance to the arc along the edge);
* segment -> polyline: the segment is cut at the closest arc lengths of the inner
  vertices, and each piece is measured against its own edge (exact maximum along the
  arc of the distance to that edge).

Both are upper bounds of the one-sided (Hausdorff) distances, whatever the split, so the
maximum over a chain's segments bounds the two-sided distance between the chain and
the polyline exactly, not on samples.
"""

import numpy as np

from ..core.planar import arc_point, norm, point_arc
from .kernels import arc_to_segment, segment_to_arc

__all__ = ["chain_deviation", "deviation", "deviation_floor", "nearest_param", "point_at"]

_ROWS = 1 << 15  # polyline edges measured at once (bounds the temporary arrays: ~40 MB)
_NEAR = 32  # edge pieces this near a junction are also measured against the neighbours
_ROUNDING = 1e-9  # relative margin of ``deviation_floor`` below the same values computed by ``deviation``
# (and of ``chain_deviation``'s row bounds above the values it measures)


def deviation(q, a, t, k, length, j0, j1):
    """Certified distance between segments (start ``a`` (c, 2), tangent ``t``, curvature
    ``k``, ``length``) and the polyline from parameter ``j0[i]`` to ``j1[i]`` -> (c,).
    A parameter is a vertex index plus the fraction along the next edge, so a stretch
    may begin and end inside edges (at the polyline's points nearest the junctions)."""
    a, t, k, length, j0, j1, e0, cnt = _stretches(q, a, t, k, length, j0, j1)
    if (cnt < 1).any():
        raise ValueError("deviation: every segment needs at least one polyline edge")
    total = np.cumsum(cnt)
    if total[-1] <= _ROWS:
        return _deviation(q, a, t, k, length, j0, j1, e0, cnt)
    # groups of whole segments of about _ROWS edges each (bounds the temporary arrays)
    out = np.empty(len(k))
    marks = np.arange(1, -(-int(total[-1]) // _ROWS) + 1) * _ROWS
    bounds = np.unique(np.concatenate([[0], np.searchsorted(total, marks) + 1, [len(k)]]).clip(0, len(k)))
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        g = slice(lo, hi)
        out[g] = _deviation(q, a[g], t[g], k[g], length[g], j0[g], j1[g], e0[g], cnt[g])
    return out


def deviation_floor(q, a, t, k, length, j0, j1, most=64):
    """A lower bound of ``deviation`` (same arguments), cheap: the largest distance from
    each segment of the starts of (up to ``most`` of) its stretch's edges, and from its
    end to the stretch's last edge, values that ``deviation`` measures too (a segment
    whose floor exceeds tol by more than rounding, ``_ROUNDING``, cannot certify)."""
    a, t, k, length, j0, j1, e0, cnt = _stretches(q, a, t, k, length, j0, j1)
    width = int(min(cnt.max(initial=1), most))
    at = e0[:, None] + np.arange(width)[None] * np.maximum(cnt - 1, 0)[:, None] // max(width - 1, 1)
    x = point_at(q, np.maximum(at, j0[:, None]))  # (as each edge's start in ``_deviation``)
    b = arc_point(a, t, k, length)
    col = lambda z: z[:, None]  # noqa: E731
    starts = point_arc(x, col(a), col(t), col(k), col(length), col(b))[0].max(axis=1)
    e = e0 + cnt - 1  # the last edge, against the arc's end
    p = point_at(q, np.maximum(e, j0))
    d = point_at(q, np.minimum(e + 1, j1)) - p
    w = b - p
    dd = (d * d).sum(axis=1)
    f = np.clip((w * d).sum(axis=1) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    return np.maximum(starts, norm(w - f[:, None] * d)) * (1 - _ROUNDING)


def _stretches(q, a, t, k, length, j0, j1):
    """The segments as arrays, and the first edge and the number of edges of each stretch."""
    a, t = np.atleast_2d(a), np.atleast_2d(t)
    k, length, j0, j1 = (np.atleast_1d(np.asarray(z, dtype=float)) for z in (k, length, j0, j1))
    e0 = np.minimum(np.floor(j0), len(q) - 2).astype(np.intp)
    e1 = np.maximum(np.ceil(j1), e0 + 1).astype(np.intp)
    return a, t, k, length, j0, j1, e0, e1 - e0


def _rows(x, i):
    """x[i] for rows of an (n, 2) array (take: faster than indexing)."""
    return x.take(i, axis=0)


def point_at(q, tau):
    """Points of the polyline q at parameters tau (vertex index + fraction)."""
    e = np.maximum(np.floor(tau), 0)
    e = np.minimum(e, len(q) - 2, out=e).astype(np.intp)  # (clip: the same values, without its wrapper)
    f = (tau - e)[..., None]
    p = _rows(q, e)
    return p + f * (_rows(q, e + 1) - p)


def nearest_param(q, x, near, width=4):
    """Parameter of the point of q nearest each x (c, 2) among the edges within
    ``width`` of vertex ``near`` (c,)."""
    e = np.clip(near[:, None] + np.arange(-width, width)[None], 0, len(q) - 2)
    p = _rows(q, e)
    d = _rows(q, e + 1) - p
    f = np.clip(((x[:, None] - p) * d).sum(-1) / np.maximum((d * d).sum(-1), np.finfo(float).tiny), 0, 1)
    dist = norm(p + f[..., None] * d - x[:, None])
    i = np.argmin(dist, axis=1)
    rows = np.arange(len(x))
    return e[rows, i] + f[rows, i]


def _deviation(q, a, t, k, length, j0, j1, e0, cnt):
    b = arc_point(a, t, k, length)
    rows = np.repeat(np.arange(len(k)), cnt)
    end = np.cumsum(cnt)
    first = end - cnt
    e = np.arange(len(rows)) + np.repeat(e0 - first, cnt)
    tau = np.empty((2, len(rows)))  # each edge's ends
    np.maximum(e, j0[rows], out=tau[0])
    np.minimum(e + 1, j1[rows], out=tau[1])
    p, r = point_at(q, tau)
    arc = (_rows(a, rows), _rows(t, rows), k[rows], length[rows], _rows(b, rows))
    far, sr = segment_to_arc(p, r, 0.0, 1.0, *arc, at=r)  # and the closest arc length of each edge's end vertex
    sr[end - 1] = length
    sp = np.concatenate([[0.0], sr[:-1]])  # (the arc length at each edge's start vertex)
    sp[first] = 0.0
    worst = np.maximum(arc_to_segment(arc[0], arc[1], arc[2], np.minimum(sp, sr), np.maximum(sp, sr), p, r), far)
    return np.maximum.reduceat(worst, first)


def chain_deviation(q, a, t, k, length, j0, j1, closed, period=None):
    """Certified distance between a whole chain (consecutive segments on consecutive
    stretches j0 -> j1 of q, re-cut at the junctions) and the polyline, per segment: as
    ``deviation``, the edge pieces within _NEAR of a junction also measured against the
    neighbouring segments and those arc pieces against the neighbouring edge pieces, the
    least of these maxima kept (still an upper bound of the distance to the nearest, and
    tight at junctions).  ``period``: q repeats with this
    many vertices (a closed lap read twice)."""
    a, t, k, length = (np.asarray(z, dtype=float) for z in (a, t, k, length))
    j0, j1 = np.asarray(j0, dtype=float), np.asarray(j1, dtype=float)
    m = len(k)
    if period is not None:  # a lap of a periodic q: its seam re-cut too
        tau0 = nearest_param(q, a[:1], np.round(j0[:1]).astype(np.intp))[0]
        if tau0 + period <= len(q) - 1:
            j0, j1 = j0.copy(), j1.copy()
            j0[0], j1[-1] = tau0, tau0 + period
    if m > 1:  # inner stretches meet at the polyline's points nearest the junctions
        tau = nearest_param(q, a[1:], np.round(j0[1:]).astype(np.intp))
        tau = np.clip(np.maximum.accumulate(tau), j0[0], j1[-1])
        j0, j1 = np.concatenate([j0[:1], tau]), np.concatenate([tau, j1[-1:]])
        if (j1 <= j0).any():
            return np.full(m, np.inf)
    e0 = np.minimum(np.floor(j0), len(q) - 2).astype(np.intp)
    cnt = np.maximum(np.ceil(j1), e0 + 1).astype(np.intp) - e0
    b = arc_point(a, t, k, length)
    seg = np.repeat(np.arange(m), cnt)
    first = np.cumsum(cnt) - cnt
    e = e0[seg] + np.arange(len(seg)) - first[seg]
    p = point_at(q, np.maximum(e, j0[seg]))
    r = point_at(q, np.minimum(e + 1, j1[seg]))
    arc = lambda i: (_rows(a, i), _rows(t, i), k[i], length[i], _rows(b, i))  # noqa: E731
    rows = len(seg)
    sr, dr = np.empty(rows), np.empty(rows)  # the closest arc length of each edge's end vertex, its distance
    for c in range(0, rows, _ROWS):
        g = slice(c, c + _ROWS)
        dr[g], sr[g] = point_arc(r[g], *arc(seg[g]))
    reach = dr.copy()  # (a row's own value is at least its end's distance to its arc)
    end = first + cnt - 1
    sr[end] = length
    dr[end] = norm(_rows(r, end) - b)
    sp, dp = np.roll(sr, 1), np.roll(dr, 1)
    sp[first] = 0.0
    dp[first] = norm(_rows(p, first) - a)
    s0, s1 = np.minimum(sp, sr), np.maximum(sp, sr)
    # a row's value is at most its ends' distances to their arc points plus the sagitta of
    # the arc piece between those (within half a turn): the chord between the arc points
    # lies that near both the edge and the arc piece.  Rows whose bound cannot raise their
    # segment's largest value measured are not measured.
    turn = np.abs(k[seg]) * (s1 - s0)
    with np.errstate(invalid="ignore"):
        sag = np.where(turn <= np.pi, turn * (s1 - s0) / 8, np.inf)
    margin = 1e-3 * _ROUNDING * float(np.abs(q).max())  # (rounding)
    upper = (np.maximum(dp, dr) + sag) * (1 + _ROUNDING) + margin
    # each edge piece against its own segment and each arc piece against its own edge;
    # near the junctions also against the neighbouring segments and edge pieces
    at = np.arange(rows) - first[seg]
    near = np.zeros(rows, dtype=bool)
    near[(at < _NEAR) | (at >= cnt[seg] - _NEAR)] = True
    prev_row, next_row = (np.arange(rows) - 1) % rows, (np.arange(rows) + 1) % rows
    prev_seg, next_seg = (seg - 1) % m, (seg + 1) % m
    if not closed:
        prev_row[0], next_row[-1] = 0, rows - 1
        prev_seg, next_seg = np.maximum(seg - 1, 0), np.minimum(seg + 1, m - 1)
    worst = np.full(rows, -np.inf)  # the rows measured: their own bound, the near ones' tightened

    def pieces(g, x, o):  # rows g: each edge piece against segments x, each arc piece against edge pieces o
        out = np.empty((2, len(g)))
        for c in range(0, len(g), _ROWS):
            w = g[c:c + _ROWS]
            s, lo = seg[w], np.zeros(len(w))
            out[0, c:c + _ROWS] = segment_to_arc(_rows(p, w), _rows(r, w), lo, lo + 1.0, *arc(x[w]))
            out[1, c:c + _ROWS] = arc_to_segment(_rows(a, s), _rows(t, s), k[s], s0[w], s1[w],
                                                 _rows(p, o[w]), _rows(r, o[w]))
        return out

    # a segment's bound is the largest row value: a row's is at least its end vertex's
    # distance to its arc (a near row's: to the nearest of its arc and the neighbours), so
    # the rows whose upper bound is below the largest of those cannot raise it and are not
    # measured
    w = np.flatnonzero(near)
    for x in (prev_seg, next_seg):
        reach[w] = np.minimum(reach[w], point_arc(_rows(r, w), *arc(x[w]))[0])
    floor = np.maximum.reduceat(reach, first) * (1 - _ROUNDING) - margin
    g = np.flatnonzero(~(upper <= floor[seg]))  # (a NaN anywhere: measured)
    each = np.arange(rows)
    own = pieces(g, seg, each)
    worst[g] = own.max(axis=0)
    # near rows: the least over their own and the neighbouring pieces, where their own bound
    # exceeds the largest far value (below it, that cannot change the bound)
    known = np.maximum.reduceat(np.where(near, -np.inf, worst), first)
    tight = near[g] & (worst[g] > known[seg[g]])
    w = g[tight]
    best = own[:, tight]
    for x, o in ((prev_seg, prev_row), (next_seg, next_row)):
        np.minimum(best, pieces(w, x, o), out=best)
    worst[w] = best.max(axis=0)
    return np.maximum.reduceat(worst, first)
