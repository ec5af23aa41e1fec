"""One run (a polyline) as certified lines and arcs.

The run's vertices are joined by the longest certified arcs (``arcs.greedy_arcs``,
within tol less a rounding allowance), then written by the G-code writer's own move
rounding (``formats.gcode.moves``: each centre on the output grid so that start and end
radii agree within one unit; the vertices are on the grid already).  The run is rewritten
only when the arcs' certified deviation plus the writer's bound of the written path
from them is within tol and every arc passes grbl's radius rule.  Every move ends on an
input vertex and carries the E of the input moves it replaces.
"""

from dataclasses import dataclass

import numpy as np

from ..core.arcspline import ArcSpline
from ..formats.gcode import format_int, moves as rounded_moves
from .arcs import MAX_SWEEP, greedy_arcs

_ALLOWANCES = (1.5, 3.0, 6.0)  # rounding allowances tried, in output units
_ORDER = "XYZIJK"


@dataclass
class Welded:
    """A welded run: per move its last input vertex and its text (no newline), the
    arcs written, and the certified two-sided distance of the written path from the
    run's polyline."""

    ends: list
    lines: list
    arcs: int
    error: float


def grbl_accepts(start, end, centre, mm=1.0):
    """grbl's check of arcs (start, end, centre (n, 2) in program units, ``mm``
    millimetres per unit): radii at start and end differ by at most 0.005 mm, or else by
    at most 0.1 % of the radius and 0.5 mm."""
    r0 = np.hypot(*(np.asarray(start, float) - centre).T) * mm
    r1 = np.hypot(*(np.asarray(end, float) - centre).T) * mm
    diff = np.abs(r0 - r1)
    return (diff <= 0.005) | ((diff <= 0.5) & (diff <= 0.001 * r0))


def weld_run(v, d, tol, *, z=None, limits=(None, None), words=("X", "Y", "Z", "I", "J"), controller_min_radius=0.0,
             mm=1.0):
    """The welded moves of one run, or None when welding gains nothing or cannot
    certify.  ``v``: (k+1, 2) int vertices in units of 10^-d; ``z``: (Z ints at the
    vertices, their decimals) for a helical run; ``limits``: (min, max) arc radius;
    ``words``: the letters of the plane's two axes, its normal and the centre offsets;
    arcs below ``controller_min_radius`` are lines; ``mm`` per unit."""
    h = 10.0**-d
    p = v * h
    zf = None if z is None else z[0] * 10.0**-z[1]
    for allowance in _ALLOWANCES:
        fit_tol = tol - allowance * h
        if fit_tol <= 0:
            return None
        moves = greedy_arcs(p, fit_tol, limits, zf, h)
        if len(moves) >= len(v) - 1:
            return None
        vi, _, arc, ccw, offsets, bound = rounded_moves(_spline(p, moves), d, controller_min_radius,
                                                              max_sweep=MAX_SWEEP)
        if len(vi) != len(moves) + 1:
            return None  # a move the writer split or dropped: left as it was
        if zf is not None:  # a helix: written and exact point at the same fraction, Z alike
            bound = _parametric(p, moves, vi * h, arc, offsets * h)
        deviation = max(dev for *_, dev in moves)
        if deviation + bound <= tol:
            break
    else:
        return None
    ends = [m[1] for m in moves]
    if (vi != v[[0] + ends]).any():
        return None
    centre = vi[:-1] + offsets
    if not grbl_accepts(vi[:-1][arc] * h, vi[1:][arc] * h, centre[arc] * h, mm).all():
        return None
    text = np.array(format_int(np.c_[vi[1:], offsets].ravel().tolist(), d), dtype=object).reshape(-1, 4)
    zw = [None] * len(ends) if z is None else format_int(z[0][ends].tolist(), z[1])
    lines = []
    for i, (x, y, ci, cj) in enumerate(text):
        pairs = [(words[0], x), (words[1], y)] + ([(words[2], zw[i])] if z is not None else [])
        pairs += [(words[3], ci), (words[4], cj)] if arc[i] else []
        lines.append(" ".join([("G3" if ccw[i] else "G2") if arc[i] else "G1"] +
                              [k + t for k, t in sorted(pairs, key=lambda kv: _ORDER.index(kv[0]))]))
    return Welded(ends, lines, int(arc.sum()), float(deviation + bound))


def _parametric(p, moves, vw, arc, offsets):
    """Bound of the distance between each written arc and its exact one at the same
    fraction of their sweeps (the controller runs Z linearly in it): the centres' gap,
    the radii's and the radius times the angles' (largest at an end); inf where an arc
    was written as a line."""
    out = 0.0
    for k, (i, _, centre, sweep, _) in enumerate(moves):
        if centre is None:
            continue
        if not arc[k]:
            return np.inf
        c_w = vw[k] + offsets[k]
        a0, a1 = (np.arctan2(*(q - centre)[::-1]) for q in (p[i], p[moves[k][1]]))
        w0, w1 = (np.arctan2(*(q - c_w)[::-1]) for q in (vw[k], vw[k + 1]))
        r = np.hypot(*(p[i] - centre))
        radii = np.hypot(*(vw[k] - c_w)), np.hypot(*(vw[k + 1] - c_w))
        turn = np.angle(np.exp(1j * np.array([w0 - a0, w1 - a1])))
        out = max(out, np.hypot(*(c_w - centre)) + max(abs(q - r) for q in radii) + r * np.abs(turn).max())
    return float(out)


def _spline(p, moves):
    """The moves as an ArcSpline with a corner at every joint."""
    starts, tangents, curvatures, lengths = [], [], [], []
    for i, j, centre, sweep, _ in moves:
        a, b = p[i], p[j]
        if centre is None:
            chord = b - a
            length = float(np.hypot(*chord))
            starts.append(a), tangents.append(chord / length), curvatures.append(0.0), lengths.append(length)
            continue
        radial = (a - centre) / np.hypot(*(a - centre))
        side = np.sign(sweep)
        r = float(np.hypot(*(a - centre)))
        starts.append(a), tangents.append(side * np.array([-radial[1], radial[0]]))
        curvatures.append(side / r), lengths.append(r * abs(sweep))
    return ArcSpline(np.array(starts), np.array(tangents), np.array(curvatures), np.array(lengths),
                     corners=range(1, len(moves)))
