"""geomspline.app.options against the library: every default is the library's, every range is
what the library's own validation accepts (the bound itself when closed, not beyond it),
and the command line shows the same defaults."""

import inspect

import numpy as np
import pytest

from geomspline import approximate_arcs, biarc_interpolate, double_helix, fair_points, helix_spline_from_natural
from geomspline.cad.build123d import thin_plate_surface
from geomspline.cad.occ import surface_spline
from geomspline.app.cli import build_parser
from geomspline.app.options import KG_PER_M3, OPTIONS, option
from geomspline.scattered import ShepardInterpolator, ThinPlateSpline
from geomspline.springs import compression_spring

T = np.linspace(0.0, np.pi, 100)   # sagitta of a chord 1.3e-3: within every tolerance used
ARC = np.column_stack([np.cos(T), np.sin(T)]) * 10.0
RNG = np.random.default_rng(3)
XY = RNG.uniform(0.0, 1.0, (30, 2))
Z = np.sin(3 * XY[:, 0]) + XY[:, 1] ** 2

RUN = {   # method -> call of the library function with one option set
    "biarc": lambda kw: biarc_interpolate(ARC, **kw),
    "fair": lambda kw: fair_points(ARC, kw.pop("tol", 0.1), **kw),
    "approx": lambda kw: approximate_arcs(ARC, kw.pop("tol", 0.05), **kw),
    "helix": lambda kw: helix_spline_from_natural(lambda s: 0.2 + 0 * s, lambda s: 0.05 + 0 * s,
                                                  kw.pop("length", 30.0), kw.pop("segments", 4), **kw),
    "double_helix": lambda kw: double_helix([0, 0, 0], [1, 0, 0], [10, 5, 2], [0, 1, 0], **kw),
    "surface": lambda kw: surface_spline(
        (ShepardInterpolator(XY, Z, **{k: kw.pop(k) for k in ("power", "radius") if k in kw})
         if {"power", "radius"} & set(kw) else ThinPlateSpline(XY, Z, smoothing=kw.pop("smoothing", 0.0))),
        (0.0, 1.0, 0.0, 1.0), (kw.pop("grid", 8),) * 2, kw.pop("tol", 0.5)),
    "spring": lambda kw: compression_spring(**{"mean_diameter": 20.0, "wire_diameter": 2.0, "free_length": 50.0,
                                               "active_coils": 6.0, "tol": 1e-5, **kw}),
}
LIBRARY = {"biarc": [biarc_interpolate], "fair": [fair_points], "approx": [approximate_arcs],
           "helix": [helix_spline_from_natural], "double_helix": [double_helix],
           "surface": [ShepardInterpolator, ThinPlateSpline, thin_plate_surface], "spring": [compression_spring]}
# options of a front end (FreeCAD / command line) with no keyword of that name in the library
# (and the spring's density: kg/m^3 in the front ends, t/mm^3 in the library, test below)
FRONT_END_ONLY = {("fair", "fixed_ends"), ("surface", "method"), ("surface", "grid"), ("spring", "density")}
CASES = [(m, o) for m, opts in OPTIONS.items() for o in opts]


LIBRARY_CASES = [c for c in CASES if (c[0], c[1].key) not in FRONT_END_ONLY]
RANGED = [c for c in CASES if c[1].low is not None or c[1].high is not None]


@pytest.mark.parametrize("method, opt", LIBRARY_CASES, ids=[f"{m}.{o.key}" for m, o in LIBRARY_CASES])
def test_default_is_the_librarys(method, opt):
    params = [inspect.signature(f).parameters for f in LIBRARY[method]]
    found = [p[opt.key] for p in params if opt.key in p]
    assert found, f"{opt.key} is no keyword of {method}"
    for p in found:
        expected = inspect.Parameter.empty if opt.start is not None else opt.default
        assert p.default == expected, (method, opt.key, p.default)


@pytest.mark.parametrize("method, opt", RANGED, ids=[f"{m}.{o.key}" for m, o in RANGED])
def test_range_is_what_the_library_accepts(method, opt):
    step = 1 if opt.kind == "int" else 1e-9 * max(1.0, abs(opt.low or 0.0), abs(opt.high or 0.0))
    for bound, is_open, outward in ((opt.low, opt.low_open, -1), (opt.high, opt.high_open, +1)):
        if bound is None:
            continue
        beyond = bound if is_open else bound + outward * step
        with pytest.raises(ValueError):
            opt.check(beyond)
        with pytest.raises(ValueError):
            RUN[method]({opt.key: beyond})             # the library refuses it too
        if not is_open:
            assert opt.check(bound) == bound
            RUN[method]({opt.key: bound})              # and accepts the closed bound itself
    if opt.initial is not None:
        RUN[method]({opt.key: opt.check(opt.initial)})


def test_spring_density_is_the_librarys_in_kg_per_cubic_metre_and_the_tol_in_the_help_is_its():
    from geomspline.app.commands import SPRING_DEFAULT_TOL

    library = inspect.signature(compression_spring).parameters
    assert option("spring", "density").default * KG_PER_M3 == pytest.approx(library["density"].default, rel=1e-15)
    assert SPRING_DEFAULT_TOL == library["tol"].default


def test_command_line_defaults_are_the_options():
    parser = build_parser()
    sub = parser._subparsers._group_actions[0].choices
    flags = {("biarc", "lam"): ("biarc", "lam"), ("fair", "iterations"): ("fair", "iterations"),
             ("fair", "noise"): ("fair", "noise"),
             ("approx", "min_radius"): ("approx", "min_radius"), ("surface", "power"): ("surface", "power"),
             ("surface", "smoothing"): ("surface", "smoothing"), ("surface", "tol"): ("surface", "tol")}
    for (command, dest), (method, key) in flags.items():
        assert sub[command].get_default(dest) == option(method, key).default, (command, dest)


def _defaults(function):
    return {k: p.default for k, p in inspect.signature(function).parameters.items()}


def test_the_options_defaults_are_the_signatures():
    """Every option with a library keyword reads its default from that keyword's signature."""
    from geomspline.app.options import signature_default
    from geomspline.app.workflows import SurfaceRun
    from geomspline.scattered import make_interpolator

    assert option("fair", "mu").default == signature_default(fair_points, "mu")
    assert option("surface", "method").default == signature_default(make_interpolator, "method")
    assert (option("surface", "grid").default, option("surface", "tol").default) == \
        (_defaults(SurfaceRun.fit)["grid"], _defaults(SurfaceRun.fit)["tol"])
    assert option("spring", "density").default == 7850.0   # 7.85e-9 t/mm^3, in kg/m^3


def test_every_command_line_default_is_the_options():
    sub = build_parser()._subparsers._group_actions[0].choices
    for command, method in (("biarc", "biarc"), ("fair", "fair"), ("approx", "approx"), ("surface", "surface")):
        for o in OPTIONS[method]:
            dest = {"surface": {"method": "method"}}.get(command, {}).get(o.key, o.key)
            if sub[command].get_default(dest) is None and o.default is not None:
                continue
            if o.key == "grid":
                assert sub[command].get_default("grid") == (o.default, o.default)
            elif o.key != "tol" or command == "surface":
                assert sub[command].get_default(dest) == o.default, (command, o.key)


# FreeCAD's makers: keyword -> (method, option key); each starts as the option's ``initial``
MAKERS = {
    "make_biarc_spline": {"lam": ("biarc", "lam")},
    "make_faired_spline": {"tolerance": ("fair", "tol"), "iterations": ("fair", "iterations"), "mu": ("fair", "mu"),
                           "lam": ("fair", "lam"), "noise": ("fair", "noise"), "fixed_ends": ("fair", "fixed_ends")},
    "make_arc_approximation": {"tolerance": ("approx", "tol"), "min_radius": ("approx", "min_radius"),
                               "max_radius": ("approx", "max_radius"), "min_length": ("approx", "min_length")},
    "make_helix_spline": {"length": ("helix", "length"), "segments": ("helix", "segments"),
                          "graded": ("helix", "graded")},
    "make_double_helix": {"objective": ("double_helix", "objective"), "weight": ("double_helix", "weight")},
    "make_compression_spring": {k: ("spring", k) for k in ("mean_diameter", "wire_diameter", "free_length",
                                                           "active_coils", "ends", "dead_coils", "handedness")},
    "make_scattered_surface": {"power": ("surface", "power"), "radius": ("surface", "radius"),
                               "smoothing": ("surface", "smoothing"), "grid": ("surface", "grid"),
                               "tolerance": ("surface", "tol")},
}


def test_freecad_makers_start_at_the_options():
    """The makers' keyword defaults (read without FreeCAD: its modules stubbed for the import)."""
    import importlib
    import sys
    from unittest import mock

    saved = {m: sys.modules.pop(m) for m in list(sys.modules)
             if m in ("FreeCAD", "Part") or m.startswith("freecad.geomspline")}
    try:
        sys.modules.update(FreeCAD=mock.MagicMock(), Part=mock.MagicMock())
        make = importlib.import_module("freecad.geomspline.make")
        for maker, keys in MAKERS.items():
            found = _defaults(getattr(make, maker))
            for keyword, (method, key) in keys.items():
                assert found[keyword] == option(method, key).initial, (maker, keyword)
        surface = _defaults(make.make_scattered_surface)["method"]
        assert make.SURFACE_METHODS[option("surface", "method").default] == surface
    finally:
        for m in [m for m in sys.modules if m in ("FreeCAD", "Part") or m.startswith("freecad.geomspline")]:
            del sys.modules[m]
        sys.modules.update(saved)


@pytest.mark.extras
def test_build123d_and_cadquery_keywords_default_to_the_signatures():
    pytest.importorskip("build123d")
    pytest.importorskip("cadquery")
    from geomspline.cad import build123d as gb
    from geomspline.cad import cadquery as gq

    assert _defaults(gb.BiarcSpline.__init__)["lam"] == _defaults(biarc_interpolate)["lam"]
    assert _defaults(gq.biarcSpline)["lam"] == _defaults(biarc_interpolate)["lam"]
    spring = _defaults(gb.CompressionSpring.__init__)
    for key in ("ends", "dead_coils", "pitch", "handedness"):
        assert spring[key] == _defaults(compression_spring)[key], key
    grid = option("surface", "grid").default
    for function in (gb.thin_plate_surface, gq.thinPlateSurface):
        assert _defaults(function)["shape"] == (grid, grid)
        assert _defaults(function)["tol"] == option("surface", "tol").default
