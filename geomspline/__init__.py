"""geomspline: geometric splines for CAD and CAM (numpy + scipy only).

Lines-and-arcs splines through or near planar points (biarc interpolation §6.1, fairing
§6.2), curvature-driven arc and helix splines (§6.3, §6.4) and scattered-data surfaces
(§6.5).  CAD front ends live in ``geomspline.cad`` and the FreeCAD workbench
``freecad.geomspline``; they are imported only on demand.

Section and equation numbers such as §6.2 or (6.1.4) refer to chapter 6 of Wang Guojin
and Wang Guozhao's computational-geometry text, "几何样条插值、逼近及平面点列光顺"
(geometric spline interpolation and approximation, and fairing of planar point sets),
cited in short as "Wang & Wang, Computational Geometry".
"""

from .approximate import approximate_arcs
from .core.arcspline import ArcSpline
from .biarc import biarc_interpolate, biarc_segments, chord_angles, optimal_tangents
from .double_helix import double_helix
from .fairing import FairingResult, FairingStep, curvature_roughness, discrete_curvature, fair_points
from .helix import HelixSpline, helix_spline, helix_spline_from_natural
from .inflections import count_inflections, remove_inflections
from .kurgla import kurgla1, kurgla2
from .springs import Spring, compression_spring
from .scattered import (PartitionOfUnityTPS, ShepardInterpolator, SurfaceFit, ThinPlateSpline,
                        fit_bspline_surface, sample_grid)

__version__ = "0.1.0"

__all__ = [
    "ArcSpline", "biarc_interpolate", "biarc_segments", "chord_angles", "optimal_tangents",
    "FairingResult", "FairingStep", "count_inflections", "curvature_roughness",
    "discrete_curvature", "fair_points", "remove_inflections", "approximate_arcs",
    "kurgla1", "kurgla2", "HelixSpline", "helix_spline", "helix_spline_from_natural",
    "double_helix", "ShepardInterpolator", "ThinPlateSpline", "PartitionOfUnityTPS", "sample_grid",
    "fit_bspline_surface", "SurfaceFit", "Spring", "compression_spring",
]
