"""build123d helpers: exact arc/line wires, helical wires and sweeps, B-spline surfaces.

Functions return build123d ``Wire`` / ``Solid`` / ``Face``.  The builder objects
``BiarcSpline``, ``FairedArcSpline`` and ``ArcApproximation`` are ``BaseLineObject``
subclasses: use them inside ``with BuildLine():`` or in algebra mode.  build123d is
imported on first use, not when this module is imported.
"""

from functools import cache

import numpy as np

from ..options import option
from . import occ

__all__ = [
    "arc_spline_wire",
    "helix_spline_wire",
    "sweep_helix_spline",
    "thin_plate_surface",
    "BiarcSpline",
    "FairedArcSpline",
    "ArcApproximation",
]


def arc_spline_wire(spline):
    """``Wire`` of an ArcSpline in the XY plane; every edge a LINE or a CIRCLE."""
    from build123d import Wire

    return Wire(occ.arc_spline_wire(spline))


def helix_spline_wire(helix):
    """``Wire`` of a HelixSpline: helices on cylinders, circles (tau = 0), lines (k = 0)."""
    from build123d import Wire

    return Wire(occ.helix_spline_wire(helix))


def sweep_helix_spline(helix, profile):
    """``Solid`` swept along a HelixSpline with a Frenet frame (a spring or a pipe).

    ``profile`` is a radius (a circle) or a ``Face`` / ``Sketch`` / closed ``Wire`` drawn
    on the XY plane; it is carried to the start of the spline with x -> N, y -> B, z -> T.
    """
    from build123d import Solid, Wire

    if np.ndim(profile) == 0 and not hasattr(profile, "wrapped"):
        radius = float(profile)
        if not radius > 0:
            raise ValueError(f"profile radius must be > 0, got {profile!r}")
        profile = Wire.make_circle(radius)
    return Solid(occ.sweep_helix_spline(helix, occ.topods(profile)))


def thin_plate_surface(interpolator, bounds, *, shape=(33, 33), tol=1e-3, max_knots=1025):
    """``Face`` of a B-spline surface z = F(x, y) within ``tol`` of ``interpolator``.

    ``interpolator`` maps (q, 2) -> (q,) (``ThinPlateSpline``, ``PartitionOfUnityTPS``,
    ``ShepardInterpolator``, scipy's ``RBFInterpolator``); ``bounds`` = (xmin, xmax, ymin,
    ymax).  An adaptive least-squares bicubic B-spline (knots refined where the error is,
    ``geomspline.scattered.fit_bspline_surface``) of the data sites (``interpolator.xy``)
    and a ``shape`` = (ny, nx) grid of samples, checked between them; ``max_knots`` caps
    the knot lines per side.  The face carries ``.deviation`` (the achieved maximum
    error) and ``.surface_fit``.
    """
    from build123d import Face

    fit = occ.interpolator_fit(interpolator, bounds, shape, tol, max_knots)
    topo = occ.fit_face(fit)
    face = Face(topo)
    face.deviation, face.surface_fit = fit.deviation, fit
    return face


@cache
def _builders():
    from build123d import BaseLineObject, Mode

    def init(obj, spline, mode):
        BaseLineObject.__init__(obj, arc_spline_wire(spline), mode=mode)
        obj.spline = spline

    class BiarcSpline(BaseLineObject):
        """Biarc spline through planar points (optimal tangents, seed 6.1).

        ``.spline`` holds the ArcSpline.
        """

        def __init__(self, points, start_tangent=None, end_tangent=None, *, closed=False,
                     lam=option("biarc", "lam").default, mode=Mode.ADD):
            from ..biarc import biarc_interpolate

            init(self, biarc_interpolate(points, start_tangent, end_tangent, closed=closed, lam=lam), mode)

    class FairedArcSpline(BaseLineObject):
        """Biarc spline through the points faired within ``tol`` (seed 6.2).

        Keyword options go to ``geomspline.fairing.fair_points``; ``.fairing`` holds its result.
        """

        def __init__(self, points, tol, *, closed=False, mode=Mode.ADD, **options):
            from ..fairing import fair_points

            result = fair_points(points, tol, closed=closed, **options)
            init(self, result.spline, mode)
            self.fairing = result

    class ArcApproximation(BaseLineObject):
        """Fewest-arcs G1 arc spline within ``tol`` of the points.

        Keyword options go to ``geomspline.approximate.approximate_arcs``.
        """

        def __init__(self, points, tol, *, closed=False, mode=Mode.ADD, **options):
            from ..approximate import approximate_arcs

            init(self, approximate_arcs(points, tol, closed=closed, **options), mode)

    for cls in (BiarcSpline, FairedArcSpline, ArcApproximation):
        cls.__module__ = __name__
    return {cls.__name__: cls for cls in (BiarcSpline, FairedArcSpline, ArcApproximation)}


def __getattr__(name):
    """Create the builder classes (which subclass build123d's) on first access."""
    if name in ("BiarcSpline", "FairedArcSpline", "ArcApproximation"):
        return _builders()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
