"""Removal of redundant inflections of planar polylines within a tolerance (Wang & Wang,
Computational Geometry, §6.2.1; counting and the guards live in :mod:`geomspline.core.turns`).

The book describes §6.2.1 without specifying it; this module makes it concrete:

1. *Split* (peak and valley points): starting from the end points (a closed curve: two
   far-apart points of its convex hull) and the fixed points, every piece is split at its
   point farthest from the piece's chord, recursively, until every point lies within
   ``tol`` of its piece's chord.  The split points ("anchors") are never moved.
2. *Types*: the sign of the turn of the anchor polygon at each anchor (peak < 0, valley
   > 0).  A piece between equal types is rebuilt convex, a piece between a peak and a
   valley with one inflection; open ends take the type of their neighbour.
3. *Junctions*: at each anchor the quasi-tangent is the tangent of the circle through the
   anchor and its two neighbour anchors; each rebuilt piece leaves and enters its anchors
   between its chord and that tangent, so the turn at the anchor keeps the anchor's sign.
4. *Rebuild*: a piece whose polyline already has its target sign pattern is kept as it is.
   Otherwise its points move along the chord normal onto the least-squares cubic
   ``y = x (x - L) (c0 + c1 x)`` (in the chord frame), whose second derivative is linear,
   hence has at most one sign change: two linear constraints make it convex or give it one
   inflection of the right kind.  The chord itself (c = 0) satisfies every constraint, so
   shrinking c towards 0 enforces the tolerance and the junction slopes.  Abscissae
   that backtrack are first made increasing (their L-infinity isotonic fit, or, where
   that leaves a point no room across the chord, moves bounded by each point's room).
5. *Fallback*: a quasi-tangent pointing backwards from a piece's chord (neighbour
   anchors a spacing apart on noisy data) leaves the piece as it is; the rebuild is then
   also tried with such ends unconstrained, and the result with fewer inflections kept.

Hard guarantees do not rest on the construction: a final pass puts back, exactly, every
point that would leave the ``tol``-disc of its original, and then every point next to a
changed turn sign until the inflection count is no higher than the input's.
"""

import numpy as np

from .core.planar import cross, dot, perp, rotate, row_sums
from .core.turns import ZERO_TURN, count_inflections, guard, safe_tol, sign_changes, turn_signs, within_disc
from .core.validation import as_points, positive

__all__ = ["count_inflections", "remove_inflections", "fixed_indices"]


def fixed_indices(fixed, n):
    """``fixed`` as an array of distinct indices in [0, n); ``ValueError`` if out of range."""
    if np.asarray(fixed if fixed is not None else ()).dtype == bool:
        raise ValueError("fixed: expected integer point indices, got a boolean mask "
                         "(use np.flatnonzero(mask))")
    f = np.asarray(fixed if fixed is not None else (), dtype=object).reshape(-1)
    try:
        idx = np.array([int(i) for i in f], dtype=np.intp)
        if not all(int(i) == i for i in f):
            raise TypeError
    except (TypeError, ValueError):
        raise ValueError(f"fixed: expected integer point indices, got {fixed!r}") from None
    bad = (idx < -n) | (idx >= n)
    if bad.any():
        raise ValueError(f"fixed: index {int(idx[bad][0])} out of range for {n} points")
    return np.unique(np.mod(idx, n))


def remove_inflections(points, tol, *, closed=False, fixed=()):
    """Points with redundant inflections removed, each moved at most ``tol`` (§6.2.1).

    Parameters
    ----------
    points : array_like, shape (n, 2)
        The polyline's points, in order.
    tol : float
        Largest move of a point, > 0.
    closed : bool
        A closed polyline.
    fixed : sequence of int
        Indices of points that must not move.

    Returns
    -------
    ndarray, shape (n, 2)
        The moved points; never more inflections (:func:`count_inflections`) than the
        input.  A closed input whose last point repeats the first is returned without
        the repeat.

    Raises
    ------
    ValueError
        Bad points, ``tol`` or ``fixed``.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.linspace(0, 1, 41)
    >>> wavy = np.c_[x, x * (1 - x) + 0.002 * (-1.0) ** np.arange(41)]   # a zigzag on a parabola
    >>> count_inflections(wavy), count_inflections(remove_inflections(wavy, 0.005))
    (38, 0)
    """
    p = as_points(points, closed=closed)
    tol = positive(tol, "tol")
    fix = fixed_indices(fixed, len(p))
    return remove_redundant(p, tol, closed, fix)


def remove_redundant(p, tol, closed, fix):
    """``remove_inflections`` on checked input (points, tol and fixed indices)."""
    n = len(p)
    inner_tol = safe_tol(p, tol)
    if n < 3 or inner_tol <= 0:
        return p.copy()
    if closed:
        shift = int(np.argmax(np.hypot(*(p - p.mean(axis=0)).T)))
        q = np.roll(p, -shift, axis=0)
        q = np.vstack([q, q[:1]])
        far = int(np.argmax(np.hypot(*(q - q[0]).T)))
        start = np.concatenate([[0, far, n], np.mod(fix - shift, n)])
    else:
        q = p
        start = np.concatenate([[0, n - 1], fix])
    anchors = _split(q, np.unique(start), inner_tol)
    q_new, blocked = _rebuild(q, anchors, inner_tol, closed)
    tries = [q_new]
    if blocked:  # pieces left as they are for a backwards quasi-tangent: also without it
        tries.append(_rebuild(q, anchors, inner_tol, closed, free=True)[0])
    keep = np.zeros(n, dtype=bool)
    keep[fix] = True
    signs = turn_signs(p, closed)
    best = None
    for q_new in tries:  # the fewer inflections (the first on a tie)
        out = np.roll(q_new[:n], shift, axis=0) if closed else q_new
        out = within_disc(p, out, tol)
        out, s_out = guard(p, out, closed, sign_changes(signs, closed), keep, signs)
        count = sign_changes(s_out, closed)
        if best is None or count < best[0]:
            best = (count, out)
    return best[1]


def _chord_frame(q, a, b):
    """Unit chord u from q[a] to q[b], its left normal v and the chord length."""
    d = q[b] - q[a]
    length = np.hypot(d[:, 0], d[:, 1])
    u = d / np.where(length > 0, length, 1.0)[:, None]
    return u, perp(u), length


def _split(q, anchors, tol):
    """Anchor indices after recursive splitting at the points farthest from their chords.

    Each round looks only at the pieces the last round made (a piece that did not split
    never will) and splits each at the first of its points farthest from its chord."""
    qx, qy = np.ascontiguousarray(q[:, 0]), np.ascontiguousarray(q[:, 1])
    found = [anchors]
    a, b = anchors[:-1], anchors[1:]
    while True:
        count = b - a - 1
        a, b, count = a[count > 0], b[count > 0], count[count > 0]
        if len(a) == 0:
            break
        u, _, length = _chord_frame(q, a, b)
        if len(a) <= _FEW_PIECES:
            new, piece = _split_few(qx, qy, a, b, u, length, tol)
        else:
            new, piece = _split_many(qx, qy, a, count, u, length, tol)
        if len(new) == 0:
            break
        found.append(new)
        a, b = np.concatenate([a[piece], new]), np.concatenate([new, b[piece]])
    return np.sort(np.concatenate(found))


_FEW_PIECES = 48  # below this many pieces a round loops over them (slices, no gathers)


def _distances(rx, ry, ux, uy, degenerate):
    """Distances of points at (rx, ry) from a piece's start to its chord (direction
    (ux, uy)); to the start itself for a piece closing on itself."""
    dist = np.abs(ry * ux - rx * uy)
    if degenerate.any():
        dist[degenerate] = np.hypot(rx[degenerate], ry[degenerate])
    return dist


def _split_few(qx, qy, a, b, u, length, tol):
    """One round of ``_split`` piece by piece: (new anchors, their pieces)."""
    new, piece = [], []
    for m in range(len(a)):
        s, e = a[m], b[m]
        rx, ry = qx[s + 1:e] - qx[s], qy[s + 1:e] - qy[s]
        dist = _distances(rx, ry, u[m, 0], u[m, 1], np.full(len(rx), length[m] == 0))
        j = int(np.argmax(dist))  # the first of the farthest
        if dist[j] > tol:
            new.append(s + 1 + j)
            piece.append(m)
    return np.array(new, dtype=a.dtype), np.array(piece, dtype=np.intp)


def _split_many(qx, qy, a, count, u, length, tol):
    """One round of ``_split`` over all pieces at once: (new anchors, their pieces)."""
    start = np.cumsum(count) - count
    i = np.arange(int(count.sum())) + np.repeat(a + 1 - start, count)
    rx, ry = qx[i] - np.repeat(qx[a], count), qy[i] - np.repeat(qy[a], count)
    dist = _distances(rx, ry, np.repeat(u[:, 0], count), np.repeat(u[:, 1], count),
                      np.repeat(length == 0, count))
    top = np.maximum.reduceat(dist, start)
    hit = np.flatnonzero(dist == np.repeat(top, count))
    k = np.searchsorted(start, hit, side="right") - 1
    first = np.r_[True, k[1:] != k[:-1]]  # the first of the farthest
    hit, k = hit[first], k[first]
    far = top[k] > tol
    return i[hit[far]], k[far]


def _anchor_geometry(q, anchors, closed):
    """Turn sign and quasi-tangent (circle through three anchors) at every anchor."""
    m = len(anchors)
    tangents = np.zeros((m, 2))
    types = np.zeros(m, dtype=np.int8)
    if closed:
        ring = anchors[:-1]
        prev, cur, nxt = np.roll(ring, 1), ring, np.roll(ring, -1)
        sel = np.arange(m - 1)
    else:
        prev, cur, nxt = anchors[:-2], anchors[1:-1], anchors[2:]
        sel = np.arange(1, m - 1)
    if len(sel) == 0:
        return types, tangents
    a, c, b = q[prev], q[cur], q[nxt]
    d_in, d_out = c - a, b - c
    cr = cross(d_in, d_out)
    scale = np.hypot(*d_in.T) * np.hypot(*d_out.T)
    sign = np.where(np.abs(cr) <= ZERO_TURN * scale, 0, np.sign(cr))
    turn = np.arctan2(cr, dot(d_in, d_out))  # (``dot``: numpy's sum over rows of two is slow)
    ang_a = np.arctan2(np.abs(cross(c - a, b - a)), dot(c - a, b - a))
    ang_b = np.arctan2(np.abs(cross(c - b, a - b)), dot(c - b, a - b))
    total = ang_a + ang_b
    frac = np.where(total > 0, ang_b / np.where(total > 0, total, 1.0), 0.5)
    rot = turn * frac  # tangent-chord angle: the inscribed angle at the far anchor
    types[sel] = sign
    tangents[sel] = rotate(d_in / np.hypot(*d_in.T)[:, None], rot)
    if closed:
        types[-1], tangents[-1] = types[0], tangents[0]
    return types, tangents


def _leaf_sides(types, data_sign):
    """Required turn sign at the start and end of every piece (never 0)."""
    ts, te = types[:-1].astype(int), types[1:].astype(int)  # open ends have type 0
    s_start = np.where(ts != 0, ts, te)
    s_end = np.where(te != 0, te, ts)
    both_free = (s_start == 0) & (s_end == 0)
    s_start[both_free] = s_end[both_free] = data_sign[both_free]
    return s_start, s_end


def _rebuild(q, anchors, tol, closed, free=False):
    """Rebuild every piece between anchors whose sign pattern is not its target one.

    Returns the points and whether a piece was left as it is for a quasi-tangent
    pointing backwards from its chord; ``free``: such an end is left unconstrained (the
    turn at its anchor may then change sign: the caller compares the counts)."""
    m = len(anchors) - 1  # pieces
    a_idx, b_idx = anchors[:-1], anchors[1:]
    u, v, length = _chord_frame(q, a_idx, b_idx)
    types, qt = _anchor_geometry(q, anchors, closed)

    inner = np.ones(len(q), dtype=bool)
    inner[anchors] = False
    i = np.flatnonzero(inner)
    k = np.searchsorted(anchors, i) - 1
    rel = q[i] - q[a_idx[k]]
    x, y = dot(rel, u[k]), dot(rel, v[k])
    xi = x / np.where(length > 0, length, 1.0)[k]
    bump = np.bincount(k, weights=xi * (1 - xi) * y, minlength=m)
    s_start, s_end = _leaf_sides(types, np.where(bump > 0, -1, 1))

    # junction slope bounds in each piece's chord frame (the chord, slope 0, is feasible)
    con_start = np.ones(m, dtype=bool) if closed else np.arange(m) > 0
    con_end = np.ones(m, dtype=bool) if closed else np.arange(m) < m - 1
    ta, tb = qt[:-1], qt[1:]
    ta_u, tb_u = dot(ta, u), dot(tb, u)
    if free:
        con_start = con_start & (ta_u > 0)
        con_end = con_end & (tb_u > 0)
    usable = (length > 0) & (~con_start | (ta_u > 0)) & (~con_end | (tb_u > 0))
    blocked = bool(((length > 0) & ~usable).any())
    with np.errstate(divide="ignore", invalid="ignore"):
        slope_a = np.where(con_start & usable, dot(ta, v) / ta_u, 0.0)
        slope_b = np.where(con_end & usable, dot(tb, v) / tb_u, 0.0)
    slope_a = np.where(s_start * slope_a > 0, 0.0, slope_a)
    slope_b = np.where(s_end * slope_b < 0, 0.0, slope_b)
    piece = dict(length=length, s_start=s_start, s_end=s_end, con_start=con_start,
                 con_end=con_end, slope_a=slope_a, slope_b=slope_b)

    sg = turn_signs(q[:-1], True) if closed else turn_signs(q, False)
    inner_ok, start_ok, end_ok = _pattern_ok(sg[i], i - a_idx[k] - 1, k, x, y, piece)
    at = sg[np.mod(anchors, len(sg))].astype(int)  # actual turn at each anchor
    keep = _keep(inner_ok | ~usable, start_ok, end_ok, at, s_start, s_end, closed)
    redo = ~keep & usable
    sel = redo[k]
    if not sel.any():
        return q.copy(), blocked
    ids, kc = np.unique(k[sel], return_inverse=True)
    sub = {name: arr[ids] for name, arr in piece.items()}
    x_new, y_new, ok = _fit_cubic(x[sel], y[sel], kc, tol, sub)
    take = ok[kc]
    pts, kk = i[sel][take], k[sel][take]
    out = q.copy()
    out[pts] = q[a_idx[kk]] + x_new[take, None] * u[kk] + y_new[take, None] * v[kk]
    return out, blocked


def _keep(keep, start_ok, end_ok, at, s_start, s_end, closed):
    """Pieces that can stay as they are: right inner pattern, and at each anchor either
    both neighbours kept with an actual turn of the anchor's sign, or the kept one leaving
    (entering) between its chord and the quasi-tangent.  Iterated to a fixed point."""
    keep = keep.copy()
    m = len(keep)
    left = np.arange(m) - 1 if closed else np.arange(m - 1)  # piece before each junction
    right = left + 1
    left = np.mod(left, m)
    anchor_ok = (s_end[left] != s_start[right]) | (at[right] == 0) | (at[right] == s_end[left])
    while True:
        kl, kr = keep[left], keep[right]
        drop_l = kl & np.where(kr, ~anchor_ok, ~end_ok[left])
        drop_r = kr & np.where(kl, ~anchor_ok, ~start_ok[right])
        if not (drop_l.any() or drop_r.any()):
            return keep
        keep[left[drop_l]] = False
        keep[right[drop_r]] = False


def _pattern_ok(s_int, rank, k, x, y, piece):
    """Per piece: inner sign pattern right; first and last segment inside the quasi-tangents.

    ``s_int``: turn signs at the inner points, ``rank``: their position in the piece.
    """
    s_start, s_end, length = piece["s_start"], piece["s_end"], piece["length"]
    m = len(length)
    count = np.bincount(k, minlength=m)
    block = count + 2
    off = np.cumsum(block) - block
    seq = np.zeros(int(block.sum()), dtype=int)
    grp = np.repeat(np.arange(m), block)
    seq[off], seq[off + block - 1] = s_start, s_end
    seq[off[k] + 1 + rank] = s_int
    nz = seq != 0
    sq, gp = seq[nz], grp[nz]
    change = (sq[1:] != sq[:-1]) & (gp[1:] == gp[:-1])
    inner_ok = np.bincount(gp[1:][change], minlength=m) == (s_start != s_end)
    # first and last segment of each piece against the quasi-tangents (slope 0: chord)
    has = count > 0
    first = (np.cumsum(count) - count)[has]
    last = np.cumsum(count)[has] - 1
    m1, mk = np.zeros(m), np.zeros(m)
    good = (x[first] > 0) & (x[last] < length[has])
    with np.errstate(divide="ignore", invalid="ignore"):
        m1[has] = np.where(good, y[first] / x[first], np.nan)
        mk[has] = np.where(good, -y[last] / (length[has] - x[last]), np.nan)
    start_ok = ~piece["con_start"] | (s_start * (m1 - piece["slope_a"]) >= 0)
    end_ok = ~piece["con_end"] | (s_end * (piece["slope_b"] - mk) >= 0)
    return inner_ok, start_ok, end_ok


def _fit_cubic(x, y, k, tol, piece):
    """Constrained least-squares cubic of each piece, sampled at its points.

    ``k`` numbers the pieces 0..m-1 (non-decreasing).  Returns new x and y per point and a
    per-piece flag (False: no feasible rebuild, leave the piece as it is).
    """
    length, s_start, s_end = piece["length"], piece["s_start"], piece["s_end"]
    m = len(length)
    first = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    last = np.r_[first[1:] - 1, len(k) - 1]
    # abscissae must increase strictly inside (0, L); otherwise replace them by their
    # L-infinity isotonic fit, blended with uniform spacing, and spend part of the
    # tolerance on that move along the chord
    def increasing(xx):
        prev = np.r_[0.0, xx[:-1]]
        prev[first] = 0.0
        good = (xx > prev) & (xx < length[k])
        return np.bincount(k, weights=~good, minlength=m) == 0

    xs = x.copy()
    redo = ~increasing(x)[k]
    if redo.any():
        xs[redo] = _monotone(x[redo], k[redo], length, tol)
    def check(xs):
        dx = xs - x
        room = tol * tol - dx * dx
        radius = np.sqrt(np.maximum(room, 0.0))
        bad = (room < 0) | (np.abs(y) > radius)
        return radius, increasing(xs) & (np.bincount(k, weights=bad, minlength=m) == 0)

    radius, feasible = check(xs)
    if redo.any() and not feasible[k[redo]].all():  # abscissae moved within each point's box
        again = redo & ~feasible[k]
        xs_box = xs.copy()
        xs_box[again] = _boxed_monotone(x[again], y[again], k[again], length, tol)
        radius_box, feasible_box = check(xs_box)
        use = (~feasible & feasible_box)[k]
        xs[use], radius[use] = xs_box[use], radius_box[use]
        feasible = feasible | feasible_box

    xi = xs / length[k]
    phi = np.c_[xi * xi - xi, xi * xi * xi - xi * xi]  # y = c0 phi0 + c1 phi1: 0 at both ends
    mtx = np.empty((m, 2, 2))
    rhs = np.empty((m, 2))
    for r in range(2):
        rhs[:, r] = np.bincount(k, weights=phi[:, r] * y, minlength=m)
        for c in range(2):
            mtx[:, r, c] = np.bincount(k, weights=phi[:, r] * phi[:, c], minlength=m)
    a, b, d = mtx[:, 0, 0], mtx[:, 0, 1], mtx[:, 1, 1]
    det = a * d - b * b
    full = det > 1e-9 * a * d  # else (one inner point) a parabola, c1 = 0
    det = np.where(full, det, 1.0)
    inv = np.zeros((m, 2, 2))
    inv[:, 0, 0] = np.where(full, d / det, np.where(a > 0, 1.0 / np.where(a > 0, a, 1.0), 0.0))
    inv[:, 0, 1] = inv[:, 1, 0] = np.where(full, -b / det, 0.0)
    inv[:, 1, 1] = np.where(full, a / det, 0.0)
    c_ls = np.einsum("mij,mj->mi", inv, rhs)
    # y'' at x = 0 and at x = L is proportional to g . c: the wedge g_s.c >= 0, g_e.c >= 0
    g_s = s_start[:, None] * np.array([2.0, -2.0])
    g_e = s_end[:, None] * np.array([2.0, 4.0])
    slopes = dict(first=first, last=last, xs=xs, radius=radius, y=y, k=k, phi=phi)
    # the base: a strictly convex parabola (or a cubic with its inflection in the middle),
    # never the bare chord, so that no rebuilt turn is zero; it bends like the anchors'
    # circles (the quasi-tangents' slopes) or, with both ends free, like the data
    s_conv = s_start == s_end
    direction = np.where(s_conv[:, None], np.c_[s_start, np.zeros(m)], s_end[:, None] * np.array([-0.5, 1.0]))
    end_slope = np.where(s_conv, 1.0, 0.5)  # |y'| at both ends of c = direction, times L
    con_a, con_b = piece["con_start"], piece["con_end"]
    n_con = con_a.astype(float) + con_b
    mean_slope = (np.where(con_a, np.abs(piece["slope_a"]), 0.0)
                  + np.where(con_b, np.abs(piece["slope_b"]), 0.0)) / np.maximum(n_con, 1.0)
    c0_data = np.abs(c_ls[:, 0] + 0.5 * c_ls[:, 1])  # the cubic's mean bend
    h = np.where(n_con > 0, mean_slope * length / end_slope, c0_data)
    c_try = direction * np.nan_to_num(h)[:, None]
    base = c_try * (0.5 * _shrink(np.zeros((m, 2)), c_try, piece, slopes))[:, None]
    # least squares over the wedge shifted to the base: the base, the unconstrained
    # optimum, and the optimum on each edge
    cands = [c_ls, base]
    for g in (g_s, g_e):  # least-squares point on each edge of the shifted wedge
        ig = np.einsum("mij,mj->mi", inv, g)
        gig = (g * ig).sum(1)
        step = (g * (c_ls - base)).sum(1) / np.where(gig > 0, gig, 1.0)
        cands.append(np.where((gig > 0)[:, None], c_ls - ig * step[:, None], base))

    best_val = np.full(m, np.inf)
    best_c = np.zeros((m, 2))
    for c in cands:
        slack = 1e-12 * (np.abs(c).sum(1) + np.abs(base).sum(1))
        in_wedge = ((g_s * (c - base)).sum(1) >= -slack) & ((g_e * (c - base)).sum(1) >= -slack)
        # shrink c towards the base (which meets every constraint)
        lam = _shrink(base, c, piece, slopes)
        cl = base + (c - base) * lam[:, None]
        val = np.einsum("mi,mij,mj->m", cl, mtx, cl) - 2 * (cl * rhs).sum(1)
        better = in_wedge & (val < best_val)
        best_val[better] = val[better]
        best_c[better] = cl[better]
    return xs, (phi * best_c[k]).sum(1), feasible


def _shrink(base, c, piece, d):
    """Per piece the largest lam in [0, 1] for which base + lam (c - base) keeps every point
    in its tolerance box and the first and last segments inside the quasi-tangents
    (``base`` must meet both)."""
    k, phi, y, radius, xs = d["k"], d["phi"], d["y"], d["radius"], d["xs"]
    first, last = d["first"], d["last"]
    length, s_start, s_end = piece["length"], piece["s_start"], piece["s_end"]
    fb = row_sums(phi * base[k])
    df = row_sums(phi * (c - base)[k])
    with np.errstate(divide="ignore", invalid="ignore"):
        lim = np.where(df > 0, (y + radius - fb) / df, np.where(df < 0, (y - radius - fb) / df, np.inf))
        # junction slopes s_start (f1/x1 - slope_a) >= 0, s_end (slope_b - mk) >= 0
        g1 = s_start * df[first] / xs[first]
        g2 = s_end * df[last] / (length - xs[last])
        h1 = s_start * (piece["slope_a"] - fb[first] / xs[first])
        h2 = -s_end * (piece["slope_b"] + fb[last] / (length - xs[last]))
        b1 = np.where(piece["con_start"] & (g1 < h1), h1 / g1, np.inf)
        b2 = np.where(piece["con_end"] & (g2 < h2), h2 / g2, np.inf)
    lam = np.minimum(np.minimum.reduceat(lim, first), np.minimum(b1, b2))
    return np.clip(np.nan_to_num(lam, nan=0.0), 0.0, 1.0)


def _boxed_monotone(x, y, k, length, tol):
    """Strictly increasing abscissae in (0, L) per piece (pieces ``k`` sorted), each moved
    along the chord by at most 0.9 of what its distance ``|y|`` to the chord leaves of
    ``tol``: the mean of the lowest and the highest such sequence (NaN if none)."""
    first = np.r_[True, k[1:] != k[:-1]]
    rank = np.arange(len(k)) - np.flatnonzero(first)[np.cumsum(first) - 1]
    count = np.bincount(k)[k]
    L = length[k]
    step = 1e-6 * L / (count + 1.0)  # strictness: sequences x - step * rank non-decreasing
    reach = 0.9 * np.sqrt(np.maximum(tol * tol - y * y, 0.0))
    lo = np.maximum(x - reach, step * (rank + 1)) - step * rank
    hi = np.minimum(x + reach, L - step * (count - rank)) - step * rank
    off = 4.0 * (np.max(L) + np.max(np.abs(x)) + tol) * k  # keeps pieces apart in the scans
    low = np.maximum.accumulate(lo + off) - off
    high = np.minimum.accumulate((hi + off)[::-1])[::-1] - off
    xs = 0.5 * (low + high) + step * rank
    return np.where(low <= high, xs, np.nan)


def _monotone(x, k, length, tol):
    """Strictly increasing abscissae in (0, L) per piece near ``x`` (pieces ``k`` sorted).

    The L-infinity isotonic fit (cummax + reverse cummin) / 2 of 0, x..., L moves each
    value by half the largest backtrack; a 5 % of ``tol`` blend with uniform spacing makes
    it strict.
    """
    first = np.r_[True, k[1:] != k[:-1]]
    rank = np.arange(len(k)) - np.flatnonzero(first)[np.cumsum(first) - 1]
    count = np.bincount(k)[k]
    L = length[k]
    xi = np.clip(x / L, -1.0, 2.0) + 4.0 * k  # offsets keep pieces apart in the scans
    lo = np.clip(np.maximum.accumulate(xi) - 4.0 * k, 0.0, 1.0)
    hi = np.clip(np.minimum.accumulate(xi[::-1])[::-1] - 4.0 * k, 0.0, 1.0)
    w = np.minimum(0.5, 0.05 * tol / L)
    return L * ((1.0 - w) * 0.5 * (lo + hi) + w * (rank + 1.0) / (count + 1.0))
