"""Turn signs of planar polylines, their inflection count, and the guard that keeps
moved points from gaining inflections (Wang & Wang, Computational Geometry, §6.2.1).

Fairing (§6.2) and inflection removal move points within a tolerance disc; these
functions check the promises they make: no point leaves its disc (:func:`within_disc`),
the number of inflections never rises (:func:`guard`) and a polygon that does not cross
itself is not made to (:func:`crossing_chords`, :func:`uncross`).

Examples
--------
>>> import numpy as np
>>> s = np.linspace(0, 2 * np.pi, 40)
>>> count_inflections(np.c_[s, np.sin(s)])
1
"""

import numpy as np
from scipy.spatial import cKDTree

from .planar import cross, dot
from .validation import as_points

__all__ = ["sign_changes", "turn_signs", "count_inflections", "guard", "within_disc", "safe_tol", "crossing_chords",
           "uncross"]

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
    return _signs_at(p, None, closed, _noise_scale(p))


def _noise_scale(p):
    return _ROUNDING * max(-float(p.min()), float(p.max()))


def _signs_at(p, idx, closed, noise):
    """``turn_signs(p, closed)[idx]`` (``idx`` None: every point; ``noise``:
    ``_noise_scale`` of the coordinates)."""
    if idx is None:
        return _all_signs(p, closed, noise)
    n = len(p)
    s = np.zeros(len(idx), dtype=np.int8)
    inner = np.ones(len(idx), dtype=bool) if closed else (idx > 0) & (idx < n - 1)
    j = idx[inner]
    c = p[j]
    a, b = c - p[(j - 1) % n], p[(j + 1) % n] - c
    s[inner] = _sign_of_turn(cross(a, b), np.sqrt(dot(a, a)), np.sqrt(dot(b, b)), noise)
    return s


def _all_signs(p, closed, noise):
    """``_signs_at`` of every point, from the chords computed once (the same arithmetic)."""
    n = len(p)
    s = np.zeros(n, dtype=np.int8)
    if n < 3 and not closed:
        return s
    e = np.diff(np.vstack([p, p[:1]]) if closed else p, axis=0)  # e[i] = p[i + 1] - p[i]
    length = np.sqrt(dot(e, e))
    inner = _sign_of_turn(cross(e[:-1], e[1:]), length[:-1], length[1:], noise)  # points 1 .. len(e) - 1
    if closed:
        s[0] = _sign_of_turn(cross(e[-1:], e[:1]), length[-1:], length[:1], noise)[0]
        s[1:] = inner
    else:
        s[1:-1] = inner
    return s


def _sign_of_turn(cr, la, lb, noise):
    """Turn signs from the cross product and the lengths of the chords in and out."""
    out = np.sign(cr).astype(np.int8)
    out[np.abs(cr) <= la * (ZERO_TURN * lb + noise) + noise * lb] = 0
    return out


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
    from ``old``; with none moved, the count is that of ``old``, so the loop ends (with
    ``limit`` below ``old``'s count: all points back).  Returns the points and their turn signs.
    """
    out = new.copy()
    if keep is not None:
        out[keep] = old[keep]
    _separate(old, out, closed)
    s_old = turn_signs(old, closed) if old_signs is None else old_signs
    while True:  # rounds update the signs near restored points; a full recount ends them
        noise = _noise_scale(out)
        s_new = _signs_at(out, None, closed, noise)
        if sign_changes(s_new, closed) <= limit or np.array_equal(out, old):
            return out, s_new
        out, s_new = _restore(old, out, closed, limit, s_old, s_new, noise)


def _restore(old, out, closed, limit, s_old, s_new, noise):
    """The rounds of ``guard``: put back moved points next to changed turn signs.

    A round restores every moved neighbour of every changed sign, so afterwards only the
    signs it recomputed can have moved neighbours: each round works on those alone, and
    the count is updated from them (:func:`_recount`)."""
    n = len(out)
    moved = _moved_rows(out, old)
    count = sign_changes(s_new, closed)
    differ = np.flatnonzero(s_new != s_old)
    while count > limit:
        near = _neighbours(differ, n)  # open ends never differ: their wrap is harmless
        back = near[moved[near]]
        if len(back) == 0:  # the rounding margin follows the coordinates' size: all back
            back = np.flatnonzero(moved)
            if len(back) == 0:  # all back already: the caller recounts with their margin
                break
        out[back] = old[back]
        moved[back] = False
        j = _neighbours(back, n)
        before = s_new[j]
        s_new[j] = _signs_at(out, j, closed, noise)
        count = _recount(count, s_new, j, before, closed)
        differ = j[s_new[j] != s_old[j]]
    return out, s_new


def _neighbours(idx, n):
    """Sorted distinct ``idx - 1, idx, idx + 1`` (mod ``n``) of sorted distinct ``idx``."""
    if 3 * len(idx) > n // 16:  # many: through a mask
        mask = np.zeros(n, dtype=bool)
        for shift in (-1, 0, 1):
            mask[(idx + shift) % n] = True
        return np.flatnonzero(mask)
    c = np.sort(np.concatenate([idx - 1, idx, idx + 1]) % n)
    return c[np.r_[True, c[1:] != c[:-1]]] if len(c) else c


def _recount(count, s, j, before, closed):
    """``sign_changes(s, closed)`` after ``s[j]`` (sorted, distinct) changed from
    ``before``, given the count before: recounted over windows around ``j`` that end on
    unchanged nonzero signs (or the open ends), else over all of ``s``."""
    n = len(s)
    if len(j) == 0:
        return count
    brk = np.flatnonzero(j[1:] - j[:-1] > 5) + 1  # windows j - 2 .. j + 2, merged
    lo = j[np.r_[0, brk]] - 2
    hi = j[np.r_[brk - 1, len(j) - 1]] + 2
    if closed:
        if lo[0] < 0 or hi[-1] > n - 1:  # a window across the seam
            return sign_changes(s, closed)
        edge_ok = (s[lo] != 0) & (s[hi] != 0)
    else:
        lo, hi = np.maximum(lo, 0), np.minimum(hi, n - 1)
        edge_ok = ((lo == 0) | (s[lo] != 0)) & ((hi == n - 1) | (s[hi] != 0))
    size = hi - lo + 1
    if not edge_ok.all() or size.sum() > n // 4:
        return sign_changes(s, closed)
    grp = np.repeat(np.arange(len(lo)), size)
    idx = np.arange(int(size.sum())) + np.repeat(lo - (np.cumsum(size) - size), size)
    now = s[idx]
    was = now.copy()
    was[np.searchsorted(idx, j)] = before
    return count + _grouped_changes(now, grp) - _grouped_changes(was, grp)


def _grouped_changes(signs, grp):
    """Sign changes (zeros skipped) within each group of consecutive entries, summed."""
    nz = signs != 0
    v, g = signs[nz], grp[nz]
    return int(np.count_nonzero((v[1:] != v[:-1]) & (g[1:] == g[:-1])))


def _moved_rows(out, old):
    """The rows (points) of ``out`` that differ from ``old``'s (column by column: numpy's
    ``any`` over rows of two is slow)."""
    return (out[:, 0] != old[:, 0]) | (out[:, 1] != old[:, 1])


def _separate(old, out, closed):
    """Put back (in place) moved points that coincide with a neighbour."""
    limit = 1e-12 * max(-float(old.min()), float(old.max()), np.finfo(float).tiny)
    n = len(out)
    while True:
        moved = _moved_rows(out, old)
        step = np.abs(out[1:] - out[:-1])
        near = (step[:, 0] <= limit) & (step[:, 1] <= limit) & (moved[1:] | moved[:-1])  # pairs (j, j + 1)
        j = np.flatnonzero(near)
        if closed and n and (np.abs(out[0] - out[-1]) <= limit).all() and (moved[0] or moved[-1]):
            j = np.r_[j, n - 1]
        if len(j) == 0:
            return
        both = np.concatenate([j, (j + 1) % n])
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


def crossing_chords(p, closed):
    """Sorted indices j of the chords (P_j, P_j+1) that cross or touch a non-adjacent chord
    (a vertex on another chord, collinear chords that overlap: the polygon is not simple).

    Candidate pairs come from a k-d tree over the midpoints of pieces at most L long that
    cut every chord (L: the larger of the median chord and the length over 3 n, so at most
    ~4 n pieces): a point where two chords cross lies within L / 2 of a midpoint of each.
    Each pair is then decided exactly by the signs of four cross products.
    """
    a = p
    b = np.roll(p, -1, axis=0) if closed else p[1:]
    a = a[:len(b)]
    m = len(a)
    if m < 3:
        return np.zeros(0, dtype=int)
    e = b - a
    length = np.hypot(e[:, 0], e[:, 1])
    step = max(float(np.median(length)), float(length.sum()) / (3 * m), np.finfo(float).tiny)
    count = np.maximum(np.ceil(length / step).astype(int), 1)
    chord = np.repeat(np.arange(m), count)
    frac = (np.arange(len(chord)) - np.repeat(np.cumsum(count) - count, count) + 0.5) / count[chord]
    pairs = cKDTree(a[chord] + frac[:, None] * e[chord]).query_pairs(step, output_type="ndarray")
    i, j = chord[pairs[:, 0]], chord[pairs[:, 1]]
    i, j = np.minimum(i, j), np.maximum(i, j)
    far = (j - i > 1) & ~(closed & (i == 0) & (j == m - 1))
    i, j = i[far], j[far]

    def side(o, d, q):  # sign of the turn from chord o + t d to the point q
        return np.sign(cross(d, q - o))

    s1, s2 = side(a[i], e[i], a[j]), side(a[i], e[i], b[j])
    hit = (s1 * s2 <= 0) & (side(a[j], e[j], a[i]) * side(a[j], e[j], b[i]) <= 0)
    on_line = (s1 == 0) & (s2 == 0)  # collinear: they meet only where their extents overlap (dot products
    # throughout, not length ** 2: an end shared exactly compares equal)
    u0, u1 = np.einsum("ij,ij->i", a[j] - a[i], e[i]), np.einsum("ij,ij->i", b[j] - a[i], e[i])
    hit &= ~on_line | ((np.maximum(u0, u1) >= 0) & (np.minimum(u0, u1) <= np.einsum("ij,ij->i", e[i], e[i])))
    return np.unique(np.r_[i[hit], j[hit]])


def uncross(original, new, closed, limit):
    """``new`` with moved points put back to ``original`` until the polygon does not cross
    itself (the ends of crossing chords, round by round), each round followed by ``guard``
    (at most ``limit`` inflections); ``new`` as it is when ``original`` crosses itself."""
    out = new
    bad = crossing_chords(out, closed)
    if len(bad) and len(crossing_chords(original, closed)):
        return out
    while len(bad):
        ends = np.unique(np.r_[bad, (bad + 1) % len(out)])
        back = ends[(out[ends] != original[ends]).any(axis=1)]
        if len(back) == 0:
            break
        out = out.copy()
        out[back] = original[back]
        out, _ = guard(original, out, closed, limit)
        bad = crossing_chords(out, closed)
    return out
