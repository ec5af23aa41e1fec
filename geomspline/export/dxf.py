"""DXF export of arc splines: one LINE or ARC entity per segment, exact (ezdxf)."""

import numpy as np

from . import as_splines, pieces

_UNITS = {"mm": 4, "inch": 1}  # $INSUNITS codes
_FULL_TURN = 2 * np.pi * (1 - 1e-9)  # an ARC needs distinct start and end angles


def write_dxf(splines, path, *, units="mm", layer="0", line_tol=0.0):
    """Write ArcSpline(s) to ``path`` as DXF R2010 LINE and ARC entities; returns the path.

    Arcs whose sagitta is at most ``line_tol``, or too flat for a centre and radius (see
    ``pieces``), are written as lines; arcs of a full turn or more are split.
    """
    import ezdxf

    if units not in _UNITS:
        raise ValueError(f"units must be one of {sorted(_UNITS)}, got {units!r}")
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = _UNITS[units]
    if layer not in doc.layers:
        doc.layers.add(layer)
    msp = doc.modelspace()
    attribs = {"layer": layer}
    for spline in as_splines(splines):
        for x0, y0, x1, y1, cx, cy, sweep in pieces(spline, _FULL_TURN, line_tol).tolist():
            if sweep == 0.0:
                msp.add_line((x0, y0), (x1, y1), dxfattribs=attribs)
                continue
            a0 = np.degrees(np.arctan2(y0 - cy, x0 - cx))
            a1 = np.degrees(np.arctan2(y1 - cy, x1 - cx))
            radius = float(np.hypot(x0 - cx, y0 - cy))
            msp.add_arc((cx, cy), radius, a0, a1, is_counter_clockwise=sweep > 0, dxfattribs=attribs)
    doc.saveas(path)
    return path
