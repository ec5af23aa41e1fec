"""Local repair of a faired curve's curvature spikes (issue 28; not a method of the book):
around the point whose curvature jumps most, the points move within their discs to the
curve whose curvature varies least there (bounded least squares), kept when the fairness
figure falls and no inflection or crossing is added.
"""

import numpy as np
from scipy.optimize import lsq_linear

from ..core.planar import perp
from ..core.turns import crossing_chords, safe_tol, sign_changes, turn_signs
from .model import linear_model
from .results import curvature_tv, discrete_curvature

__all__ = ["despiked"]

_REACH = 6  # points moved on either side of a spike's centre
_HELD = 3  # points held on either side of them (their curvature joins the window's)
_LINEARISATIONS = 3  # bounded least-squares solves per window, relinearised about the last
_REPAIRS = 60  # windows tried at most per curve
_SPIKE = 2.0  # a spike: curvature's second difference over this x the smooth fit's largest


def _jumps(p, closed):
    """|k_{i-1} - 2 k_i + k_{i+1}| of the discrete curvature at every point (0 at open ends)."""
    k = discrete_curvature(p, closed=closed)
    s = np.abs(np.roll(k, 1) - 2 * k + np.roll(k, -1))
    if not closed:
        s[[0, -1]] = 0.0
    return s


def despiked(p0, p, radius, smooth, closed, movable):
    """``p`` with its curvature spikes repaired one window at a time, largest first: each
    point within ``_REACH`` of the spike moves along its normal, within ``radius`` of its
    input point of ``p0`` (``movable`` ones only), to minimise the sum of squared curvature
    differences over the window (linearised, relinearised ``_LINEARISATIONS`` times); a
    window is kept when the curvature TV falls and neither the inflection count nor the
    crossings rise.  A spike is a second difference of the curvature over ``_SPIKE`` x the
    largest of ``smooth`` (a smoothing fit of the data)."""
    n = len(p)
    if smooth is None or n < 2 * (_REACH + _HELD) + 3:
        return p
    bar = _SPIKE * _jumps(smooth, closed).max()
    inner = safe_tol(p0, radius)
    count = sign_changes(turn_signs(p, closed), closed)
    crossed = len(crossing_chords(p, closed)) > 0
    tv = curvature_tv(discrete_curvature(p, closed=closed), closed)
    tried = np.zeros(n, dtype=bool)
    for _ in range(_REPAIRS):
        s = np.where(tried, 0.0, _jumps(p, closed))
        c = int(np.argmax(s))
        if not s[c] > bar:
            break
        tried[c] = True
        q = _window_fit(p0, p, c, inner, closed, movable)
        if q is None or sign_changes(turn_signs(q, closed), closed) > count:
            continue
        q_tv = curvature_tv(discrete_curvature(q, closed=closed), closed)
        if q_tv < tv and (crossed or not len(crossing_chords(q, closed))):
            p, tv = q, q_tv
    return p


def _window_fit(p0, p, c, inner, closed, movable):
    """``p`` with the points within ``_REACH`` of ``c`` moved (see ``despiked``), or None."""
    n = len(p)
    idx = np.arange(c - _REACH - _HELD, c + _REACH + _HELD + 1)
    if closed:
        idx %= n
    else:
        idx = idx[(idx >= 0) & (idx < n)]
    free = (np.abs(np.arange(len(idx)) - (c - idx[0] if not closed else _REACH + _HELD)) <= _REACH) & movable[idx]
    if not free.any():
        return None
    sub, base = p[idx].copy(), p0[idx]
    for _ in range(_LINEARISATIONS):
        t = np.gradient(sub, axis=0)
        normal = perp(t / np.hypot(*t.T)[:, None])
        k, dk, _, _, _, _, span = linear_model(sub, normal, False)
        m = len(sub)
        big = np.zeros((len(k), m))
        rows = np.arange(len(k))
        for j in range(3):
            big[rows, rows + j] = dk.vals[:, j]
        w = 1.0 / np.sqrt(0.5 * (span[1:] + span[:-1]))
        a = (np.diff(big, axis=0) * w[:, None])[:, free]
        b = -np.diff(k) * w
        off = sub[free] - base[free]
        along = (off * normal[free]).sum(axis=1)
        root = np.sqrt(np.maximum(along ** 2 - (off * off).sum(axis=1) + inner * inner, 0.0))
        lo, hi = -along - root, -along + root
        hi = np.maximum(hi, lo + 1e-12 * inner)
        d = lsq_linear(a, b, bounds=(lo, hi), method="bvls").x
        moved = sub[free] + d[:, None] * normal[free]
        gap = np.hypot(*(moved - base[free]).T)
        over = gap > inner
        moved[over] = base[free][over] + (moved[over] - base[free][over]) * (inner / gap[over])[:, None]
        sub[free] = moved
    q = p.copy()
    q[idx] = sub
    return q
