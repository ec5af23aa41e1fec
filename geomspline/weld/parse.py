"""G-code lines as the welder sees them: the few that may join a run, and the modal
state every other line leaves behind.

A line may join a run only if it is exactly ``G1`` followed by X, Y, Z, E and F words
(numbers, no comment, no line number or checksum), or those words alone while the modal
motion is G1 (a continuation line).  Every other line is passed through
as it is; the state (position, plane, units, distance modes, feed, extruder mode) is
followed through the lines made of plain words, and a line this module cannot follow
(expressions ``#<v>`` and ``[ ]``, O-words, macros, homing, offsets; not an M-code
with a message) forgets the position until absolute moves give it again.
"""

import re
from dataclasses import dataclass, field

from ..formats.gcode import COMMENT, NUMBER, PLANES, WORD, words
from ..core.validation import InputError

_CANDIDATE = re.compile(rf"\s*[Gg]0*1(?![\d.])(?:\s*[XYZEFxyzef]\s*{NUMBER})+\s*")
_CONTINUATION = re.compile(rf"(?:\s*[XYZEFxyzef]\s*{NUMBER})+\s*")  # a G1 in the modal motion G1
_AXIS_WORD = re.compile(r"[XYZABCUVWxyzabcuvw]\s*[-+.\d\[#]")
_G_WORD = re.compile(rf"[Gg]\s*({NUMBER})")
_MESSAGE = re.compile(r"^\s*[Mm]\d+(?![\d.])")  # M117 Hello and the like: no motion
_MOTION_WORD = re.compile(r"^\s*(?:[Nn]\d+\s*)?[Gg]0*[0-3](?![\d.])")
# G codes that leave the position as it was in program coordinates
_MODAL = {4, 17, 18, 19, 20, 21, 40, 49, 61, 61.1, 64, 80, 90, 91, 90.1, 91.1, 93, 94, 95}
_MOTION_GROUP = {0, 1, 2, 3, 33, 33.1}
AXES = "XYZE"


@dataclass
class Move:
    """A candidate G1: its end words (values and decimals), the feed word if any."""

    words: dict
    decimals: dict
    feed: float = None


@dataclass
class State:
    """Modal state after the lines so far; positions are None where unknown."""

    pos: dict = field(default_factory=lambda: dict.fromkeys(AXES))
    motion: float = None
    plane: int = 17
    inch: bool = False
    absolute: bool = True
    arc_incremental: bool = True
    feed_mode: int = 94
    compensation: bool = False
    e_relative: bool = False
    feed: float = None

    def weldable(self):
        """Whether a G1 now may be rewritten as arcs (G90, G91.1, feed per minute or per
        revolution, no cutter compensation, the position in the plane known)."""
        u, v = PLANES[self.plane][:2]
        return (self.absolute and self.arc_incremental and self.feed_mode != 93 and not self.compensation
                and self.pos[u] is not None and self.pos[v] is not None)


def candidate(code, motion=1):
    """The Move of a line that may join a run, else None: ``G1`` and its words, or the
    words alone while the modal motion (``motion``) is G1."""
    if not (_CANDIDATE.fullmatch(code) or motion == 1 and _CONTINUATION.fullmatch(code)):
        return None
    words, decimals = {}, {}
    for letter, number in WORD.findall(code)[code.lstrip()[:1] in "Gg":]:
        letter = letter.upper()
        if letter in words:
            return None  # a repeated word: left to ``follow``, which reports it
        words[letter] = float(number)
        decimals[letter] = len(number.partition(".")[2])
    feed = words.pop("F", None)
    decimals.pop("F", None)
    if not any(axis in words for axis in "XYZ"):
        return None
    return Move(words, decimals, feed)


def uses_motion_mode(code):
    """Whether a line moves in the modal motion mode: axis words and no G word but modal
    ones (units, plane, distance and feed modes) or G53."""
    code = COMMENT.sub(" ", code)
    if not _AXIS_WORD.search(code):
        return False
    return all(round(float(g), 1) in _MODAL or round(float(g), 1) == 53 for g in _G_WORD.findall(code))


def sets_motion_mode(code):
    """Whether a line names a motion mode (G0-G3, G33, G38.n, G73-G89: modal group 1)."""
    return any(round(float(g), 1) in _MOTION_GROUP or 38 <= float(g) < 39 or 73 <= float(g) <= 89
               for g in _G_WORD.findall(COMMENT.sub(" ", code)))


def follow_move(state, move):
    """Update ``state`` by a line that ``candidate`` read (as ``follow`` would)."""
    state.motion = 1
    if move.feed is not None:
        state.feed = move.feed
    _advance(state, move.words)


def follow(state, code, where):
    """Update ``state`` by one line's code (newline stripped); ``where`` = (file, line)
    for errors.  A malformed motion line is an InputError naming FILE:LINE."""
    pairs = words(code)
    if pairs is None:
        if _MOTION_WORD.match(COMMENT.sub(" ", code)) and not re.search(r"[#\[<=*]", code):
            raise InputError(where[0], f"cannot read this motion line: {code.strip()!r}", where[1])
        if not _MESSAGE.match(code):
            state.pos = dict.fromkeys(AXES)  # an expression, a macro, a checksum: position unknown
            _modes_of_expression(state, COMMENT.sub(" ", code))
        return
    seen, gs, ms = {}, [], []
    for letter, value in pairs:
        if letter == "G":
            gs.append(round(value, 1))
        elif letter == "M":
            ms.append(value)
        elif letter in seen and letter in "XYZEFIJKR":
            raise InputError(where[0], f"{letter} given twice in one line: {code.strip()!r}", where[1])
        else:
            seen[letter] = value
    for g in gs:
        _g_code(state, g)
    for m in ms:
        if m in (82, 83):
            state.e_relative = m == 83
    if "F" in seen:
        state.feed = seen["F"]
    if 92 in gs:
        for axis in AXES:
            if axis in seen:
                state.pos[axis] = seen[axis]
        if not any(axis in seen for axis in AXES):
            state.pos = dict.fromkeys(AXES)
        return
    if any(g not in _MODAL and g not in (0, 1, 2, 3) for g in gs):
        state.pos = dict.fromkeys(AXES)  # homing, probing, offsets, canned cycles, ...
        return
    if any(axis in seen for axis in AXES) and state.motion in (0, 1, 2, 3):
        _advance(state, seen)


def _modes_of_expression(state, code):
    """The motion mode and feed of a line with expressions: its plain G0-G3 and F words,
    else unknown where a G or an F word is an expression (named parameters left out)."""
    code = re.sub(r"#<[^>]*>", " ", code)
    for letter, _, value in re.findall(rf"([GgFf])\s*(({NUMBER})|[\[#])", code):
        if letter in "Ff":
            state.feed = float(value) if value else None
        elif not value or sets_motion_mode(f"G{value}"):
            state.motion = float(value) if value and float(value) in (0, 1, 2, 3) else None


def _g_code(state, g):
    if g in (0, 1, 2, 3):
        state.motion = g
    elif g in (17, 18, 19):
        state.plane = int(g)
    elif g in (20, 21):
        state.inch = g == 20
    elif g in (90, 91):
        state.absolute = g == 90
    elif g in (90.1, 91.1):
        state.arc_incremental = g == 91.1
    elif g in (93, 94, 95):
        state.feed_mode = int(g)
    elif g in (40, 41, 42, 41.1, 42.1):
        state.compensation = g != 40
    elif g == 80:
        state.motion = None


def _advance(state, seen):
    """The position after a move with the words ``seen``."""
    for axis in AXES:
        if axis not in seen:
            continue
        relative = state.e_relative if axis == "E" else not state.absolute
        if relative:
            state.pos[axis] = None if state.pos[axis] is None else state.pos[axis] + seen[axis]
        else:
            state.pos[axis] = seen[axis]
