"""CadQuery plugin: ``cq.Workplane`` methods for geomspline curves and surfaces.

Importing this module registers ``biarcSpline``, ``fairedSpline``, ``arcApproximation``,
``helixSpline``, ``compressionSpring`` and ``thinPlateSurface`` on ``cq.Workplane`` (by calling
:func:`register`).  Points and shapes are in workplane coordinates; a closed arc
spline is queued as a pending wire, so ``.extrude()`` works on it.
"""

from ..app.options import option
from . import occ, occ_spring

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


def biarcSpline(self, points, start_tangent=None, end_tangent=None, *, closed=False, lam=option("biarc", "lam").default,
                forConstruction=False):
    """Biarc spline through planar points with optimal tangents (§6.1): a wire of lines and arcs.

    Parameters
    ----------
    points : (n, 2) array_like
        Points in workplane coordinates.
    start_tangent, end_tangent : (2,) array_like, optional
    closed : bool, keyword-only
    lam : float, keyword-only
        Weight of the tangent smoothness in (6.1.3).
    forConstruction : bool, keyword-only

    Returns
    -------
    cadquery.Workplane
        With the wire on the stack (a pending wire too, when closed).
    """
    from ..biarc import biarc_interpolate

    spline = biarc_interpolate(points, start_tangent, end_tangent, closed=closed, lam=lam)
    return _arc_spline(self, spline, forConstruction)


def fairedSpline(self, points, tol, *, closed=False, forConstruction=False, **options):
    """Biarc spline through the points faired within ``tol`` (§6.2).

    Parameters
    ----------
    points : (n, 2) array_like
    tol : float
        Largest distance a point may move.
    closed, forConstruction : bool, keyword-only
    **options
        Keyword options of :func:`geomspline.fairing.fair_points`.

    Returns
    -------
    cadquery.Workplane
    """
    from ..fairing import fair_points

    return _arc_spline(self, fair_points(points, tol, closed=closed, **options).spline, forConstruction)


def arcApproximation(self, points, tol, *, closed=False, forConstruction=False, **options):
    """Fewest lines and arcs within ``tol`` of the points (a certified G1 arc spline).

    Parameters
    ----------
    points : (n, 2) array_like
    tol : float
    closed, forConstruction : bool, keyword-only
    **options
        Keyword options of :func:`geomspline.approximate.approximate_arcs`.

    Returns
    -------
    cadquery.Workplane
    """
    from ..approximate import approximate_arcs

    return _arc_spline(self, approximate_arcs(points, tol, closed=closed, **options), forConstruction)


def helixSpline(self, helix):
    """Wire of a HelixSpline (exact helices, circles, lines); a path for ``sweep(isFrenet=True)``.

    Parameters
    ----------
    helix : HelixSpline

    Returns
    -------
    cadquery.Workplane
    """
    return self.newObject([_place(self, occ.helix_spline_wire(helix), "Wire")])


def compressionSpring(self, mean_diameter, wire_diameter, free_length, active_coils, *, combine=True, **options):
    """Helical compression spring (``geomspline.springs.compression_spring``): a circle of
    the wire diameter swept along its G2 helix-spline centreline, axis along the
    workplane normal from each point on the stack (the workplane origin if none), ground
    ends planar at 0 and free_length along it.

    Parameters
    ----------
    mean_diameter, wire_diameter, free_length, active_coils : float
        D, d (< D), L0 (mm) and n_a.
    combine : bool or str, keyword-only
        As for CadQuery's solids: fuse with the solid on the stack (True), "cut", or not (False).
    **options
        Keywords of :func:`geomspline.springs.compression_spring` (ends, dead_coils, pitch,
        handedness, shear_modulus, density, transition, tol).

    Returns
    -------
    cadquery.Workplane
        With the solid(s) on the stack, each with ``.spring`` (the ``Spring``: rate,
        centreline, the spring maker's numbers) unless combined.
    """
    import cadquery as cq

    from ..springs import compression_spring

    spring = compression_spring(mean_diameter, wire_diameter, free_length, active_coils, **options)
    solid = cq.Solid(occ_spring.spring_solid(spring))

    def placed(location):
        out = solid.moved(location)
        out.spring = spring
        return out

    return self.eachpoint(placed, True, combine, clean=bool(combine))  # cleaning would drop .spring


def thinPlateSurface(self, interpolator, bounds, *, shape=(option("surface", "grid").default,) * 2,
                     tol=option("surface", "tol").default, max_knots=1025):
    """Face of an adaptive least-squares B-spline surface z = F(x, y) within ``tol`` of
    ``interpolator`` over ``bounds``.

    Parameters
    ----------
    interpolator : callable
        (q, 2) -> (q,), e.g. :class:`geomspline.scattered.ThinPlateSpline`.
    bounds : (xmin, xmax, ymin, ymax)
    shape, tol, max_knots : keyword-only
        As for :func:`geomspline.cad.build123d.thin_plate_surface`.

    Returns
    -------
    cadquery.Workplane
        With the face (``.deviation``: the achieved error) on the stack.
    """
    fit = occ.interpolator_fit(interpolator, bounds, shape, tol, max_knots)
    topo = occ.fit_face(fit)
    face = _place(self, topo, "Face")
    face.deviation = fit.deviation
    return self.newObject([face])


def register():
    """Attach the plugin methods to ``cq.Workplane`` (idempotent)."""
    import cadquery as cq

    for method in (biarcSpline, fairedSpline, arcApproximation, helixSpline, compressionSpring, thinPlateSurface):
        setattr(cq.Workplane, method.__name__, method)


register()
