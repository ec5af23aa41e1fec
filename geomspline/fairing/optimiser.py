"""The Gauss-Newton steps of the converging schedule towards the fair state (§6.2,
``fair_points``' Notes): each step linearises (6.2.7) about the points (``model``),
searches lambda by the discrepancy principle in the first steps, keeps the turn signs
and the discs as active sets, and is damped where it would add an inflection.
"""

import numpy as np
from scipy.ndimage import maximum_filter1d

from ..core.banded import band_solve
from ..biarc import angles_to_chords
from ..core.planar import dot, norm, perp, signed_angle, unit_chords
from ..core.turns import guard, safe_tol, sign_changes, turn_signs
from .model import linear_model, normal_equations, phi_about, turn_curvature, with_fidelity
from .plain import point_sides
from .results import fairing_step

__all__ = ["CONVERGED", "coarse", "converge"]

CONVERGED = 1e-3  # converged: a step changes the curvature by <= this x its size (rms both)
_MAX_STEPS = 30  # Gauss-Newton steps at most (each a few O(n) banded solves)
_SEARCH = 8  # secant steps at most for the discrepancy's lambda ...
_ADAPT = 3  # ... in each of the first steps only
_FREEZE = 6  # the relative weights give way to phi at this step at the latest (then plain Gauss-Newton)
_SETTLED = 0.3  # ... or once a step changes the curvature by <= this x its size (rms both)
_STALL_AFTER = 15  # from this step on, a change no smaller than 0.9 x the least of the last 3 ends it
_ROUNDS = 12  # active-set rounds at most (the discs; 4 left moves past them, clipped into kinks) ...
_SIGN_ROUNDS = 4  # ... the sign pattern's in the first of them only (more cycle: fewer runs converge)
_SIGN_MARGIN = 1e-3  # a kept turn sign needs |k| >= this x rms k in the linear model
_PENALTY = 100.0  # weight of the one-sided sign penalty, relative to the energy's diagonal
_MAX_TURN = 0.5  # rad: largest turn change of one step (trust region of the linear model)
_DAMPINGS = 10  # rounds at most of damping a step locally where it breaks the sign pattern
_LOCAL_STEPS = 10  # Gauss-Newton steps at most to the locally weighted fair state (then the uniform one stands)


def converge(problem, p, sigma, history, progress, local=None, kept_signs=None, halve=False):
    """Gauss-Newton steps towards the fair state (see ``fair_points``) from the points
    ``p`` (Step 1 done), each point kept within ``problem.radius`` of ``problem.p0``,
    one ``FairingStep`` appended to ``history`` per step.  Stops once a step changes
    the turn curvature by at most ``CONVERGED`` x its size (rms), or stalls.

    ``local``: None, the energy weighted uniformly, lambda by the discrepancy (the rms
    distance to the data = ``sigma``); else (weights, lambda, about) of a settled run
    (``noise.local_weights``): the locally weighted energy at that fixed lambda, phi
    linearised about the settled points' curvature.  ``kept_signs``: the turn signs the
    sign penalty holds (default: those of ``p``).  ``halve``: a step that breaks the sign
    pattern is tried at half its length before it is damped locally (``coarse``).  Returns
    the points, lambda and phi's linearisation."""
    closed = problem.closed
    signs = turn_signs(p, closed)
    limit = sign_changes(signs, closed)
    side = point_sides(signs if kept_signs is None else kept_signs, closed)  # kept, free at their changes
    if local is None:
        weights, target = None, sigma
        smooth = about = None  # lambda is fixed after the first steps, phi's linearisation once set
        adapt, settled_at = _ADAPT, None
    else:
        (weights, smooth, about), target = local, 0.0
        adapt, settled_at = 0, 0
    first = history[-1].iteration
    changes, kept = [], None
    t = problem.tangents(p)
    for it in range(1, (_MAX_STEPS if local is None else _LOCAL_STEPS) + 1):
        step = _Linearised(problem, p, t, side, about, weights)
        if smooth is None:
            smooth = 1e-3 * step.unit
        # the sign pattern's active set starts from the last step's rows that are still
        # near their floor (so the lambda search sees the constrained step)
        signed = kept & (step.need * step.k < 2 * step.floor) if it > 1 else np.zeros(len(step.at), dtype=bool)
        d, smooth = _discrepancy(step, smooth, signed, target, it <= adapt)
        d, kept = _active_sets(step, d, smooth, signed)
        q, signs = _damped(problem, p, step, d, signs, limit, halve)
        q, signs = _ends_with_neighbours(problem, p, q, signs, limit)
        if local is not None and np.array_equal(q, p):
            break  # every point put back: the weighted steps stall (a change of 0 is no convergence)
        p = q
        limit = sign_changes(signs, closed)  # the count never rises from one step to the next
        k_new, span_new = turn_curvature(p, closed, problem.end_tangents)
        size = np.sqrt(np.mean(k_new * k_new))
        change = float(np.sqrt(np.mean((k_new - step.k) ** 2)) / size) if size > 0 else 0.0
        if settled_at is None and (change <= _SETTLED or it >= _FREEZE):
            # from the next step on: phi about these points' curvature, lambda searched once more
            settled_at, about, adapt = it, phi_about(k_new, span_new, closed), max(_ADAPT, it + 1)
        t = problem.tangents(p)
        history.append(fairing_step(first + it, angles_to_chords(p, t, closed), closed, signs, change))
        if progress is not None:
            progress(first + it, _MAX_STEPS + _LOCAL_STEPS)
        changes.append(change)
        if _stops(changes, it, settled_at == it, local is not None):
            break
    return p, smooth, about


class _Linearised:
    """One step's linear model about the points ``p`` (tangents ``t``): the turn
    curvature ``k`` at the turning points ``at`` and its derivative ``dk``, the normal
    equations of the energy, the moves' bounds [lo, hi] along the normals (the discs),
    and the sign penalty's floor, weight and the signs ``need`` it holds."""

    def __init__(self, problem, p, t, side, about, weights):
        n, closed = len(p), problem.closed
        self.closed, self.movable, self.fidelity = closed, problem.movable, problem.fidelity
        self.normal = perp(t)
        self.k, self.dk, jac, r0, self.h, self.at, self.span = linear_model(p, self.normal, closed, about, weights,
                                                                                problem.end_tangents)
        self.hess, self.grad, self.scale = normal_equations(jac, r0, n)
        self.offset = p - problem.p0
        self.along = dot(self.offset, self.normal)  # (numpy's sum over rows of two is slow)
        inner = safe_tol(problem.p0, problem.allowed)
        root = np.sqrt(np.maximum(self.along ** 2 - dot(self.offset, self.offset) + inner * inner, 0.0))
        self.lo = np.where(self.movable, -self.along - root, 0.0)
        self.hi = np.where(self.movable, -self.along + root, 0.0)
        self.unit = self.scale / self.h  # lambda in units of the energy's diagonal
        self.floor = _SIGN_MARGIN * np.sqrt(np.mean(self.k * self.k))
        self.rho = _PENALTY * self.scale / np.maximum(self.dk.row_norms(), np.finfo(float).tiny) ** 2
        self.need = side[self.at]

    def solve(self, smooth, signed, pinned, value):
        """Moves d minimising the linearised energy at lambda ``smooth``, with the
        one-sided penalty need * k >= floor on the ``signed`` rows, ``pinned`` moves at
        ``value``."""
        fidelity = smooth * self.h * self.fidelity
        a = with_fidelity(self.hess, fidelity, self.scale)  # (a copy, the solve's to overwrite)
        b = -self.grad - fidelity * self.along
        if signed.any():
            on = np.where(signed, self.rho, 0.0)
            self.dk.gram(a, on)
            b = b + self.dk.rmatvec(on * (self.floor * self.need - self.k))
        return band_solve(a, b, self.closed, pinned, value, overwrite=True)

    def rms(self, d):
        """The rms distance of the moved points to the data."""
        e = self.offset + d[:, None] * self.normal
        return float(np.sqrt(dot(e, e)[self.movable].mean())) if self.movable.any() else 0.0


def _discrepancy(step, smooth, signed, target, search):
    """Moves d at lambda ``smooth``; when ``search``, lambda is first moved by secant steps
    in log lambda until the moved points' rms distance to the data is ``target`` (the
    discrepancy principle).  Returns d and lambda."""
    pinned, value = ~step.movable, np.zeros(len(step.movable))
    tried = []
    for _ in range(_SEARCH if search else 1):
        d = step.solve(smooth, signed, pinned, value)
        r = step.rms(d)
        if target <= 0 or r <= 0 or abs(np.log(r / target)) < 0.02 or not search:
            break  # lambda is fixed after the first steps, so that the steps converge
        tried.append((np.log(smooth), np.log(r)))
        slope = -1.0 / 3.0  # d log r / d log lambda: secant once two tries are known
        if len(tried) > 1 and tried[-1][0] != tried[-2][0]:
            slope = float(np.clip((tried[-1][1] - tried[-2][1]) / (tried[-1][0] - tried[-2][0]), -1.0, -0.05))
        last = smooth
        smooth = float(np.clip(smooth * np.exp(np.log(target / r) / slope), 1e-12 * step.unit, 1e6 * step.unit))
        if smooth == last:
            break  # lambda at its bound (the discs keep the points nearer than the noise): d stands
    return d, smooth


def _active_sets(step, d, smooth, signed):
    """The sign pattern and the discs as active sets, ``_ROUNDS`` at most: rows whose
    linearised turn falls below its floor are penalised (in the first ``_SIGN_ROUNDS``),
    moves past their disc pinned at its edge, and the step solved again.  Returns d and
    the penalised rows."""
    pinned, value = ~step.movable, np.zeros(len(d))
    for r in range(_ROUNDS):
        lin = step.k + step.dk @ d
        now = (step.need != 0) & ((step.need * lin < step.floor) | (signed & (step.need * lin < 2 * step.floor)))
        now = now if r < _SIGN_ROUNDS else signed
        out = step.movable & ~pinned & ((d < step.lo) | (d > step.hi))
        if (now == signed).all() and not out.any():
            break
        signed = now
        value = np.where(out, np.clip(d, step.lo, step.hi), value)
        pinned = pinned | out
        d = step.solve(smooth, signed, pinned, value)
    return d, signed


def _trust_factor(step, d, n):
    """Per point, the share of the moves ``d`` that turns no chord near it by more than
    ``_MAX_TURN`` (the trust region of the linear model, point by point)."""
    turned = np.zeros(n)
    turned[step.at] = np.abs((step.dk @ d) * step.span)
    mode = "wrap" if step.closed else "nearest"
    return np.minimum(1.0, _MAX_TURN / np.maximum(_window_max(turned, 2, mode), 1e-300))


def _window_max(a, reach, mode):
    """``maximum_filter1d(a, 2 reach + 1, mode=mode)`` (mode "wrap" or "nearest") by
    ``2 reach`` maxima of shifted copies: the same values, a tenth of its time on short
    windows."""
    n = len(a)
    if n <= 2 * reach:
        return maximum_filter1d(a, 2 * reach + 1, mode=mode)
    pad = np.concatenate([a[n - reach:], a, a[:reach]] if mode == "wrap" else
                         [np.repeat(a[:1], reach), a, np.repeat(a[-1:], reach)])
    out = pad[:n].copy()
    for s in range(1, 2 * reach + 1):
        np.maximum(out, pad[s:s + n], out=out)
    return out


def _moved(problem, p, share, normal):
    """``p`` moved by ``share`` (n,) along the normals, a point that would leave its disc
    left where it is."""
    q = p + share[:, None] * normal
    r = problem.radius  # (``allowed``: the radius at every point)
    off = q - problem.p0
    dist = norm(off)  # within 1e-15 of ``hypot``'s (~5x dearer) where no square under- or overflows: ``hypot``
    near = np.nonzero(~((np.abs(dist - r) > 1e-12 * r) & (dist > 1e-150) & (dist < 1e150)))[0]  # decides the rest
    out = dist > r
    out[near] = np.hypot(off[near, 0], off[near, 1]) > r
    q[out] = p[out]
    return q


def coarse(fit, sigma, closed):
    """Whether the noise ``sigma`` is coarse against the spacing of the points ``fit`` (a
    smooth fit to the data): the third-order term that (6.2.7) linearised neglects, the turn
    of a chord whose ends move a noise deviation each apart, (sqrt(2) sigma / l)^3 / 3 at the
    median chord l, exceeds the fit's mean |turn|.  Then the linearised steps break the turn
    signs all along the curve, and damped locally they leave kinks.  (Census of issue 28, 3
    draws, the fit at 8 n sigma^2: DejaVu glyph runs, noise 0.4 x the spacing, 1.1-23 x;
    airfoil surfaces median 0.003 x, at most 1.5 x.)"""
    u, length = unit_chords(fit, closed)
    turn = signed_angle(np.roll(u, 1, axis=0), u) if closed else signed_angle(u[:-1], u[1:])
    spacing = float(np.median(length)) if len(turn) else 0.0
    return bool(spacing > 0 and (np.sqrt(2.0) * sigma / spacing) ** 3 / 3.0 > np.abs(turn).mean())


def _damped(problem, p, step, d, signs, limit, halve=False):
    """The step ``d`` (clipped to the discs, within the trust region) taken (``halve``: if it
    breaks the sign pattern, at half its length once: an eighth of the neglected terms), damped by 4
    near the turns where it breaks the sign pattern until it adds no inflection; when
    local damping stops helping (its kinks break signs too), the best try, or that try
    halved everywhere if it breaks fewer, goes to ``turns.guard``.  Returns the points
    and their turn signs."""
    closed, n = problem.closed, len(p)
    mode = "wrap" if closed else "nearest"
    d = np.clip(d, step.lo, step.hi)
    factor = _trust_factor(step, d, n)
    best = None
    held = step.need != 0
    for r in range(_DAMPINGS):
        q = _moved(problem, p, factor * d, step.normal)
        s_q = turn_signs(q, closed)
        count = sign_changes(s_q, closed)
        if count <= limit:
            return q, s_q
        if halve and not r:
            half = _moved(problem, p, 0.5 * factor * d, step.normal)
            s_half = turn_signs(half, closed)
            if sign_changes(s_half, closed) <= limit:
                return half, s_half
        if best is not None and count >= best[0]:
            half = _moved(problem, p, 0.5 * best[2] * d, step.normal)
            if sign_changes(turn_signs(half, closed), closed) < best[0]:
                best = (None, half, None)
            return guard(p, best[1], closed, limit, old_signs=signs)
        if best is None or count < best[0]:
            best = (count, q, factor)
        bad = np.zeros(n, dtype=np.int8)
        s_at = s_q[step.at]
        bad[step.at] = held & (s_at != step.need) & (s_at != 0)
        if not bad.any():
            bad[step.at] = ~held
        factor = np.where(_window_max(bad, 3, mode) > 0, 0.25 * factor, factor)
    return guard(p, q, closed, limit, old_signs=signs)


def _ends_with_neighbours(problem, p, q, signs, limit):
    """``q`` (turn signs ``signs``) with a given-tangent end put back where its neighbour
    was kept in place (by the guard or the discs) and the end's move alone widens the jump
    of turn curvature from the end to its neighbour, unless that leaves more than ``limit``
    sign changes: the end's move was solved with its neighbour's, and alone it turns the
    end chord away from the tangent (repeated steps so walked a leading edge's end turn
    from 91 to -99 against a true 96).  Returns the points and their turn signs."""
    if not problem.given:
        return q, signs
    out = None
    for (end, nb), tangent in zip(((0, 1), (-1, -2)), problem.ends):
        if tangent is None or not problem.movable[nb] or not (q[nb] == p[nb]).all() or (q[end] == p[end]).all():
            continue
        jump = [abs(np.subtract(*turn_curvature(x, False, problem.end_tangents)[0][[end, nb]])) for x in (p, q)]
        if jump[1] > jump[0]:
            out = q.copy() if out is None else out
            out[end] = p[end]
    if out is None:
        return q, signs
    s_out = turn_signs(out, False)
    return (out, s_out) if sign_changes(s_out, False) <= limit else (q, signs)


def _stops(changes, it, settling, local):
    """Whether the steps end after step ``it`` with the curvature ``changes`` so far:
    converged, or stalled (the sign penalty's active set cycles); a locally weighted run
    also where, at its linear rate (or rising), the change would not reach the criterion
    within its cap.  Not on the step where the points settle (``settling``)."""
    change = changes[-1]
    if not settling and (change <= CONVERGED or (it >= _STALL_AFTER and change >= 0.9 * min(changes[-4:-1]))):
        return True
    return local and it >= 3 and (change >= changes[-2] or it + np.log(CONVERGED / change) / np.log(
        change / changes[-2]) > _LOCAL_STEPS)
