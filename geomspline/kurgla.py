"""Kurgla I and Kurgla II arc splines (Wang & Wang, Computational Geometry, §6.3.1).

The curvature, linear between nodes (Mehlum's exact solution, Definition 6.3.1), is
replaced by steps (Definition 6.3.2): on an interval of width h cut into n steps, step r
has the node-to-node linear value at x_i + r h/(n-1), and the first and last steps are
half as wide.  The two half steps that meet at an interior node carry the same
curvature and become one arc.

Kurgla I steps in x along a graph y(x): with psi the tangent angle, d(sin psi)/dx = k,
so sin psi is piecewise linear in x and each step is an exact circular arc (error
O(dx^2), Theorem 6.3.1).  Kurgla II steps in arc length s (the tau = 0 case of 6.3.2).
"""

import numpy as np

from .core.arcspline import ArcSpline
from .core.validation import as_increasing, shown

__all__ = ["kurgla1", "kurgla2"]


def _nodes(nodes, curvatures, name):
    x = as_increasing(nodes, name, what="nodes")
    k = np.array(curvatures, dtype=float)
    if k.shape != x.shape:
        raise ValueError(f"k_nodes: expected {len(x)} curvatures (one per node), got shape {k.shape}")
    bad = ~np.isfinite(k)
    if bad.any():
        raise ValueError(f"k_nodes: non-finite value at index {int(np.argmax(bad))}")
    return x, k


def _steps(x, k, steps):
    """Step edges (N+1,) and step curvatures (N,) of Definition 6.3.2, half steps merged."""
    m = len(x) - 1
    n = np.array(steps)
    if n.ndim == 0:
        n = np.full(m, n)
    if n.shape != (m,) or not np.issubdtype(n.dtype, np.integer) or (n < 2).any():
        raise ValueError(f"steps: expected an integer >= 2 or {m} such integers (one per interval), "
                         f"got {shown(steps)}")
    interval = np.repeat(np.arange(m), n - 1)  # steps r = 0 .. n-2 of each interval
    r = np.arange(len(interval)) - np.repeat(np.cumsum(n - 1) - (n - 1), n - 1)
    frac = r / (n - 1)[interval]
    width = np.diff(x)[interval]
    inner = x[interval] + (frac + 0.5 / (n - 1)[interval]) * width
    curv = k[interval] + frac * (k[interval + 1] - k[interval])
    return np.concatenate([[x[0]], inner, [x[-1]]]), np.append(curv, k[-1])


def kurgla1(x_nodes, k_nodes, *, steps, y0=0.0, slope0=0.0):
    """Kurgla I: the arc spline of a graph y(x) whose curvature k(x) is linear between
    nodes, in steps of x (Definition 6.3.2).

    Parameters
    ----------
    x_nodes : array_like, shape (m + 1,)
        Strictly increasing nodes in x.
    k_nodes : array_like, shape (m + 1,)
        Curvature at the nodes (counter-clockwise > 0).
    steps : int or array_like of int, shape (m,)
        Steps per interval, >= 2 (one number for all, or one per interval).
    y0, slope0 : float
        Start point (x_nodes[0], y0) and slope dy/dx there.

    Returns
    -------
    ArcSpline
        One arc per step (the two half steps at an interior node merged), G1, the
        error against the exact curve O(dx^2) (Theorem 6.3.1).

    Raises
    ------
    ValueError
        Bad nodes or steps, or where the curve would turn vertical (|sin psi| reaches
        1): a graph y(x) cannot go on there (use :func:`kurgla2`).

    Examples
    --------
    >>> s = kurgla1([0.0, 0.5], [1.0, 1.0], steps=4)   # constant curvature 1: a unit circle arc
    >>> float(abs(s.distance_to([[0.0, 1.0]])[0] - 1.0)) < 1e-12
    True
    """
    x, k = _nodes(x_nodes, k_nodes, "x_nodes")
    y0, slope0 = float(y0), float(slope0)
    if not (np.isfinite(y0) and np.isfinite(slope0)):
        raise ValueError(f"y0 and slope0 must be finite, got {shown(y0)}, {shown(slope0)}")
    edges, curv = _steps(x, k, steps)
    dx = np.diff(edges)
    sin = slope0 / np.hypot(1.0, slope0) + np.concatenate([[0.0], np.cumsum(curv * dx)])
    vertical = np.abs(sin) >= 1
    if vertical[0]:
        raise ValueError(f"kurgla1: slope0 = {shown(slope0)} is too steep for a graph y(x)")
    if vertical.any():
        j = int(np.argmax(vertical)) - 1  # the step in which |sin psi| reaches 1
        at = edges[j] + (np.sign(sin[j + 1]) - sin[j]) / curv[j]
        raise ValueError(f"kurgla1: the curve turns vertical (|sin psi| = 1) at x = {at:.9g}; "
                         "a graph y(x) cannot go on (use kurgla2)")
    sa, sb = sin[:-1], sin[1:]
    ca, cb = np.sqrt((1 - sa) * (1 + sa)), np.sqrt((1 - sb) * (1 + sb))
    g = ca + sa * (sa + sb) / (ca + cb)  # sin(psi_b - psi_a) = k dx g, without cancellation
    turn = np.arctan2(curv * dx * g, ca * cb + sa * sb)
    small = np.abs(turn) <= 1e-3
    safe_k = np.where(small, 1.0, curv)
    lengths = np.where(small, dx * g * (1 + turn**2 / 6 + 7 * turn**4 / 360), turn / safe_k)
    return ArcSpline.from_intrinsic((x[0], y0), np.arctan(slope0), curv, lengths)


def kurgla2(s_nodes, k_nodes, *, steps, start=(0.0, 0.0), heading=0.0):
    """Kurgla II: the arc spline of a natural equation k(s) linear between arc-length
    nodes, in steps of s (Definition 6.3.2; the tau = 0 case of §6.3.2).

    Parameters
    ----------
    s_nodes : array_like, shape (m + 1,)
        Strictly increasing arc-length nodes.
    k_nodes : array_like, shape (m + 1,)
        Curvature at the nodes.
    steps : int or array_like of int, shape (m,)
        Steps per interval, >= 2.
    start : array_like, shape (2,)
        Start point.
    heading : float or array_like, shape (2,)
        Start direction, an angle in radians or a vector.

    Returns
    -------
    ArcSpline
        Its arc length runs from 0 to s_nodes[-1] - s_nodes[0].

    Raises
    ------
    ValueError
        Bad nodes, curvatures, steps or start.

    Examples
    --------
    A clothoid k(s) = s, from the origin along x, against the Fresnel integrals:

    >>> import numpy as np
    >>> from scipy.special import fresnel
    >>> s = kurgla2([0.0, 2.0], [0.0, 2.0], steps=400)
    >>> S, C = fresnel(2.0 / np.sqrt(np.pi))
    >>> end = s.evaluate(2.0)
    >>> float(np.hypot(*(end - np.sqrt(np.pi) * np.array([C, S])))) < 1e-4
    True
    """
    s, k = _nodes(s_nodes, k_nodes, "s_nodes")
    p = np.array(start, dtype=float)
    if p.shape != (2,) or not np.isfinite(p).all():
        raise ValueError(f"start: expected 2 finite numbers, got {shown(np.asarray(start).tolist())}")
    edges, curv = _steps(s, k, steps)
    return ArcSpline.from_intrinsic(p, heading, curv, np.diff(edges))
