"""geomspline data types -> FreeCAD Part shapes (FreeCAD's own OCC, no OCP).

Arc splines become exact lines and circles, helix splines cylindrical helices
(a 2D line on a ``Part.Cylinder``, or an exact circle / line when torsion /
curvature vanish), B-spline functions z(x, y) a ``Part.BSplineSurface`` face, compression
springs a circle swept along their centreline and ground flat.
"""

from typing import NamedTuple

import FreeCAD
import numpy as np
import Part

from .sources import from_plane

__all__ = ["arc_spline_wire", "helix_spline_wire", "spring_solid", "bspline_function_face", "CombSamples",
           "comb_samples", "comb_lines", "curvature_comb"]

V = FreeCAD.Vector


def _vec(a):
    return V(float(a[0]), float(a[1]), float(a[2]))


def _arc(centre, normal, radius, start, sweep):
    """Edge of the circle (centre, normal, radius) from ``start`` turning ``sweep`` > 0."""
    circle = Part.Circle(centre, normal, radius)
    u0 = circle.parameter(start)
    return Part.ArcOfCircle(circle, u0, u0 + sweep).toShape()


FAST_WIRE = 1000   # edges above which a wire is joined by proximity (Part.Wire(edges) is quadratic)


def _wire(edges):
    """One wire of ``edges`` (in order, end to start).  OCC's MakeWire searches all the
    wire's vertices for each edge added: 10,000 edges take 4.6 s, 60,000 minutes.  Above
    ``FAST_WIRE`` edges they are joined by proximity instead (ShapeAnalysis, 0.4 s for
    30,000); an open chain keeps its order, a closed one may start at another vertex."""
    if len(edges) > FAST_WIRE:
        wires = Part.Compound(edges).connectEdgesToWires(False, 1e-7).Wires
        if len(wires) == 1 and len(wires[0].Edges) == len(edges):
            return wires[0]
    return Part.Wire(edges)


def arc_spline_wire(table, placement):
    """Wire of exact lines and arcs drawn in ``placement``'s XY: one edge per row of an
    ``ArcSpline``'s segment table (``spline.segments(max_sweep=None)``: the line-or-arc
    rule every export uses)."""
    normal = placement.Rotation.multVec(V(0, 0, 1))
    edges = []
    for p0, p1, c, r, sweep in zip(table.start, table.end, table.centre, table.radius.tolist(), table.sweep.tolist()):
        start = from_plane(p0, placement)
        if sweep == 0.0:
            edges.append(Part.LineSegment(start, from_plane(p1, placement)).toShape())
        else:
            edges.append(_arc(from_plane(c, placement), normal if sweep > 0 else -normal, r, start, abs(sweep)))
    return _wire(edges)


def helix_spline_wire(helix):
    """Wire of a ``HelixSpline``'s edge plan (``HelixSpline.edges``, as the OCP adapter
    builds it): lines, circles, helices as 2D lines on their cylinders, long segments
    cut."""
    from geomspline.core.edgeplan import CIRCLE, LINE

    plan = helix.edges()
    edges = []
    for j in range(len(plan.length)):
        p0, length = _vec(plan.points[j]), float(plan.length[j])
        du, dv = float(plan.du[j]), float(plan.dv[j])
        if plan.kind[j] == LINE:
            edges.append(Part.LineSegment(p0, _vec(plan.points[j + 1])).toShape())
        elif plan.kind[j] == CIRCLE:
            sense = plan.axis[j] if du > 0 else -plan.axis[j]
            edges.append(_arc(_vec(plan.centre[j]), _vec(sense), float(plan.radius[j]), p0, abs(du) * length))
        else:
            cylinder = Part.Cylinder()
            cylinder.Radius = float(plan.radius[j])
            cylinder.Axis = _vec(plan.axis[j])
            cylinder.Center = _vec(plan.centre[j])
            u0, v0 = cylinder.parameter(p0)
            line = Part.Geom2d.Line2dSegment(FreeCAD.Base.Vector2d(u0, v0),
                                             FreeCAD.Base.Vector2d(u0 + du * length, v0 + dv * length))
            edges.append(line.toShape(cylinder))
    return _wire(edges)


def spring_solid(spring):
    """Solid of a ``geomspline.springs.Spring``: a circle of the wire diameter swept along
    its centreline, ground flat at z = 0 and z = free length when the ends are ground
    (``_ground``).  ``makePipe``, not ``makePipeShell``: FreeCAD 0.20's common of the
    latter's tube with the slab was empty once D/d >= 15 (a circle gives the same tube
    with any trihedron).  A left-handed spring is the mirror image of the right-handed
    one: FreeCAD 0.20 left material below z = 0 when it ground a left-handed tube."""
    from geomspline.core.edgeplan import edge_turns
    from geomspline.springs import ground_ends, mirrored

    left, ground = spring.handedness == "left", spring.ends == "closed_ground"
    helix = mirrored(spring.centerline) if left else spring.centerline
    radius = 0.5 * spring.wire_diameter
    if ground:  # one edge a segment (the wire's cuts made here), the end coils in halves
        helix, low, high = ground_ends(helix, radius, spring.free_length, edge_turns(helix))
    else:
        helix = helix.subdivided(edge_turns(helix))
    circle = Part.Wire(Part.makeCircle(radius, _vec(helix.start_points[0]), _vec(helix.frames[0][0])))
    solid = helix_spline_wire(helix).makePipe(Part.Face(circle))
    if ground:
        solid = _ground(solid, helix, low, high, spring.free_length)
    solids = solid.Solids
    if len(solids) != 1 or not solids[0].isValid():
        raise ValueError(f"FreeCAD could not build the spring's solid ({len(solids)} solids)")
    return solids[0].mirror(V(0, 0, 0), V(0, 1, 0)) if left else solids[0]


def _outward(face, direction):
    """``face`` (planar) oriented with its normal along ``direction``."""
    face.Orientation = "Forward" if face.Surface.Axis.dot(direction) > 0 else "Reversed"
    return face


def _ground(tube, helix, low, high, height):
    """``tube`` (one face a segment of ``helix`` between its two caps) between z = 0 and
    ``height``, which only segments 0..low-1 and high.. reach: those faces closed by a cap
    on the tube's cross-section, cut by the slab, and put in their place in the tube (the
    construction of ``geomspline.cad.occ_spring``; a common of the whole tube took
    0.4-0.6 s, and ``Part.Solid(Part.Shell(faces))`` checks and orients in 0.1 s what
    ``replaceShape`` does in 2 ms).  The pipe's faces come in spine order; a tube that
    does not share its section edges face to face is ground whole instead."""
    faces = tube.Faces
    reach = 2.0 * float(np.max(np.hypot(*helix.start_points[:, :2].T)))
    slab = Part.makeBox(2 * reach, 2 * reach, height, V(-reach, -reach, 0))
    sections = [[e for e in a.Edges if any(e.isSame(b) for b in c.Edges)] for a, c in zip(faces, faces[1:])]
    if len(faces) != len(helix) + 2 or any(len(s) != 1 for s in sections) or low > high:
        return tube.common(slab)

    def cut(piece, cap):
        kept = []
        for face in Part.Solid(Part.Shell(piece)).common(slab).Faces:
            if cap.isSame(face):
                continue
            if isinstance(face.Surface, Part.Plane) and abs(face.Surface.Axis.z) > 1 - 1e-12:
                face = _outward(face, V(0, 0, 1 if face.Surface.Position.z > 0.5 * height else -1))
            kept.append(face)
        return Part.Compound(kept)

    bottom_cap = _outward(Part.Face(Part.Wire(sections[low][0])), _vec(helix.frames[low][0]))
    top_cap = _outward(Part.Face(Part.Wire(sections[high][0])), -_vec(helix.frames[high][0]))
    bottom = cut(faces[:low + 1] + [bottom_cap], bottom_cap)
    top = cut([top_cap] + faces[high + 1:], top_cap)
    ground = tube.replaceShape([(faces[0], bottom), (faces[-1], top)])  # the caps by the cut pieces
    return ground.removeShape(faces[1:low + 1] + faces[high + 1:-1])


def _comb_samples(edge, samples):
    """Points and curvature vectors (towards the centre, length k) along an edge."""
    out = []
    for u in np.linspace(edge.FirstParameter, edge.LastParameter, samples + 1):
        p = edge.valueAt(float(u))
        try:
            k = edge.curvatureAt(float(u))
            normal = edge.normalAt(float(u)) if k > 1e-12 else V()
        except Part.OCCError:             # lines have no normal
            k, normal = 0.0, V()
        kv = normal * k
        out.append((p.x, p.y, p.z, kv.x, kv.y, kv.z))
    return out


class CombSamples(NamedTuple):
    """What a curvature comb is drawn from: ``points`` and curvature vectors ``k``
    (towards the centre, length k), arrays (edges, samples + 1, 3), and the shape's
    bounding-box ``diagonal``.  Sampling is the OCC work (three calls a point); a comb of
    an unchanged shape at another scale reuses it."""

    points: np.ndarray
    k: np.ndarray
    diagonal: float


def comb_samples(shape, samples):
    """``CombSamples`` of ``shape``'s edges, ``samples`` + 1 points each."""
    rows = np.array([_comb_samples(e, samples) for e in shape.Edges], float).reshape(-1, samples + 1, 6)
    if not len(rows):
        raise ValueError("the source has no edges")
    return CombSamples(rows[..., :3], rows[..., 3:], float(shape.BoundBox.DiagonalLength))


def comb_lines(sampled, scale=0.0, cap=None):
    """The curvature comb of ``CombSamples`` as point pairs, drawn from the samples
    themselves (no OCC edges: a tooth may be far shorter than OCC's precision).

    Per edge: a tooth (outward, length k*scale, at most ``cap``) at each sample where the
    curvature is not 0, and the envelope of the tips.  ``scale`` <= 0 picks one that makes
    the longest tooth a fifth of the shape's bounding-box diagonal.  Returns (teeth (m, 2, 3),
    envelope lines (q, 2, 3), largest curvature, scale).
    """
    p, kv = sampled.points, sampled.k
    k = np.linalg.norm(kv, axis=-1)
    k_max = float(k.max())
    if scale <= 0:
        scale = 0.2 * sampled.diagonal / k_max if k_max > 0 else 1.0
    length = k * scale if cap is None else np.minimum(k * scale, cap)
    tips = p - kv * np.divide(length, k, out=np.zeros_like(k), where=k > 0)[..., None]
    teeth = np.stack([p[k > 0], tips[k > 0]], axis=1)
    envelope = np.stack([tips[:, :-1], tips[:, 1:]], axis=2).reshape(-1, 2, 3)
    return teeth, envelope, k_max, scale


CONFUSION = 1e-7   # OCC's Precision::Confusion (mm): no edge is shorter


def curvature_comb(shape, samples, scale=0.0):
    """Compound of comb teeth (outward, length k*scale) and the envelope of their tips
    (``comb_lines``; teeth shorter than OCC's precision are left out).  Returns
    (compound, largest curvature)."""
    teeth, envelope, k_max, _ = comb_lines(comb_samples(shape, samples), scale)
    pairs = np.concatenate([teeth, envelope])
    pairs = pairs[np.linalg.norm(pairs[:, 1] - pairs[:, 0], axis=1) > CONFUSION]
    return Part.makeCompound([Part.LineSegment(_vec(a), _vec(b)).toShape() for a, b in pairs]), k_max


def bspline_function_face(tx, ty, coefficients, degree=3):
    """Face of the B-spline function z(x, y) with full knot vectors ``tx``, ``ty`` and
    FITPACK-layout ``coefficients``: poles at the Greville abscissae, (u, v) = (x, y)."""
    from geomspline.cad.occ import greville

    c = np.asarray(coefficients, float)
    gx, gy = greville(tx, degree), greville(ty, degree)
    poles = [[V(float(x), float(y), float(z)) for y, z in zip(gy, row)] for x, row in zip(gx, c)]
    (uk, um), (vk, vm) = (np.unique(np.asarray(t, float), return_counts=True) for t in (tx, ty))
    surface = Part.BSplineSurface()
    surface.buildFromPolesMultsKnots(poles, [int(m) for m in um], [int(m) for m in vm], uk.tolist(), vk.tolist(),
                                     False, False, degree, degree)
    return Part.Face(surface)
