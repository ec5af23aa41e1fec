"""Local repair of a faired curve's curvature spikes (issue 28; not a method of the book):
around the point whose curvature jumps most, the points move within their discs to the
curve whose curvature varies least there (bounded least squares), kept when the fairness
figure falls and no inflection or crossing is added.
"""

import os

import numpy as np
from scipy.optimize import lsq_linear

from ..core.planar import perp, signed_angle, unit_chords
from ..core.turns import crossing_chords, safe_tol, sign_changes, turn_signs
from .model import linear_model
from .results import curvature_tv, discrete_curvature

__all__ = ["despiked"]

_REACHES = tuple(int(r) for r in os.environ.get("H28S_REACHES", "16").split(","))
_TURN = float(os.environ.get("H28S_TURN", 1e9))
_ORDER = int(os.environ.get("H28S_ORDER", 1))
_SHIFT = bool(os.environ.get("H28S_SHIFT"))
_DENSE = float(os.environ.get("H28S_DENSE", 0))
_HELD = 3  # points held on either side of them (their curvature joins the window's)
_LINEARISATIONS = 3  # bounded least-squares solves per window, relinearised about the last
_REPAIRS = int(os.environ.get("H28S_REPS", 100))  # windows tried at most per curve


def _jumps(p, closed):
    """|k_{i-1} - 2 k_i + k_{i+1}| of the discrete curvature at every point (0 at open ends)."""
    k = discrete_curvature(p, closed=closed)
    s = np.abs(np.roll(k, 1) - 2 * k + np.roll(k, -1))
    if not closed:
        s[[0, -1]] = 0.0
    return s


def _window(n, c, reach, closed):
    idx = np.arange(c - reach, c + reach + 1)
    return idx % n if closed else idx[(idx >= 0) & (idx < n)]


def _reach(p, turns, c, closed, chords):
    """The widest reach whose window around ``c`` turns by at most ``_TURN``, or None."""
    for reach in _REACHES:
        idx = _window(len(p), c, reach, closed)
        inside = closed or (c - reach - _HELD >= 0 and c + reach + _HELD < len(p))
        dense = not inside and chords[idx[:-1]].min() < _DENSE * np.median(chords)
        if not dense and (inside or abs(turns[idx].sum()) <= _TURN):
            return reach
    return None


def _turns(p, closed):
    u, _ = unit_chords(p, closed)
    if closed:
        return signed_angle(np.roll(u, 1, axis=0), u)
    return np.r_[0.0, signed_angle(u[:-1], u[1:]), 0.0]


def despiked(p0, p, radius, closed, movable):
    """``p`` with its curvature spikes repaired one window at a time, largest jump first."""
    n = len(p)
    if n < 2 * (max(_REACHES) + _HELD) + 3:
        return p
    inner = min(safe_tol(p0, radius), float(np.hypot(*(p - p0).T).max()))
    count = sign_changes(turn_signs(p, closed), closed)
    crossed = len(crossing_chords(p, closed)) > 0
    tv = curvature_tv(discrete_curvature(p, closed=closed), closed)
    tried = np.zeros(n, dtype=bool)
    for _ in range(_REPAIRS):
        s = np.where(tried, 0.0, _jumps(p, closed))
        c = int(np.argmax(s))
        if not s[c] > 0:
            break
        tried[c] = True
        reach = _reach(p, _turns(p, closed), c, closed, unit_chords(p, closed)[1])
        if reach is None:
            continue
        q = _window_fit(p0, p, c, reach, inner, closed, movable)
        if q is None or sign_changes(turn_signs(q, closed), closed) > count:
            continue
        q_tv = curvature_tv(discrete_curvature(q, closed=closed), closed)
        if q_tv < tv and (crossed or not len(crossing_chords(q, closed))):
            p, tv = q, q_tv
    return p


def _window_fit(p0, p, c, reach, inner, closed, movable):
    """``p`` with the points within ``reach`` of ``c`` moved (see ``despiked``), or None."""
    n = len(p)
    idx = np.arange(c - reach - _HELD, c + reach + _HELD + 1)
    if closed:
        idx %= n
        at = reach + _HELD
    elif _SHIFT:
        c = min(max(c, reach + _HELD), n - 1 - reach - _HELD)
        idx = np.arange(c - reach - _HELD, c + reach + _HELD + 1)
        at = reach + _HELD
    else:
        at = c - max(idx[0], 0)
        idx = idx[(idx >= 0) & (idx < n)]
    free = (np.abs(np.arange(len(idx)) - at) <= reach) & movable[idx]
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
        if _ORDER == 1:
            w = 1.0 / np.sqrt(0.5 * (span[1:] + span[:-1]))
        else:
            w = 1.0 / span[1:-1] ** 1.5
        a = (np.diff(big, _ORDER, axis=0) * w[:, None])[:, free]
        b = -np.diff(k, _ORDER) * w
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
