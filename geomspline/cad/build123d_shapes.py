"""build123d shapes of geomspline: exact arc/line wires, helical wires and sweeps,
B-spline surfaces, each a build123d ``Wire`` / ``Solid`` / ``Face`` around the OCP
construction of :mod:`geomspline.cad.occ`.  Reached through :mod:`geomspline.cad.build123d`;
build123d is imported on first use, not when this module is imported.
"""

import numpy as np

from ..app.options import option
from . import occ

__all__ = ["arc_spline_wire", "helix_spline_wire", "sweep_helix_spline", "thin_plate_surface", "helix_spline_shape"]


def arc_spline_wire(spline):
    """``Wire`` of an ArcSpline in the XY plane; every edge a LINE or a CIRCLE.

    Parameters
    ----------
    spline : ArcSpline

    Returns
    -------
    build123d.Wire
        One edge per segment, closed when the spline is.

    Raises
    ------
    ValueError
        Naming a segment OCCT cannot build.

    Examples
    --------
    >>> from geomspline import biarc_interpolate
    >>> spline = biarc_interpolate([[0, 0], [10, 5], [20, 0]])
    >>> wire = arc_spline_wire(spline)
    >>> [e.geom_type.name for e in wire.edges()], round(wire.length, 6) == round(spline.total_length, 6)
    (['CIRCLE', 'CIRCLE', 'CIRCLE', 'CIRCLE'], True)
    """
    from build123d import Wire

    return Wire(occ.arc_spline_wire(spline))


def helix_spline_wire(helix):
    """``Wire`` of a HelixSpline: helices on cylinders, circles (tau = 0), lines (k = 0).

    Parameters
    ----------
    helix : HelixSpline

    Returns
    -------
    build123d.Wire

    Examples
    --------
    >>> from geomspline.helix import helix_spline
    >>> wire = helix_spline_wire(helix_spline([0, 10], [0.5], [0.2]))
    >>> len(wire.edges()), round(wire.length, 9)
    (1, 10.0)
    """
    from build123d import Wire

    return Wire(occ.helix_spline_wire(helix))


def sweep_helix_spline(helix, profile):
    """``Solid`` swept along a HelixSpline with a Frenet frame (a spring or a pipe).

    Parameters
    ----------
    helix : HelixSpline
        The spine.
    profile : float or Face or Sketch or Wire
        A radius (a circle), or a face / sketch / closed wire drawn on the XY plane; it is
        carried to the start of the spline with x -> N, y -> B, z -> T.

    Returns
    -------
    build123d.Solid

    Raises
    ------
    ValueError
        For a radius that is not > 0, or a profile so large that the sweep would
        self-intersect (radius above 1/k).

    Examples
    --------
    >>> import math
    >>> from geomspline.helix import helix_spline
    >>> spring = sweep_helix_spline(helix_spline([0, 10], [0.5], [0.2]), 0.2)
    >>> spring.is_valid, math.isclose(spring.volume, math.pi * 0.2**2 * 10, rel_tol=1e-3)
    (True, True)
    """
    from build123d import Solid

    if np.ndim(profile) == 0 and not hasattr(profile, "wrapped"):
        return Solid(occ.sweep_helix_spline(helix, occ.circle_wire(profile)))
    return Solid(occ.sweep_helix_spline(helix, occ.topods(profile)))


def thin_plate_surface(interpolator, bounds, *, shape=(option("surface", "grid").default,) * 2,
                       tol=option("surface", "tol").default, max_knots=1025, progress=None):
    """``Face`` of a B-spline surface z = F(x, y) within ``tol`` of ``interpolator``.

    Parameters
    ----------
    interpolator : callable
        Maps (q, 2) -> (q,): ``ThinPlateSpline``, ``PartitionOfUnityTPS``,
        ``ShepardInterpolator``, scipy's ``RBFInterpolator``.  Its data sites
        (``interpolator.xy``), if it has them, are among the points checked.
    bounds : (xmin, xmax, ymin, ymax)
        The face's domain.
    shape : (ny, nx), keyword-only
        The first grid of samples.
    tol : float, keyword-only
        Largest deviation from ``interpolator``.
    max_knots : int, keyword-only
        Most knot lines per side.
    progress : callable, optional, keyword-only
        ``progress(round, (nx, ny), deviation)`` after each refinement round.

    Returns
    -------
    build123d.Face
        Carrying ``.deviation`` (the achieved maximum error) and ``.surface_fit``
        (:class:`geomspline.scattered.SurfaceFit`).

    Raises
    ------
    ValueError
        For bad bounds, or ``tol`` not reached (``SurfaceToleranceError``: in bounded time
        the fit stops, naming the deviation reached, see
        :func:`geomspline.scattered.fit_bspline_surface`).

    Notes
    -----
    An adaptive least-squares bicubic B-spline with knots refined where the error is
    (:func:`geomspline.scattered.fit_bspline_surface`), checked between the samples too:
    the surfaces of Wang & Wang, Computational Geometry, §6.5, as CAD faces.

    Examples
    --------
    >>> import numpy as np
    >>> from geomspline.scattered import ThinPlateSpline, franke
    >>> xy = np.random.default_rng(1).random((200, 2))
    >>> face = thin_plate_surface(ThinPlateSpline(xy, franke(xy)), (0, 1, 0, 1), tol=1e-3)
    >>> type(face).__name__, face.deviation <= 1e-3
    ('Face', True)
    """
    from build123d import Face

    fit = occ.interpolator_fit(interpolator, bounds, shape, tol, max_knots, progress)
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
    build123d.Solid or build123d.Wire
        :func:`sweep_helix_spline` of a circle of ``wire_radius``, else
        :func:`helix_spline_wire`.

    Examples
    --------
    >>> from geomspline.helix import helix_spline
    >>> h = helix_spline([0, 10], [0.5], [0.2])
    >>> type(helix_spline_shape(h)).__name__, type(helix_spline_shape(h, 0.2)).__name__
    ('Wire', 'Solid')
    """
    from build123d import Solid, Wire

    return (Solid if wire_radius else Wire)(occ.helix_spline_shape(helix, wire_radius))
