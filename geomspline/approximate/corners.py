"""Corners of a sampled curve: turns that no G1 chain within the tolerance follows.

A point is a corner when the curve on either side of it, over an arc length of
``WINDOW * tol``, is a straight line through the point (RMS distance <= tol / 2) and
the two lines meet at an angle of at least ``corner_angle``.  A smooth turn of that
angle spread over the window does not fit two lines within the tolerance, and noise
below the tolerance does not tilt lines fitted over many points: this is a corner in
the sense of the tolerance, not a large angle between two tiny noisy edges.  Where the
points are sparser than the window (one neighbour each side) the lines are the chords
and the turn must also stand out: at least twice the turns at both neighbours.
Of several corners within one window, the sharpest is kept.
"""

import numpy as np

__all__ = ["detect_corners", "WINDOW"]

WINDOW = 8.0  # arc length each side, in tolerances, over which the two lines are fitted


def _range_sums(c, lo, hi):
    """Sums of rows lo..hi-1 from cumulative sums ``c`` (with a leading zero row)."""
    return c[hi] - c[lo]


def _side_lines(p, s, lo, hi):
    """Unit direction and RMS residual of lines through each point i fitted to the points
    lo[i]..hi[i]-1 (moment sums: O(n) for all windows)."""
    n = len(p)
    x, y = p[:, 0], p[:, 1]
    cols = np.stack([np.ones(n), x, y, x * x, x * y, y * y], axis=1)
    c = np.vstack([np.zeros(6), np.cumsum(cols, axis=0)])
    m = _range_sums(c, lo, hi)
    cnt, sx, sy, sxx, sxy, syy = m.T
    px, py = p[:, 0], p[:, 1]  # second moments about the point itself
    mxx = sxx - 2 * px * sx + cnt * px * px
    mxy = sxy - px * sy - py * sx + cnt * px * py
    myy = syy - 2 * py * sy + cnt * py * py
    half = 0.5 * (mxx + myy)
    root = np.hypot(0.5 * (mxx - myy), mxy)
    angle = 0.5 * np.arctan2(2 * mxy, mxx - myy)
    d = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    rms = np.sqrt(np.maximum(half - root, 0) / np.maximum(cnt, 1))
    # orient from the mean offset (towards the window)
    ox, oy = sx - cnt * px, sy - cnt * py
    flip = d[:, 0] * ox + d[:, 1] * oy < 0
    d[flip] *= -1
    return d, rms


def detect_corners(p, tol, closed, corner_angle):
    """Indices of the corner points of the (n, 2) points ``p``."""
    n = len(p)
    if n < 3:
        return np.zeros(0, dtype=np.intp)
    reps = 3 if closed else 1  # a closed curve is read on three laps, the middle one kept
    q = np.tile(p, (reps, 1))
    if closed:
        q = np.vstack([q, p[:1]])
    edge = np.hypot(*np.diff(q, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(edge)])
    w = WINDOW * tol
    idx = np.arange(len(q))
    lo = np.minimum(np.searchsorted(s, s - w, side="left"), np.maximum(idx - 1, 0))
    hi = np.maximum(np.searchsorted(s, s + w, side="right"), np.minimum(idx + 2, len(q)))
    back, rb = _side_lines(q, s, lo, idx)  # points before i (direction towards them)
    ahead, ra = _side_lines(q, s, idx + 1, hi)
    turn = np.abs(np.arctan2(back[:, 0] * ahead[:, 1] - back[:, 1] * ahead[:, 0],
                             -(back[:, 0] * ahead[:, 0] + back[:, 1] * ahead[:, 1])))
    ok = (rb <= 0.25 * tol) & (ra <= 0.25 * tol) & (turn >= corner_angle)
    ok[[0, -1]] = False
    sparse = (idx - lo <= 1) & (hi - idx <= 2)
    prev, nxt = np.roll(turn, 1), np.roll(turn, -1)
    ok &= ~sparse | (turn >= 2 * np.maximum(prev, nxt))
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
