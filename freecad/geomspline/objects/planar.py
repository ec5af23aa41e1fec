"""Planar features on the points of a sketch, Draft wire, points object or vertices:
the biarc spline (6.1), the faired spline (6.2) and the arc approximation."""

import numpy as np

from geomspline.app.options import option

from .. import shapes, sources
from .base import BOOK, Feature
from .properties import CLOSED, LINES_ARCS, POINTS, SEGMENTS, SOURCE, length_text, option_rows, param_value, positive

def planar_points(obj):
    """Points of ``obj.Source`` in their plane: (xy (n, 2), placement)."""
    pts, _ = sources.source_points(obj.Source)
    placement = sources.plane_of(obj.Source, pts)
    return sources.to_plane(pts, placement, label=f"points of {obj.Source[0][0].Label}"), placement


def _wire(obj, spline, placement):
    """The wire of an ``ArcSpline`` and its line and arc counts, both from the one segment
    table (``ArcSpline.segments``: an arc whose sagitta is within ``line_tol`` is a line)."""
    table = spline.segments(max_sweep=None)
    lines = int(np.count_nonzero(table.sweep == 0.0))
    obj.Lines, obj.Arcs = lines, len(table.sweep) - lines
    return shapes.arc_spline_wire(table, placement)


_NOISE_LEVEL = ("App::PropertyLength", "NoiseLevel", "Result",
                "Noise of the points (standard deviation across the curve): estimated (noise_level), "
                "or the Noise given", 0.0)
_LAMBDA, = option_rows("biarc", "lam", "Spline")


class BiarcSpline(Feature):
    """G1 biarc spline (lines and arcs) through the source points (6.1)."""

    ICON = "BiarcSpline"
    ABOUT = (f"G1 spline of exact arcs through the points, one biarc per interval with the tangents "
             f"of least energy (6.1.4) ({BOOK}, §6.1)")
    METHOD = "biarc"
    PROPERTIES = (SOURCE, CLOSED, _LAMBDA)
    OUTPUTS = (SEGMENTS, POINTS, *LINES_ARCS)

    def prepare(self, obj, p):
        xy, placement = planar_points(p)
        return len(xy), (xy, bool(p.Closed), float(p.Lambda)), (placement, len(xy))

    @staticmethod
    def compute(xy, closed, lam, progress=None):
        from geomspline.biarc import biarc_interpolate
        return biarc_interpolate(xy, closed=closed, lam=lam)

    def finish(self, obj, context, spline):
        placement, obj.PointCount = context
        return _wire(obj, spline, placement)

    def summary(self, obj):
        return f"{obj.PointCount} points -> {obj.SegmentCount} segments ({obj.Lines} lines, {obj.Arcs} arcs)"


class FairedSpline(Feature):
    """Biarc spline through the source points after fairing them within a tolerance (6.2)."""

    ICON = "FairedSpline"
    ABOUT = (f"Moves the points by at most a tolerance to remove redundant inflections and smooth "
             f"the discrete curvature, then fits a biarc spline ({BOOK}, §6.2, Algorithm 6.2.1)")
    METHOD = "fair"
    PROPERTIES = (
        SOURCE, CLOSED, *option_rows("fair", "tol", "Fairing"), *option_rows("fair", "iterations", "Fairing"),
        *option_rows("fair", "mu", "Fairing"), _LAMBDA, *option_rows("fair", "noise", "Fairing"),
        *option_rows("fair", "fixed_ends", "Fairing"),
    )
    MODE_TRIGGERS = ("Closed",)

    def hidden(self, obj):
        return {"FixedEnds"} if obj.Closed else set()
    OUTPUTS = (SEGMENTS, POINTS,
               ("App::PropertyLength", "MaxDisplacement", "Result", "Largest distance a point was moved", 0.0),
               ("App::PropertyInteger", "InflectionsBefore", "Result", "Inflections of the source points", 0),
               ("App::PropertyInteger", "InflectionsAfter", "Result", "Inflections of the faired points", 0),
               ("App::PropertyFloat", "RoughnessBefore", "Result",
                "Curvature TV (total variation of the discrete curvature, 6.2.1) of the source points", 0.0),
               ("App::PropertyFloat", "RoughnessAfter", "Result",
                "Curvature TV (total variation of the discrete curvature, 6.2.1) of the faired points", 0.0),
               _NOISE_LEVEL)

    def summary(self, obj):
        from geomspline.fairing import fairness_text
        return (f"{obj.PointCount} points moved at most {length_text(obj.MaxDisplacement)} "
                f"(tolerance {length_text(obj.Tolerance)}); inflections {obj.InflectionsBefore} -> "
                f"{obj.InflectionsAfter}; {fairness_text(obj.RoughnessBefore, obj.RoughnessAfter)}; "
                f"{obj.SegmentCount} segments")

    def prepare(self, obj, p):
        xy, placement = planar_points(p)
        closed = bool(p.Closed)
        fixed = (0, len(xy) - 1) if p.FixedEnds and not closed else ()
        iterations = param_value(p, type(self), "Iterations")
        noise = param_value(p, type(self), "Noise")
        args = (xy, positive(p.Tolerance), None if iterations is None else int(iterations), float(p.Mu),
                float(p.Lambda), None if noise is None else float(noise), closed, fixed)
        return len(xy), args, (placement, len(xy))

    @staticmethod
    def compute(xy, tol, iterations, mu, lam, noise, closed, fixed, progress=None):
        from geomspline.fairing import fair_points
        return fair_points(xy, tol, iterations=iterations, mu=mu, lam=lam, noise=noise, closed=closed,
                           fixed=fixed, progress=progress)

    def finish(self, obj, context, computed):
        (placement, obj.PointCount), result = context, computed
        obj.MaxDisplacement = float(np.max(np.abs(result.displacement)))
        obj.InflectionsBefore, obj.InflectionsAfter = result.inflections_before, result.inflections_after
        obj.RoughnessBefore, obj.RoughnessAfter = result.curvature_tv_before, result.curvature_tv_after
        obj.NoiseLevel = result.noise
        return shapes.arc_spline_wire(result.spline.segments(max_sweep=None), placement)


_LIMITS = ("min_radius", "max_radius", "min_length", "reference", "corner_angle")


class ArcApproximation(Feature):
    """Fewest exact arcs and lines within a tolerance of the source points."""

    ICON = "ArcApproximation"
    ABOUT = (f"Fewest lines and arcs (a G1 arc spline as in {BOOK}, §6.1, ready for G2/G3) within a "
             "certified tolerance of the points, sharp corners kept")
    METHOD = "approx"
    PROPERTIES = (
        SOURCE, CLOSED,
        *(row for key in ("tol", *_LIMITS) for row in option_rows("approx", key, "Approximation")),
    )

    def prepare(self, obj, p):
        xy, placement = planar_points(p)
        limits = tuple((key, param_value(p, type(self), option("approx", key).prop)) for key in _LIMITS)
        return len(xy), (xy, positive(p.Tolerance), bool(p.Closed), limits), (placement, len(xy))

    @staticmethod
    def compute(xy, tol, closed, limits, progress=None):
        from geomspline.approximate import approximate_arcs
        from geomspline.fairing import noise_level
        return (approximate_arcs(xy, tol, closed=closed, progress=progress, **dict(limits)),
                noise_level(xy, closed=closed))

    def finish(self, obj, context, computed):
        (placement, obj.PointCount), (spline, obj.NoiseLevel) = context, computed
        obj.Deviation = spline.max_deviation
        obj.Corners = len(spline.corners)
        return _wire(obj, spline, placement)

    OUTPUTS = (SEGMENTS, POINTS, *LINES_ARCS,
               ("App::PropertyInteger", "Corners", "Result", "Sharp corners kept", 0),
               ("App::PropertyLength", "Deviation", "Result",
                "Certified largest distance between the points' polyline and the arcs", 0.0), _NOISE_LEVEL)
    NOISY = 1 / 3   # noise above this share of the tolerance: the arcs follow it (and make corners)

    def summary(self, obj):
        text = (f"{obj.PointCount} points -> {obj.SegmentCount} segments ({obj.Lines} lines, {obj.Arcs} arcs, "
                f"{obj.Corners} corners); certified deviation {length_text(obj.Deviation)} "
                f"(tolerance {length_text(obj.Tolerance)})")
        if obj.NoiseLevel.Value > self.NOISY * obj.Tolerance.Value:
            text += (f"; the points' noise (about {length_text(obj.NoiseLevel)}) is more than a third of the "
                     "tolerance, so the arcs follow it: fair them first (Faired spline) or raise the tolerance")
        return text
