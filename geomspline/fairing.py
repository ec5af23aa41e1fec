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
the count never rises from one half-step to the next.
"""

from dataclasses import dataclass

import numpy as np

from .arcspline import ArcSpline, _perp
from .biarc import _chords, _signed_angle, _tangents, biarc_segments
from .inflections import _remove, fixed_indices, guard, safe_tol, sign_changes, turn_signs, within_disc
from .validation import as_points, as_unit_vectors, positive

__all__ = ["FairingResult", "FairingStep", "curvature_roughness", "discrete_curvature", "fair_points"]

_MAX_ANGLE = 1.4  # rad: smoothed chord angles are kept below this (tan stays finite)
_MIN_ITER, _MAX_ITER = 20, 80  # the seed: 20 for uniform data, 60-80 for non-uniform
_STALL = 1e-3  # relative energy gain below which 5 iterations count as stalled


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


def _biarcs(p, t, closed):
    q = np.vstack([p, p[:1]]) if closed else p
    tq = np.vstack([t, t[:1]]) if closed else t
    return biarc_segments(q[:-1], tq[:-1], q[1:], tq[1:])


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
        if progress is not None:
            progress(it + 1, total)
    # the delivered spline keeps its tangents between the chords: exactly the polygon's inflections
    t = _tangents(p, start_tangent, end_tangent, closed, lam, True)
    spline = ArcSpline._trusted(*_biarcs(p, t, closed), closed)
    d = p - p0
    return FairingResult(points=p, tangents=t, spline=spline, displacement=np.hypot(d[:, 0], d[:, 1]),
                         history=tuple(history), iterations=len(history) - 1,
                         inflections_before=before, inflections_after=history[-1].inflections)
