"""SVG: paths of lines and circular arcs in (expat), arc splines out as one path per
spline, arcs as ``A`` commands, at true size.

The written document's ``width`` / ``height`` carry the unit (mm or in) and the
``viewBox`` is in the same unit, so a viewer or laser program opens a 110 mm part at
110 mm; y points up as in the CAD data (a ``scale(1,-1)`` group).  The reader applies
the transforms and the document's size, so it reads back what the writer writes.
"""

import re

import numpy as np

from ..core.arcspline import arc_spline_from_pieces
from ..core.validation import InputError
from .files import as_splines, write_text

#: SVG length units in mm (no unit: px)
UNIT_MM = {"mm": 1.0, "cm": 10.0, "in": 25.4, "pt": 25.4 / 72, "pc": 25.4 / 6, "px": 25.4 / 96, "": 25.4 / 96}
_TOKEN = re.compile(r"[MmLlHhVvAaZzCcSsQqTt]|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_TRANSFORM = re.compile(r"(matrix|translate|scale|rotate)\s*\(([^)]*)\)")
_SUFFIX = {"mm": "mm", "inch": "in"}  # the writer's units: their UNIT_MM key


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
    if units not in _SUFFIX:
        raise ValueError(f"units must be one of {sorted(_SUFFIX)}, got {units!r}")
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
    unit = _SUFFIX[units]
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


# -- reading --------------------------------------------------------------------------------
def _transform(path, text, line):
    """3x3 matrix of an SVG transform attribute (matrix, translate, scale, rotate)."""
    m = np.eye(3)
    rest = _TRANSFORM.sub("", text or "").strip(" ,")
    if rest:
        raise InputError(path, f"transform {text!r}: only matrix, translate, scale and rotate are read", line)
    for name, args in _TRANSFORM.findall(text or ""):
        v = [float(x) for x in re.split(r"[\s,]+", args.strip()) if x]
        if name == "matrix" and len(v) == 6:
            t = np.array([[v[0], v[2], v[4]], [v[1], v[3], v[5]], [0, 0, 1]])
        elif name == "translate" and len(v) in (1, 2):
            t = np.array([[1, 0, v[0]], [0, 1, v[1] if len(v) > 1 else 0.0], [0, 0, 1]])
        elif name == "scale" and len(v) in (1, 2):
            t = np.diag([v[0], v[1] if len(v) > 1 else v[0], 1.0])
        elif name == "rotate" and len(v) in (1, 3):
            a = np.radians(v[0])
            t = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
            if len(v) == 3:
                t = np.array([[1, 0, v[1]], [0, 1, v[2]], [0, 0, 1]]) @ t @ np.array([[1, 0, -v[1]], [0, 1, -v[2]], [0, 0, 1]])
        else:
            raise InputError(path, f"transform {name}({args}): wrong number of values", line)
        m = m @ t
    return m


def _length_mm(path, text, line):
    found = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-z]*)\s*", text or "")
    if not found or found.group(2) not in UNIT_MM:
        raise InputError(path, f"length {text!r}: expected a number with mm, cm, in, pt, pc or px", line)
    return float(found.group(1)) * UNIT_MM[found.group(2)]


def _elements(path):
    """(tag, attributes, line, transform to the canvas) of every element, by expat."""
    import xml.parsers.expat

    stack, out = [np.eye(3)], []
    parser = xml.parsers.expat.ParserCreate(namespace_separator="}")

    def start(tag, attrs):
        tag = tag.rsplit("}", 1)[-1]  # the local name
        line = parser.CurrentLineNumber
        m = stack[-1] @ _transform(path, attrs.get("transform"), line)
        stack.append(m)
        out.append((tag, attrs, line, m))

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda tag: stack.pop()
    try:
        with open(path, "rb") as f:
            parser.ParseFile(f)
    except xml.parsers.expat.ExpatError as exc:
        raise InputError(path, f"not a readable SVG (XML) file: {xml.parsers.expat.errors.messages.get(exc.code, exc)}",
                         exc.lineno) from None
    return out


def read_arc_splines(path, corner_angle=1e-3):
    """Every ``path`` of the document as ArcSplines, y up, in mm when it states its size."""
    elements = _elements(path)
    if not elements or elements[0][0] != "svg":
        raise InputError(path, "not an SVG document (no <svg> root)")
    _, root, root_line, _ = elements[0]
    scale = 1.0  # user units -> mm when the document states its width and viewBox
    if root.get("width") and root.get("viewBox"):
        box = [float(v) for v in re.split(r"[\s,]+", root["viewBox"].strip())]
        if len(box) != 4 or not box[2] > 0:
            raise InputError(path, f"viewBox {root['viewBox']!r}: expected x y width height", root_line)
        scale = _length_mm(path, root["width"], root_line) / box[2]
    flip = np.diag([scale, -scale, 1.0])  # the canvas is y down; CAD data y up
    out = []
    for tag, attrs, line, m in elements:
        if tag == "path":
            out += _path_splines(path, attrs.get("d", ""), flip @ m, line, corner_angle)
    if not out:
        raise InputError(path, "no path in the SVG document")
    return out


def _path_splines(path, d, m, line, corner_angle):
    """ArcSplines of one ``d`` attribute, mapped by the affine ``m`` (uniform scale only)."""
    lin = m[:2, :2]
    det = np.linalg.det(lin)
    if abs(abs(det) - abs(lin[0, 0] ** 2 + lin[1, 0] ** 2)) > 1e-9 * abs(det) or det == 0:
        raise InputError(path, "path transform is not a rotation and uniform scale: circles would become ellipses", line)

    def place(p):
        return (lin @ np.asarray(p, float).T).T + m[:2, 2]

    tokens = _TOKEN.findall(d)
    pieces, subpaths = [], []  # (start, end, centre or nan, ccw) in path coordinates
    pos = start = np.zeros(2)
    closed, i, cmd = False, 0, None

    def number():
        nonlocal i
        if i >= len(tokens) or tokens[i].isalpha():
            raise InputError(path, f"path data: a number expected after {cmd!r}", line)
        i += 1
        return float(tokens[i - 1])

    def finish():
        nonlocal pieces, closed
        if pieces:
            subpaths.append((pieces, closed))
        pieces, closed = [], False

    while i < len(tokens):
        if tokens[i].isalpha():
            cmd = tokens[i]
            i += 1
            if cmd in "Zz":
                if np.linalg.norm(pos - start) > 0:
                    pieces.append((pos, start, (np.nan, np.nan), True))
                pos, closed = start, True
                finish()
                continue
            if cmd in "CcSsQqTt":
                raise InputError(path, f"path command {cmd!r} (a Bezier curve): only lines and circular arcs are read", line)
        elif cmd is None:
            raise InputError(path, "path data must start with M", line)
        rel = cmd.islower() and pos is not None
        c = cmd.upper()
        base = pos if rel else np.zeros(2)
        if c == "M":
            finish()
            pos = start = base + (number(), number())
            cmd = "l" if cmd == "m" else "L"  # further pairs are lines
        elif c == "L":
            end = base + (number(), number())
            pieces.append((pos, end, (np.nan, np.nan), True))
            pos = end
        elif c in "HV":
            v = number()
            end = pos.copy()
            axis = 0 if c == "H" else 1
            end[axis] = (pos[axis] if rel else 0.0) + v
            pieces.append((pos, end, (np.nan, np.nan), True))
            pos = end
        elif c == "A":
            rx, ry, _, large, sweep = number(), number(), number(), number(), number()
            end = base + (number(), number())
            if abs(abs(rx) - abs(ry)) > 1e-9 * max(abs(rx), abs(ry)):
                raise InputError(path, f"elliptical arc (rx {rx:g} != ry {ry:g}): only circular arcs are read", line)
            if rx == 0 or np.array_equal(end, pos):
                pieces.append((pos, end, (np.nan, np.nan), True))  # SVG: a straight line / nothing
            else:
                half = (pos - end) / 2
                dist2 = float(half @ half)
                r2 = max(rx * rx, dist2)
                coef = np.sqrt(max(0.0, (r2 - dist2) / dist2)) * (-1.0 if bool(large) == bool(sweep) else 1.0)
                centre = (pos + end) / 2 + coef * np.array([half[1], -half[0]])
                pieces.append((pos, end, centre, bool(sweep)))
            pos = end
        else:
            raise InputError(path, f"path command {cmd!r} is not read", line)
    finish()
    out = []
    for parts, closed in subpaths:
        s0 = place([p[0] for p in parts])
        e0 = place([p[1] for p in parts])
        cs = np.asarray([p[2] for p in parts], float)
        centres = np.where(np.isnan(cs), np.nan, place(np.nan_to_num(cs)))
        ccw = np.asarray([p[3] for p in parts]) ^ (det < 0)
        # a Z that closes with a zero-length line leaves the last piece ending at the start
        try:
            out.append(arc_spline_from_pieces(s0, e0, centres, ccw, closed=closed, corner_angle=corner_angle,
                                              name="path"))
        except ValueError as exc:
            raise InputError(path, str(exc), line) from None
    return out
