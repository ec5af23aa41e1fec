"""Exact largest distances between straight segments and circular arcs (the point-arc
distance they build on is :func:`geomspline.core.planar.point_arc`).

An arc is given by its start ``a``, unit start tangent ``t``, signed curvature ``k``
(0: a line), length and end ``b``; everything is vectorised over leading axes.
Along a straight segment the distance to an arc is smooth except on the arc's medial
axis, and along an arc the distance to a segment is C1, so each maximum below is taken
over a short list of candidate positions that provably holds it.
"""

import numpy as np

from ..core.planar import arc_offsets, circle_arc_length, circle_offset, dot, perp

__all__ = ["segment_to_arc", "arc_to_segment"]


def segment_to_arc(p, q, lo, hi, a, t, k, length, b):
    """Exact max over x in p + [lo, hi] (q - p) of the distance from x to the arc."""
    d = q - p
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        foot = (dot(a - p, d) + dot(perp(t), d) / k) / dot(d, d)
        c = np.empty((4,) + foot.shape)  # the candidates first: lo, hi, foot, bisector
        e = b - a
        np.divide(dot(0.5 * (a + b) - p, e), dot(d, e), out=c[3])
    c[0], c[1], c[2] = lo, hi, foot
    c = np.clip(np.where(np.isfinite(c), c, lo), lo, hi)
    return _arc_distance(p[..., 0] + c * d[..., 0], p[..., 1] + c * d[..., 1], a, t, k, length, b).max(axis=0)


def _arc_distance(x, y, a, t, k, length, b):
    """``point_arc``'s distance of the points (x, y) (coordinates apart, candidates on the
    first axis: the largest is then read across whole rows, not along a short axis) to
    the arcs (..., broadcast over the candidates): the same arithmetic."""
    dx, dy = x - a[..., 0], y - a[..., 1]
    tx, ty = t[..., 0], t[..., 1]
    u, v = dx * tx + dy * ty, dx * -ty + dy * tx  # (dot(d, t), dot(d, perp(t)))
    s = circle_arc_length(u, v, k)
    inside = (s >= 0) & (s <= length)
    radial = np.abs(circle_offset(u, v, k))
    ex, ey = x - b[..., 0], y - b[..., 1]
    return np.where(inside, radial, np.minimum(np.sqrt(dx * dx + dy * dy), np.sqrt(ex * ex + ey * ey)))


def arc_to_segment(a, t, k, lo, hi, p, q):
    """Exact max over the arc lengths [lo, hi] of the arc of the distance to segment pq."""
    n = perp(t)
    d = q - p
    nd = perp(d)
    dw = np.array((p, q)) - a
    ends = np.arctan2(k * dot(dw, t), 1 - k * dot(dw, n))  # arc normal through an end of pq
    # the candidates first, as in segment_to_arc: lo, hi, then the angles and their opposites
    s = np.empty((8,) + ends.shape[1:])
    np.arctan2(-dot(t, nd), dot(n, nd), out=s[2])  # arc tangent parallel to pq
    s[3:5] = ends
    np.add(s[2:5], np.pi, out=s[5:])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        period = 2 * np.pi / np.abs(k)
        np.mod(np.divide(s[2:], k, out=s[2:]), period, out=s[2:])
    s[0], s[1] = lo, hi
    s = np.clip(np.where(np.isfinite(s), s, lo), lo, hi)
    along, across = arc_offsets(k, s)  # the arc's points (as arc_point), then their distances to pq
    tx, ty = t[..., 0], t[..., 1]
    wx = a[..., 0] + tx * along + -ty * across - p[..., 0]
    wy = a[..., 1] + ty * along + tx * across - p[..., 1]
    dx, dy = d[..., 0], d[..., 1]
    dd = dx * dx + dy * dy
    tau = np.clip((wx * dx + wy * dy) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    rx, ry = wx - tau * dx, wy - tau * dy
    return np.sqrt(rx * rx + ry * ry).max(axis=0)
