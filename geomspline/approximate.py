"""Fewest-arcs G1 arc spline within a tolerance of a polyline (beyond the seed).

``approximate_arcs`` joins a subset of the data points by biarcs that use the point
tangents, so the chain is G1 by construction.  The breakpoints are chosen globally:
for every start point a search finds the farthest end point whose biarc keeps (a
sample of at most 64 of) the points between within ``tol``; the fewest jumps over
those reaches is a jump game, solved exactly by the farthest-next-reach greedy for
every start of a closed curve at once.  With radius or length limits, which are not
monotone in the end point, every candidate biarc is tested against them and the path
is found by dynamic programming.  Each biarc on the path is then certified exactly; a
failure shortens that reach (galloping down on the certificate) and the path is
redone; when many fail (rough points), every reach is first re-checked on all points.

Shape: a biarc is a candidate only if its arcs' curvature signs follow the polygon's
turns on the points it spans (each arc's sign is the turn sign of one of them, in
order; lines are free), so the chain has no more curvature sign changes than the
polygon (``count_inflections``): convex data gives arcs of one sign.  When the
fewest-jump path has sign changes the polygon does not force, a dynamic programme on
(point, sign of the last arc) finds the fewest sign changes, then the fewest biarcs
(noisy convex data, whose polygon turns both ways, still gives arcs of one sign).

Tangents: the optimal ones of (6.1.4) (shape-preserving: between the chords); when lines fitted over 9 points turn them
enough to matter (noisy points), the chain on tangents of lines fitted over 33 points
is built too and the shorter one kept.

Certificate: for every biarc the two-sided (Hausdorff) distance to the polyline
between its end points is bounded from above exactly, not on samples.

* polyline -> spline: each edge is split by the normal line at the junction, each
  part is measured against one arc.  Along a line the distance to an arc is smooth
  except on the arc's medial axis, so its maximum is at the part ends, the foot of
  the perpendicular from the centre or the crossing of the end points' bisector.
* spline -> polyline: the arc lengths of the closest points of the data points split
  the biarc into pieces, one per edge; along an arc the distance to a segment is C1,
  so its maximum is at the piece ends or where the arc is parallel to the edge or
  normal to the line through an edge end.

The bound is returned as the attribute ``max_deviation`` (a float, <= tol) of the
returned ``ArcSpline``.
"""

import numpy as np

from .arcspline import ArcSpline, _arc_offsets, _perp, sign_changes
from .biarc import biarc_segments, optimal_tangents
from .inflections import turn_signs
from .validation import as_points, as_unit_vectors, positive

__all__ = ["approximate_arcs"]

_MAX_CHORD_ANGLE = 0.75 * np.pi  # biarcs with a larger tangent-chord angle are not tried
_SEARCH_POINTS = 64  # points per candidate biarc checked while searching (all are certified)
_CHUNK = 1 << 16  # candidate biarcs built at once when checking the limits
_NEAR = 24  # a failed shape-path biarc: neighbours checked with it along lines through it ...
_BLOCK = 8  # ... and in a block round it


def _dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _norm(a):
    return np.hypot(a[..., 0], a[..., 1])


def _arc_point(a, t, k, s):
    """Point at arc length ``s`` on the arc (start a, tangent t, curvature k)."""
    along, across = _arc_offsets(k, s)
    return a + t * along[..., None] + _perp(t) * across[..., None]


def _point_arc(x, a, t, k, length, b):
    """Exact distance from points x to arcs ending at b, and the closest arc length."""
    d = x - a
    u, v = _dot(d, t), _dot(d, _perp(t))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = np.where(k != 0, np.arctan2(k * u, 1 - k * v) / k, u)
        s = np.where((s < 0) & (k != 0), s + 2 * np.pi / np.abs(k), s)
    inside = (s >= 0) & (s <= length)
    g = k * (u * u + v * v) - 2 * v  # (|x - c|^2 - r^2) k, exact for lines
    radial = np.abs(g) / (np.sqrt(np.maximum(1 + k * g, 0)) + 1)
    da, db = _norm(d), _norm(x - b)
    dist = np.where(inside, radial, np.minimum(da, db))
    return dist, np.where(inside, s, np.where(da <= db, 0.0, length))


def _segment_to_arc(p, q, lo, hi, a, t, k, length, b):
    """Exact max over x in p + [lo, hi] (q - p) of the distance from x to the arc."""
    d = q - p
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        foot = (_dot(a - p, d) + _dot(_perp(t), d) / k) / _dot(d, d)
        e = b - a
        bisector = _dot(0.5 * (a + b) - p, e) / _dot(d, e)
    c = np.stack([lo, hi, foot, bisector], axis=-1)
    c = np.clip(np.where(np.isfinite(c), c, lo[..., None]), lo[..., None], hi[..., None])
    x = p[..., None, :] + c[..., None] * d[..., None, :]
    ex = lambda z: z[..., None, :]  # noqa: E731  broadcast a row over the candidates
    return _point_arc(x, ex(a), ex(t), k[..., None], length[..., None], ex(b))[0].max(axis=-1)


def _arc_to_segment(a, t, k, lo, hi, p, q):
    """Exact max over the arc lengths [lo, hi] of the arc of the distance to segment pq."""
    n = _perp(t)
    d = q - p
    nd = _perp(d)
    angles = [np.arctan2(-_dot(t, nd), _dot(n, nd))]  # arc tangent parallel to pq
    for w in (p, q):  # arc normal through an end of pq
        dw = w - a
        angles.append(np.arctan2(k * _dot(dw, t), 1 - k * _dot(dw, n)))
    phi = np.stack(angles, axis=-1)
    phi = np.concatenate([phi, phi + np.pi], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        period = 2 * np.pi / np.abs(k)
        s = np.mod(phi / k[..., None], period[..., None])
    s = np.concatenate([lo[..., None], hi[..., None], s], axis=-1)
    s = np.clip(np.where(np.isfinite(s), s, lo[..., None]), lo[..., None], hi[..., None])
    ex = lambda z: z[..., None, :]  # noqa: E731
    y = _arc_point(ex(a), ex(t), k[..., None], s)
    w = y - ex(p)
    tau = np.clip(_dot(w, ex(d)) / _dot(d, d)[..., None], 0.0, 1.0)
    return _norm(w - tau[..., None] * ex(d)).max(axis=-1)


class _Problem:
    """Points, tangents and limits; candidate biarcs between point indices i < j."""

    def __init__(self, p, t, tol, closed, min_radius, max_radius, min_length):
        self.n = len(p)
        self.closed = closed
        reps = 2 if closed else 1
        self.p = np.tile(p, (reps, 1))  # index j >= n wraps round a closed curve
        self.t = np.tile(t, (reps, 1))
        self.tol = tol
        self.kmax = np.inf if not min_radius else 1.0 / min_radius
        self.kmin = 0.0 if max_radius is None else 1.0 / max_radius
        self.min_length = min_length or 0.0
        self.tiny = 1e-12 * float(np.ptp(p, axis=0).max())
        self.edge = float(_norm(np.diff(self.p, axis=0)).max())
        # turn signs of the polygon and, per sign, the next (at or after) and previous (at
        # or before) point of that sign: a biarc's arc signs must appear in order there
        s = turn_signs(p, closed)
        self.inflections = sign_changes(s, closed)
        s = np.tile(s, reps)
        idx = np.arange(len(s))
        size = len(s)
        self.next_sign, self.prev_sign = {}, {}
        for sign in (-1, 1):
            hit = s == sign
            nxt = np.where(hit, idx, size)
            self.next_sign[sign] = np.append(np.minimum.accumulate(nxt[::-1])[::-1], size)
            self.prev_sign[sign] = np.maximum.accumulate(np.where(hit, idx, -1))

    def biarcs(self, i, j):
        """Arcs of the biarcs i -> j as (a, t, k, L, b), each with a leading (c, 2) shape,
        and a mask of the pairs whose biarc exists."""
        p, t = self.p, self.t
        chord = p[j] - p[i]
        length = _norm(chord)
        ok = length > self.tiny
        u = chord / np.where(ok, length, 1.0)[:, None]
        for a, b in ((t[i], u), (u, t[j])):
            ok &= np.abs(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], _dot(a, b))) <= _MAX_CHORD_ANGLE
        # pairs that cannot be built get a stand-in line (and stay masked)
        east = np.broadcast_to([1.0, 0.0], chord.shape)
        t0, t1 = np.where(ok[:, None], t[i], east), np.where(ok[:, None], t[j], east)
        end = np.where(ok[:, None], p[j], p[i] + east)
        a, ta, k, L = (x.reshape((len(i), 2) + x.shape[1:]) for x in biarc_segments(p[i], t0, end, t1))
        b = np.stack([a[:, 1], end], axis=1)
        return (a, ta, k, L, b), ok & np.isfinite(k).all(axis=1)

    @property
    def limited(self):
        return self.kmax < np.inf or self.kmin > 0 or self.min_length > 0

    def admissible(self, i, j, sig):
        """Pairs whose arc signs ``sig`` (c, 2) follow the polygon's turns on i..j: each
        arc's sign is the turn sign of a point in i..j, in order (lines are free).  A
        chain of such biarcs has no more curvature sign changes than the polygon."""
        first = np.where(sig[:, 0] != 0, sig[:, 0], sig[:, 1])
        last = np.where(sig[:, 1] != 0, sig[:, 1], sig[:, 0])
        ok = first == 0
        for a in (-1, 1):
            for b in (-1, 1):
                m = (first == a) & (last == b)
                if m.any():
                    ok[m] = self.next_sign[a][i[m]] <= self.prev_sign[b][j[m]]
        return ok

    def candidates(self, reach):
        """Every pair i -> j <= reach[i] (i < n): whether its biarc exists and meets the
        limits, whether it follows the polygon's turns, and its two arc signs."""
        n = self.n
        width = np.maximum(reach - np.arange(n), 0)
        offset = np.cumsum(width) - width
        i = np.repeat(np.arange(n), width)
        j = i + 1 + np.arange(len(i)) - np.repeat(offset, width)
        fits = np.empty(len(i), dtype=bool)
        sig = np.zeros((len(i), 2), dtype=np.int8)
        for c in range(0, len(i), _CHUNK):
            (_, _, k, L, _), ok = self.biarcs(i[c:c + _CHUNK], j[c:c + _CHUNK])
            if self.limited:
                ak = np.abs(k)
                ok &= ((ak <= self.kmax) & ((ak >= self.kmin) | (k == 0)) & (L >= self.min_length)).all(axis=1)
            fits[c:c + _CHUNK] = ok
            sig[c:c + _CHUNK] = np.where(ok[:, None], np.sign(k), 0)
        return _Candidates(offset, fits, self.admissible(i, j, sig), sig)

    def signs(self, i, j):
        """Arc signs (c, 2) of the biarcs i -> j."""
        (_, _, k, _, _), ok = self.biarcs(i, j)
        return np.where(ok[:, None], np.sign(k), 0).astype(np.int8)

    def points_ok(self, i, j, sample=_SEARCH_POINTS):
        """Pairs whose biarc passes within tol of the points between: of at most
        ``sample`` of them, evenly spread, if given (a search heuristic only); else of
        all of them, less the most an edge or arc can sag from its ends (h^2 k / 8)."""
        arcs, ok = self.biarcs(i, j)
        inner = np.where(ok, j - i - 1, 0)
        stride = np.maximum(1, -(-inner // sample)) if sample else np.ones_like(inner)
        cnt = -(-inner // stride)
        if cnt.sum() == 0:
            return ok
        rows = np.repeat(np.arange(len(i)), cnt)
        first = np.cumsum(cnt) - cnt
        idx = i[rows] + 1 + (np.arange(len(rows)) - first[rows]) * stride[rows]
        x = self.p[idx]
        dist = np.minimum(*(_point_arc(x, *(z[rows, h] for z in arcs))[0] for h in (0, 1)))
        worst = np.zeros(len(i))
        has = cnt > 0
        worst[has] = np.maximum.reduceat(dist, first[has])
        if not sample:
            worst += (np.minimum(arcs[3], self.edge) ** 2 * np.abs(arcs[2])).max(axis=1) / 8
        return ok & (worst <= self.tol)

    def deviation(self, i, j):
        """Certified two-sided distance between each biarc i -> j and its polyline."""
        arcs, ok = self.biarcs(i, j)
        a, ta, k, L, b = arcs
        cnt = j - i  # edges
        rows = np.repeat(np.arange(len(i)), cnt)
        first = np.cumsum(cnt) - cnt
        e = i[rows] + np.arange(len(rows)) - first[rows]
        p, q = self.p[e], self.p[e + 1]
        arc = [tuple(z[rows, h] for z in arcs) for h in (0, 1)]
        # closest arc lengths of the edge ends; the biarc ends are exact
        (d1, s1), (d2, s2) = (_point_arc(q, *arc[h]) for h in (0, 1))
        l1 = L[rows, 0]
        sq = np.where(d1 <= d2, s1, l1 + s2)
        last = first + cnt - 1
        sq[last] = (L[:, 0] + L[:, 1])
        sp = np.roll(sq, 1)
        sp[first] = 0.0
        lo, hi = np.minimum(sp, sq), np.maximum(sp, sq)
        worst = np.zeros(len(rows))
        # spline -> polyline: the piece [lo, hi] of the biarc against edge e
        for h, (s0, s1_) in enumerate(((lo, np.minimum(hi, l1)), (np.maximum(lo, l1) - l1, hi - l1))):
            use = s0 <= s1_
            if use.any():
                ah, th, kh = (z[use] for z in arc[h][:3])
                worst[use] = np.maximum(worst[use], _arc_to_segment(ah, th, kh, s0[use], s1_[use], p[use], q[use]))
        # polyline -> spline: each edge against arc 1 before the junction normal, arc 2 after
        junction, tj = a[rows, 1], ta[rows, 1]
        hp, hq = _dot(p - junction, tj), _dot(q - junction, tj)
        with np.errstate(divide="ignore", invalid="ignore"):
            cut = hp / (hp - hq)
        cut = np.clip(np.where(np.isfinite(cut), cut, 0.5), 0.0, 1.0)
        parts = (((hp <= 0) | (hq <= 0), np.where(hp <= 0, 0.0, cut), np.where(hq <= 0, 1.0, cut)),
                 ((hp >= 0) | (hq >= 0), np.where(hp >= 0, 0.0, cut), np.where(hq >= 0, 1.0, cut)))
        for h, (use, t0, t1) in enumerate(parts):
            if use.any():
                worst[use] = np.maximum(worst[use], _segment_to_arc(p[use], q[use], t0[use], t1[use],
                                                                    *(z[use] for z in arc[h])))
        dev = np.maximum.reduceat(worst, first)
        return np.where(ok, dev, np.inf)

    def exact_reach(self, i, j, check=None):
        """Largest j' < j with a certified biarc i -> j' (i when none), or one passing
        ``check``: galloping down from j (the search overshoots by little), then
        bisection."""
        check = check or (lambda i, j: self.deviation(i, j) <= self.tol)
        good, bad = i.copy(), j.copy()
        step = np.ones(len(i), dtype=int)
        down = np.ones(len(i), dtype=bool)
        while True:
            g = np.flatnonzero(bad - good > 1)
            if len(g) == 0:
                return good
            probe = np.where(down[g], np.maximum(bad[g] - step[g], good[g] + 1), (good[g] + bad[g]) // 2)
            ok = check(i[g], probe)
            good[g[ok]] = probe[ok]
            bad[g[~ok]] = probe[~ok]
            step[g] *= 2
            down[g[ok]] = False

    def reaches(self):
        """For each start i < n, the farthest j whose biarc passes the point check.

        Feasibility is close to monotone in j and the reach moves by about one point
        per start, so starts are swept in order from the previous reach (a guess, then
        galloping and bisection), in many chunks at once.
        """
        n = self.n
        top = (lambda i: i + n - 1) if self.closed else (lambda i: np.full_like(i, n - 1))
        bounds = np.linspace(0, n, max(1, n // 24) + 1).astype(int)
        i, last = bounds[:-1].copy(), bounds[1:]
        reach = np.empty(n, dtype=int)
        good, bad = i.copy(), top(i) + 1
        j = np.minimum(i + 1, bad - 1)
        mode = np.zeros(len(i), dtype=int)  # 0 galloping up, 1 galloping down, 2 bisecting
        step = np.ones(len(i), dtype=int)
        while True:
            done = np.flatnonzero((i < last) & (bad - good <= 1))
            while len(done):  # record, then move the chunk to its next start
                for r in done:
                    reach[i[r]] = good[r]
                    i[r] += 1
                    if i[r] < last[r]:
                        good[r], bad[r] = i[r], top(i[r:r + 1])[0] + 1
                        j[r] = min(max(reach[i[r] - 1], i[r] + 1), bad[r] - 1)
                        mode[r], step[r] = 3, 1
                done = np.flatnonzero((i < last) & (bad - good <= 1))
            live = np.flatnonzero((i < last) & (bad - good > 1))
            if len(live) == 0:
                return reach
            r = live
            ok = self.points_ok(i[r], j[r])
            good[r] = np.where(ok, j[r], good[r])
            bad[r] = np.where(ok, bad[r], j[r])
            m = mode[r]
            m = np.where(m == 3, np.where(ok, 0, 1), np.where((m == 0) & ~ok | (m == 1) & ok, 2, m))
            step[r] = np.where(mode[r] == 3, 1, 2 * step[r])
            mode[r] = m
            j[r] = np.where(m == 0, np.minimum(good[r] + step[r], bad[r] - 1),
                            np.where(m == 1, np.maximum(bad[r] - step[r], good[r] + 1), (good[r] + bad[r]) // 2))


def _greedy_next(reach):
    """next[b]: the point in (b, reach[b]] of farthest reach, the last of ties (the
    nearer to reach[b], which the search checked); b itself when stuck.  By a sparse
    table of range arg-maxima."""
    n = len(reach)
    table = [np.arange(n)]  # table[k][i]: arg-max of reach over [i, i + 2^k)
    while 2 ** len(table) <= n:
        prev, half = table[-1], 2 ** (len(table) - 1)
        right = prev[np.minimum(np.arange(n) + half, n - 1)]
        table.append(np.where(reach[right] >= reach[prev], right, prev))
    b = np.arange(n)
    lo, hi = np.minimum(b + 1, n - 1), np.maximum(reach, b + 1).clip(max=n - 1)
    k = np.floor(np.log2(hi - lo + 1)).astype(int)
    levels = np.stack(table)
    left, right = levels[k, lo], levels[k, hi - 2 ** k + 1]
    nxt = np.where(reach[right] >= reach[left], right, left)
    return np.where(reach > b, nxt, b)


def _jumps(reach, nxt, start, target):
    """Fewest jumps start -> target when point b may jump to any j <= reach[b]: the
    greedy on the farthest next reach (optimal for this jump game), vectorised over
    starts.  Returns the jump counts, or -1 where a start gets stuck, and the positions
    where they got stuck."""
    b = start.copy()
    count = np.zeros(len(b), dtype=int)
    live = b < target
    while live.any():
        g = np.flatnonzero(live)
        to = np.where(reach[b[g]] >= target[g], target[g], nxt[b[g]])
        stuck = to == b[g]
        count[g[stuck]] = -1
        b[g] = to
        count[g[~stuck]] += 1
        live[g] = ~stuck & (to < target[g])
    return count, b


def _best_path(reach, n, closed):
    """Fewest-jump breakpoints (absolute indices), or (None, stuck point)."""
    if closed:
        reach = np.concatenate([reach, reach + n])
        starts = np.arange(n)
    else:
        starts = np.zeros(1, dtype=int)
    nxt = _greedy_next(np.minimum(reach, len(reach) - 1))
    target = starts + (n if closed else n - 1)
    count, end = _jumps(reach, nxt, starts, target)
    if (count < 0).all():
        return None, int(end[0] % n)
    s = int(np.argmin(np.where(count < 0, n + 1, count)))
    path = [starts[s]]
    while path[-1] < target[s]:
        b = path[-1]
        path.append(target[s] if reach[b] >= target[s] else nxt[b])
    return np.array(path), None


class _Candidates:
    """Candidate biarcs i -> j (i < n, j <= the reach of i when built): row
    ``offset[i] + j - i - 1`` of ``fits`` (exists, meets the limits), ``follows``
    (arc signs follow the polygon's turns) and ``sig`` (the two arc signs)."""

    def __init__(self, offset, fits, follows, sig):
        self.offset, self.fits, self.follows, self.sig = offset, fits, follows, sig


def _dp_path(reach, cand, usable, n, closed, starts=16):
    """Fewest curvature sign changes, then fewest jumps, over chains i -> j with
    j <= reach[i] and ``usable`` candidates, by dynamic programming in index order on
    (point, sign of the last arc).  A closed curve tries up to ``starts`` start points
    spread over the longest jump (every cycle has a breakpoint there), each with both
    signs assumed for the arc before the start (the cyclic count is then exact for the
    sign the chain starts with, and too high for the other).
    Returns (path, None) or (None, the farthest point reached)."""
    size = 2 * n if closed else n
    big = np.iinfo(np.int64).max // 4
    weight = size + 1  # one sign change outweighs any number of segments
    if closed:
        width = int((reach - np.arange(n)).max())
        first = np.unique(np.linspace(0, max(width - 1, 0), min(starts, max(width, 1))).astype(int))
        sign0 = np.repeat([-1, 1], len(first))
        first = np.tile(first, 2)
    else:
        first, sign0 = np.zeros(1, dtype=int), np.zeros(1, dtype=int)
    end = first + (n if closed else n - 1)
    rows = np.arange(len(first))
    # dist[state, point, row], state = sign of the last arc + 1 (1: no arc yet)
    dist = np.full((3, size, len(first)), big, dtype=np.int64)
    dist[sign0 + 1, first, rows] = 0
    parent = np.full((3, size, len(first)), -1, dtype=np.int32)
    pstate = np.zeros((3, size, len(first)), dtype=np.int8)
    sig = cand.sig.astype(np.int64)
    fits = cand.fits & usable
    lead = np.where(sig[:, 0] != 0, sig[:, 0], sig[:, 1])
    state = np.where(sig[:, 1] != 0, sig[:, 1], sig[:, 0]) + 1  # after the biarc
    extra = 1 + (sig[:, 0] * sig[:, 1] < 0) * weight  # a jump, and an S biarc's sign change
    arc = fits & (lead != 0)
    line = fits & (lead == 0)
    # cost of a sign change from each state into an arc turning - (column 0) or + (column 1)
    change = weight * np.array([[0, 1], [0, 0], [1, 0]])[:, :, None]
    for i in range(int(first.min()), int(end.max())):
        base = i % n
        hi = min(reach[base] + i - base, size - 1)
        if hi <= i:
            continue
        d = dist[:, i]  # (3, rows)
        if d.min() >= big:
            continue
        o = cand.offset[base]
        sel = np.flatnonzero(arc[o:o + hi - i])
        if len(sel):
            cost = d[:, None, :] + change  # (3 sources, 2 leads, rows)
            src = np.argmin(cost, axis=0)  # (2, rows)
            best = np.take_along_axis(cost, src[None], axis=0)[0]
            k = (lead[o + sel] > 0).astype(np.intp)
            val = best[k] + extra[o + sel, None]
            st, cols = state[o + sel], i + 1 + sel
            seg = dist[st, cols]
            better = val < seg
            if better.any():
                dist[st, cols] = np.where(better, val, seg)
                parent[st, cols] = np.where(better, i, parent[st, cols])
                pstate[st, cols] = np.where(better, src[k], pstate[st, cols])
        sel = np.flatnonzero(line[o:o + hi - i])
        if len(sel):  # lines keep the state
            cols = i + 1 + sel
            for s in range(3):
                val = d[s][None, :] + 1
                seg = dist[s, cols]
                better = val < seg
                if better.any():
                    dist[s, cols] = np.where(better, val, seg)
                    parent[s, cols] = np.where(better, i, parent[s, cols])
                    pstate[s, cols] = np.where(better, s, pstate[s, cols])
    cost = dist[:, end, rows].T  # (rows, 3)
    if closed:  # the arc before the start is the chain's last arc
        cost = cost + weight * (np.arange(3)[None, :] - 1 != sign0[:, None])
    r, s = np.unravel_index(int(np.argmin(cost)), cost.shape)
    if cost[r, s] >= big:
        reached = np.flatnonzero((dist[:, :, r] < big).any(axis=0))
        return None, int(reached.max() % n)
    path, s = [end[r]], int(s)
    while path[-1] != first[r]:
        b = path[-1]
        path.append(int(parent[s, b, r]))
        s = int(pstate[s, b, r])
    return np.array(path[::-1]), None


def _merge(a, t, k, L, tiny):
    """Merge neighbours on the same line or circle (a move of at most ``tiny``)."""
    out = [0]
    for s in range(1, len(k)):
        r = out[-1]
        if abs(k[s] - k[r]) * (L[r] + L[s]) ** 2 <= tiny:
            L[r] += L[s]
        else:
            out.append(s)
    return a[out], t[out], k[out], L[out]


def _smoothed_tangents(p, m, closed, ends):
    """Unit tangents of local least-squares lines over 2m+1 points (the Savitzky-Golay
    derivative, sum of k (P[i+k] - P[i-k])): noise-robust.  Open curves shrink the
    window towards the ends and keep ``ends`` at the two end points."""
    n = len(p)
    i = np.arange(n)
    d = np.zeros_like(p)
    for k in range(1, m + 1):
        if closed:
            d += k * (np.roll(p, -k, axis=0) - np.roll(p, k, axis=0))
        else:
            v = (i >= k) & (i + k < n)
            d[v] += k * (p[i[v] + k] - p[i[v] - k])
    if not closed:
        d[[0, -1]] = ends[[0, -1]]
    return d / _norm(d)[:, None]


def _solve(p, t, tol, closed, limits):
    """The fewest-biarc chain on tangents t -> (ArcSpline with max_deviation)."""
    prob = _Problem(p, t, tol, closed, *limits)
    n = len(p)
    reach = prob.reaches()
    cand = prob.candidates(reach) if prob.limited else None
    strict = True  # every biarc follows the polygon's turns (else only fewest sign changes)
    every = lambda i, j: prob.points_ok(i, j, sample=None)  # noqa: E731
    while True:
        path = None
        if cand is None:  # the fewest-jump path, if it has no sign change or follows the polygon's
            path, stuck = _best_path(reach, n, closed)
            if path is not None:
                i, j = path[:-1], path[1:]
                sig = prob.signs(i, j)
                changes = sign_changes(sig.ravel(), closed)
                if not (prob.admissible(i, j, sig).all() and changes in (0, prob.inflections)):
                    path, cand = None, prob.candidates(reach)
        if cand is not None:
            path, stuck = _dp_path(reach, cand, cand.follows if strict else True, n, closed)
            if path is None and strict:
                strict = False
                path, stuck = _dp_path(reach, cand, True, n, closed)
        if path is None:
            raise ValueError(f"no G1 arc spline through the points meets tol={tol} and the limits: "
                             f"no biarc leaving point {stuck} (with the point tangents) stays within "
                             f"tol and the limits (a corner, or too few points for tol); raise tol, "
                             f"relax the limits or sample the curve more densely")
        i, j = path[:-1], path[1:]
        dev = prob.deviation(i, j)
        bad = dev > tol
        if not bad.any():
            break
        if every and bad.mean() > 0.25:  # rough points: the sampled search was too hopeful
            reach = prob.exact_reach(np.arange(n), reach + 1, every)
            every = None
            continue
        if cand is None:  # the fewest-jump path ends at reaches: shorten them
            base = i[bad] % n
            reach[base] = prob.exact_reach(i[bad], j[bad]) - (i[bad] - base)
            continue
        # the shape path may end anywhere below the reaches, where feasibility is not
        # monotone: drop the failed biarcs, and those near them (same start, same end, both
        # moved, or both near) that fail too, checked now, or the path moves by one point per round
        step = np.arange(-_NEAR, _NEAR + 1)
        fixed = np.zeros_like(step)
        bi, bj = (z.ravel() for z in np.meshgrid(np.arange(-_BLOCK, _BLOCK + 1), np.arange(-_BLOCK, _BLOCK + 1)))
        si = np.concatenate([(i[bad, None] + d).ravel() for d in (step, fixed, step, step, bi)])
        sj = np.concatenate([(j[bad, None] + d).ravel() for d in (fixed, step, step, -step, bj)])
        base = si % n
        keep = (si >= 0) & (si < sj) & (sj < len(prob.p)) & (sj - si <= reach[base] - base)
        si, sj, base = si[keep], sj[keep], base[keep]
        fail = prob.deviation(si, sj) > tol
        cand.fits[cand.offset[base[fail]] + (sj - si)[fail] - 1] = False
    arcs, _ = prob.biarcs(i, j)
    a, ta, k, L = (z.reshape((-1,) + z.shape[2:]) for z in arcs[:4])
    spline = ArcSpline(*_merge(a, ta, k, L, prob.tiny), closed=closed)
    spline.max_deviation = float(dev.max())
    return spline


def approximate_arcs(points, tol, *, closed=False, tangents=None, min_radius=None,
                     max_radius=None, min_length=None):
    """G1 chain of lines and arcs within ``tol`` of the polyline, with few segments.

    The chain joins a subset of the points by biarcs that use tangents at the points:
    ``tangents`` (n, 2) if given, else the optimal tangents of (6.1.4) or, when they
    give fewer segments (noisy points), those of local least-squares lines over 33
    points.  The two-sided (Hausdorff) distance between chain and polyline is
    bounded exactly and returned as ``spline.max_deviation`` (<= ``tol``).
    Shape-preserving: the chain has no more curvature sign changes (lines skipped,
    cyclic when closed) than the polygon has turn sign changes
    (``count_inflections(points, closed=closed)``), and of all chains found it has the
    fewest sign changes first, then the fewest segments, so convex data, noisy or not,
    gives curvatures of one sign.  (Only given ``tangents`` that admit no such chain
    drop the first guarantee, keeping the fewest sign changes.)
    ``min_radius`` / ``max_radius`` bound the radius of every arc: arcs flatter than
    ``max_radius`` are not used, while straight lines (radius inf, from collinear runs
    of points) always are.  ``min_length`` bounds every segment's length.
    ``ValueError`` on bad input, and when no biarc chain through the points meets
    ``tol`` and the limits (a sharp corner, or points too sparse for ``tol``).
    """
    p = as_points(points, closed=closed)
    tol = positive(tol, "tol")
    for name, v in (("min_radius", min_radius), ("min_length", min_length)):
        if v is not None and not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
    if max_radius is not None and not max_radius > 0:
        raise ValueError(f"max_radius must be > 0, got {max_radius!r}")
    if min_radius and max_radius is not None and min_radius > max_radius:
        raise ValueError(f"min_radius {min_radius} exceeds max_radius {max_radius}")
    limits = (min_radius, max_radius, min_length)
    if tangents is not None:
        return _solve(p, as_unit_vectors(tangents, len(p)), tol, closed, limits)
    raw = optimal_tangents(p, closed=closed)
    best, error = None, None
    try:
        best = _solve(p, raw, tol, closed, limits)
    except ValueError as exc:
        error = exc
    if len(p) < 33:
        return _or_raise(best, error)
    if best is not None:
        # smooth points: lines fitted over 9 points turn the tangents too little to matter
        t = _smoothed_tangents(p, 4, closed, raw)
        turn = np.abs(np.arcsin(np.clip(raw[:, 0] * t[:, 1] - raw[:, 1] * t[:, 0], -1, 1))).max()
        if turn * best.total_length / (len(best) / 2) < 0.1 * tol:
            return best
    try:  # noisy points: tangents of lines fitted over 33 points
        cand = _solve(p, _smoothed_tangents(p, 16, closed, raw), tol, closed, limits)
    except ValueError:
        return _or_raise(best, error)
    return cand if best is None or _rank(cand) < _rank(best) else best


def _rank(spline):
    """Fewer curvature sign changes first, then fewer segments."""
    return spline.inflections, len(spline)


def _or_raise(result, error):
    if result is None:
        raise error
    return result
