"""Automatic fairing of planar point sets (§6.2, Algorithm 6.2.1).

Two schedules after the inflection removal of §6.2.1 (``inflections``):

* The book's plain iterations (``iterations=N``; ``plain``): optimal tangents (6.1.4), discrete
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

Layers, one per module: ``results`` (the records and figures returned), ``plain`` (the
book's schedule), ``model`` (the linearised energy and its band), ``optimiser`` (the
Gauss-Newton steps), ``noise`` (the noise estimate and Lepski's local weights),
``floor`` (the smoothing fit and the sign projection), ``repair`` (curvature spikes
repaired window by window) and this driver; the band solves are
``geomspline.core.banded``'s, shared with §6.1.
"""

import warnings

import numpy as np

from ..core._blas import blas_single_thread
from ..biarc import angles_to_chords, energy_tangents, spline_through
from ..inflections import fixed_indices, remove_redundant
from ..core.turns import crossing_chords, sign_changes, turn_signs, uncross
from ..core.validation import as_points, non_negative, positive
from .floor import (FLOOR_POINTS, SLIDE_GAPS, penalised, placed_on_fit, quiet_fit, sign_projection, smoothest_within,
                    smoothing_floor, unspiked)
from .model import END_SHARE, Problem, turn_curvature
from .noise import estimated_noise, local_weights, noise_level
from .optimiser import CONVERGED, coarse, converge
from .plain import iterate
from .repair import despiked, end_flips, normal_residuals
from .results import (FAIR_DEFAULTS, FAIRNESS, FairingResult, FairingStep, curvature_roughness, curvature_tv,
                      discrete_curvature, extrema, fairing_step, fairness_text)

__all__ = ["FAIR_DEFAULTS", "FAIRNESS", "FairingResult", "FairingStep", "curvature_roughness", "discrete_curvature",
           "fair_points", "fairness_text", "noise_level"]


_NOISE_FACTOR = 6.0  # points move at most this many estimated noise deviations (and tol)
_FLOOR_TV = 2.0  # the floor replaces the steps' result at as many inflections if this x its curvature TV is smaller
_FLOOR_TV_OPEN = 4.0  # ... on an open curve, whose dense ends the floor flattens most
_TURN_TV = 10.0  # the run from the input is kept at one or two more inflections if this x its TV is smaller
_STEPS_TV = 2.0  # ... and the steps' result stands at a given tangent against a fit with this x its TV (10: 88.5 %,
# 3: 89.5 %, 2: 89.7 % of 3 draws of the tangent census below splprep's error; 2 lost one draw, ag36 lower seed 2)
_PROGRAM_POINTS = 20000  # the sign projection's linear programs up to this many points (above: the placements only)
_TURN_WINDOW = 120  # above FLOOR_POINTS points the run from the input is made on this many points at a given end
_TURN_HOLD = 4  # ... with this many of the first run's points next to the window held fixed
_REFERENCES = (8.0, 4.0, 2.0, 1.0)  # smoothing factors (x n sigma^2) of the fits whose turn signs the projection tries
_OFF_RMS = 1.15  # the repaired result counts as bent off the data where its residuals' rms is over this x the noise
_OFF_AC = 0.1  # ... and their lag-1 autocorrelation over this (``_off_the_data``)
_WIDEST_TV = 1.5  # ... and then gives way to the smoothest fit within the discs, repaired, at this x its TV
# (and nearer the data; glyph census: 2 -> 1.5 also 'G' contour 0 run 5, 1.62 -> 1.04 x the true TV)
_STEADY = 1.25  # a free end's curvature rises steadily where its TV is at most this x its range (``_free_rise``)
_DENSE_RUN = 0.3  # a free end's rise is taken over its chords below this x the median and one more (``_tv_of``)


def _default_schedule(problem, p, sigma, limit, progress):
    """The default schedule of ``fair_points`` from Step 1's points ``p``: the floor and the
    starts it offers, the Gauss-Newton steps (uniform, then local weights), the crossing
    guard, and the floor kept where it is fairer.  Returns (points, inflections,
    history, method)."""
    p0, radius, closed, movable = problem.p0, problem.radius, problem.closed, problem.movable
    n = len(p0)
    signs = turn_signs(p, closed)
    given = problem.given  # the fits' ends ignore given tangents: no start there

    floor = target = projected = widest = None
    halve = False
    if radius > 0 and n >= 4:
        floor, smooth, fit = smoothing_floor(p0, radius, sigma, closed, movable)
        if floor is not None and n <= FLOOR_POINTS:  # the smoothest fit within the discs
            widest = (lambda promising=None: smoothest_within(p0, radius, sigma, fit, promising), floor)  # (sought where the steps are spiky)
        want = None if smooth is None else turn_signs(smooth, closed)
        fewer = want is not None and sign_changes(want, closed) < sign_changes(signs, closed)
        target = want if fewer else None  # the smooth fit's signs are kept where they have fewer changes
        if floor is not None:
            own = turn_signs(floor, closed)
            more = sign_changes(own, closed) > sign_changes(signs, closed)
            if more and n > FLOOR_POINTS:  # the projection's linear programs grow faster than n
                floor = None
            elif more or (n > FLOOR_POINTS and not movable.all()):  # onto Step 1's fewer signs; fixed points back
                floor = sign_projection(p0, radius, floor, closed, signs if more else own, movable)  # (``smoothing``'s
                # fit up to FLOOR_POINTS already passes through them; projected onto its own signs, a dense pinned
                # end's fit came back kinked: mjp712rev lower, census pinned ends, TV 3.1 -> 0.63 x the true one)
        if floor is not None and len(crossing_chords(floor, closed)):
            floor = None
        projected, tried, spare = None, [], None
        even = penalised(p0, closed, even=True) if n > FLOOR_POINTS and smooth is not None else None
        smoothest = None if smooth is None else quiet_fit(fit, _REFERENCES[0] * n * sigma * sigma)
        halve = smoothest is not None and coarse(smoothest, sigma, closed)
        for factor in _REFERENCES if smooth is not None else ():  # the smoothest fit whose signs the discs allow
            ref = smoothest if factor == _REFERENCES[0] else smooth if factor == 1 else quiet_fit(
                fit, factor * len(p0) * sigma * sigma)
            if ref is None:
                continue
            ref_signs = turn_signs(ref, closed)
            changes = sign_changes(ref_signs, closed)
            if changes >= sign_changes(signs if projected is None else target, closed):
                break  # the less smooth fits have no fewer (than Step 1, or than the fit taken)
            best = None
            for f in (fit, even) if n > FLOOR_POINTS else ():  # the points put on a fit in order, held to the
                q = None if f is None else placed_on_fit(f, p0, radius, factor * n * sigma * sigma, closed, movable)[0]
                got = None if q is None or len(crossing_chords(q, closed)) else turn_signs(q, closed)  # discs: O(n)
                if got is not None and (best is None or sign_changes(got, closed) < sign_changes(best[1], closed)):
                    best = (q, got)  # the fewer of the two fits' (the half ellipse of 100,000 points: 8 / 0)
            if best is not None and sign_changes(best[1], closed) <= changes:  # the fit's signs: as the projection's
                projected, target = best
                continue
            if best is not None and (spare is None or sign_changes(best[1], closed) < sign_changes(spare[1], closed)):
                spare = best  # a few more (the weights' wiggles): kept if the programs fail
            if n > _PROGRAM_POINTS:  # the projection's programs: 84 s on a half ellipse of 100,000 points
                continue
            q = _projected(p0, radius, ref, closed, movable, SLIDE_GAPS[:1])
            if q is not None:  # taken; the next less smooth fit too if it has fewer sign changes still (the
                projected, target = q, ref_signs  # smoother fit's extra ones were then its own, not the data's)
                continue
            if projected is not None:
                break
            tried.append((changes, ref, ref_signs))
        bar = sign_changes(target, closed) if projected is not None else np.inf
        for changes, ref, ref_signs in tried:  # the smoother fits that failed, at the wider gaps: only for fewer
            q = _projected(p0, radius, ref, closed, movable, SLIDE_GAPS[1:]) if changes < bar else None  # changes
            if q is not None:
                projected, target = q, ref_signs
                break
        if spare is not None and sign_changes(spare[1], closed) < sign_changes(signs if projected is None else target,
                                                                               closed):
            projected, target = spare
        for start in (floor, projected) if not given else ():
            if start is not None and sign_changes(turn_signs(start, closed), closed) < sign_changes(signs, closed):
                p, signs = start.copy(), turn_signs(start, closed)  # the steps start from the fewer inflections
    history = [fairing_step(0, angles_to_chords(p, problem.tangents(p), closed), closed, signs)]
    method = "steps"
    if n >= (4 if closed else 5) and radius > 0:  # k_ss needs 5 points
        with blas_single_thread():  # thousands of small band solves
            p, smooth, about = converge(problem, p, sigma, history, progress, kept_signs=target, halve=halve)
            settled = len(history)
            if sigma > 0 and about is not None and history[-1].curvature_change <= CONVERGED:
                weights = local_weights(problem, p, sigma, smooth, about)
                q, _, _ = converge(problem, p, sigma, history, progress, (weights, smooth, about), target, halve)
                if history[-1].curvature_change <= CONVERGED:
                    p = q
                else:  # the weighted steps did not converge: the uniformly weighted fair state stands
                    del history[settled:]
    p = uncross(p0, p, closed, limit)
    steps = p
    count = sign_changes(turn_signs(p, closed), closed)
    key, margin = None, _FLOOR_TV if closed else _FLOOR_TV_OPEN
    for other in (floor, projected):
        if other is None:
            continue
        if key is None:
            key = (count + _end_flips(p, problem), _tv_of(p, problem))
        o_count = sign_changes(turn_signs(other, closed), closed)
        o_key = (o_count + _end_flips(other, problem), margin * _tv_of(other, problem))
        # at a given tangent the steps stand against one or two fewer inflections (counted with the end
        # turns) at _STEPS_TV times their curvature TV: the fits ignore the tangent (nm19 upper's end 44,680 vs -250)
        spiky = given and o_key[0] < key[0] <= o_key[0] + 2 and _STEPS_TV * key[1] < o_key[1] / margin
        if o_key < key and not spiky:  # fewer inflections, or as many and a far smaller curvature TV
            p, count, key, method = other, o_count, (o_key[0], o_key[1] / margin), "splprep"
    rough = p if given else steps  # (no tangent given: the steps' spikes, also where the floor, key, was kept over them)
    smoother = None if widest is None else unspiked(p0, rough, radius, *widest, closed, movable, problem.tangents,
                                                    lambda k: _free_rise(k, problem, steady=True))
    if smoother is not None and (p is rough or (sign_changes(turn_signs(smoother, closed), closed) <= count
                                                and _tv_of(smoother, problem) < key[1])):
        p, method = smoother, "splprep"
    converged = method == "steps" and 0 < history[-1].curvature_change <= CONVERGED  # (0: every point put back)
    p = despiked(p0, p, radius, closed, movable, converged, problem.end_tangents, limit)
    r = normal_residuals(p0, p, closed) if widest is not None and not given and movable.all() else None
    if r is not None and _off_the_data(r, sigma):
        q = widest[0]()  # bent off the data: the smoothest fit within the discs, repaired, where far fairer
        q = None if q is None else despiked(p0, q, radius, closed, movable, False)  # and nearer the data
        r_q = None if q is None else normal_residuals(p0, q, closed)
        if q is not None and not len(crossing_chords(q, closed)) and (r_q * r_q).sum() < (r * r).sum():
            q_count = sign_changes(turn_signs(q, closed), closed)
            if (q_count, _WIDEST_TV * _whole_tv(q, problem)) < (sign_changes(turn_signs(p, closed), closed),
                                                                _whole_tv(p, problem)):
                p, count, method = q, q_count, "splprep"
    return p, count, history, method


def _off_the_data(r, sigma):
    """Whether the input points' offsets ``r`` from a result (``repair.normal_residuals``)
    look like a curve bent off the data rather than noise about it: their rms over
    ``_OFF_RMS`` x the noise ``sigma`` and their lag-1 autocorrelation over ``_OFF_AC``
    (one-signed runs).  A fair state that levels a true curvature ramp, or keeps a wave the
    repair could not take out, leaves such residuals."""
    square = float((r * r).sum())
    if not (sigma > 0 and square > 0):
        return False
    return bool(square > len(r) * (_OFF_RMS * sigma) ** 2 and (r[1:] * r[:-1]).sum() > _OFF_AC * square)


def _whole_tv(p, problem):
    """The curvature TV of ``p`` at the tangents of ``problem``, the ends' rises too (unlike
    ``_tv_of``: between two repaired states, neither is the flat floor it guards against)."""
    return curvature_tv(discrete_curvature(p, problem.tangents(p), closed=problem.closed), problem.closed)


def _end_flips(p, problem):
    """The given-tangent ends of an open curve whose end turn (``model.end_turns``) has the
    other sign than the turn next to it: an inflection at the given tangent that the turn
    signs do not see (the floor, blind to the tangent, was kept for its fewer turn sign
    changes with such an end: nm19 upper's end curvature 44,680 against a true -250)."""
    return end_flips(p, problem.end_tangents) if problem.given else 0


def _with_tangent_turns(problem, p0, sigma, before, run):
    """At a given end tangent, the default schedule also from the input points (Step 1
    skipped), its result ``run`` replaced where that has fewer inflections counting an end
    turning against its neighbour (``_end_flips``), as many and a smaller ``_tv_of``, or one
    or two more and under a tenth of its ``_tv_of`` (a near-zero end turn against a near-zero
    neighbour counts as a flip: the cubic of the tests, seeds 2 and 7, kept end spikes of TV
    36 and 22 x the true curve's against 0.91 and 0.94 x; e545 upper, 7.2 x against 0.54 x).
    Step 1 sees only the polygon's turns: where the last chords are shorter than the noise
    it removes the inflection near an end that the given tangent needs, and the count it
    leaves is the limit no later step may exceed (sg6041 upper: end curvature 116 against
    a true 12).  The limit ``before`` stays the input's, so the count never rises.

    Above ``FLOOR_POINTS`` points the second run is made only on ``_TURN_WINDOW`` points at
    each given end (``_end_window``), the rest held at ``run``'s points: the run from the
    whole input cost 2.4 x the first on a 1e5-point half ellipse, and where it differs is at
    the ends.  A window is kept by the same rule, at no more than ``_STEPS_TV`` x ``run``'s
    ``_tv_of`` (the tests' cubic at 3000 points kept windows with 3 fewer inflections at 20-75 x
    it), with no more inflections than the input and no crossing."""
    closed = problem.closed
    def key(q):
        return (sign_changes(turn_signs(q, closed), closed) + _end_flips(q, problem), _tv_of(q, problem))

    def better(b, a):
        (a, tv_a), (b, tv_b) = a, b
        return (b, tv_b) < (a, tv_a) or (a < b <= a + 2 and _TURN_TV * tv_b < tv_a)

    n = len(p0)
    if n <= FLOOR_POINTS or n < 4 * _TURN_WINDOW:
        other = _default_schedule(problem, p0.copy(), sigma, before, None)
        return other if better(key(other[0]), key(run[0])) else run
    p, best = run[0], key(run[0])
    for end in (0, 1):
        if problem.ends[end] is None:
            continue
        q = _end_window(problem, p0, p, sigma, end)
        k = key(q)
        if (better(k, best) and k[1] <= _STEPS_TV * best[1] and sign_changes(turn_signs(q, closed), closed) <= before
                and not len(crossing_chords(q, closed))):
            p, best = q, k
    if p is run[0]:
        return run
    return (p, sign_changes(turn_signs(p, closed), closed)) + tuple(run[2:])


def _end_window(problem, p0, p, sigma, end):
    """``p`` with its first (end 0) or last (end 1) ``_TURN_WINDOW`` points replaced by the
    default schedule run on them from the input ``p0`` (Step 1 skipped), its given tangent
    at that end and ``_TURN_HOLD`` of ``p``'s points next to the window held fixed, so the
    window joins ``p`` with its turns (fixed points of ``problem`` in it stay fixed)."""
    w, h = _TURN_WINDOW, _TURN_HOLD
    part = slice(0, w + h) if end == 0 else slice(len(p0) - w - h, len(p0))
    held = slice(w, w + h) if end == 0 else slice(0, h)
    movable = problem.movable[part].copy()
    q0 = p0[part].copy()
    q0[held] = p[part][held]
    movable[held] = False
    ends = (problem.ends[0], None) if end == 0 else (None, problem.ends[1])
    sub = Problem(q0, problem.radius, False, problem.lam, ends, movable)
    limit = sign_changes(turn_signs(q0, False), False)
    q = _default_schedule(sub, q0.copy(), sigma, limit, None)[0]
    out = p.copy()
    out[part] = q
    return out


def _projected(p0, radius, ref, closed, movable, gaps):
    """``sign_projection`` of the points onto the turn signs of the fit ``ref``, the points
    slid along it to chords of at least ``gaps`` x its mean chord; None where it fails or
    crosses itself."""
    q = sign_projection(p0, radius, ref, closed, None, movable, gaps)
    return None if q is None or len(crossing_chords(q, closed)) else q


def _tv_of(p, problem):
    """The curvature TV by which the floor and the steps are compared, at the tangents of
    ``problem`` (its end tangents, if given): on an open curve, less the rise over the
    first and last ``END_SHARE`` of the points at a free end, from the curvature where that
    share ends to its largest excursion from it there.  There the floor flattens a dense
    leading edge most, and a rise to a peak is what a correct nose has; what is left counts
    the spikes and kinks (a fixed end's rise is the kink its noisy fixed point forces, and
    counts in full).  The rise is taken to the peak, not to the end point: the figure's
    end curvature (the circle through the last three points) falls short of a steep rise's
    last value (0.64 x the true one at the clean census surfaces' leading edges, median),
    and the dip counted twice made the flat floor win against a steeper nose (e387 lower
    of tests/data/airfoils, seed 4, once its dense end was held: 0.59 x splprep's error
    against the floor's 1.00 x).  Where an end's chords below ``_DENSE_RUN`` x the median
    run past that share, the rise is taken over them and one more: a dense nose spans them
    (census, free ends: s102s and n64110 lower, 33 and 26 points, kept the floor's flat nose,
    the steps' rise over 5 points counted past the share's 3 and 2)."""
    k = discrete_curvature(p, problem.tangents(p), closed=problem.closed)
    return curvature_tv(k, problem.closed) - _free_rise(k, problem)


def _free_rise(k, problem, steady=False):
    """The rise of the curvature ``k`` that ``_tv_of`` leaves out at each free end of
    ``problem``, over its first ``END_SHARE`` of the points or its dense chords and one more;
    ``steady``: only where the curvature over twice as many points and 2 more has a TV of at
    most ``_STEADY`` x its range (a rise, not a zigzag: ``floor.unspiked``)."""
    if problem.closed:
        return 0.0
    share = max(1, int(END_SHARE * len(k)))
    dense = problem.chords < _DENSE_RUN * problem.median_chord
    rise = 0.0
    for v, i, tangent, d in ((k, 0, problem.ends[0], dense), (k[::-1], -1, problem.ends[1], dense[::-1])):
        end = min(max(share, len(d) if d.all() else int(np.argmin(d)) + 1), len(k) - 1)
        if not problem.movable[i] or tangent is not None:
            continue
        w = v[:2 * end + 2]
        if not (steady and np.abs(np.diff(w)).sum() > _STEADY * np.ptp(w)):
            rise += np.abs(v[:end] - v[end]).max()
    return rise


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
        (``benchmarks.bench_fairing.convergence_census``): 53 of 300 random noisy curves,
        42 of them with rms noise above 0.3 x the point spacing; none of the benchmark's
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
    they are spaced, save the end point of a free open end whose end chord is below half the
    median chord (a dense leading edge), which counts 16 x: moved alone it straightened the
    curvature's rise to the nose (``model.Problem.fidelity``; airfoil census, free ends:
    77 -> 79 % below splprep's error, median ratio 0.92 -> 0.89x).  phi is k where
    |k| << k0 and k0 (pi / 2 - k0 / k), a multiple of the radius of curvature, where
    |k| >> k0: a rounded tip whose radius grows with the square of arc length (an
    ellipse's vertex, a leading edge) costs little, while wiggles on flat parts pay as
    k_ss.  Where an open end's tangent is given, the turn
    from it to the end chord over half that chord (2 alpha / l, the end curvature of
    (6.2.2)) joins the turning points, so that the fair state meets the tangent without a
    spike; there the floor offers no start (its ends ignore the tangent), the floor and the
    steps are compared at the given tangents (an end turning against its neighbour counted
    as an inflection, ``_end_flips``), the schedule runs a second time from the input
    points (Step 1, blind to the tangent, removes the inflection near a dense end that the
    tangent needs) and the fewer inflections so counted are kept (``_with_tangent_turns``;
    airfoil census with true end tangents: 82 / 77 % -> 90 / 88 % below splprep's error /
    within 1.15 x the true TV; above 2000 points that second run is made on 120 points at
    each given end, the rest held: 1e5 points 2.2-3.5 x -> 1.25-1.3 x the free ends' time), and an end whose neighbour a step holds in
    place is held too where moving alone would widen its curvature jump (``optimiser``).  phi is linearised about kb, the curvature of the
    settled points (see below) over 3 turning points, so that E is quadratic in k and a
    noise spike cannot make itself cheap; on the first and last 10 % of an open curve's
    turning points its slope is at least 0.005 (|k| >= 14 k0), so that a dense leading
    edge's curvature variation is not free.  Subject to: every point within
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
    Where the noise is coarse against the spacing (``optimiser.coarse``: the third-order
    term the linearisation neglects, (sqrt(2) sigma / l)^3 / 3 at the median chord, over
    the mean |turn| of the smoothest reference fit, 8 x n sigma^2 below), a step that adds
    an inflection is first tried at half its length, and damped locally only if that adds
    one too: there every step breaks the turn signs all along the curve, and the local
    damping left kinks (glyph census of issue 28, 3 draws: 31 -> 26 of 285 curves missing
    a target, the 'g' inner run 1.12 -> 0.35 x splprep's error).

    One lambda for the whole curve spends the discrepancy on the bias at a narrow feature
    (a limacon's dimple) and under-smooths the rest.  So, once converged with w = 1, the
    local weights w_j = lambda / lambda_j follow from Lepski's rule (intersection of
    confidence intervals; ``local_weights``): about the converged points, the fair states
    for lambda_m = lambda x 4^m, m = 3 .. -4, are linear in the data; each point takes the
    smoothest lambda_m whose offset along the normal lies within 3.5 noise deviations (from
    16 fixed draws of the noise sigma) of every less smooth one's, and log lambda_j is the
    mean of those over 11 points.  Gauss-Newton steps at the same lambda then converge to
    the weighted E, at most 10 of them; if they would not converge (judged by their linear
    rate) or stall (a step whose every point the guard puts back), the uniformly weighted
    fair state stands.  The weights fall to ~0.03-0.2 on a dimple and rise to ~100 on
    smooth runs: the data decide where the curve is smooth.

    The floor (curves of 4 points or more; not a method of the book; with ``fixed``
    points through them, weighted 1e4 x, and then through the projections below, which
    keep them in place): a smoothing
    spline whose rms distance to the data is sigma (the fair state's discrepancy),
    lowered where that leaves the discs of radius r: scipy's ``splprep`` up to 2000
    points, above them a discrete cubic smoothing spline by banded solves (O(n) each,
    ``penalised``).  Its turn signs are the ones the sign penalty keeps, when they have
    fewer sign changes than Step 1's; when the floor has more inflections than Step 1, it
    is projected onto Step 1's turn signs within the discs (``sign_projection``; up to
    2000 points, as its linear programs grow faster than n).  The
    steps start from whichever has the fewest inflections: Step 1, the floor, or the
    projection of the data onto the turn signs of the smoothest of the fits at 8, 4, 2
    and 1 x n sigma^2 that has fewer sign changes than Step 1 and whose signs the discs
    allow (linear programs on the turns linearised, over the points near a turn that
    misses its sign, ``sign_projection``; those signs are then the ones kept: on dense
    data the fit at n sigma^2 still wiggles; where the spacing is near the noise and
    chords go backwards along the fit, the points first slide along it into order, since
    moves along the normals alone folded the polygon there: a dense noisy limacon of
    2000 points kept 144 sign changes instead of its 2; the next less smooth fit's signs
    are taken in turn while they have fewer sign changes still and the discs allow them
    (the smoother fit's extra ones are then its own: the limacon's 8 x fit had 4, the 4 x
    one its 2); each chord then advances at least
    0.1 x the mean chord, and where that meets no margin for a fit smoother than the one
    taken, with fewer sign changes than it, at least 0.3 x: on short chords the turns swing
    with the least move along the normals, and a five-lobed flower of 5000 points kept 28
    sign changes instead of its 10).  The turns asked for are at least a quarter of the
    fit's, else 3 %, else 3 % of its mean over 9 points, else 0.3 %: a convex answer may
    exist only with turns near 0 where the discs bind (the noisy ellipse at tol = 2 x
    noise, seed 9, kept 2 inflections).  Above 2000 points each fit is first tried
    without programs (``placed_on_fit``, O(n)): the points go to their feet on the fit's
    polyline, slid along it into order (each at least 0.1 x its mean chord past the one
    before, within what the foot's distance leaves of its disc), the fit pulled towards
    the points whose feet lie beyond their discs by weights spread over its reach; points
    on a polyline in order turn as it does, so they take the fit's signs.  It is tried on
    the fit by the points' chord lengths and on one by chord lengths evened out where the
    spacing is below the noise (noisy chords weight its second differences at random: a
    half ellipse of 20,000 points with noise 1.5 x its spacing kept 1916 sign changes of
    its 0 in 51 s, 100,000 points 7219 in 84 s; now 0 in 0.8 s and 7.6 s), the fewer
    sign changes kept; the programs only where neither holds the fit's signs, and only up
    to 20,000 points.  At the end the floor, or that
    projection, replaces the steps' result when it has fewer inflections, or as many and
    less than half its curvature TV (the noisy ellipse at tol = 2 x noise: TV 5-14
    instead of 18-33 on 4 of 10 seeds; a cosine-spaced airfoil section: TV(k) 0.45-2.1 x
    the true curve's instead of 11-65 x).  A smaller margin would reward the floor's
    bias: it flattens curvature peaks, and keeping it for any smaller TV raised the
    curvature error on the benchmark family up to 3.6x.  On an open curve the margin is
    a quarter: the floor flattens a dense end's peak (a leading edge) most, and at half
    it was kept on the airfoil census (issue 28) where the steps' curvature error was lower.
    For the same reason an open curve's TV is compared less its rise over the first
    and last 10 % of the points at a free end, to its peak there (``_tv_of``): a rise to a
    nose is no spike, and counted it made the flat floor win (airfoil census: free / tangent
    ends 68 / 67 % -> 73 / 71 % below splprep's error).  Where the steps are over 8 x
    the floor's TV (``floor.unspiked``), the smoothest fit within the discs takes their
    place, and with no tangent given also the floor's where the floor was kept over them
    and the fit is fairer by ``_tv_of`` with no more inflections (the cosine-spaced NACA
    0012 upper surface at tol 0.3: TV(k) median 0.50 -> 0.38 x the true curve's); on an
    open curve with no fixed point the floor itself, on the steps' turn signs, is taken
    first where it is so much fairer: the widest fit cut a free end's nose by up to the
    disc radius (airfoil census, free ends, 3 draws: 337 -> 340 of 390 below splprep's
    error; held-out files 318 -> 331 of 426).  The
    steps' TV is taken there less a free end's rise where it is steady (``_free_rise``: a
    rise, not a zigzag): the flat fits are no bar for a nose (airfoil census, free ends:
    108 -> 112 of 130 below splprep's error, with the dense end's windows of reach 3).

    Last, curvature spikes are repaired (``repair.despiked``; not a method of the book; up
    to 2000 points): the points around the largest curvature jumps move within their discs
    (and within the largest move so far) to the least-varying curvature over windows of
    13-33 points, each window kept when it lowers the curvature TV by 1 % or more and adds
    no inflection or crossing; on a converged fair state whose largest jump is at most 8 x
    its rms curvature, only where it also cuts the TV over the window to 0.7 of it, 0.3
    where the window meets an open end (a spike or wiggle, not a smoothly varying
    curvature).  Windows stay off points denser than half the median spacing (a leading
    edge); beside a fixed end of an open curve its two neighbours, then the nearest, move
    to the least k_ss over their window first (a noisy fixed point forces a bend, which the
    fair state put into a hump of the curvature beside it; the least k_s levelled the rise
    to a leading edge there).  Last, at a given end tangent whose end turn has the other sign than its
    neighbour (the inflection the tangent needs, a spike where the last chord is short
    against the noise), the end's own windows may move that inflection next to the end
    where the curvature TV falls by a fifth: counted with the end turns, the inflections
    do not rise; the same windows run where the given end's |k| is over 4 x each
    neighbour's (a one-signed spike), the end's neighbour alone first (``repair.despiked``).
    On the glyph census of issue 28 this took the share within 1.15 x the true TV
    from 55 % to 95 % (88 % with 0.3 away from the ends too).
    Where the repaired result is bent off the data (the input points' offsets along its
    normals rms over 1.15 x the noise and one-signed in runs, lag-1 autocorrelation over
    0.1; no tangent given, no fixed point), the smoothest fit within the discs, repaired
    too, takes its place if it is nearer the data (a smaller sum of squared offsets) and has
    fewer inflections, or as many and under 2 / 3 of the curvature TV (the whole TV, the
    ends' rises too: both are repaired states, neither the flat floor ``_tv_of`` guards
    against): glyph census 91 -> 94 of 95 within 1.15 x the true TV.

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
    def figure_k(q):  # the fairness figure's curvature: at the optimal tangents held to the given ends
        return discrete_curvature(q, closed=closed, start_tangent=start_tangent, end_tangent=end_tangent)

    k_before = figure_k(p0)
    before = sign_changes(turn_signs(p0, closed), closed)
    sigma = estimated_noise(p0, closed) if noise is None else noise
    radius = min(tol, _NOISE_FACTOR * sigma)  # the bound of every move, Step 1's too
    p = remove_redundant(p0, radius, closed, fix) if remove_inflections and radius > 0 else p0.copy()
    movable = np.ones(n, dtype=bool)
    movable[fix] = False
    ends = (start_tangent, end_tangent)
    if iterations is not None:
        signs = turn_signs(p, closed)

        def measure(it):
            t = energy_tangents(p, *ends, closed, lam, False)
            return fairing_step(it, angles_to_chords(p, t, closed), closed, signs)

        history, method = [measure(0)], "plain"
        for it in range(int(iterations) if n >= 3 and radius > 0 else 0):
            p, signs = iterate(p, p0, closed, mu, lam, ends, movable, radius, signs)
            history.append(measure(it + 1))
            if progress is not None:
                progress(it + 1, int(iterations))
        p = uncross(p0, p, closed, before)
    else:
        problem = Problem(p0, radius, closed, lam, ends, movable)
        run = _default_schedule(problem, p, sigma, before, progress)
        if noise is not None and run[1] > 0 and radius > 0:
            # the noise given is never worse than its estimate: the same discs, the estimate's
            # discrepancy, and the fewer inflections kept (the given noise's on a tie)
            other = _default_schedule(problem, p, estimated_noise(p0, closed), before, None)
            if other[1] < run[1]:
                run = other
        if problem.given and remove_inflections and radius > 0:
            run = _with_tangent_turns(problem, p0, sigma, before, run)
        p, _, history, method = run
        last = history[-1]
        if last.curvature_change > CONVERGED and method == "steps":
            warnings.warn(f"fair_points stopped after {last.iteration} steps without converging (the last changed "
                          f"the curvature by {last.curvature_change:.2g} of its size, converged: <= {CONVERGED:g}); "
                          f"the points are fairer, not at the fair state", RuntimeWarning, stacklevel=2)
    k_after = figure_k(p)
    after = sign_changes(turn_signs(p, closed), closed)
    # the delivered spline keeps its tangents between the chords: exactly the polygon's inflections
    t = energy_tangents(p, start_tangent, end_tangent, closed, lam, True)
    spline = spline_through(p, t, closed)
    d = p - p0
    return FairingResult(points=p, tangents=t, spline=spline, displacement=np.hypot(d[:, 0], d[:, 1]),
                         history=tuple(history), iterations=history[-1].iteration,
                         inflections_before=before, inflections_after=after,
                         curvature_tv_before=curvature_tv(k_before, closed),
                         curvature_tv_after=curvature_tv(k_after, closed),
                         extrema_before=extrema(k_before, closed), extrema_after=extrema(k_after, closed),
                         noise=sigma, radius=radius, method=method)

