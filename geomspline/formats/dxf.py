"""DXF: LINE/ARC chains, polylines, circles and SPLINEs in (ezdxf, imported only
then); arc splines out as one LINE or ARC entity per row of the segment table.

The writer lets ezdxf make the document (header, tables, blocks); the entities, which
are all the file's bulk, are written here as DXF group codes in the layout ezdxf itself
writes for R2010 LINE / ARC, with handles from the document's handle seed.  A million
segments then take seconds rather than minutes, and ``ezdxf.readfile`` + ``audit``
accept the file.
"""

import gc
import io

import numpy as np

from ..core.arcspline import arc_spline_from_pieces
from ..core.validation import InputError
from .files import SAMPLE_TOL, as_splines, atomic_path, sample_tol
from .points import Curve

_UNITS = {"mm": 4, "inch": 1}  # $INSUNITS codes
_FULL_TURN = 2 * np.pi * (1 - 1e-9)  # an ARC needs distinct start and end angles

_LINE = ("  0\nLINE\n  5\n%X\n330\n{owner}\n100\nAcDbEntity\n  8\n{layer}\n100\nAcDbLine\n"
         " 10\n%r\n 20\n%r\n 30\n0.0\n 11\n%r\n 21\n%r\n 31\n0.0\n")
_ARC = ("  0\nARC\n  5\n%X\n330\n{owner}\n100\nAcDbEntity\n  8\n{layer}\n100\nAcDbCircle\n"
        " 10\n%r\n 20\n%r\n 30\n0.0\n 40\n%r\n100\nAcDbArc\n 50\n%r\n 51\n%r\n")


def _check_layer(layer):
    if not isinstance(layer, str) or not layer or any(c in layer for c in '<>/\\":;?*|=`\n\r'):
        raise ValueError(f"layer: not a valid DXF layer name: {layer!r}")


def dxf_entities(table, first_handle, owner, layer):
    """DXF text of the LINE / ARC entities of one segment table, handles from
    ``first_handle`` on: arcs counter-clockwise (DXF's only sense) in degrees."""
    line_fmt = _LINE.format(owner=owner, layer=layer)
    arc_fmt = _ARC.format(owner=owner, layer=layer)
    arc = table.is_arc
    handles = first_handle + np.arange(len(table))
    # DXF arcs run counter-clockwise from start to end angle: a clockwise row is the
    # same arc taken from its end
    a0 = np.degrees(np.where(table.sweep > 0, table.start_angle, table.end_angle))
    a1 = a0 + np.degrees(np.abs(table.sweep))
    a0, a1 = np.mod(a0, 360.0), np.mod(a1, 360.0)
    out = []
    # flat float columns (no per-row lists for the garbage collector to scan)
    cols = (arc.tolist(), handles.tolist(), *(a.tolist() for a in (table.start[:, 0], table.start[:, 1],
            table.end[:, 0], table.end[:, 1], table.centre[:, 0], table.centre[:, 1], table.radius, a0, a1)))
    for is_arc, h, x0, y0, x1, y1, cx, cy, r, s0, s1 in zip(*cols):
        if is_arc:
            out.append(arc_fmt % (h, cx, cy, r, s0, s1))
        else:
            out.append(line_fmt % (h, x0, y0, x1, y1))
    return "".join(out)


def write_dxf(splines, path, *, units="mm", layer="0", line_tol=None):
    """Write ArcSpline(s) as DXF R2010 LINE and ARC entities.

    Parameters
    ----------
    splines : ArcSpline or sequence of ArcSpline
        The curves.
    path : str or os.PathLike
        The ``.dxf`` file (written atomically).
    units : {"mm", "inch"}, keyword-only
        ``$INSUNITS`` of the drawing (default mm).
    layer : str, keyword-only
        Layer of the entities (default "0").
    line_tol : float, optional, keyword-only
        An arc whose sagitta is below this is written as a LINE (see
        :meth:`~geomspline.ArcSpline.segments`).

    Returns
    -------
    path

    Raises
    ------
    ValueError
        For an empty or wrong ``splines`` or an unknown unit.

    Notes
    -----
    One entity per row of :meth:`~geomspline.ArcSpline.segments` (arcs of a full turn split
    in two), joined end to end; arcs counter-clockwise, as DXF draws them.  ezdxf is
    imported only here.

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])  # four arcs of radius 12.5
    >>> path = write_dxf(spline, os.path.join(tempfile.mkdtemp(), "curve.dxf"))
    >>> [len(s) for s in read_arc_splines(path)]
    [4]
    """
    import ezdxf

    if units not in _UNITS:
        raise ValueError(f"units must be one of {sorted(_UNITS)}, got {units!r}")
    _check_layer(layer)
    tables = [s.segments(line_tol=line_tol, max_sweep=_FULL_TURN) for s in as_splines(splines)]
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = _UNITS[units]
    if layer not in doc.layers:
        doc.layers.add(layer)
    owner = doc.modelspace().block_record_handle
    first = int(doc.header["$HANDSEED"], 16) + 16  # clear of handles ezdxf may still hand out
    chunks, handle = [], first
    collecting = gc.isenabled()
    gc.disable()  # millions of short strings: the collector would rescan them over and over
    try:
        for table in tables:
            if not (np.isfinite(table.start).all() and np.isfinite(table.end).all()):
                raise ValueError("spline has non-finite coordinates")
            chunks.append(dxf_entities(table, handle, owner, layer))
            handle += len(table)
    finally:
        if collecting:
            gc.enable()
    doc.header["$HANDSEED"] = f"{handle:X}"
    stream = io.StringIO()
    doc.write(stream)
    text = stream.getvalue()
    marker = "ENTITIES\n  0\nENDSEC\n"
    at = text.find(marker)
    if at < 0:
        raise ValueError("ezdxf wrote an unexpected ENTITIES section")  # an empty one is expected
    at += len("ENTITIES\n")
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(text[:at])
        f.writelines(chunks)
        f.write(text[at:])
    return path


# -- reading --------------------------------------------------------------------------------
def _doc(path):
    try:
        import ezdxf
    except ImportError:
        raise InputError(path, "reading DXF needs ezdxf (pip install ezdxf)") from None
    try:
        return ezdxf.readfile(path)
    except (OSError, ezdxf.DXFError) as exc:
        raise InputError(path, f"not a readable DXF file ({exc})") from None


def _line_of(path, handle):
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


class _EntityError(Exception):
    """A problem in one DXF entity; turned into an InputError with its file line."""

    def __init__(self, entity, message):
        self.entity, self.message = entity, message


def _error(path, entity, message):
    handle = entity.dxf.handle
    return InputError(path, f"{entity.dxftype()} #{handle}: {message}", _line_of(path, handle))


_CURVE_KINDS = ("LINE", "ARC", "CIRCLE", "LWPOLYLINE", "POLYLINE", "SPLINE")


def read_curve(path, dim):
    """The first polyline or SPLINE of the model space as points -- else the first LINE/ARC
    chain or CIRCLE: polylines' bulges, chains and circles sampled on their arcs, a SPLINE
    sampled on the B-spline curve."""
    doc = _doc(path)
    msp = doc.modelspace()
    # a polyline or spline first (as before chains were read), else the first LINE/ARC chain or circle
    found = [e for e in msp if e.dxftype() in _CURVE_KINDS]
    found.sort(key=lambda e: e.dxftype() not in ("LWPOLYLINE", "POLYLINE", "SPLINE"))
    for entity in found[:1]:
        kind = entity.dxftype()
        name = f"{kind} #{entity.dxf.handle}"  # ezdxf keeps handles; the error finds the line
        try:
            if kind == "SPLINE":
                pts, closed = _spline_points(entity), bool(entity.closed)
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
                spline, z = _arc_spline(path, msp, entity)
                pts = spline.sample(tol=sample_tol(spline))
                pts = np.column_stack([pts, np.full(len(pts), z)])
                closed = spline.closed
        except _EntityError as exc:
            raise _error(path, exc.entity, exc.message) from None
        if pts.size == 0:
            raise _error(path, entity, "has no vertices")
        if dim == 2:
            if np.ptp(pts[:, 2]) > 1e-12 * max(1.0, np.abs(pts).max()):
                raise _error(path, entity, "is not in a plane z = const")
            pts = pts[:, :2]
        return Curve(pts, None, closed, name)
    raise InputError(path, "no LINE, ARC, CIRCLE, LWPOLYLINE, POLYLINE or SPLINE in the model space")


def _ocs_to_wcs(entity, pts):
    """2D entities live in their object coordinate system: the usual extrusions (0, 0, +-1)."""
    ez = np.asarray(tuple(entity.dxf.get("extrusion", (0.0, 0.0, 1.0))), float)
    if np.allclose(ez, (0, 0, 1)):
        return pts
    if np.allclose(ez, (0, 0, -1)):
        return pts * np.array([-1.0, 1.0, -1.0])
    raise _EntityError(entity, f"extrusion {tuple(ez)} is not along z: not a planar XY curve")


def _spline_points(entity):
    """Points along a DXF SPLINE (its B-spline evaluated, not the control polygon)."""
    try:
        curve = entity.construction_tool()
    except Exception as exc:  # ezdxf raises its own and value errors for bad splines
        raise _EntityError(entity, f"not a valid B-spline ({exc})") from None
    ctrl = np.asarray([tuple(p) for p in curve.control_points], float)
    size = max(float(np.ptp(ctrl, axis=0).max()), np.finfo(float).tiny)
    pts = np.asarray([tuple(p) for p in curve.flattening(SAMPLE_TOL * size, segments=8)], float)
    if entity.closed and len(pts) > 1 and np.allclose(pts[0], pts[-1], rtol=0, atol=1e-12 * size):
        pts = pts[:-1]
    return pts


def _pieces(entity):
    """(starts, ends, centres (nan for lines), ccw, z, closed) of one LINE / ARC / CIRCLE /
    LWPOLYLINE / 2D POLYLINE in world XY; polyline bulges become arcs."""
    kind = entity.dxftype()
    nan = (np.nan, np.nan)
    if kind == "LINE":
        p0, p1 = np.asarray(tuple(entity.dxf.start), float), np.asarray(tuple(entity.dxf.end), float)
        if abs(p0[2] - p1[2]) > 1e-12 * max(1.0, np.abs(p0).max()):
            raise _EntityError(entity, "is not in a plane z = const")
        return [p0[:2]], [p1[:2]], [nan], [True], p0[2], False
    if kind in ("ARC", "CIRCLE"):
        pts = np.asarray([tuple(entity.dxf.center)], float)
        c = _ocs_to_wcs(entity, pts)[0]
        r = float(entity.dxf.radius)
        if not r > 0:
            raise _EntityError(entity, f"radius {r} is not > 0")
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
        raise _EntityError(entity, "has fewer than 2 vertices")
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


def _arc_spline(path, msp, entity):
    """ArcSpline of a polyline / circle, or of the LINE/ARC chain that holds ``entity``."""
    kind = entity.dxftype()
    if kind in ("LINE", "ARC"):
        chains = _chains(path, msp)
        for chain, z, closed in chains:
            if any(e is entity for e, _ in chain):
                return arc_spline_from_pieces(*_chain_pieces(chain), closed=closed, name=_entity_name(entity)), z
    starts, ends, centres, ccw, z, closed = _pieces(entity)
    return arc_spline_from_pieces(starts, ends, centres, ccw, closed=closed, name=_entity_name(entity)), z


def _entity_name(entity):
    return f"{entity.dxftype()} #{entity.dxf.handle}"


def _chains(path, msp, join_tol=None):
    """LINE and ARC entities chained end to end (either way round), in file order:
    [(entities with their orientation, z, closed)]."""
    from scipy.spatial import cKDTree

    items, ends = [], []
    for e in msp:
        if e.dxftype() in ("LINE", "ARC"):
            try:
                s0, e0, _, _, z, _ = _pieces(e)
            except _EntityError as exc:
                raise _error(path, exc.entity, exc.message) from None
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
            raise _error(path, items[chain[0][0]][0], "chain of LINE/ARC is not in a plane z = const")
        chains.append(([(items[j][0], rev) for j, rev in chain], zs[0], closed))
    return chains


def _chain_pieces(chain):
    """(starts, ends, centres, ccw) of a LINE/ARC chain, each entity the way the chain runs."""
    starts, ends, centres, ccw = [], [], [], []
    for e, reverse in chain:
        s0, e0, c0, w0, _, _ = _pieces(e)
        if reverse:
            s0, e0, w0 = e0, s0, [not w0[0]]
        starts += s0
        ends += e0
        centres += c0
        ccw += w0
    return starts, ends, centres, ccw


def read_arc_splines(path, corner_angle=1e-3):
    """The LINE/ARC chains, polylines (bulges as arcs) and circles of the model space as
    ArcSplines, in file order."""
    msp = _doc(path).modelspace()
    out = []
    try:
        for chain, _, closed in _chains(path, msp):
            out.append((chain[0][0], arc_spline_from_pieces(*_chain_pieces(chain), closed=closed,
                                                            corner_angle=corner_angle, name=_entity_name(chain[0][0]))))
        for e in msp:
            if e.dxftype() in ("LWPOLYLINE", "POLYLINE", "CIRCLE") and not (e.dxftype() == "POLYLINE" and e.is_3d_polyline):
                starts, ends, centres, ccw, _, closed = _pieces(e)
                out.append((e, arc_spline_from_pieces(starts, ends, centres, ccw, closed=closed,
                                                      corner_angle=corner_angle, name=_entity_name(e))))
    except _EntityError as exc:
        raise _error(path, exc.entity, exc.message) from None
    if not out:
        raise InputError(path, "no LINE, ARC, CIRCLE, LWPOLYLINE or 2D POLYLINE in the model space")
    order = {id(e): i for i, e in enumerate(msp)}
    return [spline for _, spline in sorted(out, key=lambda item: order[id(item[0])])]
