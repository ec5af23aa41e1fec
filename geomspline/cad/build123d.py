"""build123d helpers: exact arc/line wires, helical wires and sweeps, B-spline surfaces.

Functions return build123d ``Wire`` / ``Solid`` / ``Face`` (defined in
:mod:`geomspline.cad.build123d_shapes`).  The line objects ``BiarcSpline``,
``FairedArcSpline`` and ``ArcApproximation`` are ``BaseLineObject`` subclasses defined
in :mod:`geomspline.cad.build123d_objects` and reachable here: use them inside
``with BuildLine():`` or in algebra mode; so is the part object ``CompressionSpring``
(``with BuildPart():``).  build123d is imported on first use, not when this module is
imported; neither module imports this one.
"""

from typing import TYPE_CHECKING

from .build123d_shapes import (arc_spline_wire, helix_spline_shape, helix_spline_wire, sweep_helix_spline,
                               thin_plate_surface)

__all__ = [
    "arc_spline_wire",
    "helix_spline_wire",
    "sweep_helix_spline",
    "thin_plate_surface",
    "helix_spline_shape",
    "BiarcSpline",
    "FairedArcSpline",
    "ArcApproximation",
    "CompressionSpring",
]

_OBJECTS = ("BiarcSpline", "FairedArcSpline", "ArcApproximation", "CompressionSpring")

if TYPE_CHECKING:  # IDEs and type checkers see the classes; at run time they load on use
    from .build123d_objects import ArcApproximation, BiarcSpline, CompressionSpring, FairedArcSpline  # noqa: F401


def __getattr__(name):
    """The line objects of :mod:`geomspline.cad.build123d_objects` (which import
    build123d), loaded on first access."""
    if name in _OBJECTS:
        from . import build123d_objects

        return getattr(build123d_objects, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_OBJECTS))
