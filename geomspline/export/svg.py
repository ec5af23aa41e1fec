"""SVG export of arc splines: one path per spline, arcs as ``A`` commands, at true size.

The document's ``width`` / ``height`` carry the unit (mm or in) and the ``viewBox`` is in
the same unit, so a viewer or laser program opens a 110 mm part at 110 mm; y points up
as in the CAD data (a ``scale(1,-1)`` group).
"""

import numpy as np

from . import as_splines, write_text

_UNITS = {"mm": "mm", "inch": "in"}


def _num(x):
    return f"{x:.12g}"


def svg_path(spline, *, line_tol=None):
    """The ``d`` attribute of one ArcSpline.

    Parameters
    ----------
    spline : ArcSpline
    line_tol : float, optional, keyword-only
        An arc whose sagitta is below this is written as ``L``.

    Returns
    -------
    str
        ``M`` then one ``L`` or ``A`` per row of :meth:`~geomspline.ArcSpline.segments`
        (arcs over 180 degrees split, so the large-arc flag is always 0), ``Z`` if closed.

    Examples
    --------
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])  # four arcs of radius 12.5
    >>> svg_path(spline).split(" A ")[:2]
    ['M 0 0', '12.5 12.5 0 0 0 4.40983005625 3.6803398875']
    """
    table = spline.segments(line_tol=line_tol, max_sweep=np.pi)
    out = [f"M {_num(table.start[0, 0])} {_num(table.start[0, 1])}"]
    last = len(table) - 1
    for i, ((x1, y1), r, sweep) in enumerate(zip(table.end.tolist(), table.radius.tolist(), table.sweep.tolist())):
        if sweep == 0.0:
            if spline.closed and i == last:
                break  # Z draws the closing line
            out.append(f"L {_num(x1)} {_num(y1)}")
        else:
            out.append(f"A {_num(r)} {_num(r)} 0 0 {int(sweep > 0)} {_num(x1)} {_num(y1)}")
    if spline.closed:
        out.append("Z")
    return " ".join(out)


def svg_document(splines, *, units="mm", stroke="black", stroke_width=None, margin=0.05, line_tol=None):
    """An SVG document of ArcSpline(s), y up.

    Parameters
    ----------
    splines : ArcSpline or sequence of ArcSpline
    units : {"mm", "inch"}, keyword-only
        Width, height and viewBox are in this unit.
    stroke : str, keyword-only
        Stroke colour.
    stroke_width : float, optional, keyword-only
        Default: a fraction of the drawing's size.
    margin : float, keyword-only
        Margin around the bounding box, as a fraction of its size.
    line_tol : float, optional, keyword-only
        As for :func:`svg_path`.

    Returns
    -------
    str

    Examples
    --------
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])  # four arcs of radius 12.5
    >>> svg_document(spline).splitlines()[1]
    '<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="22mm" height="7mm" viewBox="-1 -6 22 7">'
    """
    if units not in _UNITS:
        raise ValueError(f"units must be one of {sorted(_UNITS)}, got {units!r}")
    splines = as_splines(splines)
    pts = np.vstack([s.sample(tol=1e-3 * max(s.total_length, 1e-300)) for s in splines])
    if not np.isfinite(pts).all():
        raise ValueError("spline has non-finite coordinates")
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    size = float(max((hi - lo).max(), 1e-12))
    lo, hi = lo - margin * size, hi + margin * size
    width = stroke_width if stroke_width is not None else 2e-3 * size
    paths = "\n".join(
        f'    <path d="{svg_path(s, line_tol=line_tol)}" fill="none" stroke="{stroke}" stroke-width="{_num(width)}"/>'
        for s in splines
    )
    w, h = hi - lo
    unit = _UNITS[units]
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<svg xmlns="http://www.w3.org/2000/svg" version="1.1" '
        f'width="{_num(w)}{unit}" height="{_num(h)}{unit}" '
        f'viewBox="{_num(lo[0])} {_num(-hi[1])} {_num(w)} {_num(h)}">\n'
        f'  <g transform="scale(1,-1)">\n{paths}\n  </g>\n</svg>\n'
    )


def write_svg(splines, path, **options):
    """Write :func:`svg_document` to ``path`` (atomically).

    Parameters
    ----------
    splines : ArcSpline or sequence of ArcSpline
    path : str or os.PathLike
    **options
        As for :func:`svg_document`.

    Returns
    -------
    path

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])  # four arcs of radius 12.5
    >>> path = write_svg(spline, os.path.join(tempfile.mkdtemp(), "c.svg"), units="inch")
    >>> 'width="22in"' in open(path).read()  # the data are in inches
    True
    """
    return write_text(path, svg_document(splines, **options))
