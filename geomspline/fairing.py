"""Automatic fairing of planar point sets (§6.2, Algorithm 6.2.1).

Two schedules after the inflection removal of §6.2.1 (``inflections``):

* The book's plain iterations (``iterations=N``): optimal tangents (6.1.4), discrete
  curvature of the biarcs (6.2.1)/(6.2.2), the explicit heat step (6.2.3), points moved
  along their normals to the smoothed chord angles (6.2.4)-(6.2.7).  With the erratum of
  (6.2.4): k = c alpha with c_i = (alpha_i + beta_i) / (l_i beta_i) where the three
  intervals around the point are C type, c_i = 2 / l_i otherwise, so that
  omega_i0 = c_{i-1} / c_i and omega_i1 = c_{i+1} / c_i.  Even and odd points move in
  turn (red-black), so every moved point sees fixed neighbours as in the book.  An
  explicit heat step moves a wander of wavelength m points by ~1/m^2 per iteration, so
  this schedule needs O(n^2) iterations to converge.
* The default: Gauss-Newton steps to the fair state (``fair_points`` says which energy,
  under which constraints), first uniformly weighted, then with local weights from
  Lepski's rule.  The moves along the normals of all points are found at once from
  (6.2.7) linearised, by banded solves (cyclic for closed curves), so a few steps
  converge whatever n.

Guarantees are enforced, not hoped for: every move (Step 1's too) is clamped to the disc
of radius min(tol, 6 x noise) around the *original* point, fixed points are never moved,
a step that would raise the inflection count is halved or undone point by point
(``turns.guard``), and moved points are put back where the polygon would cross itself
(``turns.uncross``).  Under the default schedule lies a floor: a smoothing spline (scipy's, or
a banded penalised fit above 2000 points) held to the same disc, kept when it has fewer
inflections (``FairingResult.method``).
"""

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.interpolate import splev, splprep
from scipy.linalg.lapack import dpbtrf, dpbtrs
from scipy.ndimage import maximum_filter1d, uniform_filter1d
from scipy.optimize import linprog

from ._blas import blas_single_thread
from .arcspline import ArcSpline
from .biarc import DEFAULT_LAM, angles_to_chords, energy_tangents, spline_through
from .inflections import fixed_indices, remove_redundant
from .planar import cross, perp, signed_angle, unit_chords
from .turns import crossing_chords, guard, safe_tol, sign_changes, turn_signs, uncross, within_disc
from .validation import as_points, as_unit_vectors, non_negative, positive

__all__ = ["FAIR_DEFAULTS", "FAIRNESS", "FairingResult", "FairingStep", "curvature_roughness", "discrete_curvature",
           "fair_points", "fairness_text", "noise_level"]

_MAX_ANGLE = 1.4  # rad: smoothed chord angles are kept below this (tan stays finite)
_CONVERGED = 1e-3  # converged: a step changes the curvature by <= this x its size (rms both)
_MAX_STEPS = 30  # Gauss-Newton steps at most (each a few O(n) banded solves)
_NOISE_FACTOR = 6.0  # points move at most this many estimated noise deviations (and tol)
_LIFT = 1e-100  # keeps the Schur columns of the cyclic solve out of subnormal numbers
_SHIFTS = (0.0, 1e-10, 1e-8, 1e-6)  # added to the unit diagonal when a band does not factorise
_HALF_BAND = 4  # half-width of the band of the normal equations (k_ss of moves: 5 points)
_SEARCH = 8  # secant steps at most for the discrepancy's lambda ...
_ADAPT = 3  # ... in each of the first steps only
_FREEZE = 6  # the relative weights give way to phi at this step at the latest (then plain Gauss-Newton)
_SETTLED = 0.3  # ... or once a step changes the curvature by <= this x its size (rms both)
_STALL_AFTER = 15  # from this step on, a change no smaller than 0.9 x the least of the last 3 ends it
_ROUNDS = 4  # active-set rounds at most (sign pattern, discs)
_SIGN_MARGIN = 1e-3  # a kept turn sign needs |k| >= this x rms k in the linear model
_PENALTY = 100.0  # weight of the one-sided sign penalty, relative to the energy's diagonal
_MAX_TURN = 0.5  # rad: largest turn change of one step (trust region of the linear model)
_LADDER = (3, -4)  # local weights: lambda x 4^m for m from 3 down to -4 (``_local_weights``) ...
_PROBES = 16  # ... noise draws that give the spread of each level ...
_KAPPA = 3.5  # ... a smoother level is kept while within this many spreads of every less smooth one ...
_SPREAD = 11  # ... and log lambda is averaged over this many points
_LOCAL_STEPS = 10  # Gauss-Newton steps at most to the locally weighted fair state (then the uniform one stands)
_FLOOR_POINTS = 2000  # splprep's candidate up to this many points (its knot search grows ~n^2: 0.5 s at 5000)
_FLOOR_TV = 2.0  # the floor replaces the steps' result at as many inflections if this x its curvature TV is smaller
_REFERENCES = (8.0, 4.0, 2.0, 1.0)  # smoothing factors (x n sigma^2) of the fits whose turn signs the projection tries
_TURN_MARGINS = (0.25, 0.03)  # the sign projection's turns: >= this x the smooth fit's (the second if the first fails)
_LINEARISATIONS = 4  # the sign projection's linear programs per margin at most (turns relinearised)
_WINDOWS = (16, 128, 1024)  # the sign projection moves the points this near a violated turn (wider if infeasible)
_FLOOR_TRIES = 8  # bisection steps of splprep's smoothing factor to hold its candidate within the radius

FAIRNESS = "curvature TV"
"""Name of the one fairness figure every front end reports: the total variation
sum |k_{i+1} - k_i| of the discrete curvature (6.2.1)/(6.2.2) at the points
(``FairingResult.curvature_tv_before`` / ``curvature_tv_after``)."""


def fairness_text(before, after):
    """The fairness figure as the front ends print it.

    >>> fairness_text(265.93, 3.4449)
    'curvature TV 265.9 -> 3.445'
    """
    return f"{FAIRNESS} {before:.4g} -> {after:.4g}"


FAIR_DEFAULTS = dict(iterations=None, mu=0.2, lam=DEFAULT_LAM, noise=None)
"""Defaults of ``fair_points`` shared by every front end (CLI, FreeCAD feature, build123d,
CadQuery).

``iterations``
    None: the converging schedule (Gauss-Newton steps to the fair state, see
    ``fair_points``); an integer N: N plain iterations of Algorithm 6.2.1 (§6.2).
``mu``
    Smoothing factor of the explicit heat step (6.2.3), plain schedule only.
``lam``
    Combination constant lambda of the optimal tangents, §6.1.1 (6.1.3)/(6.1.4); the book
    finds 1.5 suitable.
``noise``
    None: the noise of the points is estimated (``noise_level``); a number: the known
    standard deviation of their offsets across the curve (default schedule only).

Examples
--------
>>> from geomspline.fairing import FAIR_DEFAULTS
>>> sorted(FAIR_DEFAULTS)
['iterations', 'lam', 'mu', 'noise']
>>> FAIR_DEFAULTS["lam"]
1.5
"""


@dataclass(frozen=True)
class FairingStep:
    """Measures of the points after one step of ``fair_points`` (one entry of
    ``FairingResult.history``).

    Attributes
    ----------
    iteration : int
        Steps done: 0 after Step 1 of Algorithm 6.2.1 (inflection removal, §6.2.1), then
        one per Gauss-Newton step (default) or per plain iteration (``iterations=N``).
    roughness : float
        E_crv of §6.1.1, sum of (Delta k_i)^2 l_i with Delta k_i the curvature difference
        of the two circles through each interval (its small-angle form is the lambda-term
        of (6.1.3)); see ``curvature_roughness``.
    energy : float
        E_arc of §6.1.1, sum over the points of E_i = 4 (beta_i sin beta_i / l_i +
        alpha_{i+1} sin alpha_{i+1} / l_{i+1}), the energy of the two circle arcs through
        each point and its neighbours, with the optimal tangents (6.1.4).
    inflections : int
        Sign changes of the polyline's turning angles (``count_inflections``).
    curvature_change : float
        The step's rms change of the turn curvature over its rms (the stop criterion
        of the default schedule, see ``fair_points``); nan for the plain schedule and for
        step 0.
    """

    iteration: int
    roughness: float
    energy: float
    inflections: int
    curvature_change: float = float("nan")


@dataclass(frozen=True)
class FairingResult:
    """Faired points of ``fair_points`` (Algorithm 6.2.1, §6.2) and how fair they are.

    Attributes
    ----------
    points : ndarray, shape (n, 2)
        The faired points, in the order of the input.
    tangents : ndarray, shape (n, 2)
        Their unit tangents: optimal tangents of §6.1.1 (6.1.4), kept between the
        adjacent chords (so the spline has exactly the polygon's inflections).
    spline : ArcSpline
        The biarc spline through ``points`` with ``tangents`` (§6.1.2, (6.1.5)-(6.1.7)).
    displacement : ndarray, shape (n,)
        Distance of each faired point from its input point (all <= ``radius``).
    history : tuple of FairingStep
        One entry per state: after Step 1 (inflection removal), then one per step.
    iterations : int
        Number of steps run (Gauss-Newton steps, or plain iterations).
    inflections_before, inflections_after : int
        Inflections of the input polygon and of the faired one.
    curvature_tv_before, curvature_tv_after : float
        Total variation sum |k_{i+1} - k_i| of the discrete curvature (6.2.1)/(6.2.2)
        at the points (``discrete_curvature``), input and result.
    extrema_before, extrema_after : int
        Number of local extrema of that discrete curvature (bumps of a curvature comb).
    noise : float
        Noise of the input: the ``noise`` given to ``fair_points``, else its estimate
        (``noise_level``).
    radius : float
        How far points may move, in both schedules and Step 1: min(tol, 6 x noise).
    method : str
        Which result was kept: ``"steps"`` (the default schedule), ``"plain"``
        (``iterations=N``) or ``"splprep"`` (the floor: scipy's smoothing spline held to
        ``radius``, kept for fewer inflections or, at as many, under half the curvature
        TV).
    max_displacement : float
        Largest entry of ``displacement`` (a property).
    """

    points: np.ndarray
    tangents: np.ndarray
    spline: ArcSpline
    displacement: np.ndarray
    history: tuple
    iterations: int
    inflections_before: int
    inflections_after: int
    curvature_tv_before: float = float("nan")
    curvature_tv_after: float = float("nan")
    extrema_before: int = 0
    extrema_after: int = 0
    noise: float = float("nan")
    radius: float = float("nan")
    method: str = "steps"

    @property
    def max_displacement(self):
        return float(self.displacement.max())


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
    t = energy_tangents(p, None, None, closed, DEFAULT_LAM, False) if tangents is None else as_unit_vectors(tangents, len(p))
    return p, t


def discrete_curvature(points, tangents=None, *, closed=False):
    """Discrete curvature (n,) at the points: k_i = (k_i^- + k_i^+) / 2 by (6.2.1)/(6.2.2).

    Open ends take k_0^+ and k_n^-.  ``tangents`` default to the optimal ones (6.1.4).
    """
    p, t = _input(points, tangents, closed)
    k_out, k_in = _side_curvatures(*angles_to_chords(p, t, closed))
    if closed:
        return 0.5 * (k_out + np.roll(k_in, 1))
    return np.concatenate([k_out[:1], 0.5 * (k_in[:-1] + k_out[1:]), k_in[-1:]])


def curvature_roughness(points, tangents=None, *, closed=False):
    """E_crv of (6.1.3): sum of (Delta k_i)^2 l_i, Delta k_i = 2 |sin alpha_i - sin beta_i| / l_i
    the curvature difference of the two circles through each interval."""
    p, t = _input(points, tangents, closed)
    return _roughness(*angles_to_chords(p, t, closed))


def _roughness(alpha, beta, length):
    return float((4.0 * (np.sin(alpha) - np.sin(beta)) ** 2 / length).sum())


def _arc_energy(alpha, beta, length, closed):
    """E_arc = sum over points of E_i = 4 (beta_i sin beta_i / l_i + alpha_{i+1} sin alpha_{i+1} / l_{i+1})."""
    a = alpha * np.sin(alpha) / length
    b = beta * np.sin(beta) / length
    if not closed:  # interior points only: no beta at the last point, no alpha at the first
        a, b = a[1:], b[:-1]
    return float(4.0 * (a.sum() + b.sum()))


def _measure(iteration, angles, closed, signs, change=float("nan")):
    return FairingStep(iteration, _roughness(*angles), _arc_energy(*angles, closed),
                       sign_changes(signs, closed), float(change))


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


def noise_level(points, *, closed=False):
    """Robust estimate of the noise (standard deviation across the curve) of a point set.

    The default schedule of ``fair_points`` uses it for the discrepancy principle (the
    faired points' rms distance to the input equals the noise) and for the radius the
    points may move (min(tol, 6 x noise)).

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Ordered points of a planar curve.
    closed : bool, optional
        The points form a closed curve (every point has neighbours on both sides).

    Returns
    -------
    float
        The estimated standard deviation of the points' offsets across the curve; 0 for
        fewer than 5 points (or when every neighbourhood is degenerate).

    Raises
    ------
    ValueError
        If the points are not an (n, 2) array of finite numbers, n < 2, or consecutive
        points coincide.

    Notes
    -----
    Each point is compared with the least-squares cubic through itself and two
    neighbours on either side, in the frame of the chord of its neighbours; the residual
    divided by sqrt(1 - leverage) has the noise's standard deviation, and the median of
    their sizes / 0.6745 estimates it, so that a few genuinely sharp places (a leading
    edge) do not count as noise.  Clean samples of a smooth curve give nearly 0.  Not a
    method of the book: it sets the scale of the fair state of ``fair_points`` (§6.2).

    Examples
    --------
    >>> import numpy as np
    >>> from geomspline.fairing import noise_level
    >>> t = np.linspace(0.0, 2 * np.pi, 200, endpoint=False)
    >>> circle = np.c_[np.cos(t), np.sin(t)]
    >>> noisy = circle + np.random.default_rng(0).normal(scale=0.003, size=circle.shape)
    >>> bool(0.002 < noise_level(noisy, closed=True) < 0.004)
    True
    >>> bool(noise_level(circle, closed=True) < 1e-5)
    True
    """
    p = as_points(points, closed=closed)
    return _noise(p, closed)


def _noise(p, closed):
    n = len(p)
    if n < 5:
        return 0.0
    idx = np.arange(n)
    win = (idx[:, None] + np.arange(-2, 3)) % n if closed else idx[2:-2, None] + np.arange(-2, 3)
    q = p[win]
    u = q[:, 3] - q[:, 1]
    u = u / np.maximum(np.hypot(u[:, 0], u[:, 1]), np.finfo(float).tiny)[:, None]
    rel = q - q[:, 2:3]
    x = (rel * u[:, None]).sum(axis=-1)
    y = rel[..., 1] * u[:, None, 0] - rel[..., 0] * u[:, None, 1]
    x = x / np.maximum(np.abs(x).max(axis=1, keepdims=True), np.finfo(float).tiny)
    powers = [np.ones_like(x), x]
    for _ in range(5):
        powers.append(powers[-1] * x)
    moments = np.stack([w.sum(axis=1) for w in powers], axis=1)  # sum of x^0 .. x^6
    gram = moments[:, np.add.outer(np.arange(4), np.arange(4))]  # cubic basis 1, x, x^2, x^3
    scale = gram[:, 0, 0] + gram[:, 1, 1] + gram[:, 2, 2] + gram[:, 3, 3]
    ok = np.linalg.det(gram) > 1e-12 * scale**4
    if not ok.any():
        return 0.0
    # the cubic's value at the point: v . (B^T y) with v = gram^-1 e_0 (its leverage: v_0)
    e0 = np.zeros((int(ok.sum()), 4, 1))
    e0[:, 0] = 1.0
    v = np.linalg.solve(gram[ok], e0)[..., 0]
    fit = sum(v[:, i] * (powers[i][ok] * y[ok]).sum(axis=1) for i in range(4))
    z = np.abs(fit) / np.sqrt(np.maximum(1.0 - v[:, 0], 1e-3))
    return float(np.median(z) / 0.6745)


def _iterate(p, p0, closed, mu, lam, ends, movable, tol, signs):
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


# -- the converging schedule: Gauss-Newton steps on the fair-state energy -----------------

def _point_sides(signs, closed):
    """Per point: the turn sign of its one-signed neighbourhood (both chords agree), or 0."""
    cs = _one_signed(signs, closed)
    if closed:
        return np.where(np.roll(cs, 1) == cs, cs, 0)
    side = np.zeros(len(cs), dtype=int)
    side[1:-1] = np.where(cs[:-2] == cs[1:-1], cs[1:-1], 0)
    return side


class _Rows:
    """A matrix whose row r has the values ``vals[r]`` in the consecutive columns
    ``first + r + 0 .. width - 1`` (cyclic mod n when closed; a closed curve has n rows):
    the derivatives of the turn curvature (3 columns) and of its second difference (5)."""

    def __init__(self, vals, first, n, closed):
        self.vals, self.first, self.n, self.closed = vals, int(first), n, closed

    def _take(self, d, c):
        """d at the columns of entry c of every row."""
        start = self.first + c
        if self.closed:
            return np.roll(d, -start)
        return d[start:start + len(self.vals)]

    def _put(self, out, c, v):
        """out at the columns of entry c of every row += v."""
        start = self.first + c
        if self.closed:
            out += np.roll(v, start)
        else:
            out[start:start + len(v)] += v

    def __matmul__(self, d):
        return sum(self.vals[:, c] * self._take(d, c) for c in range(self.vals.shape[1]))

    def rmatvec(self, v):
        """``M.T @ v``."""
        out = np.zeros(self.n)
        for c in range(self.vals.shape[1]):
            self._put(out, c, self.vals[:, c] * v)
        return out

    def row_norms(self):
        return np.sqrt((self.vals * self.vals).sum(axis=1))

    def gram(self, band, weights=None):
        """Add ``M.T diag(weights) M`` to the cyclic ``band`` (see ``_band_solve``): the
        offsets >= 0 from the products of entries, the others by symmetry."""
        width = self.vals.shape[1]
        upper = np.zeros((width, self.n))
        for a in range(width):
            va = self.vals[:, a] if weights is None else weights * self.vals[:, a]
            for b in range(a, width):
                self._put(upper[b - a], a, va * self.vals[:, b])
        for o in range(width):
            band[_HALF_BAND + o] += upper[o]
            if o:  # A[i, i - o] = A[i - o, i]
                if self.closed:
                    band[_HALF_BAND - o] += np.roll(upper[o], o)
                else:
                    band[_HALF_BAND - o, o:] += upper[o, :-o]
        return band


def _linear_model(p, normal, closed, about=None, weights=None):
    """Turn curvature k_j = turn_j / s_j at the turning points, its derivative K with
    respect to moves d along the normals, the weighted residuals J d + r0 of the energy
    (K and J as ``_Rows``), the mean chord (the fidelity weight of every point) and the
    turning points.  ``about``: (k0, kb), the energy on phi(k) linearised about kb (see
    ``_about``); None: on k_ss with relative weights from these points.  ``weights``
    (n,): the local weights of the energy (``_local_weights``), row by row at its centre
    point.

    A move d_j of P_j along N_j turns chord (j, j+1) by (cross(u, N_{j+1}) d_{j+1} -
    cross(u, N_j) d_j) / l: (6.2.7) linearised, for all points at once.
    """
    n = len(p)
    u, length = unit_chords(p, closed)
    a = np.arange(len(length))
    c_end = cross(u, normal[(a + 1) % n]) / length
    c_start = cross(u, normal[a]) / length
    if closed:  # turn at point j: from chord j - 1 to chord j
        turn = signed_angle(np.roll(u, 1, axis=0), u)
        span = 0.5 * (np.roll(length, 1) + length)
        at, gap = a, length
        before, after = (np.roll(c_start, 1), np.roll(c_end, 1)), (c_start, c_end)
    else:
        turn = signed_angle(u[:-1], u[1:])
        span = 0.5 * (length[:-1] + length[1:])
        at, gap = np.arange(1, n - 1), length[1:-1]
        before, after = (c_start[:-1], c_end[:-1]), (c_start[1:], c_end[1:])
    k = turn / span
    # row of turning point j: columns j - 1, j, j + 1
    dk = _Rows(np.stack([before[0], -after[0] - before[1], after[1]], axis=1) / span[:, None], at[0] - 1, n, closed)
    # phi(k)_ss at the turning points between two gaps, weighted by its share of arc length
    nxt = np.roll(gap, -1) if closed else gap[1:]
    gap = gap if closed else gap[:-1]
    mid = 0.5 * (gap + nxt)
    lo, hi = 1.0 / (gap * mid), 1.0 / (nxt * mid)  # k_ss = lo k_j - (lo + hi) k_{j+1} + hi k_{j+2}
    if about is None:  # k_ss weighted by 1 / (k^2 + k0^2)^2 (k0: mean |k|), k the largest |k| of its 3
        phi, dphi = k, dk.vals
        size = np.abs(k)
        size = np.maximum(size, np.maximum(np.roll(size, 1), np.roll(size, -1)))
        k0 = _mean_curvature(turn, span)
        rel = 1.0 / (size * size + k0 * k0) ** 2 if k0 > 0 else np.ones(len(k))
        rel = np.roll(rel, -1) if closed else rel[1:-1]
        w = np.sqrt(mid * rel / rel.mean())
    else:  # phi(k) ~ phi(kb) + phi'(kb) (k - kb), phi(x) = k0 arctan(x / k0)
        k0, kb = about
        slope = 1.0 / (1.0 + (kb / k0) ** 2)
        phi = k0 * np.arctan(kb / k0) + slope * (k - kb)
        dphi = dk.vals * slope[:, None]
        w = np.sqrt(mid)
    if weights is not None:  # row r of phi_ss is centred at point r + 1 (closed) or r + 2 (open)
        w = w * np.sqrt(np.roll(weights, -1)[:len(mid)] if closed else weights[2:2 + len(mid)])
    rows = len(mid)
    shifted = [np.roll(dphi, -s, axis=0)[:rows] if closed else dphi[s:s + rows] for s in range(3)]
    jac = np.zeros((rows, 5))
    jac[:, 0:3] += lo[:, None] * shifted[0]
    jac[:, 1:4] -= (lo + hi)[:, None] * shifted[1]
    jac[:, 2:5] += hi[:, None] * shifted[2]
    jac *= w[:, None]
    pp = [np.roll(phi, -s)[:rows] if closed else phi[s:s + rows] for s in range(3)]
    r0 = w * (lo * pp[0] - (lo + hi) * pp[1] + hi * pp[2])
    return k, dk, _Rows(jac, dk.first, n, closed), r0, float(length.sum()) / n, at, span


def _mean_curvature(turn, span):
    """k0 of the energies: total |turn| over the total span of the turning points."""
    return float(np.abs(turn).sum() / span.sum())


def _about(k, span, closed):
    """Where the energy's phi is linearised, from the turn curvature ``k`` at the turning
    points and their ``span`` (``_turn_curvature``): (k0, kb), k0 the mean curvature and kb
    the curvature over 3 turning points (their total turn over their total span); None for
    a straight polygon."""
    turn = k * span
    k0 = _mean_curvature(turn, span)
    if not k0 > 0:
        return None
    mode = "wrap" if closed else "nearest"
    return k0, uniform_filter1d(turn, 3, mode=mode) / uniform_filter1d(span, 3, mode=mode)


def _band_solve(band, rhs, closed, pinned=None, value=None):
    """Solve A x = rhs for the symmetric positive definite A given as a cyclic band:
    ``band[_HALF_BAND + o, i] = A[i, (i + o) mod n]`` for |o| <= ``_HALF_BAND`` (an open
    curve's band has no entries that wrap).  ``pinned`` points get x = ``value`` (their
    rows and columns are eliminated, so A stays symmetric).  Equilibrated to a unit
    diagonal, then a banded Cholesky factorisation (LAPACK pbtrf/pbtrs); a cyclic band by
    its Schur complement on the first ``_HALF_BAND`` unknowns; small systems densely.
    ``rhs`` (n,) or (n, m): one or m right-hand sides."""
    w = _HALF_BAND
    n = band.shape[1]
    band = band.copy()
    shape = np.shape(rhs)
    rhs = np.array(rhs, dtype=float).reshape(n, -1)
    if pinned is not None and pinned.any():
        j = np.nonzero(pinned)[0]
        for o in range(-w, w + 1):  # move the pinned columns to the right-hand side, zero them
            i = j - o  # rows whose entry at offset o lies in a pinned column
            keep = (i >= 0) & (i < n)
            i, jj = (i % n, j) if closed else (i[keep], j[keep])
            rhs[i] -= (band[w + o, i] * value[jj])[:, None]
            band[w + o, i] = 0.0
        band[:, pinned] = 0.0
        band[w, pinned] = 1.0
        rhs[pinned] = value[pinned][:, None]
    diag = np.abs(band[w])
    eq = 1.0 / np.sqrt(np.where(diag > 0, diag, 1.0))  # equilibrate: unit diagonal
    for o in range(-w, w + 1):
        band[w + o] *= eq * np.roll(eq, -o)
    b = eq[:, None] * rhs

    def dense():
        a = np.zeros((n, n))
        for o in range(-w, w + 1):
            i = np.arange(n) if closed else np.arange(max(0, -o), min(n, n - o))
            np.add.at(a, (i, (i + o) % n), band[w + o, i])
        return a

    def solve(band):
        if n <= 4 * w + 2:  # the band wraps onto itself
            return np.linalg.solve(dense(), b)
        if not closed:
            return _cholesky_solve(band[w:], b)
        # unknowns E = 0..w-1 and I = w..n-1: A_II is a plain band; x_E from the Schur
        # complement S = A_EE - A_IE^T A_II^-1 A_IE
        lower = band[w:, w:].copy()  # lower[k, j] = A[w + j + k, w + j]
        border = np.zeros((n - w, w))  # A_IE
        for o in range(1, w + 1):
            lower[o, n - w - o:] = 0.0  # entries that wrap to E
            for e in range(w):
                i = (e - o) % n  # A[i, e] with i + o = e (mod n), i in I near its end
                if i >= w:
                    border[i - w, e] += band[w + o, i]
                i = e + o  # A[i, e] below the diagonal, i in I near its start
                if w <= i < n:
                    border[i - w, e] += band[w - o, i]
        a_ee = _corner(band, w)
        # A_II^-1 A_IE decays along the band into subnormal numbers, which are ~100x slower:
        # solve for A_IE + c instead (c = 1e-100; the error c A_II^-1 1 is below 1e-80, as
        # the unit diagonal and the 1e-12 regularisation bound A_II^-1 by ~1e12)
        m = b.shape[1]
        cols = np.empty((n - w, m + w), order="F")
        cols[:, :m] = b[w:]
        cols[:, m:] = border + _LIFT
        sol = _cholesky_solve(lower, cols)
        y, z = sol[:, :m], sol[:, m:]
        x_e = np.linalg.solve(a_ee - border.T @ z, b[:w] - border.T @ y)
        return np.r_[x_e, y - z @ x_e]

    free = np.ones(n) if pinned is None else (~pinned).astype(float)
    for shift in _SHIFTS:
        # a factorisation fails once the smallest eigenvalue is below ~n eps (a weak lambda on
        # 1e6 points): raising the free points' diagonal stiffens only the slowest moves
        try:
            x = solve(band if shift == 0 else band + np.outer(np.arange(2 * w + 1) == w, shift * free))
            return (eq[:, None] * x).reshape(shape)
        except (np.linalg.LinAlgError, ValueError):
            continue
    if n <= 2000:
        return (eq[:, None] * np.linalg.lstsq(dense(), b, rcond=None)[0]).reshape(shape)
    raise np.linalg.LinAlgError(f"the fairing step's band of {n} points could not be factorised")


def _corner(band, w):
    """The leading (w, w) block of the matrix of a cyclic band (no wrap inside it)."""
    a = np.zeros((w, w))
    for i in range(w):
        for j in range(w):
            a[i, j] = band[w + j - i, i]
    return a


def _cholesky_solve(lower, rhs):
    """Solve with the symmetric positive definite band in LAPACK's lower storage
    ``lower[k, j] = A[j + k, j]``; ``LinAlgError`` if not positive definite."""
    c, info = dpbtrf(lower, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError("band not positive definite")
    x, info = dpbtrs(c, rhs, lower=1)
    if info != 0 or not np.isfinite(x).all():
        raise np.linalg.LinAlgError("band solve failed")
    return x


def _normal_equations(jac, r0, n):
    """Gauss-Newton normal equations of the energy's residuals J d + r0: J^T J as a cyclic
    band (see ``_band_solve``), J^T r0, and the mean of the band's diagonal (its scale)."""
    hess = jac.gram(np.zeros((2 * _HALF_BAND + 1, n)))
    return hess, jac.rmatvec(r0), max(float(hess[_HALF_BAND].mean()), np.finfo(float).tiny)


def _with_fidelity(hess, fidelity, scale):
    """A copy of the band ``hess`` with the fidelity lambda h (a number) on its diagonal,
    plus 1e-12 x ``scale`` so that it factorises where the energy is flat."""
    a = hess.copy()
    a[_HALF_BAND] += fidelity + 1e-12 * scale
    return a


def _converge(p, p0, allowed, closed, lam, ends, movable, sigma, history, progress, local=None, kept_signs=None):
    """Gauss-Newton steps towards the fair state (see ``fair_points``) from the points
    ``p`` (Step 1 done), each point kept within ``allowed`` (n,) of ``p0``.  Stops once a
    step changes the turn curvature by at most ``_CONVERGED`` x its size (rms).

    ``local``: None, the energy weighted uniformly, lambda by the discrepancy; else
    (weights, lambda, about) of a settled run (``_local_weights``): the locally weighted
    energy at that fixed lambda, phi linearised about the settled points' curvature.
    ``kept_signs``: the turn signs the sign penalty holds (default: those of ``p``).
    Returns the points, lambda and phi's linearisation."""
    n = len(p)
    signs = turn_signs(p, closed)
    limit = sign_changes(signs, closed)
    side = _point_sides(signs if kept_signs is None else kept_signs, closed)  # kept, free at their changes
    inner = safe_tol(p0, allowed)
    if local is None:
        weights, target = None, sigma
        smooth = about = None  # lambda is fixed after the first steps, phi's linearisation once set
        adapt, settled_at = _ADAPT, None
    else:
        (weights, smooth, about), target = local, 0.0
        adapt, settled_at = 0, 0
    first = history[-1].iteration
    changes = []
    t = energy_tangents(p, *ends, closed, lam, False)
    for it in range(1, (_MAX_STEPS if local is None else _LOCAL_STEPS) + 1):
        normal = perp(t)
        k, dk, jac, r0, h, at, span = _linear_model(p, normal, closed, about, weights)
        hess, grad, scale = _normal_equations(jac, r0, n)
        offset = p - p0
        along = (offset * normal).sum(axis=1)
        root = np.sqrt(np.maximum(along * along - (offset * offset).sum(axis=1) + inner * inner, 0.0))
        lo, hi = np.where(movable, -along - root, 0.0), np.where(movable, -along + root, 0.0)
        unit = scale / h  # lambda in units of the energy's diagonal
        if smooth is None:
            smooth = 1e-3 * unit
        floor = _SIGN_MARGIN * np.sqrt(np.mean(k * k))
        rows = dk.row_norms()
        rho = _PENALTY * scale / np.maximum(rows, np.finfo(float).tiny) ** 2

        def solve(smooth, signed, pinned, value):
            a = _with_fidelity(hess, smooth * h, scale)  # (copied again by the solve: it eliminates the pinned points)
            b = -grad - smooth * h * along
            if signed.any():  # one-sided penalty: need * k >= floor
                on = np.where(signed, rho, 0.0)
                dk.gram(a, on)
                b = b + dk.rmatvec(on * (floor * need - k))
            return _band_solve(a, b, closed, pinned, value)

        def rms(d):
            e = offset + d[:, None] * normal
            return float(np.sqrt((e * e).sum(axis=1)[movable].mean())) if movable.any() else 0.0

        need = side[at]
        # the sign pattern's active set starts from the last step's rows that are still
        # near their floor (so the lambda search sees the constrained step)
        signed = kept & (need * k < 2 * floor) if it > 1 else np.zeros(len(at), dtype=bool)
        pinned, value = ~movable, np.zeros(n)
        tried = []
        for _ in range(_SEARCH if it <= adapt else 1):  # discrepancy: rms distance to the data = noise
            d = solve(smooth, signed, pinned, value)
            r = rms(d)
            if target <= 0 or r <= 0 or abs(np.log(r / target)) < 0.02 or it > adapt:
                break  # lambda is fixed after the first steps, so that the steps converge
            tried.append((np.log(smooth), np.log(r)))
            slope = -1.0 / 3.0  # d log r / d log lambda: secant once two tries are known
            if len(tried) > 1 and tried[-1][0] != tried[-2][0]:
                slope = float(np.clip((tried[-1][1] - tried[-2][1]) / (tried[-1][0] - tried[-2][0]), -1.0, -0.05))
            last, smooth = smooth, float(np.clip(smooth * np.exp(np.log(target / r) / slope), 1e-12 * unit, 1e6 * unit))
            if smooth == last:
                break  # lambda at its bound (the discs keep the points nearer than the noise): d stands
        for _ in range(_ROUNDS):  # the sign pattern and the discs as active sets
            lin = k + dk @ d
            now = (need != 0) & ((need * lin < floor) | (signed & (need * lin < 2 * floor)))
            out = movable & ~pinned & ((d < lo) | (d > hi))
            if (now == signed).all() and not out.any():
                break
            signed = now
            value = np.where(out, np.clip(d, lo, hi), value)
            pinned = pinned | out
            d = solve(smooth, signed, pinned, value)
        kept = signed
        d = np.clip(d, lo, hi)
        mode = "wrap" if closed else "nearest"
        turned = np.zeros(n)
        turned[at] = np.abs((dk @ d) * span)
        # trust region of the linear model ((6.2.7) linearised), point by point
        factor = np.minimum(1.0, _MAX_TURN / np.maximum(maximum_filter1d(turned, 5, mode=mode), 1e-300))
        best = None
        for _ in range(10):  # damp the step where it would break Step 1's sign pattern
            q = p + (factor * d)[:, None] * normal
            q = np.where((np.hypot(*(q - p0).T) > allowed)[:, None], p, q)
            s_q = turn_signs(q, closed)
            count = sign_changes(s_q, closed)
            if count <= limit:
                break
            if best is not None and count >= best[0]:
                # local damping no longer helps (its kinks break signs too): the best step,
                # or that step halved everywhere if it breaks fewer, to the guard
                half = p + (0.5 * best[2] * d)[:, None] * normal
                half = np.where((np.hypot(*(half - p0).T) > allowed)[:, None], p, half)
                if sign_changes(turn_signs(half, closed), closed) < best[0]:
                    best = (None, half, None)
                q, s_q = guard(p, best[1], closed, limit, old_signs=signs)
                break
            if best is None or count < best[0]:
                best = (count, q, factor)
            bad = np.zeros(n, dtype=bool)
            bad[at] = (need != 0) & (s_q[at] != need) & (s_q[at] != 0)
            if not bad.any():
                bad[at] = need == 0
            factor = np.where(maximum_filter1d(bad.astype(np.int8), 7, mode=mode) > 0, 0.25 * factor, factor)
        else:
            q, s_q = guard(p, q, closed, limit, old_signs=signs)
        p, signs = q, s_q
        limit = sign_changes(signs, closed)  # the count never rises from one step to the next
        k_new, span_new = _turn_curvature(p, closed)
        size = np.sqrt(np.mean(k_new * k_new))
        change = float(np.sqrt(np.mean((k_new - k) ** 2)) / size) if size > 0 else 0.0
        if settled_at is None and (change <= _SETTLED or it >= _FREEZE):
            # from the next step on: phi about these points' curvature, lambda searched once more
            settled_at, about, adapt = it, _about(k_new, span_new, closed), max(_ADAPT, it + 1)
        t = energy_tangents(p, *ends, closed, lam, False)
        history.append(_measure(first + it, angles_to_chords(p, t, closed), closed, signs, change))
        if progress is not None:
            progress(first + it, _MAX_STEPS + _LOCAL_STEPS)
        changes.append(change)
        if settled_at != it and (change <= _CONVERGED or (it >= _STALL_AFTER and change >= 0.9 * min(changes[-4:-1]))):
            break  # converged, or stalled (the sign penalty's active set cycles)
        if local is not None and it >= 3 and (change >= changes[-2] or it + np.log(_CONVERGED / change) / np.log(
                change / changes[-2]) > _LOCAL_STEPS):
            break  # at its linear rate (or rising) the change would not reach the criterion within the cap
    return p, smooth, about


def _local_weights(p, p0, closed, lam, ends, movable, sigma, smooth, about):
    """Local weights (n,) of the energy, by the intersection of confidence intervals over
    a ladder of lambdas (Lepski's rule; not a method of the book).

    About the settled points ``p`` the fair state's moves along the normals are linear in
    the data.  For lambda_m = ``smooth`` x 4^m, m = 3 .. -4 (least smooth first), the
    linearised fair state and its response to ``_PROBES`` draws of the noise ``sigma``
    give each point's offset and the noise of its differences between levels.  A point
    keeps the smoothest level whose offset lies within ``_KAPPA`` noise deviations of
    every less smooth level's: where the energy erodes a real feature (a dimple) the
    smoother levels part from the others beyond the noise, elsewhere they do not.  The
    log of the chosen lambda is averaged over ``_SPREAD`` points and the energy's rows
    weigh smooth / lambda_j, so smooth parts are smoothed harder than the discrepancy
    alone would and features less.
    """
    n = len(p)
    normal = perp(energy_tangents(p, *ends, closed, lam, False))
    _, _, jac, r0, h, _, _ = _linear_model(p, normal, closed, about)
    hess, grad, scale = _normal_equations(jac, r0, n)
    along = ((p - p0) * normal).sum(axis=1)
    noise = np.random.default_rng(0).normal(scale=sigma, size=(n, _PROBES))
    levels = smooth * 4.0 ** np.arange(_LADDER[0], _LADDER[1] - 1, -1)
    fits, spreads = [], []
    for level in levels:
        a = _with_fidelity(hess, level * h, scale)
        x = _band_solve(a, np.c_[-grad - level * h * along, level * h * noise], closed, ~movable, np.zeros(n))
        fits.append(x[:, 0])
        spreads.append(x[:, 1:].astype(np.float32))  # only compared against each other: half the memory
    choice = np.zeros(n, dtype=int)
    alive = np.ones(n, dtype=bool)
    for j in range(1, len(levels)):
        for m in range(j):
            sd = np.sqrt(((spreads[j] - spreads[m]) ** 2).mean(axis=1))
            alive &= np.abs(fits[j] - fits[m]) <= _KAPPA * sd
        choice = np.where(alive, j, choice)
    log_level = uniform_filter1d(np.log(levels)[choice], _SPREAD, mode="wrap" if closed else "nearest")
    return smooth / np.exp(log_level)


def _floor(p0, radius, sigma, closed):
    """The candidate under the fair state: a smoothing fit at the data (see ``_smoothing``)
    with residual sum of squares n sigma^2 (rms distance to the data = the noise, the fair
    state's discrepancy) or, where that moves a point beyond ``radius``, the largest one
    below it that does not (bisected in log; None if none tried does).  Also returns the
    fit at n sigma^2 itself and ``fit(s)``, the fit at any residual sum s (both None if
    the fit fails)."""
    n = len(p0)
    inner = safe_tol(p0, radius)
    fit = _smoothing(p0, closed)

    def within(f):
        return f if np.hypot(*(f - p0).T).max() <= inner else None

    top = n * sigma * sigma
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # fitpack's notes on its knot search
        try:
            smooth = fit(top)
            best = within(smooth)
            lo, hi = np.log(top) - 2 * np.log(10.0), np.log(top)  # down to 1e-2 n sigma^2
            for _ in range(_FLOOR_TRIES if best is None else 0):
                mid = 0.5 * (lo + hi)
                f = within(fit(np.exp(mid)))
                lo, hi, best = (mid, hi, f) if f is not None else (lo, mid, best)
        except (ValueError, np.linalg.LinAlgError):  # fitpack, or a band that does not factorise
            return None, None, None
    return best, smooth, fit


def _smoothing(p0, closed):
    """``fit(s)``: a smoothing fit of the points at their chord-length parameters whose
    residual sum of squares is s.  Up to 2000 points scipy's ``splprep`` (cubic, s its
    smoothing factor; its knot search grows ~n^2); above, the penalised fit of
    ``_penalised``, O(n) per solve."""
    n = len(p0)
    if n > _FLOOR_POINTS:
        return _penalised(p0, closed)
    q = np.vstack([p0, p0[:1]]) if closed else p0
    u = np.r_[0.0, np.cumsum(np.hypot(*np.diff(q, axis=0).T))]
    u /= u[-1]

    def fit(s):
        tck, _ = splprep(q.T, u=u, s=s, per=int(closed), quiet=2)
        return np.array(splev(u[:n], tck)).T

    return fit


def _penalised(p0, closed):
    """``fit(s)`` of ``_smoothing`` for many points: the points P minimising
    |P - Q|^2 + lam sum_j h_j |P''_j|^2 (P'' the second divided difference over chord
    length in units of the mean chord, h_j its share; cyclic when closed), a band of 5
    diagonals solved by ``_band_solve``, with lam found by secant steps on log |P - Q|^2
    against log lam (regula falsi once bracketed) to within 5 % of s (a discrete cubic
    smoothing spline)."""
    n, w = len(p0), _HALF_BAND
    h = np.hypot(*np.diff(np.vstack([p0, p0[:1]]) if closed else p0, axis=0).T)
    h = h / h.mean()
    hl, hr = (np.roll(h, 1), h) if closed else (h[:-1], h[1:])
    j = np.arange(n) if closed else np.arange(1, n - 1)
    share = 0.5 * (hl + hr)
    rows = np.stack([1 / hl, -(1 / hl + 1 / hr), 1 / hr], axis=1) / np.sqrt(share)[:, None]
    penalty = np.zeros((2 * w + 1, n))
    for a in range(3):
        for b in range(3):
            np.add.at(penalty[w + b - a], (j - 1 + a) % n, rows[:, a] * rows[:, b])
    seen = {}

    def solve(x):  # x = log lam -> (log residual sum, points)
        if x not in seen:
            band = np.exp(x) * penalty
            band[w] += 1.0
            f = _band_solve(band, p0, closed)
            seen[x] = (np.log(max(((f - p0) ** 2).sum(), 1e-300)), f)
        return seen[x]

    def fit(s):
        y = np.log(s)
        lo, hi = -np.inf, np.inf
        x = min(seen, key=lambda x: abs(seen[x][0] - y)) if seen else 4 * np.log(10.0)  # ~10 points' reach
        for _ in range(40):
            r, f = solve(x)
            if abs(r - y) <= 0.05 or not -60 < x < 60:
                return f
            lo, hi = (max(lo, x), hi) if r < y else (lo, min(hi, x))
            near = min((a for a in seen if a != x), key=lambda a: abs(a - x), default=None)
            slope = (seen[near][0] - r) / (near - x) if near is not None and seen[near][0] != r else 0.0
            x += np.clip((y - r) / slope, -3, 3) if slope > 0 else (3.0 if r < y else -3.0)  # secant
            if not lo < x < hi:  # regula falsi inside the bracket
                (ya, _), (yb, _) = solve(lo), solve(hi)
                x = lo + (hi - lo) * np.clip((y - ya) / (yb - ya), 0.1, 0.9)
        return f

    return fit


def _quiet_fit(fit, s):
    """``fit(s)`` of ``_floor`` without fitpack's notes; None if it fails."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return fit(s)
        except (ValueError, np.linalg.LinAlgError):  # fitpack, or a band that does not factorise
            return None


def _sign_projection(p0, radius, smooth, closed, want=None, movable=None):
    """Points within ``radius`` of ``p0`` with the turn signs ``want`` (default: those of
    the curve ``smooth``; each turn at least a quarter of its turn there, else 3%; free
    next to their sign changes), nearest to ``smooth`` in L1 along its normals, or None:
    each point moves along the normal of ``smooth``, the turns' sines linearised about
    the last solution, three times at most per margin, each a linear program (scipy's
    HiGHS) over the points within 16 of a turn that misses its sign (128, 1024 if that is
    infeasible; the others stay).  Not a
    method of the book: a start or a floor for the steps of §6.2.2 with no more
    inflections than ``want``.  Points not ``movable`` (n,) stay where they are."""
    movable = np.ones(len(p0), dtype=bool) if movable is None else movable
    for margin in _TURN_MARGINS:
        q = _project_signs(p0, radius, smooth, closed, margin, turn_signs(smooth, closed) if want is None else want,
                           movable)
        if q is not None:
            return q
    return None


def _project_signs(p0, radius, smooth, closed, margin, want, movable):
    """``_sign_projection`` onto the signs ``want``, the turns at least ``margin`` x the
    smooth fit's (and x 1e-3 of their rms)."""
    n = len(p0)
    target = sign_changes(want, closed)
    side = _point_sides(want, closed)
    tangent = (np.roll(smooth, -1, axis=0) - np.roll(smooth, 1, axis=0)) if closed else np.gradient(smooth, axis=0)
    normal = perp(tangent / np.hypot(*tangent.T)[:, None])
    at = np.arange(n) if closed else np.arange(1, n - 1)
    if not (side[at] != 0).any():
        return None

    def turns(q, rows):
        a, b = q[rows] - q[(rows - 1) % n], q[(rows + 1) % n] - q[rows]
        return a, b, cross(a, b) / (np.hypot(*a.T) * np.hypot(*b.T))

    least = np.abs(turns(smooth, np.arange(n))[2])
    least = margin * np.maximum(least, 1e-3 * np.sqrt(np.mean(least[at[side[at] != 0]] ** 2)))
    goal = ((smooth - p0) * normal).sum(axis=1)  # smooth's offsets along its normals
    inner = safe_tol(p0, radius)
    d = np.where(movable, np.clip(goal, -inner, inner), 0.0)
    box = np.where(movable, inner, 0.0)
    mode = "wrap" if closed else "constant"
    for _ in range(_LINEARISATIONS):
        rows = at[side[at] != 0]
        prev, nxt, need = (rows - 1) % n, (rows + 1) % n, side[rows]
        q = p0 + d[:, None] * normal
        a, b, sin = turns(q, rows)
        scale = 1.0 / (np.hypot(*a.T) * np.hypot(*b.T))
        # d sin / d d_j for j = i - 1, i, i + 1 (chord lengths held), times -need: A d <= rhs
        coef = np.stack([cross(-normal[prev], b), cross(normal[rows], b) - cross(a, normal[rows]),
                         cross(a, normal[nxt])], axis=1) * (scale * -need)[:, None]
        cols = np.stack([prev, rows, nxt], axis=1)
        rhs = need * sin - least[rows] + (coef * d[cols]).sum(axis=1)
        bad = need * sin < least[rows]
        x = d if not bad.any() else None
        for reach in _WINDOWS if x is None else ():  # only the points near a violated turn move
            mark = np.zeros(n, dtype=np.int8)
            mark[cols[bad].ravel()] = 1
            free = (maximum_filter1d(mark, 2 * reach + 1, mode=mode) > 0) & movable
            x = _window_lp(d, goal, box, coef, cols, rhs, free) if free.any() else None
            if x is not None:
                break
        if x is None:
            return None
        d = x
        q = p0 + d[:, None] * normal
        got = turn_signs(q, closed)
        if sign_changes(got, closed) <= target:
            return q
        stray = np.zeros(n, dtype=bool)
        stray[at] = (side[at] == 0) & (want[at] != 0) & (got[at] != want[at])
        if not (bad.any() or stray.any()):
            return None
        side[stray] = want[stray]  # a free turn beside a sign change that doubled it: held to its sign
    return None


def _window_lp(d, goal, box, coef, cols, rhs, free):
    """The linear program of ``_project_signs`` over the ``free`` moves, the others held
    at ``d``: min sum |d - goal| subject to coef . d[cols] <= rhs, |d| <= box; the new
    moves, or None if infeasible."""
    index = np.full(len(d), -1)
    index[free] = np.arange(free.sum())
    m = int(free.sum())
    touch = free[cols].any(axis=1)
    c, k = coef[touch], cols[touch]
    held = np.where(free[k], 0.0, c * d[k]).sum(axis=1)
    r = np.repeat(np.arange(len(c)), 3)
    inside = free[k].ravel()
    lin = sparse.coo_matrix((c.ravel()[inside], (r[inside], index[k].ravel()[inside])), shape=(len(c), 2 * m))
    eye = sparse.identity(m, format="csr")
    gap = sparse.bmat([[eye, -eye], [-eye, -eye]])  # |d - goal| <= t
    g = goal[free]
    res = linprog(np.r_[np.zeros(m), np.ones(m)], A_ub=sparse.vstack([lin, gap]).tocsr(),
                  b_ub=np.r_[rhs[touch] - held, g, -g], bounds=list(zip(-box[free], box[free])) + [(0, None)] * m,
                  method="highs")
    if res.status != 0:
        return None
    x = d.copy()
    x[free] = res.x[:m]
    return x


def _turn_curvature(p, closed):
    """Turn over the mean adjacent chord at the turning points (all points when closed),
    and those mean chords."""
    u, length = unit_chords(p, closed)
    if closed:
        span = 0.5 * (np.roll(length, 1) + length)
        return signed_angle(np.roll(u, 1, axis=0), u) / span, span
    span = 0.5 * (length[:-1] + length[1:])
    return signed_angle(u[:-1], u[1:]) / span, span


def _extrema(k, closed):
    """Number of strict local extrema of the sequence ``k`` (plateaus count once)."""
    d = np.sign(np.diff(np.r_[k, k[:1]] if closed else k))
    return sign_changes(d.astype(np.int8), closed)


def _curvature_tv(k, closed):
    return float(np.abs(np.diff(np.r_[k, k[:1]] if closed else k)).sum())


def _default_schedule(p0, p, radius, sigma, closed, lam, ends, movable, limit, progress):
    """The default schedule of ``fair_points`` from Step 1's points ``p``: the floor and the
    starts it offers, the Gauss-Newton steps (uniform, then local weights), the crossing
    guard, and the floor kept where it is fairer.  Returns (points, inflections,
    history, method)."""
    n = len(p0)
    signs = turn_signs(p, closed)

    def measure(it):
        t = energy_tangents(p, *ends, closed, lam, False)
        return _measure(it, angles_to_chords(p, t, closed), closed, signs)

    floor = target = projected = None
    if radius > 0 and n >= 4:
        floor, smooth, fit = _floor(p0, radius, sigma, closed)
        want = None if smooth is None else turn_signs(smooth, closed)
        fewer = want is not None and sign_changes(want, closed) < sign_changes(signs, closed)
        target = want if fewer else None  # the smooth fit's signs are kept where they have fewer changes
        if floor is not None:
            own = turn_signs(floor, closed)
            more = sign_changes(own, closed) > sign_changes(signs, closed)
            if more and n > _FLOOR_POINTS:  # the projection's linear programs grow faster than n
                floor = None
            elif more or not movable.all():  # onto Step 1's fewer signs; fixed points back in place
                floor = _sign_projection(p0, radius, floor, closed, signs if more else own, movable)
        if floor is not None and len(crossing_chords(floor, closed)):
            floor = None
        projected = None
        for factor in _REFERENCES if smooth is not None else ():  # the smoothest fit whose signs the discs allow
            ref = smooth if factor == 1 else _quiet_fit(fit, factor * len(p0) * sigma * sigma)
            if ref is None:
                continue
            ref_signs = turn_signs(ref, closed)
            if sign_changes(ref_signs, closed) >= sign_changes(signs, closed):
                break  # the less smooth fits have no fewer
            projected = _sign_projection(p0, radius, ref, closed, None, movable)
            if projected is not None and len(crossing_chords(projected, closed)):
                projected = None
            if projected is not None:
                target = ref_signs
                break
        for start in (floor, projected):
            if start is not None and sign_changes(turn_signs(start, closed), closed) < sign_changes(signs, closed):
                p, signs = start.copy(), turn_signs(start, closed)  # the steps start from the fewer inflections
    history, method = [measure(0)], "steps"
    if n >= (4 if closed else 5) and radius > 0:  # k_ss needs 5 points
        allowed = np.full(n, radius)
        with blas_single_thread():  # thousands of small band solves
            p, smooth, about = _converge(p, p0, allowed, closed, lam, ends, movable, sigma, history, progress,
                                         kept_signs=target)
            settled = len(history)
            if sigma > 0 and about is not None and history[-1].curvature_change <= _CONVERGED:
                weights = _local_weights(p, p0, closed, lam, ends, movable, sigma, smooth, about)
                q, _, _ = _converge(p, p0, allowed, closed, lam, ends, movable, sigma, history, progress,
                                    (weights, smooth, about), target)
                if history[-1].curvature_change <= _CONVERGED:
                    p = q
                else:  # the weighted steps did not converge: the uniformly weighted fair state stands
                    del history[settled:]
    p = uncross(p0, p, closed, limit)
    count = sign_changes(turn_signs(p, closed), closed)
    key = None
    for other in (floor, projected):
        if other is None:
            continue
        if key is None:
            key = (count, _curvature_tv(discrete_curvature(p, closed=closed), closed))
        o_key = (sign_changes(turn_signs(other, closed), closed),
                 _FLOOR_TV * _curvature_tv(discrete_curvature(other, closed=closed), closed))
        if o_key < key:  # fewer inflections, or as many and a far smaller curvature TV
            p, count, key, method = other, o_key[0], (o_key[0], o_key[1] / _FLOOR_TV), "splprep"
    return p, count, history, method


def fair_points(points, tol, *, iterations=FAIR_DEFAULTS["iterations"], mu=FAIR_DEFAULTS["mu"],
                lam=FAIR_DEFAULTS["lam"], noise=FAIR_DEFAULTS["noise"], closed=False, fixed=(), start_tangent=None,
                end_tangent=None, remove_inflections=True, progress=None):
    """Fair a planar point set within ``tol``: Algorithm 6.2.1 (§6.2) -> ``FairingResult``.

    Step 1 removes redundant inflections (§6.2.1).  Then, by default, points move along
    their normals as in (6.2.7) towards the *fair state* (see Notes) by Gauss-Newton
    steps; with ``iterations=N``, by N plain iterations of the book: the curvature heat
    step (6.2.3) and the point moves (6.2.4)-(6.2.7).  Either way every point stays
    within min(tol, 6 x noise) of its input (for any ``tol``; ``noise`` given or
    estimated), ``fixed`` points do not move, the number of inflections never rises and
    a polygon that does not cross itself is not made to.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Ordered points of a planar curve (n >= 2, no two consecutive ones equal; a
        repeated first point of a closed curve is dropped).
    tol : float
        Largest distance any point may move (> 0): the tau-neighbourhood of §6.2.2.
    iterations : int or None, optional
        None (default): the converging schedule, which stops on a stated criterion (see
        Notes).  An integer N >= 0: N plain iterations of (6.2.3)-(6.2.7); the book uses
        20 for even spacing and 60-80 for uneven, and this schedule needs O(n^2)
        iterations to converge (an explicit heat step moves a wander of m points by
        ~1/m^2 per iteration).  0 runs Step 1 only.
    mu : float, optional
        Smoothing factor of the heat step (6.2.3), in (0, 0.5); plain schedule only.
    lam : float, optional
        Combination constant lambda (> 0) of the optimal tangents (6.1.3)/(6.1.4).
    noise : float or None, optional
        Standard deviation (>= 0) of the points' offsets across the curve when it is known
        (a scanner's or digitiser's specification); None (default): estimated from the
        points by ``noise_level``, whose estimate from 100 points lies within ~0.7-1.5x
        the true value.  It sets the radius min(tol, 6 x noise) every point may move
        (both schedules, Step 1 included) and the fair state's discrepancy (the rms
        distance to the input); 0 declares the points exact: none moves.  Given, when its
        result keeps an inflection, the default schedule also runs with the estimate's
        discrepancy in the same discs and keeps that result if it has fewer, so giving
        the noise never leaves more inflections than estimating it.
    closed : bool, optional
        The points form a closed curve.
    fixed : sequence of int, optional
        Indices of points that must not move (negative ones count from the end).
    start_tangent, end_tangent : array_like, shape (2,), optional
        Tangent directions at the ends of an open curve (default: the circle through
        the first / last three points).
    remove_inflections : bool, optional
        Run Step 1 (§6.2.1); without it the inflection count of the input is kept as the
        limit.
    progress : callable, optional
        ``progress(step, total)`` after each step (``total``: the cap of 30 + 10 steps, or N).

    Returns
    -------
    FairingResult
        The faired points, their tangents and biarc spline, displacements, the history of
        each step and the fairness figures before and after.

    Raises
    ------
    ValueError
        If the points are not an (n, 2) array of finite numbers with n >= 2 and distinct
        consecutive points; ``tol`` is not a finite number > 0; ``mu`` is not in
        (0, 0.5); ``lam`` is not finite and > 0; ``noise`` is neither None nor a finite
        number >= 0; ``iterations`` is neither None nor an integer >= 0; a ``fixed``
        index is out of range or not an integer; a closed curve is given end tangents;
        ``progress`` is not callable.

    Warns
    -----
    RuntimeWarning
        The default schedule ended before its convergence criterion: stalled (the sign
        penalty's active set cycling, or lambda at its floor where the discs and signs
        keep the points nearer to the data than the noise), or at 30 steps.  Measured
        (``benchmarks.bench_fairing.convergence_census``): 59 of 300 random noisy curves,
        46 of them with rms noise above 0.3 x the point spacing; none of the benchmark's
        280 family curves; a tolerance of 2 x the noise (many points held at their discs)
        often.  Not raised when the floor's result is kept.  Dense scans whose curvature
        noise is ~1e4 x the curve's (1e6 points, noise ~0.2 x their spacing) stall after
        ~16 steps barely fairer.

    Notes
    -----
    Wang & Wang, Computational Geometry, §6.2, Algorithm 6.2.1: discrete curvature
    (6.2.1)/(6.2.2), curvature smoothing (6.2.3), new chord angles (6.2.4)-(6.2.6) and
    point moves along the normals (6.2.7), each clamped to the tol-disc of its input
    point.

    The default schedule makes (6.2.3) implicit and global: the fair state is the set
    of points P minimising

        E(P) = sum_j w_j h_j (phi(k)_ss)_j^2  +  lambda h sum_i |P_i - Q_i|^2,
        phi(k) = k0 arctan(k / k0)

    where w_j are local weights (below; first all 1), k_j is the turn curvature (turn
    angle over the mean adjacent chord), k0 the mean |k| (total turn over length),
    phi(k)_ss the second divided difference of phi(k) over arc length, h_j its share of
    arc length, Q the input points and h their mean spacing: every point carries the
    same noise, so each counts once however unevenly
    they are spaced.  phi is k where |k| << k0 and k0 (pi / 2 - k0 / k), a multiple of
    the radius of curvature, where |k| >> k0: a rounded tip whose radius grows with the
    square of arc length (an ellipse's vertex, a leading edge) costs little, while
    wiggles on flat parts pay as k_ss.  phi is linearised about kb, the curvature of the
    settled points (see below) over 3 turning points, so that E is quadratic in k and a
    noise spike cannot make itself cheap.  Subject to: every point within
    r = min(tol, 6 x sigma) of its input, fixed points fixed, the turn signs kept (a
    one-sided penalty, free at their sign changes; see the floor below) and no step adding
    an inflection (damped locally, else undone point by point by ``turns.guard``).
    Since phi(k)_ss, not phi(k)_s, is penalised, phi may vary linearly for free.  lambda
    follows from the discrepancy principle: the rms distance to the input equals the
    noise sigma (``noise``, else ``noise_level(Q)``), so clean samples of a smooth curve
    (noise ~ 0) are left nearly alone, which keeps real curvature such as a leading edge.

    Each step linearises (6.2.7) for all points at once (moves d along the normals turn
    chord (j, j+1) by (cross(u, N_{j+1}) d_{j+1} - cross(u, N_j) d_j) / l) and solves the
    normal equations, a band of 9 diagonals (cyclic when closed), by a banded Cholesky
    factorisation in O(n).  While the points are noisy, phi's linearisation would follow
    the noise, so the first steps minimise instead sum_j w_j h_j (k_ss)_j^2 with
    w_j = 1 / (k_j^2 + k0^2)^2 from the current points (k_j the largest |k| of the three
    around j): curvature varying relative to its size.  Once a step changes the
    curvature by at most 0.3 of its size (or at step 6) the points count as settled and
    E takes over, lambda searched once more.  lambda adapts during the first 3 steps;
    then the Gauss-Newton steps converge linearly (about 0.7 a step; over-relaxing them
    made the sign penalty's active set cycle).  The schedule stops once a step changes
    the turn curvature by at most 1e-3 of its size (both rms over the points,
    ``history[-1].curvature_change``), or when that change stalls (from step 15 on, no
    smaller than 0.9 x the least of the three before), at the latest after 30 steps.

    One lambda for the whole curve spends the discrepancy on the bias at a narrow feature
    (a limacon's dimple) and under-smooths the rest.  So, once converged with w = 1, the
    local weights w_j = lambda / lambda_j follow from Lepski's rule (intersection of
    confidence intervals; ``_local_weights``): about the converged points, the fair states
    for lambda_m = lambda x 4^m, m = 3 .. -4, are linear in the data; each point takes the
    smoothest lambda_m whose offset along the normal lies within 3.5 noise deviations (from
    16 fixed draws of the noise sigma) of every less smooth one's, and log lambda_j is the
    mean of those over 11 points.  Gauss-Newton steps at the same lambda then converge to
    the weighted E, at most 10 of them; if they would not converge (judged by their linear
    rate), the uniformly weighted fair state stands.  The weights fall to ~0.03-0.2 on a
    dimple and rise to ~100 on smooth runs: the data decide where the curve is smooth.

    The floor (curves of 4 points or more; not a method of the book; with ``fixed``
    points only through the projections below, which keep them in place): a smoothing
    spline whose rms distance to the data is sigma (the fair state's discrepancy),
    lowered where that leaves the discs of radius r: scipy's ``splprep`` up to 2000
    points, above them a discrete cubic smoothing spline by banded solves (O(n) each,
    ``_penalised``).  Its turn signs are the ones the sign penalty keeps, when they have
    fewer sign changes than Step 1's; when the floor has more inflections than Step 1, it
    is projected onto Step 1's turn signs within the discs (``_sign_projection``; up to
    2000 points, as its linear programs grow faster than n).  The
    steps start from whichever has the fewest inflections: Step 1, the floor, or the
    projection of the data onto the turn signs of the smoothest of the fits at 8, 4, 2
    and 1 x n sigma^2 that has fewer sign changes than Step 1 and whose signs the discs
    allow (linear programs on the turns linearised, over the points near a turn that
    misses its sign, ``_sign_projection``; those signs are then the ones kept: on dense
    data the fit at n sigma^2 still wiggles).  At the end the floor, or that
    projection, replaces the steps' result when it has fewer inflections, or as many and
    less than half its curvature TV (the noisy ellipse at tol = 2 x noise: TV 5-14
    instead of 18-33 on 4 of 10 seeds; a cosine-spaced airfoil section: TV(k) 0.45-2.1 x
    the true curve's instead of 11-65 x).  A smaller margin would reward the floor's
    bias: it flattens curvature peaks, and keeping it for any smaller TV raised the
    curvature error on the benchmark family up to 3.6x.

    Examples
    --------
    >>> import numpy as np
    >>> from geomspline.fairing import FAIR_DEFAULTS, fair_points
    >>> t = np.linspace(0.0, np.pi, 60)
    >>> arc = 2.0 * np.c_[np.cos(t), np.sin(t)]
    >>> noisy = arc + np.random.default_rng(1).normal(scale=0.003, size=arc.shape)
    >>> result = fair_points(noisy, 0.02)
    >>> result.inflections_before > 0, result.inflections_after
    (True, 0)
    >>> bool(result.max_displacement <= 0.02)
    True
    >>> bool(result.curvature_tv_after < 0.1 * result.curvature_tv_before)
    True
    >>> bool(result.history[-1].curvature_change <= 1e-3)
    True

    The book's plain schedule, 20 iterations of (6.2.3)-(6.2.7):

    >>> plain = fair_points(noisy, 0.02, iterations=20, mu=FAIR_DEFAULTS["mu"])
    >>> plain.iterations, plain.inflections_after
    (20, 0)
    """
    p0 = as_points(points, closed=closed)
    tol = positive(tol, "tol")
    if not (np.isfinite(mu) and 0.0 < mu < 0.5):
        raise ValueError(f"mu must lie in (0, 0.5), got {mu!r}")
    if not (np.isfinite(lam) and lam > 0):
        raise ValueError(f"lam must be a finite number > 0, got {lam!r}")
    if closed and (start_tangent is not None or end_tangent is not None):
        raise ValueError("a closed curve takes no end tangents")
    noise = None if noise is None else non_negative(noise, "noise")
    if iterations is not None and (int(iterations) != iterations or iterations < 0):
        raise ValueError(f"iterations must be an integer >= 0 or None, got {iterations!r}")
    if progress is not None and not callable(progress):
        raise ValueError("progress must be callable(iteration, total)")
    n = len(p0)
    fix = fixed_indices(fixed, n)
    k_before = discrete_curvature(p0, closed=closed)
    before = sign_changes(turn_signs(p0, closed), closed)
    sigma = _noise(p0, closed) if noise is None else noise
    radius = min(tol, _NOISE_FACTOR * sigma)  # the bound of every move, Step 1's too
    p = remove_redundant(p0, radius, closed, fix) if remove_inflections and radius > 0 else p0.copy()
    movable = np.ones(n, dtype=bool)
    movable[fix] = False
    ends = (start_tangent, end_tangent)
    if iterations is not None:
        signs = turn_signs(p, closed)

        def measure(it):
            t = energy_tangents(p, *ends, closed, lam, False)
            return _measure(it, angles_to_chords(p, t, closed), closed, signs)

        history, method = [measure(0)], "plain"
        for it in range(int(iterations) if n >= 3 and radius > 0 else 0):
            p, signs = _iterate(p, p0, closed, mu, lam, ends, movable, radius, signs)
            history.append(measure(it + 1))
            if progress is not None:
                progress(it + 1, int(iterations))
        p = uncross(p0, p, closed, before)
    else:
        run = _default_schedule(p0, p, radius, sigma, closed, lam, ends, movable, before, progress)
        if noise is not None and run[1] > 0 and radius > 0:
            # the noise given is never worse than its estimate: the same discs, the estimate's
            # discrepancy, and the fewer inflections kept (the given noise's on a tie)
            other = _default_schedule(p0, p, radius, _noise(p0, closed), closed, lam, ends, movable, before, None)
            if other[1] < run[1]:
                run = other
        p, _, history, method = run
        last = history[-1]
        if last.curvature_change > _CONVERGED and method == "steps":
            warnings.warn(f"fair_points stopped after {last.iteration} steps without converging (the last changed "
                          f"the curvature by {last.curvature_change:.2g} of its size, converged: <= {_CONVERGED:g}); "
                          f"the points are fairer, not at the fair state", RuntimeWarning, stacklevel=2)
    k_after = discrete_curvature(p, closed=closed)
    after = sign_changes(turn_signs(p, closed), closed)
    # the delivered spline keeps its tangents between the chords: exactly the polygon's inflections
    t = energy_tangents(p, start_tangent, end_tangent, closed, lam, True)
    spline = spline_through(p, t, closed)
    d = p - p0
    return FairingResult(points=p, tangents=t, spline=spline, displacement=np.hypot(d[:, 0], d[:, 1]),
                         history=tuple(history), iterations=history[-1].iteration,
                         inflections_before=before, inflections_after=after,
                         curvature_tv_before=_curvature_tv(k_before, closed),
                         curvature_tv_after=_curvature_tv(k_after, closed),
                         extrema_before=_extrema(k_before, closed), extrema_after=_extrema(k_after, closed),
                         noise=sigma, radius=radius, method=method)
