"""Where documents saved before ``objects`` and ``make`` were split off find their
proxies: FreeCAD stores each Proxy's module and class name in the .FCStd (this module,
and ``geomspline_fc.features`` for geomspline 0.1), so it names the classes and makers
that lived here.  New code imports ``objects`` and ``make``; this module holds nothing."""

from .make import (make_arc_approximation, make_biarc_spline, make_compression_spring,  # noqa: F401
                   make_curvature_plot, make_double_helix, make_faired_spline, make_helix_spline,
                   make_scattered_surface)
from .objects.base import BOOK, GeomSplineError, Job, describe  # noqa: F401
from .objects.comb import CurvaturePlot  # noqa: F401
from .objects.helix import DoubleHelix, HelixSpline  # noqa: F401
from .objects.planar import ArcApproximation, BiarcSpline, FairedSpline  # noqa: F401
from .objects.properties import Choice  # noqa: F401
from .objects.spring import CompressionSpring  # noqa: F401
from .objects.surface import ScatteredSurface  # noqa: F401
