"""G-code export of arc splines: G0 to each start, then one G1/G2/G3 line per segment.

Absolute XY coordinates (G90, G17), arc centres as incremental I/J (the RS-274 default).
Arcs sweeping more than 180 degrees are split into equal parts, so that no controller
can read an arc as a full circle; arcs whose sagitta is below the output resolution are
written as G1, so a radius is never huge and never NaN.
"""

import numpy as np

from . import as_splines, pieces

_UNITS = {"mm": ("G21", 4), "inch": ("G20", 5)}


def gcode(splines, *, units="mm", feed=None, digits=None):
    """G-code text for ArcSpline(s) given in ``units`` ("mm" or "inch").

    ``feed`` (units per minute) is set on the first cutting move; ``digits`` decimals
    (default 4 for mm, 5 for inch).
    """
    if units not in _UNITS:
        raise ValueError(f"units must be one of {sorted(_UNITS)}, got {units!r}")
    code, default_digits = _UNITS[units]
    digits = default_digits if digits is None else int(digits)
    if not 0 <= digits <= 12:
        raise ValueError(f"digits must be in 0..12, got {digits}")
    if feed is not None and not (np.isfinite(feed) and feed > 0):
        raise ValueError(f"feed must be a finite number > 0, got {feed!r}")

    def num(x):
        text = f"{x:.{digits}f}".rstrip("0").rstrip(".") if digits else f"{x:.0f}"
        return "0" if text in ("-0", "") else text

    lines = [f"G17 {code} G90 G94"]
    feed_word = f" F{num(feed)}" if feed is not None else ""
    for spline in as_splines(splines):
        rows = pieces(spline, np.pi, 0.5 * 10.0**-digits)
        if not np.isfinite(rows[:, :4]).all():
            raise ValueError("spline has non-finite coordinates")
        rounded = np.round(rows[:, :4], digits)
        lines.append(f"G0 X{num(rounded[0, 0])} Y{num(rounded[0, 1])}")
        for (x0, y0, x1, y1), (cx, cy, sweep) in zip(rounded.tolist(), rows[:, 4:].tolist()):
            word = "G1" if sweep == 0.0 else ("G3" if sweep > 0 else "G2")
            line = f"{word} X{num(x1)} Y{num(y1)}"
            if sweep != 0.0:
                line += f" I{num(cx - x0)} J{num(cy - y0)}"
            lines.append(line + feed_word)
            feed_word = ""
    return "\n".join(lines) + "\n"


def write_gcode(splines, path, **options):
    """Write :func:`gcode` to ``path``; returns the path."""
    with open(path, "w", encoding="ascii") as f:
        f.write(gcode(splines, **options))
    return path
