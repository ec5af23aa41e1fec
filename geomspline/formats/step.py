"""STEP and BREP out: arc and helix splines as one wire each (a face too when asked),
and any shape (build123d, CadQuery or a raw OCP TopoDS_Shape) as it is.  No reader:
build123d, CadQuery and FreeCAD read these files back."""

import re

from ..cad.occ import topods
from .files import as_splines, atomic_path

_STEP_UNITS = {"mm": "MM", "inch": "IN"}


class _Joints:
    """What a COMPOSITE_CURVE needs of a wire: its edge count, whether it is closed and
    which joints are corners (``corner[j]``: edge j starts with a tangent jump)."""

    def __init__(self, corner, closed):
        self.corner, self.closed = corner, closed

    def __len__(self):
        return len(self.corner)


def _wire_joints(wire):
    """``_Joints`` of a TopoDS_Wire, its edges in the wire's order (the order OCCT writes
    them): a joint is a corner where the tangents differ by more than 1e-9 rad."""
    import numpy as np
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.gp import gp_Pnt, gp_Vec
    from OCP.TopAbs import TopAbs_REVERSED
    from OCP.TopoDS import TopoDS, TopoDS_Iterator

    ends = []
    it = TopoDS_Iterator(wire)
    while it.More():
        edge = TopoDS.Edge_s(it.Value())
        curve = BRepAdaptor_Curve(edge)
        tangents = []
        for u in (curve.FirstParameter(), curve.LastParameter()):
            point, d1 = gp_Pnt(), gp_Vec()
            curve.D1(u, point, d1)
            tangents.append(np.array([d1.X(), d1.Y(), d1.Z()]) / max(d1.Magnitude(), 1e-300))
        if edge.Orientation() == TopAbs_REVERSED:
            tangents = [-tangents[1], -tangents[0]]
        ends.append(tangents)
        it.Next()
    closed = bool(BRep_Tool.IsClosed_s(wire))
    corner = [False] * len(ends)
    for j in range(len(ends)) if closed else range(1, len(ends)):
        before, after = ends[j - 1][1], ends[j][0]
        corner[j] = bool(np.linalg.norm(np.cross(before, after)) > 1e-9 or np.dot(before, after) < 0)
    return _Joints(corner, closed)


def _wires_only(shape):
    """The wires of a shape that is a wire or a compound of wires (else None)."""
    from OCP.TopAbs import TopAbs_COMPOUND, TopAbs_WIRE
    from OCP.TopoDS import TopoDS, TopoDS_Iterator

    if shape.ShapeType() == TopAbs_WIRE:
        return [TopoDS.Wire_s(shape)]
    if shape.ShapeType() != TopAbs_COMPOUND:
        return None
    out, it = [], TopoDS_Iterator(shape)
    while it.More():
        if it.Value().ShapeType() != TopAbs_WIRE:
            return None
        out.append(TopoDS.Wire_s(it.Value()))
        it.Next()
    return out or None


def _shape(obj, face):
    """A TopoDS shape: ArcSplines become wires (faces when ``face``), a HelixSpline its
    helical wire, shapes pass through.  Returns (shape, the ``_Joints`` of each wire, or
    None when the shape is not made of wires)."""
    if hasattr(obj, "curvatures") and hasattr(obj, "torsions"):  # a HelixSpline
        if face:
            raise ValueError("face=True needs closed ArcSplines, not a helix spline")
        from ..cad.occ import helix_spline_wire

        obj = helix_spline_wire(obj)
    elif hasattr(obj, "curvatures") or (isinstance(obj, (list, tuple)) and obj and hasattr(obj[0], "curvatures")):
        from OCP.BRep import BRep_Builder
        from OCP.TopoDS import TopoDS_Compound

        from ..cad.occ import arc_spline_wire, planar_face

        splines = as_splines(obj)
        wires = [arc_spline_wire(s) for s in splines]
        tables = [s.segments(max_sweep=None) for s in splines]
        shapes = [planar_face(w) for w in wires] if face else wires
        if len(shapes) == 1:
            shape = shapes[0]
        else:
            shape = TopoDS_Compound()
            builder = BRep_Builder()
            builder.MakeCompound(shape)
            for s in shapes:
                builder.Add(shape, s)
        return shape, None if face else tables
    if face:
        raise ValueError("face=True needs closed ArcSplines, not a shape")
    shape = topods(obj)
    wires = _wires_only(shape)
    return shape, None if wires is None else [_wire_joints(w) for w in wires]


def write_step(shape, path, *, units="mm", face=False):
    """Write ArcSpline(s) or a CAD shape to a STEP (AP214) file.

    Parameters
    ----------
    shape : ArcSpline, sequence of ArcSpline, HelixSpline, or a CAD shape
        A build123d / CadQuery object or an OCP ``TopoDS_Shape``.
    path : str or os.PathLike
        The ``.step`` / ``.stp`` file (written atomically).
    units : {"mm", "inch"}, keyword-only
        Length unit of the file.
    face : bool, keyword-only
        Write each closed spline as the planar face it bounds.

    Returns
    -------
    path

    Raises
    ------
    ImportError
        Without OCP (``pip install 'geomspline[build123d]'``).

    Notes
    -----
    An ArcSpline becomes one wire: its lines and arcs as one COMPOSITE_CURVE (closed when
    the spline is), which CAD programs import as one wire rather than loose edges.  So
    does a HelixSpline (its helical wire) and every wire of a shape that is a wire or a
    compound of wires (OCCT alone writes their edges as loose curves).

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])
    >>> path = write_step(spline, os.path.join(tempfile.mkdtemp(), "c.step"))  # doctest: +SKIP
    """
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.Interface import Interface_Static
    from OCP.Message import Message, Message_Gravity
    from OCP.STEPControl import STEPControl_StepModelType, STEPControl_Writer

    if units not in _STEP_UNITS:
        raise ValueError(f"units must be one of {sorted(_STEP_UNITS)}, got {units!r}")
    shape, tables = _shape(shape, face)
    for printer in Message.DefaultMessenger_s().Printers():  # no transfer statistics on stdout,
        printer.SetTraceLevel(Message_Gravity.Message_Fail)  # as build123d and CadQuery do
    writer = STEPControl_Writer()
    Interface_Static.SetCVal_s("write.step.unit", _STEP_UNITS[units])
    if writer.Transfer(shape, STEPControl_StepModelType.STEPControl_AsIs) != IFSelect_ReturnStatus.IFSelect_RetDone:
        raise ValueError("OCCT could not translate the shape to STEP")
    with atomic_path(path) as tmp:
        if writer.Write(str(tmp)) != IFSelect_ReturnStatus.IFSelect_RetDone:
            raise ValueError(f"could not write STEP file {path}")
        if tables is not None:
            with open(tmp, encoding="latin-1") as f:
                text = f.read()
            with open(tmp, "w", encoding="latin-1", newline="\n") as f:
                f.write(_composite_curves(text, tables))
    return path


_CURVE_SET = re.compile(r"#(\d+) = GEOMETRIC_CURVE_SET\('',\(([^;]*?)\)\);", re.S)


def _composite_curves(text, tables):
    """Regroup the trimmed curves OCCT writes for wires (a GEOMETRIC_CURVE_SET of loose
    curves per wire, or per compound) into one COMPOSITE_CURVE per wire, in wire order:
    G1 joints are CONT_SAME_GRADIENT, corners CONTINUOUS, the end of an open curve
    DISCONTINUOUS."""
    sets = list(_CURVE_SET.finditer(text))
    next_id = max(int(i) for i in re.findall(r"^#(\d+) =", text, re.M)) + 1
    pending = list(tables)
    out, at = [], 0
    for found in sets:
        items = [i.strip() for i in found.group(2).replace("\n", " ").split(",")]
        lines, composites = [], []
        while items:
            if not pending or len(pending[0]) > len(items):
                raise ValueError("STEP writer: the curve sets do not match the wires")
            table = pending.pop(0)
            n = len(table)
            ids = list(range(next_id + 1, next_id + 1 + n))
            lines.append(f"#{next_id} = COMPOSITE_CURVE('',({','.join(f'#{i}' for i in ids)}),.F.);")
            for j, (entity, item) in enumerate(zip(ids, items[:n])):
                if j == n - 1 and not table.closed:
                    transition = ".DISCONTINUOUS."
                else:
                    transition = ".CONTINUOUS." if table.corner[(j + 1) % n] else ".CONT_SAME_GRADIENT."
                lines.append(f"#{entity} = COMPOSITE_CURVE_SEGMENT({transition},.T.,{item});")
            composites.append(f"#{next_id}")
            next_id += n + 1
            items = items[n:]
        out += [text[at:found.start()], f"#{found.group(1)} = GEOMETRIC_CURVE_SET('',({','.join(composites)}));\n",
                "\n".join(lines)]
        at = found.end()
    if pending:
        raise ValueError(f"STEP writer: {len(pending)} wire(s) without curves")
    return "".join(out) + text[at:]


def write_brep(shape, path, *, face=False):
    """Write ArcSpline(s) or a CAD shape to an OCCT BREP file.

    Parameters
    ----------
    shape : ArcSpline, sequence of ArcSpline, HelixSpline, or a CAD shape
        Each ArcSpline (or HelixSpline) becomes one wire (or, with ``face``, the planar face it bounds).
    path : str or os.PathLike
    face : bool, keyword-only

    Returns
    -------
    path

    Raises
    ------
    ImportError
        Without OCP.
    """
    from OCP.BRepTools import BRepTools

    shape, _ = _shape(shape, face)
    with atomic_path(path) as tmp:
        if not BRepTools.Write_s(shape, str(tmp)):
            raise ValueError(f"could not write BREP file {path}")
    return path
