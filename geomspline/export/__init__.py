"""Exports: arc splines to DXF (LINE/ARC), SVG (A commands) and G-code (G1/G2/G3);
any CAD shape to STEP or BREP.  ezdxf and OCP are imported only when writing.

Each arc-spline writer takes one ArcSpline or a sequence of them.
"""

import numpy as np

__all__ = ["write_dxf", "svg_path", "svg_document", "write_svg", "gcode", "write_gcode", "write_step", "write_brep"]


def as_splines(splines):
    """A list of ArcSplines from one spline or an iterable of them."""
    if hasattr(splines, "curvatures"):
        return [splines]
    out = list(splines)
    if not out or not all(hasattr(s, "curvatures") for s in out):
        raise ValueError("expected an ArcSpline or a non-empty sequence of ArcSplines")
    return out


def pieces(spline, max_sweep, line_tol=0.0):
    """Segments as rows (start (2), end (2), centre (2), signed sweep): arcs sweeping more
    than ``max_sweep`` split into equal parts; an arc becomes a line (sweep 0, centre nan)
    when its sagitta is at most ``line_tol`` or at most 1e-15 x its radius (below the
    precision a centre-and-radius form keeps: radius 1e12 arcs never reach a file).
    Consecutive rows share their end points exactly."""
    m = len(spline)
    ends = np.vstack([spline.start_points[1:], spline.start_points[:1] if spline.closed else spline.end_points[-1:]])
    sweep = np.asarray(spline.sweep_angles, float)
    half = np.minimum(np.abs(sweep), np.pi) / 2
    arc = sweep != 0
    r = spline.radii[arc]
    arc[arc] = r * (1 - np.cos(half[arc])) > np.maximum(line_tol, 1e-15 * r)  # sagitta
    n = np.where(arc, np.maximum(1, np.ceil(np.abs(sweep) / max_sweep)), 1).astype(int)
    seg = np.repeat(np.arange(m), n)
    part = np.arange(len(seg)) - np.repeat(np.cumsum(n) - n, n)
    starts = spline.evaluate(np.minimum(spline.breaks[seg] + part / n[seg] * spline.lengths[seg], spline.total_length))
    starts[part == 0] = spline.start_points
    last = part == n[seg] - 1
    stops = np.empty_like(starts)
    stops[:-1] = starts[1:]
    stops[last] = ends
    centres = np.where(arc[seg, None], spline.centers[seg], np.nan)
    return np.column_stack([starts, stops, centres, np.where(arc, sweep, 0.0)[seg] / n[seg]])


from .dxf import write_dxf  # noqa: E402  (the writers use the helpers above)
from .gcode import gcode, write_gcode  # noqa: E402
from .step import write_brep, write_step  # noqa: E402
from .svg import svg_document, svg_path, write_svg  # noqa: E402
