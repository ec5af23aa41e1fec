"""Former home of the writers, kept for the scripts that import from it: every format is
in :mod:`geomspline.formats`, with one :func:`~geomspline.formats.write` (``write_curve``
and ``write_shape`` are its old names)."""

from ..formats import (WRITE_FORMATS, FeedWarning, atomic_path, gcode_program, svg_document, svg_path, write,
                       write_brep, write_dxf, write_gcode, write_step, write_svg)
from ..formats.gcode import gcode

write_curve = write_shape = write

__all__ = ["write_dxf", "svg_path", "svg_document", "write_svg", "gcode", "gcode_program", "write_gcode",
           "write_step", "write_brep", "write_curve", "write", "write_shape", "atomic_path", "FeedWarning",
           "WRITE_FORMATS"]
