"""Turn signs of planar polylines, their inflection count, and the guard that keeps
moved points from gaining inflections (Wang & Wang, Computational Geometry, §6.2.1).

Fairing (§6.2) and inflection removal move points within a tolerance disc; these
functions check the two promises they make: no point leaves its disc
(:func:`within_disc`) and the number of inflections never rises (:func:`guard`).

Examples
--------
>>> import numpy as np
>>> s = np.linspace(0, 2 * np.pi, 40)
>>> count_inflections(np.c_[s, np.sin(s)])
1
"""

import numpy as np

from .planar import cross
from .validation import as_points

__all__ = ["sign_changes", "turn_signs", "count_inflections", "guard", "within_disc", "safe_tol"]

ZERO_TURN = 1e-12  # |sin(turn)| at or below which a corner counts as straight
_ROUNDING = 64 * np.finfo(float).eps  # relative coordinate error a turn must exceed


def sign_changes(signs, closed):
    """Number of sign changes of a sign sequence, zeros skipped (cyclic if closed)."""
    nz = signs[signs != 0]
    if len(nz) < 2:
        return 0
    count = int(np.count_nonzero(nz[1:] != nz[:-1]))
    return count + int(closed and nz[-1] != nz[0])


def turn_signs(p, closed):
    """Sign (-1, 0, +1) of the polyline's turn at every point (0 at open ends).

    A turn counts as zero when |sin(turn)| <= 1e-12 or when its cross product is within
    what rounding of coordinates of this magnitude can produce.
    """
    return _signs_at(p, np.arange(len(p)), closed, _noise_scale(p))


def _noise_scale(p):
    return _ROUNDING * max(-float(p.min()), float(p.max()))


def _signs_at(p, idx, closed, noise):
    """``turn_signs(p, closed)[idx]`` (``noise``: ``_noise_scale`` of the coordinates)."""
    n = len(p)
    s = np.zeros(len(idx), dtype=np.int8)
    inner = np.ones(len(idx), dtype=bool) if closed else (idx > 0) & (idx < n - 1)
    j = idx[inner]
    c = p[j]
    a, b = c - p[(j - 1) % n], p[(j + 1) % n] - c
    cr = cross(a, b)
    la, lb = np.sqrt((a * a).sum(axis=1)), np.sqrt((b * b).sum(axis=1))
    zero = np.abs(cr) <= la * (ZERO_TURN * lb + noise) + noise * lb
    out = np.sign(cr).astype(np.int8)
    out[zero] = 0
    s[inner] = out
    return s


def count_inflections(points, *, closed=False):
    """Number of inflections of a polyline: sign changes of its turns, straight
    corners skipped (cyclic when ``closed``).

    Parameters
    ----------
    points : array_like, shape (n, 2)
        The polyline's points.
    closed : bool
        Count the turns at the seam too.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        Bad points.

    Examples
    --------
    >>> count_inflections([[0, 0], [1, 1], [2, 1], [3, 2]])
    1
    """
    p = as_points(points, closed=closed)
    return sign_changes(turn_signs(p, closed), closed)


def guard(old, new, closed, limit, keep=None, old_signs=None):
    """``new`` with points put back to ``old`` until at most ``limit`` inflections remain.

    Points of ``keep`` (bool mask) are forced back first, then moved points that land on
    a neighbour.  Each round restores every moved point next to a turn whose sign differs
    from ``old``; with none moved, the count is that of ``old``, so the loop ends.
    Returns the points and their turn signs.
    """
    out = new.copy()
    if keep is not None:
        out[keep] = old[keep]
    _separate(old, out, closed)
    s_old = turn_signs(old, closed) if old_signs is None else old_signs
    n = len(out)
    while True:  # rounds update the signs near restored points; a full recount ends them
        noise = _noise_scale(out)
        s_new = _signs_at(out, np.arange(n), closed, noise)
        if sign_changes(s_new, closed) <= limit:
            return out, s_new
        out, s_new = _restore(old, out, closed, limit, s_old, s_new, noise)


def _restore(old, out, closed, limit, s_old, s_new, noise):
    """The rounds of ``guard``: put back moved points next to changed turn signs."""
    n = len(out)
    moved = (out != old).any(axis=1)
    while sign_changes(s_new, closed) > limit:
        differ = s_new != s_old
        near = differ | np.roll(differ, 1) | np.roll(differ, -1)  # open ends: differ is 0 there
        back = near & moved
        if not back.any():  # the rounding margin follows the coordinates' size: all back
            back = moved
        out[back] = old[back]
        moved &= ~back
        j = np.flatnonzero(back)
        j = np.unique(np.concatenate([j - 1, j, j + 1]) % n)
        s_new[j] = _signs_at(out, j, closed, noise)
    return out, s_new


def _separate(old, out, closed):
    """Put back (in place) moved points that coincide with a neighbour."""
    limit = 1e-12 * max(-float(old.min()), float(old.max()), np.finfo(float).tiny)
    while True:
        moved = np.flatnonzero((out != old).any(axis=1))
        if len(moved) == 0:
            return
        ends = np.concatenate([moved, moved - 1])  # pairs (j, j + 1) with a moved end
        ends = np.mod(ends, len(out)) if closed else ends[(ends >= 0) & (ends < len(out) - 1)]
        nxt = (ends + 1) % len(out)
        near = (np.abs(out[nxt] - out[ends]) <= limit).all(axis=1)
        if not near.any():
            return
        both = np.concatenate([ends[near], nxt[near]])
        out[both] = old[both]


def within_disc(original, new, tol):
    """``new`` with every point farther than ``tol`` from its original put back exactly."""
    d = new - original
    out = new.copy()
    far = np.hypot(d[:, 0], d[:, 1]) > tol
    out[far] = original[far]
    return out


def safe_tol(p, tol):
    """``tol`` less a margin for the rounding of coordinates of this size."""
    return tol * (1.0 - 1e-9) - 16.0 * np.finfo(float).eps * float(np.abs(p).max())
