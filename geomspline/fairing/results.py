"""The records ``fair_points`` returns and the figures they report (§6.2): the
discrete curvature (6.2.1)/(6.2.2), E_crv and E_arc of §6.1.1, the one fairness figure.
"""

from dataclasses import dataclass

import numpy as np

from ..core.arcspline import ArcSpline
from ..biarc import DEFAULT_LAM, angles_to_chords, energy_tangents
from ..core.turns import sign_changes
from ..core.validation import as_points, as_unit_vectors

__all__ = ["FAIR_DEFAULTS", "FAIRNESS", "FairingResult", "FairingStep", "curvature_roughness", "discrete_curvature",
           "fairness_text"]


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
        at the points (``discrete_curvature``, with the optimal tangents (6.1.4) held to
        the end tangents given to ``fair_points``), input and result.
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


def _input(points, tangents, closed, ends=(None, None)):
    p = as_points(points, closed=closed)
    t = energy_tangents(p, *ends, closed, DEFAULT_LAM, False) if tangents is None else as_unit_vectors(tangents, len(p))
    return p, t


def discrete_curvature(points, tangents=None, *, closed=False, start_tangent=None, end_tangent=None):
    """Discrete curvature (n,) at the points: k_i = (k_i^- + k_i^+) / 2 by (6.2.1)/(6.2.2).

    Open ends take k_0^+ and k_n^-.  ``tangents`` default to the optimal ones (6.1.4),
    held to ``start_tangent`` / ``end_tangent`` where given.
    """
    p, t = _input(points, tangents, closed, (start_tangent, end_tangent))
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


def fairing_step(iteration, angles, closed, signs, change=float("nan")):
    return FairingStep(iteration, _roughness(*angles), _arc_energy(*angles, closed),
                       sign_changes(signs, closed), float(change))


def extrema(k, closed):
    """Number of strict local extrema of the sequence ``k`` (plateaus count once)."""
    d = np.sign(np.diff(np.r_[k, k[:1]] if closed else k))
    return sign_changes(d.astype(np.int8), closed)


def curvature_tv(k, closed):
    return float(np.abs(np.diff(np.r_[k, k[:1]] if closed else k)).sum())
