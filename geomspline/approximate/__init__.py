"""Few lines and arcs within a certified tolerance of planar points (what G2/G3
controllers, laser cutters and CAD sketches want), beyond the book's §6.1-6.3.

Layers, one per module: ``kernels`` (exact largest distances between segments and
arcs, on the point-arc distance of :mod:`geomspline.core.planar`), ``certificate``
(two-sided distance between a segment and a stretch of polyline), ``corners`` (turns
no G1 chain within tol follows), ``primitives`` (the fewest line and circle runs),
``polish`` (their G1 least-squares fit, cut where it does not certify), ``shooting``
(its solver), ``search`` (the greedy G1 chain with look-ahead) and this driver (input
checks, reference curve, corners - found, and added where a chain gets stuck -,
assembly, the G1 check).
Only :func:`approximate_arcs` is public; the layers are its private building blocks,
documented in one line each.
"""

import warnings

import numpy as np

from ..core._blas import blas_single_thread
from ..core.arcspline import ArcSpline
from ..biarc import biarc_interpolate
from ..core.planar import arc_point, rotate, vertex_arc_lengths
from ..core.turns import sign_changes, turn_signs
from ..core.validation import as_points, non_negative, positive
from .certificate import chain_deviation, deviation
from .corners import detect_corners
from .polish import LONG, MAX_FIT_SEGMENTS, Cornered, g1_fit, sign_limit
from .primitives import forced_changes, free_runs, sharpest_turn
from .search import SEARCH_SHARE, Limits, NoChain, chain, refine, trial_junction

__all__ = ["approximate_arcs", "CornerWarning", "InflectionWarning"]


class CornerWarning(UserWarning):
    """Corners were added where no G1 chain within tol turns (automatic corners only)."""


class InflectionWarning(UserWarning):
    """The arc spline turns where the points do not: no chain within tol keeps their
    inflections."""


_REFERENCES = ("polyline", "spline")
_SAG = 1.0 / 64  # reference="spline": the samples stay this share of tol from the spline
_FINER = (1.0, 0.7, 0.5)  # shares of the search tolerance for the free runs tried in turn
_FLAT = 1e-4  # arcs flatter than curvature _FLAT / extent only where the data demand them
_G1 = 1e-8  # tangent jump (rad) above which a joint is not G1: far above rounding, far below sight
_CALM = np.radians(30.0)  # a piece turning less over 4 tol either side holds no corner for its fit to find
_QUICK = 1.25  # the margin a half share's extrapolation clears to decide alone (its rows are half as many,
# its estimate twice as coarse; on the census's long pieces it never overrules the full share)
_LOOSE, _STRICT, _FIT = range(3)  # how a piece's stuck chain is answered (``_chain_rows``)


def approximate_arcs(points, tol, *, closed=False, reference="polyline", corners=None,
                     corner_angle=30.0, min_radius=None, max_radius=None, min_length=None, progress=None):
    """Few-segment chain of lines and circular arcs within ``tol`` of planar points.

    Parameters
    ----------
    points : (n, 2) array_like
        The curve's points, in order.
    tol : float
        Largest allowed distance, > 0.
    closed : bool
        The points form a closed curve.
    reference : {"polyline", "spline"}
        What the chain is certified against.  ``"polyline"``: the polyline through the
        points (CAM input that *is* a polyline: drawings, toolpaths, dense scans).
        ``"spline"``: the biarc spline through the points (§6.1): every point within
        tol and the chain follows the smooth curve that sparse points sample
        (published coordinates, 30-300 points).
    corners : sequence of int, optional
        Indices of the points where the tangent may jump (kept sharp).  Default:
        detected (``corners.detect_corners``); ``()`` for none.
    corner_angle : float
        Smallest turn, in degrees, between the lines fitted on either side of a point
        (over 6 tol of arc length) for it to be detected as a corner.
    min_radius, max_radius : float, optional
        Bounds on every arc's radius (lines are always allowed).
    min_length : float, optional
        Shortest allowed segment.
    progress : callable, optional
        ``progress(done, total)``: how many of the ``total`` points are chained, called
        as the chain advances (an exception it raises, e.g. a Stop, ends the call).

    Returns
    -------
    ArcSpline
        G1 at every joint except ``spline.corners`` (which sit exactly on the corner
        points), starting at the first point and, when open, ending at the last.
        ``spline.max_deviation`` is the certified bound (<= tol) of the two-sided
        (Hausdorff) distance to the reference.  Lines have curvature exactly 0; no arc
        is flatter than curvature 1e-4 / extent unless the data demand it.

    Raises
    ------
    ValueError
        Bad input, or no chain within tol and the limits (naming the point).

    Notes
    -----
    Each segment leaves its junction tangent to the previous one; the points it can
    follow are found from one curvature interval per point, and where it ends (anywhere
    along the polyline) is chosen so that the next segment reaches farthest
    (``search``).  Every segment is then certified exactly (``certificate``).
    Memory is linear in n and time about linear.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, np.pi, 50)
    >>> slot = np.vstack([np.c_[np.linspace(0, 4, 40), np.zeros(40)],
    ...                   np.c_[4 + np.sin(t), 1 - np.cos(t)][1:],
    ...                   np.c_[np.linspace(4, 0, 40), np.full(40, 2.0)][1:],
    ...                   np.c_[-np.sin(t), 1 + np.cos(t)][1:-1]])
    >>> arcs = approximate_arcs(slot, 1e-3, closed=True)
    >>> len(arcs), int((arcs.curvatures == 0).sum())
    (4, 2)
    """
    p = as_points(points, closed=closed)
    tol = positive(tol, "tol")
    if reference not in _REFERENCES:
        raise ValueError(f"reference must be one of {_REFERENCES}, got {reference!r}")
    min_radius = None if min_radius is None else non_negative(min_radius, "min_radius")
    min_length = None if min_length is None else non_negative(min_length, "min_length")
    if max_radius is not None and not max_radius > 0:
        raise ValueError(f"max_radius must be > 0, got {max_radius!r}")
    if min_radius and max_radius is not None and min_radius > max_radius:
        raise ValueError(f"min_radius {min_radius} exceeds max_radius {max_radius}")
    if not (np.isfinite(corner_angle) and 0 < corner_angle < 180):
        raise ValueError(f"corner_angle must be in (0, 180) degrees, got {corner_angle!r}")
    if progress is not None and not callable(progress):
        raise ValueError("progress must be callable(done, total)")
    with blas_single_thread():  # many small least-squares problems
        return _approximate(p, tol, closed, reference, corners, corner_angle, min_radius, max_radius, min_length,
                            progress)


def _approximate(p, tol, closed, reference, corners, corner_angle, min_radius, max_radius, min_length,
                 progress):
    """Worked in a frame of the data (origin at the first point, first chord along x,
    extent 1), so that the result moves, turns and scales with the points."""
    n = len(p)
    origin, scale = p[0].copy(), float(np.ptp(p, axis=0).max())
    u = (p[1] - p[0]) / np.hypot(*(p[1] - p[0]))
    frame = np.array([[u[0], u[1]], [-u[1], u[0]]])  # rows: the frame's axes
    p = (p - origin) @ frame.T / scale
    tol = tol / scale
    shrink = (lambda v: None if v is None else v / scale)  # noqa: E731
    limits = Limits(shrink(min_radius), shrink(max_radius), shrink(min_length), _FLAT)
    cut = _corner_points(p, tol, closed, corners, corner_angle)
    rows, first, sag, added, done = [], [], 0.0, [], 0
    cornering = corners is None and not limits.active and reference == "polyline"
    todo = [(piece, wrap, _FIT if cornering else _LOOSE, None) for piece, wrap in _pieces(n, cut, closed)[::-1]]
    while todo:
        piece, wrap, level, stuck = todo.pop()  # how a stuck chain is answered (_FIT, _STRICT, _LOOSE)
        sub = p[piece % n]
        if reference == "spline":
            spline = biarc_interpolate(sub, closed=wrap)
            sub, sag = spline.sample(tol=_SAG * tol), _SAG * tol
            if wrap:
                sub = sub[:-1]
        try:
            tick = None if progress is None else \
                (lambda share, base=done, size=len(piece) - 1: progress(min(n, base + int(share * size)), n))
            piece_rows = _piece_chain(sub, None if reference == "spline" else piece % n, tol - sag, wrap, limits,
                                      level, tick, stuck)
        except NoChain as exc:
            # automatic corners and no limits: a corner where the chain stuck (the polyline's
            # own corners are always within tol) if the polyline turns there by the corner
            # angle (the fit stuck) or half of it (no chain keeps the inflections); else the
            # piece again, answered more patiently; at last the refusal
            if level == _FIT and exc.greedy:
                level = _STRICT  # the fits found no corner: _STRICT would repeat them and this chain
            at, turn = _added_corner(p, piece, exc.index, wrap) if cornering else (None, 0.0)
            if level > _LOOSE and turn < np.radians(corner_angle) * (1.0 if level == _FIT else 0.5):
                todo.append((piece, wrap, level - 1, exc))  # (what the piece tried stands)
                continue
            if at is None:
                x, y = origin + scale * exc.point @ frame
                where = f"point {exc.index} " if exc.index is not None else ""
                raise ValueError(
                    f"no G1 arc spline within tol={scale * tol:g} and the limits: no segment leaving the chain "
                    f"near {where}({x:.6g}, {y:.6g}) stays within them; a corner there (pass its index in "
                    f"corners= or lower corner_angle), points too sparse for the polyline "
                    f"(reference='spline'), or raise tol / relax the limits") from None
            added.append(int(piece[at] % n))
            todo += [(piece[at:], False, _FIT, None), (piece[:at + 1], False, _FIT, None)] if not wrap else \
                [(np.arange(piece[at], piece[at] + n + 1), False, _FIT, None)]
            continue
        first.append(len(rows))
        rows += piece_rows
        done += len(piece) - 1
        if progress is not None:
            progress(min(done, n), n)
    if progress is not None:
        progress(n, n)
    if added:
        warnings.warn(f"approximate_arcs: no G1 chain within tol turns at point{'s' * (len(added) > 1)} "
                      f"{', '.join(map(str, sorted(added)))}: corner{'s' * (len(added) > 1)} added there",
                      CornerWarning, stacklevel=3)
    a, t, k, length = (np.array([r[h] for r in rows]) for h in range(4))
    corner_segments = (first if closed else first[1:]) if len(cut) or added else ()
    out = ArcSpline(origin + scale * a @ frame, t @ frame, k / scale, scale * length, closed=closed,
                    corners=corner_segments)
    _check_g1(out, scale)
    out.max_deviation = scale * (float(max(r[6] for r in rows)) + sag)
    out.added_corners = np.array(sorted(added), dtype=np.intp)
    return out


def _check_g1(spline, scale):
    """The promise checked on the result: one contiguous path (to 1e-9 of the extent), G1
    at every joint that is not a corner (to _G1)."""
    joint = np.arange(len(spline)) if spline.closed else np.arange(1, len(spline))
    before = joint - 1
    te, ts = spline.end_tangents[before], spline.start_tangents[joint]
    turn = np.abs(np.arctan2(te[:, 0] * ts[:, 1] - te[:, 1] * ts[:, 0], (te * ts).sum(axis=1)))
    gap = np.hypot(*(spline.end_points[before] - spline.start_points[joint]).T)
    smooth = ~np.isin(joint, spline.corners)
    bad = (gap > 1e-9 * scale) | (smooth & (turn > _G1))
    if bad.any():
        raise RuntimeError(f"approximate_arcs: internal error, the chain breaks G1 at joint {int(joint[bad][0])} "
                           f"(turn {float(turn[bad][0]):.3g} rad, gap {float(gap[bad][0]):.3g}); please report it")


def _added_corner(p, piece, index, wrap):
    """Where to add a corner to a piece whose chain stuck near data point ``index``: the
    inner vertex of the piece within two points before or three after it that turns
    most (a whole closed curve stuck nowhere in particular: its sharpest vertex): its
    position in the piece (or None) and its turn."""
    n, m = len(p), len(piece)
    if index is None:
        at = np.arange(m) if wrap else np.zeros(0, dtype=np.intp)
    else:
        hits = np.flatnonzero(piece % n == index)
        lo, hi = (0, m) if wrap else (1, m - 1)
        at = np.arange(max(hits[0] - 2, lo), min(hits[0] + 4, hi)) if len(hits) else np.zeros(0, dtype=np.intp)
    if len(at) == 0:
        return None, 0.0
    x = p[piece % n]
    before, after = x[at] - x[(at - 1) % m], x[(at + 1) % m] - x[at]
    turn = np.abs(np.arctan2(before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0], (before * after).sum(axis=1)))
    return int(at[np.argmax(turn)]), float(turn.max())


def _corner_points(p, tol, closed, corners, corner_angle):
    n = len(p)
    if corners is None:
        return detect_corners(p, tol, closed, np.radians(corner_angle))
    c = np.asarray(corners, dtype=float).reshape(-1)
    if not np.isfinite(c).all() or (c != np.round(c)).any() or ((c < 0) | (c > n - 1)).any():
        raise ValueError(f"corners: expected point indices in [0, {n - 1}], got {corners!r}")
    c = np.unique(c.astype(np.intp))
    return c if closed else c[(c > 0) & (c < n - 1)]


def _pieces(n, cut, closed):
    """Index runs between corners (as absolute indices, wrapping past n when closed), and
    whether the run is a whole closed curve."""
    if not closed:
        b = np.concatenate([[0], cut, [n - 1]])
        return [(np.arange(b[i], b[i + 1] + 1), False) for i in range(len(b) - 1)]
    if len(cut) == 0:
        return [(np.arange(n), True)]
    b = np.append(cut, cut[0] + n)
    return [(np.arange(b[i], b[i + 1] + 1), False) for i in range(len(b) - 1)]


def _piece_chain(sub, piece, tol, wrap, limits, level, tick=None, stuck=None):
    """Rows of the chain along one piece: its chord when that is within tol (a straight
    piece between corners), else ``_chain_rows``, runs of lines merged."""
    chord = None if wrap else _chord(sub, tol, limits)
    return [chord] if chord is not None else \
        _merge_lines(_chain_rows(sub, piece, tol, wrap, limits, level, tick, stuck))


def _chord(sub, tol, limits):
    """The row of the line from the first point of an open piece to its last, or None
    when the piece strays from it by more than tol (or the limits refuse it)."""
    d = sub[-1] - sub[0]
    length = float(np.hypot(*d))
    if length == 0 or not limits.segment_ok(np.zeros(1), np.array([length])).all():
        return None
    t = d / length
    w = sub[1:-1] - sub[0]
    if len(w) and np.abs(w[:, 0] * t[1] - w[:, 1] * t[0]).max() > tol:  # a vertex off the line: no need to measure
        return None
    last = float(len(sub) - 1)
    dev = deviation(sub, sub[:1], t[None], np.zeros(1), np.array([length]), np.zeros(1), np.array([last]))[0]
    return (sub[0], t, 0.0, length, 0.0, last, dev) if dev <= tol else None


def _tightened(rows, q, wrap, period):
    """Rows with each distance bound tightened by ``chain_deviation``."""
    a, t, k, length = (np.array([r[h] for r in rows]) for h in range(4))
    j0, j1 = np.array([r[4] for r in rows]), np.array([r[5] for r in rows])
    tight = chain_deviation(q, a, t, k, length, j0, j1, wrap, period)
    return [r[:6] + (min(r[6], d),) for r, d in zip(rows, tight)]


def _merge_lines(rows):
    """Rows with each run of consecutive lines made one line: in a G1 chain they are
    collinear, so the merged line is the same geometry, its stretch the union and its
    bound the larger (a closed lap keeps its start)."""
    out = [rows[0]]
    for r in rows[1:]:
        last = out[-1]
        if r[2] == 0 and last[2] == 0:
            out[-1] = (last[0], last[1], 0.0, last[3] + r[3], last[4], r[5], max(last[6], r[6]))
        else:
            out.append(r)
    return out


def _chain_rows(sub, piece, tol, wrap, limits, level, tick=None, stuck=None):
    """Rows (a, t, k, L, j0, j1, dev) of the chain along one piece, their bounds those of
    ``chain_deviation``: one G1 segment per
    free primitive run when that certifies (``polish``; the fewest possible), else
    the run split finer (where a coarser share's certified fit was refused for its sign
    changes and the finer runs have as many, that fit), else the greedy chain
    (``search``).  ``level``: _FIT, a fit
    that no cut brings near tol raises NoChain there; _STRICT, so does a greedy chain
    that cannot keep the polyline's inflections; _LOOSE, that chain may add some (and
    warns).  ``stuck``: the NoChain of the piece's last try, asked again more patiently:
    its fits found nothing or a corner (and, ``stuck.greedy``, its strict greedy chain
    stuck), the same again, so they are not repeated."""
    q, origin, data = refine(np.vstack([sub, sub[:1]]) if wrap else sub, tol)
    origin = None if piece is None else np.append(piece, piece[:1])[origin]
    search_tol = SEARCH_SHARE * tol
    known = None  # runs of the full share already found
    if wrap:  # start the lap at a primitive boundary
        bounds, prims = free_runs(q, search_tol, data, limit=MAX_FIT_SEGMENTS)
        if bounds is not None and len(bounds) > 2:
            b = bounds[1]
            q = np.vstack([q[b:-1], q[:b + 1]])
            data = np.concatenate([data[b:-1], data[:b + 1]])
            origin = None if origin is None else np.concatenate([origin[b:-1], origin[:b + 1]])
            known = (bounds[1:-1] - b, prims[1:-1])  # all but the run through the seam stand
    inflections = sign_changes(turn_signs(q[:-1] if wrap else q, wrap), wrap)  # the polyline's own
    estimate, exact = None, False  # of the greedy chain's count, for long pieces (or a bound reaching the runs')
    forced = None  # sign changes every chain within tol has (``forced_changes``), when needed
    refused = []  # certified fits of a coarser share refused for their sign changes (``g1_fit``)
    for share in _FINER if stuck is None else ():
        bounds, prims = free_runs(q, share * search_tol, data, limit=MAX_FIT_SEGMENTS,
                                  known=known if share == 1 else None)
        if bounds is not None and len(prims) > LONG and (estimate is None or (not exact and estimate < len(prims))):
            estimate, exact = _greedy_estimate(q, data, tol, search_tol, limits, len(prims))
        if bounds is None or (len(prims) > LONG and estimate < len(prims)):
            break  # (a long piece the greedy chain does in fewer segments than the runs)
        allowed = sign_limit(prims, wrap, inflections)
        for rows in refused:  # one within this share's limit, no longer than its fit (one segment per run)
            if len(rows) <= len(prims) and sign_changes(np.sign([r[2] for r in rows]), wrap) <= allowed:
                return rows
        if allowed < inflections and forced is None:  # (where a corner may hide, the fit must find it)
            forced = forced_changes(q, tol, wrap) if sharpest_turn(q, tol) < _CALM else 0
        if allowed < inflections and forced > allowed:
            continue  # every chain within tol turns more often than this fit may
        try:
            rows = g1_fit(q, bounds, prims, wrap, tol, limits, data, inflections, split=share == 1, refused=refused)
        except Cornered as exc:  # a corner near there: where allowed, the driver adds it
            if level == _FIT and origin is not None:
                raise NoChain(q[exc.index], int(origin[exc.index])) from None
            break
        if rows is not None:
            return rows
    rows = None
    if stuck is None or not stuck.greedy:
        try:
            rows, qq, period = _greedy(q, origin, data, tol, search_tol, wrap, limits, True, tick)
        except NoChain as exc:  # no chain keeps the inflections locally: one that may add some
            if level > _LOOSE:
                exc.greedy = True  # (at _STRICT the same chain again: the driver need not ask)
                raise
    if rows is None:
        rows, qq, period = _greedy(q, origin, data, tol, search_tol, wrap, limits, False, tick)
    if sign_changes(np.sign([r[2] for r in rows]), wrap) > inflections:
        warnings.warn("approximate_arcs: the arc spline adds inflections the points do not have (no chain within "
                      "tol keeps them where the chords sag far inside the curve): sample the curve more densely, "
                      "use reference='spline', or raise tol", InflectionWarning, stacklevel=5)
    return _tightened(rows, qq, wrap, period)


def _greedy_estimate(q, data, tol, search_tol, limits, runs, share=0.1):
    """Segments of the greedy chain along q, extrapolated from its first ``share`` of
    the length (the fit of a long piece has at least one per free run), and whether
    that is the estimate itself: the chain stops once it extrapolates to ``runs`` or
    more, and that lower bound is returned (the chain stops as soon as it is sure to
    get there: ``search.chain``'s ``most``).  The first half of that share is asked
    first, whether it extrapolates to _QUICK times ``runs`` (a long piece far from the
    greedy's count: that chain is a few times shorter, its extrapolation coarser); if
    so, that lower bound over _QUICK is returned."""
    cum = vertex_arc_lengths(q)
    quick = _extrapolated(q, data, tol, search_tol, limits, _QUICK * runs, 0.5 * share, cum)[0]
    if _QUICK * runs <= quick < np.inf:
        return quick / _QUICK, False  # (as cleared: asked again should the runs outgrow it)
    return _extrapolated(q, data, tol, search_tol, limits, runs, share, cum)


def _extrapolated(q, data, tol, search_tol, limits, runs, share, cum):
    """``_greedy_estimate`` from the first ``share`` of the length (``cum``: q's vertex arc lengths)."""
    k = max(int(np.searchsorted(cum, share * cum[-1])), 2)
    scale = cum[-1] / cum[k]
    most = max(int(np.ceil(runs / scale)), 1)
    while most * scale < runs:  # (as the estimate is computed)
        most += 1
    try:
        rows = chain(q[:k + 1].copy(), 0, k, tol, search_tol, limits, strict=False, data=data[:k + 1], most=most)
    except NoChain:
        return np.inf, True
    if not rows or rows[-1][5] < k:  # short of the end: sure to have most rows or more
        return max(len(rows), most) * scale, False
    return len(rows) * scale, len(rows) < most


def _reversed_rows(rows, last):
    """Rows (a, t, k, L, j0, j1, dev) of a chain along the reversed polyline (vertices
    last ... 0) as the same arcs run forwards."""
    out = []
    for a, t, k, length, j0, j1, dev in reversed(rows):
        end = arc_point(np.asarray(a), np.asarray(t), k, length)
        out.append((end, -rotate(np.asarray(t), k * length), -k, length, last - j1, last - j0, dev))
    return out


def _greedy(q, origin, data, tol, search_tol, wrap, limits, strict, tick=None):
    """The greedy chain (``search.chain``) along the refined piece q (``data``: its data
    points); a closed one from a trial junction, and from a second start half a lap on
    when the first gets stuck; a strict open one from the other end when it gets stuck,
    or at once when its start's heading leaves the polyline (``chain``'s ``hopeless``)."""
    if not wrap:
        try:
            return chain(q, 0, len(q) - 1, tol, search_tol, limits, origin=origin, strict=strict, tick=tick,
                         data=data, hopeless=strict), q, None
        except NoChain:
            if not strict:
                raise
            # stuck near the end: the chain from the other end (whose stuck point, if any, differs)
            back = chain(q[::-1].copy(), 0, len(q) - 1, tol, search_tol, limits,
                         origin=None if origin is None else origin[::-1], strict=True, tick=tick, data=data[::-1])
            return _reversed_rows(back, len(q) - 1), q, None
    m = len(q) - 1  # a lap
    qq = np.vstack([q[:-1], q[:-1], q[:1]])
    lap_data = np.concatenate([data[:-1], data[:-1], data[:1]])
    error = NoChain(qq[0], None)
    for start in (0, m // 2):
        try:
            J, T, j = trial_junction(qq, start, 2 * m, tol, search_tol, limits, strict, lap_data)
            if j + m > 2 * m:
                continue
            lap = None if tick is None else (lambda share, j=j: tick(max(share * (j + m) - j, 0) / m))
            return chain(qq, (J, T, j), j + m, tol, search_tol, limits, close=(J, T, j + m),
                         origin=None if origin is None else np.tile(origin[:-1], 2), strict=strict, tick=lap,
                         data=lap_data), qq, m
        except NoChain as exc:
            error = exc
    raise error
