"""OCP solid of a spring (``spring_solid``), its ends ground without a boolean on the whole tube.

The tube of a spring (one face per centreline segment, ``frenet_pipe``) meets the planes
z = 0 and z = free length only along its first and last half turn or so
(``geomspline.springs.ground_ends`` cuts the end coils there).  Those segments' faces
are closed into two small solids by the tube's own cross-sections (a planar cap on the
section edge), each is cut by the slab between the planes, and the tube is put back
together from the cut faces (less the caps) and the untouched ones: they share the
section edges exactly, so no sewing and no second boolean.  (A common of the whole tube
with the slab classified every face of it: 0.2 s of OCCT's time on a 115-segment spring.)
"""

import numpy as np

from ..core.edgeplan import edge_turns
from .occ import _start_profile, _subshapes, circle_wire, frenet_pipe, helix_spline_wire


def _shape_list(*shapes):
    from OCP.TopTools import TopTools_ListOfShape

    out = TopTools_ListOfShape()
    for shape in shapes:
        out.Append(shape)
    return out


def _solid(faces):
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Shell, TopoDS_Solid

    builder, shell, solid = BRep_Builder(), TopoDS_Shell(), TopoDS_Solid()
    builder.MakeShell(shell)
    for face in faces:
        builder.Add(shell, face)
    shell.Closed(True)
    builder.MakeSolid(solid)
    builder.Add(solid, shell)
    return solid


def _outward(face, direction):
    """``face`` (planar) oriented with its normal along ``direction``."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_FORWARD, TopAbs_REVERSED
    from OCP.TopoDS import TopoDS

    n = BRep_Tool.Surface_s(face).Axis().Direction()
    forward = np.dot((n.X(), n.Y(), n.Z()), direction) > 0
    return TopoDS.Face_s(face.Oriented(TopAbs_FORWARD if forward else TopAbs_REVERSED))


def _cap(section, outward):
    """Planar face on a section wire of the tube, its normal along ``outward``."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopoDS import TopoDS

    wire = BRepBuilderAPI_MakeWire()
    for edge in _subshapes(section, TopAbs_EDGE):
        wire.Add(TopoDS.Edge_s(edge))
    return _outward(BRepBuilderAPI_MakeFace(wire.Wire(), True).Face(), outward)


def _cut(faces, cap, slab, height):
    """The faces of the closed piece ``faces`` inside ``slab`` (z from 0 to ``height``),
    less ``cap``; the ground flats face down at z = 0 and up at ``height``: OCCT's common
    can leave a flat INTERNAL, in a shell of its own."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Common
    from OCP.Geom import Geom_Plane
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopoDS import TopoDS

    common = BRepAlgoAPI_Common()
    common.SetArguments(_shape_list(_solid(faces)))
    common.SetTools(_shape_list(slab))
    common.SetUseOBB(True)
    common.Build()
    if not common.IsDone():
        raise ValueError("OCCT could not grind the spring's ends")
    kept = []
    for face in _subshapes(common.Shape(), TopAbs_FACE):
        face = TopoDS.Face_s(face)
        if cap is not None and face.IsSame(cap):
            continue
        surface = BRep_Tool.Surface_s(face)
        if isinstance(surface, Geom_Plane) and abs(surface.Axis().Direction().Z()) > 1 - 1e-12:
            face = _outward(face, (0.0, 0.0, 1.0 if surface.Location().Z() > 0.5 * height else -1.0))
        kept.append(face)
    return kept


def ground_pipe(pipe, spine, helix, low, high, height):
    """The solid of ``pipe`` (a tube swept along ``spine``, the wire of ``helix``, one edge
    a segment, z rising) between the planes z = 0 and z = ``height``, which only segments
    0..low-1 and high.. reach (``geomspline.springs.ground_ends``)."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.BRepTools import BRepTools_WireExplorer
    from OCP.gp import gp_Pnt
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS
    from OCP.TopTools import TopTools_IndexedMapOfShape

    shape, fill = pipe.Shape(), pipe.Pipe()
    index = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, index)
    oriented = {index.FindIndex(f): TopoDS.Face_s(f) for f in _subshapes(shape, TopAbs_FACE)}  # as in the solid

    def own(face):
        return oriented[index.FindIndex(face)]

    profile = TopoDS.Edge_s(_subshapes(fill.Profile(), TopAbs_EDGE)[0])
    edges, vertices = [], []
    walk = BRepTools_WireExplorer(spine)
    while walk.More():
        edges.append(walk.Current())
        vertices.append(walk.CurrentVertex())
        walk.Next()
    if len(edges) != len(helix):
        raise ValueError(f"the spine has {len(edges)} edges for {len(helix)} segments")
    faces = [own(fill.Face(TopoDS.Edge_s(e), profile)) for e in edges]
    first, last = (own(TopoDS.Face_s(_subshapes(s, TopAbs_FACE)[0])) for s in (pipe.FirstShape(), pipe.LastShape()))
    reach = 2.0 * float(np.max(np.hypot(*helix.start_points[:, :2].T)))  # > R + r: d < D
    slab = BRepPrimAPI_MakeBox(gp_Pnt(-reach, -reach, 0.0), 2 * reach, 2 * reach, height).Shape()
    if low > high:  # the pieces would overlap: grind the whole tube
        return _solid(_cut([first, *faces, last], None, slab, height))
    bottom_cap = _cap(fill.Section(vertices[low]), helix.frames[low][0])
    top_cap = _cap(fill.Section(vertices[high]), -helix.frames[high][0])
    bottom = _cut([first, *faces[:low], bottom_cap], bottom_cap, slab, height)
    top = _cut([top_cap, *faces[high:], last], top_cap, slab, height)
    return _solid(faces[low:high] + bottom + top)


def spring_solid(spring):
    """``TopoDS_Solid`` of a ``geomspline.springs.Spring``: a circle of the wire diameter
    swept along the centreline (Frenet), ground flat at z = 0 and z = free length when
    the ends are ground (``ground_pipe``: only the end pieces of the tube are cut)."""
    from OCP.BRepCheck import BRepCheck_Analyzer

    from ..springs import ground_ends

    helix, radius, ground = spring.centerline, 0.5 * spring.wire_diameter, spring.ends == "closed_ground"
    if ground:  # one edge a segment, the end coils in halves
        helix, low, high = ground_ends(helix, radius, spring.free_length, edge_turns(helix))
    else:
        helix = helix.subdivided(edge_turns(helix))
    spine = helix_spline_wire(helix)
    pipe = frenet_pipe(spine, _start_profile(helix, circle_wire(radius)))
    solid = ground_pipe(pipe, spine, helix, low, high, spring.free_length) if ground else pipe.Shape()
    if not BRepCheck_Analyzer(solid).IsValid():
        raise ValueError("OCCT could not " + ("grind the spring's ends" if ground else "sweep the spring's wire"))
    return solid
