"""Arcs between vertices of a polyline, each certified against its stretch.

For an arc from vertex i to vertex j (centre C, radius r) whose stretch turns one way
about C by less than a full turn, every ray from C meets the arc once and the stretch
once, so the two-sided distance is at most the largest |rho - r| along the stretch:
at its vertices, and r - rho at each chord's point nearest to C.  A line is certified
the same way with perpendiculars, when the stretch runs forwards along it.  Among the
circles through vertices i and j (centre (0, s) in the chord's frame, chord c:
rho^2 - r^2 = x^2 + y^2 - c^2/4 - 2 s y) the one minimising the largest residual at the
vertices and chord midpoints is found exactly (``_minimax``): the residual t (rho^2 -
r^2), t = 1/2s, linear in t (the chord at t = 0), for arcs of up to a quarter turn either
way, else rho^2 - r^2, linear in s (a half turn at s = 0).
"""

import math

import numpy as np

_STEPS = 64  # of _minimax: a handful suffice
_LINE = 1e4  # |centre offset| / chord beyond which a circle is taken as its chord
MAX_SWEEP = 2 * np.pi - 1e-3  # short of a full turn; and past a half turn the ends 4 grid units apart


def _minimax(b, a):
    """s minimising f(s) = max_k |b_k s - a_k| (convex, piecewise linear).  The roots of
    the residuals bracket it; each step goes to the crossing of the lines that support f
    at the bracket's ends, and stops when f there meets that lower bound (exact once both
    lines are the optimum's)."""
    ok = b != 0
    if not ok.any():
        return 0.0
    roots = a[ok] / b[ok]
    lo, hi = roots.min(), roots.max()

    def support(s):  # the line m s - q through (s, f(s)) with f's slope there
        r = b * s - a
        k = np.abs(r).argmax()
        sign = 1.0 if r[k] >= 0 else -1.0
        return sign * b[k], sign * a[k]

    (m1, q1), (m2, q2) = support(lo), support(hi)
    if m1 >= 0 or m2 <= 0:
        return lo if m1 >= 0 else hi
    s = lo
    for _ in range(_STEPS):
        s = (q1 - q2) / (m1 - m2)
        m, q = support(s)
        value, lower = m * s - q, m1 * s - q1
        if value - lower <= 1e-12 * abs(value) or m == 0:
            break
        if m < 0:
            m1, q1 = m, q
        else:
            m2, q2 = m, q
    return s


def stretch_fit(q, limits=(None, None), z=None, tol=np.inf, grid=0.0):
    """(deviation, centre or None for a line, sweep) of the best arc or line from the
    first to the last vertex of a stretch that the certificate covers, else (inf, None,
    0); ``q`` (2k+1, 2): its vertices with each chord's midpoint between.  With ``z``
    (the vertices' Z) the arc is a helix whose Z is linear in its angle (a line: in its
    length), and the deviation is in 3D.  A deviation found above ``tol`` is not
    completed: inf.  An arc past a half turn needs its ends 4 ``grid`` units apart, so
    that a centre rounded to the grid cannot close it."""
    qx, qy = q[:, 0], q[:, 1]
    cx, cy = qx[-1] - qx[0], qy[-1] - qy[0]
    c = math.hypot(cx, cy)
    if c == 0:
        return np.inf, None, 0.0  # a closed loop: no arc or line from a point to itself
    ex, ey = cx / c, cy / c
    mx, my = 0.5 * (qx[0] + qx[-1]), 0.5 * (qy[0] + qy[-1])
    dx, dy = qx - mx, qy - my
    x, y = dx * ex + dy * ey, dy * ex - dx * ey  # in the chord's frame
    a = x * x + y * y - 0.25 * c * c  # rho^2 - r^2 = a - 2 s y about the centre (0, s)
    t = _minimax(a, y)  # t (rho^2 - r^2) / 2, t = 1 / 2s: lines at t = 0
    s = np.inf if t == 0 else 0.5 / t
    if abs(s) < 0.5 * c:  # more than a quarter turn: weighed as rho^2 - r^2 (a half turn at s = 0)
        s = _minimax(2 * y, a)
    if abs(s) > _LINE * c:
        return _line(x[::2], y[::2], z)
    r = math.hypot(0.5 * c, s)
    lo, hi = limits
    if (lo is not None and r < lo) or (hi is not None and r > hi):
        return _line(x[::2], y[::2], z)
    y = y - s  # about the centre
    rho = np.hypot(x, y)
    dev = float(np.abs(rho - r).max())  # at the vertices and midpoints
    if dev > tol:
        return np.inf, None, 0.0
    vx, vy = x[::2], y[::2]
    turn = np.arctan2(vx[:-1] * vy[1:] - vy[:-1] * vx[1:], vx[:-1] * vx[1:] + vy[:-1] * vy[1:])
    sweep = float(turn.sum())
    if not (turn.min() > 0 or turn.max() < 0) or abs(sweep) > MAX_SWEEP or abs(sweep) > np.pi and c < 4 * grid:
        return np.inf, None, 0.0
    dx, dy = vx[1:] - vx[:-1], vy[1:] - vy[:-1]
    u = np.clip(-(vx[:-1] * dx + vy[:-1] * dy) / (dx * dx + dy * dy), 0.0, 1.0)
    nearest = np.hypot(vx[:-1] + u * dx, vy[:-1] + u * dy)
    dev = max(dev, r - float(nearest.min()))
    centre = np.array([mx - s * ey, my + s * ex])
    if z is None:
        return dev, centre, sweep
    fraction = np.concatenate([[0.0], np.cumsum(turn)]) / sweep
    # the ray's angle along a chord is linear in the chord's parameter but for the
    # spread of 1 / rho^2 over it
    rho = rho[::2]
    bend = np.diff(fraction) * (np.maximum(rho[:-1], rho[1:]) ** 2 / nearest**2 - 1)
    return _with_z(dev, z, fraction, bend), centre, sweep


def _line(x, y, z):
    """The chord from the first to the last vertex (x along it, y across)."""
    if np.diff(x).min() <= 0:
        return np.inf, None, 0.0
    return _with_z(float(np.abs(y).max()), z, (x - x[0]) / (x[-1] - x[0]), 0.0), None, 0.0


def _with_z(dev, z, fraction, bend):
    """The 3D deviation of a stretch paired point by point (by the same rays, or
    perpendiculars) with its arc or line.  The written Z is linear in ``fraction`` (0 at
    the first vertex, 1 at the last), the stretch's Z linear along each chord, and the
    fraction along a chord departs from linear in it by at most ``bend`` (0 for a line):
    their gap is at most the larger one at the chord's vertices plus |dZ| x bend."""
    if z is None:
        return dev
    gap = np.abs(z - (z[0] + (z[-1] - z[0]) * fraction))
    dz = (np.maximum(gap[:-1], gap[1:]) + abs(z[-1] - z[0]) * bend).max()
    return float(np.hypot(dev, dz))


def greedy_arcs(p, tol, limits=(None, None), z=None, grid=0.0):
    """Moves (i, j, centre or None, sweep, deviation) from p[0] to p[-1], each the longest
    stretch from the last end that ``stretch_fit`` certifies within tol (a single chord
    always does: itself), searched by galloping out from the last move's span."""
    n = len(p) - 1
    moves, i, span = [], 0, 2
    q = np.empty((2 * n + 1, 2))
    q[::2], q[1::2] = p, 0.5 * (p[1:] + p[:-1])

    def fits(j):
        dev, centre, sweep = stretch_fit(q[2 * i:2 * j + 1], limits, None if z is None else z[i:j + 1], tol, grid)
        return (j, centre, sweep, dev) if dev <= tol else None

    while i < n:
        best, bad = (i + 1, None, 0.0, 0.0), n + 1  # best: fits; bad: does not (n + 1: past the end)
        guess = min(i + span, n)
        found = fits(guess) if guess > i + 1 else None
        if found is None:
            bad = guess if guess > i + 1 else bad
        else:
            best, step = found, 1
            while best[0] + step <= n:
                found = fits(best[0] + step)
                if found is None:
                    bad = best[0] + step
                    break
                best, step = found, 2 * step
        while bad - best[0] > 1:
            m = (best[0] + bad) // 2
            found = fits(m)
            if found is None:
                bad = m
            else:
                best = found
        moves.append((i, *best))
        span = max(2, best[0] - i)
        i = best[0]
    return moves
