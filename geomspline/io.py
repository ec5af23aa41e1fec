"""Former home of the point readers and the spec files, kept for the scripts that import
from it: files are read by :mod:`geomspline.formats`, specs by :mod:`geomspline.app.specs`."""

from .core.arcspline import arc_spline_from_pieces
from .formats import ARC_FILES, Curve, read_arc_splines, read_points, write_points
from .formats import read as read_curve
from .app.specs import HELIX_SPEC_KEYS, MAX_SEGMENTS, SPRING_SPEC_KEYS, HelixSpec, load_helix_spec, load_spring_spec, read_helix_spec
from .core.validation import InputError

__all__ = ["InputError", "Curve", "read_curve", "read_points", "write_points", "read_arc_splines", "ARC_FILES",
           "arc_spline_from_pieces", "HelixSpec", "load_helix_spec", "read_helix_spec", "MAX_SEGMENTS",
           "HELIX_SPEC_KEYS", "SPRING_SPEC_KEYS", "load_spring_spec"]
