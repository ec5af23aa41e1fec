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

from .kernels import arc_point, arc_to_segment, point_arc, segment_to_arc

__all__ = ["deviation", "nearest_param", "point_at"]

_ROWS = 1 << 17  # polyline edges measured at once (bounds the temporary arrays)


def deviation(q, a, t, k, length, j0, j1):
    """Certified distance between segments (start ``a`` (c, 2), tangent ``t``, curvature
    ``k``, ``length``) and the polyline from parameter ``j0[i]`` to ``j1[i]`` -> (c,).
    A parameter is a vertex index plus the fraction along the next edge, so a stretch
    may begin and end inside edges (at the polyline's points nearest the junctions)."""
    a, t = np.atleast_2d(a), np.atleast_2d(t)
    k, length = np.atleast_1d(k).astype(float), np.atleast_1d(length).astype(float)
    j0, j1 = np.atleast_1d(j0).astype(float), np.atleast_1d(j1).astype(float)
    out = np.empty(len(k))
    e0 = np.minimum(np.floor(j0), len(q) - 2).astype(np.intp)
    e1 = np.maximum(np.ceil(j1), e0 + 1).astype(np.intp)
    cnt = e1 - e0
    if (cnt < 1).any():
        raise ValueError("deviation: every segment needs at least one polyline edge")
    # groups of whole segments of about _ROWS edges each (bounds the temporary arrays)
    total = np.cumsum(cnt)
    marks = np.arange(1, -(-int(total[-1]) // _ROWS) + 1) * _ROWS
    bounds = np.unique(np.concatenate([[0], np.searchsorted(total, marks) + 1, [len(k)]]).clip(0, len(k)))
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        g = slice(lo, hi)
        out[g] = _deviation(q, a[g], t[g], k[g], length[g], j0[g], j1[g], e0[g], cnt[g])
    return out


def point_at(q, tau):
    """Points of the polyline q at parameters tau (vertex index + fraction)."""
    e = np.clip(np.floor(tau), 0, len(q) - 2).astype(np.intp)
    f = (tau - e)[..., None]
    return q[e] + f * (q[e + 1] - q[e])


def nearest_param(q, x, near, width=4):
    """Parameter of the point of q nearest each x (c, 2) among the edges within
    ``width`` of vertex ``near`` (c,)."""
    e = np.clip(near[:, None] + np.arange(-width, width)[None], 0, len(q) - 2)
    p, d = q[e], q[e + 1] - q[e]
    f = np.clip(((x[:, None] - p) * d).sum(-1) / np.maximum((d * d).sum(-1), np.finfo(float).tiny), 0, 1)
    dist = np.hypot(*(p + f[..., None] * d - x[:, None]).transpose(2, 0, 1))
    i = np.argmin(dist, axis=1)
    rows = np.arange(len(x))
    return e[rows, i] + f[rows, i]


def _deviation(q, a, t, k, length, j0, j1, e0, cnt):
    b = arc_point(a, t, k, length)
    rows = np.repeat(np.arange(len(k)), cnt)
    first = np.cumsum(cnt) - cnt
    e = e0[rows] + np.arange(len(rows)) - first[rows]
    p = point_at(q, np.maximum(e, j0[rows]))
    r = point_at(q, np.minimum(e + 1, j1[rows]))
    arc = (a[rows], t[rows], k[rows], length[rows], b[rows])
    _, sr = point_arc(r, *arc)  # closest arc length of each edge's end vertex
    sr[first + cnt - 1] = length
    sp = np.roll(sr, 1)
    sp[first] = 0.0
    s0, s1 = np.minimum(sp, sr), np.maximum(sp, sr)
    zero = np.zeros(len(rows))
    worst = np.maximum(arc_to_segment(arc[0], arc[1], arc[2], s0, s1, p, r),
                       segment_to_arc(p, r, zero, zero + 1.0, *arc))
    return np.maximum.reduceat(worst, first)
