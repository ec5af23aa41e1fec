"""Parametric GeomSpline features (``Part::FeaturePython`` proxies) and their makers.

Each proxy declares its properties (type, name, group, documentation, default; the
method options come from ``geomspline.options``, as for the command line and build123d),
rebuilds ``obj.Shape`` in ``execute()`` from its linked source, and on bad input reports
one line, marks the object in error and keeps the last good shape.  "Automatic" and "no
limit" are stored choices (a bool property beside the value it stands for, ``Choice``),
not a magic 0.  Documents saved without the GUI or by an older version are migrated in
``onDocumentRestored``; ``onChanged`` hides the properties that do not apply.

A rebuild runs in three steps so that the task panel can run the slow middle one in a
worker thread: ``prepare`` reads the document (source points, parameters) into plain
values, ``compute`` (a static method: the library call, no FreeCAD object) turns them
into a result, and ``finish`` writes the result properties and builds the shape.  A
result the panel computed is kept under a fingerprint of its inputs (``Job.key``), so
the document recompute that follows takes it instead of computing again.

No GUI imports here, so ``freecadcmd`` can recompute.
"""

import hashlib
import sys
from collections import OrderedDict
from typing import NamedTuple

import FreeCAD
import numpy as np

from geomspline.options import KG_PER_M3, OPTIONS, option

from . import shapes, sources

__all__ = ["make_biarc_spline", "make_faired_spline", "make_arc_approximation",
           "make_helix_spline", "make_double_helix", "make_compression_spring", "make_scattered_surface",
           "make_curvature_plot", "GeomSplineError", "Choice", "Job", "BOOK", "describe"]

BOOK = "Wang & Wang, Computational Geometry"   # the chapter the methods follow ("§6.2")

# FreeCAD 1.0 and later print "<Label>: <message>" for a feature whose execute() raises;
# 0.20 prints only the traceback, so there the feature prints its own line first
_FREECAD_REPORTS = int(FreeCAD.Version()[0]) >= 1


class GeomSplineError(RuntimeError):
    """Raised from execute() so that FreeCAD marks the feature in error."""


_TYPES = {"length": "App::PropertyLength", "angle": "App::PropertyAngle", "float": "App::PropertyFloat",
          "int": "App::PropertyInteger",
          "bool": "App::PropertyBool", "choice": "App::PropertyEnumeration", "text": "App::PropertyString"}
SURFACE_METHODS = {"tps": "ThinPlate", "shepard": "Shepard"}   # enumeration labels (0.1 names)


class Choice(NamedTuple):
    """A named choice stored instead of a value: the bool property ``prop`` (True: the
    choice is made, ``value`` is not used) beside the property ``value``.  A document
    saved with 0 in ``value`` for the choice gets ``prop`` True and ``start`` in
    ``value`` on restore."""

    prop: str
    value: str
    label: str      # the panel's check box: "automatic" / "no limit"
    start: float    # the value offered when the choice is unmade
    doc: str
    shown: str = ""  # result property the panel's greyed field shows while the choice is made


CHOICES = {}   # value property name -> Choice


def _choice(value, label, start, doc, group, shown=""):
    """The property row of the choice that stands for ``value``'s "automatic" / "no limit"."""
    choice = Choice(value + ("Automatic" if label == "automatic" else "NoLimit"), value, label, start, doc, shown)
    CHOICES[value] = choice
    return ("App::PropertyBool", choice.prop, group, doc, True)


# the choice for an option whose library default is None, and the value offered beside it
_NONE = {
    ("fair", "iterations"): ("automatic", 20, "Automatic schedule: Gauss-Newton steps until the curvature "
                             "converges (§6.2); off: exactly Iterations plain sweeps of Algorithm 6.2.1"),
    ("fair", "noise"): ("automatic", 0.01, "Noise estimated from the points; off: the points' noise "
                        "(standard deviation across the curve) is Noise, e.g. a scanner's specification",
                        "NoiseLevel"),
    ("approx", "min_radius"): ("no limit", 1.0, "Arcs of any radius; off: no arc smaller than MinRadius"),
    ("approx", "max_radius"): ("no limit", 1000.0,
                               "Arcs of any radius; off: arcs flatter than MaxRadius become lines"),
    ("approx", "min_length"): ("no limit", 0.1, "Segments of any length; off: none shorter than MinLength"),
    ("surface", "radius"): ("no limit", 10.0, "Shepard: every data point counts; off: only those within Radius"),
    ("spring", "dead_coils"): ("automatic", 1.0, "One closed coil at each end; off: DeadCoils closed coils"),
}


def _opt(method, key, group, *, choices=None):
    """Property rows of the library option ``key`` of ``method`` (``geomspline.options``):
    where the library's default is None, the stored choice standing for it, then the value."""
    o = option(method, key)
    doc = f"{o.doc.split(' (none:')[0]} ({o.range_text()})"
    if o.kind == "choice":
        return ((_TYPES[o.kind], o.prop, group, doc, list(choices or o.choices)),)
    if o.kind == "text":
        return ((_TYPES[o.kind], o.prop, group, doc, o.initial or ""),)
    if o.initial is None:
        label, start, what, *shown = _NONE[method, key]
        return (_choice(o.prop, label, start, what, group, *shown), (_TYPES[o.kind], o.prop, group, doc, start))
    return ((_TYPES[o.kind], o.prop, group, doc, o.initial),)


def _value(p, cls, prop):
    """Library value of parameter ``prop``: None when its choice ("automatic", "no limit") is made."""
    choice = cls.choice_of(prop)
    return None if choice is not None and getattr(p, choice.prop) else getattr(p, prop)


class _Params:
    """The parameters of a feature as plain values (quantities as floats in mm / deg):
    ``values`` (the task panel's fields, not written yet) before the properties."""

    def __init__(self, obj, values=None):
        self._obj, self._values = obj, values or {}

    def __getattr__(self, name):
        v = self._values[name] if name in self._values else getattr(self._obj, name)
        return v.Value if isinstance(v, FreeCAD.Units.Quantity) else v


def _fingerprint(value, h):
    if isinstance(value, np.ndarray):
        h.update(f"array{value.shape}{value.dtype}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, (tuple, list)):
        h.update(f"seq{len(value)}(".encode())
        for v in value:
            _fingerprint(v, h)
        h.update(b")")
    else:
        h.update(f"{type(value).__name__}:{value!r};".encode())


class Job:
    """The library call of a rebuild: ``compute(*args)`` on plain values only (``size``
    points or data sites), so that it may run in a worker thread; ``key`` fingerprints it."""

    def __init__(self, compute, size, args):
        self.compute, self.size, self.args = compute, size, args
        h = hashlib.sha256(compute.__qualname__.encode())
        _fingerprint(args, h)
        self.key = h.hexdigest()

    def run(self, progress=None):
        """The result; ``progress(step, total)`` is called where the method counts steps."""
        return self.compute(*self.args, progress=progress)


_SOURCE = ("App::PropertyLinkSubList", "Source", "Source",
           "Sketch, Draft wire, points object or vertices giving the points, in order", None)
_CLOSED = ("App::PropertyBool", "Closed", "Spline",
           "Closed curve: the last point joins the first", False)
_OUTPUT = 8  # App::Prop_Output: setting it in execute() does not touch the object
_SEGMENTS = ("App::PropertyInteger", "SegmentCount", "Result", "Number of edges built", 0)
_POINTS = ("App::PropertyInteger", "PointCount", "Result", "Number of source points", 0)
_LINES_ARCS = (("App::PropertyInteger", "Lines", "Result", "Straight segments built", 0),
               ("App::PropertyInteger", "Arcs", "Result", "Circular arcs built", 0))


def _text(quantity):
    """A length in the user's unit schema, unless its rounding hides the value (then mm)."""
    v = float(quantity.Value)
    shown = quantity.UserString
    try:
        back = FreeCAD.Units.Quantity(shown).getValueAs("mm").Value
    except Exception:
        back = None
    return shown if back is not None and abs(back - v) <= 0.01 * abs(v) else f"{v:.3g} mm"


def _wire(obj, spline, placement):
    """The wire of an ``ArcSpline`` and its line and arc counts, both from the one segment
    table (``ArcSpline.segments``: an arc whose sagitta is within ``line_tol`` is a line)."""
    table = spline.segments(max_sweep=None)
    lines = int(np.count_nonzero(table.sweep == 0.0))
    obj.Lines, obj.Arcs = lines, len(table.sweep) - lines
    return shapes.arc_spline_wire(table, placement)


def _missing_module(exc):
    """One line for a Python package FreeCAD's Python lacks (Debian's FreeCAD 1.1 has no scipy)."""
    name = (exc.name or str(exc)).split(".")[0]
    return (f"the Python package '{name}' is missing from FreeCAD's Python {sys.version.split()[0]}: "
            f"install it (Debian/Ubuntu: apt install python3-{name}; otherwise pip install {name} "
            "for that Python, or the Addon Manager's Python dependencies)")


def describe(exc):
    """One line for an exception raised while rebuilding a feature."""
    if isinstance(exc, ImportError):
        return _missing_module(exc)
    if isinstance(exc, ValueError):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"


class _Feature:
    """Common part: properties, stored choices, migration, error handling, the result
    cache of the task panel's previews, persistence."""

    ICON = ""
    ABOUT = ""         # what the method does, with the book's section (command tooltip, panel)
    METHOD = None      # the key of geomspline.options.OPTIONS its parameters come from
    PROPERTIES = ()
    OUTPUTS = (_SEGMENTS,)
    THREADED = True    # compute() may run in a worker thread (no FreeCAD object in it)
    KEPT = 3           # results remembered (the panel's previews, the state it opened on)

    @classmethod
    def option_of(cls, prop):
        """The ``geomspline.options.Option`` behind property ``prop`` (None if none)."""
        return next((o for o in OPTIONS.get(cls.METHOD, ()) if o.prop == prop), None)

    @classmethod
    def choices(cls):
        """The stored choices ("automatic", "no limit") of this feature's parameters."""
        names = {p[1] for p in cls.PROPERTIES}
        return [c for c in CHOICES.values() if c.prop in names and c.value in names]

    @classmethod
    def choice_of(cls, prop):
        """The ``Choice`` standing for a value of property ``prop`` (None if none)."""
        return next((c for c in cls.choices() if c.value == prop), None)

    def __init__(self, obj):
        obj.Proxy = self
        self.Type = type(self).__name__
        self._add_properties(obj)
        self._update_modes(obj)

    def _add_properties(self, obj):
        """Add every declared property ``obj`` lacks; returns the names added."""
        added = []
        for props, attr in ((self.PROPERTIES, 0), (self.OUTPUTS, _OUTPUT)):
            for kind, name, group, doc, default in props:
                if name in obj.PropertiesList:
                    continue
                obj.addProperty(kind, name, group, doc, attr)
                added.append(name)
                if default is not None:
                    setattr(obj, name, default)
                if attr:
                    obj.setEditorMode(name, 1)   # read-only in the property editor
        return added

    def onDocumentRestored(self, obj):
        """Migrate a feature saved by an older version (or without the GUI): add the new
        properties with their defaults, turn a stored 0 into its named choice, carry
        renamed properties over (``migrate``), and set which properties show."""
        self.Type = type(self).__name__
        zero = [c for c in self.choices() if c.prop not in obj.PropertiesList and c.value in obj.PropertiesList]
        self._add_properties(obj)
        for c in zero:            # saved when 0 meant "automatic" / "no limit"
            v = getattr(obj, c.value)
            made = not getattr(v, "Value", v)
            setattr(obj, c.prop, made)
            if made:
                setattr(obj, c.value, c.start)
        self.migrate(obj)
        self._update_modes(obj)
        if FreeCAD.GuiUp and getattr(obj.ViewObject, "Proxy", None) is None:   # saved by freecadcmd
            from .viewprovider import ViewProvider
            ViewProvider(obj.ViewObject, self.ICON)

    def migrate(self, obj):
        """Carry properties an older version named differently over to the current ones."""

    def onChanged(self, obj, prop):
        if prop in self.MODE_TRIGGERS or any(c.prop == prop for c in self.choices()):
            self._update_modes(obj)

    MODE_TRIGGERS = ()

    def hidden(self, obj):
        """Names of the parameters that do not apply with the current settings."""
        return set()

    def _update_modes(self, obj):
        names = {p[1] for p in self.PROPERTIES}
        if not names <= set(obj.PropertiesList):
            return   # still being built (onChanged during __init__)
        hide = self.hidden(obj)
        for c in self.choices():
            if c.value in hide:
                hide.add(c.prop)
        fixed = {c.value for c in self.choices() if getattr(obj, c.prop)}   # shown, not used
        for name in names:
            obj.setEditorMode(name, 2 if name in hide else 1 if name in fixed else 0)

    @classmethod
    def editable(cls, obj=None):
        """Names of the parameters shown in the task panel (those that apply to ``obj``; a
        choice is the check box beside its value)."""
        hide = cls.hidden(obj.Proxy, obj) if obj is not None else set()
        own = {c.prop for c in cls.choices()}
        return [p[1] for p in cls.PROPERTIES
                if not p[0].startswith("App::PropertyLink") and p[1] not in hide and p[1] not in own]

    # -- rebuild: prepare (document) -> compute (library) -> finish (document) ---------

    def prepare(self, obj, p):
        """(size, args of ``compute``, context for ``finish``) from the document and the
        parameters ``p`` (``_Params``); ValueError for bad input."""
        raise NotImplementedError

    @staticmethod
    def compute(*args, progress=None):
        raise NotImplementedError

    def finish(self, obj, context, result):
        """Write the result properties; returns the shape."""
        raise NotImplementedError

    def job(self, obj, values=None):
        """(``Job``, context) of a rebuild of ``obj`` with ``values`` (property name ->
        value) in place of the stored ones; reads the document (GUI thread)."""
        size, args, context = self.prepare(obj, _Params(obj, values))
        return Job(type(self).compute, size, args), context

    def _kept(self):
        if getattr(self, "_results", None) is None:
            self._results, self._pinned = OrderedDict(), None
        return self._results

    def recall(self, job):
        """The result of ``job`` if it was computed already (else None)."""
        results = self._kept()
        if job.key in results:
            results.move_to_end(job.key)
            return results[job.key]
        return None

    def remember(self, job, result):
        """Keep ``result`` of ``job`` for the next recompute with the same inputs."""
        results = self._kept()
        results[job.key] = result
        results.move_to_end(job.key)
        for key in list(results)[:-self.KEPT]:
            if key != self._pinned and len(results) > self.KEPT:
                del results[key]

    def pin(self, job):
        """Keep ``job``'s result (the state a task panel opened on) whatever follows; None: unpin."""
        self._kept()
        self._pinned = None if job is None else job.key

    def execute(self, obj):
        try:
            job, context = self.job(obj)
            result = self.recall(job)
            if result is None:
                result = job.run()
                self.remember(job, result)
            shape = self.finish(obj, context, result)
        except Exception as exc:  # every failure becomes one clear message
            text = describe(exc)
            if _FREECAD_REPORTS:         # FreeCAD prints "<Label>: <message>"
                raise GeomSplineError(f"GeomSpline: {text}") from None
            message = f"GeomSpline {obj.Label}: {text}"
            FreeCAD.Console.PrintError(message + "\n")
            raise GeomSplineError(message) from None
        obj.Shape = shape
        obj.SegmentCount = len(shape.Edges)

    def summary(self, obj):
        """The result in words, one line (the task panel shows it)."""
        return f"{obj.SegmentCount} segments"

    def dumps(self):
        return self.Type

    def loads(self, state):
        self.Type = state

    __getstate__ = dumps
    __setstate__ = loads


def _planar(obj):
    """Points of ``obj.Source`` in their plane: (xy (n, 2), placement)."""
    pts, _ = sources.source_points(obj.Source)
    placement = sources.plane_of(obj.Source, pts)
    return sources.to_plane(pts, placement, label=f"points of {obj.Source[0][0].Label}"), placement


def _tolerance(value, name="Tolerance"):
    value = float(value)
    if not value > 0:
        raise ValueError(f"{name} must be > 0, got {value:g}")
    return value


_NOISE_LEVEL = ("App::PropertyLength", "NoiseLevel", "Result",
                "Noise of the points (standard deviation across the curve): estimated (noise_level), "
                "or the Noise given", 0.0)
_LAMBDA, = _opt("biarc", "lam", "Spline")


class BiarcSpline(_Feature):
    """G1 biarc spline (lines and arcs) through the source points (6.1)."""

    ICON = "BiarcSpline"
    ABOUT = (f"G1 spline of exact arcs through the points, one biarc per interval with the tangents "
             f"of least energy (6.1.4) ({BOOK}, §6.1)")
    METHOD = "biarc"
    PROPERTIES = (_SOURCE, _CLOSED, _LAMBDA)
    OUTPUTS = (_SEGMENTS, _POINTS, *_LINES_ARCS)

    def prepare(self, obj, p):
        xy, placement = _planar(p)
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


class FairedSpline(_Feature):
    """Biarc spline through the source points after fairing them within a tolerance (6.2)."""

    ICON = "FairedSpline"
    ABOUT = (f"Moves the points by at most a tolerance to remove redundant inflections and smooth "
             f"the discrete curvature, then fits a biarc spline ({BOOK}, §6.2, Algorithm 6.2.1)")
    METHOD = "fair"
    PROPERTIES = (
        _SOURCE, _CLOSED, *_opt("fair", "tol", "Fairing"), *_opt("fair", "iterations", "Fairing"),
        *_opt("fair", "mu", "Fairing"), _LAMBDA, *_opt("fair", "noise", "Fairing"),
        *_opt("fair", "fixed_ends", "Fairing"),
    )
    MODE_TRIGGERS = ("Closed",)

    def hidden(self, obj):
        return {"FixedEnds"} if obj.Closed else set()
    OUTPUTS = (_SEGMENTS, _POINTS,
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
        return (f"{obj.PointCount} points moved at most {_text(obj.MaxDisplacement)} "
                f"(tolerance {_text(obj.Tolerance)}); inflections {obj.InflectionsBefore} -> "
                f"{obj.InflectionsAfter}; {fairness_text(obj.RoughnessBefore, obj.RoughnessAfter)}; "
                f"{obj.SegmentCount} segments")

    def prepare(self, obj, p):
        xy, placement = _planar(p)
        closed = bool(p.Closed)
        fixed = (0, len(xy) - 1) if p.FixedEnds and not closed else ()
        iterations = _value(p, type(self), "Iterations")
        noise = _value(p, type(self), "Noise")
        args = (xy, _tolerance(p.Tolerance), None if iterations is None else int(iterations), float(p.Mu),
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


class ArcApproximation(_Feature):
    """Fewest exact arcs and lines within a tolerance of the source points."""

    ICON = "ArcApproximation"
    ABOUT = (f"Fewest lines and arcs (a G1 arc spline as in {BOOK}, §6.1, ready for G2/G3) within a "
             "certified tolerance of the points, sharp corners kept")
    METHOD = "approx"
    PROPERTIES = (
        _SOURCE, _CLOSED,
        *(row for key in ("tol", *_LIMITS) for row in _opt("approx", key, "Approximation")),
    )

    def prepare(self, obj, p):
        xy, placement = _planar(p)
        limits = tuple((key, _value(p, type(self), option("approx", key).prop)) for key in _LIMITS)
        return len(xy), (xy, _tolerance(p.Tolerance), bool(p.Closed), limits), (placement, len(xy))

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

    OUTPUTS = (_SEGMENTS, _POINTS, *_LINES_ARCS,
               ("App::PropertyInteger", "Corners", "Result", "Sharp corners kept", 0),
               ("App::PropertyLength", "Deviation", "Result",
                "Certified largest distance between the points' polyline and the arcs", 0.0), _NOISE_LEVEL)
    NOISY = 1 / 3   # noise above this share of the tolerance: the arcs follow it (and make corners)

    def summary(self, obj):
        text = (f"{obj.PointCount} points -> {obj.SegmentCount} segments ({obj.Lines} lines, {obj.Arcs} arcs, "
                f"{obj.Corners} corners); certified deviation {_text(obj.Deviation)} "
                f"(tolerance {_text(obj.Tolerance)})")
        if obj.NoiseLevel.Value > self.NOISY * obj.Tolerance.Value:
            text += (f"; the points' noise (about {_text(obj.NoiseLevel)}) is more than a third of the tolerance, "
                     "so the arcs follow it: fair them first (Faired spline) or raise the tolerance")
        return text


class HelixSpline(_Feature):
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
        *_opt("helix", "length", "Helix"), *_opt("helix", "segments", "Helix"), *_opt("helix", "graded", "Helix"),
    )

    OUTPUTS = (_SEGMENTS, ("App::PropertyLength", "ErrorEstimate", "Result",
                           "Largest distance from a helix spline of 8 times more segments", 0.0))

    def summary(self, obj):
        return f"{obj.SegmentCount} helix segments; error estimate {_text(obj.ErrorEstimate)}"

    def prepare(self, obj, p):
        if p.Segments < 1:
            raise ValueError(f"Segments must be >= 1, got {p.Segments}")
        lets = []
        for item in p.Let:
            name, eq, text = item.partition("=")
            if not eq:
                raise ValueError(f"Let {item!r}: expected NAME = EXPRESSION")
            lets.append((name.strip(), text.strip()))
        args = (str(p.Curvature), str(p.Torsion), _tolerance(p.Length, "Length"), int(p.Segments), bool(p.Graded),
                tuple(lets))
        return int(p.Segments), args, p.Placement

    @staticmethod
    def compute(curvature, torsion, length, segments, graded, lets, progress=None):
        from geomspline.helix import natural_helix
        from geomspline.specs import HelixSpec
        spec = HelixSpec(curvature, torsion, length, segments, let=lets, graded=graded)
        return natural_helix(spec.equations(), spec.length, spec.segments, spec.graded)

    def finish(self, obj, placement, computed):
        helix, obj.ErrorEstimate = computed
        wire = shapes.helix_spline_wire(helix)
        wire.Placement = placement
        return wire


class DoubleHelix(_Feature):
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
        *_opt("double_helix", "objective", "Helix"), *_opt("double_helix", "weight", "Helix"),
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

    OUTPUTS = (_SEGMENTS, ("App::PropertyLength", "Length", "Result", "Arc length of the double helix", 0.0),
               ("App::PropertyFloatList", "Curvatures", "Result", "Curvature of each helix (1/mm)", None),
               ("App::PropertyFloatList", "Torsions", "Result", "Torsion of each helix (1/mm)", None))

    def finish(self, obj, context, helix):
        obj.Length = float(np.sum(helix.lengths))
        obj.Curvatures, obj.Torsions = [float(k) for k in helix.curvatures], [float(t) for t in helix.torsions]
        return shapes.helix_spline_wire(helix)

    def summary(self, obj):
        each = ", ".join(f"k {k:.4g} tau {t:.4g}" for k, t in zip(obj.Curvatures, obj.Torsions))
        return (f"{obj.SegmentCount} helix segments ({each}, per mm), length {_text(obj.Length)}; "
                f"{obj.Objective} objective")


class CompressionSpring(_Feature):
    """Helical compression spring: closed and ground ends, variable pitch, on a G2 helix
    spline (6.3.2), with the spring maker's numbers."""

    ICON = "CompressionSpring"
    ABOUT = (f"Compression spring whose centreline is a G2 helix spline ({BOOK}, §6.3.2): exact helices where "
             "the pitch is constant, C2 pitch blends from the closed end coils, a variable pitch if given, ends "
             "ground flat; rate, stress, solid height and mass below")
    METHOD = "spring"
    PROPERTIES = tuple(row for o in OPTIONS["spring"] for row in _opt("spring", o.key, "Spring"))
    MODE_TRIGGERS = ("Ends",)
    OUTPUTS = (_SEGMENTS,
               ("App::PropertyInteger", "HelixSegments", "Result", "Helix segments of the centreline", 0),
               ("App::PropertyFloat", "Rate", "Result", "Rate G d^4 / (8 D^3 n_a), N/mm", 0.0),
               ("App::PropertyLength", "SolidHeight", "Result", "Height with every coil touching", 0.0),
               ("App::PropertyLength", "Travel", "Result", "Deflection from the free length to the solid height", 0.0),
               ("App::PropertyFloat", "SolidStress", "Result", "Corrected shear stress at solid height, MPa", 0.0),
               ("App::PropertyFloat", "WahlFactor", "Result", "Wahl factor (4C - 1)/(4C - 4) + 0.615/C", 0.0),
               ("App::PropertyFloat", "SpringIndex", "Result", "Spring index C = D/d", 0.0),
               ("App::PropertyFloat", "TotalCoils", "Result", "Active and closed coils", 0.0),
               ("App::PropertyLength", "WireLength", "Result", "Length of the wire (the centreline)", 0.0),
               ("App::PropertyFloat", "Mass", "Result", "Mass of the wire, g", 0.0),
               ("App::PropertyLength", "ClosedPitch", "Result", "Pitch of the closed coils (neighbours touch)", 0.0),
               ("App::PropertyLength", "MinPitch", "Result", "Smallest pitch of the active coils", 0.0),
               ("App::PropertyLength", "MaxPitch", "Result", "Largest pitch of the active coils", 0.0),
               ("App::PropertyLength", "Deviation", "Result", "Largest distance of the centreline from its design", 0.0),
               ("App::PropertyString", "Warning", "Result", "Coils that nearly touch, buckling (empty: none)", ""))

    def hidden(self, obj):
        return {"DeadCoils", "Transition"} if obj.Ends == "open" else set()

    def prepare(self, obj, p):
        cls = type(self)
        values = {o.key: _value(p, cls, o.prop) for o in OPTIONS["spring"]}
        for o in OPTIONS["spring"]:
            if values[o.key] is not None and o.kind != "text":
                o.check(values[o.key])
        if values["ends"] == "open":
            values["dead_coils"] = None
        values["density"] = float(values["density"]) * KG_PER_M3
        return 1, (tuple(sorted(values.items())),), p.Placement

    @staticmethod
    def compute(values, progress=None):
        import warnings

        from geomspline.springs import SpringWarning, compression_spring, pitch_shape
        kw = dict(values)
        kw["pitch"] = pitch_shape(kw["pitch"])
        with warnings.catch_warnings():    # the buckling warning: Spring.buckling, shown in the summary
            warnings.simplefilter("ignore", SpringWarning)
            return compression_spring(**kw)

    def finish(self, obj, placement, spring):
        obj.HelixSegments = len(spring.centerline)
        obj.Rate, obj.SolidHeight, obj.Travel = spring.rate, spring.solid_height, spring.max_deflection
        obj.SolidStress = float(spring.shear_stress(deflection=spring.max_deflection))
        obj.WahlFactor, obj.SpringIndex, obj.TotalCoils = spring.wahl_factor, spring.spring_index, spring.total_coils
        obj.WireLength, obj.Mass = spring.wire_length, 1e6 * spring.mass
        obj.ClosedPitch = spring.closed_pitch
        obj.MinPitch, obj.MaxPitch = spring.active_pitch
        obj.Deviation = spring.deviation
        obj.Warning = "; ".join(w for w in (spring.touching, spring.buckling) if w)
        solid = shapes.spring_solid(spring)
        solid.Placement = placement
        return solid

    def summary(self, obj):
        pitch = (_text(obj.MinPitch) if obj.MaxPitch.Value - obj.MinPitch.Value <= 1e-9 * obj.MaxPitch.Value
                 else f"{_text(obj.MinPitch)} to {_text(obj.MaxPitch)}")
        text = (f"rate {obj.Rate:.4g} N/mm; solid height {_text(obj.SolidHeight)} after {_text(obj.Travel)} of "
                f"travel, stress there {obj.SolidStress:.4g} MPa (Wahl factor {obj.WahlFactor:.3f}); index "
                f"{obj.SpringIndex:.3g}, {obj.TotalCoils:g} coils, wire {_text(obj.WireLength)}, {obj.Mass:.3g} g; "
                f"active pitch {pitch} (closed coils {_text(obj.ClosedPitch)}); {obj.HelixSegments} helix "
                f"segments within {_text(obj.Deviation)} of the design")
        return text + (f"; warning: {obj.Warning}" if obj.Warning else "")


class _Reporting:
    """An interpolator that reports each evaluation to ``progress`` (no step count): the
    surface refinement evaluates it every round, so Stop ends the library call there."""

    def __init__(self, interpolator, progress):
        self.interpolator, self.progress, self.calls = interpolator, progress, 0
        self.xy = interpolator.xy

    def __call__(self, q):
        if self.progress is not None:
            self.calls += 1
            self.progress(self.calls, 0)
        return self.interpolator(q)


class ScatteredSurface(_Feature):
    """B-spline face z = F(x, y) within a tolerance of the interpolant of scattered points
    (thin plate 6.5.4 or Shepard 6.5.2): the interpolator and surface refinement of the
    command line and build123d."""

    ICON = "ScatteredSurface"
    ABOUT = (f"B-spline surface z = F(x, y) within a tolerance of the thin-plate spline (6.5.4) or "
             f"Shepard (6.5.2) interpolant of scattered points ({BOOK}, §6.5)")
    METHOD = "surface"
    PROPERTIES = (
        ("App::PropertyLinkSubList", "Source", "Source", "Points object(s) or vertices with the data", None),
        *_opt("surface", "method", "Surface", choices=SURFACE_METHODS.values()),
        *(row for key in ("power", "radius", "smoothing", "grid", "tol") for row in _opt("surface", key, "Surface")),
    )
    OUTPUTS = (_SEGMENTS, ("App::PropertyInteger", "PointCount", "Result", "Number of data points", 0),
               ("App::PropertyLength", "DataDeviation", "Result",
                "Largest distance of the interpolant from the data heights", 0.0),
               ("App::PropertyInteger", "Poles", "Result", "Poles of the B-spline surface", 0))
    def migrate(self, obj):
        # geomspline 0.1 sampled a fixed, unrefined GridX x GridY grid: the larger starts the refinement
        if "GridX" in obj.PropertiesList:
            obj.Grid = max(4, obj.GridX, obj.GridY)
            obj.removeProperty("GridX")
            obj.removeProperty("GridY")

    MODE_TRIGGERS = ("Method",)

    def summary(self, obj):
        return (f"{obj.PointCount} data points; interpolant {_text(obj.DataDeviation)} from the data; "
                f"surface within {_text(obj.SurfaceTolerance)} of it, {obj.Poles} poles")

    def hidden(self, obj):
        return {"Smoothing"} if obj.Method == "Shepard" else {"Power", "Radius"}

    def prepare(self, obj, p):
        pts, _ = sources.source_points(p.Source)
        if len(pts) < 3:
            raise ValueError(f"needs at least 3 data points, got {len(pts)}")
        cls = type(self)
        for key in ("power", "smoothing", "grid", "tol"):
            option("surface", key).check(_value(p, cls, option("surface", key).prop))
        bounds = (pts[:, 0].min(), pts[:, 0].max(), pts[:, 1].min(), pts[:, 1].max())
        if bounds[1] - bounds[0] <= 0 or bounds[3] - bounds[2] <= 0:
            raise ValueError("the points span no area in x and y")
        method = {label: key for key, label in SURFACE_METHODS.items()}[p.Method]
        radius = _value(p, cls, "Radius")
        args = (pts, method, float(p.Power), float(p.Smoothing), None if radius is None else float(radius),
                tuple(float(b) for b in bounds), int(p.Grid), float(p.SurfaceTolerance))
        return len(pts), args, len(pts)

    @staticmethod
    def compute(pts, method, power, smoothing, radius, bounds, grid, tol, progress=None):
        from geomspline.cad.occ import surface_spline
        from geomspline.scattered import make_interpolator
        interp = make_interpolator(pts, method, power=power, smoothing=smoothing, radius=radius)
        tx, ty, c = surface_spline(_Reporting(interp, progress), bounds, (grid, grid), tol)
        return tx, ty, c, float(np.max(np.abs(interp(pts[:, :2]) - pts[:, 2])))

    def finish(self, obj, count, computed):
        tx, ty, c, obj.DataDeviation = computed
        obj.PointCount = count
        obj.Poles = int(np.size(c))
        return shapes.bspline_function_face(tx, ty, c)


class CurvaturePlot(_Feature):
    """Curvature comb of a curve: teeth of length k * scale and the envelope of their tips."""

    ICON = "CurvaturePlot"
    ABOUT = "Curvature comb of a curve (teeth of length curvature x scale), to judge its fairness"
    THREADED = False   # builds OCC edges: in the GUI thread
    PROPERTIES = (
        ("App::PropertyLink", "Source", "Source", "Object whose edges are plotted", None),
        ("App::PropertyInteger", "Samples", "Comb", "Teeth per edge", 16),
        _choice("Scale", "automatic", 10.0, "Tooth length picked so that the longest tooth is a fifth of the "
                "curve's size; off: Scale", "Comb"),
        ("App::PropertyFloat", "Scale", "Comb", "Tooth length per unit curvature (mm^2)", 10.0),
    )
    OUTPUTS = (_SEGMENTS, ("App::PropertyFloat", "MaxCurvature", "Result",
                           "Largest curvature on the curve (1/mm)", 0.0))

    def prepare(self, obj, p):
        if p.Source is None:
            raise ValueError("no source curve set")
        if p.Samples < 1:
            raise ValueError(f"Samples must be >= 1, got {p.Samples}")
        scale = _value(p, type(self), "Scale")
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


# -- makers ------------------------------------------------------------------------

def _links(source):
    """Accept an object, a (obj, subnames) pair or a list of either ("" = whole object)."""
    items = source if isinstance(source, list) else [source]
    return [(s, ("",)) if not isinstance(s, tuple)
            else (s[0], (s[1],) if isinstance(s[1], str) else tuple(s[1])) for s in items]


def _make(proxy_class, name, doc, **values):
    """A new feature; a value None for a parameter with a choice makes the choice
    ("automatic", "no limit"), another value unmakes it."""
    doc = doc or FreeCAD.ActiveDocument or FreeCAD.newDocument()
    obj = doc.addObject("Part::FeaturePython", name)
    proxy_class(obj)
    for key, value in values.items():
        choice = proxy_class.choice_of(key)
        if choice is not None:
            setattr(obj, choice.prop, value is None)
        if value is not None:
            setattr(obj, key, value)
    if FreeCAD.GuiUp:
        from .viewprovider import ViewProvider
        ViewProvider(obj.ViewObject, proxy_class.ICON)
    return obj


def _closed_default(links):
    """Closed when the source is one closed wire; bad sources are reported by execute()."""
    try:
        return sources.source_points(links)[1]
    except ValueError:
        return False


def make_biarc_spline(source, *, closed=None, lam=option("biarc", "lam").default, doc=None, name="BiarcSpline"):
    """BiarcSpline feature through the points of ``source`` (object, (obj, subs) or list)."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(BiarcSpline, name, doc, Source=links, Closed=closed, Lambda=lam)


def make_faired_spline(source, *, tolerance=0.1, iterations=None, mu=option("fair", "mu").default,
                       lam=option("fair", "lam").default, noise=option("fair", "noise").default,
                       fixed_ends=option("fair", "fixed_ends").default, closed=None, doc=None, name="FairedSpline"):
    """FairedSpline feature: fair the source points within ``tolerance``, then a biarc spline
    (``iterations`` None: the automatic schedule, §6.2; ``noise`` None: estimated from the points)."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(FairedSpline, name, doc, Source=links, Closed=closed, Tolerance=tolerance,
                 Iterations=iterations, Mu=mu, Lambda=lam, Noise=noise, FixedEnds=fixed_ends)


def make_arc_approximation(source, *, tolerance=0.01, min_radius=None, max_radius=None, min_length=None,
                           closed=None, doc=None, name="ArcApproximation"):
    """ArcApproximation feature: few arcs and lines within ``tolerance`` of the source points
    (a limit None: no limit)."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(ArcApproximation, name, doc, Source=links, Closed=closed, Tolerance=tolerance,
                 MinRadius=min_radius, MaxRadius=max_radius, MinLength=min_length)


def make_helix_spline(curvature="0.2", torsion="0.05", length=60.0, segments=12, *, let=(), graded=False,
                      doc=None, name="HelixSpline"):
    """HelixSpline feature from curvature and torsion expressions in arc length s and the
    total ``length``, with ``let`` definitions ((name, expression) pairs, as ``HelixSpec``)."""
    return _make(HelixSpline, name, doc, Curvature=curvature, Torsion=torsion, Let=[f"{n} = {t}" for n, t in let],
                 Length=length, Segments=segments, Graded=graded)


def make_double_helix(first, second, *, first_end="End", second_end="Start", objective="normal",
                      weight=0.5, doc=None, name="DoubleHelix"):
    """DoubleHelix feature joining edge ``first`` = (obj, "EdgeN") to edge ``second``."""
    return _make(DoubleHelix, name, doc, Edges=[first, second], FirstEnd=first_end,
                 SecondEnd=second_end, Objective=objective, Weight=weight)


def make_compression_spring(mean_diameter=20.0, wire_diameter=2.0, free_length=50.0, active_coils=6.0, *,
                            ends="closed_ground", dead_coils=None, pitch="", handedness="right", doc=None,
                            name="CompressionSpring", **options):
    """CompressionSpring feature (``geomspline.springs.compression_spring``): ``pitch`` as
    text (``pitch_shape``: blank, an expression in u or u:pitch pairs), ``dead_coils``
    None: one closed coil per end; ``options``: ShearModulus, Density (kg/m^3), Transition."""
    return _make(CompressionSpring, name, doc, MeanDiameter=mean_diameter, WireDiameter=wire_diameter,
                 FreeLength=free_length, ActiveCoils=active_coils, Ends=ends, DeadCoils=dead_coils, Pitch=pitch,
                 Handedness=handedness, **options)


def make_scattered_surface(source, *, method="ThinPlate", power=2.0, radius=None, smoothing=0.0,
                           grid=option("surface", "grid").default, tolerance=option("surface", "tol").default,
                           doc=None, name="ScatteredSurface"):
    """ScatteredSurface feature: a B-spline face through scattered points z = F(x, y)
    (``radius`` None: every point counts in Shepard's method)."""
    return _make(ScatteredSurface, name, doc, Source=_links(source), Method=SURFACE_METHODS.get(method, method),
                 Power=power, Radius=radius, Smoothing=smoothing, Grid=grid, SurfaceTolerance=tolerance)


def make_curvature_plot(source, *, samples=16, scale=None, doc=None, name="CurvaturePlot"):
    """CurvaturePlot feature: the curvature comb of ``source``'s edges (``scale`` None: picked)."""
    return _make(CurvaturePlot, name, doc, Source=source, Samples=samples, Scale=scale)
