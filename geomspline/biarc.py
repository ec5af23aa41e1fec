"""Biarc spline interpolation of planar points (Wang & Wang, Computational Geometry, §6.1).

``optimal_tangents`` solves the improved minimum-energy system (6.1.4) for the tangent
directions; ``biarc_segments`` builds the biarc (6.1.5)-(6.1.7) of each interval with
the book's choice of the free parameter theta (C type: theta = alpha, S type:
theta = (3 alpha - beta) / 2).

Unknowns are written as beta_j, the angle from the chord arriving at P_j to T_j
(beta_j = dtheta_j - alpha_{j+1} by (6.1.1)).  dU/d(beta_j) = 0 of (6.1.3) gives, with
l_j the arriving and l_{j+1} the leaving chord and dtheta_j the turn at P_j,

    lam/l_j b_{j-1} + (lam+1)(1/l_j + 1/l_{j+1}) b_j + lam/l_{j+1} b_{j+1}
        = (lam+1) dtheta_j / l_{j+1} + lam dtheta_{j-1} / l_j,

which is (6.1.4) after the substitution.  Every angle is measured locally, so no angle
unwrapping is needed and the closed (cyclic) case has the same rows.

By default the minimum is taken with each beta_j kept strictly between the two chords
at P_j (``shape_preserving``): the unconstrained optimum of (6.1.4) can put a tangent
outside that wedge on noisy or unevenly spaced data, which makes S-type biarcs, and so
inflections, where the points turn one way.  On well-sampled smooth curves the bounds
are inactive and the result is the book's.

Where the default cannot hold: beside a point that turns between two straight runs
(collinear neighbours on both sides, as in sampled line-and-arc drawings or coordinates
rounded to a coarse grid), and at a sharp corner (a turn of 90 degrees or more next to a
straight run).  A tangent there cannot lie along both straight chords, and a convex arc
cannot start along its own chord, so any G1 curve through the points adds an inflection
on each side.  Lines and arcs with sharp corners are ``approximate_arcs``' job.
"""

import numpy as np

from .core.arcspline import ArcSpline
from .core.banded import band_solve
from .core.planar import rotate, signed_angle, unit_chords
from .core.validation import as_points, as_unit_vector, as_unit_vectors, shown

__all__ = ["optimal_tangents", "biarc_interpolate", "biarc_segments", "chord_angles", "DEFAULT_LAM"]

DEFAULT_LAM = 1.5  # weight lambda of the energy (6.1.3) that (6.1.4) minimises

_WEDGE_MARGIN = 0.1  # share of the turn at a point kept on each side of a shape-preserving tangent
_STRAIGHT = 1e-10  # chord angle (rad) below which a side counts as straight: sagitta < 2e-11 l


def _circle_end_angle(l_near, l_far, turn):
    """Angle between the end chord and the tangent of the circle through three points.

    For chords l_near (at the end) and l_far meeting with turning angle ``turn``, the
    circle through the three points turns by a on the end chord and turn - a on the
    other, with sin(a) / sin(turn - a) = l_near / l_far (a second-order end condition).
    """
    return np.arctan2(l_near * np.sin(turn), l_far + l_near * np.cos(turn))


def _end_angle(l_near, l_far, turn, shape_preserving):
    """End chord -> end tangent angle of the circle end condition; shape-preserving, it is
    kept inside the turn like an interior tangent (which also keeps a hairpin's end
    tangent from pointing back along its chord)."""
    a = _circle_end_angle(l_near, l_far, turn)
    if shape_preserving:
        lo, hi = sorted((_WEDGE_MARGIN * turn, (1.0 - _WEDGE_MARGIN) * turn))
        a = min(max(a, lo), hi)
    return a


def _solve_in_boxes(lower, diag, upper, rhs, lo, hi, cyclic):
    """The tridiagonal system with each unknown kept in [lo, hi] (active-set rounds:
    unknowns that leave their box are fixed at its edge and the rest solved again)."""
    band = _band(lower, diag, upper, cyclic)
    x = band_solve(band, rhs, cyclic)
    fixed = np.zeros(len(x), dtype=bool)
    for _ in range(10):
        out = ~fixed & ((x < lo) | (x > hi))
        if not out.any():
            break
        fixed |= out
        x = band_solve(band, rhs, cyclic, fixed, np.where(fixed, np.clip(x, lo, hi), 0.0))
    return np.clip(x, lo, hi)


def _band(lower, diag, upper, cyclic):
    """The band of ``banded.band_solve`` whose row i reads lower[i] x[i-1] + diag[i] x[i]
    + upper[i] x[i+1] (indices mod n when ``cyclic``; otherwise lower[0] and upper[-1]
    are ignored)."""
    band = np.array([lower, diag, upper], dtype=float)
    if not cyclic:
        band[0, 0] = band[2, -1] = 0.0
    return band


def _wedges(turn, closed):
    """Bounds on beta_j keeping T_j strictly between the chords at P_j.

    beta_j and alpha_{j+1} = dtheta_j - beta_j both keep at least ``_WEDGE_MARGIN`` of
    the turn dtheta_j: a tangent on a chord (beta = 0) would make the biarc there S type.
    Next to a straight point (zero turn, where T must follow the chord) the tangent is
    pinned to that chord: a convex arc cannot end along its own chord, so any other
    choice puts an inflection in the interval between them.
    """
    a, b = _WEDGE_MARGIN * turn, (1.0 - _WEDGE_MARGIN) * turn
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    flat = np.abs(turn) < _STRAIGHT
    if closed:
        before, after = np.roll(flat, 1), np.roll(flat, -1)
    else:
        before = np.concatenate([[False], flat[:-1]])
        after = np.concatenate([flat[1:], [False]])
    mild = np.abs(turn) < 0.5 * np.pi  # never pin a tangent onto a reversing chord
    to_next, to_prev = after & ~before & mild, before & ~after & mild
    lo[to_next] = hi[to_next] = turn[to_next]
    lo[to_prev] = hi[to_prev] = 0.0
    return lo, hi


def optimal_tangents(points, start_tangent=None, end_tangent=None, *, closed=False, lam=DEFAULT_LAM,
                     shape_preserving=True):
    """Unit tangents at the points by the improved minimum-energy method (6.1.4).

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Distinct consecutive points (n >= 2; closed: n >= 3, a repeated first point at
        the end is dropped).
    start_tangent, end_tangent : array_like, shape (2,), optional
        Prescribed end directions of an open curve (normalised here).  Without them
        the tangent of the circle through the first (last) three points is used; two
        points without tangents give the chord.
    closed : bool
        Solve the cyclic system, so the seam is like any other point.
    lam : float
        Weight lambda > 0 of the energy (6.1.3).
    shape_preserving : bool
        Keep each interior tangent between the two chords at its point (the minimum
        of (6.1.3) under those bounds), so every biarc is C type where the polygon
        turns one way and the spline has the polygon's inflections -- except beside a
        point that turns between straight runs and at sharp corners, where any G1 curve
        adds one on each side (see the module notes); ``False`` gives the plain
        solution of (6.1.4).

    Returns
    -------
    ndarray, shape (n, 2)
        Unit tangents.

    Raises
    ------
    ValueError
        Bad points (non-finite, coincident neighbours, too few), bad ``lam``, or end
        tangents given for a closed curve.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.linspace(0, np.pi, 7)
    >>> t = optimal_tangents(np.c_[np.cos(a), np.sin(a)])
    >>> bool(np.allclose(t[3], [-1, 0], atol=1e-3))   # the half circle's top
    True
    """
    p = as_points(points, closed=closed)
    return energy_tangents(p, start_tangent, end_tangent, closed, lam, shape_preserving)


def energy_tangents(p, start_tangent, end_tangent, closed, lam, shape_preserving):
    """``optimal_tangents`` on points already checked by ``as_points`` (for modules
    that keep validated arrays, such as fairing)."""
    if not (np.isfinite(lam) and lam > 0):
        raise ValueError(f"lam must be a finite number > 0, got {shown(lam)}")
    if closed and (start_tangent is not None or end_tangent is not None):
        raise ValueError("a closed curve takes no end tangents")
    u, length = unit_chords(p, closed)
    if closed:
        prev = np.roll(np.arange(len(u)), 1)  # chord arriving at point j
        turn = signed_angle(u[prev], u)  # turn at point j
        lj, lj1 = length[prev], length
        prev_turn = np.roll(turn, 1)
        b0 = bn = 0.0
        ref = u[prev]
    else:
        n = len(u)  # intervals; points 0..n
        turn = signed_angle(u[:-1], u[1:])  # turn at interior points 1..n-1
        # b0 = angle chord_1 -> T_0 (= -alpha_1), bn = beta_n
        if start_tangent is not None:
            b0 = signed_angle(u[0], as_unit_vector(start_tangent, name="start_tangent"))
        else:
            b0 = -_end_angle(length[0], length[1], turn[0], shape_preserving) if n > 1 else 0.0
        if end_tangent is not None:
            bn = signed_angle(u[-1], as_unit_vector(end_tangent, name="end_tangent"))
        else:
            bn = _end_angle(length[-1], length[-2], turn[-1], shape_preserving) if n > 1 else 0.0
        if n == 1:
            return rotate(np.vstack([u, u]), np.array([b0, bn]))
        lj, lj1 = length[:-1], length[1:]
        prev_turn = np.concatenate([[0.0], turn[:-1]])  # dtheta_0 := 0 (b0 is on chord 1)
        ref = np.vstack([u[:1], u])  # chord each angle is measured from
    lower = lam / lj
    upper = lam / lj1
    diag = (lam + 1.0) * (1.0 / lj + 1.0 / lj1)
    rhs = (lam + 1.0) * turn / lj1 + lam * prev_turn / lj
    if not closed:
        rhs[0] -= lower[0] * b0
        rhs[-1] -= upper[-1] * bn
        lower[0] = upper[-1] = 0.0
    if shape_preserving:
        beta = _solve_in_boxes(lower, diag, upper, rhs, *_wedges(turn, closed), closed)
    else:
        beta = band_solve(_band(lower, diag, upper, closed), rhs, closed)
    if not closed:
        beta = np.concatenate([[b0], beta, [bn]])
    return rotate(ref, beta)


def chord_angles(points, tangents, *, closed=False):
    """Signed chord angles of (6.1.1), one entry per interval.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        The points.
    tangents : array_like, shape (n, 2)
        Tangent directions at the points (normalised here).
    closed : bool
        Include the interval from the last point back to the first.

    Returns
    -------
    alpha, beta, length : ndarray, shape (n - 1,) or (n,) when closed
        ``alpha_i`` from T_{i-1} to the chord, ``beta_i`` from the chord to T_i, in
        (-pi, pi], and the chord lengths ``l_i``.

    Examples
    --------
    >>> import numpy as np
    >>> alpha, beta, length = chord_angles([[0, 0], [1, 0]], [[1, 1], [1, -1]])
    >>> np.degrees(alpha).round(6).tolist(), np.degrees(beta).round(6).tolist()
    ([-45.0], [-45.0])
    """
    p = as_points(points, closed=closed)
    t = as_unit_vectors(tangents, len(p))
    return angles_to_chords(p, t, closed)


def angles_to_chords(p, t, closed):
    """``chord_angles`` of checked points and unit tangents."""
    u, length = unit_chords(p, closed)
    t_end = np.roll(t, -1, axis=0) if closed else t[1:]
    t_start = t if closed else t[:-1]
    return signed_angle(t_start, u), signed_angle(u, t_end), length


def biarc_segments(p0, t0, p1, t1):
    """Biarcs joining p0 (tangent t0) to p1 (tangent t1), by (6.1.5)-(6.1.7).

    Parameters
    ----------
    p0, p1 : array_like, shape (m, 2)
        Start and end point of each interval.
    t0, t1 : array_like, shape (m, 2)
        Unit tangents there.

    Returns
    -------
    start_points, start_tangents, curvatures, lengths : ndarray
        Two rows per interval (2i, 2i+1), the intrinsic rows of :class:`ArcSpline`.

    Notes
    -----
    The junction is placed by the chord of each arc, c1 = l sin(phi2)/sin((a+b)/2),
    c2 = -l sin(phi1)/sin((a+b)/2), with phi1, phi2 the chord directions of the arcs;
    a straight interval gives two lines (k = 0).  The free parameter theta is the
    book's: theta = alpha (C type), theta = (3 alpha - beta)/2 (S type).

    Examples
    --------
    >>> import numpy as np
    >>> a, t, k, L = biarc_segments(np.array([[0.0, 0.0]]), np.array([[0.0, 1.0]]),
    ...                             np.array([[2.0, 0.0]]), np.array([[0.0, -1.0]]))
    >>> k.round(12).tolist(), float(L.sum().round(12))   # the half circle of radius 1
    ([-1.0, -1.0], 3.14159265359)
    """
    p0, p1 = np.atleast_2d(p0).astype(float), np.atleast_2d(p1).astype(float)
    t0, t1 = np.atleast_2d(t0).astype(float), np.atleast_2d(t1).astype(float)
    d = p1 - p0
    length = np.hypot(d[:, 0], d[:, 1])
    if (length == 0).any():
        raise ValueError(f"biarc: coincident end points in interval {int(np.argmax(length == 0))}")
    u = d / length[:, None]
    alpha = signed_angle(t0, u)
    beta = signed_angle(u, t1)
    # rounding-level chord angles (collinear runs) are exact lines, never 1e12 radii
    alpha[np.abs(alpha) < _STRAIGHT] = 0.0
    beta[np.abs(beta) < _STRAIGHT] = 0.0
    if (np.abs(alpha) >= np.pi).any() or (np.abs(beta) >= np.pi).any():
        bad = int(np.argmax((np.abs(alpha) >= np.pi) | (np.abs(beta) >= np.pi)))
        raise ValueError(f"biarc: tangent points straight back along the chord in interval {bad}")
    c_type = alpha * beta > 0
    theta = np.where(c_type, alpha, 0.5 * (3.0 * alpha - beta))
    half_sum = 0.5 * (alpha + beta)
    phi1 = 0.5 * theta - alpha
    phi2 = 0.5 * (theta - alpha + beta)
    s = np.sin(half_sum)
    straight = s == 0  # only when alpha = beta = 0 (C type excludes zero, S type has phi1 = -phi2)
    s_safe = np.where(straight, 1.0, s)
    c1 = np.where(straight, 0.5 * length, length * np.sin(phi2) / s_safe)
    c2 = np.where(straight, 0.5 * length, -length * np.sin(phi1) / s_safe)
    # S type: equal chords l / (2 cos((a+b)/4)); avoids 0/0 when a = -b
    eq = 0.5 * length / np.cos(0.5 * half_sum)
    c1 = np.where(c_type, c1, eq)
    c2 = np.where(c_type, c2, eq)
    turn1, turn2 = theta, alpha + beta - theta
    len1 = c1 / np.sinc(turn1 / (2 * np.pi))
    len2 = c2 / np.sinc(turn2 / (2 * np.pi))
    junction = p0 + rotate(u, phi1) * c1[:, None]
    tc = rotate(t0, theta)
    n = len(p0)
    starts = np.empty((2 * n, 2))
    starts[0::2], starts[1::2] = p0, junction
    tangents = np.empty((2 * n, 2))
    tangents[0::2], tangents[1::2] = t0, tc
    curv = np.empty(2 * n)
    curv[0::2], curv[1::2] = turn1 / len1, turn2 / len2
    lengths = np.empty(2 * n)
    lengths[0::2], lengths[1::2] = len1, len2
    return starts, tangents, curv, lengths


def biarc_interpolate(points, start_tangent=None, end_tangent=None, *, closed=False,
                      lam=DEFAULT_LAM, tangents=None, shape_preserving=True):
    """Biarc spline through the points (Definition 6.1.1).

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Points to interpolate (see :func:`optimal_tangents`).
    start_tangent, end_tangent : array_like, shape (2,), optional
        End directions of an open curve.
    closed : bool
        A closed spline (the last biarc returns to the first point).
    lam, shape_preserving
        As in :func:`optimal_tangents`.
    tangents : array_like, shape (n, 2), optional
        Tangents to use instead of those of :func:`optimal_tangents`.

    Returns
    -------
    ArcSpline
        Segments 2i and 2i+1 join point i to point i+1, G1 at every point.

    Raises
    ------
    ValueError
        Bad points or tangents, or both ``tangents`` and end tangents given.

    Examples
    --------
    >>> import numpy as np
    >>> p = np.array([[0, 0], [1, 1], [2, 0], [3, 1]], dtype=float)
    >>> s = biarc_interpolate(p)
    >>> len(s), float(np.abs(s.evaluate(s.breaks[::2]) - p).max()) < 1e-12
    (6, True)
    """
    p = as_points(points, closed=closed)
    if tangents is None:
        t = energy_tangents(p, start_tangent, end_tangent, closed, lam, shape_preserving)
    else:
        if start_tangent is not None or end_tangent is not None:
            raise ValueError("give either tangents= or start/end tangents, not both")
        t = as_unit_vectors(tangents, len(p))
    return spline_through(p, t, closed)


def spline_through(p, t, closed):
    """Biarc ArcSpline through checked points ``p`` with unit tangents ``t``."""
    q = np.vstack([p, p[:1]]) if closed else p
    tq = np.vstack([t, t[:1]]) if closed else t
    return ArcSpline._trusted(*biarc_segments(q[:-1], tq[:-1], q[1:], tq[1:]), closed)
