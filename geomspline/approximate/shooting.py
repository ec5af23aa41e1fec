"""Least squares of a G1 chain of lines and arcs by multiple shooting.

Every segment has its own state - start point ``a``, heading ``phi``, curvature ``k``
and log length - and the chain's joints are equality constraints (the end of each
segment is the start of the next, position and heading; an open chain ends on its end
point, a closed one on its own start).  A vertex's residual is its signed distance to
the circle of its segment, so it depends on that segment's state alone; a joint
couples two neighbours.  Unlike the single shooting of the intrinsic form (one heading
at the start, every later segment swung by every earlier parameter), the problem is
then nearly linear near a fit that follows the points, and a Gauss-Newton step with
the constraints linearised (an SQP step, Levenberg-Marquardt damped) converges in a
handful of iterations.  Derivatives are analytic.
"""

import functools

import numpy as np
from scipy.linalg import lapack, solve_banded

__all__ = ["VARS", "residuals", "solve"]

VARS = 5  # per segment: ax, ay, phi, k, log L
_SERIES = 1e-3  # |k L| below which the arc's offsets are expanded in series
_STEPS = 30  # Gauss-Newton iterations at most
FTOL = 1e-5  # relative decrease of the merit below which the fit has converged
_HOPE = (6, 5, 3.0, 4.0)  # from this step on, a least-squares fit whose worst residual, falling at its
# rate over the last 5 steps taken to the step cap, would still be 3 tol is given up (the caller cuts it
# anyway); one now over 4 tol (the caller's corner) only when it would still be over 8
_GAP = 1e-13  # joint gap (extent 1) below which the constraints hold
_BANDED_KKT = (8, 2)  # closed / open chains of more segments solve their steps as band matrices (faster)
_BANDED = (12, 2)  # ... and restore their joints so (the dense least change is faster up to here)
_METRIC = 24  # chains of more segments restore their joints in the fit's metric (``_restore``),
# in at most _PROJECTIONS steps; shorter ones by the least change, to which the fit's corner and
# hopeless tests (``polish``) are fitted, until their worst residual is within _NEAR tol: from there
# the least change crawls too (a fit of too few segments to certify took its 30 steps, its merit
# falling ~0.3 % a step, a third of its steps refused), the metric converges in a dozen
_NEAR = 1.5
_PROJECTIONS = 4
_PADDED = 4  # ``_normal`` pads the segments' points to the longest's when that at most so many times them
_RESIDUAL_BLOCK = 4096  # points whose residuals ``residuals`` measures at once (the temporaries stay in cache)
MU = 1e-6  # damping of a solve's first step, by default
# constants as 0-d arrays (so is tol inside ``solve``): numpy takes a Python float operand
# about a microsecond slower than an array one, and these run on arrays of a few dozen
_ONE, _TWO, _SMALL, _LONGEST, _FLOOR, _ROOM = (np.array(v) for v in (1.0, 2.0, _SERIES, 50.0, 1e-30, 1e-12))


def _offsets(z, L):
    """For arcs of length L turning z = kL: rows sin(z)/k and its derivatives in k and
    in L (cos z), then (1 - cos z)/k and its derivatives (sin z): (6, m)."""
    out = np.empty((6, len(z)))
    c, s = np.cos(z, out=out[2]), np.sin(z, out=out[5])
    small = np.abs(z) < _SMALL
    some = np.count_nonzero(small) > 0
    zs = np.where(small, 1.0, z) if some else z  # no division by 0 (the series' there)
    z2 = zs * zs
    S, Q = s / zs, (_ONE - c) / zs
    dS, dQ = (zs * c - s) / z2, (zs * s - _ONE + c) / z2
    if some:
        w = z[small]
        w2 = w * w
        S[small], Q[small] = 1 - w2 / 6, w / 2 - w * w2 / 24
        dS[small], dQ[small] = -w / 3 + w * w2 / 30, 0.5 - w2 / 8
    L2 = L * L
    np.multiply(L, S, out=out[0])
    np.multiply(L2, dS, out=out[1])
    np.multiply(L, Q, out=out[3])
    np.multiply(L2, dQ, out=out[4])
    return out


def _points(z, pts, seg, tol, power, lazy=False):
    """Residuals (signed distances in tolerances, to ``power``) of the points and their
    derivatives in (ax, ay, phi, k) of their segments: (N,), (N, 4) (``lazy``: a function
    giving them, for a trial step that may be refused)."""
    per = np.empty((5, len(z)))  # ax, ay, k, cos phi, sin phi of each segment (one sine and cosine each)
    per[0], per[1], per[2] = z[:, 0], z[:, 1], z[:, 3]
    per[3], per[4] = np.cos(z[:, 2]), np.sin(z[:, 2])
    ax, ay, k, tx, ty = per.take(seg, axis=1)
    dx, dy = pts[:, 0] - ax, pts[:, 1] - ay
    u = dx * tx + dy * ty
    v = dy * tx - dx * ty
    uv = u * u + v * v
    g = k * uv - (v + v)  # (doubled by adding: the same, and faster than by a Python 2)
    e = k * g + _ONE
    D = np.sqrt(np.maximum(e, _FLOOR))
    D1 = D + _ONE
    f = g / D1  # as planar.circle_offset (but within 1e-15 of a circle's centre)
    r = f / tol
    if power != 1:
        w = power * np.abs(r) ** (power - 1)
        r = r * w / power

    def gradient():
        D2 = D + D
        fg = (D1 - g * k / D2) / (D1 * D1)
        fu, fv = (fg + fg) * k * u, fg * ((k + k) * v - _TWO)
        grad = np.empty((4, len(u)))  # by variable, contiguous; returned transposed
        grad[0] = fv * ty - fu * tx
        grad[1] = -(fu * ty + fv * tx)
        grad[2] = fu * v - fv * u
        grad[3] = fg * uv - g * g / (D2 * D1 * D1)
        grad /= tol
        if power != 1:
            grad *= w
        return grad.T

    return r, (gradient if lazy else gradient())


def residuals(z, pts, seg, tol):
    """Signed distances of the points from the circles of their segments, in tolerances
    (in blocks of _RESIDUAL_BLOCK points, each point's its own; without the derivatives)."""
    if len(pts) <= _RESIDUAL_BLOCK:
        return _points(z, pts, seg, tol, 1, lazy=True)[0]
    tol = np.array(tol, dtype=float)  # (0-d: see _ONE)
    return np.concatenate([_points(z, pts[b:b + _RESIDUAL_BLOCK], seg[b:b + _RESIDUAL_BLOCK], tol, 1, lazy=True)[0]
                           for b in range(0, len(pts), _RESIDUAL_BLOCK)])


@functools.lru_cache(maxsize=64)
def _joint_pattern(m, closed):
    """Where the joints' Jacobian entries go in the flat Jacobian, in the order
    ``_joints`` lists their values (per (row in the joint, variable) of each segment's
    own state, then the next segment's start, position and heading, for the joints
    that meet one), which of them are kept, the next segment of each, and the shape."""
    i = np.arange(m)
    joined = i if closed else i[:-1]
    nxt = (joined + 1) % m
    rows = [3 * i + r for r, _ in _OWN] + [3 * joined + r for r in range(3)]
    cols = [VARS * i + v for _, v in _OWN] + [VARS * nxt + v for v in range(3)]
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    shape = (3 * m if closed else 3 * m - 1, VARS * m)
    keep = rows < shape[0]  # an open chain's end heading is free
    return rows[keep] * shape[1] + cols[keep], keep, np.roll(i, -1), shape


_OWN = ((0, 0), (1, 1), (0, 2), (1, 2), (0, 3), (1, 3), (0, 4), (1, 4), (2, 2), (2, 3), (2, 4))


def _joints(z, closed, end, turns, tol, lazy=False):
    """Joint constraints (positions in tolerances, headings) and their Jacobian's
    entries (at ``_joint_pattern``'s places of the dense matrix; ``lazy``: a function
    giving them): per segment, its end minus the next start (an open chain's last:
    minus its end point) and its end heading minus the next (a closed lap's last:
    less its turns)."""
    m = len(z)
    flat, keep, nxt, shape = _joint_pattern(m, closed)
    phi, k, L = z[:, 2], z[:, 3], np.exp(np.minimum(z[:, 4], _LONGEST))
    kL = k * L
    O = _offsets(kL, L)
    tx, ty = np.cos(phi), np.sin(phi)
    P, Q, U, V = tx * O[0], ty * O[3], ty * O[0], tx * O[3]  # the end's offset, turned by phi
    ahead = z.take(nxt, axis=0)
    c = np.empty((m, 3))
    gx, gy = c[:, 0], c[:, 1]
    np.add(z[:, 0], P, out=gx)
    gx -= Q
    np.add(z[:, 1], U, out=gy)
    gy += V
    if closed:
        gx -= ahead[:, 0]
        gy -= ahead[:, 1]
    else:
        gx[:-1] -= ahead[:-1, 0]
        gy[:-1] -= ahead[:-1, 1]
        gx[-1] -= end[0]
        gy[-1] -= end[1]
    gx /= tol
    gy /= tol
    np.add(phi, kL, out=c[:, 2])
    c[:, 2] -= ahead[:, 2]
    c[-1, 2] -= 2 * np.pi * turns

    def jacobian():
        R, I = O[1:3], O[4:]  # the offset's derivatives in k and L, turned by phi (rows)
        X, Y = tx * R - ty * I, ty * R + tx * I
        vals = np.empty((14, m))
        vals[0:2] = 1.0
        np.negative(U + V, out=vals[2])
        np.subtract(P, Q, out=vals[3])
        vals[4], vals[5] = X[0], Y[0]
        np.multiply(X[1], L, out=vals[6])
        np.multiply(Y[1], L, out=vals[7])
        vals[:8] /= tol
        vals[8], vals[9], vals[10] = 1.0, L, kL
        vals[11:13], vals[13] = -1 / tol, -1.0
        if closed:  # every joint meets the next start: all kept, in order
            return vals.reshape(-1)
        return np.concatenate([vals[:11].ravel(), vals[11:, :m - 1].ravel()])[keep]

    return (c.reshape(-1) if closed else c.reshape(-1)[:shape[0]]), (jacobian if lazy else jacobian())


def _spans(seg, m):
    """The (segment, first, end) of each non-empty run of ``seg`` (sorted)."""
    ends = np.cumsum(np.bincount(seg, minlength=m))
    starts = np.concatenate([[0], ends[:-1]])
    return [(i, a, b) for i, (a, b) in enumerate(zip(starts.tolist(), ends.tolist())) if b > a]


def _packing(seg, m):
    """How ``_normal`` lays out the points (sorted by segment ``seg``): the ``_spans``, the
    most points of one, and when padding (all blocks in one product, each segment's rows
    padded with zeros to the most: at most _PADDED times the points), each point's row in
    the padded stack, else None."""
    spans = _spans(seg, m)
    top = max(b - a for _, a, b in spans)
    if m * top > _PADDED * len(seg):
        return spans, top, None
    start = np.zeros(m, dtype=np.intp)
    start[[i for i, _, _ in spans]] = [a for _, a, _ in spans]
    return spans, top, seg * top + np.arange(len(seg)) - start[seg]


def _normal(grad, r, seg, m, packing=None):
    """J^T J and J^T r of the points' residuals (sorted by segment ``seg``; ``packing``:
    its ``_packing``, when known): J^T J is block diagonal, one (ax, ay, phi, k) block per
    segment (m, 4, 4)."""
    spans, top, rows = _packing(seg, m) if packing is None else packing
    x = np.empty((len(r), 5))
    x[:, :4], x[:, 4] = grad, r
    if rows is not None:
        padded = np.zeros((m, top, 5))
        padded.reshape(-1, 5)[rows] = x
        out = np.matmul(padded.transpose(0, 2, 1), padded)
    else:
        out = np.zeros((m, 5, 5))
        for i, a, b in spans:
            w = x[a:b]
            np.matmul(w.T, w, out=out[i])
    g = np.zeros((m, VARS))
    g[:, :4] = out[:, :4, 4]
    return out[:, :4, :4], g.ravel()


def _diagonal(blocks):
    """The diagonal of J^T J (VARS m,) from its blocks."""
    d = np.zeros((len(blocks), VARS))
    d[:, :4] = np.diagonal(blocks, axis1=1, axis2=2)
    return d.ravel()


def _restore(z, idx, lo, hi, closed, end, turns, tol, free, bounded=True, H=None, mu=0.0, prep=None):
    """z (flat) moved back onto the joints (the free variables ``idx``, clipped to [lo, hi]
    when ``bounded``): the second-order correction that keeps the merit from refusing good
    steps.  ``H`` None: to first order, the least change; else (the blocks of J^T J, damped
    by ``mu`` as in the step) up to _PROJECTIONS Newton steps onto the joints, each the
    change that least raises the residuals (the step's own system, the gaps on the right):
    in a long chain the least change of a good step often raises the residuals more than
    the step lowered them, and the fit crawls.  ``prep``: the step's ``_kkt`` systems' parts
    of (H, mu), kept by the free variables.  Returns z and, when the joints were last measured
    at z (they held), their ``_joints``, else None."""
    m = len(z) // VARS
    if H is not None:
        z = z.copy()
        rhs = np.zeros(len(idx) + (3 * m if closed else 3 * m - 1))  # (the gaps on the right, no step's)
        for _ in range(_PROJECTIONS):
            c, G = _joints(z.reshape(-1, VARS), closed, end, turns, tol)
            if np.abs(c).max() * tol <= _GAP:
                return z, (c, G)
            np.negative(c, out=rhs[len(idx):])
            z[idx] += _kkt(H, mu, G, idx, rhs, m, closed, free, prep)[:len(idx)]
            if bounded:
                np.clip(z, lo, hi, out=z)
        return z, None
    c, G = _joints(z.reshape(-1, VARS), closed, end, turns, tol)
    if m > _BANDED[not closed]:  # the least change: [[I, G^T], [G, 0]] (dz, y) = (0, -c)
        sol = _banded_kkt(None, 0.0, G, idx, np.concatenate([np.zeros(len(idx)), -c]), m, closed, free)
        if sol is None:
            return z, None
        step = -sol[:len(idx)]
    else:
        plan = _dense_plan(m, closed, free)
        Gt = np.zeros((len(idx), plan["shape"][0] - len(idx)))
        Gt.flat[plan["gt_at_t"]] = G[plan["gsel"]]
        Gf = Gt.T  # the joints' Jacobian's free columns (Fortran order, as a column selection makes it)
        y, info = lapack.dgesv(Gf @ Gf.T, c)[2:]
        if info:
            return z, None
        step = Gf.T @ y
    z = z.copy()
    z[idx] -= step
    return (np.clip(z, lo, hi, out=z) if bounded else z), None


def _kkt(H, mu, G, idx, rhs, m, closed, free, prep=None):
    """The damped Gauss-Newton step with the linearised joints over the free variables
    ``idx``: the solution of [[Hf + mu diag(Hf), Gf^T], [Gf, 0]] x = rhs (``_banded_kkt``;
    short closed chains, or a singular band: dense LU).  ``prep``: a dict for the parts of
    the band made of (H, mu) alone, kept by ``free`` for the next system of the same (H, mu)."""
    if m > _BANDED_KKT[not closed]:
        sol = _banded_kkt(H, mu, G, idx, rhs, m, closed, free, prep)
        if sol is not None:
            return sol
    plan = _dense_plan(m, closed, free)

    def system():  # in Fortran order, as LAPACK takes it (no copy)
        Kt = np.zeros(plan["shape"])
        Kt.flat[plan["h_at_t"]] = H.reshape(-1)[plan["hsel"]]
        Kt.flat[plan["diag"]] += mu * np.maximum(_diagonal(H)[idx], 1e-12)
        g = G[plan["gsel"]]
        Kt.flat[plan["g_at"]], Kt.flat[plan["gt_at"]] = g, g
        return Kt.T

    sol, info = lapack.dgesv(system(), rhs, overwrite_a=1)[2:]
    return np.linalg.lstsq(system(), rhs, rcond=None)[0] if info else sol


@functools.lru_cache(maxsize=64)
def _dense_plan(m, closed, free):
    """Where ``_kkt``'s dense system [[Hf, Gf^T], [Gf, 0]] (free variables first, then
    the joints) takes the entries of the (m, 4, 4) blocks of J^T J and of the joints'
    Jacobian, for chains of m segments with the free variables ``free`` (bytes);
    ``h_at_t``: in its transpose, ``gt_at_t``: in Gf^T alone."""
    idx = np.flatnonzero(np.frombuffer(free, dtype=bool))
    nf = len(idx)
    at = np.full(VARS * m, -1)
    at[idx] = np.arange(nf)
    i, a, b = np.meshgrid(np.arange(m), np.arange(4), np.arange(4), indexing="ij")
    hr, hc = at[(VARS * i + a).ravel()], at[(VARS * i + b).ravel()]
    hk = (hr >= 0) & (hc >= 0)
    flat, _, _, shape = _joint_pattern(m, closed)
    gr, gc = np.divmod(flat, shape[1])
    gk = at[gc] >= 0
    size = nf + shape[0]
    return dict(shape=(size, size), hsel=np.flatnonzero(hk),
                diag=np.arange(nf) * (size + 1), gsel=np.flatnonzero(gk),
                h_at_t=hc[hk] * size + hr[hk], gt_at=at[gc[gk]] * size + nf + gr[gk],
                g_at=(nf + gr[gk]) * size + at[gc[gk]], gt_at_t=at[gc[gk]] * shape[0] + gr[gk])


@functools.lru_cache(maxsize=64)
def _band_plan(m, closed, free):
    """Where ``_banded_kkt`` puts each matrix entry, for chains of m segments with the
    free variables ``free`` (bytes of a mask): the unknowns in chain order - each
    segment's free variables, then its joint's rows - make a band matrix, but for a
    closed lap's first position and heading, which its last joint meets too: those
    are the border, eliminated by their Schur complement."""
    idx = np.flatnonzero(np.frombuffer(free, dtype=bool))
    nf = len(idx)
    at = np.full(VARS * m, -1)
    at[idx] = np.arange(nf)
    i, a, b = np.meshgrid(np.arange(m), np.arange(4), np.arange(4), indexing="ij")
    hr, hc = (VARS * i + a).ravel(), (VARS * i + b).ravel()  # the points' (ax, ay, phi, k) blocks
    flat, _, _, shape = _joint_pattern(m, closed)
    gr, gc = np.divmod(flat, shape[1])
    hk, gk = (at[hr] >= 0) & (at[hc] >= 0), at[gc] >= 0
    hsel = np.flatnonzero(hk)  # = 16 i + 4 a + b: the entries of the (m, 4, 4) blocks used
    hr, hc, gr, gc = hr[hk], hc[hk], gr[gk], gc[gk]
    nc = shape[0]
    key = np.concatenate([8 * (idx // VARS) + idx % VARS, 8 * (np.arange(nc) // 3) + 5 + np.arange(nc) % 3])
    border = np.flatnonzero(idx < 3) if closed else np.zeros(0, dtype=np.intp)
    key[border] = -1
    order = np.argsort(key, kind="stable")
    nb, n = len(border), nf + nc - len(border)
    place = np.empty(nf + nc, dtype=np.intp)
    place[order] = np.arange(nf + nc) - nb  # the border at -nb..-1
    rows = np.concatenate([place[at[hr]], place[nf + gr], place[at[gc]], place[:nf]])
    cols = np.concatenate([place[at[hc]], place[at[gc]], place[nf + gr], place[:nf]])
    inner = (rows >= 0) & (cols >= 0)
    w = int(np.abs(rows[inner] - cols[inner]).max(initial=0))
    band = cols[inner] * (3 * w + 1) + 2 * w + rows[inner] - cols[inner]  # LAPACK's band storage (Fortran
    # order, as it takes it: no copy), w rows of room
    side = (rows >= 0) & (cols < 0)
    both = (rows < 0) & (cols < 0)
    size = (3 * w + 1) * n  # the band, then the border's columns E (n, nb) and corner D (nb, nb), in one sum
    at = np.concatenate([band, size + rows[side] * nb + cols[side] + nb, size + n * nb + (rows[both] + nb) * nb
                         + cols[both] + nb])
    blocks = idx % VARS < 4  # the free variables with a diagonal in the (m, 4, 4) blocks (log L has none: 0)
    take = np.concatenate([np.flatnonzero(inner), np.flatnonzero(side), np.flatnonzero(both)])
    gsel = np.flatnonzero(gk)
    nh, ng = len(hsel), len(gsel)
    joint = (take >= nh) & (take < nh + 2 * ng)  # the entries of the joints' Jacobian (twice: G, G^T)
    gat, rest = at[joint], at[~joint]
    alone = len(np.unique(gat)) == len(gat) and not np.isin(gat, rest).any()  # each G entry alone where it goes
    src = take[~joint]  # the other entries, in the order summed: of H (< nh) and of the damped diagonal
    return dict(hsel=hsel, gsel=gsel, w=w, n=n, nb=nb, order=order, out=place + nb, at=at, take=take,
                size=size, diag=16 * (idx[blocks] // VARS) + 5 * (idx[blocks] % VARS), blocks=blocks,
                alone=alone, gat=gat, gtake=gsel[(take[joint] - nh) % ng], rest=rest,
                rtake=np.where(src < nh, src, src - 2 * ng))


def _held(H, mu, plan, nf):
    """The values of H's entries, then of the damped diagonal, as ``_band_plan`` lists them."""
    nh = len(plan["hsel"])
    vals = np.empty(nh + nf)
    if H is None:
        vals[:nh], vals[nh:] = 0.0, 1.0
    else:
        flat = H.reshape(-1)
        vals[:nh] = flat[plan["hsel"]]
        diag = np.zeros(nf)  # (as _diagonal(H)[idx])
        diag[plan["blocks"]] = flat[plan["diag"]]
        vals[nh:] = mu * np.maximum(diag, _ROOM)
    return vals


def _banded_kkt(H, mu, G, idx, rhs, m, closed, free, prep=None):
    """``_kkt``'s system solved as a band matrix (LAPACK gbsv, ``_band_plan``); H (the
    blocks of J^T J) None: the identity, undamped.  None when singular.  ``prep``: as
    ``_kkt``'s (the sum of H's and the diagonal's entries made once for every G: where each
    entry of G goes alone, its sum is 0 + G's, so the band is the same, bit for bit)."""
    plan = _band_plan(m, closed, free)
    w, n, nb, size = plan["w"], plan["n"], plan["nb"], plan["size"]
    total = size + n * nb + nb * nb
    if plan["alone"]:
        held = None if prep is None else prep.get(free)
        if held is None:
            held = np.bincount(plan["rest"], _held(H, mu, plan, len(idx))[plan["rtake"]], total)
            if prep is not None:
                prep[free] = held
        every = held.copy()
        every[plan["gat"]] = G[plan["gtake"]]  # (held is 0 there)
    else:
        nh, ng = len(plan["hsel"]), len(plan["gsel"])
        g = G[plan["gsel"]]
        vals = np.empty(nh + 2 * ng + len(idx))
        held = _held(H, mu, plan, len(idx))
        vals[:nh], vals[nh + 2 * ng:] = held[:nh], held[nh:]
        vals[nh:nh + ng], vals[nh + ng:nh + 2 * ng] = g, g
        every = np.bincount(plan["at"], vals[plan["take"]], total)
    ab = every[:size].reshape(n, -1).T
    b = rhs[plan["order"]]
    B = np.empty((1 + nb, n)).T  # (Fortran order)
    B[:, 0] = b[nb:]
    if nb:
        E = every[size:size + n * nb].reshape(n, nb)
        D = every[size + n * nb:].reshape(nb, nb)
        B[:, 1:] = E
    *_, Y, info = lapack.dgbsv(w, w, ab, B, overwrite_ab=1, overwrite_b=1)
    if info or not np.isfinite(Y.T).all():  # (Y.T: C order, checked faster)
        return None
    if not nb:
        return Y[plan["out"], 0]
    xb, info = lapack.dgesv(D - np.dot(E.T, Y[:, 1:]), b[:nb] - np.dot(E.T, Y[:, 0]))[2:]
    if info:
        return None
    x = np.empty(n + nb)
    x[:nb] = xb
    np.subtract(Y[:, 0], np.dot(Y[:, 1:], xb), out=x[nb:])
    return x[plan["out"]]


def _hopeless(worst, now, it, limit=None):
    """Whether the fit, at iteration ``it`` with worst residual ``now`` (``worst``: the
    (iteration, worst residual) of the steps taken before, appended to), cannot come near
    tol (within ``limit`` tol, default _HOPE's) by the step cap."""
    worst.append((it, now))
    first, back, default, far = _HOPE
    limit = default if limit is None else limit
    if it < first or len(worst) <= back or now <= limit:
        return False
    then, before = worst[-1 - back]
    last = now * min(1.0, now / before) ** ((_STEPS - it) / (it - then))
    return last > limit and (now <= far or last > 2 * far)


def solve(z, free, lo, hi, pts, seg, tol, power, closed, end, turns, early=None, mu=MU, ftol=FTOL, hope=None):
    """Least-squares chain states z (m, VARS) from the start ``z``: minimise the squared
    residuals of ``pts`` (each on its segment ``seg``) subject to the joints, over the
    variables ``free`` (m, VARS) within [lo, hi].  ``early(z)``: asked once, at the first
    step on the joints whose residuals are all within tol; True stops there.  ``mu``: the
    damping of the first step; ``ftol``: the relative decrease of the merit at which a step
    on the joints ends the fit; ``hope``: the worst residual (tol) a least-squares fit is given
    up above (``_hopeless``).  Returns z and the residuals."""
    m = len(z)
    z = z.copy()
    tol = np.array(tol, dtype=float)  # (0-d: see _ONE)
    lo, hi, free = lo.ravel(), hi.ravel(), free.ravel()
    order = np.argsort(seg, kind="stable")  # the points by segment: J^T J from contiguous runs
    pts, seg = pts[order], seg[order]
    packing = _packing(seg, m)
    nu = 10.0

    bounded = bool(np.isfinite(lo[free]).any() or np.isfinite(hi[free]).any())
    free_idx, free_key = np.flatnonzero(free), free.tobytes()

    def evaluate(z, joints=None):  # (under errstate "ignore": a wild trial step is refused by its merit)
        r, grad = _points(z, pts, seg, tol, power, lazy=True)  # (the derivatives once it is taken)
        c, G = _joints(z, closed, end, turns, tol, lazy=True) if joints is None else (joints[0], lambda: joints[1])
        squares, gaps = 0.5 * r @ r, np.abs(c).sum()  # the merit's terms (nu may grow before the next step)
        merit = squares + nu * gaps
        return r, grad, c, G, squares, gaps, merit if np.isfinite(merit) else np.inf

    with np.errstate(all="ignore"):
        r, grad, c, G, squares, gaps, merit = evaluate(z)
        grad, G = grad(), G()
    H, g = _normal(grad, r, seg, m, packing)
    far = np.abs(r).max()
    worst = [(0, far)]  # after each step taken (least squares: the hopeless fits given up)
    for it in range(1, _STEPS + 1):
        fv, idx, key = free, free_idx, free_key
        prep = {}  # (this step's systems' parts of H and mu)
        flat = z.ravel()
        for held in range(4):  # variables at a bound the step pushes against are held there
            if held:
                idx, key = np.flatnonzero(fv), fv.tobytes()
            nf = len(idx)
            sol = _kkt(H, mu, G, idx, -np.concatenate([g[idx], c]), m, closed, key, prep)
            step = np.zeros(VARS * m)
            step[idx] = sol[:nf]
            if not bounded:
                break
            pushed = ((flat <= lo) & (step < 0)) | ((flat >= hi) & (step > 0))
            if held == 3 or not (pushed & fv).any():
                break  # (the last step's push is clipped; fv stays the mask of idx)
            fv = fv & ~pushed
        nu = max(nu, 2 * float(np.abs(sol[nf:]).max(initial=0.0)))
        merit = squares + nu * gaps
        with np.errstate(all="ignore"):
            trial = flat + step
            if bounded:
                np.clip(trial, lo, hi, out=trial)
            trial, joints = _restore(trial, idx, lo, hi, closed, end, turns, tol, key, bounded,
                                     *((H, mu, prep) if m > _METRIC or far <= _NEAR else ()))
            trial = trial.reshape(m, VARS)
            r1, grad1, c1, G1, squares1, gaps1, merit1 = evaluate(trial, joints)  # (joints: as restored)
            if merit1 <= merit:
                grad1 = grad1()
                if np.isfinite(grad1).all():
                    G1 = G1()
                else:
                    merit1 = np.inf  # its derivatives overflow (a point near a circle's centre): refused
        if merit1 <= merit:
            done = merit - merit1 <= ftol * max(merit, 1e-300) and np.abs(c1).max() * tol <= _GAP
            z, r, grad, c, G, squares, gaps = trial, r1, grad1, c1, G1, squares1, gaps1
            far = np.abs(r).max()
            if early is not None and far <= 1:
                if early(z):
                    break
                early = None
            H, g = _normal(grad, r, seg, m, packing)
            mu = max(mu / 3, 1e-9)
            if done or (power == 1 and _hopeless(worst, far, it, hope)):
                break
        elif (np.isfinite(merit1) and merit1 - merit <= FTOL * merit) or mu > 1e8:  # no better point near: converged
            break
        else:
            mu *= 10
    out = np.empty_like(r)
    out[order] = r
    return z, out
