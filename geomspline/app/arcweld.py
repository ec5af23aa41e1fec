"""``geomspline arcweld IN -o OUT --tol T``: the welder on a file or a pipe.

The output is written to a temporary name beside OUT and renamed when complete
(``export.atomic_path``), so an error or Ctrl-C leaves OUT as it was; ``-`` reads stdin
or writes stdout (the summary then goes to stderr).
"""

import io
import os
import sys
import time
from contextlib import contextmanager

from .console import Progress, UserError
from ..weld import FIRMWARES, WeldStats, weld_gcode

_ENCODING = "latin-1"  # one character per byte: every line passes through byte for byte


def add_parser(sub, parents, **kw):
    """The ``arcweld`` subcommand (``kw``: to ``add_parser``, e.g. the help formatter)."""
    p = sub.add_parser("arcweld", parents=parents, help="rewrite the G1 runs of a G-code file as certified G2/G3 arcs", **kw,
                       description="Rewrite runs of G1 moves (same plane, feed, modes and extrusion rate) as G1/G2/G3 "
                       "within --tol of the input path, both ways, after rounding; every other line is copied "
                       "byte for byte.")
    p.add_argument("input", help="G-code file, or - for standard input")
    p.add_argument("-o", "--output", dest="target", metavar="OUT", required=True, help="output file, or - for standard output")
    p.add_argument("--tol", type=float, required=True, metavar="T", help="largest distance from the input path (program units)")
    p.add_argument("--firmware", choices=tuple(FIRMWARES), default="marlin",
                   help="controller: default decimals (linuxcnc 4, others 3) and smallest arc (default marlin)")
    p.add_argument("--digits", type=int, help="decimals of X Y I J (never fewer than the input's)")
    p.add_argument("--min-radius", type=float, metavar="R", help="smallest arc radius (program units)")
    p.add_argument("--max-radius", type=float, metavar="R", help="largest arc radius; longer ones stay lines")
    p.set_defaults(func=run)


def run(args):
    """Weld ``args.input`` into ``args.target`` and print the summary line (on stderr
    when the G-code goes to stdout)."""
    digits = args.digits or FIRMWARES[args.firmware].digits
    if not args.tol > 3 * 10.0**-digits:
        raise UserError(f"--tol {args.tol:g} leaves no room for rounding to {digits} decimals: "
                        f"give more than {3 * 10.0**-digits:g} or more --digits")
    source = "<stdin>" if args.input == "-" else args.input
    stats, start = WeldStats(), time.perf_counter()
    size = None if args.input == "-" else os.path.getsize(args.input)
    bar = Progress("arcweld", quiet=args.quiet)
    try:
        with _stream(args.input, False) as lines, _stream(args.target, True) as out:
            done = 0
            for line in weld_gcode(lines, args.tol, firmware=args.firmware, digits=args.digits,
                                   min_radius=args.min_radius, max_radius=args.max_radius, source=source, stats=stats):
                out.write(line)
                done += len(line)
                if stats.lines % 4096 == 0:
                    bar(done if size else stats.lines, size)
    except KeyboardInterrupt:
        raise UserError(f"interrupted: {args.target} not written") from None
    except ValueError as exc:
        raise UserError(str(exc)) from None
    finally:
        bar.close()
    if not args.quiet:
        where = "" if args.target == "-" else f" -> {args.target}"
        print(f"arcweld: {stats.moves_in} moves -> {stats.moves_out} ({stats.arcs} arcs in {stats.runs} welded "
              f"runs), within {stats.error:.3g} of the input (tol {args.tol:g}, certified), "
              f"{time.perf_counter() - start:.2f} s{where}", file=sys.stderr if args.target == "-" else sys.stdout)


@contextmanager
def _stream(path, write):
    """A text stream (one character per byte, line ends kept) on a file or on stdin /
    stdout for ``-``; a file written goes to a temporary name renamed when complete."""
    if path == "-":
        stream = io.TextIOWrapper((sys.stdout if write else sys.stdin).buffer, encoding=_ENCODING, newline="")
        try:
            yield stream
        finally:
            if write:
                stream.flush()
            stream.detach()
    elif write:
        from ..formats import atomic_path

        with atomic_path(path) as tmp, open(tmp, "w", encoding=_ENCODING, newline="") as stream:
            yield stream
    else:
        with open(path, encoding=_ENCODING, newline="") as stream:
            yield stream
