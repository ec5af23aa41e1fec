"""The user-facing options of every method in one table: allowed range, kind, a
one-sentence description, and the default, read from the library function's signature
(``inspect.signature``: the signatures are the one home of the defaults).

The FreeCAD property tables and makers (``freecad.geomspline``), the build123d and
CadQuery keywords (``geomspline.cad``) and the command line (``geomspline.app.cli``) read
their defaults, limits and help from here, so every front end offers what the library
accepts (the library's own checks stay the authority; ``Option.check`` repeats them
for front ends that validate before calling).  A default of ``None`` means "automatic"
or "no limit", as in the library; a required argument has ``start``, the value a new
CAD feature starts with.
"""

import inspect
from dataclasses import dataclass

from ..approximate import approximate_arcs
from ..biarc import biarc_interpolate
from ..core.validation import shown
from ..double_helix import double_helix
from ..fairing import fair_points
from ..helix import helix_spline_from_natural
from ..scattered import make_interpolator
from ..springs import compression_spring
from .workflows import KG_PER_M3, SurfaceRun

__all__ = ["Option", "OPTIONS", "option", "defaults", "cli_kwargs", "signature_default", "KG_PER_M3"]


@dataclass(frozen=True)
class Option:
    """One keyword option of a library function.

    ``kind`` is "length" (a distance, mm in CAD), "angle" (degrees), "float", "int", "bool",
    "choice" or "text";
    ``low`` / ``high`` bound the value (excluded when ``low_open`` / ``high_open``);
    ``start`` is the value a new CAD feature starts with where the library has no
    default (a required argument such as a tolerance).
    """

    key: str
    prop: str
    kind: str
    default: object
    doc: str
    low: float = None
    low_open: bool = False
    high: float = None
    high_open: bool = False
    choices: tuple = ()
    start: object = None

    def __post_init__(self):
        if isinstance(self.default, From):
            object.__setattr__(self, "default", self.default.value(self.key))

    @property
    def initial(self):
        """The value a new feature gets: ``start`` for a required option, else the default."""
        return self.default if self.start is None else self.start

    def range_text(self):
        """The allowed values in words, e.g. "> 0", "in (0, 0.5)", ">= 1"."""
        if self.choices:
            return "one of " + ", ".join(map(str, self.choices))
        if self.low is not None and self.high is not None:
            return (f"in {'(' if self.low_open else '['}{self.low:g}, "
                    f"{self.high:g}{')' if self.high_open else ']'}")
        if self.low is not None:
            return f"{'>' if self.low_open else '>='} {self.low:g}"
        if self.high is not None:
            return f"{'<' if self.high_open else '<='} {self.high:g}"
        return "any value"

    def check(self, value):
        """``value`` if allowed (None always is when the default is None), else ValueError."""
        if value is None and self.default is None:
            return None
        if self.choices:
            if value not in self.choices:
                raise ValueError(f"{self.key} must be {self.range_text()}, got {shown(value)}")
            return value
        if self.kind == "bool":
            return bool(value)
        if self.kind == "text":
            return str(value)
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{self.key} must be a number, got {shown(value)}") from None
        if self.kind == "int" and v != int(v):
            raise ValueError(f"{self.key} must be an integer, got {shown(value)}")
        below = self.low is not None and (v <= self.low if self.low_open else v < self.low)
        above = self.high is not None and (v >= self.high if self.high_open else v > self.high)
        if below or above or v != v:
            raise ValueError(f"{self.key} must be {self.range_text()}, got {shown(value)}")
        return int(v) if self.kind == "int" else v


def signature_default(function, key):
    """The default of keyword ``key`` in ``function``'s signature (None for a required one)."""
    value = inspect.signature(function).parameters[key].default
    return None if value is inspect.Parameter.empty else value


@dataclass(frozen=True)
class From:
    """An option's default: that of its keyword in ``function``'s signature, in the front
    ends' ``unit`` (the library's value / unit, to 12 digits)."""

    function: object
    unit: float = None

    def value(self, key):
        value = signature_default(self.function, key)
        return value if self.unit is None else float(f"{value / self.unit:.12g}")


_LAM = Option("lam", "Lambda", "float", From(biarc_interpolate),
              "Weight lambda of the optimal-tangent system (6.1.4); larger gives stiffer tangents",
              low=0.0, low_open=True)

OPTIONS = {
    "biarc": (_LAM,),
    "fair": (
        Option("tol", "Tolerance", "length", None, "Largest distance a point may be moved (6.2); never more than "
               "6 x the noise",
               low=0.0, low_open=True, start=0.1),
        Option("iterations", "Iterations", "int", From(fair_points),
               "Fairing sweeps of Algorithm 6.2.1 (the book's plain schedule); automatic: until the curvature converges", low=0),
        Option("mu", "Mu", "float", From(fair_points), "Step factor mu of each fairing sweep (6.2.3)",
               low=0.0, low_open=True, high=0.5, high_open=True),
        _LAM,
        Option("noise", "Noise", "length", From(fair_points),
               "Known noise of the points (standard deviation across the curve): no point moves more than "
               "6 x it (none: estimated from the points)", low=0.0),
        Option("fixed_ends", "FixedEnds", "bool", False, "Keep the first and last points where they are"),
    ),
    "approx": (
        Option("tol", "Tolerance", "length", None, "Largest distance between the points and the arcs",
               low=0.0, low_open=True, start=0.01),
        Option("min_radius", "MinRadius", "length", From(approximate_arcs),
               "Smallest arc radius (none: no limit)", low=0.0),
        Option("max_radius", "MaxRadius", "length", From(approximate_arcs),
               "Largest arc radius; flatter arcs become lines (none: no limit)", low=0.0, low_open=True),
        Option("min_length", "MinLength", "length", From(approximate_arcs),
               "Shortest segment (none: no limit)", low=0.0),
        Option("reference", "Reference", "choice", From(approximate_arcs),
               "What the arcs are certified against: the polyline through the points (drawings, "
               "toolpaths, dense scans) or the biarc spline through them (sparse smooth points)",
               choices=("polyline", "spline")),
        Option("corner_angle", "CornerAngle", "angle", From(approximate_arcs),
               "Smallest turn, in degrees, kept as a sharp corner (sides straight or circular within tol/2)",
               low=0.0, low_open=True, high=180.0, high_open=True),
    ),
    "helix": (
        Option("length", "Length", "length", None, "Total arc length of the helix spline",
               low=0.0, low_open=True, start=60.0),
        Option("segments", "Segments", "int", None,
               "Number of constant-curvature, constant-torsion helix segments (6.3.2)", low=1, start=12),
        Option("graded", "Graded", "bool", From(helix_spline_from_natural),
               "Grade the segment lengths by the local error instead of equal lengths"),
    ),
    "double_helix": (
        Option("objective", "Objective", "choice", From(double_helix),
               "What the free parameters of the double helix minimise (6.4)",
               choices=("normal", "fairness", "mixed")),
        Option("weight", "Weight", "float", From(double_helix), "Weight of the fairness term for the mixed objective",
               low=0.0, high=1.0),
    ),
    "surface": (
        Option("method", "Method", "choice", From(make_interpolator),
               "Thin-plate spline (6.5.4; local fits blended above 8000 points) or Shepard (6.5.2)",
               choices=("tps", "shepard")),
        Option("power", "Power", "float", From(make_interpolator),
               "Shepard: inverse-distance power", low=0.0, low_open=True),
        Option("radius", "Radius", "length", From(make_interpolator),
               "Shepard: radius of influence (none: every point)",
               low=0.0, low_open=True),
        Option("smoothing", "Smoothing", "float", From(make_interpolator),
               "Thin plate: smoothing (0 interpolates)", low=0.0),
        Option("grid", "Grid", "int", From(SurfaceRun.fit),
               "First sampling grid per side of the B-spline surface, refined "
               "until within the surface tolerance", low=4),
        Option("tol", "SurfaceTolerance", "length", From(SurfaceRun.fit),
               "Largest distance between the B-spline surface and the interpolant", low=0.0, low_open=True),
    ),
    "spring": (
        Option("mean_diameter", "MeanDiameter", "length", None, "Mean coil diameter D (wire centre to wire centre)",
               low=0.0, low_open=True, start=20.0),
        Option("wire_diameter", "WireDiameter", "length", None, "Wire diameter d, below D",
               low=0.0, low_open=True, start=2.0),
        Option("free_length", "FreeLength", "length", None, "Free length L0, unloaded, at least the solid height",
               low=0.0, low_open=True, start=50.0),
        Option("active_coils", "ActiveCoils", "float", None, "Active coils n_a (the turns that deflect)",
               low=0.0, low_open=True, start=6.0),
        Option("ends", "Ends", "choice", From(compression_spring),
               "Ends: closed coils ground flat at 0 and L0, closed coils, or open (no closed coils)",
               choices=("closed_ground", "closed", "open")),
        Option("dead_coils", "DeadCoils", "float", From(compression_spring),
               "Closed coils at each end of closed ends (none: 1)",
               low=0.0, low_open=True),
        Option("pitch", "Pitch", "text", From(compression_spring),
               "Pitch shape along the active coils, scaled to the free length: blank (uniform), an "
               "expression in u = 0..1 such as 1 + sin(pi*u), or u:pitch pairs such as 0:1, 0.5:2, 1:1"),
        Option("handedness", "Handedness", "choice", From(compression_spring), "Winding: right- or left-handed",
               choices=("right", "left")),
        Option("shear_modulus", "ShearModulus", "float", From(compression_spring),
               "Shear modulus G of the wire, MPa (steel 79300)",
               low=0.0, low_open=True),
        Option("density", "Density", "float", From(compression_spring, unit=KG_PER_M3),
               "Density of the wire, kg/m^3 (steel 7850)",
               low=0.0, low_open=True),
        Option("transition", "Transition", "float", From(compression_spring),
               "Turns over which the pitch blends from the closed coils into the active ones (C2)",
               low=0.0, low_open=True),
    ),
}


def option(method, key):
    """The ``Option`` ``key`` of ``method`` (a key of ``OPTIONS``)."""
    for opt in OPTIONS[method]:
        if opt.key == key:
            return opt
    raise KeyError(f"{method} has no option {key!r}")


def defaults(method):
    """``{key: default}`` of a method's options (None: automatic / no limit / required)."""
    return {opt.key: opt.default for opt in OPTIONS[method]}


def cli_kwargs(method, key):
    """``default`` and ``help`` of the command-line flag of an option (argparse keywords)."""
    o = option(method, key)
    return {"default": o.default, "help": f"{o.doc} ({o.range_text()})"}
