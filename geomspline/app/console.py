"""Terminal side of the front ends (the ``geomspline`` command and its demo): progress on
stderr, the summary line of a run, and library calls that report their progress.

Nothing here computes geometry; the library does (``fairing``, ``scattered``, ``cad``).
"""

import sys
from dataclasses import dataclass, field

import numpy as np

__all__ = ["UserError", "Progress", "Summary", "SpringSummary", "fair_curve", "fairness_notes", "Counted", "sample_on_grid",
           "surface_face", "need_ocp", "ocp_missing"]


class UserError(Exception):
    """A mistake of the user's (bad option, missing optional package): one line, status 2."""


def ocp_missing():
    """None when OCP (the OpenCASCADE kernel that build123d installs) imports, else the
    ImportError's message.  A Ctrl-C during its import stays a KeyboardInterrupt:
    pybind11 hands it on as ImportError("initialization failed"), read as OCP missing."""
    try:
        import OCP  # noqa: F401
    except ImportError as exc:
        if isinstance(exc.__cause__, KeyboardInterrupt):
            raise exc.__cause__ from None
        return str(exc)
    return None


def need_ocp(what):
    """UserError unless OCP imports: STEP and BREP need the build123d extra's OCP kernel,
    not build123d itself (whose import takes seconds)."""
    reason = ocp_missing()
    if reason:
        raise UserError(f"{what} needs OCP (pip install 'geomspline[build123d]'): {reason}")


class Progress:
    """Progress on stderr: a one-line bar on a terminal; elsewhere (a log, a pipe) one
    line when the work starts and one per ``stage``.

    Parameters
    ----------
    label : str
        Text before the bar.
    quiet : bool, keyword-only
        Never write.
    stream : file, optional, keyword-only
        Default ``sys.stderr``.

    Examples
    --------
    >>> import io
    >>> bar = Progress("fairing", stream=io.StringIO())  # not a terminal: lines, no bar
    >>> bar(5, 20); bar(6, 20); bar.stage("fairing: step 2"); bar.close(); bar.stream.getvalue().splitlines()
    ['fairing ...', 'fairing: step 2']
    """

    def __init__(self, label, *, quiet=False, stream=None):
        self.stream = stream or sys.stderr
        self.label = label
        self.enabled = not quiet
        self.terminal = self.stream.isatty()
        self.drawn = self.started = False

    def __call__(self, done, total=None):
        """Show ``done`` of ``total`` (a bar), or just the count when the total is unknown."""
        if not self.enabled:
            return
        if not self.terminal:
            if not self.started:
                self.stream.write(f"{self.label} ...\n")
                self.stream.flush()
                self.started = True
            return
        if total:
            bar = "#" * int(30 * min(max(done / total, 0.0), 1.0))
            self._draw(f"{self.label} [{bar:<30}] {done}/{total}")
        else:
            self._draw(f"{self.label} {done}")

    def stage(self, text):
        """Report a stage of the work: its own line off a terminal, the bar's line on one."""
        if not self.enabled:
            return
        if self.terminal:
            self._draw(text)
        else:
            self.stream.write(text + "\n")
            self.stream.flush()
            self.started = True

    def _draw(self, text):
        self.stream.write("\r" + text.ljust(len(self.label) + 50))
        self.stream.flush()
        self.drawn = True

    def close(self):
        """Clear the bar's line (if it was drawn)."""
        if self.drawn:
            self.stream.write("\r" + " " * (len(self.label) + 50) + "\r")
            self.stream.flush()
            self.drawn = False


@dataclass
class Summary:
    """Figures of one run; ``line()`` is the command's last line.

    Examples
    --------
    >>> s = Summary("biarc", 40, 39, 0.0012, inflections=(3, 2), seconds=0.5, outputs=["a.dxf"])
    >>> s.line()
    'biarc: 40 points, 39 segments, max deviation 0.0012, inflections 3 -> 2, 0.50 s -> a.dxf'
    """

    what: str
    points: int
    segments: int = None
    deviation: float = None
    deviation_note: str = ""
    inflections: tuple = None
    seconds: float = 0.0
    outputs: list = field(default_factory=list)
    notes: list = field(default_factory=list)

    def figures(self):
        """The figures as text: points, segments, deviation, inflections, time."""
        parts = [f"{self.points} points"]
        if self.segments is not None:
            parts.append(f"{self.segments} segments")
        if self.deviation is not None:
            parts.append(f"max deviation {self.deviation:.3g}{self.deviation_note}")
        if self.inflections is not None:
            parts.append(f"inflections {self.inflections[0]} -> {self.inflections[1]}")
        parts.append(f"{self.seconds:.2f} s")
        return ", ".join(parts)

    def line(self):
        """``what: figures; notes -> outputs``."""
        notes = "".join(f"; {note}" for note in self.notes)
        out = f" -> {', '.join(map(str, self.outputs))}" if self.outputs else ""
        return f"{self.what}: {self.figures()}{notes}{out}"


class SpringSummary(Summary):
    """A spring's line (command and demo): the spring maker's numbers instead of points."""

    def __init__(self, spring, **kw):
        super().__init__("spring", 0, len(spring.centerline), spring.deviation, **kw)
        self.spring = spring

    def figures(self):
        s = self.spring
        lo, hi = s.active_pitch
        pitch = f"pitch {lo:.4g}" if hi - lo <= 1e-9 * hi else f"pitch {lo:.4g}-{hi:.4g}"
        return (f"rate {s.rate:.4g} N/mm, solid height {s.solid_height:.4g} (travel {s.max_deflection:.4g}, "
                f"stress {float(s.shear_stress(deflection=s.max_deflection)):.4g} MPa at solid), {pitch} "
                f"(closed {s.closed_pitch:.4g}), {s.total_coils:g} coils, {self.segments} helix segments within "
                f"{self.deviation:.2g} of the design, {self.seconds:.2f} s")


def fair_curve(points, tol, *, closed, iterations=None, noise=None, quiet=False):
    """Fair ``points`` within ``tol`` (:func:`geomspline.fairing.fair_points`) with a
    progress bar; returns its FairingResult.  Its warnings go to stderr as one plain line
    each, ``geomspline: warning: ...``.
    """
    import warnings

    from ..fairing import fair_points

    bar = Progress("fairing", quiet=quiet)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            result = fair_points(points, tol, closed=closed, iterations=iterations, noise=noise, progress=bar)
    finally:
        bar.close()
    for w in caught:
        print(f"geomspline: warning: {w.message}", file=sys.stderr)
    return result


def fairness_notes(result):
    """The fairness figures of a FairingResult, as Summary notes."""
    from ..fairing import fairness_text

    return [fairness_text(result.curvature_tv_before, result.curvature_tv_after),
            f"curvature extrema {result.extrema_before} -> {result.extrema_after}",
            f"{result.iterations} steps"]


class Counted:
    """An interpolator that reports to ``bar`` how many points (of ``total``, if known) it
    has evaluated."""

    def __init__(self, interp, total, bar):
        self.interp, self.total, self.bar, self.done = interp, total, bar, 0

    def __call__(self, q):
        z = self.interp(q)
        self.done += len(q)
        self.bar(min(self.done, self.total) if self.total else self.done, self.total)
        return z


def sample_on_grid(interp, bounds, shape, *, quiet=False):
    """(nx*ny, 3) grid points x, y, z of ``interp`` over ``bounds``, with a progress bar."""
    from ..scattered import sample_grid

    nx, ny = shape
    bar = Progress("sampling", quiet=quiet)
    try:
        x, y, z = sample_grid(Counted(interp, nx * ny, bar), bounds, (ny, nx), max_points=1 << 14)
    finally:
        bar.close()
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


def surface_face(interp, bounds, shape, tol, *, quiet=False, what="interpolant"):
    """(OCP B-spline face, its deviation) within ``tol`` of ``interp`` (the ``what``), with a
    line per refinement round; a fit stopped short of ``tol`` is a UserError naming ``--tol``.
    It needs OCP only, not build123d (whose import takes seconds)."""
    from ..cad.occ import fit_face, interpolator_fit
    from ..scattered import SurfaceToleranceError

    bar = Progress("surface: fitting the B-spline face", quiet=quiet)

    def report(r, knots, deviation):
        bar.stage(f"surface: round {r}, {knots[0]}x{knots[1]} knot lines, max error {deviation:.3g} (tol {tol:g})")

    try:
        fit = interpolator_fit(interp, bounds, shape, tol, progress=report)
        return fit_face(fit), fit.deviation
    except SurfaceToleranceError as exc:
        raise UserError(f"the B-spline face stays {exc.deviation:.3g} from the {what}, not within --tol {tol:g} "
                        f"({exc.knots[0]}x{exc.knots[1]} knot lines; {exc.reason}): "
                        f"use --tol {exc.deviation:.2g} or more{_smoother(what)}") from None
    finally:
        bar.close()


def _smoother(what):
    """What else makes a surface a B-spline face can follow."""
    if what.lower().startswith("shepard"):
        return (", or --method tps (Shepard's interpolant has flat spots at the data points "
                "that a B-spline face follows only with very many knots)")
    if "smoothing" not in what:
        return ", or --smoothing (an exact interpolant of noisy data has a kink at every point)"
    return ""
