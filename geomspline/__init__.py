"""geomspline: geometric splines for CAD and CAM (numpy + scipy only).

Lines-and-arcs splines through or near planar points (seed 6.1, 6.2), curvature-driven
arc and helix splines (6.3, 6.4) and scattered-data surfaces (6.5).  CAD front ends
live in ``geomspline.cad`` and ``freecad_workbench`` and are imported only on demand.
"""

from .arcspline import ArcSpline
from .biarc import biarc_interpolate, biarc_segments, chord_angles, optimal_tangents

__version__ = "0.1.0"

__all__ = ["ArcSpline", "biarc_interpolate", "biarc_segments", "chord_angles", "optimal_tangents"]
