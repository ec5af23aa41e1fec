"""The ``geomspline`` command line: the arguments of fair, biarc, approx, helix, spring,
surface, report, demo, freecad-install and arcweld, each run by its subcommand
(``geomspline.app.commands``).

User errors print one line ``geomspline: error: ...`` and exit with status 2; the warnings
of a run that succeeds print one line each, ``geomspline: warning: ...``.
"""

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

from ..formats import InputError
from . import arcweld as weld_command
from .commands import (CURVE_OUTPUTS, SHAPE_OUTPUTS, SPRING_DEFAULT_TOL, cmd_approx, cmd_biarc, cmd_demo, cmd_fair,
                       cmd_freecad_install, cmd_helix, cmd_report, cmd_spring, cmd_surface)
from .console import UserError
from .options import OPTIONS, cli_kwargs, option
from .specs import MAX_SEGMENTS

__all__ = ["main", "build_parser"]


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
