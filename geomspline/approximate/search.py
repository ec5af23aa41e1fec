"""Few-segment G1 chains of lines and arcs along a polyline: greedy steps with one step
of look-ahead, each segment certified exactly.

From a junction J with unit tangent T the segments leaving J tangent to T are the
circles (and the line, k = 0) of curvature k through J.  One passes within ``tol`` of a
point x exactly when ``|(rho^2 - tol^2) k - 2 v| <= 2 tol`` ((u, v): x in the frame
T, N at J; rho^2 = u^2 + v^2): an interval of k per point, so the vertices a segment
can follow are a prefix whose intervals still meet (with the radius limits) - the
reach of J, found in O(reach).  A step chooses where the segment ends (a vertex up to
the reach; the junction is the arc's closest point to it) and its curvature (a line
whenever the interval holds 0) so that the next segment reaches farthest, then
certifies the segment (``certificate.deviation``).  Junctions thus fall anywhere along
the polyline (between data points after ``refine``), and a segment ends where the next
primitive of a drawing begins.

A closed curve starts at the first junction of a trial chain (a primitive boundary) and
is closed by a G1 Hermite pair (two segments, one of them a line where that fits) from
one of the last two junctions back to the start.
"""

import functools

import numpy as np

from ..core.planar import (arc_point, circle_arc_length, dot, norm, perp, rotate, sinc, tangent_circle_curvature,
                           vertex_arc_lengths)
from ..core.turns import turn_signs
from .certificate import deviation, deviation_floor

__all__ = ["Limits", "NoChain", "chain", "data_polyline", "hermite_pairs", "refine", "trial_junction"]

SEARCH_SHARE = 0.9  # share of the tolerance used by the interval search (the rest: sag between vertices)
_ENDS = 4  # end vertices near the reach whose curvature intervals are tried
_JUNCTIONS = 16  # junction positions tried per curvature
_ZOOM = 2  # refinements of the junction grid round the best (at most: none after one that reaches no farther)
_RANK_SAMPLES = 256  # vertices per segment length read when ranking junctions
_TIE = 0.1  # next reaches this share shorter than the best count as equally good
_CURVES = 3  # curvatures tried per end vertex when no line fits
_PAIRS = np.concatenate([[0.0, 1.0], np.linspace(-0.5, 1.5, 41)])  # Hermite pair family: junction turn share
_SPREAD = np.linspace(0.1, 0.9, _CURVES)  # their places in the allowed interval
_GRID = np.linspace(0.0, 1.0, _JUNCTIONS)  # the first junction grid, over the arc lengths searched
_ZOOM_GRID = np.linspace(-1.0, 1.0, _JUNCTIONS)  # a refined grid, in steps of the coarser one round its best
_FIRST_WINDOW = 32  # first columns of a reach read at once
_REACH_CELLS = 8192  # (state, column) cells of a block of a reach read at once past the first window (the window
# doubles while its blocks stay within this)
_ROBUST_WINDOW = 16  # the same for reaches at half the tolerance (mostly a few vertices; a wide first block is
# cheap with its running bounds by shifted passes)
_OWN_WINDOW = 128  # the same for the chain's own reach (one state: columns are cheap, blocks are not)
_SCAN_COLUMNS = 64  # states from which a block's running bounds are taken by shifted passes
_FLOOR_EDGES = 8  # edge starts per candidate read by its certificate's floor (a bound: any number gives the same step)
_MEASURED = 512  # vertices covered by the candidates of a step certified at once, before any floor (a certificate
# call costs about 220 us and 0.1 us a vertex, a floor about half a call; the step is the first that certifies, however
# they are batched)


class NoChain(ValueError):
    """No segment leaves the chain near ``point`` (data index ``index`` or None) within
    tol and the limits; the driver words it in the user's units.  ``greedy``: raised by a
    strict greedy chain after the fits (asking again more patiently repeats both)."""

    greedy = False

    def __init__(self, point, index):
        super().__init__("no G1 arc spline within tol and the limits")
        self.point, self.index = point, index


class Limits:
    """Curvature and length limits of every segment; ``flat``: smallest |k| of an arc
    unless the data demand less (no absurd radii)."""

    def __init__(self, min_radius, max_radius, min_length, flat):
        self.kmax = np.inf if not min_radius else 1.0 / min_radius
        self.kmin = 0.0 if max_radius is None else 1.0 / max_radius
        self.min_length = min_length or 0.0
        self.flat = flat

    @property
    def simple(self):
        """Every curvature allowed (``admissible`` is lo <= hi)."""
        return self.kmin == 0 and self.kmax == np.inf

    @property
    def active(self):
        return self.kmax < np.inf or self.kmin > 0 or self.min_length > 0

    def admissible(self, lo, hi):
        """Whether [lo, hi] holds 0 or an allowed curvature."""
        if self.simple:  # every curvature allowed: any non-empty interval
            return lo <= hi
        ok = (lo <= 0) & (hi >= 0)
        for a, b in ((self.kmin, self.kmax), (-self.kmax, -self.kmin)):
            ok |= np.maximum(lo, a) <= np.minimum(hi, b)
        return ok & (lo <= hi)

    def curvatures(self, lo, hi):
        """Curvatures to try in [lo, hi]: 0 when it fits, else a spread inside the allowed part."""
        if lo <= 0 <= hi:
            return np.zeros(1)
        if hi < 0:
            return -self.curvatures(-hi, -lo)
        a, b = max(lo, self.kmin), min(hi, self.kmax)
        if b > self.flat:
            a = max(a, self.flat)
        return a + (b - a) * _SPREAD if b > a else np.array([a])

    def segment_ok(self, k, length):
        ak = np.abs(k)
        return (ak <= self.kmax) & ((ak >= self.kmin) | (k == 0)) & (length >= self.min_length)


def refine(p, tol, pieces_max=16):
    """Polyline ``p`` with every edge longer than 4 tol cut into equal pieces (at most
    ``pieces_max``): the same curve, with room for junctions between data points.
    Returns the points, the data index each comes from and a mask of the data points."""
    h = norm(np.diff(p, axis=0))
    pieces = np.clip(np.ceil(h / (4 * tol)), 1, pieces_max).astype(int)
    seg = np.repeat(np.arange(len(h)), pieces)
    f = (np.arange(len(seg)) - np.repeat(np.cumsum(pieces) - pieces, pieces)) / pieces[seg]
    q = np.vstack([p[seg] + f[:, None] * (p[seg + 1] - p[seg]), p[-1:]])
    return q, np.append(seg, len(p) - 1), np.append(f == 0, True)


def _frame(J, T, x):
    return _frame_xy(J, T, x[..., 0], x[..., 1])


def _frame_xy(J, T, px, py, across=False):
    """Coordinates (u, v) of the points (px, py) in the frames (T, N) at J: a frame per
    row of px (``across``: per column)."""
    at = lambda x: np.ascontiguousarray(x)[None] if across else np.ascontiguousarray(x)[:, None]  # noqa: E731
    dx, dy = px - at(J[:, 0]), py - at(J[:, 1])  # (the arithmetic of dot(x - J, T), by axis)
    tx, ty = at(T[:, 0]), at(T[:, 1])
    u = dx * tx
    u += dy * ty
    dx *= -ty
    dy *= tx
    dx += dy  # dx (-ty) + dy tx, in place (fewer large temporaries)
    return u, dx


def _intervals(J, T, px, py, tol):
    """Curvatures of the circles tangent to T at J (c,) within tol of the points (px, py)
    (w, c), a column per state: (lo, hi), (w, c)."""
    u, v = _frame_xy(J, T, px, py, across=True)
    c = u * u
    c += v * v
    c -= tol * tol
    free = c <= 0  # within tol of J: every circle through J is near enough
    some = free.any()
    if some:
        c[free] = 1.0
    v *= 2
    lo, hi = v - 2 * tol, v + 2 * tol
    lo /= c
    hi /= c
    if some:
        lo[free], hi[free] = -np.inf, np.inf
    return lo, hi


def _running(lo, hi):
    """The running max of lo and min of hi down the rows (w, c): numpy's accumulate, or
    for many columns log2(w) shifted passes (accumulate reads one element at a time)."""
    if lo.shape[1] < _SCAN_COLUMNS:
        return np.maximum.accumulate(lo, axis=0, out=lo), np.minimum.accumulate(hi, axis=0, out=hi)
    a, b = np.empty_like(lo), np.empty_like(hi)
    s = 1
    while s < len(lo):
        a[:s], b[:s] = lo[:s], hi[:s]
        np.maximum(lo[s:], lo[:-s], out=a[s:])
        np.minimum(hi[s:], hi[:-s], out=b[s:])
        lo, hi, a, b = a, b, lo, hi
        s *= 2
    return lo, hi


def _reach(q, J, T, j, last, tol, limits, pinned, stride=1, window=_FIRST_WINDOW, keep="intervals"):
    """For each state (J, T) at vertex j (c,): the farthest vertex r <= last the segment
    can follow, and (``keep`` "intervals") the prefix intervals (lo, hi) (c, w) of
    vertices j+1 ... (column r - j - 1 is the reach's; past it, empty), or ("line") the
    farthest vertex a line (k = 0) follows, or (None) nothing more.  ``pinned``: the
    vertex ``last`` must be passed through.  ``stride`` > 1 reads every stride-th vertex
    only (a ranking estimate).  The window (first ``window`` columns) doubles until every
    reach is found (little is computed past it), each new block of columns computed only
    for the states still going.  (Worked with a column per state: the prefix intervals
    only shrink, so a prefix's length is the count of its admissible rows.)"""
    c = len(j)
    kb = None  # (pinned: the curvatures through q[last], once a block gets there)
    line = None
    going = None  # (the first block: every state)
    blocks_lo, blocks_hi = [], []
    start, w = 0, window
    while True:
        first = going is None
        jg = j if first else j[going]
        raw = _offsets(start, w, stride)[:, None] + jg[None]
        top = int(jg.max()) + 1 + stride * (w - 1)  # the largest raw row
        cols = np.minimum(raw, last) if top > last else raw
        lo, hi = _intervals(J if first else J[going], T if first else T[going], np.take(q[:, 0], cols),
                            np.take(q[:, 1], cols), tol)
        if pinned and top >= last:
            if kb is None:
                kb = tangent_circle_curvature(J, T, np.broadcast_to(q[last], J.shape))
            at_end, kg = cols == last, (kb if first else kb[going])[None]
            lo = np.where(at_end, np.maximum(lo, kg), lo)
            hi = np.where(at_end, np.minimum(hi, kg), hi)
        if top - stride >= last:
            valid = raw - stride < last
            lo[~valid], hi[~valid] = np.inf, -np.inf
        if not first:  # (the intervals so far)
            lo[0], hi[0] = np.maximum(lo[0], run_lo[going]), np.minimum(hi[0], run_hi[going])
        lo, hi = _running(lo, hi)
        if keep == "line":  # (both prefixes at once)
            ok = np.empty((2,) + lo.shape, dtype=bool)
            if limits.simple:
                np.less_equal(lo, hi, out=ok[0])
            else:
                ok[0] = limits.admissible(lo, hi)
            np.less_equal(lo, 0, out=ok[1])
            ok[1] &= hi >= 0
            n, nl = ok.sum(axis=1)
        else:
            n = limits.admissible(lo, hi).sum(axis=0)
        if first:
            count = n
            if keep == "line":
                line = nl
        else:
            count[going] += n
            if line is not None:
                line[going] += nl
        if keep == "intervals":
            if first:  # (every state still going)
                block_lo, block_hi = lo, hi
            else:
                block_lo, block_hi = np.full((w - start, c), np.inf), np.full((w - start, c), -np.inf)
                block_lo[:, going], block_hi[:, going] = lo, hi
            blocks_lo.append(block_lo)
            blocks_hi.append(block_hi)
        more = (n == w - start) & (jg + stride * w < last)
        if first:
            going = np.flatnonzero(more)
            if len(going):
                run_lo, run_hi = lo[-1].copy(), hi[-1].copy()
        else:
            run_lo[going], run_hi[going] = lo[-1], hi[-1]
            going = going[more]
        if len(going) == 0:
            if keep == "line":  # (both columns at once)
                both = _column(j, np.stack([count, line]), stride, last)
                return both[0], both[1]
            r = _column(j, count, stride, last)
            if keep is None:
                return r
            lo, hi = (np.vstack(b).T if len(b) > 1 else b[0].T for b in (blocks_lo, blocks_hi))
            return r, lo, hi
        start, w = w, w + min(w, max(_FIRST_WINDOW, _REACH_CELLS // len(going)))  # (blocks of at most
        # _REACH_CELLS cells past the first window: their temporaries stay in cache, off fresh pages)


@functools.lru_cache(maxsize=256)
def _offsets(start, w, stride):
    """Offsets from a state's vertex of the columns start ... w - 1 read (read-only)."""
    offsets = 1 + stride * np.arange(start, w)
    offsets.flags.writeable = False
    return offsets


def _column(j, count, stride, last):
    """The vertex of the last of ``count`` columns read from each vertex j (j: none)."""
    return np.where(count > 0, np.minimum(j + 1 + stride * np.maximum(count - 1, 0), last), j)


def _prefix(q, J, T, j, r, last, tol, limits, pinned):
    """``_reach``'s prefix intervals (1, r - j) of the one state (J, T) at vertex j whose
    reach r is known (read with stride 1): the same values, computed for those columns
    only."""
    x = q[j + 1:r + 1]
    lo, hi = _intervals(J[None], T[None], x[:, :1], x[:, 1:], tol)
    if pinned and r == last:
        kb = tangent_circle_curvature(J[None], T[None], q[last][None])
        lo[-1], hi[-1] = np.maximum(lo[-1], kb), np.minimum(hi[-1], kb)
    lo, hi = _running(lo, hi)
    return lo.T, hi.T


def _advance(J, T, k, x):
    """Junction on the arc (J, T, k) closest to x (c, 2): (point, tangent, arc length)."""
    u, v = _frame(J, T, x[:, None])
    s = circle_arc_length(u[:, 0], v[:, 0], k)
    return arc_point(J, T, k, s), rotate(T, k * s), s


class _Track:
    """Per vertex of q: cumulative length, and counts of vertices so far where an arc may
    turn left / right: where the polyline turns that way and, along a straight stretch,
    the ways of the turns at its two ends (no added inflections).  ``strict=False``:
    any way along a straight stretch (the fallback where no chain keeps the
    inflections).  ``data``: mask of q's data points (the others on chords between
    them): segments are certified against their polyline (``poly``, ``param``: each
    vertex's parameter on it), the same curve with fewer edges."""

    def __init__(self, q, strict=True, data=None):
        self.cum = vertex_arc_lengths(q)
        self.poly, self.param = data_polyline(q, data)
        s = np.zeros(len(q), dtype=np.int8)
        s[1:-1] = turn_signs(q, False)[1:-1]
        turns = np.flatnonzero(s)
        straight = s == 0
        if not strict or len(turns) == 0:
            left, right = s >= 0, s <= 0
        else:
            at = np.arange(len(q))
            before = s[turns[np.clip(np.searchsorted(turns, at, side="right") - 1, 0, None)]]
            after = s[turns[np.minimum(np.searchsorted(turns, at, side="left"), len(turns) - 1)]]
            left = (s > 0) | (straight & ((before > 0) | (after > 0)))
            right = (s < 0) | (straight & ((before < 0) | (after < 0)))
        self.left, self.right = np.cumsum(left), np.cumsum(right)

    def sign_ok(self, k, j, j1):
        """Arcs of curvature k covering vertices j ... j1 turn as one of them may."""
        b = np.maximum(j - 1, 0)
        left, right = self.left[j1] - self.left[b], self.right[j1] - self.right[b]
        return (k == 0) | ((k > 0) & (left > 0)) | ((k < 0) & (right > 0))


def data_polyline(q, data):
    """The polyline of q's data points and its ends, and the parameter on it (vertex index
    plus fraction) of every vertex of q."""
    if data is None or data.all():
        return q, np.arange(len(q), dtype=float)
    keep = data.copy()
    keep[[0, -1]] = True
    poly = q[keep]
    at = np.cumsum(keep) - 1  # the kept vertex at or before each vertex
    at = np.minimum(at, len(poly) - 2)
    span = norm(poly[at + 1] - poly[at])
    frac = np.where(keep, 0.0, norm(q - poly[at]) / np.where(span > 0, span, 1.0))
    frac[-1] = 1.0  # (the last vertex: the end of the last edge)
    return poly, at + np.minimum(frac, 1.0)


def hermite_pairs(J, T, E, TE, share=_PAIRS, near=0.0):
    """G1 Hermite pairs (J, T) -> (E, TE): arc turning ``share`` of the total turn, then
    the rest; share 0 / 1 gives a line first / last.  The total turn is the angle from T
    to TE nearest to ``near``.  Returns per member the two arcs (a, t, k, L) stacked
    (c, 2, ...) and a mask of members that exist."""
    delta = np.arctan2(T[0] * TE[1] - T[1] * TE[0], dot(T, TE))
    delta += 2 * np.pi * np.rint((near - delta) / (2 * np.pi))  # (np.round's, as the ufunc)
    phi1 = share * delta
    phi2 = delta - phi1
    e1, e2 = rotate(T, 0.5 * phi1), rotate(TE, -0.5 * phi2)  # (rotate broadcasts the tangent over the members)
    d = E - J
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        c1 = (d[0] * e2[:, 1] - d[1] * e2[:, 0]) / det
        c2 = (e1[:, 0] * d[1] - e1[:, 1] * d[0]) / det
    ok = np.isfinite(c1) & np.isfinite(c2) & (c1 > 0) & (c2 > 0)
    c1, c2 = np.where(ok, c1, 1.0), np.where(ok, c2, 1.0)
    k1, k2 = 2 * np.sin(0.5 * phi1) / c1, 2 * np.sin(0.5 * phi2) / c2
    l1, l2 = c1 / sinc(phi1 / (2 * np.pi)), c2 / sinc(phi2 / (2 * np.pi))
    mid = J + c1[:, None] * e1
    a, t = np.empty((len(share), 2, 2)), np.empty((len(share), 2, 2))
    a[:, 0], a[:, 1], t[:, 0], t[:, 1] = J, mid, T, rotate(T, phi1)
    # nearly parallel chords (det ~ 0) solve inexactly: only pairs that end on E
    ok &= norm(arc_point(mid, t[:, 1], k2, l2) - E) <= 1e-12 * (1 + norm(d))
    k, L = np.empty((len(share), 2)), np.empty((len(share), 2))
    k[:, 0], k[:, 1], L[:, 0], L[:, 1] = k1, k2, l1, l2
    return a, t, k, L, ok


def _pair(q, state, end_state, tol, limits, track, keep):
    """Best certified Hermite pair from ``state`` to ``end_state`` over the vertices
    between: two rows (a, t, k, L, j0, j1, dev) or None.  ``keep``: only pairs whose
    arcs turn as the vertices they cover may (no added inflections); then those with
    a line first, then the closest."""
    (J, T, j), (E, TE, e) = state, end_state
    if e - j < 2:
        return None
    a, t, k, L, ok = hermite_pairs(J, T, E, TE)
    ok &= limits.segment_ok(k, L).all(axis=1)
    if not ok.any():
        return None
    a, t, k, L = a[ok], t[ok], k[ok], L[ok]
    inner = q[j + 1:e]
    jm = j + 1 + np.argmin(norm(inner[None] - a[:, 1][:, None]), axis=1)
    jm = np.clip(jm, j + 1, e - 1)
    c = len(k)
    dev = deviation(q, a.reshape(-1, 2), t.reshape(-1, 2), k.ravel(), L.ravel(),
                    np.stack([np.full(c, j), jm], axis=1).ravel(),
                    np.stack([jm, np.full(c, e)], axis=1).ravel()).reshape(c, 2)
    worst = dev.max(axis=1)
    good = worst <= tol
    if keep:
        good &= track.sign_ok(k[:, 0], np.full(c, j), jm) & track.sign_ok(k[:, 1], jm, np.full(c, e))
    if not good.any():
        return None
    lines = (k == 0).any(axis=1)
    best = int(np.flatnonzero(good)[np.lexsort((worst[good], ~lines[good]))[0]])
    return [(a[best, h], t[best, h], k[best, h], L[best, h], (j, jm[best])[h], (jm[best], e)[h], dev[best, h])
            for h in (0, 1)]


def _start_tangent(q, j, last, tol):
    """Heading at a free start: the tangent at q[j] of the circle (or line) through q[j]
    fitted (least squares, algebraic) to the longest run of following points, doubling,
    that it keeps within tol / 2 - a central estimate, not one at the edge of the band."""
    best, m = None, 2
    while True:
        x = q[j + 1:min(j + 1 + m, last + 1)] - q[j]
        scale = norm(x).max()
        z = x / scale
        vec = np.linalg.svd(np.column_stack([dot(z, z), z]), full_matrices=False)[2][-1]
        a, b = vec[0], vec[1:]
        if abs(a) * scale <= 1e-12 * np.linalg.norm(b):
            resid = np.abs(z @ b) / np.linalg.norm(b)
        else:
            c = -b / (2 * a)
            resid = np.abs(norm(z - c) - np.linalg.norm(c))
        t = np.array([b[1], -b[0]]) / np.linalg.norm(b)  # perpendicular to the normal at q[j]
        t = -t if dot(t, x[-1]) < 0 else t
        if best is None or resid.max() * scale <= 0.5 * tol:
            best = t
        else:
            return best
        if j + m >= last:
            return best
        m *= 2


def _free_start(q, j, last, tol_search, limits, pinned):
    """State (q[j], fitted heading, j) at a free start."""
    return q[j].copy(), _start_tangent(q, j, last, tol_search), j


def trial_junction(q, j, last, tol, tol_search, limits, strict=True, data=None):
    """The end of a first segment from a free start at vertex j: a primitive boundary,
    where a closed curve's chain is started."""
    J, T, j = _free_start(q, j, last, tol_search, limits, False)
    r, lo, hi = _reach(q, J[None], T[None], np.array([j]), last, tol_search, limits, False, window=_OWN_WINDOW)
    step = _step(q, _Track(q, strict, data), J, T, j, int(r[0]), lo[0], hi[0], last, tol, tol_search, limits, False)
    if step is None:
        raise NoChain(q[j], None)
    return step[6]


def chain(q, start, last, tol, tol_search, limits, *, close=None, origin=None, strict=True, tick=None, data=None,
          most=None, hopeless=False):
    """G1 chain along q[start ...] -> list of rows (a, t, k, L, j0, j1, dev).

    ``start``: a vertex index (free heading) or a state (J, T, j).  Open (``close``
    None): the chain ends through q[last].  Closed: ``close`` is the state (J, T, last)
    the chain returns to, G1.  ``strict``: no inflection the polyline does not have
    (see ``_Track``, also for ``data``).  ``tick(share)``: called with the share of q
    chained after each step.  ``most`` (open chains): the rows so far, ending short of
    q[last], once the chain is sure to have this many or more.  Every round adds a row
    (a step one, ending at or before its reach; a bridge two, or two after dropping
    one, ending at most max(_BRIDGES) vertices past its start): a chain short of the
    end with ``most`` - 1 rows is sure, and with ``most`` - 2 when neither its reach nor
    a bridge from the state before gets to the end.  ``hopeless``: NoChain at once when
    the free start's heading reaches no vertex past the next (it leaves the polyline).
    """
    out = []  # rows (a, t, k, L, j0, j1, dev)
    state = _free_start(q, int(start), last, tol_search, limits, close is None) if not isinstance(start, tuple) else start
    states = [state]
    track = _Track(q, strict, data)
    keeps = (True,) if strict else (True, False)  # Hermite pairs that add no inflection, first or only
    known = None  # the reach of the last state, when its step knows it
    for _ in range(4 * (last - states[0][2]) + 16):  # every round advances, bar a bounded few back-steps
        J, T, j = states[-1]
        if (close is None and j == last) or (most is not None and len(out) >= most - 1):
            return out  # (a bridge ended on the last vertex: through it)
        if known is None:
            r, lo, hi = _reach(q, J[None], T[None], np.array([j]), last, tol_search, limits, close is None,
                               window=_OWN_WINDOW)
            r = int(r[0])
            if hopeless and len(states) == 1 and r <= j + 1:
                raise NoChain(q[j], None if origin is None else int(origin[j]))
        else:  # (the step's junction: its reach read with stride 1 as it was ranked)
            r = known
            lo, hi = _prefix(q, J, T, j, r, last, tol_search, limits, close is None)
        known = None
        if most is not None and close is None and len(out) >= most - 2 and r < last and \
                (len(states) < 2 or states[-2][2] + max(_BRIDGES) < last):
            return out
        if close is not None and r >= last:
            for keep, back in [(keep, back) for keep in keeps for back in (2, 1) if len(states) >= back]:
                done = _pair(q, states[-back], close, tol, limits, track, keep)
                if done is not None:
                    return out[:len(out) - (back - 1)] + done
            r = last - 1
        if close is None and r == last:
            k = lo[0, r - j - 1]
            E, TE, s = _advance(J[None], T[None], np.array([k]), q[last][None])
            dev = deviation(q, J[None], T[None], np.array([k]), s, np.array([j]), np.array([last]))[0]
            if dev <= tol and limits.segment_ok(k, s[0]) and track.sign_ok(k, j, last):
                out.append((J, T, k, s[0], j, last, dev))
                return out
            r = last - 1
        step = _step(q, track, J, T, j, r, lo[0], hi[0], last, tol, tol_search, limits, close is None)
        if step is None:  # bridge by a Hermite pair to a vertex ahead, from here or one back
            for back in (1, 2):
                bridge = _bridge(q, states[-back], last, tol, limits, track, keeps) if len(states) >= back else None
                if bridge is not None:
                    for _ in range(back - 1):
                        out.pop()
                        states.pop()
                    rows, nxt = bridge
                    for row in rows:
                        out.append(row)
                    states.append(nxt)
                    break
            if bridge is not None:
                continue
            raise NoChain(q[j], None if origin is None else int(origin[j]))
        a, t, k, length, j1, dev, nxt, known = step
        out.append((a, t, k, length, j, j1, dev))
        states.append(nxt)
        if tick is not None:
            tick(j1 / last)
    raise NoChain(q[states[-1][2]], None if origin is None else int(origin[states[-1][2]]))


def _arc_lengths(J, T, k, x):
    """Arc lengths of the closest points of x (w, 2) on the circles (J, T, k (c,)): (c, w)."""
    u, v = _frame(J, T, x)
    return circle_arc_length(u, v, k[:, None])


_BRIDGES = (32, 16, 8, 4, 2)  # vertices ahead a bridge tries to get to, farthest first


def _bridge(q, state, last, tol, limits, track, keeps):
    """A certified Hermite pair from ``state`` to the farthest of a few vertices ahead,
    arriving along the polyline's direction there: (rows, next state) or None.
    ``keeps``: whether it must add no inflection, in the order tried."""
    J, T, j = state
    for keep in keeps:
        for d in _BRIDGES:
            e = min(j + d, last)
            if e - j < 2:
                continue
            te = q[min(e + 1, last)] - q[max(e - 1, j)]
            te = te / np.hypot(*te)
            rows = _pair(q, state, (q[e], te, e), tol, limits, track, keep)
            if rows is not None:
                return rows, (q[e].copy(), te, e)
    return None


def _step(q, track, J, T, j, r, lo, hi, last, tol, tol_search, limits, pinned):
    """One greedy step from (J, T) at vertex j with reach r: the certified segment whose
    successor reaches farthest -> (a, t, k, L, j1, dev, next state, its reach or None)
    or None.

    Curvatures come from the prefix intervals at end vertices near the reach; for each,
    the junction is searched over the second half of what it covers, on a grid of
    _JUNCTIONS arc lengths refined up to _ZOOM times round the best (no further once a
    refinement's best next reach is no farther than the best before).  Next reaches within _TIE
    of the best count as equal (preferring junctions after which a line reaches as
    far: a drawing's lines come out as lines); of those, lines first, then the junction
    whose next segment reaches farthest at half the tolerance (the most central state,
    so errors do not build up along the chain)."""
    while r > j:
        width = r - j
        at = width - 1 - _end_offsets(width)  # (the end vertices' columns)
        ks = np.sort(np.concatenate([limits.curvatures(a, b) for a, b in zip(lo[at].tolist(), hi[at].tolist())]))
        ks = ks[np.concatenate(([True], ks[1:] != ks[:-1]))]  # (np.unique's arithmetic, without its wrapper)
        inside = (lo[None, :width] <= ks[:, None]) & (hi[None, :width] >= ks[:, None])
        cover = np.where(inside.all(axis=1), width, np.argmin(inside, axis=1))
        ks, cover = ks[cover > 0], cover[cover > 0]
        if len(ks) == 0:
            return None
        K = len(ks)
        sv = _arc_lengths(J[None], T[None], ks, q[j + 1:r + 1])  # (K, width)
        rows, mid = np.arange(K), (cover - 1) // 2
        s_hi, s_lo = sv[rows, cover - 1], sv[rows, mid]
        s_lo = np.where(mid == 0, 0.5 * s_hi, s_lo)
        grid = s_lo[:, None] + (s_hi - s_lo)[:, None] * _GRID[None]
        found, best = [], -np.inf
        for level in range(_ZOOM + 1):
            cand = _junctions(q, track, J, T, j, ks, grid, sv, cover, last, tol_search, limits, pinned)
            found.append(cand)
            reach = cand[-1].max()
            if level == _ZOOM or (level and reach <= best):
                break
            best = reach
            centre = grid[rows, cand[-1].reshape(K, -1).argmax(axis=1)]
            grid = (centre[:, None] + (grid[:, 1] - grid[:, 0])[:, None] * _ZOOM_GRID[None]).clip(s_lo[:, None],
                                                                                              s_hi[:, None])
        k, S, Jn, Tn, j1, as_line, stride, rn, progress = [np.concatenate([c[h] for c in found]) for h in range(9)]
        fine = progress > -np.inf
        least = (1 - _TIE) * progress.max()
        near = progress >= least
        liner = as_line >= least
        if (near & liner).any():  # the next segment can be a line
            near &= liner
        n = len(k)
        Jb, Tb, pj = J[None].repeat(n, axis=0), T[None].repeat(n, axis=0), np.full(n, track.param[j])

        def measured(g):  # the certificate's arguments for the candidates g
            m = len(g)
            return track.poly, Jb[:m], Tb[:m], k[g], S[g], pj[:m], track.param[j1[g]]

        def batches(order):  # those within _MEASURED vertices at once, then those of the rest whose floor is within tol
            m = max(1, int(np.searchsorted(np.cumsum(j1[order] - j), _MEASURED, side="right")))
            yield order[:m]
            rest = order[m:]
            if len(rest):
                rest = rest[deviation_floor(*measured(rest), most=_FLOOR_EDGES) <= tol]
            for c0 in range(0, len(rest), 8):
                yield rest[c0:c0 + 8]

        # the near candidates first, then (only when none of them certifies) the others, each
        # group with lines first, then by the reach at half the tolerance (``batches``)
        tried = 0
        for other in (False, True):
            if tried >= 64:
                break
            g0 = np.flatnonzero(fine & (~near if other else near))
            if not len(g0):
                continue
            robust = _robust(q, Jn, Tn, j1, stride, g0, j, last, tol_search, limits, pinned, track.cum)
            order = g0[np.lexsort((-robust, k[g0] != 0))][:64 - tried]
            tried += len(order)
            for g in batches(order):
                dev = deviation(*measured(g))
                ok = np.flatnonzero(dev <= tol)
                if len(ok):
                    b = g[ok[0]]
                    return J, T, k[b], S[b], j1[b], dev[ok[0]], (Jn[b], Tn[b], int(j1[b])), \
                        int(rn[b]) if stride[b] == 1 else None
        r = j + (r - j) // 2
    return None


@functools.lru_cache(maxsize=1024)
def _end_offsets(width):
    """Offsets back from the reach of the end vertices whose intervals are tried:
    _ENDS of them, geometrically spaced over the width."""
    return np.unique(np.round(np.geomspace(1, width, min(_ENDS, width))).astype(int) - 1)


def _junctions(q, track, J, T, j, ks, grid, sv, cover, last, tol_search, limits, pinned):
    """Junctions at arc lengths ``grid`` (K, g) on the arcs of curvature ``ks`` from (J, T):
    (k, s, point, tangent, vertex, the length from vertex j to the next reach of a
    line, the sampling stride of the reaches, the vertex of the next reach of any
    segment, and its length from vertex j), flat.
    (A junction repeating its neighbour on the grid, clipped to an end, is computed again:
    its reach is its own, whichever states are read with it, and finding the repeats
    costs more than they do.)"""
    K, g = grid.shape
    S = grid.ravel()
    k = np.repeat(ks, g)
    Jn, Tn = arc_point(J, T, k, S), rotate(T, k * S)
    below = (sv[:, None] <= grid[:, :, None]) & (np.arange(sv.shape[1]) < cover[:, None, None])
    j1 = j + np.maximum(below.sum(axis=2).ravel(), 1)
    fine = (S > 0) & (np.abs(k) * S < 2 * np.pi) & track.sign_ok(k, j, j1)  # (false where k or S is NaN)
    if limits.active:
        fine &= limits.segment_ok(k, S)
    cum = track.cum
    stride = max(1, (int(j1.max()) - j) // _RANK_SAMPLES)  # the next reach is read on a sample
    rn, rl = _reach(q, Jn, Tn, j1, last, tol_search, limits, pinned, stride, keep="line")
    progress = np.where(fine, cum[rn] - cum[j], -np.inf)
    as_line = np.where(fine, cum[rl] - cum[j], -np.inf)
    return k, S, Jn, Tn, j1, as_line, np.full(K * g, stride), rn, progress


def _robust(q, Jn, Tn, j1, stride, idx, j, last, tol_search, limits, pinned, cum):
    """The length from vertex j to the reach at half the tolerance of the junction states
    ``idx`` (read on their samples of stride ``stride``): a state's reach is its own,
    whichever states are asked with it."""
    strides = stride.take(idx)
    if strides.min() == strides.max():  # (mostly: one stride)
        return cum[_reach(q, Jn.take(idx, axis=0), Tn.take(idx, axis=0), j1.take(idx), last, 0.5 * tol_search, limits,
                          pinned, int(strides[0]), window=_ROBUST_WINDOW, keep=None)] - cum[j]
    out = np.empty(len(idx))
    for st in np.unique(strides):
        at = np.flatnonzero(strides == st)
        i = idx[at]
        out[at] = cum[_reach(q, Jn.take(i, axis=0), Tn.take(i, axis=0), j1.take(i), last, 0.5 * tol_search, limits,
                            pinned, int(st), window=_ROBUST_WINDOW, keep=None)] - cum[j]
    return out
