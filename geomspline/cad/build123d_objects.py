"""build123d line objects of geomspline: ``BiarcSpline``, ``FairedArcSpline``,
``ArcApproximation``.

Each is a ``BaseLineObject`` whose curve is the exact LINE/CIRCLE wire of an ArcSpline
(:func:`geomspline.cad.build123d.arc_spline_wire`); use it inside ``with BuildLine():``
or in algebra mode.  This module imports build123d at its top: it is loaded on first
use of the names through :mod:`geomspline.cad.build123d`, never by ``import geomspline``.
"""

from __future__ import annotations

from build123d import BaseLineObject, Mode

from ..options import option
from .build123d import arc_spline_wire

__all__ = ["BiarcSpline", "FairedArcSpline", "ArcApproximation"]


class _ArcSplineObject(BaseLineObject):
    """A line object made of an ArcSpline; ``.spline`` holds it."""

    def _build(self, spline, mode):
        BaseLineObject.__init__(self, arc_spline_wire(spline), mode=mode)
        self.spline = spline


class BiarcSpline(_ArcSplineObject):
    """Line Object: BiarcSpline

    Biarc spline through planar points with optimal tangents (Wang & Wang,
    Computational Geometry, §6.1, (6.1.4)-(6.1.7)): every edge a LINE or a CIRCLE,
    tangent-continuous.

    Args:
        points (ArrayLike): (n, 2) points in the XY plane, n >= 2 (3 when closed)
        start_tangent (ArrayLike, optional): 2-vector tangent at the first point.
            Defaults to None (from the circle through the first three points)
        end_tangent (ArrayLike, optional): 2-vector tangent at the last point.
            Defaults to None
        closed (bool, optional): a closed curve through the points. Defaults to False
        lam (float, optional): weight of the tangent smoothness in (6.1.3).
            Defaults to 1.5
        mode (Mode, optional): combination mode. Defaults to Mode.ADD

    Attributes:
        spline (ArcSpline): the arc spline the wire draws

    Raises:
        ValueError: bad points or tangents (see ``geomspline.biarc_interpolate``)
    """

    def __init__(self, points, start_tangent=None, end_tangent=None, *, closed: bool = False,
                 lam: float = option("biarc", "lam").default, mode: Mode = Mode.ADD):
        from ..biarc import biarc_interpolate

        self._build(biarc_interpolate(points, start_tangent, end_tangent, closed=closed, lam=lam), mode)


class FairedArcSpline(_ArcSplineObject):
    """Line Object: FairedArcSpline

    Biarc spline through the points faired within a tolerance (Wang & Wang,
    Computational Geometry, §6.2): inflections removed, curvature evened out, no point
    moved by more than ``tol``.

    Args:
        points (ArrayLike): (n, 2) measured points in the XY plane
        tol (float): largest distance a point may move, > 0
        closed (bool, optional): the points form a closed curve. Defaults to False
        mode (Mode, optional): combination mode. Defaults to Mode.ADD
        **options: keyword options of ``geomspline.fairing.fair_points``
            (e.g. iterations)

    Attributes:
        spline (ArcSpline): the arc spline the wire draws
        fairing (FairingResult): the result of ``fair_points``

    Raises:
        ValueError: bad points or options
    """

    def __init__(self, points, tol: float, *, closed: bool = False, mode: Mode = Mode.ADD, **options):
        from ..fairing import fair_points

        result = fair_points(points, tol, closed=closed, **options)
        self._build(result.spline, mode)
        self.fairing = result


class ArcApproximation(_ArcSplineObject):
    """Line Object: ArcApproximation

    Fewest lines and arcs within a tolerance of the points: a G1 arc spline (corners
    kept sharp where the points turn sharply) whose deviation is certified.

    Args:
        points (ArrayLike): (n, 2) points in the XY plane
        tol (float): largest distance of the curve from the points, > 0
        closed (bool, optional): the points form a closed curve. Defaults to False
        mode (Mode, optional): combination mode. Defaults to Mode.ADD
        **options: keyword options of ``geomspline.approximate.approximate_arcs``
            (min_radius, max_radius, min_length, corner_angle, ...)

    Attributes:
        spline (ArcSpline): the arc spline the wire draws (``.max_deviation`` certified)

    Raises:
        ValueError: bad points or options, or no arc spline within ``tol``
    """

    def __init__(self, points, tol: float, *, closed: bool = False, mode: Mode = Mode.ADD, **options):
        from ..approximate import approximate_arcs

        self._build(approximate_arcs(points, tol, closed=closed, **options), mode)
