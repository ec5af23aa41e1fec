"""Point files in: CSV, whitespace-separated XYZ/TXT, DXF polylines; CSV points out.

Text files hold one point per line; ``#`` starts a comment, blank lines are skipped and
a first line with no number in it is taken as a header (one with some numbers and a
non-number is an error, not a header).  Fields are separated by commas,
semicolons or white space.  DXF files are read with ezdxf (imported only then).
Every problem raises ``InputError`` naming the file and, where there is one, the line.
"""

import json
import os
import re
from dataclasses import dataclass

import numpy as np

from .validation import too_large, too_large_text

__all__ = ["InputError", "Curve", "read_curve", "read_points", "write_points", "read_arc_splines",
           "arc_spline_from_pieces", "HelixSpec", "load_helix_spec", "read_helix_spec", "MAX_SEGMENTS",
           "SPRING_SPEC_KEYS", "load_spring_spec"]

_SPLIT = re.compile(r"[,;\s]+")


class InputError(ValueError):
    """A problem in an input file: ``str()`` is ``FILE:LINE: message``.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    message : str
        What is wrong.
    line : int, optional
        The 1-based line, where there is one.

    Examples
    --------
    >>> str(InputError("points.csv", "not a number: 'x'", 3))
    "points.csv:3: not a number: 'x'"
    """

    def __init__(self, path, message, line=None):
        self.path, self.line, self.message = os.fspath(path), line, message
        where = self.path if line is None else f"{self.path}:{line}"
        super().__init__(f"{where}: {message}")

    def __reduce__(self):  # raised on a dask worker, re-raised on the client
        return type(self), (self.path, self.message, self.line)


@dataclass
class Curve:
    """Points read from a file and whether the curve is closed.

    Attributes
    ----------
    points : (n, dim) ndarray
        The points.
    lines : (n,) ndarray or None
        The file line of each point (text files); None for DXF.
    closed : bool
        True when the file says the curve is closed (a closed DXF polyline).
    entity : str
        The DXF entity the points came from ("" for text files).
    """

    points: np.ndarray
    lines: np.ndarray = None
    closed: bool = False
    entity: str = ""


def read_curve(path, *, columns=None, dim=2, min_points=2):
    """Read the points of a curve from a file.

    Parameters
    ----------
    path : str or os.PathLike
        ``.csv``, ``.xyz`` / ``.txt`` (one point a line, separated by commas, semicolons
        or white space; ``#`` comments, an optional header line), ``.dxf``, ``.svg`` or
        G-code (``.nc``, ``.ngc``, ``.gcode``, ``.tap``).
    columns : sequence of int, optional, keyword-only
        The 0-based fields used as coordinates (e.g. ``(1, 2)``); default the first ``dim``.
    dim : int, keyword-only
        2 (planar, default) or 3.  A third coordinate of a planar curve must be constant:
        a varying one is an error rather than silently dropped.
    min_points : int, keyword-only
        Fewest points accepted (default 2).

    Returns
    -------
    Curve
        The ``(n, dim)`` points, the file line of each, and whether the curve is closed.

    Raises
    ------
    InputError
        Naming the file and line: a missing file, a field that is not a number, too few
        points, a point that repeats the one before.

    Notes
    -----
    A DXF file gives the first LWPOLYLINE / POLYLINE / SPLINE of the model space (bulges
    and SPLINEs sampled on the curve), else the first LINE/ARC chain or CIRCLE, closed when
    it is.  ezdxf is imported only then.  An SVG or G-code file gives its first path (run
    of feed moves), its lines and arcs (:func:`read_arc_splines`) sampled to 1e-5 of its
    size.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "pts.csv")
    >>> with open(path, "w") as f:
    ...     print("x,y", "0,0", "1,0.5", "2,0", sep=chr(10), file=f)
    >>> curve = read_curve(path)
    >>> curve.points.tolist(), curve.lines.tolist(), curve.closed
    ([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]], [2, 3, 4], False)
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise InputError(path, "no such file" if not os.path.exists(path) else "not a file")
    ext = os.path.splitext(path)[1].lower()
    if ext == ".dxf":
        curve = _read_dxf(path, dim)
    elif ext in ARC_FILES:
        curve = _read_arc_file(path, dim)
    else:
        curve = _read_text(path, columns, dim)
    _check(path, curve, min_points)
    return curve


#: extensions read as lines and arcs (besides DXF): SVG and G-code
ARC_FILES = (".svg", ".nc", ".ngc", ".gcode", ".tap")


def _read_arc_file(path, dim):
    """The first path of an SVG or G-code file, sampled on its lines and arcs."""
    if dim != 2:
        raise InputError(path, "an SVG or G-code file holds planar paths, not x y z points")
    spline = read_arc_splines(path)[0]
    kind = "path 1" if path.lower().endswith(".svg") else "feed run 1"
    return Curve(spline.sample(tol=_SAMPLE_TOL * _size(spline)), None, spline.closed, kind)


def read_points(path, **options):
    """The points of a file: ``read_curve(path, **options).points``.

    Parameters
    ----------
    path : str or os.PathLike
        A point file (see :func:`read_curve`).
    **options
        ``columns``, ``dim``, ``min_points`` as for :func:`read_curve`.

    Returns
    -------
    (n, dim) ndarray

    Examples
    --------
    >>> from importlib import resources
    >>> read_points(resources.files("geomspline") / "examples" / "terrain.xyz", dim=3).shape
    (2000, 3)
    """
    return read_curve(path, **options).points


def _read_text(path, columns, dim):
    rows, lines = [], []
    width = None
    first = True
    try:
        with open(path, encoding="utf-8-sig") as f:
            for number, raw in enumerate(f, start=1):
                text = raw.split("#", 1)[0].strip()
                if not text:
                    continue
                header, first = first, False
                fields = [x for x in _SPLIT.split(text) if x]
                try:
                    values = [float(x) for x in fields]
                except ValueError:
                    # a header names its columns: no field of it is a number (a first row
                    # with some numbers and a typo is data misread, not a header)
                    if header and not any(_is_number(x) for x in fields):
                        continue
                    bad = next(x for x in fields if not _is_number(x))
                    raise InputError(path, f"not a number: {bad!r}", number) from None
                if width is None:
                    width = len(values)
                elif len(values) != width:
                    raise InputError(path, f"expected {width} fields like the first point, got {len(values)}", number)
                rows.append(values)
                lines.append(number)
    except UnicodeDecodeError:
        raise InputError(path, "not a text point file (CSV, XYZ, TXT) or a DXF") from None
    if not rows:
        raise InputError(path, "no points in file")
    data = np.array(rows, dtype=float)
    lines = np.array(lines)
    bad = ~np.isfinite(data).all(axis=1)
    if bad.any():
        raise InputError(path, "non-finite coordinate (nan or inf)", int(lines[np.argmax(bad)]))
    return Curve(_pick_columns(path, data, lines, columns, dim), lines)


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def _pick_columns(path, data, lines, columns, dim):
    width = data.shape[1]
    if columns is not None:
        cols = list(columns)
        if len(cols) != dim:
            raise InputError(path, f"--columns needs {dim} column numbers, got {len(cols)}")
        if max(cols) >= width or min(cols) < 0:
            raise InputError(path, f"--columns {','.join(map(str, cols))}: the file has columns 0..{width - 1}")
        if len(set(cols)) != len(cols):
            twice = next(c for c in cols if cols.count(c) > 1)
            raise InputError(path, f"--columns {','.join(map(str, cols))}: column {twice} is given twice", int(lines[0]))
        return data[:, cols]
    if width < dim:
        raise InputError(path, f"expected at least {dim} numbers per point, got {width}", int(lines[0]))
    extra = data[:, dim:]
    if dim == 2 and width == 3:
        varies = np.abs(extra[:, 0] - extra[0, 0]) > 1e-12 * max(1.0, np.abs(extra).max())
        if varies.any():
            raise InputError(path, "the third coordinate varies: this is not a planar x y curve "
                             "(pick two columns with --columns)", int(lines[np.argmax(varies)]))
    elif width > dim:
        raise InputError(path, f"expected {dim} numbers per point, got {width} (pick columns with --columns)",
                         int(lines[0]))
    return data[:, :dim]


def _dxf_doc(path):
    try:
        import ezdxf
    except ImportError:
        raise InputError(path, "reading DXF needs ezdxf (pip install ezdxf)") from None
    try:
        return ezdxf.readfile(path)
    except (OSError, ezdxf.DXFError) as exc:
        raise InputError(path, f"not a readable DXF file ({exc})") from None


def _dxf_line(path, handle):
    """File line where the entity with ``handle`` starts (its type name), or None."""
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError:
        return None
    for i in range(1, len(lines) - 1):
        if lines[i].strip() == "5" and lines[i + 1].strip().upper() == str(handle).upper():
            return i  # the type name is two lines above the handle value: line i (1-based)
    return None


class _DxfEntityError(Exception):
    """A problem in one DXF entity; turned into an InputError with its file line."""

    def __init__(self, entity, message):
        self.entity, self.message = entity, message


def _dxf_error(path, entity, message):
    handle = entity.dxf.handle
    return InputError(path, f"{entity.dxftype()} #{handle}: {message}", _dxf_line(path, handle))


_CURVE_KINDS = ("LINE", "ARC", "CIRCLE", "LWPOLYLINE", "POLYLINE", "SPLINE")


def _read_dxf(path, dim):
    """The first polyline or SPLINE of the model space as points -- else the first LINE/ARC
    chain or CIRCLE: polylines' bulges, chains and circles sampled on their arcs, a SPLINE
    sampled on the B-spline curve."""
    doc = _dxf_doc(path)
    msp = doc.modelspace()
    # a polyline or spline first (as before chains were read), else the first LINE/ARC chain or circle
    found = [e for e in msp if e.dxftype() in _CURVE_KINDS]
    found.sort(key=lambda e: e.dxftype() not in ("LWPOLYLINE", "POLYLINE", "SPLINE"))
    for entity in found[:1]:
        kind = entity.dxftype()
        name = f"{kind} #{entity.dxf.handle}"  # ezdxf keeps handles; the error finds the line
        try:
            if kind == "SPLINE":
                pts, closed = _dxf_spline_points(entity), bool(entity.closed)
            elif kind == "POLYLINE" and (entity.is_3d_polyline or not any(v.dxf.bulge for v in entity.vertices)):
                pts = np.array([tuple(v.dxf.location) for v in entity.vertices], dtype=float).reshape(-1, 3)
                if entity.is_2d_polyline:
                    pts[:, 2] = float(entity.dxf.elevation[2])
                closed = bool(entity.is_closed)
            elif kind == "LWPOLYLINE" and not any(b for *_, b in entity.get_points("xyb")):
                xy = np.array([p[:2] for p in entity.get_points("xy")], dtype=float).reshape(-1, 2)
                pts = np.column_stack([xy, np.full(len(xy), float(entity.dxf.elevation))])
                pts = _ocs_to_wcs(entity, pts)
                closed = bool(entity.closed)
            else:
                spline, z = _dxf_arc_spline(path, msp, entity)
                pts = spline.sample(tol=_SAMPLE_TOL * _size(spline))
                pts = np.column_stack([pts, np.full(len(pts), z)])
                closed = spline.closed
        except _DxfEntityError as exc:
            raise _dxf_error(path, exc.entity, exc.message) from None
        if pts.size == 0:
            raise _dxf_error(path, entity, "has no vertices")
        if dim == 2:
            if np.ptp(pts[:, 2]) > 1e-12 * max(1.0, np.abs(pts).max()):
                raise _dxf_error(path, entity, "is not in a plane z = const")
            pts = pts[:, :2]
        return Curve(pts, None, closed, name)
    raise InputError(path, "no LINE, ARC, CIRCLE, LWPOLYLINE, POLYLINE or SPLINE in the model space")


_SAMPLE_TOL = 1e-5  # points read from arcs and splines: chord error, relative to the curve's size


def _size(spline):
    p = spline.sample(n=64)
    return max(float(np.ptp(p, axis=0).max()), np.finfo(float).tiny)


def _ocs_to_wcs(entity, pts):
    """2D entities live in their object coordinate system: the usual extrusions (0, 0, +-1)."""
    ez = np.asarray(tuple(entity.dxf.get("extrusion", (0.0, 0.0, 1.0))), float)
    if np.allclose(ez, (0, 0, 1)):
        return pts
    if np.allclose(ez, (0, 0, -1)):
        return pts * np.array([-1.0, 1.0, -1.0])
    raise _DxfEntityError(entity, f"extrusion {tuple(ez)} is not along z: not a planar XY curve")


def _dxf_spline_points(entity):
    """Points along a DXF SPLINE (its B-spline evaluated, not the control polygon)."""
    try:
        curve = entity.construction_tool()
    except Exception as exc:  # ezdxf raises its own and value errors for bad splines
        raise _DxfEntityError(entity, f"not a valid B-spline ({exc})") from None
    ctrl = np.asarray([tuple(p) for p in curve.control_points], float)
    size = max(float(np.ptp(ctrl, axis=0).max()), np.finfo(float).tiny)
    pts = np.asarray([tuple(p) for p in curve.flattening(_SAMPLE_TOL * size, segments=8)], float)
    if entity.closed and len(pts) > 1 and np.allclose(pts[0], pts[-1], rtol=0, atol=1e-12 * size):
        pts = pts[:-1]
    return pts


def _dxf_pieces(entity):
    """(starts, ends, centres (nan for lines), ccw, z, closed) of one LINE / ARC / CIRCLE /
    LWPOLYLINE / 2D POLYLINE in world XY; polyline bulges become arcs."""
    kind = entity.dxftype()
    nan = (np.nan, np.nan)
    if kind == "LINE":
        p0, p1 = np.asarray(tuple(entity.dxf.start), float), np.asarray(tuple(entity.dxf.end), float)
        if abs(p0[2] - p1[2]) > 1e-12 * max(1.0, np.abs(p0).max()):
            raise _DxfEntityError(entity, "is not in a plane z = const")
        return [p0[:2]], [p1[:2]], [nan], [True], p0[2], False
    if kind in ("ARC", "CIRCLE"):
        pts = np.asarray([tuple(entity.dxf.center)], float)
        c = _ocs_to_wcs(entity, pts)[0]
        r = float(entity.dxf.radius)
        if not r > 0:
            raise _DxfEntityError(entity, f"radius {r} is not > 0")
        mirrored = np.allclose(tuple(entity.dxf.get("extrusion", (0, 0, 1))), (0, 0, -1))
        if kind == "CIRCLE":
            p = c[:2] + (r, 0.0)
            return [p], [p], [c[:2]], [not mirrored], c[2], True
        a0, a1 = np.radians(float(entity.dxf.start_angle)), np.radians(float(entity.dxf.end_angle))
        if mirrored:  # OCS x is world -x: angles mirror and the sense turns clockwise
            a0, a1 = np.pi - a0, np.pi - a1
        p0 = c[:2] + r * np.array([np.cos(a0), np.sin(a0)])
        p1 = c[:2] + r * np.array([np.cos(a1), np.sin(a1)])
        return [p0], [p1], [c[:2]], [not mirrored], c[2], False
    if kind == "LWPOLYLINE":
        rows = np.asarray([(x, y, b) for x, y, b in entity.get_points("xyb")], float).reshape(-1, 3)
        xyz = _ocs_to_wcs(entity, np.column_stack([rows[:, :2], np.full(len(rows), float(entity.dxf.elevation))]))
        bulge = rows[:, 2] * (-1 if np.allclose(tuple(entity.dxf.get("extrusion", (0, 0, 1))), (0, 0, -1)) else 1)
        closed, z = bool(entity.closed), xyz[0, 2] if len(xyz) else 0.0
    else:  # 2D POLYLINE with bulges
        vs = list(entity.vertices)
        xyz = np.asarray([tuple(v.dxf.location) for v in vs], float).reshape(-1, 3)
        bulge = np.asarray([float(v.dxf.bulge) for v in vs])
        closed, z = bool(entity.is_closed), float(entity.dxf.elevation[2])
    xy = xyz[:, :2]
    if len(xy) < 2:
        raise _DxfEntityError(entity, "has fewer than 2 vertices")
    if closed:
        if np.array_equal(xy[0], xy[-1]):
            xy, bulge = xy[:-1], bulge[:-1]
        starts, ends, b = xy, np.roll(xy, -1, axis=0), bulge
    else:
        starts, ends, b = xy[:-1], xy[1:], bulge[:-1]
    sweep = 4 * np.arctan(b)  # bulge = tan(sweep / 4), > 0 counter-clockwise
    chord = ends - starts
    c_len = np.hypot(chord[:, 0], chord[:, 1])
    centres = np.full((len(starts), 2), np.nan)
    arc = (b != 0) & (c_len > 0)
    # centre on the chord's left (CCW) at distance (c/2) / tan(sweep/2) from its midpoint
    half = sweep[arc] / 2
    normal = np.column_stack([-chord[arc, 1], chord[arc, 0]]) / c_len[arc, None]
    centres[arc] = (starts[arc] + ends[arc]) / 2 + normal * (c_len[arc] / 2 / np.tan(half))[:, None]
    return list(starts), list(ends), list(centres), list(sweep >= 0), z, closed


def _dxf_arc_spline(path, msp, entity):
    """ArcSpline of a polyline / circle, or of the LINE/ARC chain that holds ``entity``."""
    kind = entity.dxftype()
    if kind in ("LINE", "ARC"):
        chains = _dxf_chains(path, msp)
        for chain, z, closed in chains:
            if any(e is entity for e, _ in chain):
                starts, ends, centres, ccw = [], [], [], []
                for e, reverse in chain:
                    s0, e0, c0, w0, _, _ = _dxf_pieces(e)
                    if reverse:
                        s0, e0, w0 = e0, s0, [not w0[0]]
                    starts += s0
                    ends += e0
                    centres += c0
                    ccw += w0
                return arc_spline_from_pieces(starts, ends, centres, ccw, closed=closed, name=_entity_name(entity)), z
    starts, ends, centres, ccw, z, closed = _dxf_pieces(entity)
    return arc_spline_from_pieces(starts, ends, centres, ccw, closed=closed, name=_entity_name(entity)), z


def _entity_name(entity):
    return f"{entity.dxftype()} #{entity.dxf.handle}"


def _dxf_chains(path, msp, join_tol=None):
    """LINE and ARC entities chained end to end (either way round), in file order:
    [(entities with their orientation, z, closed)]."""
    from scipy.spatial import cKDTree

    items, ends = [], []
    for e in msp:
        if e.dxftype() in ("LINE", "ARC"):
            try:
                s0, e0, _, _, z, _ = _dxf_pieces(e)
            except _DxfEntityError as exc:
                raise _dxf_error(path, exc.entity, exc.message) from None
            items.append((e, z))
            ends.append((s0[0], e0[0]))
    if not items:
        return []
    ends = np.asarray(ends, float)  # (n, 2 ends, 2)
    scale = max(1.0, float(np.abs(ends).max()))
    tol = 1e-9 * scale if join_tol is None else join_tol
    tree = cKDTree(ends.reshape(-1, 2))
    used = np.zeros(len(items), dtype=bool)
    chains = []
    for first in range(len(items)):
        if used[first]:
            continue
        used[first] = True
        chain = [(first, False)]
        for direction in (1, 0):  # grow forward from the end, then backward from the start
            while True:
                j, rev = chain[-1] if direction else chain[0]
                tip = ends[j, int(1 - rev if direction else rev)]
                hits = [h for h in tree.query_ball_point(tip, tol) if not used[h // 2]]
                if not hits:
                    break
                h = min(hits)
                k, at_end = h // 2, h % 2
                used[k] = True
                if direction:
                    chain.append((k, bool(at_end)))  # joined at its end: run it backwards
                else:
                    chain.insert(0, (k, not at_end))
        (j0, r0), (j1, r1) = chain[0], chain[-1]
        start, stop = ends[j0, int(r0)], ends[j1, 1 - int(r1)]
        closed = np.linalg.norm(start - stop) <= tol and len(chain) > 1
        zs = [items[j][1] for j, _ in chain]
        if np.ptp(zs) > 1e-12 * scale:
            raise _dxf_error(path, items[chain[0][0]][0], "chain of LINE/ARC is not in a plane z = const")
        chains.append(([(items[j][0], rev) for j, rev in chain], zs[0], closed))
    return chains


def arc_spline_from_pieces(starts, ends, centres, ccw, *, closed=False, corner_angle=1e-3, name="curve"):
    """ArcSpline of consecutive lines and arcs given by their end points and centres.

    Parameters
    ----------
    starts, ends : (m, 2) array_like
        Start and end point of each piece.
    centres : (m, 2) array_like
        Centre of each arc; nan for a line.
    ccw : (m,) array_like of bool
        True for a counter-clockwise arc (ignored for lines).
    closed : bool, keyword-only
        The chain is closed.
    corner_angle : float, keyword-only
        Joints where the tangent turns by more than this (radians) become corners.
    name : str, keyword-only
        Named in the error messages.

    Returns
    -------
    ArcSpline
        Zero-length pieces dropped; an arc whose start and end coincide is a full circle.

    Raises
    ------
    ValueError
        If the pieces do not join end to end or an arc's end is not on its circle.

    Examples
    --------
    >>> import numpy as np
    >>> s = arc_spline_from_pieces([[0, 0], [1, 0]], [[1, 0], [2, 1]], [[np.nan, np.nan], [1, 1]], [False, True])
    >>> s.curvatures.tolist(), round(s.total_length, 6)
    ([0.0, 1.0], 2.570796)
    """
    from .arcspline import ArcSpline

    p0 = np.asarray(starts, float).reshape(-1, 2)
    p1 = np.asarray(ends, float).reshape(-1, 2)
    c = np.asarray(centres, float).reshape(-1, 2)
    w = np.asarray(ccw, bool).reshape(-1)
    line = np.isnan(c).any(axis=1)
    chord = p1 - p0
    length = np.hypot(chord[:, 0], chord[:, 1])
    tangent = np.divide(chord, length[:, None], out=np.zeros_like(chord), where=length[:, None] > 0)
    k = np.zeros(len(p0))
    radial = np.where(line[:, None], 0.0, p0 - c)
    r = np.hypot(radial[:, 0], radial[:, 1])
    a0 = np.arctan2(radial[:, 1], radial[:, 0])
    a1 = np.arctan2(p1[:, 1] - c[:, 1], p1[:, 0] - c[:, 0])
    with np.errstate(invalid="ignore"):
        sweep = np.where(w, np.mod(a1 - a0, 2 * np.pi), -np.mod(a0 - a1, 2 * np.pi))
    sweep = np.where(~line & (sweep == 0), np.where(w, 2 * np.pi, -2 * np.pi), sweep)  # a full circle
    arc = ~line & (r > 0)
    sign = np.where(w, 1.0, -1.0)
    k[arc] = sign[arc] / r[arc]
    length[arc] = r[arc] * np.abs(sweep[arc])
    tangent[arc] = sign[arc, None] * np.column_stack([-radial[arc, 1], radial[arc, 0]]) / r[arc, None]
    keep = length > 0
    if not keep.any():
        raise ValueError(f"{name}: no piece of non-zero length")
    p0, tangent, k, length = p0[keep], tangent[keep], k[keep], length[keep]
    turn_end = np.column_stack([np.cos(k * length), np.sin(k * length)])
    t_end = np.column_stack([tangent[:, 0] * turn_end[:, 0] - tangent[:, 1] * turn_end[:, 1],
                             tangent[:, 0] * turn_end[:, 1] + tangent[:, 1] * turn_end[:, 0]])
    nxt = np.roll(tangent, -1, axis=0)
    jump = np.arctan2(t_end[:, 0] * nxt[:, 1] - t_end[:, 1] * nxt[:, 0], np.einsum("ij,ij->i", t_end, nxt))
    corner_after = np.abs(jump) > corner_angle
    corners = (np.flatnonzero(corner_after[:-1]) + 1).tolist()
    closed = bool(closed)
    if closed and corner_after[-1]:
        corners = [0] + corners
    return ArcSpline(p0, tangent, k, length, closed=closed, corners=corners)


def _check(path, curve, min_points):
    p = curve.points
    if curve.closed and len(p) > 1 and np.array_equal(p[0], p[-1]):
        curve.points = p = p[:-1]
    if len(p) < min_points:
        raise InputError(path, f"need at least {min_points} points, got {len(p)}")
    big = too_large(p)
    if big is not None:
        text = too_large_text(p[big][np.argmax(np.abs(p[big]))])
        if curve.lines is None:
            raise InputError(path, f"{curve.entity}: {text}")
        raise InputError(path, text, int(curve.lines[big]))
    scale = max(float(np.abs(p).max()), np.finfo(float).tiny)
    same = np.flatnonzero(np.abs(np.diff(p, axis=0)).max(axis=1) <= 1e-14 * scale)
    if len(same):
        i = int(same[0])
        if curve.lines is None:
            raise InputError(path, f"{curve.entity}: vertex {i + 1} repeats vertex {i}")
        raise InputError(path, f"point repeats the one on line {curve.lines[i]}", int(curve.lines[i + 1]))


def write_points(path, points, *, header=None):
    """Write points as CSV with full precision (17 significant digits).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.
    points : (n, d) array_like
        The points.
    header : sequence of str, optional, keyword-only
        Column names (default x, y[, z]).

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "out.csv")
    >>> write_points(path, [[0.1, 2.0], [3.0, 4.5]])
    >>> open(path).read().splitlines()
    ['x,y', '0.10000000000000001,2', '3,4.5']
    >>> read_points(path).tolist()
    [[0.1, 2.0], [3.0, 4.5]]
    """
    p = np.asarray(points, dtype=float)
    names = header or ["x", "y", "z"][: p.shape[1]]
    np.savetxt(path, p, delimiter=",", header=",".join(names), comments="", fmt="%.17g")


# -- lines and arcs back from the files the exports write -----------------------------------
def read_arc_splines(path, *, corner_angle=1e-3):
    """The lines and arcs of a DXF, SVG or G-code file as ArcSplines, exactly (no sampling).

    Parameters
    ----------
    path : str or os.PathLike
        ``.dxf``, ``.svg`` or G-code (``.nc``, ``.ngc``, ``.gcode``, ``.tap``).
    corner_angle : float, keyword-only
        Joints where the tangent turns by more than this (radians) are corners.

    Returns
    -------
    list of ArcSpline
        One per chain (DXF), path (SVG) or run of feed moves (G-code).

    Raises
    ------
    InputError
        For an unknown kind, a missing file or content that is not lines and arcs.

    Notes
    -----
    DXF: LINE/ARC chains (joined end to end either way round), LWPOLYLINE / POLYLINE with
    bulges as arcs, CIRCLE.  SVG: every ``path`` (M, L, H, V, circular A, Z; transforms
    applied, y up, in mm when the document states its size).  G-code: the feed moves
    (G1/G2/G3 with I/J/K or R) between rapid moves, in the selected plane's (u, v).  It
    reads back what :mod:`geomspline.export` writes.

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> from geomspline.export import write_svg
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])
    >>> path = write_svg(spline, os.path.join(tempfile.mkdtemp(), "c.svg"))
    >>> (back,) = read_arc_splines(path)
    >>> len(back) == len(spline), abs(back.total_length - spline.total_length) < 1e-6
    (True, True)
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise InputError(path, "no such file" if not os.path.exists(path) else "not a file")
    ext = os.path.splitext(path)[1].lower()
    if ext == ".dxf":
        return _dxf_arc_splines(path, corner_angle)
    if ext == ".svg":
        return _svg_arc_splines(path, corner_angle)
    if ext in (".nc", ".ngc", ".gcode", ".tap"):
        return _gcode_arc_splines(path, corner_angle)
    raise InputError(path, f"unknown kind {ext or '(none)'!r}: expected .dxf, .svg or G-code (.nc .ngc .gcode .tap)")


def _dxf_arc_splines(path, corner_angle):
    msp = _dxf_doc(path).modelspace()
    out = []
    try:
        for chain, _, closed in _dxf_chains(path, msp):
            starts, ends, centres, ccw = [], [], [], []
            for e, reverse in chain:
                s0, e0, c0, w0, _, _ = _dxf_pieces(e)
                if reverse:
                    s0, e0, w0 = e0, s0, [not w0[0]]
                starts, ends, centres, ccw = starts + s0, ends + e0, centres + c0, ccw + w0
            out.append((chain[0][0], arc_spline_from_pieces(starts, ends, centres, ccw, closed=closed,
                                                            corner_angle=corner_angle, name=_entity_name(chain[0][0]))))
        for e in msp:
            if e.dxftype() in ("LWPOLYLINE", "POLYLINE", "CIRCLE") and not (e.dxftype() == "POLYLINE" and e.is_3d_polyline):
                starts, ends, centres, ccw, _, closed = _dxf_pieces(e)
                out.append((e, arc_spline_from_pieces(starts, ends, centres, ccw, closed=closed,
                                                      corner_angle=corner_angle, name=_entity_name(e))))
    except _DxfEntityError as exc:
        raise _dxf_error(path, exc.entity, exc.message) from None
    if not out:
        raise InputError(path, "no LINE, ARC, CIRCLE, LWPOLYLINE or 2D POLYLINE in the model space")
    order = {id(e): i for i, e in enumerate(msp)}
    return [spline for _, spline in sorted(out, key=lambda item: order[id(item[0])])]


_SVG_UNITS = {"mm": 1.0, "cm": 10.0, "in": 25.4, "pt": 25.4 / 72, "pc": 25.4 / 6, "px": 25.4 / 96, "": 25.4 / 96}
_SVG_TOKEN = re.compile(r"[MmLlHhVvAaZzCcSsQqTt]|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_SVG_TRANSFORM = re.compile(r"(matrix|translate|scale|rotate)\s*\(([^)]*)\)")


def _svg_transform(path, text, line):
    """3x3 matrix of an SVG transform attribute (matrix, translate, scale, rotate)."""
    m = np.eye(3)
    rest = _SVG_TRANSFORM.sub("", text or "").strip(" ,")
    if rest:
        raise InputError(path, f"transform {text!r}: only matrix, translate, scale and rotate are read", line)
    for name, args in _SVG_TRANSFORM.findall(text or ""):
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


def _svg_length_mm(path, text, line):
    found = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-z]*)\s*", text or "")
    if not found or found.group(2) not in _SVG_UNITS:
        raise InputError(path, f"length {text!r}: expected a number with mm, cm, in, pt, pc or px", line)
    return float(found.group(1)) * _SVG_UNITS[found.group(2)]


def _svg_elements(path):
    """(tag, attributes, line, transform to the canvas) of every element, by expat."""
    import xml.parsers.expat

    stack, out = [np.eye(3)], []
    parser = xml.parsers.expat.ParserCreate(namespace_separator="}")

    def start(tag, attrs):
        tag = tag.rsplit("}", 1)[-1]  # the local name
        line = parser.CurrentLineNumber
        m = stack[-1] @ _svg_transform(path, attrs.get("transform"), line)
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


def _svg_arc_splines(path, corner_angle):
    elements = _svg_elements(path)
    if not elements or elements[0][0] != "svg":
        raise InputError(path, "not an SVG document (no <svg> root)")
    _, root, root_line, _ = elements[0]
    scale = 1.0  # user units -> mm when the document states its width and viewBox
    if root.get("width") and root.get("viewBox"):
        box = [float(v) for v in re.split(r"[\s,]+", root["viewBox"].strip())]
        if len(box) != 4 or not box[2] > 0:
            raise InputError(path, f"viewBox {root['viewBox']!r}: expected x y width height", root_line)
        scale = _svg_length_mm(path, root["width"], root_line) / box[2]
    flip = np.diag([scale, -scale, 1.0])  # the canvas is y down; CAD data y up
    out = []
    for tag, attrs, line, m in elements:
        if tag == "path":
            out += _svg_path_splines(path, attrs.get("d", ""), flip @ m, line, corner_angle)
    if not out:
        raise InputError(path, "no path in the SVG document")
    return out


def _svg_path_splines(path, d, m, line, corner_angle):
    """ArcSplines of one ``d`` attribute, mapped by the affine ``m`` (uniform scale only)."""
    lin = m[:2, :2]
    det = np.linalg.det(lin)
    if abs(abs(det) - abs(lin[0, 0] ** 2 + lin[1, 0] ** 2)) > 1e-9 * abs(det) or det == 0:
        raise InputError(path, "path transform is not a rotation and uniform scale: circles would become ellipses", line)

    def place(p):
        return (lin @ np.asarray(p, float).T).T + m[:2, 2]

    tokens = _SVG_TOKEN.findall(d)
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


_GCODE_WORD = re.compile(r"([A-Za-z])\s*([-+]?(?:\d+\.?\d*|\.\d+))")
_GCODE_PLANES = {17: ("X", "Y", "I", "J"), 18: ("Z", "X", "K", "I"), 19: ("Y", "Z", "J", "K")}


def _gcode_arc_splines(path, corner_angle):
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
        text = re.sub(r"\([^)]*\)", " ", raw.split(";", 1)[0]).strip()
        if not text or text.startswith("%"):
            continue
        words = _GCODE_WORD.findall(text)
        leftover = _GCODE_WORD.sub("", text).strip()
        if leftover:
            raise InputError(path, f"not G-code: {leftover[:20]!r}", number)
        values = {}
        for letter, value in words:
            letter = letter.upper()
            if letter == "G":
                g = float(value)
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
                    raise InputError(path, f"G{value}: not a plain line or arc move", number)
            elif letter in "XYZIJKRF":
                values[letter] = float(value)
        u, v, iu, iv = _GCODE_PLANES[state["plane"]]
        third = ({"X", "Y", "Z"} - {u, v}).pop()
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


# -- helix specs ----------------------------------------------------------------------------
#: most helix segments a spec may ask for: beyond, a run would take hours or all memory
MAX_SEGMENTS = 100_000

#: the keys of a helix spec file
HELIX_SPEC_KEYS = ("curvature", "description", "graded", "length", "let", "segments", "torsion", "wire_radius")


@dataclass(frozen=True)
class HelixSpec:
    """A helix spline from natural equations, as a JSON spec file gives it.

    Parameters
    ----------
    curvature, torsion : str
        Expressions of k(s) and tau(s) (see :class:`geomspline.helix.NaturalEquations`).
    length : float
        Arc length, finite and > 0.
    segments : int
        Number of helix segments, 1 to ``MAX_SEGMENTS``.
    let : tuple of (str, str)
        Definitions ``(name, expression)`` usable in the expressions, in order.
    graded : bool
        Grade the pieces by the local error (else equal pieces).
    wire_radius : float or None
        Radius of a circle swept along the spline (a spring), if any.
    description : str
        Free text.

    Raises
    ------
    ValueError
        If ``length`` or ``segments`` is not a number in range.

    Examples
    --------
    >>> spec = HelixSpec("0.5", "0.1", length=10, segments=4, let=(("a", "2"),))
    >>> spec.length, spec.segments, spec.equations().k(0.0).item()
    (10.0, 4, 0.5)
    """

    curvature: str
    torsion: str
    length: float
    segments: int
    let: tuple = ()
    graded: bool = False
    wire_radius: float = None
    description: str = ""

    def __post_init__(self):
        try:
            length, segments = float(self.length), int(self.segments)
        except (TypeError, ValueError, OverflowError):
            raise ValueError(f"length and segments must be numbers, got {self.length!r}, {self.segments!r}") from None
        if not (np.isfinite(length) and length > 0):
            raise ValueError(f"length must be a finite number > 0, got {self.length!r}")
        if not (1 <= segments <= MAX_SEGMENTS and segments == float(self.segments)):
            raise ValueError(f"segments must be a whole number between 1 and {MAX_SEGMENTS:,}, got {self.segments!r}")
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "let", tuple((str(n), str(t)) for n, t in self.let))
        object.__setattr__(self, "graded", bool(self.graded))

    def equations(self):
        """The :class:`~geomspline.helix.NaturalEquations` of this spec."""
        from .helix import NaturalEquations

        return NaturalEquations(self.let, self.curvature, self.torsion, self.length)


def _spec_object(path, keys):
    """The JSON object of a spec file, each key one of ``keys``; else InputError."""
    try:
        with open(path, encoding="utf-8") as f:
            spec = json.load(f)
    except OSError as exc:
        raise InputError(path, exc.strerror or str(exc)) from None
    except json.JSONDecodeError as exc:
        raise InputError(path, exc.msg, exc.lineno) from None
    if not isinstance(spec, dict):
        raise InputError(path, "expected a JSON object")
    unknown = sorted(set(spec) - set(keys))
    if unknown:
        raise InputError(path, f"unknown key {unknown[0]!r}; expected {', '.join(keys)}")
    return spec


def load_helix_spec(path):
    """The keys of a helix spec file as a dict, checked but not completed.

    A spec is a JSON object with some of the keys ``HELIX_SPEC_KEYS``; ``let`` is an
    object ``{name: expression}``.  A front end merges its own options into the dict and
    makes a :class:`HelixSpec` (see :func:`read_helix_spec` for a complete file).

    Parameters
    ----------
    path : str or os.PathLike
        The JSON file.

    Returns
    -------
    dict

    Raises
    ------
    InputError
        Naming the file: unreadable JSON, another value than an object, an unknown key or
        a ``let`` that is not an object.

    Examples
    --------
    >>> from importlib import resources
    >>> raw = load_helix_spec(resources.files("geomspline") / "examples" / "spring.json")
    >>> sorted(raw["let"])[:3]
    ['R', 'b', 'p_active']
    """
    spec = _spec_object(path, HELIX_SPEC_KEYS)
    if not isinstance(spec.get("let", {}), dict):
        raise InputError(path, "'let' must be an object of name: expression")
    return spec


def read_helix_spec(path):
    """Read a complete helix spec file -> :class:`HelixSpec`.

    Raises
    ------
    InputError
        As :func:`load_helix_spec`, and for a missing key or a value out of range.

    Examples
    --------
    >>> from importlib import resources
    >>> spec = read_helix_spec(resources.files("geomspline") / "examples" / "spring.json")
    >>> spec.segments > 0 and spec.wire_radius > 0
    True
    """
    raw = load_helix_spec(path)
    missing = [k for k in ("curvature", "torsion", "length", "segments") if raw.get(k) is None]
    if missing:
        raise InputError(path, f"missing key {missing[0]!r}")
    try:
        return HelixSpec(raw["curvature"], raw["torsion"], raw["length"], raw["segments"],
                         let=tuple((k, str(v)) for k, v in raw.get("let", {}).items()),
                         graded=raw.get("graded", False), wire_radius=raw.get("wire_radius"),
                         description=str(raw.get("description", "")))
    except ValueError as exc:
        raise InputError(path, str(exc)) from None


#: the keys of a spring spec file: the options of ``geomspline.options.OPTIONS["spring"]``, tol, description
SPRING_SPEC_KEYS = ("active_coils", "dead_coils", "density", "description", "ends", "free_length", "handedness",
                    "mean_diameter", "pitch", "shear_modulus", "tol", "transition", "wire_diameter")


def load_spring_spec(path):
    """The keys of a compression-spring spec file as a dict, checked but not completed.

    A JSON object with some of ``SPRING_SPEC_KEYS``: numbers in mm, MPa and kg/m^3 (the
    command's units), ``pitch`` null, text (``geomspline.springs.pitch_shape``) or a list
    of [u, pitch] pairs.  A front end merges its own options into it.

    Raises
    ------
    InputError
        Naming the file: unreadable JSON, another value than an object, an unknown key, a
        value of the wrong kind.

    Examples
    --------
    >>> from importlib import resources
    >>> raw = load_spring_spec(resources.files("geomspline") / "examples" / "spring-variable.json")
    >>> raw["ends"], raw["mean_diameter"]
    ('closed_ground', 20.0)
    """
    spec = _spec_object(path, SPRING_SPEC_KEYS)
    for key, value in spec.items():
        if key in ("ends", "handedness", "description"):
            ok = isinstance(value, str)
        elif key == "pitch":
            ok = value is None or isinstance(value, (str, list))
        else:
            ok = (value is None and key == "dead_coils") or (isinstance(value, (int, float))
                                                             and not isinstance(value, bool))
        if not ok:
            raise InputError(path, f"{key}: got {json.dumps(value)[:40]}, expected "
                             + ("text" if key in ("ends", "handedness", "description") else
                                "null, text or [u, pitch] pairs" if key == "pitch" else "a number"))
    return spec
