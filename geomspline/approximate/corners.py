"""Corners of a sampled curve: turns that no G1 chain within the tolerance follows.

A point is a corner when the curve on either side of it, over an arc length of
``WINDOW * tol``, is a line or circle through the point (every sampled point within
``FIT * tol`` of it) and the two meet with a tangent jump of at least ``corner_angle``.
The arc length is read on chords about 2 tol long (noise zigzags a very dense polyline
and inflates its own length), and a side is a circle only where that explains it at
least twice as well as a line (a circle bent to fit the noise of a straight side
tilts its tangent).
A smooth turn fits one circle on both sides (no jump), and noise below the tolerance
does not tilt a fit over many points: this is a corner in the sense of the tolerance,
not a large angle between two tiny noisy edges.  Where the points are sparser than the
window (one neighbour each side) the fits are the chords and the turn must also stand
out: at least twice the turns at both neighbours (or, for two corners on one edge, each
at least twice the turn on its other side), or turn by twice the corner angle (a
polygon's vertices).  Both sides must reach half the
window (no corners from the few points at an open end).  Of several corners within one
window, the sharpest is kept.
"""

import numpy as np

__all__ = ["detect_corners", "WINDOW"]

WINDOW = 8.0  # arc length each side, in tolerances, over which the sides are fitted
FIT = 0.5  # largest distance of a side's points from its line or circle, in tolerances
_SAMPLES = 16  # points of a side used in its fit
_BLOCK = 1 << 9  # points whose sides are fitted at once (their (points, _SAMPLES) arrays stay in cache, off fresh pages)


def _row_max(x):
    """x.max(axis=1) of an (n, _SAMPLES) array, read down its transposed copy (a reduction
    along a short axis is several times slower; the largest is the same in any order)."""
    return np.ascontiguousarray(x.T).max(axis=0)


def _side_tangents(qx, qy, i, lo, hi, tol):
    """Unit tangent at q[i] (pointing into the side; q's coordinates by axis ``qx``,
    ``qy``) of the line or circle through q[i] that fits each side q[lo:hi] (the line when
    it fits), and the largest distance of the side's sampled points from it."""
    cnt = np.maximum(hi - lo, 1)
    pick = lo[:, None] + np.floor(np.linspace(0, 1, _SAMPLES)[None] * (cnt[:, None] - 1)).astype(np.intp)
    at = np.minimum(pick, len(qx) - 1)
    dx, dy = qx.take(at) - qx.take(i)[:, None], qy.take(at) - qy.take(i)[:, None]  # the offsets, by axis
    mxx, mxy, myy = ((dx ** 2).sum(1), (dx * dy).sum(1), (dy ** 2).sum(1))
    angle = 0.5 * np.arctan2(2 * mxy, mxx - myy)
    cos, sin = np.cos(angle), np.sin(angle)
    line = np.stack([cos, sin], axis=1)
    line_err = _row_max(np.abs(dx * sin[:, None] - dy * cos[:, None]))
    t, err = line, line_err
    # the circle only where the line does not fit and it turns less than a radian a side
    bent = np.flatnonzero(line_err > FIT * tol)
    if len(bent):
        # circle through q[i]: centre offset w with 2 d.w = |d|^2 in least squares
        ex, ey = dx[bent], dy[bent]
        xx, xy, yy = mxx[bent], mxy[bent], myy[bent]
        dd = ex * ex + ey * ey
        bx, by = (ex * dd).sum(1), (ey * dd).sum(1)
        det = xx * yy - xy * xy
        with np.errstate(divide="ignore", invalid="ignore"):
            w = 0.5 * np.stack([yy * bx - xy * by, xx * by - xy * bx], axis=1) / det[:, None]
            r = np.hypot(w[:, 0], w[:, 1])
            circle_err = _row_max(np.abs(np.hypot(ex - w[:, None, 0], ey - w[:, None, 1]) - r[:, None]))
            circle = np.stack([-w[:, 1], w[:, 0]], axis=1) / r[:, None]
        use = np.isfinite(circle_err) & (circle_err < 0.5 * line_err[bent]) & (r >= WINDOW * tol)
        t, err = line.copy(), line_err.copy()
        t[bent[use]], err[bent[use]] = circle[use], circle_err[use]
    mean = np.stack([dx.sum(axis=1), dy.sum(axis=1)], axis=1)
    t[(t * mean).sum(axis=1) < 0] *= -1
    return t, err


def _arc_length(q, tol):
    """Arc length along the points, read on chords about ``tol`` long where the points
    are denser than that: noise below tol zigzags a dense polyline and inflates its own
    length several times, not that of chords over many points."""
    edge = np.hypot(*np.diff(q, axis=0).T)
    stride = max(1, int(2 * tol / max(float(np.median(edge)), np.finfo(float).tiny)))
    if stride == 1:
        return np.concatenate([[0.0], np.cumsum(edge)])
    at = np.append(np.arange(0, len(q) - 1, stride), len(q) - 1)
    chord = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(q[at], axis=0).T))])
    return np.interp(np.arange(len(q)), at, chord)


def detect_corners(p, tol, closed, corner_angle):
    """Indices of the corner points of the (n, 2) points ``p``."""
    n = len(p)
    if n < 3:
        return np.zeros(0, dtype=np.intp)
    reps = 3 if closed else 1  # a closed curve is read on three laps, the middle one kept
    q = np.tile(p, (reps, 1))
    if closed:
        q = np.vstack([q, p[:1]])
    s = _arc_length(q, tol)
    w = WINDOW * tol
    idx = np.arange(len(q))
    lo = np.minimum(np.searchsorted(s, s - w, side="left"), np.maximum(idx - 1, 0))
    hi = np.maximum(np.searchsorted(s, s + w, side="right"), np.minimum(idx + 2, len(q)))
    own = np.arange(n, 2 * n) if closed else idx  # a closed curve's sides are fitted on the middle lap
    back, ahead = np.empty((len(own), 2)), np.empty((len(own), 2))
    rb, ra = np.empty(len(own)), np.empty(len(own))
    qx, qy = (np.ascontiguousarray(q[:, h]) for h in (0, 1))  # (once: a block's gathers read them)
    for b in range(0, len(own), _BLOCK):  # blocks of points: the fits' arrays stay in cache
        c, i = slice(b, b + _BLOCK), own[b:b + _BLOCK]
        back[c], rb[c] = _side_tangents(qx, qy, i, lo[i], i, tol)  # towards the points before i
        ahead[c], ra[c] = _side_tangents(qx, qy, i, i + 1, hi[i], tol)
    turn = np.abs(np.arctan2(back[:, 0] * ahead[:, 1] - back[:, 1] * ahead[:, 0],
                             -(back[:, 0] * ahead[:, 0] + back[:, 1] * ahead[:, 1])))
    fits = (rb <= FIT * tol) & (ra <= FIT * tol)
    if closed:  # and repeat on the others
        turn, fits = np.concatenate([turn] * 3 + [turn[:1]]), np.concatenate([fits] * 3 + [fits[:1]])
    ok = fits & (turn >= corner_angle)
    ok &= (s - s[lo] >= 0.5 * w) & (s[hi - 1] - s >= 0.5 * w)  # both sides seen (not at an open end)
    ok[[0, -1]] = False
    sparse = (idx - lo <= 1) & (hi - idx <= 2)
    del q, qx, qy, idx, lo, hi, back, ahead  # (not needed below: freed for the comparisons' temporaries)
    prev, nxt = np.roll(turn, 1), np.roll(turn, -1)
    # two corners on one edge (a stroke's square end): each stands out on its other side
    pair = (turn >= corner_angle) & (nxt >= corner_angle) & (turn >= 2 * prev) & (nxt >= 2 * np.roll(turn, -2))
    ok &= ~sparse | (turn >= 2 * np.maximum(prev, nxt)) | pair | np.roll(pair, 1) | (turn >= 2 * corner_angle)
    # the sharpest within a window: no stronger candidate within w before or after
    cand = np.flatnonzero(ok)
    sc = s[cand]
    first = np.searchsorted(sc, sc - w, side="left")
    last = np.searchsorted(sc, sc + w, side="right")
    keep = [i for i, a, b in zip(cand, first, last) if cand[a + int(np.argmax(turn[cand[a:b]]))] == i]
    keep = np.array(keep, dtype=np.intp)
    if closed:
        keep = keep[(keep >= n) & (keep < 2 * n)] - n
    return keep
