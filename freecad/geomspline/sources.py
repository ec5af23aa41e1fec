"""Points from linked FreeCAD objects, and the plane a planar spline lives in.

A source is the value of an ``App::PropertyLinkSubList``: ``[(obj, subnames), ...]``.
Named vertices give those vertices in the order given; an object without
subnames gives all its points: a points cloud (``Points::Feature``), the
``Points`` of a Draft wire / B-spline, or the ordered vertices of a single wire
(a sketch).
"""

import FreeCAD
import numpy as np

__all__ = ["source_points", "edge_end", "plane_of", "to_plane", "from_plane"]


def _vectors(points):
    return np.array([[p.x, p.y, p.z] for p in points], dtype=float).reshape(-1, 3)


def _object_points(obj):
    """(n, 3) points of a whole object and whether they form a closed curve."""
    cloud = getattr(obj, "Points", None)
    if hasattr(cloud, "Points"):                       # Points::Feature
        return _vectors(cloud.Points), False
    if isinstance(cloud, (list, tuple)) and cloud:     # Draft Wire / BSpline
        pl = obj.Placement
        return _vectors([pl.multVec(v) for v in cloud]), bool(getattr(obj, "Closed", False))
    shape = getattr(obj, "Shape", None)
    if shape is None or shape.isNull():
        raise ValueError(f"{obj.Label} has no points or shape")
    if not shape.Edges:
        return _vectors([v.Point for v in shape.Vertexes]), False
    if len(shape.Wires) != 1 or len(shape.Wires[0].Edges) != len(shape.Edges):
        raise ValueError(f"{obj.Label} has {len(shape.Wires)} separate wires; "
                         "select one chain of edges or its vertices")
    wire = shape.Wires[0]
    return _vectors([v.Point for v in wire.OrderedVertexes]), bool(wire.isClosed())


def source_points(links, *, label="source"):
    """(n, 3) points of a link-sub list and whether they form a closed curve."""
    if not links:
        raise ValueError(f"no {label} set: link a sketch, Draft wire, points object or vertices")
    chunks, closed = [], False
    for obj, subs in links:
        subs = [s for s in subs if s]
        if not subs:
            pts, closed = _object_points(obj)
            chunks.append(pts)
            continue
        for sub in subs:
            if not sub.startswith("Vertex"):
                raise ValueError(f"{obj.Label}.{sub} is not a vertex")
            chunks.append(_vectors([obj.Shape.getElement(sub).Point]))
    if len(links) > 1:
        closed = False
    pts = np.vstack(chunks)
    if not np.isfinite(pts).all():
        raise ValueError(f"{label} has non-finite coordinates (NaN or inf)")
    return pts, closed


def edge_end(obj, sub, end):
    """Point and unit tangent at an edge end, the tangent pointing along the edge.

    ``end`` is "Start" or "End"; the tangent always points in the direction of
    increasing edge parameter.
    """
    if not sub.startswith("Edge"):
        raise ValueError(f"{obj.Label}.{sub} is not an edge")
    edge = obj.Shape.getElement(sub)
    u = edge.FirstParameter if end == "Start" else edge.LastParameter
    p, t = edge.valueAt(u), edge.tangentAt(u)
    return np.array([p.x, p.y, p.z]), np.array([t.x, t.y, t.z]) / t.Length


def plane_of(links, points):
    """Placement whose XY plane holds the points (local z within rounding).

    A sketch or Draft 2D object gives its own placement; otherwise the XY plane at
    the points' height when they are level, else the least-squares plane.
    """
    if len(links) == 1 and not [s for s in links[0][1] if s]:
        obj = links[0][0]
        if obj.isDerivedFrom("Part::Part2DObject"):
            return obj.Placement
    centre = points.mean(axis=0)
    spread = points - centre
    if np.ptp(points[:, 2]) <= 1e-9 * max(np.ptp(points, axis=0).max(), 1.0):
        return FreeCAD.Placement(FreeCAD.Vector(0, 0, centre[2]), FreeCAD.Rotation())
    _, _, vt = np.linalg.svd(spread, full_matrices=False)
    u, v = vt[0], vt[1]
    n = np.cross(u, v)
    m = FreeCAD.Matrix(u[0], v[0], n[0], centre[0],
                       u[1], v[1], n[1], centre[1],
                       u[2], v[2], n[2], centre[2],
                       0, 0, 0, 1)
    return FreeCAD.Placement(m)


def to_plane(points, placement, *, label="points"):
    """(n, 2) coordinates in the placement's XY plane; ValueError if not coplanar."""
    inv = placement.inverse()
    local = _vectors([inv.multVec(FreeCAD.Vector(*p)) for p in points])
    extent = max(float(np.ptp(local[:, :2], axis=0).max()), 1e-12)
    off = float(np.abs(local[:, 2]).max())
    if off > 1e-6 * extent + 1e-9:
        raise ValueError(f"{label} are not coplanar (up to {off:.3g} mm from their plane)")
    return local[:, :2]


def from_plane(xy, placement):
    """FreeCAD vector of a 2D point of the placement's XY plane."""
    return placement.multVec(FreeCAD.Vector(float(xy[0]), float(xy[1]), 0.0))
