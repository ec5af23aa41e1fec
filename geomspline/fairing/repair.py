"""Local repair of a faired curve's curvature spikes (issue 28; not a method of the book):
around the point whose curvature jumps most, the points move within their discs to the
curve whose curvature varies least there (bounded least squares); a window is kept when
the fairness figure falls and no inflection or crossing is added.
"""

import numpy as np
from scipy.optimize import lsq_linear

from ..core.planar import perp, unit_chords
from ..core.turns import crossing_chords, safe_tol, sign_changes, turn_signs
from .model import linear_model
from .results import curvature_tv, discrete_curvature

__all__ = ["REPAIR_POINTS", "despiked"]

REPAIR_POINTS = 2000  # curves of at most this many points are repaired (each window costs O(n) checks)
_REACHES = (16, 10, 6)  # points moved on either side of a spike, the widest the window allows first
_HELD = 3  # points held on either side of them (their curvature joins the window's)
_DENSE = 0.5  # no window is moved where a chord is below this x the median (a dense leading edge)
_LINEARISATIONS = 3  # bounded least-squares solves per window, relinearised about the last
_GAIN = 0.01  # a window is kept when it lowers the curvature TV by at least this share (not polish)
_SPIKY = 8.0  # a converged fair state is repaired only where its largest jump is over this x its rms curvature
_REPAIRS = 100  # windows tried at most per curve


def despiked(p0, p, radius, closed, movable, converged=False):
    """``p`` with its curvature spikes repaired one window at a time, the largest jump
    |k_{i-1} - 2 k_i + k_{i+1}| of the discrete curvature first (each point tried once,
    ``_REPAIRS`` at most): the points within the reach of it (``_REACHES``; ``movable``
    ones only) move along their normals to minimise sum (k_{j+1} - k_j)^2 / h over the
    window, linearised, each within its disc around ``p0`` of radius ``radius`` or the
    largest move of ``p`` if smaller (the comparison with a smoothing spline holds both to
    the same largest move).  Kept when the curvature TV falls by ``_GAIN`` of itself at
    least and neither the inflections nor the crossings rise.  A window that meets points
    far denser than the median (a leading edge) is narrowed until it does not: there the
    true curvature changes fastest and the least-varying curvature would flatten it.  A
    ``converged`` fair state is left alone unless its largest jump exceeds ``_SPIKY`` x
    its rms curvature (repaired, the family curves' smoothly varying curvature flattened:
    their error rose above splprep's)."""
    n = len(p)
    if n < 2 * (_REACHES[0] + _HELD) + 3 or n > REPAIR_POINTS or radius <= 0:
        return p
    k_p = discrete_curvature(p, closed=closed)
    jumps = _jumps(k_p, closed)
    if converged and not jumps.max() > _SPIKY * np.sqrt(np.mean(k_p * k_p)):
        return p
    inner = min(safe_tol(p0, radius), float(np.hypot(*(p - p0).T).max()))
    count = sign_changes(turn_signs(p, closed), closed)
    crossed = len(crossing_chords(p, closed)) > 0
    tv, chords = curvature_tv(k_p, closed), unit_chords(p, closed)[1]
    tried = np.zeros(n, dtype=bool)
    for _ in range(_REPAIRS):
        s = np.where(tried, 0.0, jumps)
        c = int(np.argmax(s))
        if not s[c] > 0:
            break
        tried[c] = True
        reach = _reach(chords, c, closed)
        q = None if reach is None else _window_fit(p0, p, c, reach, inner, closed, movable)
        if q is None or sign_changes(turn_signs(q, closed), closed) > count:
            continue
        k_q = discrete_curvature(q, closed=closed)
        q_tv = curvature_tv(k_q, closed)
        if q_tv < (1.0 - _GAIN) * tv and (crossed or not len(crossing_chords(q, closed))):
            p, tv, jumps, chords = q, q_tv, _jumps(k_q, closed), unit_chords(q, closed)[1]
    return p


def _jumps(k, closed):
    """|k_{i-1} - 2 k_i + k_{i+1}| of the discrete curvature ``k`` at every point (0 at open ends)."""
    s = np.abs(np.roll(k, 1) - 2 * k + np.roll(k, -1))
    if not closed:
        s[[0, -1]] = 0.0
    return s


def _reach(chords, c, closed):
    """The widest of ``_REACHES`` whose window around point ``c`` meets no chord (of the
    curve's chord lengths ``chords``) below ``_DENSE`` x the median; None if none is."""
    n = len(chords) if closed else len(chords) + 1
    least = _DENSE * np.median(chords)
    for reach in _REACHES:
        idx = np.arange(c - reach - _HELD, c + reach + _HELD)
        idx = idx % n if closed else idx[(idx >= 0) & (idx < n - 1)]
        if chords[idx].min() >= least:
            return reach
    return None


def _window_fit(p0, p, c, reach, inner, closed, movable):
    """``p`` with the points within ``reach`` of ``c`` moved (see ``despiked``), or None."""
    n = len(p)
    idx = np.arange(c - reach - _HELD, c + reach + _HELD + 1)
    if closed:
        idx %= n
        at = reach + _HELD
    else:
        at = c - max(idx[0], 0)
        idx = idx[(idx >= 0) & (idx < n)]
    free = (np.abs(np.arange(len(idx)) - at) <= reach) & movable[idx]
    if not free.any():
        return None
    sub, base = p[idx].copy(), p0[idx]
    rows = np.arange(len(idx) - 2)
    for _ in range(_LINEARISATIONS):
        t = np.gradient(sub, axis=0)
        normal = perp(t / np.hypot(*t.T)[:, None])
        k, dk, _, _, _, _, span = linear_model(sub, normal, False)
        big = np.zeros((len(k), len(sub)))  # dk/dd, dense: the window is small
        for j in range(3):
            big[rows, rows + j] = dk.vals[:, j]
        w = 1.0 / np.sqrt(0.5 * (span[1:] + span[:-1]))
        off = sub[free] - base[free]
        along = (off * normal[free]).sum(axis=1)
        root = np.sqrt(np.maximum(along ** 2 - (off * off).sum(axis=1) + inner * inner, 0.0))
        lo, hi = -along - root, -along + root  # the disc's chord along the normal
        d = lsq_linear((np.diff(big, axis=0) * w[:, None])[:, free], -np.diff(k) * w,
                       bounds=(lo, np.maximum(hi, lo + 1e-12 * inner)), method="bvls").x
        moved = sub[free] + d[:, None] * normal[free]
        gap = np.hypot(*(moved - base[free]).T)
        over = gap > inner  # the chord's ends, off the disc by rounding: back onto it
        moved[over] = base[free][over] + (moved[over] - base[free][over]) * (inner / gap[over])[:, None]
        sub[free] = moved
    q = p.copy()
    q[idx] = sub
    return q
