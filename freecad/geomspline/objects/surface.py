"""The scattered-data surface feature (6.5): a B-spline face within a tolerance of the
thin-plate spline or Shepard interpolant of points."""

import numpy as np

from geomspline.app.options import option
from geomspline.app.workflows import scattered_surface, surface_bounds

from .. import shapes, sources
from .base import BOOK, Feature
from .properties import SEGMENTS, length_text, option_rows, param_value

SURFACE_METHODS = {"tps": "ThinPlate", "shepard": "Shepard"}   # enumeration labels (0.1 names)


class _Reporting:
    """An interpolator that reports each evaluation to ``progress`` (no step count): the
    surface refinement evaluates it every round, so Stop ends the library call there."""

    def __init__(self, interpolator, progress):
        self.interpolator, self.progress, self.calls = interpolator, progress, 0
        self.xy = interpolator.xy

    def __call__(self, q):
        if self.progress is not None:
            self.calls += 1
            self.progress(self.calls, 0)
        return self.interpolator(q)


class ScatteredSurface(Feature):
    """B-spline face z = F(x, y) within a tolerance of the interpolant of scattered points
    (thin plate 6.5.4 or Shepard 6.5.2): the interpolator and surface refinement of the
    command line and build123d."""

    ICON = "ScatteredSurface"
    ABOUT = (f"B-spline surface z = F(x, y) within a tolerance of the thin-plate spline (6.5.4) or "
             f"Shepard (6.5.2) interpolant of scattered points ({BOOK}, §6.5)")
    METHOD = "surface"
    PROPERTIES = (
        ("App::PropertyLinkSubList", "Source", "Source", "Points object(s) or vertices with the data", None),
        *option_rows("surface", "method", "Surface", choices=SURFACE_METHODS.values()),
        *(row for key in ("power", "radius", "smoothing", "grid", "tol")
          for row in option_rows("surface", key, "Surface")),
    )
    OUTPUTS = (SEGMENTS, ("App::PropertyInteger", "PointCount", "Result", "Number of data points", 0),
               ("App::PropertyLength", "DataDeviation", "Result",
                "Largest distance of the interpolant from the data heights", 0.0),
               ("App::PropertyInteger", "Poles", "Result", "Poles of the B-spline surface", 0))
    def migrate(self, obj):
        # geomspline 0.1 sampled a fixed, unrefined GridX x GridY grid: the larger starts the refinement
        if "GridX" in obj.PropertiesList:
            obj.Grid = max(4, obj.GridX, obj.GridY)
            obj.removeProperty("GridX")
            obj.removeProperty("GridY")

    MODE_TRIGGERS = ("Method",)

    def summary(self, obj):
        return (f"{obj.PointCount} data points; interpolant {length_text(obj.DataDeviation)} from the data; "
                f"surface within {length_text(obj.SurfaceTolerance)} of it, {obj.Poles} poles")

    def hidden(self, obj):
        return {"Smoothing"} if obj.Method == "Shepard" else {"Power", "Radius"}

    def prepare(self, obj, p):
        pts, _ = sources.source_points(p.Source)
        if len(pts) < 3:
            raise ValueError(f"needs at least 3 data points, got {len(pts)}")
        cls = type(self)
        for key in ("power", "smoothing", "grid", "tol"):
            option("surface", key).check(param_value(p, cls, option("surface", key).prop))
        bounds, _ = surface_bounds(pts)
        if bounds[1] - bounds[0] <= 0 or bounds[3] - bounds[2] <= 0:
            raise ValueError("the points span no area in x and y")
        method = {label: key for key, label in SURFACE_METHODS.items()}[p.Method]
        radius = param_value(p, cls, "Radius")
        args = (pts, method, float(p.Power), float(p.Smoothing), None if radius is None else float(radius),
                bounds, int(p.Grid), float(p.SurfaceTolerance))
        return len(pts), args, len(pts)

    @staticmethod
    def compute(pts, method, power, smoothing, radius, bounds, grid, tol, progress=None):
        run = scattered_surface(pts, method, power=power, smoothing=smoothing, radius=radius, bounds=bounds)
        fit = run.fit(grid, tol, interpolator=_Reporting(run.interpolator, progress))
        return fit.tx, fit.ty, fit.c, run.residual

    def finish(self, obj, count, computed):
        tx, ty, c, obj.DataDeviation = computed
        obj.PointCount = count
        obj.Poles = int(np.size(c))
        return shapes.bspline_function_face(tx, ty, c)
