"""G-code: feed moves in (G1/G2/G3 with I/J/K or R, one ArcSpline per run between
rapid moves), programs out that LinuxCNC and grbl run as they are; the word and plane
tables that the welder (``geomspline.weld``) reads programs with too.

The writer's program states its modes (plane G17/G18/G19, units G21/G20, absolute G90, feed per
minute G94, incremental arc centres G91.1, no cutter or length compensation, no canned
cycle), sets a feed before the first cut, goes with G0 to the start of each spline and
then cuts it with G1/G2/G3 only -- corners too, so a laser never switches off inside a
contour -- and ends with M2 (or M30), wrapped in ``%`` when asked.

Rounding is part of the geometry, not an afterthought.  Coordinates are written on the
grid of ``digits`` decimals (h = 10^-digits); the segment table is taken with line_tol
= h / 2, so an arc that the grid cannot tell from its chord is a G1.  Each arc's centre
is chosen among the grid points next to the perpendicular bisector of its *rounded* end
points so that its start and end radii agree within h (grbl rejects a mismatch over
0.005 mm and 0.1% of r, LinuxCNC one over about 0.028 mm) and the written arc stays
closest to the exact one; arcs of radius below 0.00005 inch, which LinuxCNC refuses,
are lines.  The largest distance between the written path and the spline is bounded per
move and returned; with ``tol`` the program is refused, or written with more digits,
unless that bound plus the spline's certified ``max_deviation`` is within ``tol``.
"""

import re
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..core.arcspline import arc_spline_from_pieces
from ..core.validation import InputError, non_negative, shown
from .files import as_splines, write_text

NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)"  # a G-code number: no exponent
WORD = re.compile(rf"\s*([A-Za-z])\s*({NUMBER})")
COMMENT = re.compile(r"\([^)]*\)|;.*$")
#: per plane G17/G18/G19: the arc's first and second axis, the third axis, the centre words
PLANES = {17: ("X", "Y", "Z", "I", "J"), 18: ("Z", "X", "Y", "K", "I"), 19: ("Y", "Z", "X", "J", "K")}
#: the writer's plane names
PLANE_NAMES = {"xy": 17, "zx": 18, "yz": 19}


def words(code):
    """(letter in upper case, value) pairs of a line of plain words, comments dropped,
    or None when it holds anything else.

    Examples
    --------
    >>> words("g1 X1.5 (cut) y-2 ; done"), words("G1 X[#1]")
    ([('G', 1.0), ('X', 1.5), ('Y', -2.0)], None)
    """
    code = COMMENT.sub(" ", code)
    pairs, end = [], 0
    for m in WORD.finditer(code):
        if code[end:m.start()].strip():
            return None
        pairs.append((m.group(1).upper(), float(m.group(2))))
        end = m.end()
    if code[end:].strip():
        return None
    return pairs



_UNITS = {"mm": ("G21", 4, 3), "inch": ("G20", 5, 4)}  # word, default digits, fewest digits
# LinuxCNC refuses arcs of radius below 0.00005 inch ("Zero-radius arc"): such arcs are G1
_MIN_RADIUS = {"mm": 0.00005 * 25.4, "inch": 0.00005}
_AXIS_ORDER = "XYZIJK"
DEFAULT_FEED = {"mm": 500.0, "inch": 20.0}  # units per minute, used (with a warning) when no feed is given
MAX_DIGITS = 9
_TWO_PI = 2 * np.pi


@dataclass
class GcodeProgram:
    """A G-code program and what it guarantees.

    Attributes
    ----------
    text : str
        The program.
    max_error : float
        Bound on the distance between the written path (after rounding) and the
        spline(s), both ways.
    digits : int
        Decimals used.
    moves : int
        Cutting moves (G1/G2/G3).
    arcs : int
        How many of them are G2/G3.
    """

    text: str
    digits: int
    max_error: float
    moves: int
    arcs: int
    feed: float


class FeedWarning(UserWarning):
    """No feed was given: the program uses ``DEFAULT_FEED``."""


def format_int(values, digits):
    """Decimal text of integers counted in units of 10^-digits: the shortest that
    reads back exactly (no trailing zeros, no exponent).

    Examples
    --------
    >>> format_int([12500, -50, 0, 3], 4)
    ['1.25', '-0.005', '0', '0.0003']
    """
    scale = 10**digits
    out = []
    for n in values:
        q, r = divmod(abs(n), scale)
        text = f"{q}.{r:0{digits}d}".rstrip("0") if r else str(q)
        out.append(f"-{text}" if n < 0 else text)
    return out


def _number(x, digits):
    return format_int([int(round(float(x) * 10**digits))], digits)[0]


def _in_range(angle, start, sweep):
    """Whether polar ``angle`` lies on the arc from ``start`` turning ``sweep`` (signed)."""
    return np.mod(np.sign(sweep) * (angle - start), _TWO_PI) <= np.abs(sweep)


def _radial_range(centre, radius, start, sweep, other):
    """Smallest and largest distance from ``other`` to the points of an arc."""
    d_vec = centre - other
    d = np.hypot(d_vec[..., 0], d_vec[..., 1])
    psi = np.arctan2(d_vec[..., 1], d_vec[..., 0])
    # |X - other|^2 = d^2 + rho^2 + 2 d rho cos(t - psi'), psi' the direction other -> centre
    psi_out = psi + np.pi  # the arc point farthest from `other` lies along +d_vec
    c_ends = np.stack([np.cos(start - psi_out), np.cos(start + sweep - psi_out)])
    c_max = np.where(_in_range(psi_out, start, sweep), 1.0, c_ends.max(axis=0))
    c_min = np.where(_in_range(psi, start, sweep), -1.0, c_ends.min(axis=0))

    def dist(c):
        return np.sqrt(np.maximum(d * d + radius * radius + 2 * d * radius * c, 0.0))

    return dist(c_min), dist(c_max)


def _arc_errors(c_true, r_true, a_true, s_true, c_w, r0, r1, a_w, s_w):
    """Bound of the distance between an exact arc and a written one (centre c_w, radius
    going from r0 to r1), both ways, apart from the end points (bounded separately)."""
    lo, hi = np.minimum(r0, r1), np.maximum(r0, r1)
    # written -> exact circle: the written radius anywhere in [lo, hi]
    g_lo_a, g_hi_a = _radial_range(c_w, lo, a_w, s_w, c_true)
    g_lo_b, g_hi_b = _radial_range(c_w, hi, a_w, s_w, c_true)
    out = np.maximum.reduce([np.abs(g - r_true) for g in (g_lo_a, g_hi_a, g_lo_b, g_hi_b)])
    # exact -> written: distance to a radius anywhere in [lo, hi] about c_w
    g_lo, g_hi = _radial_range(c_true, r_true, a_true, s_true, c_w)
    back = np.maximum.reduce([np.abs(g - r) for g in (g_lo, g_hi) for r in (lo, hi)])
    return np.maximum(out, back)


_OFFSETS = np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)], dtype=np.int64)


class RoundedMoves(NamedTuple):
    """The moves of one spline on the output grid (ints in units of 10^-digits).

    Attributes
    ----------
    vertices : ndarray (n+1, 2) of int
        Start of the first move, then each move's end.
    moving : ndarray (n,) of bool
        Moves the grid resolves (the others are left out of the program).
    arc : ndarray (n,) of bool
        Moves written as G2/G3 (the rest as G1).
    ccw : ndarray (n,) of bool
        Counter-clockwise arcs (G3).
    offsets : ndarray (n, 2) of int
        Each arc's centre less its start (I, J).
    error : float
        Bound of the distance between the written path and the spline, both ways.
    """

    vertices: np.ndarray
    moving: np.ndarray
    arc: np.ndarray
    ccw: np.ndarray
    offsets: np.ndarray
    error: float


def moves(spline, digits, min_radius=0.0, *, max_sweep=np.pi):
    """The spline's lines and arcs rounded to ``digits`` decimals, with the bound of the
    written path's distance from it (the rule of the module docstring).

    Parameters
    ----------
    spline : ArcSpline
    digits : int
        Decimals of the output grid.
    min_radius : float
        Arcs of smaller radius are written as lines.
    max_sweep : float, keyword-only
        Arcs sweeping more (radians) are split into equal pieces; below 2 pi, since a
        G2/G3 with I/J turns less than once.

    Returns
    -------
    RoundedMoves

    Examples
    --------
    >>> from geomspline import biarc_interpolate
    >>> m = moves(biarc_interpolate([[0, 0], [10, 5], [20, 0]]), 3)
    >>> m.vertices[:2].tolist(), m.offsets[0].tolist(), int(m.arc.sum()), bool(m.error < 1e-3)
    ([[0, 0], [4410, 3680]], [10000, -7500], 4, True)
    """
    h = 10.0**-digits
    table = spline.segments(line_tol=0.5 * h, max_sweep=max_sweep)
    verts = np.vstack([table.start, table.end[-1:]])
    if not np.isfinite(verts).all():
        raise ValueError("spline has non-finite coordinates")
    if np.abs(verts).max() / h >= 2.0**52:
        raise ValueError(f"coordinates up to {np.abs(verts).max():.3g} do not fit {digits} decimals")
    vi = np.rint(verts / h).astype(np.int64)
    vw = vi * h
    dv = np.hypot(*(vw - verts).T)
    n = len(table)
    end_err = np.maximum(dv[:-1], dv[1:])
    arc = table.is_arc.copy()
    offsets = np.zeros((n, 2), dtype=np.int64)
    sag_true = np.zeros(n)
    sag_true[arc] = 2 * table.radius[arc] * np.sin(np.abs(table.sweep[arc]) / 4) ** 2
    err = end_err + np.where(arc, 0.0, table.chord_error)  # lines: endpoints + chord rule
    a = np.flatnonzero(arc & np.any(vi[:-1] != vi[1:], axis=1))
    if len(a):
        p0, p1 = vw[a], vw[a + 1]
        c, r, sw, a0 = table.centre[a], table.radius[a], table.sweep[a], table.start_angle[a]
        mid = 0.5 * (p0 + p1)
        u = (p1 - p0) / np.hypot(*(p1 - p0).T)[:, None]
        target = c - np.einsum("ij,ij->i", c - mid, u)[:, None] * u  # on the written bisector
        grid = np.rint(target / h).astype(np.int64)[:, None, :] + _OFFSETS[None]  # (na, 9, 2)
        cw = grid * h
        r0 = np.hypot(*(p0[:, None] - cw).transpose(2, 0, 1))
        r1 = np.hypot(*(p1[:, None] - cw).transpose(2, 0, 1))
        t0 = np.arctan2(p0[:, None, 1] - cw[..., 1], p0[:, None, 0] - cw[..., 0])
        t1 = np.arctan2(p1[:, None, 1] - cw[..., 1], p1[:, None, 0] - cw[..., 0])
        sgn = np.sign(sw)[:, None]
        s_w = sgn * np.mod(sgn * (t1 - t0), _TWO_PI)
        with np.errstate(invalid="ignore"):
            e = _arc_errors(c[:, None], r[:, None], a0[:, None], sw[:, None], cw, r0, r1, t0, s_w)
        ok = ((np.abs(r0 - r1) <= h * (1 - 1e-9)) & (np.abs(s_w - sw[:, None]) <= np.pi / 4)
              & (np.minimum(r0, r1) >= min_radius) & (s_w != 0))
        e = np.where(ok, e, np.inf)
        best = np.argmin(e, axis=1)
        rows = np.arange(len(a))
        e_best = e[rows, best]
        keep = np.isfinite(e_best)
        offsets[a[keep]] = grid[rows, best][keep] - vi[a[keep]]
        err[a[keep]] = np.maximum(e_best[keep], end_err[a[keep]])
        demoted = a[~keep]  # no grid centre fits: the chord
        arc[demoted] = False
        err[demoted] = end_err[demoted] + sag_true[demoted]
    moving = np.any(vi[:-1] != vi[1:], axis=1)
    arc &= moving
    still = ~moving  # a move the grid cannot resolve is left out: its extent is its error
    err[still] = np.maximum(dv[:-1], dv[1:])[still] + np.hypot(*(table.end - table.start)[still].T) + sag_true[still]
    float_noise = 64 * np.finfo(float).eps * float(np.abs(verts).max() + np.max(np.abs(offsets), initial=0) * h)
    return RoundedMoves(vi, moving, arc, table.sweep > 0, offsets, float(err.max(initial=0.0)) + float_noise)


def check_options(*, units="mm", feed=None, digits=None, plane="xy", laser=None, laser_mode="M4", program_end="M2",
                  tol=None):
    """ValueError for an option of :func:`gcode_program` out of range (front ends check
    before computing); returns the laser power as a float (or None).

    Examples
    --------
    >>> check_options(digits=0)
    Traceback (most recent call last):
    ...
    ValueError: digits must be an integer in 3..9 for mm, got 0
    """
    if units not in _UNITS:
        raise ValueError(f"units must be one of {sorted(_UNITS)}, got {shown(units)}")
    if plane not in PLANE_NAMES:
        raise ValueError(f"plane must be one of {sorted(PLANE_NAMES)}, got {shown(plane)}")
    if program_end not in ("M2", "M30"):
        raise ValueError(f"program_end must be 'M2' or 'M30', got {shown(program_end)}")
    if laser_mode not in ("M3", "M4"):
        raise ValueError(f"laser_mode must be 'M3' or 'M4', got {shown(laser_mode)}")
    fewest = _UNITS[units][2]
    if digits is not None and (int(digits) != digits or not fewest <= digits <= MAX_DIGITS):
        raise ValueError(f"digits must be an integer in {fewest}..{MAX_DIGITS} for {units}, got {shown(digits)}")
    if feed is not None and not (np.isfinite(feed) and feed > 0):
        raise ValueError(f"feed must be a finite number > 0, got {shown(feed)}")
    if tol is not None and not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a finite number > 0, got {shown(tol)}")
    return None if laser is None else non_negative(laser, "laser power")


def gcode_program(splines, *, units="mm", feed=None, digits=None, plane="xy", laser=None, laser_mode="M4",
                  program_end="M2", percent=False, tol=None):
    """G-code program of ArcSpline(s): one G1 per line, one G2/G3 per arc.

    Parameters
    ----------
    splines : ArcSpline or sequence of ArcSpline
        The paths, each reached by a G0.
    units : {"mm", "inch"}, keyword-only
        Unit of the data (G21 / G20).
    feed : float, optional, keyword-only
        Units per minute (default ``DEFAULT_FEED``, with a :class:`FeedWarning`).
    digits : int, optional, keyword-only
        Decimals (default 4 for mm, 5 for inch; at least 3 / 4, so that radii can meet
        grbl's 0.005 mm rule).
    plane : {"xy", "zx", "yz"}, keyword-only
        G17, G18 (u -> Z, v -> X) or G19 (u -> Y, v -> Z); the spline's (u, v) mapped so
        that counter-clockwise stays G3.
    laser : float, optional, keyword-only
        Power S of a laser switched on (``laser_mode`` M3 constant or M4 dynamic) after the
        G0 to each path and off (M5) after it.
    laser_mode : {"M4", "M3"}, keyword-only
    program_end : {"M2", "M30"}, keyword-only
    percent : bool, keyword-only
        Wrap the program in ``%`` lines.
    tol : float, optional, keyword-only
        Largest distance the written path may have from the points the spline approximates
        (its ``max_deviation`` plus the rounding bound; from the spline itself when it has
        none).  Without ``digits`` more decimals are used until it holds.

    Returns
    -------
    GcodeProgram

    Raises
    ------
    ValueError
        For a bad option, or ``digits`` too few for ``tol`` (naming how many are needed).

    Examples
    --------
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])  # four arcs of radius 12.5
    >>> program = gcode_program(spline, feed=300)
    >>> print(program.text, end="")
    (geomspline: 1 path, 4 moves, 4 arcs, mm, within 5e-05 of the spline)
    G17 G21 G90 G94 G91.1 G40 G49 G80
    F300
    G0 X0 Y0
    G2 X4.4098 Y3.6803 I10 J-7.5
    G2 X10 Y5 I5.5902 J-11.1803
    G2 X15.5902 Y3.6803 I0 J-12.5
    G2 X20 Y0 I-5.5902 J-11.1803
    M2
    >>> program.arcs, bool(program.max_error < 1e-4)
    (4, True)
    """
    laser = check_options(units=units, feed=feed, digits=digits, plane=plane, laser=laser, laser_mode=laser_mode,
                          program_end=program_end, tol=tol)
    unit_word, default_digits, fewest = _UNITS[units]
    if feed is None:
        feed = DEFAULT_FEED[units]
        warnings.warn(f"no feed given: F{feed:g} ({units}/min) written", FeedWarning, stacklevel=2)
    splines = as_splines(splines)
    certified = max(float(getattr(s, "max_deviation", None) or 0.0) for s in splines)
    if tol is not None and certified >= tol:
        raise ValueError(f"the spline's certified deviation {certified:.3g} leaves nothing of tol {tol:g} for rounding")
    d = default_digits if digits is None else int(digits)
    while True:
        rounded = [moves(s, d, _MIN_RADIUS[units]) for s in splines]
        error = max(m.error for m in rounded)
        if tol is None or certified + error <= tol:
            break
        if digits is not None or d == MAX_DIGITS:
            more = "" if d == MAX_DIGITS else f"; use more digits (now {d})"
            raise ValueError(f"with {d} decimals the written path is up to {error:.3g} from the spline, "
                             f"{certified:.3g} + {error:.3g} > tol {tol:g}{more}")
        d += 1
    return _render(rounded, d, error, units, unit_word, feed, plane, laser, laser_mode, program_end, percent)


def _render(rounded, d, error, units, unit_word, feed, plane, laser, laser_mode, program_end, percent):
    g = PLANE_NAMES[plane]
    u, v, _, iu, iv = PLANES[g]
    plane_word, axes, centre_axes = f"G{g}", u + v, iu + iv
    count = sum(int(m.moving.sum()) for m in rounded)
    arcs = sum(int(m.arc.sum()) for m in rounded)
    lines = ["%"] if percent else []
    paths = f"{len(rounded)} path{'s' if len(rounded) > 1 else ''}"
    lines += [f"(geomspline: {paths}, {count} moves, {arcs} arcs, {units}, within {error:.2g} of the spline)",
              f"{plane_word} {unit_word} G90 G94 G91.1 G40 G49 G80",
              f"F{_number(feed, min(d, 3))}"]

    def axis_words(pairs):
        return " ".join(f"{k}{v}" for k, v in sorted(pairs, key=lambda kv: _AXIS_ORDER.index(kv[0])))

    for vi, moving, arc, ccw, offsets, _ in rounded:
        text = np.array(format_int(vi.ravel().tolist(), d), dtype=object).reshape(vi.shape)
        off = np.array(format_int(offsets.ravel().tolist(), d), dtype=object).reshape(offsets.shape)
        lines.append(f"G0 {axis_words(zip(axes, text[0]))}")
        if laser is not None:
            lines.append(f"{laser_mode} S{_number(laser, 3)}")
        for i in np.flatnonzero(moving).tolist():
            end = list(zip(axes, text[i + 1]))
            if arc[i]:
                lines.append(f"{'G3' if ccw[i] else 'G2'} {axis_words(end + list(zip(centre_axes, off[i])))}")
            else:
                lines.append(f"G1 {axis_words(end)}")
        if laser is not None:
            lines.append("M5")
    lines.append(program_end)
    if percent:
        lines.append("%")
    text = "\n".join(lines) + "\n"
    return GcodeProgram(text, d, error, count, arcs, float(feed))


def gcode(splines, **options):
    """G-code text of ArcSpline(s): ``gcode_program(splines, **options).text``.

    Parameters
    ----------
    splines : ArcSpline or sequence of ArcSpline
    **options
        As for :func:`gcode_program`.

    Returns
    -------
    str

    Examples
    --------
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])  # four arcs of radius 12.5
    >>> gcode(spline, feed=300, program_end="M30").splitlines()[-1]
    'M30'
    """
    return gcode_program(splines, **options).text


def write_gcode(splines, path, **options):
    """Write :func:`gcode` to ``path`` (atomically, ASCII).

    Parameters
    ----------
    splines : ArcSpline or sequence of ArcSpline
    path : str or os.PathLike
    **options
        As for :func:`gcode_program`.

    Returns
    -------
    path

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])  # four arcs of radius 12.5
    >>> path = write_gcode(spline, os.path.join(tempfile.mkdtemp(), "c.nc"), feed=300)
    >>> sum(line.startswith("G2") for line in open(path))
    4
    """
    return write_text(path, gcode_program(splines, **options).text, encoding="ascii")


# -- reading --------------------------------------------------------------------------------
def read_arc_splines(path, corner_angle=1e-3):
    """Feed moves of a G-code program as ArcSplines, one per run between rapid moves."""
    state = {"plane": 17, "absolute": True, "ij_absolute": False, "motion": None}
    pos = {"X": 0.0, "Y": 0.0, "Z": 0.0}
    runs, pieces = [], []

    def end_run():
        nonlocal pieces
        if pieces:
            runs.append(pieces)
        pieces = []

    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError as exc:
        raise InputError(path, exc.strerror or str(exc)) from None
    for number, raw in enumerate(lines, start=1):
        if COMMENT.sub(" ", raw).strip().startswith("%"):
            continue
        pairs = words(raw)
        if pairs is None:
            raise InputError(path, f"not G-code: {WORD.sub('', COMMENT.sub(' ', raw)).strip()[:20]!r}", number)
        values = {}
        for letter, value in pairs:
            if letter == "G":
                g = value
                if g in (0, 1, 2, 3):
                    state["motion"] = int(g)
                elif g in (17, 18, 19):
                    end_run()
                    state["plane"] = int(g)
                elif g in (90, 91):
                    state["absolute"] = g == 90
                elif g in (90.1, 91.1):
                    state["ij_absolute"] = g == 90.1
                elif g in (2.5, 5.1, 41, 42, 41.1, 42.1, 81, 82, 83, 84, 85, 86, 87, 88, 89):
                    raise InputError(path, f"G{value:g}: not a plain line or arc move", number)
            elif letter in "XYZIJKRF":
                values[letter] = value
        u, v, third, iu, iv = PLANES[state["plane"]]
        axes = {a for a in "XYZ" if a in values}
        if not axes:
            continue
        new = dict(pos)
        for a in axes:
            new[a] = values[a] if state["absolute"] else pos[a] + values[a]
        motion = state["motion"]
        if motion is None:
            raise InputError(path, "a move before any G0/G1/G2/G3", number)
        p0, p1 = np.array([pos[u], pos[v]]), np.array([new[u], new[v]])
        if motion == 0 or (new[third] != pos[third]):
            if motion != 0 and np.any(p0 != p1):
                raise InputError(path, f"a feed move along {third} and in the plane at once: not a planar path", number)
            end_run()
        elif motion == 1:
            if np.any(p0 != p1):
                pieces.append((p0, p1, (np.nan, np.nan), True))
        else:
            if "R" in values:
                r = values["R"]
                chord = p1 - p0
                c2 = float(chord @ chord)
                if c2 == 0 or 4 * r * r < c2 * (1 - 1e-9):
                    raise InputError(path, f"R{r:g} is too small for the chord {np.sqrt(c2):.6g}", number)
                h = np.sqrt(max(r * r - c2 / 4, 0.0))
                left = np.array([-chord[1], chord[0]]) / np.sqrt(c2)
                # G3 with R > 0 turns counter-clockwise the short way: centre on the left
                side = (1 if motion == 3 else -1) * (1 if r > 0 else -1)
                centre = (p0 + p1) / 2 + side * h * left
            else:
                off = np.array([values.get(iu, 0.0), values.get(iv, 0.0)])
                centre = off if state["ij_absolute"] else p0 + off
            pieces.append((p0, p1, centre, motion == 3))
        pos = new
    end_run()
    out = []
    for run in runs:
        s0 = np.array([p[0] for p in run])
        e0 = np.array([p[1] for p in run])
        closed = len(run) > 1 and np.array_equal(e0[-1], s0[0])
        out.append(arc_spline_from_pieces(s0, e0, [p[2] for p in run], [p[3] for p in run], closed=closed,
                                          corner_angle=corner_angle, name="program"))
    if not out:
        raise InputError(path, "no feed moves (G1/G2/G3) in the program")
    return out
