"""The book's plain schedule of Algorithm 6.2.1 (§6.2, ``iterations=N``): discrete
curvature, the explicit heat step (6.2.3) and the point moves along the normals
(6.2.4)-(6.2.7), red-black, each point clamped to its disc, the inflection guard; and
the turn-sign neighbourhoods that the converging schedule's sign penalty reuses.
"""

import numpy as np

from ..biarc import angles_to_chords, energy_tangents
from ..core.planar import perp
from ..core.turns import guard, safe_tol, sign_changes, within_disc

__all__ = ["iterate", "point_sides"]


_MAX_ANGLE = 1.4  # rad: smoothed chord angles are kept below this (tan stays finite)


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


def point_sides(signs, closed):
    """Per point: the turn sign of its one-signed neighbourhood (both chords agree), or 0."""
    cs = _one_signed(signs, closed)
    if closed:
        return np.where(np.roll(cs, 1) == cs, cs, 0)
    side = np.zeros(len(cs), dtype=int)
    side[1:-1] = np.where(cs[:-2] == cs[1:-1], cs[1:-1], 0)
    return side


def _step(p, p0, t, closed, mu, move, tol, angles=None, signs=None):
    """Points ``move`` shifted along their normals to the smoothed chord angles (6.2.3)-(6.2.7).

    Point j controls the angle gamma_j of its leaving chord (alpha_{j+1}; the last point of
    an open curve: beta_n of its arriving chord), whose curvature is k_j = c_j gamma_j.
    ``angles``: ``angles_to_chords(p, t, closed)`` when already at hand.  ``signs``: the polygon's
    turn signs; where a chord lies in a one-signed neighbourhood, a curvature of the other
    sign (the plain tangents can tilt that way on nearly straight runs) counts as 0, so the
    smoothed curvature takes the neighbourhood's sign and diffuses into straight runs.
    """
    alpha, beta, length = angles_to_chords(p, t, closed) if angles is None else angles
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
    normal = perp(t)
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


def iterate(p, p0, closed, mu, lam, ends, movable, tol, signs):
    """One plain iteration of Algorithm 6.2.1: red-black (6.2.3)-(6.2.7) steps, each point
    kept in the ``tol``-disc of ``p0``, inflection guard.  Returns points and turn signs."""
    inner = safe_tol(p0, tol)
    if inner <= 0 or len(p) < 3:
        return p, signs
    limit = sign_changes(signs, closed)
    t = energy_tangents(p, *ends, closed, lam, False)
    angles = angles_to_chords(p, t, closed)
    for move in [c & movable for c in _colours(len(p), closed)]:
        q = within_disc(p0, _step(p, p0, t, closed, mu, move, inner, angles, signs), tol)
        p, signs = guard(p, q, closed, limit, old_signs=signs)
        angles = None
    return p, signs
