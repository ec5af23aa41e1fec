"""Local repair of a faired curve's curvature spikes (issue 28; not a method of the book):
around the point whose curvature jumps most, the points move within their discs to the
curve whose curvature varies least there (bounded least squares); a window is kept when
the fairness figure falls and no inflection or crossing is added.
"""

import numpy as np

from ..core.planar import perp, unit_chords
from ..core.turns import crossing_chords, safe_tol, sign_changes, turn_signs
from .model import turn_curvature, turn_rows
from .results import curvature_tv, discrete_curvature

__all__ = ["REPAIR_POINTS", "despiked", "end_flips", "normal_residuals"]

REPAIR_POINTS = 2000  # curves of at most this many points are repaired (each window costs O(n) checks)
_REACHES = (16, 10, 6)  # points moved on either side of a spike, the widest the window allows first
_END_REACHES = _REACHES + (3, 1)  # ... and at an end whose tangent is given, down to the end's neighbour alone
_TRADE = 3  # last, at a given end turning against its neighbour (``end_flips``), windows of this reach at most,
_TRADE_GAIN = 0.2  # ... which may trade that end flip for a turn sign change if the curvature TV falls by this share
_ZIGZAG = 1.2  # ... and at a short curve's given end whose curvature zigzags (its TV over this x its range)
_END_SPIKE = 4.0  # ... and at a given end whose |k| is over this x its two neighbours' (a spike), narrowest first
_SMOOTHER = 1.3  # ... each reach's least-k_ss fit first, kept unless the least-k_s fit's curvature TV x this is below it
_PINNED_REACHES = (2, 1)  # ... and beside a fixed open end, its two neighbours, then the nearest alone
_DENSE_REACHES = (3, 2, 1)  # ... and beside a dense free end held on its data, its three neighbours first,
_DENSE_NOSE_KEPT = 0.6  # ... the three kept only if the end's largest |k| (3 points) keeps this share (at a nose)
_ZIGZAG_PINNED = 1.25  # ... on a curve too short for the ``_REACHES`` windows only where the curvature zigzags so,
_PINNED_SHORT_REACHES = (6, 2, 1)  # ... its six neighbours first (the zigzag of a dense nose spans them),
_NOSE_KEPT = 0.5  # ... a window wider than _PINNED_REACHES' kept only if the end's largest |k| (3 points) keeps this share
_NOSE = 0.5  # ... where the end is a nose: its largest |k| over this x the curve's
_HELD = 3  # points held on either side of them (their curvature joins the window's)
_DENSE = 0.5  # no window is moved where a chord is below this x the median (a dense leading edge)
_LINEARISATIONS = 3  # bounded least-squares solves per window at most, relinearised about the last
_SETTLED = 0.01  # ... until a solve moves no point by more than this x the disc radius
_GAIN = 0.01  # a window is kept when it lowers the curvature TV by at least this share (not polish)
_SPIKY = 8.0  # a converged fair state's windows are judged as the others' where its largest jump is over this x rms k
_STRICT = 0.7  # ... else a window only where it cuts the curvature TV over it to this share at most
_STRICT_END = 0.3  # ... or to this share where it meets an open end (at 0.7 the family's free ends flattened)
_RESIDUAL_AC = 0.2  # an end window (any, not strict) is kept if its residuals' lag-1 autocorrelation rises less
_RESIDUAL_MS = 1.75  # ... or their mean square stays within this x the whole curve's (a levelled ramp: both)
_MARGIN = 0.9  # not solved: a window whose TV cannot fall by this x its bar (far tangents move a little)
_REPAIRS = 300  # windows tried at most per curve


def despiked(p0, p, radius, closed, movable, converged=False, ends=(None, None), limit=None):
    """``p`` with its curvature spikes repaired one window at a time, the largest jump
    |k_{i-1} - 2 k_i + k_{i+1}| of the discrete curvature first (each point tried once, its
    two neighbours with it; ``_REPAIRS`` at most): the points within the reach of it (``_REACHES``; ``movable``
    ones only) move along their normals to minimise sum (k_{j+1} - k_j)^2 / h over the
    window, linearised, each within its disc around ``p0`` of radius ``radius`` or the
    largest move of ``p`` if smaller (the comparison with a smoothing spline holds both to
    the same largest move).  Kept when the curvature TV falls by ``_GAIN`` of itself at
    least and neither the inflections nor the crossings rise.  A window that meets points
    far denser than the median (a leading edge) is narrowed until it does not: there the
    true curvature changes fastest and the least-varying curvature would flatten it.  A
    ``converged`` fair state whose largest jump is at most ``_SPIKY`` x its rms curvature
    keeps only the windows that cut the TV over them (and ``_HELD`` + 1 points beyond) to
    ``_STRICT`` of it, ``_STRICT_END`` where the window meets an open end: spikes and wiggles,
    not the smoothly varying curvature that the least-varying one would flatten (every window
    kept, the family curves' error rose above splprep's, most at their free ends and peaks;
    0.3 everywhere left the glyphs' near-constant arcs wavy, 'C' run 1 at 1.22x the true TV).
    A window is solved only where the TV over it can fall so far (``_outer``).  An open end
    moves along its neighbour's normal: its own turns with a hooked last chord, and moves
    along it slide the end along the curve instead of undoing the hook.  ``ends``: the
    given unit (start, end) tangents of an open curve, or None each: there the curvature is
    taken at them, an end moves along the tangent's normal, its turn from the tangent
    (``model.end_turns``) one of the window's, and windows at that end of every reach in
    ``_END_REACHES`` are tried first, each kept as above (the reaches 3 and 1 as well:
    airfoil census with true end tangents, 3 draws, 73 -> 75 % within 1.15 x the true TV);
    at each reach the window is fitted to the least k_ss (as beside a fixed end, below) and to
    the least k_s, the k_ss fit kept unless the k_s fit's curvature TV x ``_SMOOTHER`` is below
    its (the least k_s alone levelled true rises to a nose: census, 130 surfaces, 122 -> 123
    below splprep's error, 123 -> 124 within 1.15 x the true TV; k_ss alone 123 / 122).
    Beside a fixed end of an open curve, the end's two neighbours and then the
    nearest alone (``_PINNED_REACHES``) move to the least k_ss over their window, kept as
    above: a noisy fixed point forces a bend, which the fair state put into a hump of the
    curvature beside it; the least-varying curvature (k_s) levelled the true rise to a
    leading edge there (census, pinned ends: 112 -> 119 of 130 below splprep's error but the
    error ratio's geometric mean 1.06 x), k_ss keeps it (112 -> 118, 0.998 x; 3 draws 333 ->
    347 of 390, TV within 1.15 x 362 -> 364).  At a dense free end (its chord below ``_DENSE`` x
    the median: a leading edge) the end point is put back on its data and held, and the same
    windows are tried: the fair state moved it to flatten the rise to the nose (census, free
    ends: 103 -> 106 of 130 below splprep's error; 3 draws 322 -> 324 of 390, TV within 1.15 x
    365 -> 368; the end point moved in the window instead: 103 -> 103-104, three others lost),
    its three neighbours first (``_DENSE_REACHES``): a steps' nose that the flat fits no longer
    replace (``floor.unspiked``) may end its plateau in a drop there (tests/data clarky upper
    seed 4, -124, -92, -78, -8.4 at points 1-4 against a true -64, -57, -42, -26: 1.24 -> 0.89 x
    the true TV), unless that takes a nose's largest |k| below ``_DENSE_NOSE_KEPT`` of itself
    (the NACA 0012 upper surface of 60 points, seed 0: 0.50 x, the curvature error over its
    first 3 points 0.06 -> 0.44; clarky's 0.67 x).
    On a curve too short for the ``_REACHES`` windows the fixed end's run only where the curvature zigzags at the fixed end (``_zigzag``, its TV
    over ``_ZIGZAG_PINNED`` x its range): everywhere they flattened true noses (census, pinned
    ends, surfaces under 41 points: TV within 1.15 x 94 -> 96 % either way, but the
    median error ratio 0.848 -> 0.87 against 0.852 gated); there the end's six neighbours
    are tried first (``_PINNED_SHORT_REACHES``): the zigzag of a dense nose spans them (e334
    lower 595, 241, 426, -97 at points 4-7 against a true 169, 403, 193, 158; census, pinned
    ends: TV within 1.15 x 125 -> 128 of 130, below splprep's error 118 -> 119, median
    0.852 either way), unless the end is a nose (its largest |k| over ``_NOSE`` x the curve's)
    and that falls below ``_NOSE_KEPT`` of itself (a true nose flattened: tests/data sd7037
    lower seed 9, 0.46 -> 0.95 x splprep's error without the test, 0.60 with it; census 3
    draws, TV within 1.15 x 367 -> 372 of 390, below splprep's error 347 -> 346, median 0.8474
    -> 0.8485; without the test 372, 345, 0.8499; with it at every end, n2415 lower's trailing
    hook was left, its repair halving the end's |k|: 127 of 130, 3 draws 371).
    Last, at a given end whose end turn has the other sign than its neighbour's (``end_flips``:
    the inflection the tangent needs, shown as a spike at the end turn where the last chord is
    short against the noise) and, on a curve too short for the ``_REACHES`` windows, also at a
    given end whose curvature zigzags (``_zigzag``), the reaches up to ``_TRADE`` are tried again;
    there a window may trade the end flip for a turn sign change next to the end (never beyond
    ``limit``, the input's count) when the curvature TV falls by ``_TRADE_GAIN`` at least:
    counted with the end flips, the inflections do not rise (airfoil census with true end
    tangents, issue 28: the trailing edges' spikes, e434 upper 90 against a true 4.9, and the
    leading edges' zigzags of curves under 41 points, share within 1.15 x the true TV 89 -> 95 %).
    So are they at a given end whose curvature spikes one-signed (``_end_spike``: its |k| over
    ``_END_SPIKE`` x each neighbour's; neither a flip nor a zigzag, and below 41 points no other
    window reached it: naca0012 upper of tests/data seed 4, -195 beside -16 and -20, true -70,
    -50, -22), there the end's neighbour alone first: a one-point spike wants a one-point
    repair, the reach 3 first left e545 upper's nose at 1.5 x the true one (census: 123 -> 124
    of 130 below splprep's error, TV within 1.15 x 124 -> 127; 3 draws 363 / 360 -> 365 / 366
    of 390; the reach 3 first: 123 / 126, 364 / 366)."""
    n = len(p)
    if n < 2 * (_END_REACHES[-1] + _HELD) + 3 or n > REPAIR_POINTS or radius <= 0:
        return p
    short = n < 2 * (_REACHES[0] + _HELD) + 3  # too short for the widest windows: only the last pass below
    def curvature(q):
        return discrete_curvature(q, closed=closed, start_tangent=ends[0], end_tangent=ends[1])

    k_p = curvature(p)
    jumps = _jumps(k_p, closed)
    strict = converged and not jumps.max() > _SPIKY * np.sqrt(np.mean(k_p * k_p))
    inner = min(safe_tol(p0, radius), float(np.hypot(*(p - p0).T).max()))
    cap = sign_changes(turn_signs(p, closed), closed)  # a trade may add a turn sign change up to ``limit``
    cap = cap if limit is None else max(cap, limit)

    def inflections(q, flips=False):  # the turn sign changes (and end flips); inf above ``cap`` of them
        changes = sign_changes(turn_signs(q, closed), closed)
        return np.inf if changes > cap else changes + (end_flips(q, ends) if flips else 0)

    count = inflections(p)
    crossed = len(crossing_chords(p, closed)) > 0
    tv, spacing = curvature_tv(k_p, closed), _spacing(p, closed)
    for c, tangent in zip((0, n - 1), () if closed else ends):
        held, back = movable, tangent is None and movable[c]
        if short and (back or tangent is not None or not _zigzag(k_p, c, _TRADE, _ZIGZAG_PINNED)):
            continue  # a curve too short for the widest windows: only a fixed end whose curvature zigzags
        if back:  # a free end: a dense one only (a leading edge), put back on its data and held there
            if not spacing[0][0 if c == 0 else -1] < spacing[1]:
                continue
            held = movable.copy()
            held[c] = False
        best = None
        for reach, order in ((r, o) for r in _END_REACHES for o in (2, 1)) if tangent is not None else \
                ((r, 2) for r in (_PINNED_SHORT_REACHES if short else _DENSE_REACHES if back else _PINNED_REACHES)):
            start = p
            if back:
                start = p.copy()
                start[c] = p0[c]
            q = _window_fit(p0, start, c, reach, inner, closed, held, ends, order)
            if q is not None and inflections(q) <= count:
                k_q = curvature(q)
                q_tv = curvature_tv(k_q, closed)
                kept = _DENSE_NOSE_KEPT if back else _NOSE_KEPT
                flattened = (tangent is None and reach > _PINNED_REACHES[0] and _nose(k_q, c) < kept * _nose(k_p, c)
                             and _nose(k_p, c) >= _NOSE * np.abs(k_p).max())  # a wide window's cut of a true nose
                if not flattened and q_tv < (1.0 - _GAIN) * tv and (crossed or not len(crossing_chords(q, closed))):
                    if best is None or q_tv * _SMOOTHER < best[2]:  # least k_s beats least k_ss only by so much
                        best = q, k_q, q_tv
            if best is not None and (order == 1 or tangent is None):  # this reach's fits tried: the best kept
                p, k_p, tv = best
                jumps, spacing, best = _jumps(k_p, closed), _spacing(p, closed), None
    tried = np.zeros(n, dtype=bool)
    for _ in range(0 if short else _REPAIRS):
        s = np.where(tried, 0.0, jumps)
        c = int(np.argmax(s))
        if not s[c] > 0:
            break
        tried[np.arange(c - 1, c + 2) % n] = True  # its neighbours too: their windows nearly the same
        reach = _reach(spacing, c, closed)
        if reach is None:
            continue
        idx, near, most, end = _outer(k_p, c, reach, closed)
        share = (_STRICT_END if end else _STRICT) if strict else 1.0
        if most < _MARGIN * _GAIN * tv or _MARGIN * (near - most) > share * near:
            continue
        q = _window_fit(p0, p, c, reach, inner, closed, movable, ends)
        if q is None or inflections(q) > count:
            continue
        k_q = curvature(q)
        if share < 1 and np.abs(np.diff(k_q[idx])).sum() > share * near:
            continue
        if (end or not strict) and _levels_a_ramp(p0, p, q, idx, closed):
            continue
        q_tv = curvature_tv(k_q, closed)
        if q_tv < (1.0 - _GAIN) * tv and (crossed or not len(crossing_chords(q, closed))):
            p, k_p, tv, jumps, spacing = q, k_q, q_tv, _jumps(k_q, closed), _spacing(q, closed)
    narrow = [r for r in _END_REACHES if r <= _TRADE]
    for c, tangent in zip((0, n - 1), () if closed else ends):  # last, a given end's own narrow windows
        one = (tangent, None) if c == 0 else (None, tangent)
        spike = tangent is not None and _end_spike(k_p, c)
        if tangent is None or not (spike or end_flips(p, one) or (short and _zigzag(k_p, c, _TRADE))):
            continue
        for reach in narrow[::-1] if spike else narrow:  # a spike: the end's neighbour alone first
            q = _window_fit(p0, p, c, reach, inner, closed, movable, ends)
            q_count = None if q is None else inflections(q)
            traded = q is not None and q_count > count  # the end flip become a turn sign change
            if q is None or (traded and q_count + end_flips(q, ends) > inflections(p, True)):
                continue
            k_q = curvature(q)
            q_tv = curvature_tv(k_q, closed)
            gain = _TRADE_GAIN if traded else _GAIN
            if q_tv < (1.0 - gain) * tv and (crossed or not len(crossing_chords(q, closed))):
                p, k_p, tv, jumps, spacing = q, k_q, q_tv, _jumps(k_q, closed), _spacing(q, closed)
                count = max(count, q_count)
    return p


def _end_three(k, c):
    """The |curvature| of the 3 points at the open end ``c``, the end point first."""
    return np.abs(k[:3] if c == 0 else k[:-4:-1])


def _nose(k, c):
    """The largest |curvature| of the 3 points at the open end ``c``."""
    return float(_end_three(k, c).max())


def _end_spike(k, c):
    """Whether the absolute curvature at the open end ``c`` is over ``_END_SPIKE`` x that of
    each of its two neighbours (a rise to a nose is far gentler)."""
    e = _end_three(k, c)
    return bool(e[0] > _END_SPIKE * max(e[1], e[2]))


def _zigzag(k, c, reach, bar=_ZIGZAG):
    """Whether the curvature over the window of ``reach`` at the open end ``c`` (``_outer``)
    goes up and down: its TV over ``bar`` x its range (a ramp to a nose has TV = range)."""
    v = k[_outer(k, c, reach, False)[0]]
    return bool(np.abs(np.diff(v)).sum() > bar * np.ptp(v))


def end_flips(p, ends):
    """The given-tangent ends of an open curve ``p`` whose end turn (``model.end_turns``) has
    the other sign than the turn next to it: an inflection at the given tangent that the turn
    signs do not see."""
    k = turn_curvature(p, False, ends)[0]
    return int(ends[0] is not None and k[0] * k[1] < 0) + int(ends[1] is not None and k[-1] * k[-2] < 0)


def normal_residuals(p0, q, closed, idx=slice(None)):
    """The input points' offsets from ``q`` along q's normals (central chords) at ``idx``."""
    t = (np.roll(q, -1, axis=0) - np.roll(q, 1, axis=0)) if closed else np.gradient(q, axis=0)
    t = t[idx] / np.hypot(*t[idx].T)[:, None]
    return ((p0[idx] - q[idx]) * perp(t)).sum(axis=1)


def _levels_a_ramp(p0, p, q, idx, closed):
    """Whether the window's ``q`` leaves the input points over ``idx`` with residuals that no
    longer look like noise: their lag-1 autocorrelation (about 0, one-signed runs raising it)
    more than ``_RESIDUAL_AC`` above ``p``'s and their mean square over ``_RESIDUAL_MS`` x that
    of ``p``'s over the whole curve.  Levelling a true curvature ramp at an open end leaves
    such a one-signed, too large pattern; flattening a noise hook does not (glyph census,
    issue 28: 86 -> 87 of 95 below splprep, TV within 1.15x on 90 as before; 'a' contour 1
    run 5 1.09 -> 0.96x splprep's error, 'J' run 1 0.46 -> 0.29x: their end ramps kept).  Every
    window of a state not ``strict`` is judged so as well (87 / 90 -> 87 / 91: 'c' contour 0 run 3
    1.34 -> 1.13x the true TV, a floor state's true curvature no longer levelled).  The data
    decide, where the curvature's shape alone could not tell the two apart."""
    def lag1(r):
        return float((r[1:] * r[:-1]).sum() / max(float((r * r).sum()), 1e-300))
    rq, rp = normal_residuals(p0, q, closed, idx), normal_residuals(p0, p, closed, idx)
    if not lag1(rq) > lag1(rp) + _RESIDUAL_AC:
        return False
    whole = normal_residuals(p0, p, closed)
    return bool(np.mean(rq * rq) > _RESIDUAL_MS * np.mean(whole * whole))


def _outer(k, c, reach, closed):
    """The points of a window of ``reach`` around point ``c`` and ``_HELD`` + 1 beyond
    (those in the curve), the curvature TV over them, and the most a move within the
    window can take off it: that TV less the change between the two outer curvatures
    (which such a move barely alters), the whole TV where the window meets an open end;
    and whether it does."""
    idx = np.arange(c - reach - _HELD - 1, c + reach + _HELD + 2)
    end = not closed and (idx[0] < 0 or idx[-1] >= len(k))
    idx = idx % len(k) if closed else idx[(idx >= 0) & (idx < len(k))]
    tv = float(np.abs(np.diff(k[idx])).sum())
    return idx, tv, tv if end else tv - abs(k[idx[-1]] - k[idx[0]]), end


def _jumps(k, closed):
    """|k_{i-1} - 2 k_i + k_{i+1}| of the discrete curvature ``k`` at every point (0 at open ends)."""
    s = np.abs(np.roll(k, 1) - 2 * k + np.roll(k, -1))
    if not closed:
        s[[0, -1]] = 0.0
    return s


def _spacing(p, closed):
    """The chord lengths of ``p`` and ``_DENSE`` x their median."""
    length = unit_chords(p, closed)[1]
    return length, _DENSE * np.median(length)


def _reach(spacing, c, closed):
    """The widest of ``_REACHES`` whose window around point ``c`` meets no chord below
    the least of ``spacing`` (``_spacing``); None if none is."""
    chords, least = spacing
    n = len(chords) if closed else len(chords) + 1
    for reach in _REACHES:
        idx = np.arange(c - reach - _HELD, c + reach + _HELD)
        idx = idx % n if closed else idx[(idx >= 0) & (idx < n - 1)]
        if chords[idx].min() >= least:
            return reach
    return None


def _box_least_squares(h, g, lo, hi, side):
    """argmin of x'hx / 2 - g'x over lo <= x <= hi (h positive definite, small) by a primal
    active set: ``side`` (-1 / 0 / +1 per variable) the bounds held at the start (the last
    solve's), returned with x for the next.  By hand since scipy's ``lsq_linear`` (bvls)
    cannot be warm-started and took about half of the repair's time (2.7 of 5.0 s on 40
    census glyphs)."""
    side = side.copy()
    x = np.where(side < 0, lo, np.where(side > 0, hi, np.clip(0.0, lo, hi)))
    for _ in range(4 * len(x) + 4):
        f = side == 0
        y = x.copy()
        if f.all():
            y = np.linalg.solve(h, g)
        elif f.any():
            y[f] = np.linalg.solve(h[np.ix_(f, f)], g[f] - h[np.ix_(f, ~f)] @ x[~f])
        out = f & ((y < lo) | (y > hi))
        if out.any():  # step towards y as far as the box allows; the first bound met is held
            step = np.where(y < lo, (lo - x) / np.minimum(y - x, -1e-300), (hi - x) / np.maximum(y - x, 1e-300))
            j = np.flatnonzero(out)[np.argmin(step[out])]
            x = x + max(0.0, min(step[j], 1.0)) * (y - x)
            x[j] = lo[j] if y[j] < lo[j] else hi[j]
            side[j] = -1 if y[j] < lo[j] else 1
            continue
        x = y
        grad = h @ x - g  # at a held bound, the objective must not fall inwards
        pull = np.where(side < 0, -grad, np.where(side > 0, grad, 0.0))
        if not (pull > 0).any():
            break
        side[int(np.argmax(pull))] = 0
    return x, side


def _window_fit(p0, p, c, reach, inner, closed, movable, ends=(None, None), order=1):
    """``p`` with the points within ``reach`` of ``c`` moved (see ``despiked``), or None;
    ``order`` 2: to minimise sum (k_{j+1} - 2 k_j + k_{j-1})^2 / h^3 instead (k_ss, which
    a curvature varying linearly does not pay)."""
    n = len(p)
    idx = np.arange(c - reach - _HELD, c + reach + _HELD + 1)
    if closed:
        idx %= n
        at = reach + _HELD
    else:
        at = c - max(idx[0], 0)
        idx = idx[(idx >= 0) & (idx < n)]
    free = (np.abs(np.arange(len(idx)) - at) <= reach) & movable[idx]
    if not free.any():
        return None
    sub, base = p[idx].copy(), p0[idx]
    given = (None, None) if closed else (ends[0] if idx[0] == 0 else None, ends[1] if idx[-1] == n - 1 else None)
    side = np.zeros(int(free.sum()), dtype=np.int8)  # -1 / +1: held at its lower / upper bound
    for _ in range(_LINEARISATIONS):
        t = (sub[2:] - sub[:-2]) / 2.0
        t = np.r_[t[:1], t, t[-1:]]  # an open end along its neighbour's normal (see ``despiked``)
        t = t / np.hypot(*t.T)[:, None]
        for at_end, tangent in zip((0, -1), given):
            if tangent is not None:  # ... or its given tangent's
                t[at_end] = tangent
        normal = perp(t)
        turn, span, rows, at, _ = turn_rows(sub, normal, False, given)
        k = turn / span
        big = np.zeros((len(k), len(sub) + 2))  # dk/dd, dense: the window is small (a column either side)
        big[np.arange(len(k))[:, None], at[:, None] + np.arange(3)] = rows
        big = big[:, 1:-1]
        if order == 1:
            w = 1.0 / np.sqrt(0.5 * (span[1:] + span[:-1]))
        else:
            w = 1.0 / (np.sqrt(span[1:-1]) * 0.5 * (span[2:] + span[:-2]))
        off = sub[free] - base[free]
        along = (off * normal[free]).sum(axis=1)
        root = np.sqrt(np.maximum(along ** 2 - (off * off).sum(axis=1) + inner * inner, 0.0))
        lo, hi = -along - root, -along + root  # the disc's chord along the normal
        a = (np.diff(big, n=order, axis=0) * w[:, None])[:, free]
        try:  # k_ss blind to a move (order 2 beside a given tangent: the curvature changed linearly): no window
            d, side = _box_least_squares(a.T @ a, a.T @ (-np.diff(k, n=order) * w), lo, np.maximum(hi, lo), side)
        except np.linalg.LinAlgError:
            return None
        moved = sub[free] + d[:, None] * normal[free]
        gap = np.hypot(*(moved - base[free]).T)
        over = gap > inner  # the chord's ends, off the disc by rounding: back onto it
        moved[over] = base[free][over] + (moved[over] - base[free][over]) * (inner / gap[over])[:, None]
        sub[free] = moved
        if np.abs(d).max() <= _SETTLED * inner:  # the next step would be far smaller still
            break
    q = p.copy()
    q[idx] = sub
    return q
