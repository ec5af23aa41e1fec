"""Spatial features: the helix spline of natural equations (6.3.2) and the double helix
between two edge ends (6.4)."""

import numpy as np

from .. import shapes, sources
from .base import BOOK, Feature
from .properties import SEGMENTS, length_text, option_rows, positive

class HelixSpline(Feature):
    """Helix spline from curvature k(s) and torsion tau(s) expressions (6.3.2)."""

    ICON = "HelixSpline"
    ABOUT = (f"3D spline of cylindrical-helix segments of constant curvature and torsion approximating "
             f"the natural equations k(s), tau(s) ({BOOK}, §6.3.2)")
    METHOD = "helix"
    PROPERTIES = (
        ("App::PropertyString", "Curvature", "Helix",
         "Curvature k(s) > 0 as an expression in arc length s (pi, sin, cos, exp, sqrt, ...)", "0.2"),
        ("App::PropertyString", "Torsion", "Helix", "Torsion tau(s) as an expression in s", "0.05"),
        ("App::PropertyStringList", "Let", "Helix", "Definitions NAME = EXPRESSION, in order, usable in "
         "Curvature, Torsion and the definitions after them (the command's --let); every expression also "
         "knows s and length", []),
        *(row for key in ("length", "segments", "graded") for row in option_rows("helix", key, "Helix")),
    )

    OUTPUTS = (SEGMENTS, ("App::PropertyLength", "ErrorEstimate", "Result",
                           "Largest distance from a helix spline of 8 times more segments", 0.0))

    def summary(self, obj):
        return f"{obj.SegmentCount} helix segments; error estimate {length_text(obj.ErrorEstimate)}"

    def prepare(self, obj, p):
        if p.Segments < 1:
            raise ValueError(f"Segments must be >= 1, got {p.Segments}")
        lets = []
        for item in p.Let:
            name, eq, text = item.partition("=")
            if not eq:
                raise ValueError(f"Let {item!r}: expected NAME = EXPRESSION")
            lets.append((name.strip(), text.strip()))
        args = (str(p.Curvature), str(p.Torsion), positive(p.Length, "Length"), int(p.Segments), bool(p.Graded),
                tuple(lets))
        return int(p.Segments), args, p.Placement

    @staticmethod
    def compute(curvature, torsion, length, segments, graded, lets, progress=None):
        from geomspline.app.specs import HelixSpec
        from geomspline.app.workflows import helix_from_spec
        run = helix_from_spec(HelixSpec(curvature, torsion, length, segments, let=lets, graded=graded))
        return run.helix, run.deviation

    def finish(self, obj, placement, computed):
        helix, obj.ErrorEstimate = computed
        wire = shapes.helix_spline_wire(helix)
        wire.Placement = placement
        return wire


class DoubleHelix(Feature):
    """G1 double helix from the end of one edge to the end of another (6.4)."""

    ICON = "DoubleHelix"
    ABOUT = (f"Smooth (G1) bridge of two helix segments from the end of one edge to another, matching "
             f"points and tangents ({BOOK}, §6.4)")
    METHOD = "double_helix"
    PROPERTIES = (
        ("App::PropertyLinkSubList", "Edges", "Source", "The two edges to join, in order", None),
        ("App::PropertyEnumeration", "FirstEnd", "Source", "End of the first edge to start from",
         ["End", "Start"]),
        ("App::PropertyEnumeration", "SecondEnd", "Source", "End of the second edge to arrive at",
         ["Start", "End"]),
        *option_rows("double_helix", "objective", "Helix"), *option_rows("double_helix", "weight", "Helix"),
    )
    MODE_TRIGGERS = ("Objective",)

    def hidden(self, obj):
        return set() if obj.Objective == "mixed" else {"Weight"}

    def prepare(self, obj, p):
        edges = [(o, s) for o, subs in p.Edges for s in subs if s]
        if len(edges) != 2:
            raise ValueError(f"needs exactly 2 edges, got {len(edges)}")
        p1, t1 = sources.edge_end(*edges[0], p.FirstEnd)
        p2, t2 = sources.edge_end(*edges[1], p.SecondEnd)
        if p.FirstEnd == "Start":     # leave the first edge, continuing away from it
            t1 = -t1
        if p.SecondEnd == "End":      # arrive so as to run on along the second edge
            t2 = -t2
        return 2, (p1, t1, p2, t2, str(p.Objective), float(p.Weight)), None

    @staticmethod
    def compute(p1, t1, p2, t2, objective, weight, progress=None):
        from geomspline.double_helix import double_helix
        return double_helix(p1, t1, p2, t2, objective=objective, weight=weight)

    OUTPUTS = (SEGMENTS, ("App::PropertyLength", "Length", "Result", "Arc length of the double helix", 0.0),
               ("App::PropertyFloatList", "Curvatures", "Result", "Curvature of each helix (1/mm)", None),
               ("App::PropertyFloatList", "Torsions", "Result", "Torsion of each helix (1/mm)", None))

    def finish(self, obj, context, helix):
        obj.Length = float(np.sum(helix.lengths))
        obj.Curvatures, obj.Torsions = [float(k) for k in helix.curvatures], [float(t) for t in helix.torsions]
        return shapes.helix_spline_wire(helix)

    def summary(self, obj):
        each = ", ".join(f"k {k:.4g} tau {t:.4g}" for k, t in zip(obj.Curvatures, obj.Torsions))
        return (f"{obj.SegmentCount} helix segments ({each}, per mm), length {length_text(obj.Length)}; "
                f"{obj.Objective} objective")
