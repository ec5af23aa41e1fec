"""Exact largest distances between straight segments and circular arcs (the point-arc
distance they build on is :func:`geomspline.core.planar.point_arc`).

An arc is given by its start ``a``, unit start tangent ``t``, signed curvature ``k``
(0: a line), length and end ``b``; everything is vectorised over leading axes.
Along a straight segment the distance to an arc is smooth except on the arc's medial
axis, and along an arc the distance to a segment is C1, so each maximum below is taken
over a short list of candidate positions that provably holds it.
"""

import numpy as np

from ..core.planar import arc_point, dot, norm, perp, point_arc

__all__ = ["segment_to_arc", "arc_to_segment"]


def segment_to_arc(p, q, lo, hi, a, t, k, length, b):
    """Exact max over x in p + [lo, hi] (q - p) of the distance from x to the arc."""
    d = q - p
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        foot = (dot(a - p, d) + dot(perp(t), d) / k) / dot(d, d)
        e = b - a
        bisector = dot(0.5 * (a + b) - p, e) / dot(d, e)
    c = np.stack([lo, hi, foot, bisector], axis=-1)
    c = np.clip(np.where(np.isfinite(c), c, lo[..., None]), lo[..., None], hi[..., None])
    x = p[..., None, :] + c[..., None] * d[..., None, :]
    ex = lambda z: z[..., None, :]  # noqa: E731  broadcast a row over the candidates
    return point_arc(x, ex(a), ex(t), k[..., None], length[..., None], ex(b))[0].max(axis=-1)


def arc_to_segment(a, t, k, lo, hi, p, q):
    """Exact max over the arc lengths [lo, hi] of the arc of the distance to segment pq."""
    n = perp(t)
    d = q - p
    nd = perp(d)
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
