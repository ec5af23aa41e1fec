"""Arc welding of existing G-code: runs of G1 moves rewritten as certified G2/G3 arcs.

A run is a sequence of consecutive ``G1`` lines in one plane (G17, G18 or G19), G90,
G91.1 (incremental centres) and the same feed, moving the plane's third axis the same
way (not at all: arcs; up or down: helices, linear in the angle, certified in 3D), all
extruding at one rate (within 5 %) or none extruding; it may hold continuation lines
(words without ``G1`` in the modal G1) and moves that go nowhere (dropped when it is
welded).  Every other line -- comments, M-codes, tool changes, G0, feed and mode
changes, expressions -- is passed through byte for byte and ends the run; where a
welded arc left the output in G2/G3, a later line moving in the modal mode gets a bare
``G1`` line before it.  A run is welded (``fit.weld_run``) when that certifies and
gains moves, else passed through.  Every written move ends on an input vertex and
carries the E of the input moves it replaces: E stays proportional to length (within
the run's rate) and every total is the input's exactly, in its E decimals.

Lines are read and written as text that maps bytes one to one (latin-1), with their
own line ends; the welder holds one run at a time (at most ``MAX_RUN`` moves).
"""

import math
from dataclasses import dataclass

import numpy as np

from ..formats.gcode import format_int
from ..core.validation import InputError
from .fit import grbl_accepts, weld_run
from .parse import PLANES, State, candidate, follow, follow_move, sets_motion_mode, uses_motion_mode

__all__ = ["weld_gcode", "WeldStats", "FIRMWARES", "grbl_accepts"]

MAX_RUN = 20_000
E_VARIANCE = 0.05


@dataclass(frozen=True)
class Firmware:
    """What a controller takes: default decimals (mm), smallest arc radius (mm)."""

    digits: int
    min_radius: float


FIRMWARES = {"linuxcnc": Firmware(4, 0.00005 * 25.4), "grbl": Firmware(3, 0.0),
             "marlin": Firmware(3, 0.0), "klipper": Firmware(3, 0.0)}


@dataclass
class WeldStats:
    """Counts of one welding pass: lines read, moves in runs and written for them, arcs
    written, runs welded; ``error`` the largest certified distance of a welded run from
    its input polyline."""

    lines: int = 0
    moves_in: int = 0
    moves_out: int = 0
    arcs: int = 0
    runs: int = 0
    error: float = 0.0


def weld_gcode(lines, tol, *, firmware="marlin", digits=None, min_radius=None, max_radius=None,
               source="<input>", stats=None):
    """Yield the lines of a G-code program with its G1 runs welded into arcs.

    Parameters
    ----------
    lines : iterable of str
        The program's lines, each with its line end (as ``open(..., newline="")`` gives).
    tol : float
        Largest distance, in program units, between the written path of a welded run
        (after rounding) and its input polyline, both ways.
    firmware : {"linuxcnc", "grbl", "marlin", "klipper"}, keyword-only
        Sets the default decimals and the smallest arc radius.
    digits : int, optional, keyword-only
        Output decimals of X, Y, I, J (default: the firmware's, 4 or 3 in mm, one more in
        inch; never fewer than the run's input has).
    min_radius, max_radius : float, optional, keyword-only
        Bounds on arc radii (program units).
    source : str, keyword-only
        The file named in errors (``FILE:LINE: message``).
    stats : WeldStats, optional, keyword-only
        Filled in as the lines go.

    Yields
    ------
    str

    Raises
    ------
    geomspline.core.validation.InputError
        A malformed motion line or binary data (naming FILE:LINE).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, np.pi / 2, 21)  # a quarter circle of radius 10 in 20 moves
    >>> program = ["G17 G21 G90 G91.1\\n", "G0 X10 Y0\\n", "F600\\n"]
    >>> program += [f"G1 X{10 * np.cos(a):.4f} Y{10 * np.sin(a):.4f}\\n" for a in t[1:]] + ["M2\\n"]
    >>> list(weld_gcode(program, 0.01, firmware="linuxcnc"))[3:]  # between the vertices and the chords
    ['G3 X0 Y10 I-10.0169 J-0.0169\\n', 'M2\\n']
    """
    if firmware not in FIRMWARES:
        raise ValueError(f"firmware must be one of {', '.join(FIRMWARES)}, got {firmware!r}")
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a finite number > 0, got {tol!r}")
    if digits is not None and not (int(digits) == digits and 3 <= digits <= 9):
        raise ValueError(f"digits must be an integer in 3..9, got {digits!r}")
    for name, value in (("min_radius", min_radius), ("max_radius", max_radius)):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    welder = _Welder(tol, FIRMWARES[firmware], digits, (min_radius, max_radius), stats or WeldStats())
    state = State()
    for number, line in enumerate(lines, 1):
        body = line.rstrip("\r\n")
        if "\0" in body:
            raise InputError(source, "a NUL byte: binary data, not G-code", number)
        move = candidate(body, state.motion)
        yield from welder.take(state, move if move is not None and state.weldable() else None, line)
        if move is None:
            follow(state, body, (source, number))
        else:
            follow_move(state, move)
        welder.stats.lines = number
    yield from welder.flush()


class _Welder:
    """The run being collected, and its welding when it ends."""

    def __init__(self, tol, firmware, digits, limits, stats):
        self.tol, self.firmware, self.digits, self.limits, self.stats = tol, firmware, digits, limits, stats
        self.run = []  # (line, u, v, E increment or None, words' decimals, E word or None, n)
        self.still = {}  # run index -> the lines after that move that go nowhere (no E)
        self.start = None  # (u, v, absolute E or None, relative E, inch, n, plane): u, v, n as PLANES
        self.arc_mode = False  # the output's modal motion is a welded arc's where the input's is G1

    def take(self, state, move, line):
        """Lines to write before ``line`` is followed: ``line`` joins the run, or ends it."""
        step = self._step(state, move) if move is not None else None
        if step is _STILL and self.run:
            self.still.setdefault(len(self.run) - 1, []).append(line)
            return
        if step is None or step is _STILL:
            yield from self.flush()
            yield from self._as_it_is(line)
            return
        if self.run and (len(self.run) >= MAX_RUN or not self._same_rate(step)):
            yield from self.flush()
        if not self.run:
            u, v, n = PLANES[state.plane][:3]
            self.start = (state.pos[u], state.pos[v], state.pos["E"], state.e_relative, state.inch, state.pos[n],
                          state.plane)
        self.run.append((line, *step))

    def _step(self, state, move):
        """(x, y, e increment, decimals, E word, z) of a move that may join a run, _STILL for
        one that goes nowhere, else None."""
        w, pos = move.words, state.pos
        u, v, n = PLANES[state.plane][:3]
        if move.feed is not None and move.feed != state.feed or state.feed is None:
            return None
        if n in w and pos[n] is None:
            return None
        x, y = w.get(u, pos[u]), w.get(v, pos[v])
        if x == pos[u] and y == pos[v]:
            return _STILL if "E" not in w and all(w[a] == pos[a] for a in w) else None
        de = None
        if "E" in w:
            if state.e_relative:
                de = w["E"]
            elif pos["E"] is not None:
                de = w["E"] - pos["E"]
            else:
                return None
            if de < 0:
                return None  # a wipe that retracts: left as it is
            de = de or None
        return x, y, de, move.decimals, w.get("E"), w.get(n, pos[n])

    def _same_rate(self, step):
        """Whether a step extrudes at the run's rate (within E_VARIANCE), or neither does,
        and moves Z the same way (up, down or not at all)."""
        (x0, y0, e0), (x1, y1) = self.run[0][1:4], self.run[-1][1:3]
        if _sign(_dz(step[5], self.run[-1][6])) != _sign(_dz(self.run[0][6], self.start[5])):
            return False
        if e0 is None or step[2] is None:
            return e0 is None and step[2] is None
        rate0 = e0 / math.hypot(x0 - self.start[0], y0 - self.start[1])
        rate = step[2] / math.hypot(step[0] - x1, step[1] - y1)
        return abs(rate / rate0 - 1) <= E_VARIANCE

    def flush(self):
        """The lines of the run collected so far: welded, or as they were."""
        run, self.run, still, self.still = self.run, [], self.still, {}
        if not run:
            return
        self.stats.moves_in += len(run) + sum(map(len, still.values()))
        grid = _grid(run, self.start, self.digits or self.firmware.digits + self.start[4])
        if len(run) < 2 or grid is None:
            self.stats.moves_out += len(run) + sum(map(len, still.values()))
            for k, r in enumerate(run):
                for line in [r[0]] + still.get(k, []):
                    yield from self._as_it_is(line)
            return
        v, d, e, e_abs, z = grid
        mm = 25.4 if self.start[4] else 1.0
        welded = weld_run(v, d, self.tol, z=z, limits=self.limits, words=PLANES[self.start[6]],
                          controller_min_radius=self.firmware.min_radius / mm, mm=mm)
        if welded is None:
            self.stats.moves_out += len(run) + sum(map(len, still.values()))
            for k, r in enumerate(run):
                for line in [r[0]] + still.get(k, []):
                    yield from self._as_it_is(line)
            return
        self.stats.moves_out += len(welded.lines)
        self.stats.arcs += welded.arcs
        self.stats.runs += 1
        self.stats.error = max(self.stats.error, welded.error)
        last = 0
        for end, text in zip(welded.ends, welded.lines):
            line = run[end - 1][0]
            if end == last + 1 and text.startswith("G1") and not (self.arc_mode and uses_motion_mode(line)):
                yield line  # one input move kept as it is
            else:
                yield text + _e_word(e, e_abs, last, end) + line[len(line.rstrip("\r\n")):]
            self.arc_mode = not text.startswith("G1")
            last = end

    def _as_it_is(self, line):
        """``line`` unchanged; before it a bare ``G1`` when it moves in the modal motion
        and the output's is a welded arc's (the input's being G1)."""
        if self.arc_mode:
            code = line.rstrip("\r\n")
            if uses_motion_mode(code):
                yield "G1" + line[len(code):]
                self.arc_mode = False
            elif sets_motion_mode(code):
                self.arc_mode = False
        yield line


_STILL = "still"  # a G1 to where it is


def _sign(x):
    return (x > 0) - (x < 0)


def _dz(z, before):
    return 0.0 if z is None or before is None else z - before


def _e_word(e, e_abs, i, j):
    """`` E...`` of a move from vertex i to j: the E of the input moves it replaces."""
    if e is None:
        return ""
    value = e_abs[j] if e_abs is not None else int(e[0][i:j].sum())
    if e_abs is not None and e_abs[j] == e_abs[i]:
        return ""
    return " E" + format_int([int(value)], e[1])[0]


def _decimals(values, at_least):
    """Fewest decimals >= at_least (at most 9) that write every value exactly, or None."""
    values = np.asarray(values, float)
    for d in range(at_least, 10):
        scaled = values * 10.0**d
        if np.all(np.abs(scaled - np.rint(scaled)) <= 1e-6):
            return d
    return None


def _grid(run, start, digits):
    """The run on integer grids: vertices (n+1, 2) at d decimals, d, E increments with
    their decimals (or None), absolute E at each vertex (or None), and Z at each vertex
    with its decimals when Z changes (or None); None when a value needs more than 9
    decimals."""
    xy = np.array([start[:2]] + [r[1:3] for r in run], float)
    u, v, n = PLANES[start[6]][:3]
    d = _decimals(xy, max([digits] + [r[4].get(a, 0) for r in run for a in (u, v)]))
    if d is None:
        return None
    v = np.rint(xy * 10.0**d).astype(np.int64)
    z = None
    if any(_dz(r[6], start[5]) for r in run):
        zs = [start[5]] + [r[6] for r in run]
        zd = _decimals(zs, max(r[4].get(n, 0) for r in run))
        if zd is None:
            return None
        z = (np.rint(np.asarray(zs) * 10.0**zd).astype(np.int64), zd)
    if all(r[3] is None for r in run):
        return v, d, None, None, z
    relative = start[3]
    if relative:
        values = np.array([r[5] or 0.0 for r in run])
    else:
        values = [start[2]]
        for r in run:
            values.append(values[-1] if r[5] is None else r[5])
    de = _decimals(values, max(r[4].get("E", 0) for r in run))
    if de is None:
        return None
    e = np.rint(np.asarray(values) * 10.0**de).astype(np.int64)
    return (v, d, (e, de), None, z) if relative else (v, d, (np.diff(e), de), e, z)
