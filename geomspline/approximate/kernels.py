"""Exact distance kernels between points, straight segments and circular arcs.

An arc is given by its start ``a``, unit start tangent ``t``, signed curvature ``k``
(0: a line), length and end ``b``; everything is vectorised over leading axes.
Along a straight segment the distance to an arc is smooth except on the arc's medial
axis, and along an arc the distance to a segment is C1, so each maximum below is taken
over a short list of candidate positions that provably holds it.
"""

import numpy as np

from ..arcspline import _arc_offsets, _perp

__all__ = ["dot", "norm", "arc_point", "circle_arc_length", "circle_offset", "point_arc", "segment_to_arc",
           "arc_to_segment"]


def dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def norm(a):
    return np.hypot(a[..., 0], a[..., 1])


def arc_point(a, t, k, s):
    """Point at arc length ``s`` on the arc (start a, tangent t, curvature k)."""
    along, across = _arc_offsets(k, s)
    return a + t * along[..., None] + _perp(t) * across[..., None]


def circle_arc_length(u, v, k):
    """Arc length in [0, 2 pi / |k|) of the point of the whole circle (or line, k = 0)
    through the origin with tangent (1, 0) and curvature k nearest to (u, v)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = np.where(k != 0, np.arctan2(k * u, 1 - k * v) / k, u)
        return np.where((s < 0) & (k != 0), s + 2 * np.pi / np.abs(k), s)


def circle_offset(u, v, k):
    """Signed distance of (u, v) from that circle (or line), written without 1/k so
    that it is exact for lines and keeps every digit for nearly flat arcs."""
    g = k * (u * u + v * v) - 2 * v  # (|x - c|^2 - r^2) k
    return g / (np.sqrt(np.maximum(1 + k * g, 0)) + 1)


def point_arc(x, a, t, k, length, b):
    """Exact distance from points x to arcs ending at b, and the closest arc length."""
    d = x - a
    u, v = dot(d, t), dot(d, _perp(t))
    s = circle_arc_length(u, v, k)
    inside = (s >= 0) & (s <= length)
    radial = np.abs(circle_offset(u, v, k))
    da, db = norm(d), norm(x - b)
    dist = np.where(inside, radial, np.minimum(da, db))
    return dist, np.where(inside, s, np.where(da <= db, 0.0, length))


def segment_to_arc(p, q, lo, hi, a, t, k, length, b):
    """Exact max over x in p + [lo, hi] (q - p) of the distance from x to the arc."""
    d = q - p
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        foot = (dot(a - p, d) + dot(_perp(t), d) / k) / dot(d, d)
        e = b - a
        bisector = dot(0.5 * (a + b) - p, e) / dot(d, e)
    c = np.stack([lo, hi, foot, bisector], axis=-1)
    c = np.clip(np.where(np.isfinite(c), c, lo[..., None]), lo[..., None], hi[..., None])
    x = p[..., None, :] + c[..., None] * d[..., None, :]
    ex = lambda z: z[..., None, :]  # noqa: E731  broadcast a row over the candidates
    return point_arc(x, ex(a), ex(t), k[..., None], length[..., None], ex(b))[0].max(axis=-1)


def arc_to_segment(a, t, k, lo, hi, p, q):
    """Exact max over the arc lengths [lo, hi] of the arc of the distance to segment pq."""
    n = _perp(t)
    d = q - p
    nd = _perp(d)
    angles = [np.arctan2(-dot(t, nd), dot(n, nd))]  # arc tangent parallel to pq
    for w in (p, q):  # arc normal through an end of pq
        dw = w - a
        angles.append(np.arctan2(k * dot(dw, t), 1 - k * dot(dw, n)))
    phi = np.stack(angles, axis=-1)
    phi = np.concatenate([phi, phi + np.pi], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        period = 2 * np.pi / np.abs(k)
        s = np.mod(phi / k[..., None], period[..., None])
    s = np.concatenate([lo[..., None], hi[..., None], s], axis=-1)
    s = np.clip(np.where(np.isfinite(s), s, lo[..., None]), lo[..., None], hi[..., None])
    ex = lambda z: z[..., None, :]  # noqa: E731
    y = arc_point(ex(a), ex(t), k[..., None], s)
    w = y - ex(p)
    dd = dot(d, d)[..., None]
    tau = np.clip(dot(w, ex(d)) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    return norm(w - tau[..., None] * ex(d)).max(axis=-1)
