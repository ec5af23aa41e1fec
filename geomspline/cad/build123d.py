"""build123d helpers: exact arc/line wires, helical wires and sweeps, B-spline surfaces.

Functions return build123d ``Wire`` / ``Solid`` / ``Face``.  The line objects
``BiarcSpline``, ``FairedArcSpline`` and ``ArcApproximation`` are ``BaseLineObject``
subclasses defined in :mod:`geomspline.cad.build123d_objects` and reachable here: use
them inside ``with BuildLine():`` or in algebra mode.  build123d is imported on first
use, not when this module is imported.
"""

from typing import TYPE_CHECKING

import numpy as np

from . import occ

__all__ = [
    "arc_spline_wire",
    "helix_spline_wire",
    "sweep_helix_spline",
    "thin_plate_surface",
    "helix_spline_shape",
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


def helix_spline_shape(helix, wire_radius=None):
    """The CAD shape of a HelixSpline: a swept wire or the bare helical wire.

    Parameters
    ----------
    helix : HelixSpline
        The spline.
    wire_radius : float, optional
        Radius of a circle swept along it (a spring); without it the helical wire.

    Returns
    -------
    Solid or Wire
        :func:`sweep_helix_spline` of a circle of ``wire_radius``, else
        :func:`helix_spline_wire`.
    """
    return sweep_helix_spline(helix, float(wire_radius)) if wire_radius else helix_spline_wire(helix)


_OBJECTS = ("BiarcSpline", "FairedArcSpline", "ArcApproximation")

if TYPE_CHECKING:  # IDEs and type checkers see the classes; at run time they load on use
    from .build123d_objects import ArcApproximation, BiarcSpline, FairedArcSpline  # noqa: F401


def __getattr__(name):
    """The line objects of :mod:`geomspline.cad.build123d_objects` (which import
    build123d), loaded on first access."""
    if name in _OBJECTS:
        from . import build123d_objects

        return getattr(build123d_objects, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_OBJECTS))
