"""The floor under the default schedule (not a method of the book): a smoothing fit held
to the points' discs (scipy's ``splprep``, or a banded penalised fit on many points),
and the projection of points onto a fit's turn signs: by linear programs
(``sign_projection``), or, in O(n) at any size, by putting the points on the fit in order
along it (``placed_on_fit``).
"""

import warnings

import numpy as np
from scipy import sparse
from scipy.interpolate import splev, splprep
from scipy.ndimage import maximum_filter1d, uniform_filter1d
from scipy.optimize import linprog

from ..core.banded import band_solve
from ..core.planar import cross, perp
from ..core.turns import crossing_chords, safe_tol, sign_changes, turn_signs
from .model import END_SHARE, HALF_BAND
from .plain import point_sides
from .results import curvature_tv, discrete_curvature

__all__ = ["FLOOR_POINTS", "SLIDE_GAPS", "on_fit", "penalised", "placed_on_fit", "quiet_fit", "sign_projection", "held",
           "smoothest_within", "smoothing", "smoothing_floor", "unspiked"]


FLOOR_POINTS = 2000  # splprep's candidate up to this many points (its knot search grows ~n^2: 0.5 s at 5000)
_TURN_MARGINS = ((0.25, 1), (0.03, 1), (0.03, 9), (0.003, 1))  # the sign projection's turns: >= this x the smooth
# fit's, and x its mean turn over as many points (its wiggles then ask for no turn), each if the last fails (the
# last: a convex answer can exist only with turns near 0 where the discs bind, the noisy ellipse of issue 28 at
# tol = 2 x noise, seed 9: no margin of 3 % is met, 0.3 % is)
_LINEARISATIONS = 4  # the sign projection's linear programs per margin at most (turns relinearised)
_WINDOWS = (16, 128, 1024)  # the sign projection moves the points this near a violated turn (wider if infeasible)
_HOLD_ROUNDS = 12  # reweighted fits at most to hold the floor's smoothing fit within the discs (``held``)
_FLOOR_TRIES = 8  # bisection steps of splprep's smoothing factor to hold its candidate within the radius
_WIDEST = 64.0  # the smoothest fit within the discs is sought up to this x n sigma^2 ...
_WIDEST_TRIES = 6  # ... in this many bisection steps
_PROBED_TRIES = 4  # ... or this many where it is sought without the floor's word, after a probe (``unspiked``)
_JUMPY = 4.0  # ... and only where the points' largest curvature jump |k_{i-1} - 2 k_i + k_{i+1}| is over this x rms k
_SPIKY = 8.0  # it replaces the steps' result whose curvature TV is this x its own (``unspiked``)
_PIN = 1e4  # the weight of a fixed point in the smoothing fit (x the others'): the fit passes through it
SLIDE_GAPS = (0.1, 0.3)  # the sign projection slides points along the fit till each advances this x its mean chord
# (the wider if every margin fails at the first: short chords' turns swing with the least normal move; the default
# schedule takes it for a smoother fit than the first gap's choice only, with fewer sign changes) ...
_SLIDE = 0.9  # ... by at most this x the radius (where some chord goes backwards along the fit)


def smoothing_floor(p0, radius, sigma, closed, movable=None):
    """The candidate under the fair state: a smoothing fit at the data (see ``smoothing``;
    through the points not ``movable``) with residual sum of squares n sigma^2 (rms
    distance to the data = the noise, the fair state's discrepancy), held within ``radius``
    of every point (``held``) or, where that fails, the largest residual sum below it whose
    fit keeps them (bisected in log; None if none tried does).  Also returns the fit at
    n sigma^2 itself and ``fit(s)``, the fit at any residual sum s (both None if the fit
    fails)."""
    n = len(p0)
    inner = safe_tol(p0, radius)
    fit = smoothing(p0, closed, movable)

    def within(f):
        return f if np.hypot(*(f - p0).T).max() <= inner else None

    top = n * sigma * sigma
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # fitpack's notes on its knot search
        try:
            smooth = fit(top)
            best = within(smooth)
            if best is None:
                best = held(fit, p0, inner, top)
            lo, hi = np.log(top) - 2 * np.log(10.0), np.log(top)  # down to 1e-2 n sigma^2
            for _ in range(_FLOOR_TRIES if best is None else 0):
                mid = 0.5 * (lo + hi)
                f = within(fit(np.exp(mid)))
                lo, hi, best = (mid, hi, f) if f is not None else (lo, mid, best)
        except (ValueError, np.linalg.LinAlgError):  # fitpack, or a band that does not factorise
            return None, None, None
    return best, smooth, fit


def held(fit, p0, inner, s):
    """The fit ``fit(s, weights)`` at residual sum ``s`` with the points that it moves
    beyond ``inner`` weighted up (each by the square of its excess, the weights then
    scaled to a mean square of 1) until none is, ``_HOLD_ROUNDS`` at most: smooth where
    the discs allow, pulled in where they bind.  None if it does not get there (or the
    fit has no weights: above ``FLOOR_POINTS``)."""
    if len(p0) > FLOOR_POINTS:
        return None
    w = np.ones(len(p0))
    for _ in range(_HOLD_ROUNDS):
        f = fit(s, w)
        excess = np.hypot(*(f - p0).T) / inner
        if excess.max() <= 1.0:
            return f
        w = w * np.maximum(excess, 1.0) ** 2
        w /= np.sqrt(np.mean(w * w))
    return None


def smoothest_within(p0, radius, sigma, fit, promising=None):
    """The smoothest fit of ``smoothing_floor``'s ``fit`` held within ``radius`` of every
    point of ``p0`` (``held``): its residual sum s bisected in log between n sigma^2 and
    ``_WIDEST`` x that, in ``_WIDEST_TRIES`` steps; None if none is held.  On straight runs,
    line-to-curve joints and dense ends this is the fit without the wiggles that the fair
    state's discrepancy (rms distance = sigma) keeps: a candidate for the final choice.
    ``promising(q)``: None unless the fit at ``_WIDEST`` x n sigma^2, not held, passes it,
    and then ``_PROBED_TRIES`` steps only (``unspiked`` with fixed points, where the floor
    does not vouch for the search)."""
    inner = safe_tol(p0, radius)
    top = len(p0) * sigma * sigma
    lo, hi = np.log(top), np.log(_WIDEST * top)
    if promising is not None:
        probe = quiet_fit(fit, _WIDEST * top)
        if probe is None or not promising(probe):
            return None

    def held_at(log_s):
        return quiet_fit(lambda s: held(fit, p0, inner, s), np.exp(log_s))

    best = held_at(lo)
    for _ in range((_WIDEST_TRIES if promising is None else _PROBED_TRIES) if best is not None else 0):
        mid = 0.5 * (lo + hi)
        f = held_at(mid)
        lo, hi, best = (mid, hi, f) if f is not None else (lo, mid, best)
    return best


def unspiked(p0, p, radius, widest, reference, closed, movable, tangents=None, rise=None):
    """The smoothest fit within the discs, ``widest()`` (``smoothest_within``), in place of
    the points ``p`` where their curvature TV is over ``_SPIKY`` x that of ``reference``,
    the floor (the fit at their own discrepancy, n sigma^2, held within the discs) and of
    the fit itself: the fair state's one-signed turns on straight runs, line-to-curve
    joints and dense ends, pressed against the discs, turn in kinks (flat runs and spikes).
    With fixed points (not ``movable``) the floor is no such bar: through a noisy fixed point
    at a dense end, its fit at the data's discrepancy bends where the fair state spikes, and
    only the fit's own TV is asked to be that much below ``p``'s (airfoil census, pinned
    ends: ag36 lower 7.3 -> 0.39 x the true TV, w1011 lower 2.6 -> 0.29 x); ``widest(promising)``
    is then asked with a probe, the fit at the widest residual sum (``smoothest_within``), and
    only where ``p``'s curvature jumps (``_JUMPY``): sought for every pinned surface of the
    census it cost 1.18 x the CPU and flattened smooth noses (hq359 lower 0.82 -> 0.99 x
    splprep's error; with the jump test 1.03 x, the same counts; mh28 lower of held-out
    files lost: a smooth overshoot, 3 x the true nose curvature, has no jump).  Projected onto
    the turn signs of ``p`` (``sign_projection``) where it has more sign changes or, above
    ``FLOOR_POINTS`` (whose fit ignores them), would move fixed points (``smoothing``'s fit
    puts them back); None where ``p`` is not that spiky, there is no such fit, the
    projection fails or is no fairer by that much, or it crosses itself.
    On an open curve with no fixed point the floor itself (``reference``), so projected, comes
    first where it vouches: at the data's discrepancy, it keeps what the widest fit cuts by up
    to the disc radius, a free end's nose (airfoil census, free ends, 3 draws: 337 -> 340 of
    390 below splprep's error, held-out files 318 -> 331 of 426; pmc19sm lower 1.16 -> 0.89 x;
    glyph runs 258 -> 262 of 285).
    ``tangents(q)``: the tangents at which the TVs are taken (default: the optimal ones);
    ``rise(k)``: the part of ``p``'s curvature TV (curvature ``k``) not counted against it."""
    def curvature(q):  # None where two consecutive points coincide (a short closed curve's wide fit shrinks to one)
        d = np.diff(np.vstack([q, q[:1]]) if closed else q, axis=0)
        if not (np.abs(d).max(axis=1) > 0).all():
            return None
        return discrete_curvature(q, None if tangents is None else tangents(q), closed=closed)

    def tv(q, k=None):
        k = curvature(q) if k is None else k
        return np.inf if k is None else curvature_tv(k, closed)

    k_p = curvature(p)
    bar = (tv(p, k_p) - (0.0 if rise is None or k_p is None else rise(k_p))) / _SPIKY
    pinned = not movable.all()
    vouched = tv(reference) < bar
    if not vouched and not (pinned and k_p is not None and _jumpy(k_p)):
        return None
    signs = turn_signs(p, closed)
    changes = sign_changes(signs, closed)

    def on_signs(q, project):  # q on the turn signs of p, fairer than the bar; None where it cannot be
        if sign_changes(turn_signs(q, closed), closed) > changes or project:
            q = sign_projection(p0, radius, q, closed, signs, movable)
        if q is None or len(crossing_chords(q, closed)) or not tv(q) < bar:
            return None
        return q if sign_changes(turn_signs(q, closed), closed) <= changes else None

    near = on_signs(reference, False) if vouched and not closed and not pinned else None
    if near is not None:  # free open ends: the floor first
        return near
    widest = widest(None if vouched else lambda q: tv(q) < bar)
    if widest is None or not tv(widest) < bar:
        return None
    return on_signs(widest, pinned and len(p0) > FLOOR_POINTS)


def _jumpy(k):
    """Whether the curvature ``k`` has a jump |k_{i-1} - 2 k_i + k_{i+1}| over ``_JUMPY`` x its rms."""
    return len(k) > 2 and bool(np.abs(k[:-2] - 2 * k[1:-1] + k[2:]).max() > _JUMPY * np.sqrt(np.mean(k * k)))


def smoothing(p0, closed, movable=None):
    """``fit(s)``: a smoothing fit of the points at their chord-length parameters whose
    residual sum of squares is s.  Up to 2000 points scipy's ``splprep`` (cubic, s its
    smoothing factor; its knot search grows ~n^2), the points not ``movable`` weighted
    ``_PIN`` x and put back in place (a fixed end bends the fit over the arc length its
    smoothness needs, not over the chords between the last points); above, the penalised
    fit of ``penalised``, O(n) per solve."""
    n = len(p0)
    if n > FLOOR_POINTS:
        return penalised(p0, closed)
    q = np.vstack([p0, p0[:1]]) if closed else p0
    u = np.r_[0.0, np.cumsum(np.hypot(*np.diff(q, axis=0).T))]
    u /= u[-1]
    pins = np.zeros(n, dtype=bool) if movable is None else ~movable

    def fit(s, weights=None):
        w = weights if not pins.any() else np.where(pins, _PIN, 1.0) * (1.0 if weights is None else weights)
        w = np.r_[w, w[:1]] if closed and w is not None else w
        tck, _ = splprep(q.T, w=w, u=u, s=s, per=int(closed), quiet=2)
        f = np.array(splev(u[:n], tck)).T
        f[pins] = p0[pins]
        return f

    return fit


def penalised(p0, closed, even=False):
    """``fit(s)`` of ``smoothing`` for many points: the points P minimising
    |P - Q|^2 + lam sum_j h_j |P''_j|^2 (P'' the second divided difference over chord
    length in units of the mean chord, h_j its share; cyclic when closed), a band of 5
    diagonals solved by ``band_solve``, with lam found by secant steps on log |P - Q|^2
    against log lam (regula falsi once bracketed) to within 5 % of s (a discrete cubic
    smoothing spline).  ``even``: the chord lengths of ``_chords`` (evened out where the
    spacing is below the noise; None where they need not be).  ``fit(s, weights)``: the residuals weighted (w |P - Q|)
    at the smoothness lam of the unweighted fit at s (so that weights pull the fit to
    some points without roughening it elsewhere); ``fit.reach(s)``: lam^(1/4), the
    fit's reach in chords."""
    n, w = len(p0), HALF_BAND
    h, reach = _chords(p0, closed) if even else (_chord_lengths(p0, closed), 0)
    if even and reach == 1:  # the chords stand out of the noise: the plain fit
        return None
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

    def solve(x, weights=None):  # x = log lam -> (log residual sum, points); weighted: not kept
        if weights is not None:  # sum w^2 |P - Q|^2 + lam penalty
            band = np.exp(x) * penalty
            band[w] += weights * weights
            return None, band_solve(band, (weights * weights)[:, None] * p0, closed, overwrite=True)
        if x not in seen:
            band = np.exp(x) * penalty
            band[w] += 1.0
            f = band_solve(band, p0, closed, overwrite=True)
            seen[x] = (np.log(max(((f - p0) ** 2).sum(), 1e-300)), f)
        return seen[x]

    def fit(s, weights=None):
        if weights is not None:  # at the smoothness of the unweighted fit at s
            return solve(lam_of(s), weights)[1]
        return solve(lam_of(s))[1]

    def lam_of(s):
        y = np.log(s)
        lo, hi = -np.inf, np.inf
        x = min(seen, key=lambda x: abs(seen[x][0] - y)) if seen else 4 * np.log(10.0)  # ~10 points' reach
        for _ in range(40):
            r, _ = solve(x)
            last = x
            if abs(r - y) <= 0.05 or not -60 < x < 60:
                return x
            lo, hi = (max(lo, x), hi) if r < y else (lo, min(hi, x))
            near = min((a for a in seen if a != x), key=lambda a: abs(a - x), default=None)
            slope = (seen[near][0] - r) / (near - x) if near is not None and seen[near][0] != r else 0.0
            x += np.clip((y - r) / slope, -3, 3) if slope > 0 else (3.0 if r < y else -3.0)  # secant
            if not lo < x < hi:  # regula falsi inside the bracket
                (ya, _), (yb, _) = solve(lo), solve(hi)
                x = lo + (hi - lo) * np.clip((y - ya) / (yb - ya), 0.1, 0.9)
        return last

    fit.reach = lambda s: float(np.exp(lam_of(s) / 4))  # the fit's reach in points (lam^(1/4) chords)
    return fit


def _chord_lengths(p0, closed):
    """The lengths of the chords between consecutive points (and the closing one)."""
    return np.hypot(*np.diff(np.vstack([p0, p0[:1]]) if closed else p0, axis=0).T)


def _chords(p0, closed):
    """(chord lengths, w) by which ``penalised(even=True)`` parametrises the points: their own where
    the spacing stands out of the noise; where it does not (the median advance over 2 w
    points under 0.98 x twice that over w, w = 1), each chord's share of the advance over
    the w points around it, the smallest power of two w for which it does, averaged over
    w chords.  Chords of points spaced at about the noise are mostly noise: as weights of
    the second differences they made the fit at n sigma^2 wiggle and cross itself (a half
    ellipse of 20,000 points at noise 1.5 x the spacing: 7,696 sign changes; but the
    dimpled limacon of 20,000 points is held within its discs by the raw chords' fit and
    not by this one: ``placed_on_fit`` tries both)."""
    n = len(p0)
    m = n if closed else n - 1
    raw = _chord_lengths(p0, closed)

    def advance(w):  # |p[i + w] - p[i]| for every start i (wrapping when closed)
        i = np.arange(n if closed else n - w)
        return np.hypot(*(p0[(i + w) % n] - p0[i]).T)

    w = 1
    while 4 * w <= m and np.median(advance(2 * w)) < 0.98 * 2 * np.median(advance(w)):
        w *= 2
    if w == 1:
        return raw, w
    i = np.arange(m)
    lo, hi = i - w // 2, i + 1 + w // 2
    if closed:
        spread = np.hypot(*(p0[hi % n] - p0[lo % n]).T) / (hi - lo)
        return uniform_filter1d(spread, w, mode="wrap"), w
    lo, hi = np.clip(lo, 0, n - 1), np.clip(hi, 0, n - 1)
    spread = np.hypot(*(p0[hi] - p0[lo]).T) / (hi - lo)
    return uniform_filter1d(spread, w, mode="nearest"), w


def quiet_fit(fit, s):
    """``fit(s)`` (of ``smoothing_floor``, or any function of the residual sum s that fits
    with it) without fitpack's notes; None if it fails."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return fit(s)
        except (ValueError, np.linalg.LinAlgError):  # fitpack, or a band that does not factorise
            return None


def sign_projection(p0, radius, smooth, closed, want=None, movable=None, gaps=SLIDE_GAPS):
    """Points within ``radius`` of ``p0`` with the turn signs ``want`` (default: those of
    the curve ``smooth``; each turn at least a quarter of its turn there, else 3%, else 3% of
    its mean turn over 9 points where that is less, else 0.3%; free
    next to their sign changes), nearest to ``smooth`` in L1 along its normals, or None:
    each point moves along the normal of ``smooth``, the turns' sines linearised about
    the last solution, three times at most per margin, each a linear program (scipy's
    HiGHS) over the points within 16 of a turn that misses its sign (128, 1024 if that is
    infeasible; the others stay).  Where a chord of ``p0`` goes backwards along
    ``smooth`` (spacing near the noise), the points first slide along its tangents into
    order, each chord advancing at least ``gaps`` x the mean chord, each gap tried if no
    margin is met at the last (``_in_order``; None if they cannot; a wider gap only where
    some chord goes backwards), the normal moves then within what the slides leave of
    the radius.  Not a
    method of the book: a start or a floor for the steps of §6.2.2 with no more
    inflections than ``want``.  Points not ``movable`` (n,) stay where they are."""
    movable = np.ones(len(p0), dtype=bool) if movable is None else movable
    want = turn_signs(smooth, closed) if want is None else want
    tangent = (np.roll(smooth, -1, axis=0) - np.roll(smooth, 1, axis=0)) if closed else np.gradient(smooth, axis=0)
    unit = tangent / np.hypot(*tangent.T)[:, None]
    inner = safe_tol(p0, radius)
    for gap in gaps:
        slide = _in_order(p0, smooth, unit, closed, _SLIDE * inner, movable, gap)
        if slide is None:  # moved along the normals the polygon would fold
            return None
        if gap > SLIDE_GAPS[0] and not slide.any():  # no chord goes backwards: the narrow gap's programs again
            return None
        for margin, mean in _TURN_MARGINS:
            q = _project_signs(p0, inner, smooth, closed, margin, want, movable, mean, unit, slide)
            if q is not None:
                return q
        if not slide.any():  # no chord went backwards: a wider gap changes nothing
            return None
    return None


def _project_signs(p0, inner, smooth, closed, margin, want, movable, mean, unit, slide):
    """``sign_projection`` onto the signs ``want``, the turns at least ``margin`` x the
    smooth fit's, and x its mean turn over ``mean`` points (and x 1e-3 of their rms),
    from the points ``p0`` moved by ``slide`` along the fit's unit tangents ``unit``,
    within ``inner`` of ``p0``."""
    n = len(p0)
    target = sign_changes(want, closed)
    side = point_sides(want, closed)
    normal = perp(unit)
    at = np.arange(n) if closed else np.arange(1, n - 1)
    if not (side[at] != 0).any():
        return None

    def turns(q, rows):
        a, b = q[rows] - q[(rows - 1) % n], q[(rows + 1) % n] - q[rows]
        return a, b, cross(a, b) / (np.hypot(*a.T) * np.hypot(*b.T))

    turn = turns(smooth, np.arange(n))[2]
    least = np.abs(turn)
    if mean > 1:  # the fit's wiggles (turns of either sign about a mean near 0) ask for no turn
        least = np.minimum(least, uniform_filter1d(turn * side, mean, mode="wrap" if closed else "nearest"))
    least = margin * np.maximum(least, 1e-3 * np.sqrt(np.mean(turn[at[side[at] != 0]] ** 2)))
    goal = ((smooth - p0) * normal).sum(axis=1)  # smooth's offsets along its normals
    base = p0 + slide[:, None] * unit
    room = np.sqrt(np.maximum(inner * inner - slide * slide, 0.0))
    d = np.where(movable, np.clip(goal, -room, room), 0.0)
    box = np.where(movable, room, 0.0)
    mode = "wrap" if closed else "constant"
    for _ in range(_LINEARISATIONS):
        rows = at[side[at] != 0]
        prev, nxt, need = (rows - 1) % n, (rows + 1) % n, side[rows]
        q = base + d[:, None] * normal
        a, b, sin = turns(q, rows)
        scale = 1.0 / (np.hypot(*a.T) * np.hypot(*b.T))
        # d sin / d d_j for j = i - 1, i, i + 1 (chord lengths held), times -need: A d <= rhs
        coef = np.stack([cross(-normal[prev], b), cross(normal[rows], b) - cross(a, normal[rows]),
                         cross(a, normal[nxt])], axis=1) * (scale * -need)[:, None]
        cols = np.stack([prev, rows, nxt], axis=1)
        rhs = need * sin - least[rows] + (coef * d[cols]).sum(axis=1)
        bad = need * sin < least[rows]
        x = d if not bad.any() else None
        mark = np.zeros(n, dtype=np.int8)
        mark[cols[bad].ravel()] = 1
        tried = 0
        for reach in _WINDOWS if x is None else ():  # only the points near a violated turn move
            free = (maximum_filter1d(mark, 2 * reach + 1, mode=mode) > 0) & movable
            if free.sum() == tried:  # the same points as the narrower window: the same program
                break
            tried = free.sum()
            x = _window_lp(d, goal, box, coef, cols, rhs, free) if free.any() else None
            if x is not None:
                break
        if x is None:
            return None
        d = x
        q = base + d[:, None] * normal
        got = turn_signs(q, closed)
        if sign_changes(got, closed) <= target:
            return q
        stray = np.zeros(n, dtype=bool)
        stray[at] = (side[at] == 0) & (want[at] != 0) & (got[at] != want[at])
        if not (bad.any() or stray.any()):
            return None
        side[stray] = want[stray]  # a free turn beside a sign change that doubled it: held to its sign
    return None


def _in_order(p0, smooth, unit, closed, reach, movable, gap):
    """Moves (n,) of the points ``p0`` along the unit tangents ``unit`` of the fit ``smooth``
    (at most ``reach``; points not ``movable`` stay) after which each chord of ``p0`` goes
    forwards along it by at least ``gap`` x its mean chord: the L-infinity isotonic fit
    of the points' positions along the fit (a closed curve's over three turns).  All 0
    where no chord goes backwards; None where the moves cannot put them forwards.  Where
    the spacing is near the noise the points stray along the curve too, and moves along
    the normals alone would fold the polygon there.  An open curve's first and last
    ``END_SHARE`` of chords are left as they are: at a dense leading edge the fit flattens
    the nose, and its tangent says nothing of the points' order there."""
    n = len(p0)
    m = n if closed else n - 1  # chords
    nxt = (np.arange(m) + 1) % n
    mid = unit[:m] + unit[nxt]
    steps = ((p0[nxt] - p0[:m]) * mid).sum(axis=1) / np.hypot(*mid.T)  # each chord's advance along the fit
    end = 0 if closed else max(1, int(END_SHARE * n))
    ordered = (np.arange(m) >= end) & (np.arange(m) < m - end)  # the chords put in order
    if (steps[ordered] > 0).all():
        return np.zeros(n)
    room = steps - gap * np.hypot(*(smooth[nxt] - smooth[:m]).T).mean()
    room[~ordered] = np.maximum(room[~ordered], 4.0 * reach)  # an end chord constrains no move
    z = np.r_[0.0, np.cumsum(np.tile(room, 3)[:-1] if closed else room)]  # the advances less the gaps, summed
    moves = 0.5 * (np.maximum.accumulate(z) + np.minimum.accumulate(z[::-1])[::-1]) - z
    moves = moves[n:2 * n] if closed else moves  # closed: the middle of three turns
    moves = np.where(movable, np.clip(moves, -reach, reach), 0.0)
    return moves if (steps + moves[nxt] - moves[:m] > 0)[ordered].all() else None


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


_FOOT_WALK = 256  # segments a point's foot on the fit is sought along, each way from its own
_FOOT_PULL = 1.25  # ``placed_on_fit``'s pull: the excess^4 up to this excess, then excess^2 x this^2 (a large
# pull at once, an open end's, made the fit wiggle; excess^2 alone took over 12 rounds to converge at 100,000 points)
_PLACE_ROUNDS = 4  # ``on_fit``'s placements at most (the slides of points left off their discs halved)
_FOOT_ROOM = 1.0  # the feet within this share of the radius (the slides checked exactly, ``on_fit``)


def _feet(p0, ref, closed, start=None):
    """Each point's nearest point on the polyline ``ref`` (n vertices, the fit of the points
    in order), found by walking from its own vertex's segment (or from ``start``, the
    segments of an earlier call on a fit near ``ref``: a walk of a segment or two instead
    of the ~8 from its own at 100,000 noisy points) along the polyline while the
    projection falls beyond the segment: (arc-length position of the foot, unrolled for
    a closed curve so that it lies near the point's own vertex; distance to it; cumulative
    lengths of ``ref``'s vertices, a closed one's n + 1; the feet's segments, unrolled, for
    ``start``)."""
    n = len(p0)
    q = np.vstack([ref, ref[:1]]) if closed else ref
    e = np.diff(q, axis=0)
    m = len(e)
    length = np.hypot(*e.T)
    cum = np.r_[0.0, np.cumsum(length)]
    seg = np.minimum(np.arange(n), m - 1) if start is None else start
    off = np.zeros(n, dtype=np.int64)  # the walk's steps (unrolled: a closed curve's seam crossed)

    px, py, qx, qy, ex, ey = (np.ascontiguousarray(a[:, c]) for a in (p0, q, e) for c in (0, 1))
    square = np.maximum(length ** 2, 1e-300)

    def param(k):  # (one coordinate at a time: numpy's sum over rows of two is slow; k None: every point)
        j = seg + off if k is None else seg[k] + off[k]
        j = j % m if closed else j
        x, y = (px, py) if k is None else (px[k], py[k])
        return j, ((x - qx[j]) * ex[j] + (y - qy[j]) * ey[j]) / square[j]

    for step in (-1, 1):
        k = None if step < 0 else np.nonzero(off == 0)[0]  # forwards: those that did not walk back
        for _ in range(_FOOT_WALK):
            j, t = param(k)
            more = (t < 0) if step < 0 else (t > 1)
            if not closed:
                more &= (j > 0) if step < 0 else (j < m - 1)
            k = np.nonzero(more)[0] if k is None else k[more]
            if not len(k):
                break
            off[k] += step
    j, t = param(None)
    if closed:
        t = np.clip(t, 0.0, 1.0)
    else:  # (an open polyline's end segments extended: the fit's ends shrink)
        t = np.where(((j == 0) & (t < 0)) | ((j == m - 1) & (t > 1)), t, np.clip(t, 0.0, 1.0))
    x = cum[j] + t * length[j]
    if closed:  # unrolled across the seam
        x += np.floor_divide(seg + off, m) * cum[-1]
    return x, np.hypot(px - (qx[j] + t * ex[j]), py - (qy[j] + t * ey[j])), cum, seg + off


def on_fit(p0, radius, ref, closed, movable=None, gap=SLIDE_GAPS[0], start=None):
    """The points placed on the polyline ``ref`` (a fit of them, its vertices in their
    order) in order along it, each within ``radius`` of its own point, or None: each goes
    to its foot on ``ref`` (``_feet``), slid along ``ref`` by as little as puts every point
    at least ``gap`` x the mean chord of ``ref`` past the one before (the middle of the
    latest and earliest such positions within what the foot's distance leaves of each
    disc, an isotonic fit in O(n)); None where some foot lies beyond the disc, no order
    fits within the discs, or a point is not ``movable``.  Points on a polyline in order
    along it turn no other way than it does between them: the result has at most the
    sign changes of ``ref`` (counted by the caller) and, where ``ref`` is simple and
    smooth, crosses itself nowhere.  Not a method of the book: a start and a floor for the
    steps whose sign projection needs no linear program, O(n) at any size.  ``start``: the
    feet's walks start there (``_feet``)."""
    n = len(p0)
    if movable is not None and not movable.all():
        return None
    inner = safe_tol(p0, radius)
    x, dist, cum, _ = _feet(p0, ref, closed, start)
    room = _FOOT_ROOM * inner
    if not (dist <= room).all():
        return None
    a = np.sqrt(room * room - dist * dist)
    step = gap * (cum[-1] / (n if closed else n - 1))
    for _ in range(_PLACE_ROUNDS):  # the slides of the points off their discs (where the fit bends) halved
        y = _ordered(x, a, step, cum[-1], closed)
        if y is None:
            return None
        q = _along(ref, cum, y, closed)
        off = np.hypot(*(q - p0).T) > inner
        if not off.any():
            return q
        a[off] *= 0.0 if _ == _PLACE_ROUNDS - 2 else 0.5  # the last round: at their feet
    return None


def _ordered(x, a, step, total, closed):
    """Positions y along a polyline (of length ``total``) within ``a`` of the feet ``x``,
    each at least ``step`` past the one before (a closed curve's last also before the
    first's next lap): the middle of the earliest and latest such positions (the
    isotonic fit of x less the steps, bounded: O(n)); None where there are none."""
    n = len(x)
    z = x - step * np.arange(n)  # non-decreasing z <=> each advance >= step
    lo, hi = z - a, z + a
    if closed:  # five laps (z of the next lap is z + total - n step), the middle one taken: a lap of
        shift = total - n * step  # history and future on either side of it and of the next, so that the
        lo = (lo + shift * np.arange(-2, 3)[:, None]).ravel()  # seam's advance is read off the next lap
        hi = (hi + shift * np.arange(-2, 3)[:, None]).ravel()
    low = np.maximum.accumulate(lo)
    high = np.minimum.accumulate(hi[::-1])[::-1]
    if not (low <= high).all():
        return None
    y = 0.5 * (low + high)
    if closed:
        if not y[3 * n] - y[3 * n - 1] >= -1e-9 * step:  # the seam's advance, from the next lap
            return None
        y = y[2 * n:3 * n]
    return y + step * np.arange(n)


def _along(ref, cum, y, closed):
    """Points at arc-length positions ``y`` along the polyline ``ref`` (closed: wrapped; open:
    its end chords extended)."""
    q = np.vstack([ref, ref[:1]]) if closed else ref
    total = cum[-1]
    y = np.mod(y, total) if closed else y  # (open: beyond the ends along the end chords)
    j = np.clip(np.searchsorted(cum, y, side="right") - 1, 0, len(q) - 2)
    t = (y - cum[j]) / np.maximum(cum[j + 1] - cum[j], 1e-300)
    return q[j] + t[:, None] * (q[j + 1] - q[j])


def placed_on_fit(fit, p0, radius, s, closed, movable=None, gap=SLIDE_GAPS[0]):
    """(points, fit): ``on_fit`` on the fit ``fit(s)`` of ``smoothing_floor``, the points
    whose feet on it lie beyond their discs weighted up and the fit taken again, ``_HOLD_ROUNDS`` at most, as
    ``held`` does with the fit's own points (by the excess^4 up to ``_FOOT_PULL``), but spread over
    the fit's reach (``fit.reach(s)`` points, the largest pull there, tapered by a moving
    mean of its log) and not scaled back: a few points off a fit of thousands barely move it
    (an open end's bias spans its reach), and a step in the weights kinks the fit; the
    weighted fits keep the unweighted one's smoothness (``penalised``).  (None, None)
    where it does not get there."""
    if movable is not None and not movable.all():
        return None, None
    room = _FOOT_ROOM * safe_tol(p0, radius)
    w = at = None
    for rounds in range(_HOLD_ROUNDS):
        ref = quiet_fit(fit if w is None else (lambda v: fit(v, w)), s)
        if ref is None:
            return None, None
        _, dist, _, at = _feet(p0, ref, closed, at)  # (each round's walks from the last round's feet)
        excess = dist / room
        if rounds and excess.max() > _FOOT_PULL:  # weighted once, still far out: points no smooth fit reaches (the
            return None, None  # uncut half ellipse of 100,000 points: 1.55 x their discs, 12 rounds in vain)
        if excess.max() <= 1.0:
            q = on_fit(p0, radius, ref, closed, movable, gap, at)
            return (q, ref) if q is not None else (None, None)
        pull = np.where(excess > 1.0, excess * excess * np.minimum(excess, _FOOT_PULL) ** 2, 1.0)
        reach = int(min(np.ceil(getattr(fit, "reach", lambda s: 0.0)(s)), len(p0)))
        if reach > 0:  # over the fit's reach, tapered: its bias there, not one point, is what the weights
            mode = "wrap" if closed else "nearest"  # lower, and a step in them would kink the fit
            pull = np.exp(uniform_filter1d(maximum_filter1d(np.log(pull), 2 * reach + 1, mode=mode), 2 * reach + 1,
                                           mode=mode))
        w = (np.ones(len(p0)) if w is None else w) * pull
    return None, None
