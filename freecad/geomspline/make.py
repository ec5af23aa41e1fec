"""Makers of the GeomSpline features: each adds a ``Part::FeaturePython`` with its proxy
(``objects``) and, with the GUI up, its view provider (``gui.viewprovider``) to a
document, the way FreeCAD's Draft keeps ``draftmake`` apart from ``draftobjects`` and
``draftviewproviders``.  Scripts and macros call these; ``gui.commands`` does too."""

import FreeCAD

from geomspline.app.options import option

from . import sources
from .objects.comb import CurvaturePlot
from .objects.helix import DoubleHelix, HelixSpline
from .objects.planar import ArcApproximation, BiarcSpline, FairedSpline
from .objects.spring import CompressionSpring
from .objects.surface import SURFACE_METHODS, ScatteredSurface

__all__ = ["make_biarc_spline", "make_faired_spline", "make_arc_approximation", "make_helix_spline",
           "make_double_helix", "make_compression_spring", "make_scattered_surface", "make_curvature_plot"]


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
        from .gui.viewprovider import ViewProvider
        ViewProvider(obj.ViewObject, proxy_class.ICON)
    return obj


def _closed_default(links):
    """Closed when the source is one closed wire; bad sources are reported by execute()."""
    try:
        return sources.source_points(links)[1]
    except ValueError:
        return False


def _spring(key):
    """The starting value of spring option ``key``."""
    return option("spring", key).initial


def make_biarc_spline(source, *, closed=None, lam=option("biarc", "lam").default, doc=None, name="BiarcSpline"):
    """BiarcSpline feature through the points of ``source`` (object, (obj, subs) or list)."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(BiarcSpline, name, doc, Source=links, Closed=closed, Lambda=lam)


def make_faired_spline(source, *, tolerance=option("fair", "tol").initial,
                       iterations=option("fair", "iterations").default, mu=option("fair", "mu").default,
                       lam=option("fair", "lam").default, noise=option("fair", "noise").default,
                       fixed_ends=option("fair", "fixed_ends").default, closed=None, doc=None, name="FairedSpline"):
    """FairedSpline feature: fair the source points within ``tolerance``, then a biarc spline
    (``iterations`` None: the automatic schedule, §6.2; ``noise`` None: estimated from the points)."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(FairedSpline, name, doc, Source=links, Closed=closed, Tolerance=tolerance,
                 Iterations=iterations, Mu=mu, Lambda=lam, Noise=noise, FixedEnds=fixed_ends)


def make_arc_approximation(source, *, tolerance=option("approx", "tol").initial,
                           min_radius=option("approx", "min_radius").default,
                           max_radius=option("approx", "max_radius").default,
                           min_length=option("approx", "min_length").default, closed=None, doc=None,
                           name="ArcApproximation"):
    """ArcApproximation feature: few arcs and lines within ``tolerance`` of the source points
    (a limit None: no limit)."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(ArcApproximation, name, doc, Source=links, Closed=closed, Tolerance=tolerance,
                 MinRadius=min_radius, MaxRadius=max_radius, MinLength=min_length)


def make_helix_spline(curvature="0.2", torsion="0.05", length=option("helix", "length").initial,
                      segments=option("helix", "segments").initial, *, let=(), graded=option("helix", "graded").default,
                      doc=None, name="HelixSpline"):
    """HelixSpline feature from curvature and torsion expressions in arc length s and the
    total ``length``, with ``let`` definitions ((name, expression) pairs, as ``HelixSpec``)."""
    return _make(HelixSpline, name, doc, Curvature=curvature, Torsion=torsion, Let=[f"{n} = {t}" for n, t in let],
                 Length=length, Segments=segments, Graded=graded)


def make_double_helix(first, second, *, first_end="End", second_end="Start",
                      objective=option("double_helix", "objective").default,
                      weight=option("double_helix", "weight").default, doc=None, name="DoubleHelix"):
    """DoubleHelix feature joining edge ``first`` = (obj, "EdgeN") to edge ``second``."""
    return _make(DoubleHelix, name, doc, Edges=[first, second], FirstEnd=first_end,
                 SecondEnd=second_end, Objective=objective, Weight=weight)


def make_compression_spring(mean_diameter=_spring("mean_diameter"), wire_diameter=_spring("wire_diameter"),
                            free_length=_spring("free_length"), active_coils=_spring("active_coils"), *,
                            ends=_spring("ends"), dead_coils=_spring("dead_coils"), pitch=_spring("pitch") or "",
                            handedness=_spring("handedness"), doc=None, name="CompressionSpring", **options):
    """CompressionSpring feature (``geomspline.springs.compression_spring``): ``pitch`` as
    text (``pitch_shape``: blank, an expression in u or u:pitch pairs), ``dead_coils``
    None: one closed coil per end; ``options``: ShearModulus, Density (kg/m^3), Transition."""
    return _make(CompressionSpring, name, doc, MeanDiameter=mean_diameter, WireDiameter=wire_diameter,
                 FreeLength=free_length, ActiveCoils=active_coils, Ends=ends, DeadCoils=dead_coils, Pitch=pitch,
                 Handedness=handedness, **options)


def make_scattered_surface(source, *, method=SURFACE_METHODS[option("surface", "method").default],
                           power=option("surface", "power").default, radius=option("surface", "radius").default,
                           smoothing=option("surface", "smoothing").default,
                           grid=option("surface", "grid").default, tolerance=option("surface", "tol").default,
                           doc=None, name="ScatteredSurface"):
    """ScatteredSurface feature: a B-spline face through scattered points z = F(x, y)
    (``radius`` None: every point counts in Shepard's method)."""
    return _make(ScatteredSurface, name, doc, Source=_links(source), Method=SURFACE_METHODS.get(method, method),
                 Power=power, Radius=radius, Smoothing=smoothing, Grid=grid, SurfaceTolerance=tolerance)


def make_curvature_plot(source, *, samples=16, scale=None, doc=None, name="CurvaturePlot"):
    """CurvaturePlot feature: the curvature comb of ``source``'s edges (``scale`` None: picked)."""
    return _make(CurvaturePlot, name, doc, Source=source, Samples=samples, Scale=scale)
