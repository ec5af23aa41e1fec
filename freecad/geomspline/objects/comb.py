"""The curvature plot feature: the curvature comb of another object's edges."""

from .. import shapes
from .base import Feature
from .properties import SEGMENTS, choice_row, param_value

class CurvaturePlot(Feature):
    """Curvature comb of a curve: teeth of length k * scale and the envelope of their tips."""

    ICON = "CurvaturePlot"
    ABOUT = "Curvature comb of a curve (teeth of length curvature x scale), to judge its fairness"
    THREADED = False   # builds OCC edges: in the GUI thread
    PROPERTIES = (
        ("App::PropertyLink", "Source", "Source", "Object whose edges are plotted", None),
        ("App::PropertyInteger", "Samples", "Comb", "Teeth per edge", 16),
        choice_row("Scale", "automatic", 10.0, "Tooth length picked so that the longest tooth is a fifth of the "
                "curve's size; off: Scale", "Comb"),
        ("App::PropertyFloat", "Scale", "Comb", "Tooth length per unit curvature (mm^2)", 10.0),
    )
    OUTPUTS = (SEGMENTS, ("App::PropertyFloat", "MaxCurvature", "Result",
                           "Largest curvature on the curve (1/mm)", 0.0))

    def prepare(self, obj, p):
        if p.Source is None:
            raise ValueError("no source curve set")
        if p.Samples < 1:
            raise ValueError(f"Samples must be >= 1, got {p.Samples}")
        scale = param_value(p, type(self), "Scale")
        if scale is not None and not scale > 0:
            raise ValueError(f"Scale must be > 0, got {scale:g}")
        return int(p.Samples), (p.Source.Shape, int(p.Samples), scale), None

    @staticmethod
    def compute(shape, samples, scale, progress=None):
        return shapes.curvature_comb(shape, samples, 0.0 if scale is None else scale)

    def recall(self, job):
        return None   # the source is a shape: no fingerprint of its geometry

    def remember(self, job, result):
        pass

    def finish(self, obj, context, computed):
        comb, obj.MaxCurvature = computed
        return comb

    def summary(self, obj):
        return f"largest curvature {obj.MaxCurvature:.4g} /mm (radius {1 / obj.MaxCurvature:.4g} mm)" \
            if obj.MaxCurvature > 0 else "the curve is straight"
