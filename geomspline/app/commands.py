"""The ``geomspline`` command: fair, biarc, approx, helix, spring, surface, report, demo,
freecad-install.

Each subcommand reads a point file (``geomspline.formats``), runs one algorithm and writes
the output its extension names; ``--plot FILE.png`` adds a figure.  User errors print
one line ``geomspline: error: ...`` and exit with status 2; the warnings of a run that
succeeds print one line each, ``geomspline: warning: ...``.
"""

import argparse
import sys
import time
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .console import (Progress, SpringSummary, Summary, UserError, fair_curve, fairness_notes, need_ocp, sample_on_grid,
                      surface_face)
from ..formats import ARC_FILES, GCODE_SUFFIXES, WRITE_FORMATS, InputError, read, read_points, write, write_points
from .specs import MAX_SEGMENTS, HelixSpec, load_helix_spec, load_spring_spec
from ..springs import compression_spring
from .options import OPTIONS, cli_kwargs, option, signature_default
from .workflows import SPRING_AXIS_SAMPLES, helix_from_spec, helix_points, spring_keywords, surface_bounds
from . import arcweld as weld_command

__all__ = ["main"]

CURVE_OUTPUTS = WRITE_FORMATS
SHAPE_OUTPUTS = (".csv", ".step", ".stp", ".brep")


# -- output ---------------------------------------------------------------------------------
def _suffix(path, allowed, what):
    ext = Path(path).suffix.lower()
    if ext not in allowed:
        raise UserError(f"{path}: unknown output kind {ext or '(none)'!r} for {what}; use one of {', '.join(allowed)}")
    return ext


def write_spline(spline, path, *, chord_tol=None, feed=None, notes=None, **export):
    """``geomspline.formats.write`` with the command's checks: a known extension, OCP
    for STEP/BREP, and the note of a G-code program written without ``feed``."""
    ext = _suffix(path, CURVE_OUTPUTS, "a curve")
    from ..formats import FeedWarning

    if ext in (".step", ".stp", ".brep"):
        need_ocp(f"{ext} output")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FeedWarning)
        write(spline, path, chord_tol=chord_tol, feed=feed, **export)
    for w in caught:
        if issubclass(w.category, FeedWarning) and notes is not None:
            notes.append(f"{w.message} (set it with --feed)")
    return path


def export_options(args):
    """The file options of a curve command's arguments (see ``write_spline``)."""
    return {"units": getattr(args, "units", None), "digits": getattr(args, "digits", None),
            "plane": getattr(args, "plane", None), "laser": getattr(args, "laser", None),
            "program_end": getattr(args, "program_end", None)}


# -- subcommands ----------------------------------------------------------------------------
def _read(args):
    return read(args.input, columns=args.columns)


@contextmanager
def _geometry(path):
    """Name the input file (if any) in the ValueErrors of the geometry code."""
    try:
        yield
    except InputError:
        raise
    except ValueError as exc:
        if path is None:
            raise
        raise InputError(path, str(exc)) from None


def cmd_fair(args):
    check_output_options(args)
    curve = _read(args)
    closed = args.closed or curve.closed
    start = time.perf_counter()
    with _geometry(args.input):
        result = fair_curve(curve.points, args.tol, closed=closed, iterations=args.iterations, noise=args.noise,
                            quiet=args.quiet)
    moved = result.points
    summary = Summary("fair", len(moved), len(result.spline), result.max_displacement, f" (tol {args.tol:g})",
                      (result.inflections_before, result.inflections_after))
    summary.notes += fairness_notes(result)
    if args.output:
        if Path(args.output).suffix.lower() == ".csv":
            write_points(args.output, moved)
        else:
            write_spline(result.spline, args.output, feed=args.feed, notes=summary.notes, **export_options(args))
        summary.outputs.append(args.output)
    if args.plot:
        from .plots import curve_figure

        curve_figure(args.plot, curve.points, result.spline, after=moved, tol=args.tol, closed=closed,
                     title=f"fair {Path(args.input).name}, tol {args.tol:g}", fairing=result)
        summary.outputs.append(args.plot)
    summary.seconds = time.perf_counter() - start
    return summary


def _spline_command(args, name, build, tol=None):
    """A curve command: ``build(points, closed)`` gives the workflow's ``CurveRun``."""
    check_output_options(args)
    curve = _read(args)
    closed = args.closed or curve.closed
    start = time.perf_counter()
    with _geometry(args.input):
        run = build(curve.points, closed)
    spline = run.spline
    summary = Summary(name, len(curve.points), len(spline), run.deviation, "", run.inflections)
    added = summary.inflections[1] - summary.inflections[0]
    if name == "biarc" and added > 0:
        summary.notes.append(f"{added} inflections added: a G1 curve must add them beside points that turn between "
                             "straight runs and at sharp corners (approx keeps corners and lines)")
    if args.output:
        write_spline(spline, args.output, chord_tol=args.chord_tol, feed=args.feed, notes=summary.notes,
                     tol=tol, **export_options(args))
        summary.outputs.append(args.output)
    if args.plot:
        from .plots import curve_figure

        curve_figure(args.plot, curve.points, spline, closed=closed, title=f"{name} {Path(args.input).name}")
        summary.outputs.append(args.plot)
    summary.seconds = time.perf_counter() - start
    return summary


def cmd_biarc(args):
    from .workflows import biarc_curve

    return _spline_command(args, "biarc", lambda p, closed: biarc_curve(p, closed=closed, lam=args.lam))


def cmd_approx(args):
    from .workflows import arc_curve

    faired = []

    def build(raw, closed):
        p = raw
        if args.fair:  # fair the noisy points first, then approximate the faired ones
            faired.append(fair_curve(p, args.fair, closed=closed, quiet=args.quiet))
            p = faired[0].points
        bar = Progress("approx", quiet=args.quiet)  # a bar on a terminal only: errors stay one line
        try:
            run = arc_curve(p, args.tol, closed=closed, min_radius=args.min_radius, max_radius=args.max_radius,
                            min_length=args.min_length, reference=args.reference, corner_angle=args.corner_angle,
                            corners=() if args.no_corners else None, progress=bar)
        finally:
            bar.close()
        return run if not faired else type(run).of(raw, run.spline, closed)  # the input's inflections

    summary = _spline_command(args, "approx", build, tol=args.tol)  # G-code stays within tol
    summary.deviation_note = f" (tol {args.tol:g}, certified)"
    if faired:
        moved = faired[0].max_displacement
        summary.deviation_note = f" (tol {args.tol:g}, certified, of the faired points)"
        summary.notes.insert(0, f"faired first: points moved up to {moved:.3g} (--fair {args.fair:g}), so the arcs "
                                f"are within {moved + summary.deviation:.3g} of the input")
    return summary


@contextmanager
def _option_names():
    """Name the command's options in the errors of the natural equations (``--curvature: ...``)."""
    from ..helix import EquationError

    try:
        yield
    except EquationError as exc:
        raise UserError(f"--{exc}") from None


def _helix_from_args(args):
    """The HelixSpec of ``--spec`` with the options given on the command line on top."""
    spec = load_helix_spec(args.spec) if args.spec else {}
    lets = [(k, str(v)) for k, v in spec.get("let", {}).items()]
    for item in args.let or []:
        name, eq, text = item.partition("=")
        if not eq:
            raise UserError(f"--let {item!r}: expected NAME=EXPRESSION")
        lets = [(n, t) for n, t in lets if n != name.strip()] + [(name.strip(), text)]
    values = {}
    for key in ("curvature", "torsion", "length", "segments", "wire_radius"):
        v = getattr(args, key)
        values[key] = v if v is not None else spec.get(key)
    missing = [k for k in ("curvature", "torsion", "length", "segments") if values[k] is None]
    if missing:
        raise UserError(f"helix needs --{missing[0]} (or a --spec file giving it)")
    helix_spec = HelixSpec(values["curvature"], values["torsion"], values["length"], values["segments"],
                           let=tuple(lets), graded=bool(args.graded or spec.get("graded", False)),
                           wire_radius=values["wire_radius"])
    with _option_names():
        helix_spec.equations()   # the expressions' errors before any work
    return helix_spec


def cmd_helix(args):
    spec = _helix_from_args(args)
    length, segments = spec.length, spec.segments
    start = time.perf_counter()
    with _geometry(args.spec), _option_names():
        run = helix_from_spec(spec)
    helix = run.helix
    summary = Summary("helix", segments + 1, segments, run.deviation, " (against an 8x finer spline)")
    if args.output:
        ext = _suffix(args.output, SHAPE_OUTPUTS, "a helix spline")
        if ext == ".csv":
            write_points(args.output, run.axis_points())
        else:
            from ..cad.occ import helix_spline_shape

            need_ocp(f"{ext} output")
            write(helix_spline_shape(helix, spec.wire_radius), args.output)
        summary.outputs.append(args.output)
    if args.plot:
        from .plots import helix_figure

        helix_figure(args.plot, helix, title=f"helix spline, {segments} segments, length {length:g}")
        summary.outputs.append(args.plot)
    summary.seconds = time.perf_counter() - start
    return summary


SPRING_REQUIRED = ("mean_diameter", "wire_diameter", "free_length", "active_coils")
SPRING_DEFAULT_TOL = signature_default(compression_spring, "tol")   # a fraction of D


def _spring_from_args(args):
    """``compression_spring`` keywords from ``--spec`` with the command-line options on top."""
    spec = load_spring_spec(args.spec) if args.spec else {}
    values = {}
    for key in (*(o.key for o in OPTIONS["spring"]), "tol"):
        v = getattr(args, key)
        values[key] = v if v is not None else spec.get(key)
    missing = [k for k in SPRING_REQUIRED if values[k] is None]
    if missing:
        raise UserError(f"spring needs --{missing[0].replace('_', '-')} (or a --spec file giving it)")
    kwargs = {k: v for k, v in values.items() if v is not None}
    for o in OPTIONS["spring"]:
        if o.key in kwargs and o.key != "pitch":
            try:
                kwargs[o.key] = o.check(kwargs[o.key])
            except ValueError as exc:
                raise UserError(f"{'--' + o.key.replace('_', '-') if getattr(args, o.key) is not None else args.spec}: "
                                f"{exc}") from None
    with _geometry(args.spec if args.pitch is None else None):
        return spring_keywords(kwargs)


def cmd_spring(args):
    for path, what in ((args.output, "a spring"), (args.centerline, "a spring's centreline")):
        if path:
            _suffix(path, SHAPE_OUTPUTS, what)
            if Path(path).suffix.lower() != ".csv":
                need_ocp(f"{Path(path).suffix.lower()} output")
    kwargs = _spring_from_args(args)
    start = time.perf_counter()
    with _geometry(args.spec):
        spring = compression_spring(**kwargs)
    summary = SpringSummary(spring)
    for note in (spring.touching, spring.buckling):
        if note:
            summary.notes.append(note)
    if args.load is not None:
        summary.notes.append(f"at {args.load:g} N: deflection {args.load / spring.rate:.4g} mm, stress "
                             f"{float(spring.shear_stress(args.load)):.4g} MPa"
                             + (" (beyond solid height)" if args.load / spring.rate > spring.max_deflection else ""))
    if args.output:
        if Path(args.output).suffix.lower() == ".csv":
            write_points(args.output, spring.pitch_table(), header=("turns", "z", "pitch"))
        else:
            from ..cad.occ_spring import spring_solid

            write(spring_solid(spring), args.output)
        summary.outputs.append(args.output)
    if args.centerline:
        if Path(args.centerline).suffix.lower() == ".csv":
            write_points(args.centerline, helix_points(spring.centerline, SPRING_AXIS_SAMPLES))
        else:
            write(spring.centerline, args.centerline)
        summary.outputs.append(args.centerline)
    if args.plot:
        from .plots import helix_figure

        helix_figure(args.plot, spring.centerline, title=f"spring centreline: {spring!r}")
        summary.outputs.append(args.plot)
    summary.seconds = time.perf_counter() - start
    return summary


def cmd_surface(args):
    if getattr(args, "tiled", False):  # (``report`` on surface data comes here without it)
        from .cli_tiled import cmd_surface_tiled

        return cmd_surface_tiled(args)
    if args.input.lower().endswith((".las", ".laz")):
        raise UserError(f"{args.input}: LAS/LAZ point clouds are read with --tiled")
    from .workflows import scattered_surface

    xyz = read_points(args.input, columns=args.columns, dim=3, min_points=3)
    try:
        bounds, notes = surface_bounds(xyz, args.bounds, name="--bounds")
    except ValueError as exc:
        raise UserError(str(exc)) from None
    start = time.perf_counter()
    with _geometry(args.input):
        run = scattered_surface(xyz, args.method, power=args.power, radius=args.radius, smoothing=args.smoothing,
                                bounds=bounds)
        interp = run.interpolator
        summary = Summary(f"surface ({args.method})", run.count, None, run.residual, " at the data points",
                          notes=notes)
        if run.large:
            summary.notes.append("large-data mode: local thin-plate splines blended by a partition of unity")
        if args.output:
            ext = _suffix(args.output, SHAPE_OUTPUTS, "a surface")
            if ext == ".csv":
                write_points(args.output, sample_on_grid(interp, bounds, args.grid, quiet=args.quiet))
            else:
                need_ocp(f"{ext} output")
                face, deviation = surface_face(interp, bounds, args.grid, args.tol, quiet=args.quiet, what=run.what)
                write(face, args.output)
                summary.notes.append(f"B-spline face within {deviation:.3g} of the interpolant (tol {args.tol:g})")
            summary.outputs.append(args.output)
    if args.plot:
        from .plots import surface_figure

        surface_figure(args.plot, interp, bounds, xyz, title=f"{args.method} surface of {Path(args.input).name}")
        summary.outputs.append(args.plot)
    summary.seconds = time.perf_counter() - start
    return summary


def _is_surface_data(path, columns):
    if Path(path).suffix.lower() in (".dxf",) + ARC_FILES:
        return False
    try:
        xyz = read_points(path, columns=columns, dim=3)
    except InputError:
        return False
    return bool(np.ptp(xyz[:, 2]) > 0)


def cmd_report(args):
    """Figures and figures-as-text for a curve (faired when --tol is given) or surface data."""
    args.output = None
    args.plot = args.plot or f"{Path(args.input).stem}-report.png"
    xyz_columns = args.columns if args.columns and len(args.columns) == 3 else None
    if _is_surface_data(args.input, xyz_columns):
        args.columns = xyz_columns
        return cmd_surface(args)
    if args.columns is not None and len(args.columns) != 2:
        raise UserError("--columns: a curve report needs two columns")
    return cmd_fair(args) if args.tol else cmd_biarc(args)


def cmd_freecad_install(args):
    from .freecad_install import install

    try:
        folders = install(args.mod_dir)
    except OSError as exc:  # FileExistsError: a GeomSpline folder it did not make
        raise UserError(str(exc)) from None
    for folder in folders:
        print(f"installed the GeomSpline workbench in {folder}")
    return None


def cmd_demo(args):
    from .demo import run_demo

    out = Path(args.out)
    entries, seconds = run_demo(out, quiet=args.quiet)
    files = sum(len(e.outputs) for e in entries)
    if not args.quiet:
        print(f"demo: {files} files in {out}, listed in {out / 'index.md'}, {seconds:.1f} s")


# -- argument parsing -----------------------------------------------------------------------
def _columns(text):
    try:
        cols = [int(c) for c in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected column numbers like 0,1 -- got {text!r}") from None
    if any(c < 0 for c in cols):
        raise argparse.ArgumentTypeError("column numbers start at 0")
    return cols


def _positive(text):
    return _number(text, lambda v: v > 0, "> 0")


def _non_negative(text):
    return _number(text, lambda v: v >= 0, ">= 0")


def _number(text, allowed, what):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (np.isfinite(v) and allowed(v)):
        raise argparse.ArgumentTypeError(f"must be a number {what}, got {text!r}")
    return v


def _pair(text, example):
    """NX,NY (or NXxNY) as two integers."""
    try:
        nx, ny = (int(v) for v in text.lower().replace("x", ",").split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NX,NY (e.g. {example}), got {text!r}") from None
    return nx, ny


def _grid(text):
    nx, ny = _pair(text, "33,33")
    if nx < 4 or ny < 4:
        raise argparse.ArgumentTypeError("a grid needs at least 4 x 4 points")
    if nx > MAX_GRID or ny > MAX_GRID:
        raise argparse.ArgumentTypeError(f"a grid has at most {MAX_GRID} points a side, got {nx}x{ny}")
    return nx, ny


def _tiles(text):
    nx, ny = _pair(text, "4,4")
    if nx < 1 or ny < 1:
        raise argparse.ArgumentTypeError("tiles need at least 1 x 1")
    return nx, ny


def _bounds_arg(text):
    try:
        b = tuple(float(v) for v in text.split(","))
    except ValueError:
        b = ()
    if len(b) != 4 or not (b[0] < b[1] and b[2] < b[3]):
        raise argparse.ArgumentTypeError(f"expected XMIN,XMAX,YMIN,YMAX with min < max, got {text!r}")
    return b


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``geomspline CMD: error: ...``, status 2), no usage dump."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message.splitlines()[0]}\n")


# bounds on counts typed by users: beyond them a run would take hours or all memory
# (MAX_SEGMENTS, of a helix spec, comes from geomspline.app.specs)
MAX_ITERATIONS = 100_000
MAX_GRID = 4097


def _count(low, high, what):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number of {what}, got {text!r}") from None
        if not low <= v <= high:
            raise argparse.ArgumentTypeError(f"{what} must be in [{low:,}, {high:,}], got {v:,}")
        return v
    return parse


class _Help(argparse.HelpFormatter):
    """Help that states every default (argparse's ArgumentDefaultsHelpFormatter, but only
    where there is one and the text does not already say it)."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if (text and action.option_strings and default is not None and default is not False
                and default != argparse.SUPPRESS and "default" not in text):
            value = ",".join(map(str, default)) if isinstance(default, (tuple, list)) else f"{default}"
            text += f" (default: {value.replace('%', '%%')})"
        return text


# options that only G-code output uses, and the one only .csv output uses
GCODE_OPTIONS = ("feed", "digits", "plane", "laser", "program_end")
GCODE_OUTPUTS = GCODE_SUFFIXES


def check_output_options(args):
    """Refuse, before any work, file options the output kind has no use for, and G-code
    options out of range (``geomspline.formats.gcode.check_options``)."""
    if not getattr(args, "output", None):
        return
    ext = Path(args.output).suffix.lower()
    given = [k for k in GCODE_OPTIONS if getattr(args, k, None) is not None]
    if given and ext not in GCODE_OUTPUTS:
        flag = "--" + given[0].replace("_", "-")
        raise UserError(f"{flag} is a G-code option: it does nothing for {ext or 'this'} output "
                        f"(write {', '.join(GCODE_OUTPUTS)})")
    if getattr(args, "chord_tol", None) is not None and ext != ".csv":
        raise UserError(f"--chord-tol is the sampling of .csv output: it does nothing for {ext or 'this'} output")
    if ext in GCODE_OUTPUTS:
        from ..formats.gcode import check_options

        options = {k: v for k, v in export_options(args).items() if v is not None}
        try:
            check_options(**options)
        except ValueError as exc:
            raise UserError(str(exc)) from None


def build_parser():
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary line")
    common.add_argument("--debug", action="store_true", help="show tracebacks instead of one-line errors")
    curve_in = argparse.ArgumentParser(add_help=False)
    curve_in.add_argument("input", help="point file: .csv, .xyz/.txt (x y [z]), .dxf (first polyline), .svg or "
                          "G-code (first path, sampled on its lines and arcs)")
    curve_in.add_argument("--columns", type=_columns, help="0-based columns to read, e.g. 1,2")
    curve_in.add_argument("--closed", action="store_true", help="the points form a closed curve")
    curve_out = argparse.ArgumentParser(add_help=False)
    curve_out.add_argument("-o", "--output", help="output file: " + " ".join(CURVE_OUTPUTS))
    curve_out.add_argument("--plot", metavar="FILE.png", help="also write a figure")
    files = curve_out.add_argument_group("file options (DXF, SVG, G-code, STEP)")
    files.add_argument("--units", choices=("mm", "inch"), help="unit of the data: DXF $INSUNITS, SVG size, "
                       "G21/G20, STEP unit (default mm)")
    files.add_argument("--feed", type=_positive, help="G-code feed rate, units/min (default 500 mm/min or "
                       "20 in/min, with a note)")
    files.add_argument("--digits", type=int, help="G-code decimals (default 4 mm / 5 inch; approx adds "
                       "more when rounding would leave --tol)")
    files.add_argument("--plane", choices=("xy", "zx", "yz"), help="G-code plane: G17 (default), G18, G19")
    files.add_argument("--laser", type=float, metavar="POWER", help="G-code for a laser: M4 SPOWER on each "
                       "contour, M5 after it")
    files.add_argument("--program-end", choices=("M2", "M30"), help="G-code program end (default M2)")
    curve_out.add_argument("--chord-tol", type=_positive, help="sampling tolerance of .csv output")

    parser = _Parser(
        prog="geomspline", description="Geometric splines for CAD/CAM: fair and approximate point sets "
        "with lines and arcs, build helix splines and scattered-data surfaces, write CSV, DXF, SVG, "
        "G-code and STEP.", epilog="Run 'geomspline COMMAND -h' for a command's options; "
        "'geomspline demo' runs them all on the bundled examples. Sections (§) are those of Wang & Wang, "
        "Computational Geometry, chapter 6.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name, help, description=None, **kw):
        """A subcommand whose page opens with a description (its help line by default)."""
        return sub.add_parser(name, help=help, description=description or help[0].upper() + help[1:] + ".",
                              formatter_class=_Help, **kw)

    p = command("fair", parents=[common, curve_in, curve_out],
                       help="fair noisy points within a tolerance: fewer inflections, even curvature (§6.2)",
                       description="Fair the points within --tol; .csv output holds the moved points, "
                       "the other kinds the biarc spline through them.")
    p.add_argument("--tol", type=_positive, required=True, help=cli_kwargs("fair", "tol")["help"])
    p.add_argument("--iterations", type=_count(0, MAX_ITERATIONS, "iterations"),
                   help=f"{option('fair', 'iterations').doc} (in [0, {MAX_ITERATIONS:,}])")
    p.add_argument("--noise", type=_non_negative, **cli_kwargs("fair", "noise"))
    p.set_defaults(func=cmd_fair)

    p = command("biarc", parents=[common, curve_in, curve_out],
                help="biarc spline through the points with optimal tangents (§6.1)",
                description="Biarc spline through the points with optimal tangents (§6.1): .csv output samples "
                "it, the other kinds write its arcs.  Shape-preserving (no inflection the points do not have) "
                "except beside a point that turns between straight runs and at sharp corners, where a G1 "
                "curve must add them: use approx, which keeps corners, for such drawings.")
    p.add_argument("--lam", type=_positive, **cli_kwargs("biarc", "lam"))
    p.set_defaults(func=cmd_biarc)

    p = command("approx", parents=[common, curve_in, curve_out],
                help="fewest lines and arcs within a tolerance of the points",
                description="Fewest lines and arcs within --tol of the points, certified, corners kept sharp: "
                "the path a G2/G3 controller runs.  Noisy points: fair them first (--fair TOL).")
    p.add_argument("--tol", type=_positive, required=True, help=cli_kwargs("approx", "tol")["help"])
    p.add_argument("--min-radius", type=_positive, **cli_kwargs("approx", "min_radius"))
    p.add_argument("--max-radius", type=_positive, **cli_kwargs("approx", "max_radius"))
    p.add_argument("--min-length", type=_positive, **cli_kwargs("approx", "min_length"))
    p.add_argument("--reference", choices=option("approx", "reference").choices, **cli_kwargs("approx", "reference"))
    p.add_argument("--corner-angle", type=_positive, metavar="DEG", **cli_kwargs("approx", "corner_angle"))
    p.add_argument("--no-corners", action="store_true", help="G1 throughout: keep no corner sharp")
    p.add_argument("--fair", type=_positive, metavar="TOL", help="fair the points within TOL first (as the fair "
                   "command does), then approximate the faired points: for noisy points")
    p.set_defaults(func=cmd_approx)

    p = command("helix", parents=[common],
                       help="helix spline from curvature and torsion in s (§6.3.2)")
    p.add_argument("--spec", help="JSON file with curvature, torsion, length, segments, let, wire_radius")
    p.add_argument("--curvature", help="expression in s, e.g. '0.1 + 0.01*s'")
    p.add_argument("--torsion", help="expression in s")
    p.add_argument("--length", type=_positive, help="arc length")
    p.add_argument("--segments", type=_count(1, MAX_SEGMENTS, "segments"),
                   help=f"number of helix segments (in [1, {MAX_SEGMENTS:,}])")
    p.add_argument("--graded", action="store_true", help="grade the pieces by the local error (else equal)")
    p.add_argument("--let", action="append", metavar="NAME=EXPR", help="a definition usable in the expressions")
    p.add_argument("--wire-radius", type=_positive, help="sweep a circle of this radius (STEP/BREP output)")
    p.add_argument("-o", "--output", help="output file: " + " ".join(SHAPE_OUTPUTS))
    p.add_argument("--plot", metavar="FILE.png", help="also write a figure")
    p.set_defaults(func=cmd_helix)

    p = command("spring", parents=[common],
                help="helical compression spring: closed and ground ends, variable pitch (§6.3.2)",
                description="Compression spring whose centreline is a G2 helix spline (§6.3.2): exact helices "
                "where the pitch is constant, C2 pitch blends, ground ends at 0 and the free length.  -o writes "
                "the solid (STEP/BREP; .csv: the pitch table), --centerline the centreline as one wire.  A --spec "
                "JSON file gives any of the options below (by their keyword names); options given here win.")
    p.add_argument("--spec", help="JSON file with mean_diameter, wire_diameter, free_length, active_coils and any "
                   "option below")
    for o in OPTIONS["spring"]:
        kind = {"choice": {"choices": o.choices}, "text": {}}.get(o.kind, {"type": _positive})
        default = "" if o.default is None else f"; default {o.default}"
        p.add_argument("--" + o.key.replace("_", "-"), default=None, **kind,
                       help=f"{o.doc} ({o.range_text()}{default})".replace("%", "%%"))
    p.add_argument("--tol", type=_positive, help="largest distance of the centreline from its design where the pitch "
                   f"varies, as a fraction of the mean diameter (default {SPRING_DEFAULT_TOL:g})")
    p.add_argument("--load", type=_positive, metavar="N", help="also report deflection and stress at this axial load")
    p.add_argument("-o", "--output", help="the solid: .step .stp .brep; .csv: the pitch table (turns, z, pitch)")
    p.add_argument("--centerline", metavar="FILE", help="the centreline as one wire: .step .stp .brep; .csv: points")
    p.add_argument("--plot", metavar="FILE.png", help="also write a figure of the centreline")
    p.set_defaults(func=cmd_spring)

    surface_opts = argparse.ArgumentParser(add_help=False)
    surface_opts.add_argument("--method", choices=option("surface", "method").choices, **cli_kwargs("surface", "method"))
    surface_opts.add_argument("--power", type=_positive, **cli_kwargs("surface", "power"))
    surface_opts.add_argument("--radius", type=_positive, **cli_kwargs("surface", "radius"))
    surface_opts.add_argument("--smoothing", type=_non_negative, **cli_kwargs("surface", "smoothing"))
    surface_opts.add_argument("--bounds", type=_bounds_arg, help="XMIN,XMAX,YMIN,YMAX (default: the data's)")

    p = command("surface", parents=[common, surface_opts],
                       help="surface through scattered x y z points: thin-plate spline or Shepard (§6.5)")
    p.add_argument("input", help="x y z point file (.csv, .xyz, .txt; with --tiled also .las, .laz)")
    p.add_argument("--columns", type=_columns, help="0-based columns of x, y, z")
    p.add_argument("--tiled", action="store_true",
                   help="fit tile by tile on dask.distributed (large clouds; outputs .tif .npy .csv .step)")
    p.add_argument("--scheduler", default="local",
                   help="--tiled: 'local' (a cluster of --workers processes here) or a dask scheduler ADDRESS")
    p.add_argument("--workers", type=_count(1, 256, "workers"),
                   help="--tiled, --scheduler local: worker processes (default 2); a scheduler ADDRESS "
                   "has the workers started with it (refused there)")
    p.add_argument("--tiles", type=_tiles, help="--tiled: NX,NY tiles (default about 250,000 points a tile)")
    p.add_argument("--classes", help="--tiled, LAS/LAZ: classifications to keep, e.g. 2,9, or 'all' "
                   "(default 2, ground)")
    p.add_argument("--grid", type=_grid, default=(option("surface", "grid").default,) * 2,
                   help="NX,NY of the sampled grid / first face grid")
    p.add_argument("--tol", type=_positive, **cli_kwargs("surface", "tol"))
    p.add_argument("-o", "--output", help="output file: " + " ".join(SHAPE_OUTPUTS))
    p.add_argument("--plot", metavar="FILE.png", help="also write a figure")
    p.set_defaults(func=cmd_surface)

    p = command("report", parents=[common, surface_opts],
                       help="figures of a curve (faired with --tol) or of scattered surface data")
    p.add_argument("input", help="point file: a curve (.csv, .xyz/.txt, .dxf, .svg, G-code) or x y z surface data")
    p.add_argument("--columns", type=_columns, help="0-based columns to read: two for a curve, three for surface data")
    p.add_argument("--closed", action="store_true", help="the points form a closed curve")
    p.add_argument("--tol", type=_positive, help="fair the curve within this tolerance")
    p.add_argument("--plot", metavar="FILE.png", help="figure to write (default: INPUT-report.png)")
    p.set_defaults(func=cmd_report, iterations=None, noise=None, lam=cli_kwargs("biarc", "lam")["default"], feed=None,
                   chord_tol=None, grid=(33, 33))

    weld_command.add_parser(sub, [common], formatter_class=_Help)
    p = command("demo", parents=[common], help="run everything on the bundled examples")
    p.add_argument("--out", default="demo-output", help="output folder")
    p.set_defaults(func=cmd_demo)

    p = command("freecad-install", parents=[common], help="make the workbench visible to FreeCAD")
    p.add_argument("--mod-dir", help="FreeCAD Mod folder (default: the user's)")
    p.set_defaults(func=cmd_freecad_install)
    return parser


def main(argv=None):
    """Run the ``geomspline`` command line.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0, or 2 after a user error (printed as one line ``geomspline: error: ...``, with
        no output file left behind), or 130 after Ctrl-C (one line, nothing left either).

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline.formats import write_points
    >>> folder = tempfile.mkdtemp()
    >>> write_points(os.path.join(folder, "p.csv"), [[0, 0], [10, 5], [20, 0], [30, -4]])
    >>> main(["biarc", "-q", os.path.join(folder, "p.csv"), "-o", os.path.join(folder, "p.svg")])
    0
    >>> main(["biarc", "-q", os.path.join(folder, "missing.csv")])
    2
    """
    args = build_parser().parse_args(argv)
    outputs = [p for p in (getattr(args, "output", None), getattr(args, "plot", None),
                           getattr(args, "centerline", None)) if p]
    existed = {p: Path(p).exists() for p in outputs}
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            summary = args.func(args)
    except KeyboardInterrupt:  # Ctrl-C: one line, and no output file it was writing
        for p in outputs:
            if not existed[p]:
                Path(p).unlink(missing_ok=True)
        print("\ngeomspline: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - every failure is one line, never a traceback
        if args.debug:
            raise
        for p in outputs:  # no half-written or wrong output file is left behind
            if not existed[p]:
                Path(p).unlink(missing_ok=True)
        message = str(exc)
        if isinstance(exc, InputError) and exc.keyword:  # the library's keyword is this command's option
            message = str(exc.naming("--" + exc.keyword.replace("_", "-")))
        elif isinstance(exc, OSError) and exc.filename:
            message = f"{exc.filename}: {exc.strerror}"
        elif isinstance(exc, MemoryError):
            message = "out of memory (" + (message or "the data are too large for this method") + ")"
        elif not isinstance(exc, (UserError, ValueError, OSError)):
            message = f"{type(exc).__name__}: {message}" if message else type(exc).__name__
        print(f"geomspline: error: {message.splitlines()[0] if message else type(exc).__name__}", file=sys.stderr)
        return 2
    for message in dict.fromkeys(str(w.message).splitlines()[0] for w in caught):  # each once, one line
        print(f"geomspline: warning: {message}", file=sys.stderr)
    if summary is not None and not args.quiet:
        print(summary.line())
    return 0
