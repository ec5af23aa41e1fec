"""SVG export of arc splines: one path per spline, arcs as ``A`` commands."""

import numpy as np

from . import as_splines, pieces


def _num(x):
    return f"{x:.10g}"


def svg_path(spline, *, line_tol=0.0):
    """The ``d`` attribute of one ArcSpline (y up; arcs over 180 degrees are split)."""
    rows = pieces(spline, np.pi, line_tol)
    out = [f"M {_num(rows[0, 0])} {_num(rows[0, 1])}"]
    for x0, y0, x1, y1, cx, cy, sweep in rows.tolist():
        if sweep == 0.0:
            out.append(f"L {_num(x1)} {_num(y1)}")
        else:
            r = _num(float(np.hypot(x0 - cx, y0 - cy)))
            out.append(f"A {r} {r} 0 0 {int(sweep > 0)} {_num(x1)} {_num(y1)}")
    if spline.closed:
        out.append("Z")
    return " ".join(out)


def svg_document(splines, *, stroke="black", stroke_width=None, margin=0.05):
    """An SVG document of ArcSpline(s), drawn y up, scaled to their bounding box."""
    splines = as_splines(splines)
    pts = np.vstack([s.sample(tol=1e-3 * max(s.total_length, 1e-300)) for s in splines])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    size = float(max((hi - lo).max(), 1e-12))
    lo, hi = lo - margin * size, hi + margin * size
    width = stroke_width if stroke_width is not None else 2e-3 * size
    paths = "\n".join(
        f'    <path d="{svg_path(s)}" fill="none" stroke="{stroke}" stroke-width="{_num(width)}"/>'
        for s in splines
    )
    w, h = hi - lo
    return (
        '<svg xmlns="http://www.w3.org/2000/svg" '
        f'viewBox="{_num(lo[0])} {_num(-hi[1])} {_num(w)} {_num(h)}">\n'
        f'  <g transform="scale(1,-1)">\n{paths}\n  </g>\n</svg>\n'
    )


def write_svg(splines, path, **options):
    """Write :func:`svg_document` to ``path``; returns the path."""
    with open(path, "w", encoding="utf-8") as f:
        f.write(svg_document(splines, **options))
    return path
