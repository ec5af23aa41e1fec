"""build123d objects of geomspline: the line objects ``BiarcSpline``, ``FairedArcSpline``,
``ArcApproximation`` and the part object ``CompressionSpring``.

Each is a ``BaseLineObject`` whose curve is the exact LINE/CIRCLE wire of an ArcSpline
(:func:`geomspline.cad.build123d_shapes.arc_spline_wire`); use it inside ``with BuildLine():``
or in algebra mode.  This module imports build123d at its top: it is loaded on first
use of the names through :mod:`geomspline.cad.build123d`, never by ``import geomspline``.
"""

from __future__ import annotations

from build123d import Align, BaseLineObject, BasePartObject, Mode, RotationLike, Solid

from ..app.options import option
from .build123d_shapes import arc_spline_wire, helix_spline_wire

__all__ = ["BiarcSpline", "FairedArcSpline", "ArcApproximation", "CompressionSpring"]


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


class CompressionSpring(BasePartObject):
    """Part Object: CompressionSpring

    Helical compression spring: a circle of the wire diameter swept (Frenet) along the
    G2 helix-spline centreline of ``geomspline.springs.compression_spring`` (exact
    helices, smooth pitch transitions), axis z from z = 0; ground ends are planar faces
    at z = 0 and z = free_length.

    Args:
        mean_diameter (float): D, mm
        wire_diameter (float): d < D, mm
        free_length (float): L0, mm
        active_coils (float): n_a
        ends (str, optional): "closed_ground", "closed" or "open". Defaults to "closed_ground"
        dead_coils (float, optional): closed coils per end. Defaults to None (1 for closed ends)
        pitch (None | Callable | ArrayLike, optional): pitch shape along the active coils,
            p(u) or (u, pitch) rows, scaled to the free length. Defaults to None (uniform)
        handedness (str, optional): "right" or "left". Defaults to "right"
        rotation (RotationLike, optional): angles to rotate about axes. Defaults to (0, 0, 0)
        align (Align | tuple[Align, Align, Align] | None, optional): align MIN, CENTER,
            or MAX of object. Defaults to None (the spring's own placement)
        mode (Mode, optional): combination mode. Defaults to Mode.ADD
        **options: further keywords of ``compression_spring`` (shear_modulus, density,
            transition, tol)

    Attributes:
        spring (Spring): the centreline and the spring maker's numbers
        rate (float): G d^4 / (8 D^3 n_a), N/mm
        centerline (Wire): the centreline as one wire, in the spring's own placement

    Raises:
        ValueError: naming the limit (see ``geomspline.springs.compression_spring``)
    """

    def __init__(self, mean_diameter: float, wire_diameter: float, free_length: float, active_coils: float, *,
                 ends: str = option("spring", "ends").default,
                 dead_coils: float | None = option("spring", "dead_coils").default,
                 pitch=option("spring", "pitch").default, handedness: str = option("spring", "handedness").default,
                 rotation: RotationLike = (0, 0, 0),
                 align: Align | tuple[Align, Align, Align] | None = None, mode: Mode = Mode.ADD, **options):
        from ..springs import compression_spring
        from .occ_spring import spring_solid

        spring = compression_spring(mean_diameter, wire_diameter, free_length, active_coils, ends=ends,
                                    dead_coils=dead_coils, pitch=pitch, handedness=handedness, **options)
        super().__init__(part=Solid(spring_solid(spring)), rotation=rotation, align=align, mode=mode)
        self.spring = spring
        self.rate = spring.rate
        self._centerline = None

    @property
    def centerline(self):
        """The centreline as one wire (made on first use: a tenth of the part's time)."""
        if self._centerline is None:
            self._centerline = helix_spline_wire(self.spring.centerline)
        return self._centerline
