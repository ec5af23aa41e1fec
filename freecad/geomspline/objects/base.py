"""The base of the GeomSpline features (``Part::FeaturePython`` proxies).

Each proxy declares its properties (``properties``: the method options come from
``geomspline.app.options``, as for the command line and build123d), rebuilds ``obj.Shape``
in ``execute()`` from its linked source, and on bad input reports one line, marks the
object in error and keeps the last good shape.  Documents saved without the GUI or by
an older version are migrated in ``onDocumentRestored``; ``onChanged`` hides the
properties that do not apply.

A rebuild runs in three steps so that the task panel can run the slow middle one in a
worker thread: ``prepare`` reads the document (source points, parameters) into plain
values, ``compute`` (a static method: the library call, no FreeCAD object) turns them
into a result, and ``finish`` writes the result properties and builds the shape.  A
result the panel computed is kept under a fingerprint of its inputs (``Job.key``), so
the document recompute that follows takes it instead of computing again.

No GUI imports here (nor in the rest of ``objects``), so ``freecadcmd`` can recompute;
the GUI registers its view provider (``set_view_provider``) for documents saved without it."""

import hashlib
import sys
from collections import OrderedDict

import FreeCAD
import numpy as np

from geomspline.app.options import OPTIONS

from .properties import CHOICES, OUTPUT, SEGMENTS, Params

BOOK = "Wang & Wang, Computational Geometry"   # the chapter the methods follow ("§6.2")

# FreeCAD 1.0 and later print "<Label>: <message>" for a feature whose execute() raises;
# 0.20 prints only the traceback, so there the feature prints its own line first
_FREECAD_REPORTS = int(FreeCAD.Version()[0]) >= 1


class GeomSplineError(RuntimeError):
    """Raised from execute() so that FreeCAD marks the feature in error."""


_VIEW_PROVIDER = []   # the GUI's view provider class, once ``gui.viewprovider`` is loaded


def set_view_provider(factory):
    """Give restored features without a view provider (saved by freecadcmd)
    ``factory(vobj, icon)``: the GUI's hook, so that no document object imports GUI code."""
    _VIEW_PROVIDER[:] = [factory]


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


class Feature:
    """Common part: properties, stored choices, migration, error handling, the result
    cache of the task panel's previews, persistence."""

    ICON = ""
    ABOUT = ""         # what the method does, with the book's section (command tooltip, panel)
    METHOD = None      # the key of geomspline.app.options.OPTIONS its parameters come from
    PROPERTIES = ()
    OUTPUTS = (SEGMENTS,)
    THREADED = True    # compute() may run in a worker thread (no FreeCAD object in it)
    KEPT = 3           # results remembered (the panel's previews, the state it opened on)

    @classmethod
    def option_of(cls, prop):
        """The ``geomspline.app.options.Option`` behind property ``prop`` (None if none)."""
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
        for props, attr in ((self.PROPERTIES, 0), (self.OUTPUTS, OUTPUT)):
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
        if _VIEW_PROVIDER and FreeCAD.GuiUp and getattr(obj.ViewObject, "Proxy", None) is None:   # saved by freecadcmd
            _VIEW_PROVIDER[0](obj.ViewObject, self.ICON)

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
        parameters ``p`` (``Params``); ValueError for bad input."""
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
        size, args, context = self.prepare(obj, Params(obj, values))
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
