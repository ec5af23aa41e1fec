"""Exact largest distances between straight segments and circular arcs (the point-arc
distance they build on is :func:`geomspline.core.planar.point_arc`).

An arc is given by its start ``a``, unit start tangent ``t``, signed curvature ``k``
(0: a line), length and end ``b``; everything is vectorised over rows (one arc and one
segment a row: (m, 2) and (m,) arrays).  Along a straight segment the distance to an
arc is smooth except on the arc's medial axis, and along an arc the distance to a
segment is C1, so each maximum below is taken over a short list of candidate positions
that provably holds it: the two ends of the range and the critical positions, each
clipped into the range (one that is not finite becomes an end: the ends are measured
anyway, so the candidates' largest value is that of the critical ones in the range).

The arithmetic is that of ``point_arc`` and ``arc_point`` element by element, written
as passes in place over the (candidates, rows) arrays, the rows' values broadcast.
"""

import numpy as np

from ..core.planar import arc_offsets

__all__ = ["segment_to_arc", "arc_to_segment"]


def _clip_into(c, lo, hi):
    """c clipped into [lo, hi] in place, NaN to lo (inf to an end)."""
    np.fmax(c, lo, out=c)
    np.minimum(c, hi, out=c)


def _circle_lengths(dx, dy, t0, t1, k):
    """``circle_arc_length`` of the points a + (dx, dy) on the circles, its arithmetic in
    place -> (s, u, v) (u, v: along t, along perp(t))."""
    u = dx * t0
    u += dy * t1
    v = dy * t0
    v -= dx * t1  # (dot(d, perp(t)) = d0 * -t1 + d1 * t0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = np.arctan2(k * u, 1 - k * v)
        s /= k
        period = 2 * np.pi / np.abs(k)
    np.copyto(s, u, where=k == 0)
    np.add(s, period, out=s, where=s < 0)  # (a line's s < 0 becomes inf, outside as before)
    return s, u, v


def _inside(s, length):
    """Whether arc lengths s on the circles lie on the arcs."""
    out = s >= 0
    out &= s <= length
    return out


def _arc_measures(x, y, a, t, k, length, b, last=False):
    """``point_arc`` of the points (x, y) (candidates, rows) and the arcs (rows broadcast),
    its arithmetic -> (distance, whether the closest point is inside, its arc length if
    inside, and if ``last`` whether a is nearer than b for the last candidates)."""
    dx, dy = x - a[:, 0], y - a[:, 1]
    s, u, v = _circle_lengths(dx, dy, t[:, 0], t[:, 1], k)
    g = u * u
    g += v * v
    g *= k
    g -= 2 * v  # circle_offset: g / (sqrt(max(1 + k g, 0)) + 1)
    h = k * g
    h += 1
    np.maximum(h, 0, out=h)
    np.sqrt(h, out=h)
    h += 1
    np.divide(g, h, out=g)
    np.abs(g, out=g)
    x -= b[:, 0]
    y -= b[:, 1]
    dx *= dx
    dx += dy * dy
    x *= x
    x += y * y
    near_a = np.sqrt(dx[-1]) <= np.sqrt(x[-1]) if last else None
    np.minimum(dx, x, out=dx)
    np.sqrt(dx, out=dx)  # (sqrt is monotone: the least root)
    inside = _inside(s, length)
    return np.where(inside, g, dx), inside, s, near_a


def segment_to_arc(p, q, lo, hi, a, t, k, length, b, at=None):
    """Exact max over x in p + [lo, hi] (q - p) of the distance from x to the arc; with
    points ``at`` (m, 2), also their closest arc lengths (``point_arc_length``), measured
    in the same pass."""
    p0, p1, a0, a1, t0, t1, b0, b1 = p[:, 0], p[:, 1], a[:, 0], a[:, 1], t[:, 0], t[:, 1], b[:, 0], b[:, 1]
    d0, d1 = q[:, 0] - p0, q[:, 1] - p1
    c = np.empty((4 if at is None else 5, len(d0)))  # the candidates: lo, hi, the foot of the centre, the bisector
    c[0], c[1], c[4:] = lo, hi, 0.0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        np.divide(d1 * t0 - d0 * t1, k, out=c[2])  # (dot(a - p, d) + dot(perp(t), d) / k) / d.d
        c[2] += (a0 - p0) * d0 + (a1 - p1) * d1
        c[2] /= d0 * d0 + d1 * d1
        e0, e1 = b0 - a0, b1 - a1
        np.divide((0.5 * (a0 + b0) - p0) * e0 + (0.5 * (a1 + b1) - p1) * e1, d0 * e0 + d1 * e1, out=c[3])
    _clip_into(c[2:4], lo, hi)
    x = c * d0
    x += p0
    c *= d1
    c += p1
    if at is not None:
        x[4], c[4] = at[:, 0], at[:, 1]
    dist, inside, s, near_a = _arc_measures(x, c, a, t, k, length, b, at is not None)
    worst = dist[:4].max(axis=0)
    if at is None:
        return worst
    return worst, np.where(inside[4], s[4], np.where(near_a, 0.0, length))


def arc_to_segment(a, t, k, lo, hi, p, q):
    """Exact max over the arc lengths [lo, hi] of the arc of the distance to segment pq."""
    t0, t1, p0, p1 = t[:, 0], t[:, 1], p[:, 0], p[:, 1]
    d0, d1 = q[:, 0] - p0, q[:, 1] - p1
    s = np.empty((8, len(d0)))  # lo, hi, the arc tangent parallel to pq, the arc normals through its ends, opposites
    s[0], s[1] = lo, hi
    np.arctan2(-(t1 * d0 - t0 * d1), t1 * d1 + t0 * d0, out=s[2])  # (-dot(t, perp(d)), dot(perp(t), perp(d)))
    dw = np.array((p, q))
    dw -= a
    dx, dy = dw[..., 0], dw[..., 1]
    along = dx * t0
    along += dy * t1
    along *= k
    dy *= t0
    dy -= dx * t1
    dy *= k
    np.subtract(1, dy, out=dy)
    np.arctan2(along, dy, out=s[3:5])
    np.add(s[2:5], np.pi, out=s[5:])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s[2:] /= k
        np.mod(s[2:], 2 * np.pi / np.abs(k), out=s[2:])
    _clip_into(s[2:], lo, hi)
    along, across = arc_offsets(k, s)  # the arc's points (as arc_point), then their distances to pq
    wx = t0 * along
    wx += a[:, 0]
    wx -= t1 * across
    wx -= p0
    along *= t1
    along += a[:, 1]
    across *= t0
    along += across
    along -= p1
    dd = d0 * d0 + d1 * d1
    f = wx * d0
    f += along * d1
    f /= np.where(dd > 0, dd, 1.0)
    np.maximum(f, 0.0, out=f)
    np.minimum(f, 1.0, out=f)
    wx -= f * d0
    f *= d1
    along -= f
    wx *= wx
    along *= along
    wx += along
    return np.sqrt(wx.max(axis=0))  # (sqrt is monotone: the same as the largest root)
