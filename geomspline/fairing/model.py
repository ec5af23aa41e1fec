"""The linear model of the converging schedule (§6.2, ``fair_points``' Notes): the
turn curvature and the residuals of the fair-state energy, linear in the moves along
the normals ((6.2.7) linearised), and their Gauss-Newton normal equations as a band of
half-width ``HALF_BAND`` (cyclic when closed; solved by ``banded.band_solve``).
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.ndimage import uniform_filter1d

from ..biarc import energy_tangents
from ..core.planar import cross, signed_angle, unit_chords

__all__ = ["HALF_BAND", "Problem", "end_turns", "linear_model", "normal_equations", "phi_about", "turn_curvature", "with_fidelity"]

HALF_BAND = 4  # half-width of the band of the normal equations (k_ss of moves: 5 points)
END_SLOPE = 0.005  # phi's slope at least this near an open curve's ends (|k| >= 14 k0: a leading edge) ...
END_SHARE = 0.1  # ... on this share of its turning points at either end
DENSE_END = 0.5  # a free open end whose end chord is below this x the median chord is a dense end (a leading edge) ...
DENSE_END_FIDELITY = 16.0  # ... whose end point's fidelity weighs this x the others' (``Problem.fidelity``)


@dataclass(frozen=True)
class Problem:
    """What every step of the default schedule keeps: the input points ``p0``, the
    radius every point stays within, ``closed``, the tangents' ``lam`` and ``ends``
    (start, end tangent or None), the ``movable`` (n,) points (not ``fixed``)."""

    p0: np.ndarray
    radius: float
    closed: bool
    lam: float
    ends: tuple
    movable: np.ndarray

    @property
    def allowed(self):
        """How far each point may move, (n,)."""
        return np.full(len(self.p0), self.radius)

    def tangents(self, p):
        """The plain optimal tangents (6.1.4) of points ``p``."""
        return energy_tangents(p, *self.ends, self.closed, self.lam, False)

    @cached_property
    def chords(self):
        """The lengths of the input polyline's chords, (n - 1,) (an open curve's)."""
        return np.hypot(*np.diff(self.p0, axis=0).T)

    @cached_property
    def median_chord(self):
        """The median of ``chords``."""
        return float(np.median(self.chords))

    @cached_property
    def fidelity(self):
        """The weight of each point's fidelity term, (n,): 1, and ``DENSE_END_FIDELITY`` at
        the end point of each free (no tangent given, movable) end of an open curve whose
        end chord is below ``DENSE_END`` x the median chord.  There a move d of the end
        point along its normal turns the end chord by d / l, the steepest lever on any turn
        of the curve, and the energy's end (the curvature free to vary linearly up to it)
        straightens a rising nose by moving the end point alone: on the airfoil census of
        issue 28 the free end point sat 1.57 noise deviations rms off the true curve (0.56
        inside), 0.83 outward (median), and pinned ends had the lower curvature error on
        72 % of the surfaces.  Weighted, it stays near its data as a pinned end does, yet
        may still move off its noise."""
        w = np.ones(len(self.p0))
        if self.closed or len(self.p0) < 3:
            return w
        least = DENSE_END * self.median_chord
        for end, (tangent, chord) in zip((0, -1), zip(self.ends, self.chords[[0, -1]])):
            if tangent is None and self.movable[end] and chord < least:
                w[end] = DENSE_END_FIDELITY
        return w

    @cached_property
    def end_tangents(self):
        """The given (start, end) tangents as unit vectors (2,), or None each."""
        return tuple(None if t is None else np.asarray(t, float) / np.hypot(*np.asarray(t, float)) for t in self.ends)

    @property
    def given(self):
        """Whether an open curve's end tangent is given (a closed curve takes none)."""
        return not self.closed and any(t is not None for t in self.ends)


class _Rows:
    """A matrix whose row r has the values ``vals[r]`` in the consecutive columns
    ``first + r + 0 .. width - 1`` (cyclic mod n when closed; a closed curve has n rows):
    the derivatives of the turn curvature (3 columns) and of its second difference (5)."""

    def __init__(self, vals, first, n, closed):
        self.vals, self.first, self.n, self.closed = vals, int(first), n, closed

    def _take(self, d, c):
        """d at the columns of entry c of every row (0 past an open curve's ends, where an
        end's row, ``end_turns``, has no entry)."""
        start = self.first + c
        if self.closed:
            return np.roll(d, -start)
        stop = start + len(self.vals)
        if 0 <= start and stop <= len(d):
            return d[start:stop]
        return np.r_[0.0, d, 0.0][start + 1:stop + 1]

    def _put(self, out, c, v):
        """out at the columns of entry c of every row += v (none past an open curve's ends)."""
        start = self.first + c
        if self.closed:
            out += np.roll(v, start)
        else:
            lo, hi = max(start, 0), min(start + len(v), len(out))
            out[lo:hi] += v[lo - start:hi - start]

    def __matmul__(self, d):
        return sum(self.vals[:, c] * self._take(d, c) for c in range(self.vals.shape[1]))

    def rmatvec(self, v):
        """``M.T @ v``."""
        out = np.zeros(self.n)
        for c in range(self.vals.shape[1]):
            self._put(out, c, self.vals[:, c] * v)
        return out

    def row_norms(self):
        square = self.vals * self.vals  # summed column by column, left to right (as numpy sums a short row)
        total = square[:, 0].copy()
        for c in range(1, square.shape[1]):
            total += square[:, c]
        return np.sqrt(total)

    def gram(self, band, weights=None):
        """Add ``M.T diag(weights) M`` to the cyclic ``band`` (see ``band_solve``): the
        offsets >= 0 from the products of entries, the others by symmetry."""
        width = self.vals.shape[1]
        upper = np.zeros((width, self.n))
        for a in range(width):
            va = self.vals[:, a] if weights is None else weights * self.vals[:, a]
            for b in range(a, width):
                self._put(upper[b - a], a, va * self.vals[:, b])
        for o in range(width):
            band[HALF_BAND + o] += upper[o]
            if o:  # A[i, i - o] = A[i - o, i]
                if self.closed:
                    band[HALF_BAND - o] += np.roll(upper[o], o)
                else:
                    band[HALF_BAND - o, o:] += upper[o, :-o]
        return band


def turn_rows(p, normal, closed, ends=(None, None)):
    """The turns at the turning points, their spans (the mean of the two chords), the rows
    of dk = d(turn / span) with respect to moves d along the normals (columns j - 1, j,
    j + 1 of turning point j), the turning points and the chord lengths.  ``ends``: the
    given unit (start, end) tangents of an open curve (or None each), each making its
    end a turning point (``end_turns``).

    A move d_j of P_j along N_j turns chord (j, j+1) by (cross(u, N_{j+1}) d_{j+1} -
    cross(u, N_j) d_j) / l: (6.2.7) linearised, for all points at once.
    """
    n = len(p)
    u, length = unit_chords(p, closed)
    a = np.arange(len(length))
    c_end = cross(u, normal[(a + 1) % n]) / length
    c_start = cross(u, normal[a]) / length
    if closed:  # turn at point j: from chord j - 1 to chord j
        turn = signed_angle(np.roll(u, 1, axis=0), u)
        span = 0.5 * (np.roll(length, 1) + length)
        at = a
        before, after = (np.roll(c_start, 1), np.roll(c_end, 1)), (c_start, c_end)
    else:
        turn = signed_angle(u[:-1], u[1:])
        span = 0.5 * (length[:-1] + length[1:])
        at = np.arange(1, n - 1)
        before, after = (c_start[:-1], c_end[:-1]), (c_start[1:], c_end[1:])
    rows = np.stack([before[0], -after[0] - before[1], after[1]], axis=1)
    if not closed:
        (t0, s0), (t1, s1) = end_turns(u, length, ends)
        if t0 is not None:  # the first chord turns from the fixed tangent: column j - 1 empty
            turn, span, at = np.r_[t0, turn], np.r_[s0, span], np.r_[0, at]
            rows = np.vstack([[0.0, -c_start[0], c_end[0]], rows])
        if t1 is not None:
            turn, span, at = np.r_[turn, t1], np.r_[span, s1], np.r_[at, n - 1]
            rows = np.vstack([rows, [c_start[-1], -c_end[-1], 0.0]])
    return turn, span, rows / span[:, None], at, length


def end_turns(u, length, ends):
    """(turn, span) at each end of an open polygon (unit chords ``u``, ``length``) whose
    unit tangent ``ends`` is given, else (None, None): the turn from the tangent to the
    end chord over half that chord, 2 alpha / l, the end curvature of (6.2.2)."""
    t0, t1 = ends
    start = (None, None) if t0 is None else (float(signed_angle(t0, u[0])), 0.5 * length[0])
    end = (None, None) if t1 is None else (float(signed_angle(u[-1], t1)), 0.5 * length[-1])
    return start, end


def linear_model(p, normal, closed, about=None, weights=None, ends=(None, None)):
    """Turn curvature k_j = turn_j / s_j at the turning points, its derivative K with
    respect to moves d along the normals, the weighted residuals J d + r0 of the energy
    (K and J as ``_Rows``), the mean chord (the fidelity weight of every point) and the
    turning points.  ``about``: (k0, kb), the energy on phi(k) linearised about kb (see
    ``phi_about``); None: on k_ss with relative weights from these points.  ``weights``
    (n,): the local weights of the energy (``local_weights``), row by row at its centre
    point.  ``ends``: the given unit end tangents, each an open end's turning point.  K
    from ``turn_rows`` ((6.2.7) linearised).
    """
    n = len(p)
    turn, span, rows, at, length = turn_rows(p, normal, closed, ends)
    gap = length if closed else length[at[:-1]]  # the chords after the turning points
    k = turn / span
    dk = _Rows(rows, at[0] - 1, n, closed)
    # phi(k)_ss at the turning points between two gaps, weighted by its share of arc length
    nxt = np.roll(gap, -1) if closed else gap[1:]
    gap = gap if closed else gap[:-1]
    mid = 0.5 * (gap + nxt)
    lo, hi = 1.0 / (gap * mid), 1.0 / (nxt * mid)  # k_ss = lo k_j - (lo + hi) k_{j+1} + hi k_{j+2}
    given = [] if closed else [i for i, j in ((0, 1), (-1, -2)) if at[i] in (0, n - 1) and at[i] != at[j]]
    if about is None:  # k_ss weighted by 1 / (k^2 + k0^2)^2 (k0: mean |k|), k the largest |k| of its 3
        phi, dphi = k, dk.vals
        size = np.abs(k)
        for i, j in zip(given, (1 if i == 0 else -2 for i in given)):
            size[i] = size[j]  # a given end's turn sized as its neighbour's: no cheap spike there
        size = np.maximum(size, np.maximum(np.roll(size, 1), np.roll(size, -1)))
        k0 = _mean_curvature(turn, span)
        rel = 1.0 / (size * size + k0 * k0) ** 2 if k0 > 0 else np.ones(len(k))
        rel = np.roll(rel, -1) if closed else rel[1:-1]
        w = np.sqrt(mid * rel / rel.mean())
    else:  # phi(k) ~ phi(kb) + phi'(kb) (k - kb), phi(x) = k0 arctan(x / k0), phi' floored at the ends
        k0, kb = about
        if given:  # a given end linearised about its neighbour's curvature: a spike there costs in full
            kb = kb.copy()
            for i in given:
                kb[i] = kb[1 if i == 0 else -2]
        slope = np.maximum(1.0 / (1.0 + (kb / k0) ** 2), _end_slope(len(kb), closed))
        phi = k0 * np.arctan(kb / k0) + slope * (k - kb)
        dphi = dk.vals * slope[:, None]
        w = np.sqrt(mid)
    if weights is not None:  # row r of phi_ss is centred at the turning point after its first
        w = w * np.sqrt(np.roll(weights, -1)[:len(mid)] if closed else weights[at[1:1 + len(mid)]])
    rows = len(mid)
    shifted = [np.roll(dphi, -s, axis=0)[:rows] if closed else dphi[s:s + rows] for s in range(3)]
    jac = np.zeros((rows, 5))
    jac[:, 0:3] += lo[:, None] * shifted[0]
    jac[:, 1:4] -= (lo + hi)[:, None] * shifted[1]
    jac[:, 2:5] += hi[:, None] * shifted[2]
    jac *= w[:, None]
    pp = [np.roll(phi, -s)[:rows] if closed else phi[s:s + rows] for s in range(3)]
    r0 = w * (lo * pp[0] - (lo + hi) * pp[1] + hi * pp[2])
    return k, dk, _Rows(jac, dk.first, n, closed), r0, float(length.sum()) / n, at, span


def _end_slope(m, closed):
    """The least slope of phi's linearisation at each of the ``m`` turning points:
    ``END_SLOPE`` on the first and last ``END_SHARE`` of an open curve's, else 0.  There
    phi saturates (a dense leading edge at the start of a section, |k| ~ 40 k0: slope
    1 / 1600), its curvature variation cost nothing and the steps left a spike there.
    Floors from the data measured worse on the airfoil census (issue 28): where the span
    is below c x noise (c = 1 floors none of tests/data/airfoils' leading edges; 3, 10)
    or below half the median span."""
    floor = np.zeros(m)
    if not closed:
        end = max(1, int(END_SHARE * m))
        floor[:end] = floor[m - end:] = END_SLOPE
    return floor


def _mean_curvature(turn, span):
    """k0 of the energies: total |turn| over the total span of the turning points."""
    return float(np.abs(turn).sum() / span.sum())


def phi_about(k, span, closed):
    """Where the energy's phi is linearised, from the turn curvature ``k`` at the turning
    points and their ``span`` (``turn_curvature``): (k0, kb), k0 the mean curvature and kb
    the curvature over 3 turning points (their total turn over their total span); None for
    a straight polygon."""
    turn = k * span
    k0 = _mean_curvature(turn, span)
    if not k0 > 0:
        return None
    mode = "wrap" if closed else "nearest"
    return k0, uniform_filter1d(turn, 3, mode=mode) / uniform_filter1d(span, 3, mode=mode)


def normal_equations(jac, r0, n):
    """Gauss-Newton normal equations of the energy's residuals J d + r0: J^T J as a cyclic
    band (see ``band_solve``), J^T r0, and the mean of the band's diagonal (its scale)."""
    hess = jac.gram(np.zeros((2 * HALF_BAND + 1, n)))
    return hess, jac.rmatvec(r0), max(float(hess[HALF_BAND].mean()), np.finfo(float).tiny)


def with_fidelity(hess, fidelity, scale):
    """A copy of the band ``hess`` with the fidelity lambda h (a number, or one per point) on its diagonal,
    plus 1e-12 x ``scale`` so that it factorises where the energy is flat."""
    a = hess.copy()
    a[HALF_BAND] += fidelity + 1e-12 * scale
    return a


def turn_curvature(p, closed, ends=(None, None)):
    """Turn over the mean adjacent chord at the turning points (all points when closed; an
    open end too where its tangent is given, ``end_turns``), and those mean chords."""
    u, length = unit_chords(p, closed)
    if closed:
        span = 0.5 * (np.roll(length, 1) + length)
        return signed_angle(np.roll(u, 1, axis=0), u) / span, span
    turn, span = signed_angle(u[:-1], u[1:]), 0.5 * (length[:-1] + length[1:])
    (t0, s0), (t1, s1) = end_turns(u, length, ends)
    if t0 is not None:
        turn, span = np.r_[t0, turn], np.r_[s0, span]
    if t1 is not None:
        turn, span = np.r_[turn, t1], np.r_[span, s1]
    return turn / span, span
