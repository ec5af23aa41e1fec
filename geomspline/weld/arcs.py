"""Arcs between vertices of a polyline, each certified against its stretch.

For an arc from vertex i to vertex j (centre C, radius r) whose stretch turns one way
about C by less than 180 degrees, every ray from C meets the arc once and the stretch
once, so the two-sided distance is at most the largest |rho - r| along the stretch:
at its vertices, and r - rho at each chord's point nearest to C.  A line is certified
the same way with perpendiculars, when the stretch runs forwards along it.  Among the
circles through vertices i and j (``x^2 + y^2 - c^2/4 = y / t`` in the chord's frame,
t = 0 the chord) the one minimising the largest residual at the vertices and chord
midpoints is found by bisection on t (the residual is linear in t).
"""

import numpy as np

_BISECTIONS = 48
_LINE = 1e4  # |centre offset| / chord beyond which a circle is taken as its chord
_MAX_SWEEP = 0.999 * np.pi


def _best_t(a, y):
    """t minimising max |t a - y| (convex, piecewise linear)."""
    ok = np.abs(a) > 0
    if not ok.any():
        return 0.0
    roots = y[ok] / a[ok]
    lo, hi = min(0.0, roots.min()), max(0.0, roots.max())
    for _ in range(_BISECTIONS):
        t = 0.5 * (lo + hi)
        r = t * a - y
        k = np.argmax(np.abs(r))
        if a[k] * r[k] > 0:
            hi = t
        else:
            lo = t
    return 0.5 * (lo + hi)


def stretch_fit(p, limits=(None, None), z=None):
    """(deviation, centre or None for a line, sweep) of the best arc or line from p[0] to
    p[-1] that the certificate covers, else (inf, None, 0).  With ``z`` (the vertices'
    Z) the arc is a helix whose Z is linear in its angle (a line: in its length), and
    the deviation is in 3D."""
    a_pt, b_pt = p[0], p[-1]
    chord = b_pt - a_pt
    c = float(np.hypot(*chord))
    if c == 0:
        return np.inf, None, 0.0  # a closed loop: no arc or line from a point to itself
    ex = chord / c
    ey = np.array([-ex[1], ex[0]])
    mid = 0.5 * (a_pt + b_pt)
    q = np.vstack([p, 0.5 * (p[1:] + p[:-1])]) - mid
    x, y = q @ ex, q @ ey
    t = _best_t(x * x + y * y - 0.25 * c * c, y)
    s = np.inf if t == 0 else 0.5 / t
    if abs(s) > _LINE * c:
        return _line(p - mid, ex, ey, z)
    centre = mid + s * ey
    r = float(np.hypot(0.5 * c, s))
    lo, hi = limits
    if (lo is not None and r < lo) or (hi is not None and r > hi):
        return _line(p - mid, ex, ey, z)
    v = p - centre
    turn = np.diff(np.unwrap(np.arctan2(v[:, 1], v[:, 0])))
    sweep = float(turn.sum())
    if not (np.all(turn > 0) or np.all(turn < 0)) or abs(sweep) > _MAX_SWEEP:
        return np.inf, None, 0.0
    rho = np.hypot(*v.T)
    d = p[1:] - p[:-1]
    u = np.clip(-np.einsum("ij,ij->i", v[:-1], d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    nearest = np.hypot(*(v[:-1] + u[:, None] * d).T)
    dev = float(max(np.abs(rho - r).max(), (r - nearest).max()))
    fraction = np.concatenate([[0.0], np.cumsum(turn)]) / sweep
    # the ray's angle along a chord is linear in the chord's parameter but for the
    # spread of 1 / rho^2 over it
    bend = np.diff(fraction) * (np.maximum(rho[:-1], rho[1:]) ** 2 / nearest**2 - 1)
    return _with_z(dev, z, fraction, bend), centre, sweep


def _line(q, ex, ey, z):
    x = q @ ex
    if np.any(np.diff(x) <= 0):
        return np.inf, None, 0.0
    return _with_z(float(np.abs(q @ ey).max()), z, (x - x[0]) / (x[-1] - x[0]), 0.0), None, 0.0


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


def greedy_arcs(p, tol, limits=(None, None), z=None):
    """Moves (i, j, centre or None, sweep, deviation) from p[0] to p[-1], each the longest stretch
    from the last end that ``stretch_fit`` certifies within tol (a single chord always
    does: itself)."""
    n = len(p) - 1
    moves, i = [], 0
    while i < n:
        best = (i + 1, None, 0.0, 0.0)

        def fits(j):
            dev, centre, sweep = stretch_fit(p[i:j + 1], limits, None if z is None else z[i:j + 1])
            return (j, centre, sweep, dev) if dev <= tol else None

        step, bad = 2, n + 1
        while i + step <= n:
            found = fits(i + step)
            if found is None:
                bad = i + step
                break
            best, step = found, 2 * step
        lo = best[0]
        hi = min(bad, n + 1)
        while hi - lo > 1:
            m = (lo + hi) // 2
            found = fits(m)
            if found is None:
                hi = m
            else:
                best, lo = found, m
        moves.append((i, *best))
        i = best[0]
    return moves
