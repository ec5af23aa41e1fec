"""The use cases every front end shares, each returning a record with its figures: a
curve through or near points (biarc §6.1, arcs within a tolerance), a helix spline from
a spec (§6.3.2), a compression spring from front-end values, a surface from scattered
points (§6.5).  The command, its demo and the FreeCAD features call these and add only
their own input, output and wording.
"""

from dataclasses import dataclass, field

import numpy as np

__all__ = ["CurveRun", "biarc_curve", "arc_curve", "HelixRun", "helix_from_spec", "helix_points",
           "spring_keywords", "spring_from_values", "SurfaceRun", "surface_bounds", "scattered_surface",
           "HELIX_SAMPLES", "SPRING_AXIS_SAMPLES", "KG_PER_M3"]

#: points per helix segment of a helix's axis file, and of a spring centreline's
HELIX_SAMPLES = 20
SPRING_AXIS_SAMPLES = 64

#: kg/m^3 (the front ends' density) in t/mm^3 (``compression_spring``'s)
KG_PER_M3 = 1e-12


# -- planar curves ----------------------------------------------------------------------------
@dataclass
class CurveRun:
    """A spline of planar points and its figures: ``deviation`` (largest distance of the
    points from it: the certified maximum where the method gives one), ``inflections``
    (of the points, of the spline)."""

    points: np.ndarray
    spline: object
    closed: bool
    deviation: float
    inflections: tuple

    @classmethod
    def of(cls, points, spline, closed):
        from ..core.turns import count_inflections

        deviation = getattr(spline, "max_deviation", None)
        if deviation is None:
            deviation = float(spline.distance_to(points).max())
        return cls(points, spline, closed, deviation, (count_inflections(points, closed=closed), spline.inflections))


def biarc_curve(points, *, closed=False, lam=None):
    """The biarc spline through ``points`` (``biarc_interpolate``; ``lam`` None: its default)."""
    from ..biarc import biarc_interpolate

    keywords = {} if lam is None else {"lam": lam}
    return CurveRun.of(points, biarc_interpolate(points, closed=closed, **keywords), closed)


def arc_curve(points, tol, *, closed=False, **options):
    """The fewest lines and arcs within ``tol`` of ``points`` (``approximate_arcs`` and its
    keywords)."""
    from ..approximate import approximate_arcs

    return CurveRun.of(points, approximate_arcs(points, tol, closed=closed, **options), closed)


# -- helix splines and springs ----------------------------------------------------------------
def helix_points(helix, per_segment, length=None):
    """``per_segment`` points a helix segment (and the end) along ``helix``, evenly in arc length
    up to ``length`` (default: all of it)."""
    length = helix.total_length if length is None else length
    return helix.evaluate(np.linspace(0.0, length, per_segment * len(helix) + 1))


@dataclass
class HelixRun:
    """The helix spline of a :class:`~geomspline.app.specs.HelixSpec` and its error
    estimate (against a spline of 8 times more segments)."""

    spec: object
    helix: object
    deviation: float

    def axis_points(self):
        """``HELIX_SAMPLES`` points a segment along the spline (its axis file)."""
        return helix_points(self.helix, HELIX_SAMPLES, self.spec.length)


def helix_from_spec(spec):
    """Solve the natural equations of ``spec`` into a helix spline (``natural_helix``)."""
    from ..helix import natural_helix

    helix, deviation = natural_helix(spec.equations(), spec.length, spec.segments, spec.graded)
    return HelixRun(spec, helix, deviation)


def spring_keywords(values):
    """``compression_spring`` keywords of a front end's values: density in kg/m^3, pitch
    as typed (text or u:pitch pairs, ``pitch_shape``); None values left out."""
    from ..springs import pitch_shape

    kwargs = {k: v for k, v in values.items() if v is not None}
    if "density" in kwargs:
        kwargs["density"] = kwargs["density"] * KG_PER_M3
    kwargs["pitch"] = pitch_shape(kwargs.get("pitch"))
    return kwargs


def spring_from_values(values):
    """The ``Spring`` of a front end's values (see :func:`spring_keywords`)."""
    from ..springs import compression_spring

    return compression_spring(**spring_keywords(values))


# -- surfaces of scattered points ---------------------------------------------------------------
def surface_bounds(xyz, bounds=None, *, name="bounds"):
    """(bounds, notes): ``bounds`` (xmin, xmax, ymin, ymax), refused (ValueError) when it
    holds none of the data and noted when it reaches beyond it, else the data's box;
    ``name`` is what the front end calls the bounds."""
    box = tuple(float(v) for v in (xyz[:, 0].min(), xyz[:, 0].max(), xyz[:, 1].min(), xyz[:, 1].max()))
    if bounds is None:
        return box, []
    (x0, x1, y0, y1), (a0, a1, b0, b1) = bounds, box
    data = f"the data span x {a0:g}..{a1:g}, y {b0:g}..{b1:g}"
    if x0 >= a1 or x1 <= a0 or y0 >= b1 or y1 <= b0:
        raise ValueError(f"{name} {x0:g},{x1:g},{y0:g},{y1:g} holds none of the data ({data})")
    if x0 < a0 or x1 > a1 or y0 < b0 or y1 > b1:
        return bounds, [f"{name} reach beyond the data ({data}): extrapolated there"]
    return bounds, []


@dataclass
class SurfaceRun:
    """The interpolant of scattered points over ``bounds`` and its figures: ``residual``
    max |F(x, y) - z| at the data points, ``count`` of them, ``large`` (local thin-plate
    splines blended by a partition of unity)."""

    xyz: np.ndarray
    method: str
    smoothing: float
    interpolator: object
    bounds: tuple
    residual: float
    notes: list = field(default_factory=list)

    @property
    def count(self):
        return len(self.xyz)

    @property
    def large(self):
        from ..scattered import LARGE_DATA

        return self.method == "tps" and self.count > LARGE_DATA

    @property
    def what(self):
        """The interpolant in words."""
        if self.method == "shepard":
            return "Shepard interpolant"
        return f"thin-plate spline (smoothing {self.smoothing:g})" if self.smoothing else "thin-plate spline"

    def fit(self, grid=33, tol=1e-3, *, progress=None, interpolator=None):
        """The B-spline ``SurfaceFit`` within ``tol`` of the interpolant (``interpolator``: a
        wrapper of it to evaluate instead), from a ``grid`` x ``grid`` (or (ny, nx)) knot grid
        refined where the error is; see ``geomspline.cad.occ.interpolator_fit`` (numpy and
        scipy only).  Its defaults are every front end's."""
        from ..cad.occ import interpolator_fit

        shape = (grid, grid) if np.ndim(grid) == 0 else tuple(grid)
        return interpolator_fit(interpolator or self.interpolator, self.bounds, shape, tol, progress=progress)


def scattered_surface(xyz, method="tps", *, power=2.0, radius=None, smoothing=0.0, bounds=None):
    """The ``make_interpolator`` of ``xyz`` (n, 3) over ``bounds`` (None: the data's box; see
    :func:`surface_bounds` for checked bounds)."""
    from ..scattered import make_interpolator

    if bounds is None:
        bounds, _ = surface_bounds(xyz)
    interp = make_interpolator(xyz, method, power=power, radius=radius, smoothing=smoothing)
    residual = float(np.max(np.abs(interp(xyz[:, :2]) - xyz[:, 2])))
    return SurfaceRun(xyz, method, smoothing, interp, tuple(bounds), residual)
