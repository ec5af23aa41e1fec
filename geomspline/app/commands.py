"""The ``geomspline`` subcommands: fair, biarc, approx, helix, spring, surface, report,
demo, freecad-install.

Each reads its input (``geomspline.formats``, the JSON specs), runs its use case
(``geomspline.app.workflows``) and writes the output its extension names; ``--plot
FILE.png`` adds a figure.  ``geomspline.app.cli`` parses the arguments and runs them.
"""

import time
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..formats import ARC_FILES, GCODE_SUFFIXES, WRITE_FORMATS, InputError, read, read_points, write, write_points
from ..springs import compression_spring
from .console import (Progress, SpringSummary, Summary, UserError, fair_curve, fairness_notes, need_ocp, sample_on_grid,
                      surface_face)
from .options import OPTIONS, signature_default
from .specs import HelixSpec, load_helix_spec, load_spring_spec
from .workflows import SPRING_AXIS_SAMPLES, helix_from_spec, helix_points, spring_keywords, surface_bounds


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
