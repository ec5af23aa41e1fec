"""CadQuery plugin: ``cq.Workplane`` methods for geomspline curves and surfaces.

Importing this module registers ``biarcSpline``, ``fairedSpline``, ``arcApproximation``,
``helixSpline`` and ``thinPlateSurface`` on ``cq.Workplane`` (by calling
:func:`register`).  Points and shapes are in workplane coordinates; a closed arc
spline is queued as a pending wire, so ``.extrude()`` works on it.
"""

from . import occ

__all__ = ["register"]


def _place(workplane, topods_shape, kind):
    import cadquery as cq

    return getattr(cq, kind)(topods_shape).moved(workplane.plane.location)


def _arc_spline(workplane, spline, forConstruction):
    wire = _place(workplane, occ.arc_spline_wire(spline), "Wire")
    wire.forConstruction = forConstruction
    if spline.closed and not forConstruction:
        workplane._addPendingWire(wire)
    return workplane.newObject([wire])


def biarcSpline(self, points, start_tangent=None, end_tangent=None, *, closed=False, lam=1.5,
                forConstruction=False):
    """Biarc spline through planar points (optimal tangents): a wire of lines and arcs."""
    from ..biarc import biarc_interpolate

    spline = biarc_interpolate(points, start_tangent, end_tangent, closed=closed, lam=lam)
    return _arc_spline(self, spline, forConstruction)


def fairedSpline(self, points, tol, *, closed=False, forConstruction=False, **options):
    """Biarc spline through the points faired within ``tol`` (options: ``fair_points``)."""
    from ..fairing import fair_points

    return _arc_spline(self, fair_points(points, tol, closed=closed, **options).spline, forConstruction)


def arcApproximation(self, points, tol, *, closed=False, forConstruction=False, **options):
    """Fewest-arcs G1 arc spline within ``tol`` (options: ``approximate_arcs``)."""
    from ..approximate import approximate_arcs

    return _arc_spline(self, approximate_arcs(points, tol, closed=closed, **options), forConstruction)


def helixSpline(self, helix):
    """Wire of a HelixSpline (exact helices, circles, lines); a path for ``sweep(isFrenet=True)``."""
    return self.newObject([_place(self, occ.helix_spline_wire(helix), "Wire")])


def thinPlateSurface(self, interpolator, bounds, *, shape=(33, 33), tol=1e-3, max_knots=1025):
    """Face of an adaptive least-squares B-spline surface z = F(x, y) within ``tol`` of
    ``interpolator`` over ``bounds`` (``.deviation`` on the face: the achieved error)."""
    fit = occ.interpolator_fit(interpolator, bounds, shape, tol, max_knots)
    topo = occ.fit_face(fit)
    face = _place(self, topo, "Face")
    face.deviation = fit.deviation
    return self.newObject([face])


def register():
    """Attach the plugin methods to ``cq.Workplane`` (idempotent)."""
    import cadquery as cq

    for method in (biarcSpline, fairedSpline, arcApproximation, helixSpline, thinPlateSurface):
        setattr(cq.Workplane, method.__name__, method)


register()
