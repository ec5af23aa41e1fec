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
from scipy.linalg import lapack

__all__ = ["VARS", "residuals", "solve"]

VARS = 5  # per segment: ax, ay, phi, k, log L
_SERIES = 1e-3  # |k L| below which the arc's offsets are expanded in series
_STEPS = 30  # Gauss-Newton iterations at most
_FTOL = 1e-5  # relative decrease of the merit below which the fit has converged
_GAP = 1e-13  # joint gap (extent 1) below which the constraints hold


def _offsets(k, L):
    """sin(z)/k, (1 - cos z)/k (z = kL) and their derivatives in k and in L."""
    z = k * L
    s, c = np.sin(z), np.cos(z)
    small = np.abs(z) < _SERIES
    with np.errstate(divide="ignore", invalid="ignore"):
        S, Q = s / z, (1 - c) / z
        dS, dQ = (z * c - s) / (z * z), (z * s - 1 + c) / (z * z)
    if small.any():
        w = z[small]
        w2 = w * w
        S[small], Q[small] = 1 - w2 / 6, w / 2 - w * w2 / 24
        dS[small], dQ[small] = -w / 3 + w * w2 / 30, 0.5 - w2 / 8
    return L * S, L * Q, L * L * dS, L * L * dQ, c, s


def _ends(a, phi, k, L):
    """End points of the segments and their derivatives in phi, k and L, as x and y
    columns ((m,) each)."""
    tx, ty = np.cos(phi), np.sin(phi)
    A, C, Ak, Ck, cz, sz = _offsets(k, L)
    end = (a[:, 0] + tx * A - ty * C, a[:, 1] + ty * A + tx * C)
    d_phi = (-ty * A - tx * C, tx * A - ty * C)
    d_k = (tx * Ak - ty * Ck, ty * Ak + tx * Ck)
    d_L = (tx * cz - ty * sz, ty * cz + tx * sz)
    return end, d_phi, d_k, d_L


def _points(z, pts, seg, tol, power):
    """Residuals (signed distances in tolerances, to ``power``) of the points and their
    derivatives in (ax, ay, phi, k) of their segments: (N,), (N, 4)."""
    zs = z[seg]
    phi, k = zs[:, 2], zs[:, 3]
    tx, ty = np.cos(phi), np.sin(phi)
    dx, dy = pts[:, 0] - zs[:, 0], pts[:, 1] - zs[:, 1]
    u = dx * tx + dy * ty
    v = dy * tx - dx * ty
    g = k * (u * u + v * v) - 2 * v
    e = 1 + k * g
    D = np.sqrt(np.maximum(e, 1e-30))
    D1 = D + 1
    f = g / (np.sqrt(np.maximum(e, 0.0)) + 1)  # as planar.circle_offset
    fg = (D1 - g * k / (2 * D)) / (D1 * D1)
    fu, fv = fg * 2 * k * u, fg * (2 * k * v - 2)
    grad = np.empty((len(u), 4))
    grad[:, 0] = fv * ty - fu * tx
    grad[:, 1] = -(fu * ty + fv * tx)
    grad[:, 2] = fu * v - fv * u
    grad[:, 3] = fg * (u * u + v * v) - g * g / (2 * D * D1 * D1)
    r = f / tol
    grad /= tol
    if power != 1:
        w = power * np.abs(r) ** (power - 1)
        grad *= w[:, None]
        r = r * w / power
    return r, grad


def residuals(z, pts, seg, tol):
    """Signed distances of the points from the circles of their segments, in tolerances."""
    return _points(z, pts, seg, tol, 1)[0]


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


def _joints(z, closed, end, turns, tol):
    """Joint constraints (positions in tolerances, headings) and their Jacobian: per
    segment, its end minus the next start (an open chain's last: minus its end point)
    and its end heading minus the next (a closed lap's last: less its turns)."""
    m = len(z)
    flat, keep, nxt, shape = _joint_pattern(m, closed)
    phi, k, L = z[:, 2], z[:, 3], np.exp(np.minimum(z[:, 4], 50.0))
    (bx, by), b_phi, b_k, b_L = _ends(z, phi, k, L)
    c = np.empty((m, 3))
    c[:, 0], c[:, 1] = bx - z[nxt, 0], by - z[nxt, 1]
    if not closed:
        c[-1, :2] = bx[-1] - end[0], by[-1] - end[1]
    c[:, :2] /= tol
    c[:, 2] = phi + k * L - phi[nxt]
    c[-1, 2] -= 2 * np.pi * turns
    joined = m if closed else m - 1
    vals = np.empty((14, m))
    vals[0:2], vals[2:4], vals[4:6], vals[6:8] = 1.0, b_phi, b_k, b_L
    vals[6:8] *= L
    vals[:8] /= tol
    vals[8], vals[9], vals[10] = 1.0, L, k * L
    vals[11:13], vals[13] = -1 / tol, -1.0
    G = np.zeros(shape)
    G.flat[flat] = np.concatenate([vals[:11].ravel(), vals[11:, :joined].ravel()])[keep]
    return c.reshape(-1)[:shape[0]], G


def _normal(grad, r, seg, m):
    """J^T J and J^T r of the points' residuals: block diagonal, one (ax, ay, phi, k)
    block per segment."""
    H = np.zeros((m, VARS, m, VARS))
    i = np.arange(m)
    outer = (grad[:, :, None] * grad[:, None, :]).reshape(len(r), 16)
    H[i, :4, i, :4] = np.bincount((16 * seg[:, None] + np.arange(16)).ravel(), outer.ravel(),
                                  16 * m).reshape(m, 4, 4)
    g = np.zeros((m, VARS))
    g[:, :4] = np.bincount((4 * seg[:, None] + np.arange(4)).ravel(), (grad * r[:, None]).ravel(),
                           4 * m).reshape(m, 4)
    return H.reshape(VARS * m, VARS * m), g.ravel()


def _restore(z, idx, lo, hi, closed, end, turns, tol):
    """z (flat) moved back onto the joints to first order (the least change of the free
    variables ``idx``): the second-order correction that keeps the merit from refusing
    good steps."""
    c, G = _joints(z.reshape(-1, VARS), closed, end, turns, tol)
    Gf = G[:, idx]
    y, info = lapack.dgesv(Gf @ Gf.T, c)[2:]
    if info:
        return z
    z = z.copy()
    z[idx] -= Gf.T @ y
    return np.clip(z, lo, hi)


def solve(z, free, lo, hi, pts, seg, tol, power, closed, end, turns, early=None):
    """Least-squares chain states z (m, VARS) from the start ``z``: minimise the squared
    residuals of ``pts`` (each on its segment ``seg``) subject to the joints, over the
    variables ``free`` (m, VARS) within [lo, hi].  ``early(z)``: asked once, at the first
    step on the joints whose residuals are all within tol; True stops there.  Returns
    z and the residuals."""
    m = len(z)
    z = z.copy()
    lo, hi, free = lo.ravel(), hi.ravel(), free.ravel()
    mu = 1e-6
    nu = 10.0

    def evaluate(z):
        with np.errstate(all="ignore"):  # a wild trial step is refused by its merit
            r, grad = _points(z, pts, seg, tol, power)
            c, G = _joints(z, closed, end, turns, tol)
            merit = 0.5 * r @ r + nu * np.abs(c).sum()
        return r, grad, c, G, merit if np.isfinite(merit) else np.inf

    r, grad, c, G, merit = evaluate(z)
    H, g = _normal(grad, r, seg, m)
    for _ in range(_STEPS):
        fv = free.copy()
        flat = z.ravel()
        for _ in range(4):  # variables at a bound the step pushes against are held there
            idx = np.flatnonzero(fv)
            nf = len(idx)
            Hf = H[np.ix_(idx, idx)]
            K = np.zeros((nf + len(c), nf + len(c)))
            K[:nf, :nf] = Hf
            K[np.arange(nf), np.arange(nf)] += mu * np.maximum(np.diag(Hf), 1e-12)
            K[:nf, nf:] = G[:, idx].T
            K[nf:, :nf] = G[:, idx]
            rhs = -np.concatenate([g[idx], c])
            sol, info = lapack.dgesv(K, rhs)[2:]
            if info:
                sol = np.linalg.lstsq(K, rhs, rcond=None)[0]
            step = np.zeros(VARS * m)
            step[idx] = sol[:nf]
            pushed = ((flat <= lo) & (step < 0)) | ((flat >= hi) & (step > 0))
            if not (pushed & fv).any():
                break
            fv &= ~pushed
        nu = max(nu, 2 * float(np.abs(sol[nf:]).max(initial=0.0)))
        merit = 0.5 * r @ r + nu * np.abs(c).sum()
        with np.errstate(all="ignore"):
            trial = _restore(np.clip(flat + step, lo, hi), idx, lo, hi, closed, end, turns, tol).reshape(m, VARS)
        r1, grad1, c1, G1, merit1 = evaluate(trial)
        if merit1 <= merit:
            done = merit - merit1 <= _FTOL * max(merit, 1e-300) and np.abs(c1).max() * tol <= _GAP
            z, r, grad, c, G = trial, r1, grad1, c1, G1
            if early is not None and np.abs(r).max() <= 1:
                if early(z):
                    break
                early = None
            H, g = _normal(grad, r, seg, m)
            mu = max(mu / 3, 1e-9)
            if done:
                break
        elif (np.isfinite(merit1) and merit1 - merit <= _FTOL * merit) or mu > 1e8:  # no better point near: converged
            break
        else:
            mu *= 10
    return z, r
