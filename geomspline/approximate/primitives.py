"""Free primitive runs: the fewest runs of consecutive vertices, each within tol of one
line or one circle (no tangent condition).  For a sampled drawing they are its lines
and arcs; their count is the least any chain of lines and arcs can have, and their
fits start the G1 fit of ``polish``.
"""

import math

import numpy as np

from ..core.planar import norm, vertex_arc_lengths

__all__ = ["Primitive", "forced_changes", "free_runs"]


class Primitive:
    """A line (k = 0) or circle fitted to the points of a run: signed curvature ``k``
    in the direction of travel, centre ``c`` (circles) or point ``c`` and direction ``d``
    (lines), and the largest distance of the run's points."""

    def __init__(self, k, c, d, error):
        self.k, self.c, self.d, self.error = k, c, d, error

    def tangent(self, x):
        """Unit tangent in the direction of travel at the point of the primitive nearest x."""
        if self.k == 0:
            return self.d
        r = x - self.c
        t = np.array([-r[1], r[0]]) / np.linalg.norm(r)
        return t if self.k > 0 else -t

    def project(self, x):
        if self.k == 0:
            return self.c + np.dot(x - self.c, self.d) * self.d
        r = x - self.c
        return self.c + r / np.linalg.norm(r) / abs(self.k)


_TINY = np.finfo(float).tiny


def _line(x):
    m = x.mean(axis=0)
    z = x - m
    d = np.linalg.svd(z, full_matrices=False)[2][0]
    if np.dot(d, x[-1] - x[0]) < 0:
        d = -d
    err = np.abs(z[:, 0] * d[1] - z[:, 1] * d[0]).max()
    return Primitive(0.0, m, d, err)


def _circle(x):
    """Algebraic circle fit: the least singular vector of [|z|^2, z, 1] (z: x centred and
    scaled); None when it degenerates to a line."""
    m = x.mean(axis=0)
    z = x - m
    s = max(float(np.abs(z).max()), _TINY)
    z /= s
    design = np.empty((len(z), 4))  # rows [|z|^2, z, 1]
    zx, zy = z[:, 0], z[:, 1]
    np.add(zx * zx, zy * zy, out=design[:, 0])  # (a sum of two: the same as along the short axis)
    design[:, 1:3], design[:, 3] = z, 1.0
    A, B, C, D = np.linalg.svd(design, full_matrices=len(z) < 4)[2][-1]  # 3 points: the null vector
    if abs(A) < 1e-12:
        return None
    c = -np.array([B, C]) / (2 * A)
    r2 = c @ c - D / A
    if r2 <= 0:
        return None
    r = np.sqrt(r2)
    err = np.abs(norm(z - c) - r).max() * s
    centre = m + c * s
    d = x - centre  # travel direction round the centre: the sum of the turns
    turn = (d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]).sum()
    return Primitive((1.0 if turn > 0 else -1.0) / (r * s), centre, None, err)


def _no_line(x, tol):
    """Whether surely no line is within tol of every point of x: the triangle of its
    first, middle and last points is wider than 2 tol (its least width, twice its area
    over its longest side; a line within tol of its corners holds it in a strip 2 tol
    wide), with a margin far above rounding.  (Most runs that arcs fit: their line
    fits need not be made.)"""
    (ax, ay), (bx, by), (cx, cy) = x[[0, len(x) // 2, -1]].tolist()
    twice_area = abs((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))
    side = max(math.hypot(bx - ax, by - ay), math.hypot(cx - ax, cy - ay), math.hypot(cx - bx, cy - by))
    return twice_area > 2 * tol * (1 + 1e-6) * side


def fit(x, tol, data=None):
    """The line through x if it is within tol, else the fitted circle if it is; else None.
    ``data``: mask of the points that are data (the others lie on chords between them):
    with two or more, only they are fitted."""
    if data is not None and not data.all() and data.sum() >= 2:
        x = x[data]
    if len(x) <= 2:
        return _line(x)
    if not _no_line(x, tol):
        line = _line(x)
        if line.error <= tol:
            return line
    circle = _circle(x)
    return circle if circle is not None and circle.error <= tol else None


class _Scatter:
    """Running sums of x, y, x^2, y^2, xy (x, y: coordinates from q[i]) along the points
    from q[i] on, over every point and over the data points only, made once for every
    run tried from q[i] and grown as the runs grow."""

    def __init__(self, q, i, data):
        self.q, self.i, self.data, self.w = q, i, data, 0

    def upto(self, w):
        """For (at least) the first w points: their x and y, the running sums (5, w), the
        running count of data points, the data points' offsets and the running sums over
        them."""
        if w > self.w:
            self.w = grown = min(max(w, 2 * self.w), len(self.q) - self.i)
            terms = np.empty((5, grown))  # by row: x, y, x^2, y^2, xy
            np.subtract(self.q[self.i:self.i + grown].T, self.q[self.i][:, None], out=terms[:2])
            self.x, self.y = terms[0].copy(), terms[1].copy()
            np.multiply(terms[:2], terms[:2], out=terms[2:4])
            np.multiply(self.x, self.y, out=terms[4])
            self.sums = np.cumsum(terms, axis=1)
            use = self.data[self.i:self.i + grown]
            self.count = np.cumsum(use)
            self.at = np.flatnonzero(use)
            self.data_sums = self.sums if len(self.at) == grown else np.cumsum(terms[:, self.at], axis=1)
        return self.x, self.y, self.sums, self.count, self.at, self.data_sums


def _fits(q, i, ends, tol, data, scatter=None):
    """Whether q[i..e] is within tol of one primitive, for each e of ``ends`` (as ``fit``,
    all ends at once, each answered on its own): a run's points are its data points when
    it holds two or more, else all of them; its line is the principal axis of their
    scatter (running sums of ``scatter``, a ``_Scatter`` from q[i]), its circle the least
    eigenvector of the scatter of their rows [|z|^2, z, 1] (z: the points centred and
    scaled, ``_circle``'s design)."""
    x, y, sums, count, at, data_sums = (scatter or _Scatter(q, i, data)).upto(int(ends.max()) - i + 1)
    last = ends - i
    held = count[last]  # data points per run
    if held.min() >= 2:  # (the usual) every run: its data points
        cnt, moments = held, data_sums[:, held - 1]
        cols = at[:held.max()]
        off = np.arange(len(cols))[None] >= held[:, None]  # (runs, points): the points outside each run
    else:
        own = held >= 2
        cnt, moments = np.where(own, held, last + 1), sums[:, last]
        moments[:, own] = data_sums[:, held[own] - 1]
        cols = np.arange(last.max() + 1)
        off = (cols[None] > last[:, None]) | (own[:, None] & ~data[i:i + len(cols)][None])
        cols = np.flatnonzero(~off.all(axis=0))
        off = off[:, cols]
    return _answers(cnt, moments, x[cols], y[cols], off, tol)


def _answers(cnt, moments, px, py, off, tol):
    """Whether each run's points (px, py where ``off`` is False, per row) are within tol of
    their line or, where not, of their circle (``_fits``); ``cnt``, ``moments``: their count
    and sums of x, y, x^2, y^2, xy."""
    def largest(v):  # per run (row), the largest of v (>= 0; a temporary, overwritten) over its points
        np.copyto(v, 0.0, where=off)
        return v.max(axis=1)

    col = lambda v: v[:, None]  # noqa: E731  a value per run, against its points
    sx, sy, sxx, syy, sxy = moments
    mx, my = sx / cnt, sy / cnt
    angle = 0.5 * np.arctan2(2 * (sxy - sx * my), (sxx - sx * mx) - (syy - sy * my))  # the principal axis
    zx, zy = px[None] - col(mx), py[None] - col(my)  # (runs, points): every point, each run's mean
    v = zx * col(np.sin(angle))  # (the temporaries computed in place)
    v -= zy * col(np.cos(angle))
    ok = (largest(np.abs(v, out=v)) <= tol) | (cnt <= 2)
    if ok.all():
        return ok
    rest = np.flatnonzero(~ok)  # the runs no line fits: only their circles
    if len(rest) < len(ok):
        zx, zy, off = zx[rest], zy[rest], off[rest]
    v = np.abs(zx)
    np.maximum(v, np.abs(zy), out=v)
    s = col(np.maximum(largest(v), _TINY))
    design = np.empty((len(rest), 4, zx.shape[1]))  # per run, by row: |z|^2, z, 1 (z = (x - mean) / s; 0 off the run)
    ex, ey = np.divide(zx, s, out=design[:, 1]), np.divide(zy, s, out=design[:, 2])
    np.copyto(ex, 0.0, where=off)
    np.copyto(ey, 0.0, where=off)
    np.add(ex * ex, ey * ey, out=design[:, 0])
    np.logical_not(off, out=design[:, 3], casting="unsafe")
    A, B, C, D = np.linalg.eigh(design @ design.transpose(0, 2, 1))[1][:, :, 0].T
    with np.errstate(divide="ignore", invalid="ignore"):
        cx, cy = -B / (2 * A), -C / (2 * A)
        r2 = cx * cx + cy * cy - D / A
        ex = ex - col(cx)
        ey = ey - col(cy)
        ex *= ex
        ey *= ey
        ex += ey
        np.sqrt(ex, out=ex)
        ex -= col(np.sqrt(r2))
        circle_err = largest(np.abs(ex, out=ex)) * s[:, 0]
    ok[rest] = (np.abs(A) >= 1e-12) & (r2 > 0) & (circle_err <= tol)
    return ok


_BATCH = 8  # candidate ends tested at once
_NEAR = 16  # galloping ends this close: the bisection's first round between them tested with the galloping batch


def _probes(good, bad):
    """The candidate ends of a bisection round between a good and a bad end
    (np.linspace(good, bad, _BATCH + 2)'s steps, as ints)."""
    width = (bad - good) / (_BATCH + 1)
    return sorted({int(h * width + good) for h in range(1, _BATCH + 1)} - {good, bad})


def _bracket(i, good, bad, data):
    """The ends first tested between a good and a bad end: the bisection's first round,
    or, where ``_data_answers`` will answer it, the bracket's data points it fits."""
    inner = np.flatnonzero(data[good + 1:bad + 1])
    if data[i:good + 1].sum() >= 2 and len(inner) <= _DATA_BRACKET:
        return (inner + (good + 1)).tolist()
    return _probes(good, bad)


def _longest(q, i, last, tol, data, guess=None):
    """Largest e <= last with q[i..e] within tol of one primitive: galloping, then
    bisection, each round on a batch of candidate ends.  ``guess``: a likely run
    length (the run before's): the first batch also tests the bisection's first round
    between the galloping ends round i + guess (or the data points ``_data_answers``
    fits there), which is then not asked again (every end's answer is its own, so the
    search goes as without)."""
    good, bad, step, batch = min(i + 1, last), None, 2, _BATCH
    scatter = _Scatter(q, i, data)
    known = {}  # end -> whether its run fits

    def tested(ends, ahead=(), cut=None):  # (ends past ``cut`` only when every one up to it fits)
        for part in ([e for e in ends if e <= cut], ends) if cut is not None else (ends,):
            todo = sorted(e for e in set(part).union(ahead) if e not in known)
            if todo:
                known.update(zip(todo, _fits(q, i, np.array(todo), tol, data, scatter).tolist()))
            if not all(known[e] for e in part):  # (the first that does not decides)
                return [known.get(e, False) for e in ends]
        return [known[e] for e in ends]

    while bad is None and good < last:  # (the ends as Python ints: lists this short are faster so)
        ends = sorted(e for e in {min(i + step * 2 ** b, last) for b in range(batch)} if e > good)
        ahead, cut = [], None
        if guess is not None and not known:  # the first round between the galloping ends round the guess
            bounds = [good] + ends
            at = next((h for h in range(1, len(bounds)) if bounds[h] > i + guess), None)
            if at is not None:  # (and between the neighbouring ends where they are close)
                for h in (at - 1, at, at + 1):
                    if 0 < h < len(bounds) and (h == at or bounds[h] - bounds[h - 1] <= _NEAR):
                        ahead += _bracket(i, bounds[h - 1], bounds[h], data)
                        cut = bounds[min(h + 1, len(bounds) - 1)]  # (one more: a run one end longer decided too)
        ok = tested(ends, ahead, cut)
        if all(ok):  # further on, three doublings a batch (never far past the run's end)
            good, step, batch = ends[-1], step * 2 ** batch, 3
        else:
            first = ok.index(False)
            bad = ends[first]
            good = ends[first - 1] if first else good
    ask, sparse = None, bad is not None and data[i:good + 1].sum() >= 2
    while bad is not None and bad - good > 1:
        if ask is None and sparse:
            ask = _data_answers(q, i, good, bad, tol, data, scatter, known)
        ends = _probes(good, bad)
        ok = tested(ends) if ask is None else ask(ends)
        first = ok.index(False) if not all(ok) else len(ends)
        good = ends[first - 1] if first else good
        bad = ends[first] if first < len(ends) else bad
    return good


_DATA_BRACKET = 24  # data points of a bisection bracket fitted at once


def _data_answers(q, i, good, bad, tol, data, scatter, known):
    """The bisection's answers for every end in (good, bad), from one batch, or None.
    Once the runs from q[i] hold two data points (q[i..good] does), only those are
    fitted: a run fits as its last data point's does (that at or before good: as good,
    within tol), so the data points of the bracket, when there are at most
    _DATA_BRACKET of them (fewer than its vertices where the polyline was refined),
    answer every end the rounds ask, the same rounds (the runs do not always fit less
    the longer they are, so which ends are asked decides where a run ends).  ``known``:
    the answers already found (the first batch's, ``_bracket``), not asked again."""
    inner = np.flatnonzero(data[good + 1:bad + 1]) + (good + 1)
    if len(inner) > _DATA_BRACKET:
        return None
    fits = {e: known[e] for e in inner.tolist() if e in known}
    todo = [e for e in inner.tolist() if e not in fits]
    if todo:
        fits.update(zip(todo, _fits(q, i, np.array(todo), tol, data, scatter).tolist()))
    at = np.arange(good, bad + 1)
    owner = np.maximum.accumulate(np.where(data[good:bad + 1], at, good))  # the data point at or before (or good)
    return lambda ends: [fits.get(int(owner[e - good]), True) for e in ends]


def free_runs(q, tol, data, limit=None, known=None):
    """Boundaries 0 = b0 < b1 < ... = len(q) - 1 of the fewest runs q[b_i .. b_{i+1}]
    each within tol of a line or circle (greedy farthest runs: optimal, since a part of
    a run fits too), with their primitives; None after ``limit`` runs.  ``data``: mask
    of the data points among q (the fits use those).  ``known``: (boundaries,
    primitives) of the first runs, already found; the greedy goes on from there."""
    last = len(q) - 1
    bounds, prims = ([0], []) if known is None else (list(known[0]), list(known[1]))
    while bounds[-1] < last:
        i = bounds[-1]
        e = _longest(q, i, last, tol, data, guess=bounds[-1] - bounds[-2] if len(bounds) > 1 else None)
        prims.append(fit(q[i:e + 1], tol, data[i:e + 1]) or _line(q[i:e + 1]))
        bounds.append(e)
        if limit is not None and len(prims) > limit:
            return None, None
    return np.array(bounds), prims


# half-widths of the witness triples, in tol of arc length (at 2 tol no middle point lies 2 tol
# off its chord, at 4 tol hardly one on a piece that turns less than 30 degrees there)
_SPANS = 2.0 ** np.arange(3, 9)
_STARTS = 16  # starting vertices tried round a closed lap
_STEPS = 4  # middle points per half-width
_WITNESS_BLOCK = 4096  # middle points whose witness triples are measured at once


def forced_changes(q, tol, closed):
    """A lower bound on the curvature sign changes of any curve within tol of the
    polyline q (a closed lap when ``closed``, q[-1] = q[0]) that follows it: triples
    (a, b, c) whose middle point lies so far to one side of the chord that every curve
    through their tol-discs turns that way in between (a witness), counted along q as
    the longest alternating sequence of witnesses that do not overlap (round a lap:
    from a few starts, each within one lap)."""
    n = len(q)
    if closed:  # two laps, each witness also shifted one lap on
        q = np.vstack([q[:-1], q])
    cum = vertex_arc_lengths(q)
    x, y = np.ascontiguousarray(q[:, 0]), np.ascontiguousarray(q[:, 1])  # (gathered by coordinate: faster)
    top = len(q)
    found = {1: ([], []), -1: ([], [])}  # per sign, the (start, end) of the witnesses, in order
    for span in _SPANS * tol:  # middles every 1/_STEPS of the half-width (every vertex where sparser)
        count = int(cum[-1] * _STEPS / span) + 1
        middles = np.arange(len(q)) if count >= len(q) else \
            np.minimum(np.searchsorted(cum, np.linspace(0, cum[-1], count)), len(q) - 1)
        for at in range(0, len(middles), _WITNESS_BLOCK):  # (in blocks: the temporaries stay in cache)
            b = middles[at:at + _WITNESS_BLOCK]
            a = np.searchsorted(cum, cum[b] - span, side="right") - 1
            c = np.searchsorted(cum, cum[b] + span, side="left")
            keep = (a >= 0) & (c < len(q))
            a, b, c = a[keep], b[keep], c[keep]
            ax, ay = x.take(a), y.take(a)
            Px, Py, Qx, Qy = x.take(c) - ax, y.take(c) - ay, x.take(b) - ax, y.take(b) - ay  # P = q[c] - q[a], Q = q[b] - q[a]
            det = Px * Qy - Py * Qx
            # b's foot on the chord inside it, and b farther from the chord than 2 tol over the cosine
            # of the largest tilt of a chord between the discs of a and c: then so is b's disc from it
            chord = np.sqrt(Px * Px + Py * Py)  # (norm(P))
            foot = Px * Qx + Py * Qy
            tilt = np.sqrt(np.clip(1 - (2 * tol / np.maximum(chord, 1e-300)) ** 2, 0, None))
            firm = (foot >= 0) & (foot <= chord * chord) & (np.abs(det) * tilt > 2 * tol * chord)
            for sign in (1, -1):
                w = firm & (np.sign(det) == sign)
                found[sign][0].append(a[w])
                found[sign][1].append(c[w])
    ends = {}
    for sign in (1, -1):  # per sign, the earliest end of a witness starting at or after each vertex
        wa, wc = (np.concatenate(v) for v in found[sign])
        e = np.full(top + 1, top)
        if len(wa):  # the least end per start (sorted by start, then by end)
            order = np.lexsort((wc, wa))
            wa, wc = wa[order], wc[order]
            first = np.flatnonzero(np.concatenate([[True], wa[1:] != wa[:-1]]))
            e[wa[first]] = wc[first]
        ends[sign] = np.minimum.accumulate(e[::-1])[::-1]
    best = 0
    for start in (np.linspace(0, n - 1, _STARTS, endpoint=False).astype(int) if closed else [0]):
        stop = start + n - 1 if closed else n - 1
        for sign in (1, -1):
            count, at = 0, start
            while ends[sign][at] <= stop:
                at, sign, count = int(ends[sign][at]), -sign, count + 1
            best = max(best, count - 1)
    return best + (best % 2) if closed else best


def sharpest_turn(q, tol, span=4.0):
    """Largest turn (radians) of the polyline q between its chords over ``span`` tol of
    arc length before and after a vertex (noise below tol tilts such chords little)."""
    cum = vertex_arc_lengths(q)
    a = np.searchsorted(cum, cum - span * tol, side="right") - 1
    c = np.searchsorted(cum, cum + span * tol, side="left")
    inner = (a >= 0) & (c < len(q))
    b = np.flatnonzero(inner)
    u, v = q[b] - q[a[inner]], q[c[inner]] - q[b]
    return float(np.abs(np.arctan2(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0], (u * v).sum(axis=1))).max(initial=0.0))
