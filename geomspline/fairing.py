"""Automatic fairing of planar point sets (seed 6.2, Algorithm 6.2.1).

Each iteration computes the optimal tangents (6.1.4), the discrete curvature of the
biarcs (6.2.1)/(6.2.2), smooths it by the heat step (6.2.3) and moves points along their
normals so that their chord angles take the smoothed values (6.2.4)-(6.2.7).  With the
erratum of (6.2.4): k = c alpha with c_i = (alpha_i + beta_i) / (l_i beta_i) where the
three intervals around the point are C type, c_i = 2 / l_i otherwise, so that
omega_i0 = c_{i-1} / c_i and omega_i1 = c_{i+1} / c_i.

The seed moves points one after another; here the even and the odd points move in turn
(red-black), each half-step vectorised, so every moved point sees fixed neighbours as in
the seed.  Guarantees are enforced, not hoped for: each move is clamped to the
tau-neighbourhood of the *original* point, fixed points are never moved, and a half-step
that would raise the inflection count is undone point by point (``inflections.guard``), so
the count never rises from one half-step to the next.  After each iteration, near-straight
runs inside one-signed stretches are bent as a whole (``_bulge``, under the same guard):
moved one by one, their points would flip a neighbouring tiny turn and be undone.
"""

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter1d

from .arcspline import ArcSpline, _perp
from .biarc import _chords, _signed_angle, _spline_through, _tangents
from .inflections import _remove, fixed_indices, guard, safe_tol, sign_changes, turn_signs, within_disc
from .validation import as_points, as_unit_vectors, positive

__all__ = ["FairingResult", "FairingStep", "curvature_roughness", "discrete_curvature", "fair_points"]

_MAX_ANGLE = 1.4  # rad: smoothed chord angles are kept below this (tan stays finite)
_MIN_ITER, _MAX_ITER = 20, 80  # the seed: 20 for uniform data, 60-80 for non-uniform
_STALL = 1e-3  # relative energy gain below which 5 iterations count as stalled
_FLAT, _FLAT_WINDOW = 0.03, 8  # a curvature below 0.03 x the largest within 8 points is "flat"


@dataclass(frozen=True)
class FairingStep:
    """Measures of the points after ``iteration`` iterations (0: after inflection removal).

    ``roughness``: E_crv of (6.1.3); ``energy``: E_arc of 6.1.1, the energy of the circle
    arcs through each point and its neighbours (the seed watches it stall);
    ``inflections``: sign changes of the polyline's turning angles.
    """

    iteration: int
    roughness: float
    energy: float
    inflections: int


@dataclass(frozen=True)
class FairingResult:
    """Result of ``fair_points``.

    ``points`` (n, 2) faired points, ``tangents`` (n, 2) their optimal tangents, ``spline``
    the biarc ArcSpline through them, ``displacement`` (n,) distance of each point from
    its original, ``history`` one FairingStep per state (len = iterations + 1).
    """

    points: np.ndarray
    tangents: np.ndarray
    spline: ArcSpline
    displacement: np.ndarray
    history: tuple
    iterations: int
    inflections_before: int
    inflections_after: int

    @property
    def max_displacement(self):
        return float(self.displacement.max())


def _angles(p, t, closed):
    """Chord angles alpha (T_{i-1} -> chord), beta (chord -> T_i) and lengths l per interval."""
    u, length = _chords(p, closed)
    t_start = t if closed else t[:-1]
    t_end = np.roll(t, -1, axis=0) if closed else t[1:]
    return _signed_angle(t_start, u), _signed_angle(u, t_end), length


def _side_curvatures(alpha, beta, length):
    """Curvature leaving P_{i-1} (k_{i-1}^+) and reaching P_i (k_i^-) of each interval:
    (6.2.1) for C-type intervals (alpha beta > 0), (6.2.2) otherwise."""
    c_type = alpha * beta > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        k_out = np.where(c_type, (alpha + beta) * alpha / (length * beta), 2 * alpha / length)
        k_in = np.where(c_type, (alpha + beta) * beta / (length * alpha), 2 * beta / length)
    return k_out, k_in


def _input(points, tangents, closed):
    p = as_points(points, closed=closed)
    t = _tangents(p, None, None, closed, 1.5, False) if tangents is None else as_unit_vectors(tangents, len(p))
    return p, t


def discrete_curvature(points, tangents=None, *, closed=False):
    """Discrete curvature (n,) at the points: k_i = (k_i^- + k_i^+) / 2 by (6.2.1)/(6.2.2).

    Open ends take k_0^+ and k_n^-.  ``tangents`` default to the optimal ones (6.1.4).
    """
    p, t = _input(points, tangents, closed)
    k_out, k_in = _side_curvatures(*_angles(p, t, closed))
    if closed:
        return 0.5 * (k_out + np.roll(k_in, 1))
    return np.concatenate([k_out[:1], 0.5 * (k_in[:-1] + k_out[1:]), k_in[-1:]])


def curvature_roughness(points, tangents=None, *, closed=False):
    """E_crv of (6.1.3): sum of (Delta k_i)^2 l_i, Delta k_i = 2 |sin alpha_i - sin beta_i| / l_i
    the curvature difference of the two circles through each interval."""
    p, t = _input(points, tangents, closed)
    return _roughness(*_angles(p, t, closed))


def _roughness(alpha, beta, length):
    return float((4.0 * (np.sin(alpha) - np.sin(beta)) ** 2 / length).sum())


def _arc_energy(alpha, beta, length, closed):
    """E_arc = sum over points of E_i = 4 (beta_i sin beta_i / l_i + alpha_{i+1} sin alpha_{i+1} / l_{i+1})."""
    a = alpha * np.sin(alpha) / length
    b = beta * np.sin(beta) / length
    if not closed:  # interior points only: no beta at the last point, no alpha at the first
        a, b = a[1:], b[:-1]
    return float(4.0 * (a.sum() + b.sum()))


def _measure(iteration, angles, closed, signs):
    return FairingStep(iteration, _roughness(*angles), _arc_energy(*angles, closed),
                       sign_changes(signs, closed))


def _neighbours(a, closed):
    """Values at the previous and next point (open ends repeat their own value)."""
    if closed:
        return np.roll(a, 1), np.roll(a, -1)
    return np.r_[a[:1], a[:-1]], np.r_[a[1:], a[-1:]]


def _one_signed(signs, closed):
    """Per chord (j, j+1), and the last point of an open curve: the turn sign of its
    neighbourhood, or 0.  A zero turn between nonzero turns of one sign (open ends: the
    nearest nonzero turn) takes that sign; a chord gets the sign its two ends share."""
    n = len(signs)
    s = signs.astype(int)
    idx = np.arange(n)
    nz = s != 0
    if not nz.any():
        return np.zeros(n, dtype=int)
    if closed:  # three copies: every zero run sees its nonzero ends
        s3, nz3 = np.tile(s, 3), np.tile(nz, 3)
        i3 = np.arange(3 * n)
    else:
        s3, nz3, i3 = s, nz, idx
    prev = np.maximum.accumulate(np.where(nz3, i3, -1))
    nxt = np.minimum.accumulate(np.where(nz3, i3, len(i3))[::-1])[::-1]
    sp = np.where(prev >= 0, s3[np.maximum(prev, 0)], 0)
    sn = np.where(nxt < len(i3), s3[np.minimum(nxt, len(i3) - 1)], 0)
    if closed:
        sp, sn = sp[n:2 * n], sn[n:2 * n]
    eff = np.where(nz, s, np.where(sp == 0, sn, np.where((sn == 0) | (sn == sp), sp, 0)))
    e_next = np.roll(eff, -1) if closed else np.r_[eff[1:], eff[-1:]]
    return np.where(eff == e_next, eff, 0)


def _step(p, p0, t, closed, mu, move, tol, angles=None, signs=None):
    """Points ``move`` shifted along their normals to the smoothed chord angles (6.2.3)-(6.2.7).

    Point j controls the angle gamma_j of its leaving chord (alpha_{j+1}; the last point of
    an open curve: beta_n of its arriving chord), whose curvature is k_j = c_j gamma_j.
    ``angles``: ``_angles(p, t, closed)`` when already at hand.  ``signs``: the polygon's
    turn signs; where a chord lies in a one-signed neighbourhood, a curvature of the other
    sign (the plain tangents can tilt that way on nearly straight runs) counts as 0, so the
    smoothed curvature takes the neighbourhood's sign and diffuses into straight runs.
    """
    alpha, beta, length = _angles(p, t, closed) if angles is None else angles
    c_type = alpha * beta > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        c_out = (alpha + beta) / (length * beta)  # k_{i-1}^+ = c_out alpha (6.2.1)
        c_in = (alpha + beta) / (length * alpha)  # k_i^- = c_in beta
    if closed:
        gamma, c_c, ls, ct = alpha, c_out, length, c_type
    else:
        gamma = np.r_[alpha, beta[-1:]]
        c_c = np.r_[c_out, c_in[-1:]]
        ls = np.r_[length, length[-1:]]
        ct = np.r_[c_type, c_type[-1:]]
    c_s = 2.0 / ls
    ct_prev, ct_next = _neighbours(ct, closed)
    mode = ct & ct_prev & ct_next  # C formula only if all three samples are C type
    k_c = np.where(ct, c_c, 0.0) * gamma
    k_s = c_s * gamma
    if signs is not None:
        side = _one_signed(signs, closed)
        k_c = np.where(side * k_c < 0, 0.0, k_c)
        k_s = np.where(side * k_s < 0, 0.0, k_s)
    kc_prev, kc_next = _neighbours(k_c, closed)
    ks_prev, ks_next = _neighbours(k_s, closed)
    k = np.where(mode, k_c, k_s)
    k_bar = k + 0.5 * mu * (np.where(mode, kc_prev + kc_next, ks_prev + ks_next) - 2.0 * k)  # (6.2.3)
    g_bar = np.clip(k_bar / np.where(mode, c_c, c_s), -_MAX_ANGLE, _MAX_ANGLE)  # (6.2.6)
    dh = ls * (np.sin(gamma) - np.cos(gamma) * np.tan(g_bar))  # (6.2.7)
    normal = _perp(t)
    offset = p - p0
    a = (offset * normal).sum(axis=1)
    root = np.sqrt(np.maximum(a * a - (offset * offset).sum(axis=1) + tol * tol, 0.0))
    dh = np.where(move, np.clip(dh, -a - root, -a + root), 0.0)  # tau-neighbourhood
    return p + dh[:, None] * normal


def _point_sides(signs, closed):
    """Per point: the turn sign of its one-signed neighbourhood (both chords agree), or 0."""
    cs = _one_signed(signs, closed)
    if closed:
        return np.where(np.roll(cs, 1) == cs, cs, 0)
    side = np.zeros(len(cs), dtype=int)
    side[1:-1] = np.where(cs[:-2] == cs[1:-1], cs[1:-1], 0)
    return side


def _bulge(p, p0, closed, signs, movable, tol):
    """Displacements (n, 2) bending near-straight runs inside one-signed stretches.

    A run of consecutive movable points whose curvatures (turn of the neighbourhood's sign over
    the mean adjacent chord) are below ``_FLAT`` x the largest within ``_FLAT_WINDOW`` points is moved, as one piece, along
    the normal of the chord joining its two neighbours by the parabola 4 h xi (1 - xi): the
    two neighbours give up turn to the run (total turn is kept), h chosen so that their turn
    drops towards the mean over run and neighbours; each run is scaled down to stay in the
    ``tol``-discs.  A smoothing step alone cannot do it: moving one point of such a run
    flips a neighbouring tiny turn, which the inflection guard undoes.
    """
    n = len(p)
    disp = np.zeros_like(p)
    if n < 4:
        return disp
    u, ls = _chords(p, closed)
    if closed:
        turn = _signed_angle(np.roll(u, 1, axis=0), u)
        span = 0.5 * (np.roll(ls, 1) + ls)
    else:
        turn = np.r_[0.0, _signed_angle(u[:-1], u[1:]), 0.0]
        span = 0.5 * (np.r_[ls[:1], ls] + np.r_[ls, ls[-1:]])
    side = _point_sides(signs, closed)
    st = side * turn
    with np.errstate(divide="ignore", invalid="ignore"):
        bend = np.where(side != 0, st / span, 0.0)  # curvature, not turn: spacing may vary
    bend = np.nan_to_num(bend, nan=0.0, posinf=0.0, neginf=0.0)
    local = maximum_filter1d(bend, 2 * _FLAT_WINDOW + 1, mode="wrap" if closed else "constant")
    flat = (side != 0) & (bend < _FLAT * local) & movable
    if not closed:
        flat[0] = flat[-1] = False
    if not flat.any() or flat.all():
        return disp
    shift = int(np.argmin(flat)) if closed else 0  # a closed run never wraps past index 0
    order = np.roll(np.arange(n), -shift)
    f, sd = flat[order], side[order]
    start = f & ~np.r_[False, f[:-1] & (sd[:-1] == sd[1:])]
    run = np.cumsum(start) - 1
    first = np.flatnonzero(start)
    idx = np.flatnonzero(f)  # a run ends at its last flat point
    r_idx = run[idx]
    last = np.full(len(first), -1)
    np.maximum.at(last, r_idx, idx)
    a, b = order[first - 1], order[(last + 1) % n]  # the neighbours (first >= 1: order[0] not flat)
    s_run = sd[first]
    ta, tb = s_run * turn[a], s_run * turn[b]
    size = last - first + 1
    total = np.bincount(r_idx, weights=st[order][idx], minlength=len(first))
    mean = (ta + tb + total) / (size + 2)
    delta = np.minimum(ta, tb) - mean
    ok = (ta > 0) & (tb > 0) & (delta > 0) & (side[a] == s_run) & (side[b] == s_run)
    chord = p[b] - p[a]
    length = np.hypot(chord[:, 0], chord[:, 1])
    ok &= length > 0
    if not ok.any():
        return disp
    uc = chord / np.where(length > 0, length, 1.0)[:, None]
    pts = order[idx]
    xi = ((p[pts] - p[a[r_idx]]) * uc[r_idx]).sum(axis=1) / np.where(ok, length, 1.0)[r_idx]
    h = -s_run * delta * length / 4.0  # to the right of the chord for a left (+) turn
    dh = h[r_idx] * 4.0 * np.clip(xi, 0.0, 1.0) * (1.0 - np.clip(xi, 0.0, 1.0))
    normal = _perp(uc)[r_idx]
    offset = p[pts] - p0[pts]
    on = (offset * normal).sum(axis=1)
    root = np.sqrt(np.maximum(on * on - (offset * offset).sum(axis=1) + tol * tol, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(dh > 0, (-on + root) / dh, np.where(dh < 0, (-on - root) / dh, np.inf))
    scale = np.full(len(first), np.inf)
    np.minimum.at(scale, r_idx, lam)
    scale = np.where(ok, np.clip(np.nan_to_num(scale, nan=0.0), 0.0, 1.0), 0.0)
    disp[pts] = (scale[r_idx] * dh)[:, None] * normal
    return disp


def _colours(n, closed):
    """Masks of points that move together: no two neighbours share a mask."""
    parity = np.arange(n) % 2
    if closed and n % 2:
        parity[-1] = 2
    return [parity == c for c in range(parity.max() + 1)]


def _stalled(history):
    """The energy gained less than 0.1 % over the last five iterations."""
    if len(history) <= _MIN_ITER:
        return False
    e = np.array([h.energy for h in history])
    return e[-5:].min() >= (1.0 - _STALL) * e[:-5].min()


def fair_points(points, tol, *, iterations=None, mu=0.2, lam=1.5, closed=False, fixed=(),
                start_tangent=None, end_tangent=None, remove_inflections=True, progress=None):
    """Fair a planar point set within ``tol`` (Algorithm 6.2.1) -> ``FairingResult``.

    Step 1 removes redundant inflections (6.2.1, ``remove_inflections``); each iteration
    then recomputes optimal tangents and moves points by (6.2.3)-(6.2.7).  ``iterations``
    None runs 20 iterations for uniformly spaced points (longest chord <= 2 x shortest),
    otherwise 20 to 80, stopping once the arc energy stalls; an integer runs exactly
    that many.  Every point stays within ``tol`` of its original, ``fixed`` indices do
    not move and the inflection count never rises.  ``progress(iteration, total)`` is
    called after each iteration.
    """
    p0 = as_points(points, closed=closed)
    tol = positive(tol, "tol")
    if not (np.isfinite(mu) and 0.0 < mu < 0.5):
        raise ValueError(f"mu must lie in (0, 0.5), got {mu!r}")
    if not (np.isfinite(lam) and lam > 0):
        raise ValueError(f"lam must be a finite number > 0, got {lam!r}")
    if closed and (start_tangent is not None or end_tangent is not None):
        raise ValueError("a closed curve takes no end tangents")
    if iterations is not None and (int(iterations) != iterations or iterations < 0):
        raise ValueError(f"iterations must be an integer >= 0 or None, got {iterations!r}")
    if progress is not None and not callable(progress):
        raise ValueError("progress must be callable(iteration, total)")
    n = len(p0)
    fix = fixed_indices(fixed, n)
    before = sign_changes(turn_signs(p0, closed), closed)
    p = _remove(p0, tol, closed, fix) if remove_inflections else p0.copy()
    signs = turn_signs(p, closed)
    if iterations is not None:
        total = int(iterations)
    else:
        _, length = _chords(p0, closed)
        total = _MIN_ITER if length.max() <= 2.0 * length.min() else _MAX_ITER
    if n < 3:
        total = 0
    movable = np.ones(n, dtype=bool)
    movable[fix] = False
    colours = [c & movable for c in _colours(n, closed)]
    inner_tol = safe_tol(p0, tol)
    history = []
    for it in range(total + 1):
        t = _tangents(p, start_tangent, end_tangent, closed, lam, False)  # the seed's (6.1.4)
        angles = _angles(p, t, closed)
        history.append(_measure(it, angles, closed, signs))
        if it == total or (iterations is None and _stalled(history)):
            break
        for move in colours:
            q = within_disc(p0, _step(p, p0, t, closed, mu, move, inner_tol, angles, signs), tol)
            p, signs = guard(p, q, closed, sign_changes(signs, closed), old_signs=signs)
            angles = None
        d = _bulge(p, p0, closed, signs, movable, inner_tol)
        if d.any():
            q = within_disc(p0, p + d, tol)
            p, signs = guard(p, q, closed, sign_changes(signs, closed), old_signs=signs)
        if progress is not None:
            progress(it + 1, total)
    # the delivered spline keeps its tangents between the chords: exactly the polygon's inflections
    t = _tangents(p, start_tangent, end_tangent, closed, lam, True)
    spline = _spline_through(p, t, closed)
    d = p - p0
    return FairingResult(points=p, tangents=t, spline=spline, displacement=np.hypot(d[:, 0], d[:, 1]),
                         history=tuple(history), iterations=len(history) - 1,
                         inflections_before=before, inflections_after=history[-1].inflections)
