"""Planar primitives every module shares: vectors, chords, and points and distances on
circular arcs in the intrinsic form of :class:`~geomspline.ArcSpline` (start ``a``, unit
start tangent ``t``, signed curvature ``k``, 0 for a line, arc length).

All functions are vectorised over leading axes of (..., 2) arrays and exact for lines:
the arc formulas are written without ``1/k`` so that nearly flat arcs keep every digit.

Examples
--------
>>> import numpy as np
>>> a, t = np.array([0.0, 0.0]), np.array([1.0, 0.0])
>>> np.round(arc_point(a, t, 1.0, np.pi / 2), 12)   # a quarter of the unit circle
array([1., 1.])
>>> float(np.degrees(signed_angle(t, perp(t))))
90.0
"""

import numpy as np

__all__ = ["dot", "cross", "norm", "perp", "rotate", "signed_angle", "unit_chords", "sinc", "arc_offsets", "arc_point",
           "circle_arc_length", "circle_offset", "point_arc", "point_arc_length", "tangent_circle_curvature",
           "row_sums"]


def dot(a, b):
    """Row-wise dot product of (..., 2) arrays."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def cross(a, b):
    """Row-wise z component of the cross product of (..., 2) arrays."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def row_sums(a):
    """The sums of the rows of ``a`` (m, w), column by column left to right: numpy's order
    for short rows, without its slow reduction over short rows."""
    total = a[:, 0].copy()
    for c in range(1, a.shape[1]):
        total += a[:, c]
    return total


def norm(a):
    """Row-wise length of (..., 2) arrays (sqrt of the sum of squares: ~3x faster than
    ``hypot``; fine below 1e150)."""
    x, y = a[..., 0], a[..., 1]
    return np.sqrt(x * x + y * y)


def perp(t):
    """Vectors turned by +90 degrees (the left normal of a tangent)."""
    out = np.empty_like(t)
    out[..., 0] = -t[..., 1]
    out[..., 1] = t[..., 0]
    return out


def rotate(t, angle):
    """Vectors ``t`` (..., 2) turned by ``angle`` (...) counter-clockwise."""
    c, s = np.cos(angle), np.sin(angle)
    x, y = t[..., 0], t[..., 1]
    first = x * c - y * s
    out = np.empty(np.shape(first) + (2,))
    out[..., 0] = first
    out[..., 1] = x * s + y * c
    return out


def signed_angle(a, b):
    """Signed angle in (-pi, pi] from unit vectors ``a`` to ``b``, row by row."""
    return np.arctan2(cross(a, b), dot(a, b))


def unit_chords(p, closed):
    """Unit chord directions and lengths of the polyline ``p`` (n, 2) (closed: n chords,
    the last back to the first point)."""
    d = np.diff(np.vstack([p, p[:1]]) if closed else p, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    return d / length[:, None], length


def vertex_arc_lengths(q):
    """Arc length of the polyline ``q`` (n, 2) at each of its vertices, 0 at the first."""
    return np.concatenate([[0.0], np.cumsum(norm(np.diff(q, axis=0)))])


_EPS = np.finfo(float).eps


def sinc(x):
    """``np.sinc`` of float64 values, sin(pi x) / (pi x), without its wrapper (the same
    arithmetic: 1 at 0, where its argument becomes eps)."""
    y = np.pi * x
    y = np.where(y, y, _EPS)
    return np.sin(y) / y


def arc_offsets(k, s):
    """Local coordinates (along ``t``, along ``perp(t)``) after arc length ``s`` on
    curvature ``k``: ``sin(ks)/k`` and ``(1 - cos(ks))/k``, written with ``sinc``."""
    ks = np.multiply(k, s)
    y = np.empty((2,) + ks.shape)  # (both sincs, of ks / pi and ks / 2 pi, in one pass: ``sinc``'s arithmetic)
    np.divide(ks, np.pi, out=y[0, ...])
    np.divide(ks, 2 * np.pi, out=y[1, ...])
    y *= np.pi
    np.copyto(y, _EPS, where=y == 0)
    sincs = np.sin(y)
    sincs /= y
    along, half = sincs[0, ...], sincs[1, ...]
    along *= s
    across = 0.5 * ks
    across *= s
    across *= half
    across *= half
    return along[()], across[()]


def arc_point(a, t, k, s):
    """Point at arc length ``s`` on the arc (start ``a``, tangent ``t``, curvature ``k``)."""
    along, across = arc_offsets(k, s)
    return a + t * np.asarray(along)[..., None] + perp(t) * np.asarray(across)[..., None]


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
    """Exact distance from points ``x`` to the arcs (start ``a``, tangent ``t``, curvature
    ``k``, ``length``) ending at ``b``, and the arc length of the closest point."""
    d = x - a
    u, v = dot(d, t), dot(d, perp(t))
    s = circle_arc_length(u, v, k)
    inside = (s >= 0) & (s <= length)
    radial = np.abs(circle_offset(u, v, k))
    da, db = norm(d), norm(x - b)
    dist = np.where(inside, radial, np.minimum(da, db))
    return dist, np.where(inside, s, np.where(da <= db, 0.0, length))


def point_arc_length(x, a, t, k, length, b):
    """The arc length of the closest point alone: ``point_arc``'s second value, by the
    same arithmetic, without the distance."""
    d = x - a
    s = circle_arc_length(dot(d, t), dot(d, perp(t)), k)
    return np.where((s >= 0) & (s <= length), s, np.where(norm(d) <= norm(x - b), 0.0, length))


def tangent_circle_curvature(a, t, x):
    """Signed curvature of the circle tangent to ``t`` at ``a`` through ``x`` (0: the
    line through both)."""
    d = x - a
    u, v = dot(d, t), dot(d, perp(t))
    return 2 * v / np.maximum(u * u + v * v, np.finfo(float).tiny)
