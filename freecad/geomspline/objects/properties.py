"""The property mini-language of the features: rows (type, name, group, documentation,
default) made from the library's options (``geomspline.app.options``), the stored choices
that stand for "automatic" / "no limit", and the rows several features share."""

from typing import NamedTuple

import FreeCAD

from geomspline.app.options import option

_TYPES = {"length": "App::PropertyLength", "angle": "App::PropertyAngle", "float": "App::PropertyFloat",
          "int": "App::PropertyInteger",
          "bool": "App::PropertyBool", "choice": "App::PropertyEnumeration", "text": "App::PropertyString"}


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


def choice_row(value, label, start, doc, group, shown=""):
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


def option_rows(method, key, group, *, choices=None):
    """Property rows of the library option ``key`` of ``method`` (``geomspline.app.options``):
    where the library's default is None, the stored choice standing for it, then the value."""
    o = option(method, key)
    doc = f"{o.doc.split(' (none:')[0]} ({o.range_text()})"
    if o.kind == "choice":
        return ((_TYPES[o.kind], o.prop, group, doc, list(choices or o.choices)),)
    if o.kind == "text":
        return ((_TYPES[o.kind], o.prop, group, doc, o.initial or ""),)
    if o.initial is None:
        label, start, what, *shown = _NONE[method, key]
        return (choice_row(o.prop, label, start, what, group, *shown), (_TYPES[o.kind], o.prop, group, doc, start))
    return ((_TYPES[o.kind], o.prop, group, doc, o.initial),)


def param_value(p, cls, prop):
    """Library value of parameter ``prop``: None when its choice ("automatic", "no limit") is made."""
    choice = cls.choice_of(prop)
    return None if choice is not None and getattr(p, choice.prop) else getattr(p, prop)


class Params:
    """The parameters of a feature as plain values (quantities as floats in mm / deg):
    ``values`` (the task panel's fields, not written yet) before the properties."""

    def __init__(self, obj, values=None):
        self._obj, self._values = obj, values or {}

    def __getattr__(self, name):
        v = self._values[name] if name in self._values else getattr(self._obj, name)
        return v.Value if isinstance(v, FreeCAD.Units.Quantity) else v


SOURCE = ("App::PropertyLinkSubList", "Source", "Source",
          "Sketch, Draft wire, points object or vertices giving the points, in order", None)
CLOSED = ("App::PropertyBool", "Closed", "Spline",
          "Closed curve: the last point joins the first", False)
OUTPUT = 8  # App::Prop_Output: setting it in execute() does not touch the object
SEGMENTS = ("App::PropertyInteger", "SegmentCount", "Result", "Number of edges built", 0)
POINTS = ("App::PropertyInteger", "PointCount", "Result", "Number of source points", 0)
LINES_ARCS = (("App::PropertyInteger", "Lines", "Result", "Straight segments built", 0),
              ("App::PropertyInteger", "Arcs", "Result", "Circular arcs built", 0))


def length_text(quantity):
    """A length in the user's unit schema, unless its rounding hides the value (then mm)."""
    v = float(quantity.Value)
    shown = quantity.UserString
    try:
        back = FreeCAD.Units.Quantity(shown).getValueAs("mm").Value
    except Exception:
        back = None
    return shown if back is not None and abs(back - v) <= 0.01 * abs(v) else f"{v:.3g} mm"


def positive(value, name="Tolerance"):
    """``value`` as a float, ValueError naming ``name`` unless it is > 0."""
    value = float(value)
    if not value > 0:
        raise ValueError(f"{name} must be > 0, got {value:g}")
    return value
