"""G1 chain with one segment per free primitive run, by least squares.

The fit (``shooting``: each segment its own state, the joints constraints) minimises
the distances of the vertices to their segments (squares, then sixth powers, which
weigh the largest), each vertex assigned to the segment of its closest point,
reassigned between rounds; where it does not certify, its worst segment is cut in two
and the fit goes on.  The fitted states are then written in intrinsic form (start
point, heading, then curvature and length per segment), G1 by construction, with the
ends exact: an open piece's last segment is the arc from its start state through the
end point, a closed piece ends with the G1 Hermite pair (``search``) back to its
start state.  The result is certified like every chain (``certificate``).
"""

import copy
import functools
import math

import numpy as np

from ..core.arcspline import ArcSpline
from ..core.planar import (arc_offsets, arc_point, circle_arc_length, circle_offset, dot, norm, perp, rotate,
                           tangent_circle_curvature, vertex_arc_lengths)
from ..core.turns import sign_changes
from .certificate import chain_deviation, deviation, nearest_param, point_at
from . import shooting
from .search import data_polyline, hermite_pairs
from .shooting import VARS

__all__ = ["Cornered", "g1_fit", "sign_limit"]

_ROUNDS = 3
_POWER = 3  # residual power of the last fit (minimising the sum of |r|^6: near the largest)
_PROVISIONAL = 1e-2  # relative merit decrease at which a round before the last stops: its vertices
# are reassigned after it, and its slow tail (half its steps, a few per cent of the merit) would only
# fit the old assignment (a short chain's stops so within shooting._NEAR tol: the least change farther
# out never holds the joints to shooting._GAP, which the stop asks)
_AGAIN = 1e-4  # damping of the first step of a fit started again from a fitted chain (its vertices
# reassigned, or the last fit's powers): its first steps were refused at less, growing it 10x each
_PER_RUN = 48  # vertices per run in the least-squares fit
_HOPELESS = 1.5  # a fitted vertex this many tolerances from its segment: give up
_REACH = 1.15  # ... along the edges before the sixth powers: they will not bring it within tol
_CORNERED = 4.0  # ... this many: no cut helps (a corner is missing), stop cutting
_FAR = 20.0  # ... this many, the same vertex worst before and after a round's reassignment: the fit is
# not converged further (in the photographs' fits so, the converging round ended past _CORNERED, its worst
# vertex that one)
_PEERS = 0.9  # a short chain's segments cut at once: their largest residuals this share of the worst's
MAX_FIT_SEGMENTS = 96  # larger pieces are left to the greedy chain
LONG = 24  # a chain of more segments is cut wherever its fit is outside tol at once
_PROBE = 8  # every this many vertices are measured first: most chains that fail, fail there too
_TINY = 1e3  # |k| tol above which an arc (radius below tol / 1000) is refused
_VANISHED = 1e-12  # a fitted segment this short (extent 1) was not needed: it is dropped
_INSIDE = 1e-9  # relative margin of the fit's bounds inside the limits: the chain rebuilt from
# its states (the closing Hermite pair, the joints met to ~1e-13) moves a bound's value by rounding


def _junction(p, r, x):
    """Point on primitive p nearest to primitive r (their tangent point when they touch),
    or the projection of x onto p when that is far from x."""
    if p.k == 0 and r.k == 0:
        return p.project(x)
    if p.k == 0:
        j = p.project(r.c)
    elif r.k == 0:
        foot = r.project(p.c)
        u = foot - p.c
        j = p.c + u / _length(u) / abs(p.k)
    else:
        u = r.c - p.c
        u = u / max(_length(u), _TINIEST)
        a, b = p.c + u / abs(p.k), p.c - u / abs(p.k)
        j = a if _length(a - x) <= _length(b - x) else b
    foot = p.project(x)
    return j if _length(j - x) <= 0.5 * _length(foot - x) + _scale(p, x) else foot


_TINIEST = np.finfo(float).tiny


def _length(v):
    """np.linalg.norm of a vector v, without its checks: the same square root of v.v."""
    return math.sqrt(v.dot(v))


def _scale(p, x):
    return 0.05 / abs(p.k) if p.k else np.inf


def _along(p, a, b):
    """Length along primitive p from a to b (forwards)."""
    if p.k == 0:
        return max(dot(b - a, p.d), 1e-12)
    u, v = a - p.c, b - p.c
    ang = np.arctan2(u[0] * v[1] - u[1] * v[0], dot(u, v)) * np.sign(p.k)
    return (ang % (2 * np.pi)) / abs(p.k) or 1e-12


class _Model:
    """Parameter vector <-> chain for one piece."""

    def __init__(self, q, bounds, prims, closed, lines=None):
        self.q, self.closed = q, closed
        self.m = len(prims)
        self.line = np.array([p.k == 0 for p in prims]) if lines is None else lines
        m = self.m
        starts = [q[0] if not closed else prims[0].project(q[0])]
        for i in range(m - 1):
            starts.append(_junction(prims[i], prims[i + 1], q[bounds[i + 1]]))
        ends = starts[1:] + [q[-1] if not closed else starts[0]]
        self.k0 = np.array([p.k for p in prims])
        self.L0 = np.array([_along(p, a, b) for p, a, b in zip(prims, starts, ends)])
        self.starts = np.array(starts, dtype=float)
        self.headings = np.array([np.arctan2(*p.tangent(s)[::-1]) for p, s in zip(prims, starts)])
        # segments with free parameters in the intrinsic form: all but the last of an
        # open piece, which goes through the end point; a closed piece is closed by the
        # Hermite pair of ``chain``
        self.free = m - 1 if not closed else m

    def state0(self, start=None):
        """Multiple-shooting states (m, VARS) of the primitives (each segment on its own
        run, the joints not yet met), or of the chain ``start`` = (a, t, k, L); and the
        closed chain's number of turns."""
        if start is None:
            a, phi, k, L = self.starts, self.headings, self.k0, self.L0
        else:
            a, t, k, L = (np.asarray(z, dtype=float) for z in start)
            phi = np.arctan2(t[:, 1], t[:, 0])
        k = np.where(self.line, 0.0, k)
        phi = phi.copy()
        for i in range(1, self.m):  # headings unwrapped along the chain
            ahead = phi[i - 1] + k[i - 1] * L[i - 1]
            phi[i] = ahead + np.angle(np.exp(1j * (phi[i] - ahead)))
        z = np.column_stack([a, phi, k, np.log(np.maximum(L, 1e-300))])
        turns = round((phi[-1] + k[-1] * L[-1] - phi[0]) / (2 * np.pi)) if self.closed else 0
        return z, turns

    def variables(self, limits):
        """Free variables (m, VARS) and their bounds: curvatures keep the sign of their
        run's fit within the radius limits, lengths at least the shortest allowed (both
        ``_INSIDE`` them); an open piece starts on its first point; lines have k = 0."""
        m = self.m
        free = np.ones((m, VARS), dtype=bool)
        free[:, 3] = ~self.line
        if not self.closed:
            free[0, :2] = False
        lo, hi = np.full((m, VARS), -np.inf), np.full((m, VARS), np.inf)
        if limits.active:
            pos, neg = self.k0 > 0, self.k0 < 0
            kmin, kmax = limits.kmin * (1 + _INSIDE), limits.kmax * (1 - _INSIDE)
            lo[:, 3] = np.where(pos, kmin, -kmax)
            hi[:, 3] = np.where(neg, -kmin, kmax)
            if limits.min_length > 0:
                lo[:, 4] = np.log(limits.min_length) + _INSIDE
        return free, lo, hi

    def lined(self, lines):
        """The model with the segments ``lines`` (a mask) lines and the others arcs (the
        same junctions: they are the runs' own)."""
        out = copy.copy(self)
        out.line = lines
        return out

    def freed(self, z, s):
        """The model with line s an arc (of curvature 0 to start with)."""
        out = copy.copy(self)
        out.line = self.line.copy()
        out.line[s] = False
        return out, z

    def split(self, z, s):
        """The model with segment s cut into two halves, and the states z cut alike."""
        out = copy.copy(self)
        out.m = self.m + 1
        out.line = np.insert(self.line, s, self.line[s])
        out.k0 = np.insert(self.k0, s, self.k0[s])
        out.free = out.m - 1 if not self.closed else out.m
        a, phi, k, logL = z[s, :2], z[s, 2], z[s, 3], z[s, 4]
        half = 0.5 * np.exp(logL)
        mid = arc_point(a, np.array([np.cos(phi), np.sin(phi)]), k, half)
        rows = np.array([[a[0], a[1], phi, k, np.log(half)], [mid[0], mid[1], phi + k * half, k, np.log(half)]])
        return out, np.vstack([z[:s], rows, z[s + 1:]])

    def dropped(self, z, gone):
        """The model without the segments ``gone`` (a mask), which the fit shrank away
        (neither turning nor moving: the chain stays G1 without them), and z alike."""
        out = copy.copy(self)
        out.m = self.m - int(gone.sum())
        out.line, out.k0 = self.line[~gone], self.k0[~gone]
        out.free = out.m - 1 if not self.closed else out.m
        z = z[~gone]
        if not self.closed:
            z[0, :2] = self.q[0]
        return out, z

    def x_of(self, z):
        """The intrinsic parameters (heading; curvature - none for a line - and log
        length of each free segment; the start point when closed) of states z."""
        return np.take(z, _layout(self.line[:self.free].tobytes(), self.closed)[0])

    def batch(self, X):
        """The parametrised chains of many parameter vectors X (P, n) at once:
        (a, t, k, L) with shapes (P, rows, ...) and a validity mask (P,).  Closed: the
        rows are the m segments and then the end state; open: the m segments, the last
        through the end point."""
        P = len(X)
        th = X[:, 0]
        f, m = self.free, self.m
        _, arcs, kpos, lpos = _layout(self.line[:f].tobytes(), self.closed)
        k, L = np.zeros((P, m)), np.ones((P, m))
        k[:, arcs] = X[:, kpos]
        L[:, :f] = np.exp(np.minimum(X[:, lpos], 50.0))
        pos = 1 + len(arcs) + f
        start = X[:, pos:pos + 2] if self.closed else np.broadcast_to(self.q[0], (P, 2))
        turn = th[:, None] + np.concatenate([np.zeros((P, 1)), np.cumsum(k[:, :f] * L[:, :f], axis=1)], axis=1)
        t = np.stack([np.cos(turn), np.sin(turn)], axis=2)  # (P, f + 1, 2)
        along, across = arc_offsets(k[:, :f], L[:, :f])
        steps = np.empty((P, 2 * f + 1, 2))  # the start, then each segment's moves along t and perp(t)
        steps[:, 0] = start
        steps[:, 1::2], steps[:, 2::2] = t[:, :f] * along[..., None], perp(t[:, :f]) * across[..., None]
        a = np.ascontiguousarray(np.add.accumulate(steps, axis=1)[:, ::2])  # (as arc_point, one after another)
        ok = np.ones(P, dtype=bool)
        if self.closed:
            return a, t, np.concatenate([k, np.zeros((P, 1))], axis=1), np.concatenate([L, np.zeros((P, 1))], axis=1), ok
        J, T = a[:, f], t[:, f]
        d = self.q[-1] - J
        if f == 0 and self.line[0]:
            length = np.hypot(d[:, 0], d[:, 1])
            return J[:, None], (d / length[:, None])[:, None], np.zeros((P, 1)), length[:, None], ok
        kb = tangent_circle_curvature(J, T, np.broadcast_to(self.q[-1], J.shape))
        sb = circle_arc_length(dot(d, T), dot(d, perp(T)), kb)
        ok = np.isfinite(sb) & (sb > 0)
        k[:, f], L[:, f] = kb, np.where(ok, sb, 1.0)
        return a, t, k, L, ok

    def chain(self, x):
        """(a, t, k, L) of the chain of ``batch``, exact at the ends (closed: its last two
        segments replaced by the G1 Hermite pair back to the start), or None."""
        a, t, k, L, ok = (z[0] for z in self.batch(x[None]))
        if not ok:
            return None
        if not self.closed:
            return a, t, k, L
        m = self.m
        while m > 3 and L[m - 1] <= _VANISHED and abs(k[m - 1] * L[m - 1]) <= _VANISHED:
            m -= 1  # a seam segment the fit shrank away: the pair closes from the one before
        line = self.line[:m]
        t2 = k[m - 2] * L[m - 2] + k[m - 1] * L[m - 1]
        share = 0.0 if line[-2] else 1.0 if line[-1] else (k[m - 2] * L[m - 2] / t2 if t2 else 0.5)
        pa, pt, pk, pl, ok = hermite_pairs(a[m - 2], t[m - 2], a[0], t[0], np.array([share]), near=t2)
        if not ok[0]:
            return None
        return (np.vstack([a[:m - 2], pa[0]]), np.vstack([t[:m - 2], pt[0]]),
                np.concatenate([k[:m - 2], pk[0]]), np.concatenate([L[:m - 2], pl[0]]))


@functools.lru_cache(maxsize=256)
def _layout(line, closed):
    """Where ``_Model.x_of`` reads its parameter vector in the flat states (m, VARS) of
    a chain whose free segments are lines where ``line`` (bytes of a mask) says, and
    where ``batch`` finds them in it: the free arcs, their curvatures' and every free
    segment's log length's positions."""
    x, arcs, kpos, lpos = [2], [], [], []
    for i, straight in enumerate(np.frombuffer(line, dtype=bool)):
        if not straight:
            arcs.append(i)
            kpos.append(len(x))
            x.append(VARS * i + 3)
        lpos.append(len(x))
        x.append(VARS * i + 4)
    if closed:
        x += [0, 1]
    return tuple(np.array(v, dtype=np.intp) for v in (x, arcs, kpos, lpos))


def _radial(x, a, t, k):
    d = x - a
    return circle_offset(dot(d, t), dot(d, perp(t)), k)


def _assign(spline, q, wrap=False, closest=None):
    """Segment of each vertex's closest point, kept in order along the piece (the start
    of a closed lap before, its end after the seam).  ``wrap``: points of a closed lap
    past the seam belong to the first segment (the fit's points; the certificate's
    stretches end at the seam).  ``closest``: ``spline.closest(q)``, when known."""
    _, _, s = spline.closest(q) if closest is None else closest
    total, m = spline.total_length, len(spline)
    if spline.closed:  # the lap of s nearest to the share of the polyline's length
        cum = vertex_arc_lengths(q)
        s = s + total * np.round(cum / cum[-1] - s / total)
    seg = np.clip(np.searchsorted(spline.breaks, s, side="right") - 1, 0, m if wrap else m - 1)
    seg = np.maximum.accumulate(seg)
    seg[0] = 0
    if wrap:
        return seg % m
    seg[-1] = m - 1
    return np.maximum.accumulate(seg)


def g1_fit(q, bounds, prims, closed, tol, limits, data, inflections, split=True, refused=None):
    """Rows (a, t, k, L, j0, j1, dev) of the certified G1 chain with one segment per run
    (``split``: or up to m/2 + 1 more, see ``_fit``), or None (no such chain within tol, or the
    piece is too large for this fit).  Arcs
    that sag less than tol from their chord are then tried as lines (a drawing's lines
    whose runs took in a little of the neighbouring arcs).  ``inflections``: the
    polyline's own count, which the chain may not exceed.  ``refused``: a list, given
    the rows of a certified chain refused for more sign changes than that limit."""
    m = len(prims)
    if closed and m == 1 and prims[0].k != 0:
        return _circle(q, prims[0], tol, limits)
    if m > MAX_FIT_SEGMENTS or (closed and m < 3) or (closed and prims[-1].k == 0 and prims[-2].k == 0):
        return None
    limit = sign_limit(prims, closed, inflections)
    runs, picked = _Model(q, bounds, prims, closed), {}  # (its junctions and picks serve the fit with lines too)
    rows = _fit(q, bounds, prims, closed, tol, limits, data, None, splits=m // 2 + 1 if split else 0, changes=limit,
                model=runs, picked=picked)
    if rows is None:
        return None
    k = np.array([r[2] for r in rows])
    L = np.array([r[3] for r in rows])
    flat = (k != 0) & (np.abs(k) * L * L / 8 <= tol)
    if flat.any() and len(rows) == m:  # (not when the fit dropped a vanished segment)
        lines = (k == 0) | flat
        if closed and lines[-1] and lines[-2]:
            lines[-2] = k[-2] == 0
        if _changes(np.where(lines, 0.0, k), closed) > limit:  # too many sign changes even with those arcs
            return _refused(rows, refused)  # lines (the others keep their turn)
        try:
            straight = _fit(q, bounds, prims, closed, tol, limits, data, lines,
                            start=tuple(np.array([r[h] for r in rows]) for h in range(4)), changes=limit,
                            model=runs.lined(lines), picked=picked)
        except Cornered:
            straight = None
        if straight is not None:
            rows = straight
    return rows if _changes([r[2] for r in rows], closed) <= limit else _refused(rows, refused)


def _refused(rows, refused):
    """None, the certified ``rows`` kept in the list ``refused`` (when given)."""
    if refused is not None:
        refused.append(rows)
    return None


def sign_limit(prims, closed, inflections):
    """The curvature sign changes a fit of the runs ``prims`` may have: none that the free
    fits or the polyline (its own ``inflections``) do not have."""
    return min(_changes([p.k for p in prims], closed), inflections)


def _changes(k, closed):
    return sign_changes(np.sign(np.asarray(k, dtype=float)), closed)


def _circle(q, prim, tol, limits):
    """The fitted circle as one closed segment, certified, or None."""
    a = prim.project(q[0])
    t, k = prim.tangent(a), prim.k
    L = 2 * np.pi / abs(k)
    if not limits.segment_ok(np.array([k]), np.array([L])).all():
        return None
    q = np.vstack([a, q[1:-1], a]) if np.hypot(*(a - q[0])) > 0 else q
    dev = deviation(q, a[None], t[None], np.array([k]), np.array([L]), np.array([0.0]), np.array([len(q) - 1.0]))[0]
    return [(a, t, k, L, 0, len(q) - 1, dev)] if dev <= tol else None


def _fit(q, bounds, prims, closed, tol, limits, data, lines, start=None, splits=0, changes=None, model=None,
         picked=None):
    """Rows of the certified chain with one segment per run (``start``: from that chain),
    or None.  ``splits``: when it does not certify, the segment with the largest
    residual is cut in two (the same arc, so the fit goes on from where it was) and
    the chain fitted again, at most this many times.  ``changes``: the curvature sign
    changes a fit certified before it converges may have.  ``model``: the runs' ``_Model``
    with these lines, when made already; ``picked``: a dict keeping the runs' picked
    vertices for the next fit of the same runs."""
    m = len(prims)
    model = _Model(q, bounds, prims, closed, lines) if model is None else model
    # the fit uses up to _PER_RUN data points of each run (all its vertices when it has
    # fewer than two); the certificate uses every vertex
    def run_pick(b0, b1, everywhere=False):
        idx = np.arange(b0, b1 + 1)
        if not everywhere and data[b0:b1 + 1].sum() >= 2:
            idx = idx[data[b0:b1 + 1]]
        count = min((8 if everywhere else 1) * _PER_RUN, len(idx))
        return idx[np.linspace(0, len(idx) - 1, count).astype(int)]

    picked = {} if picked is None else picked

    def picks(everywhere=False):  # (never changed in place: kept in ``picked``)
        if everywhere in picked:
            return picked[everywhere]
        pick = np.unique(np.concatenate([run_pick(b0, b1, everywhere) for b0, b1 in zip(bounds[:-1], bounds[1:])]
                                        + [[0, len(q) - 1]]))
        picked[everywhere] = pick[:-1] if closed else pick  # a lap's end is its start: measured once, on the 1st segment
        return picked[everywhere]

    pick = picks()
    pts = q[pick]
    poly = data_polyline(q, data)[0]  # the certificate's: the same curve without the points on its chords
    seg = np.minimum(np.searchsorted(bounds, pick, side="right") - 1, m - 1) if start is None else \
        _assign(ArcSpline._trusted(*start, closed), pts, closed)
    z, turns = model.state0(start)
    for attempt in range(splits + 1):
        if attempt:  # more freedom where the fit is worst: a line becomes an arc, an arc two
            room = None if m > LONG else m + splits - model.m  # (a short chain: at most ``splits`` cuts in all)
            if room is not None and room <= 0:
                return None
            for worst in _worst(seg, res, model.m, room)[::-1]:  # (from the end: the indices before stay)
                if not model.line[worst] and np.exp(z[worst, 4]) <= 2 * _VANISHED:
                    return None
                model, z = model.freed(z, worst) if model.line[worst] else model.split(z, worst)
            c = model.chain(model.x_of(z))
            if c is None:
                return None
            seg = _assign(ArcSpline._trusted(*c, closed), pts, closed)
        rows, model, z, seg, res = _fit_model(q, model, z, turns, pts, seg, closed, tol, limits, picks, changes, poly)
        if rows is not None:
            return rows
        if z is not None and np.abs(res).max() > _CORNERED:
            if m > LONG:  # a long piece: the greedy chain rounds what the fit cannot
                return None
            raise Cornered(int(pick[np.argmax(np.abs(res))]))
        if z is None or model.m >= MAX_FIT_SEGMENTS:
            return None
    return None


def _worst(seg, res, m, most=None):
    """The segments to cut (or free) next, ascending: each peak of the segments' largest
    residuals along a run of neighbours outside tol (a cut lets its neighbours settle too;
    a run with two peaks lacks freedom in two places), the ``most`` highest; in a chain of
    up to LONG segments only those outside _REACH tol (where the converged fit stays
    outside tol) and within _PEERS of the largest (cut one at a time, the next fit would
    cut the next: each cut costs a fit); else the one with the largest residual."""
    r = np.abs(res)
    worst = np.zeros(m)
    with np.errstate(invalid="ignore"):  # (a NaN residual: its segment is no peak)
        np.maximum.at(worst, seg, r)
    out = worst > 1 if m > LONG else (worst > _REACH) & (worst >= _PEERS * worst.max())
    before, after = np.append(-np.inf, worst[:-1]), np.append(worst[1:], -np.inf)
    cut = np.flatnonzero(out & (worst > before) & (worst >= after))
    if most is not None and len(cut) > most:
        cut = np.sort(cut[np.argsort(-worst[cut], kind="stable")[:most]])
    return cut.tolist() or [int(seg[np.argmax(r)])]


class Cornered(Exception):
    """The fit stays far outside tol near vertex ``index`` of q however it is cut: the
    runs there meet at a corner no G1 chain rounds."""

    def __init__(self, index):
        super().__init__(index)
        self.index = index


def _fit_model(q, model, z, turns, pts, seg, closed, tol, limits, picks, changes, poly):
    """The rounds of least squares (vertices reassigned between them), then the sixth
    powers when that does not certify: (rows or None, states, residuals).  A fit is
    certified where it converges and, once, where its fitted vertices first all come
    within tol (the fewest segments are found; converging further only moves them).  A
    fit stuck at a corner (its worst vertex past _FAR tol, before and after the vertices
    were reassigned) returns before its converging round.  ``poly``: the polyline
    certified against."""
    free, lo, hi = model.variables(limits)
    inset = 1e-9 * np.maximum(1.0, np.abs(np.where(np.isfinite(lo), lo, 0.0)) + np.abs(np.where(np.isfinite(hi), hi, 0.0)))
    z = np.where(free, np.clip(z, lo + inset, hi - inset), z)

    found = []
    last = [None, None, None]  # (model, states, chain) of the last chain made: certify's is often the loop's

    def chain(z):
        if last[0] is not model or not np.array_equal(last[1], z):
            last[:] = model, z.copy(), model.chain(model.x_of(z))
        return last[2]

    def certify(z, start=None, far=None):  # the chain of states z certified (kept in found), or not
        if start is not None and not _settled(z, start, tol, closed):
            return False
        c = chain(z)
        rows = None if c is None else _certified(poly, c, closed, model, tol, limits, far)
        if rows is not None and start is not None and changes is not None and \
                _changes([r[2] for r in rows], closed) > changes:
            rows = None  # (converged, the fit would lose them)
        if rows is not None:
            found.append(rows)
        return rows is not None

    def solve(z, pts, seg, power=1, again=True, loose=False):
        return shooting.solve(z, free, lo, hi, pts, seg, tol, power, closed, q[-1], turns,
                              early=lambda x, start=z: certify(x, start), mu=_AGAIN if again else shooting.MU,
                              ftol=_PROVISIONAL if loose else shooting.FTOL,
                              hope=_REACH if model.m > LONG and power == 1 and not loose else None)

    stands = False  # the last round's assignment stood: this round converges it
    for round_ in range(_ROUNDS):
        loose = round_ < _ROUNDS - 1 and not stands
        if not loose and round_ and np.abs(res).max() > _FAR:  # stuck at a corner: not converged further
            start = shooting.residuals(z, pts, seg, tol)
            if np.abs(start).max() > _FAR and np.argmax(np.abs(start)) == np.argmax(np.abs(res)):
                return None, model, z, seg, start
        z, res = solve(z, pts, seg, again=round_ > 0, loose=loose)
        if found:
            return found[0], model, z, seg, res
        # more inflections than allowed, firmly: it cannot be kept (a fit far outside tol goes
        # on: where it stays so, it finds a corner; a long chain's provisional round may lose them)
        if (not loose or model.m <= LONG) and changes is not None and np.abs(res).max() <= _CORNERED and \
                _firm_changes(z, closed, tol) > changes:
            return None, model, None, seg, None
        L = np.exp(z[:, 4])
        gone = (L <= _VANISHED) & (np.abs(z[:, 3]) * L <= _VANISHED)
        if gone.any() and model.m - gone.sum() >= (3 if closed else 1):  # fit on without them
            model, z = model.dropped(z, gone)
            free, lo, hi = model.variables(limits)
            c = chain(z)
            if c is None:
                return None, model, None, seg, None
            seg = _assign(ArcSpline._trusted(*c, closed), pts, closed)
            continue
        c = chain(z)
        if c is None:
            return None, model, None, seg, None
        if np.abs(res).max() <= 1 and certify(z):  # every fitted vertex within tol: it may certify already
            return found[0], model, z, seg, res
        new = _assign(ArcSpline._trusted(*c, closed), pts, closed)
        if np.array_equal(new, seg):
            if not loose:
                break
            stands = True
        seg = new  # vertices near a junction may belong to the neighbour: fit again
    if np.abs(res).max() > _HOPELESS:  # far outside tol: more segments are needed
        return None, model, z, seg, res
    # the chain (its ends made exact) may certify though a fitted vertex is outside tol of
    # its state's circle; else towards the least largest distance to the polyline: the
    # sum of sixth powers over points along its edges too (chords of sparse arcs sag
    # inside them)
    if np.abs(res).max() > 1 and certify(z, far=pts[np.abs(res) > 1]):
        return found[0], model, z, seg, res
    # a fitted vertex past _REACH: the points along the edges hold it (every vertex of a run of up to
    # 8 _PER_RUN), as far out unless reassigned to the next segment, and fail the check below
    if np.abs(res).max() > _REACH:
        return None, model, z, seg, res
    dense = picks(everywhere=True)
    edge = dense[dense < len(q) - 1]
    order = np.argsort(np.concatenate([dense, edge + 0.5]), kind="stable")
    dense_pts = np.vstack([q[dense], 0.5 * (q[edge] + q[edge + 1])])[order]
    dense_seg = _assign(ArcSpline._trusted(*c, closed), dense_pts, closed)
    if np.abs(shooting.residuals(z, dense_pts, dense_seg, tol)).max() > _REACH:
        return None, model, z, seg, res
    z6, _ = solve(z, dense_pts, dense_seg, _POWER)
    if not found:
        certify(z6)
    return (found[0] if found else None), model, z, seg, res


def _firm_changes(z, closed, tol):
    """Curvature sign changes among the arcs of states z that sag more than tol from
    their chords (the flatter ones may still turn either way)."""
    k, L = z[:, 3], np.exp(z[:, 4])
    return _changes(np.where(np.abs(k) * L * L / 8 > tol, k, 0.0), closed)


def _settled(z, start, tol, closed):
    """Whether a fit on its way from the states ``start`` to z may stop at z: no segment
    shrinking away (under half its start length) and no arc near flat (sagging less than
    twice tol) next to a line or another such arc: converged, it may vanish, or become a
    line merged with its neighbour.  (A flat arc between curved ones may stop: made a
    line after, it stays a segment.)"""
    k, L = z[:, 3], np.exp(z[:, 4])
    flat = np.abs(k) * L * L / 8 <= 2 * tol  # (lines too)
    beside = np.zeros(len(k), dtype=bool)
    beside[1:] |= flat[:-1]
    beside[:-1] |= flat[1:]
    if closed:
        beside[0] |= flat[-1]
        beside[-1] |= flat[0]
    return not ((L < 0.5 * np.exp(start[:, 4])).any() or (flat & (k != 0) & beside).any())


def _line_into(c, end, steps=30):
    """The chain with its last segment an exact line into ``end``: the arc before it
    keeps its start and curvature, its length solved (Newton) so that its end tangent
    points at ``end``, the line along that tangent; None when that does not converge."""
    a, t, k, L = (np.array(z, dtype=float) for z in c)
    J, T, kk, s = a[-2], t[-2], k[-2], L[-2]
    for _ in range(steps):
        E, TE = arc_point(J, T, kk, s), rotate(T, kk * s)
        d = end - E
        f = d[0] * TE[1] - d[1] * TE[0]
        slope = kk * dot(d, TE)
        if slope == 0:
            return None
        s -= f / slope
        if abs(f) <= 1e-15 * (1 + np.hypot(*d)):
            break
    E, TE = arc_point(J, T, kk, s), rotate(T, kk * s)
    d = end - E
    length = float(dot(d, TE))  # along the arc's end tangent: G1 exactly, ending within ~1e-15 of end
    if not (s > 0 and np.isfinite(s) and length > 0 and abs(d[0] * TE[1] - d[1] * TE[0]) <= 1e-12 * (1 + length)):
        return None
    L[-2], a[-1], t[-1], k[-1], L[-1] = s, E, TE, 0.0, length
    return a, t, k, L


def _far_midpoint(spline, q, d, tol):
    """Whether an edge midpoint of the polyline q is farther than tol from the spline
    (``d``: its vertices' distances, within tol).  A midpoint lies within half its edge
    of either end, so only the edges where that bound passes tol are probed."""
    may = np.flatnonzero(np.minimum(d[:-1], d[1:]) + 0.5 * norm(q[1:] - q[:-1]) > (1 - 1e-9) * tol)  # (rounding)
    return len(may) > 0 and spline.closest(0.5 * (q[may] + q[may + 1]))[0].max() > tol


def _certified(q, c, closed, model, tol, limits, far=None):
    """Rows of the chain c = (a, t, k, L) measured against the polyline q, or None when
    it breaks tol or the limits.  ``far``: points of the polyline likely farther than tol
    from the chain (fitted vertices outside tol of their circles), measured first."""
    a, t, k, L = c
    m = len(k)
    if not closed and model.line[-1] and m > 1 and k[-2] != 0:
        c = _line_into(c, q[-1])
        if c is None:
            return None
        a, t, k, L = c
    if (np.abs(k) * tol > _TINY).any():  # an arc far smaller than tol is a corner in disguise
        return None
    kept = (L > _VANISHED) | (np.abs(k) * L > _VANISHED)  # dropping a segment that neither turns nor moves keeps G1
    if not kept.all():
        a, t, k, L = a[kept], t[kept], k[kept], L[kept]
        m = len(k)
        if m == 0 or (closed and m < 2):
            return None
    if not limits.segment_ok(k, L).all():
        return None
    if closed:  # the lap read from the polyline's point nearest the chain's start
        v0 = int(np.argmin(np.hypot(*(q[:-1] - a[0]).T)))
        tau = nearest_param(q, a[:1], np.array([v0]))[0]
        e, x0 = int(np.floor(tau)), point_at(q, np.array([tau]))
        q = np.vstack([x0, q[e + 1:-1], q[:e + 1], x0])
    spline = ArcSpline._trusted(a, t, k, L, closed)
    if far is not None and len(far) and spline.closest(far, within=tol) is None:
        return None  # (a point of the polyline farther than tol: no bound holds)
    if len(q) > 8 * _PROBE and spline.closest(q[::_PROBE], within=tol) is None:
        return None  # (a refusal found sooner on a share of the vertices: each one's distance is its own)
    near = spline.closest(q, within=tol)
    if near is None or _far_midpoint(spline, q, near[0], tol):
        return None  # a point of the polyline farther than tol from the chain: no bound can hold
    seg = _assign(spline, q, closest=near)
    # polyline stretches: from the polyline's point nearest each junction to the next
    last = len(q) - 1
    b = np.searchsorted(seg, np.arange(1, m), side="left")
    tau = np.maximum.accumulate(nearest_param(q, a[1:], b))
    j0, j1 = np.concatenate([[0.0], tau]), np.concatenate([tau, [float(last)]])
    if (j1 <= j0).any():
        return None
    dev = chain_deviation(q, a, t, k, L, j0, j1, closed)
    if (dev > tol).any():
        return None
    return [(a[i], t[i], k[i], L[i], j0[i], j1[i], dev[i]) for i in range(m)]
