"""``geomspline demo``: the whole product on the example data shipped in
``geomspline/examples/``.

A noisy NACA 0012 airfoil faired (§6.2) and approximated by fewest arcs (DXF, G-code,
SVG, STEP, figures), a spring from a helix spline (§6.3.2) swept into a solid, a
variable-pitch compression spring with closed, ground ends (solid and centreline STEP,
pitch table, figure), and a scattered-data terrain (§6.5) as a B-spline face, listed
with their figures in ``index.md``.  It calls the library (and the terminal helpers of ``console``), not the
command line.
"""

import multiprocessing
import signal
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from importlib import resources

from .console import SpringSummary, Summary, UserError, fair_curve, ocp_missing, sample_on_grid, surface_face
from ..formats import read_points, write, write_points
from ..formats.files import write_text
from .specs import load_spring_spec, read_helix_spec
from .workflows import helix_from_spec, scattered_surface, spring_from_values

__all__ = ["run_demo"]

EXAMPLES = resources.files("geomspline") / "examples"  # package data, also in the wheel
TERRAIN_SMOOTHING = 10.0  # thin-plate smoothing: residuals about the 5 cm noise
TERRAIN_FACE_TOL = 0.2  # m, B-spline face against the thin-plate spline
SPRING_TOL = 1e-5  # the variable-pitch spring's centreline within 1e-5 D (0.2 um) of its design: 130 segments


def cad_missing():
    """None when OCP (the OpenCASCADE kernel that build123d installs) imports, else why not
    (the demo notes it and goes on).  STEP needs OCP only: build123d's own import takes
    seconds."""
    reason = ocp_missing()
    return reason and f"OCP (pip install 'geomspline[build123d]') is not available ({reason}): STEP skipped"


class Work:
    """The demo's second process: it draws the figures and the DXF, SVG and G-code files
    (``draw``), with matplotlib's and ezdxf's imports, and finds the airfoil's arcs, while
    this one computes the other steps' numbers, then imports OCP and writes STEP files.

    It is forked where the platform can: it then shares this one's numpy, scipy and
    geomspline, which a fresh interpreter imports again.  It ignores Ctrl-C: on Ctrl-C or an
    error here the drawings not begun are dropped, the one in hand ends (each file is
    written whole or not at all) and the exception goes on.  A drawing's error is raised
    here when its value is asked for (``wait`` asks for all), and a second process that
    dies is an error naming a file it did not write.
    """

    def __enter__(self):
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else None)
        self._pool = ProcessPoolExecutor(1, mp_context=context, initializer=signal.signal,
                                         initargs=(signal.SIGINT, signal.SIG_IGN))
        self._drawings = []
        return self

    def __exit__(self, kind, exc, tb):
        self._pool.shutdown(wait=True, cancel_futures=kind is not None)

    def draw(self, summary, path, fn, *args, **kwargs):
        """Run ``fn(*args, **kwargs)``, which writes ``path`` (and maybe more), in the second
        process; returns a function that waits for its value.  Its seconds count in
        ``summary``'s."""
        with warnings.catch_warnings():  # Python >= 3.12 warns of the BLAS library's threads at the fork
            warnings.filterwarnings("ignore", r"This process .* is multi-threaded", DeprecationWarning)
            try:
                future = self._pool.submit(_timed, fn, args, kwargs)
            except BrokenProcessPool:
                raise _died(path) from None
        drawing = _Drawing(summary, path, future)
        self._drawings.append(drawing)
        return drawing.value

    def wait(self):
        """Wait for every drawing."""
        for drawing in self._drawings:
            drawing.value()


class _Drawing:
    """A job of the second process; ``value()`` waits for it, and the first time adds its
    seconds to the summary's and issues its warnings here."""

    def __init__(self, summary, path, future):
        self.summary, self.path, self.future, self.counted = summary, path, future, False

    def value(self):
        try:
            seconds, caught, value = self.future.result()
        except BrokenProcessPool:
            raise _died(self.path) from None
        if not self.counted:
            self.counted = True
            self.summary.seconds += seconds
            for message in caught:
                warnings.warn(message, stacklevel=2)
        return value


def _died(path):
    return ChildProcessError(f"the demo's second process (figures, DXF, SVG, G-code) ended abruptly: {path.name} "
                             "was not written")


def _timed(fn, args, kwargs):
    """``fn(*args, **kwargs)`` in the second process: its seconds, warnings and value."""
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        value = fn(*args, **kwargs)
    return time.perf_counter() - t0, [w.message for w in caught], value


def run_demo(out, *, quiet=False):
    """Run the product on the bundled examples; write every file and ``index.md``.

    Parameters
    ----------
    out : pathlib.Path
        The output folder (made if missing).
    quiet : bool, keyword-only
        No progress bars and no summary lines.

    Returns
    -------
    entries : list of Summary
        One per step (airfoil fair, airfoil arcs, helix spring, compression spring, terrain).
    seconds : float
        Total time.

    Raises
    ------
    UserError
        If the example data are missing.

    Notes
    -----
    Two processes share the work (``Work``): each step computes its numbers and hands its
    drawings to the second process, then, once every step has, OCP is imported and each
    step's ``finish`` writes its STEP files.  STEP files are skipped (with a note in
    ``index.md``) when OCP is missing.  Every file is written whole or not at all.  A
    step's seconds are its own work, in both processes.
    """
    for name in ("naca0012_noisy.csv", "terrain.xyz", "spring.json", "spring-variable.json"):
        if not (EXAMPLES / name).is_file():
            raise UserError(f"example data {EXAMPLES / name} is missing (run examples/make_examples.py)")
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with Work() as work:
        finishes = [step(out, work, quiet) for step in (_demo_airfoil, _demo_spring, _demo_compression_spring,
                                                          _demo_terrain)]
        no_cad = cad_missing()  # OCP's import (a second) once the second process has its work
        entries = [summary for finish in finishes for summary in finish(no_cad)]
        work.wait()
    total = time.perf_counter() - start
    if not quiet:
        for summary in entries:
            print(summary.line())
    write_text(out / "index.md", _index(entries, total, no_cad))
    return entries, total


def _fewest_arcs(points, tol, out):
    """The airfoil's fewest arcs, their DXF, G-code, SVG and figure (in the second process,
    which has the figure's imports); returns the arcs."""
    from .plots import curve_figure
    from .workflows import arc_curve

    arcs = arc_curve(points, tol).spline
    for name in ("airfoil_arcs.dxf", "airfoil_arcs.nc", "airfoil_arcs.svg"):
        write(arcs, out / name, feed=600)
    curve_figure(out / "airfoil_arcs.png", points, arcs,
                 title=f"faired NACA 0012: {len(arcs)} lines and arcs within {tol} mm")
    return arcs


def _demo_airfoil(out, work, quiet):
    """Noisy NACA 0012: fair -> fewest arcs -> DXF, G-code, SVG, STEP, figures."""
    from .plots import curve_figure

    t0 = time.perf_counter()
    raw = read_points(EXAMPLES / "naca0012_noisy.csv")
    fair_tol, arc_tol = 0.15, 0.02  # mm: 3 sigma of the noise; a CNC profile tolerance
    faired = fair_curve(raw, fair_tol, closed=False, quiet=quiet)
    write_points(out / "airfoil_faired.csv", faired.points)
    fair = Summary(f"airfoil: fair within {fair_tol} mm", len(raw), len(faired.spline), faired.max_displacement,
                   f" mm (tol {fair_tol})", (faired.inflections_before, faired.inflections_after),
                   outputs=["airfoil_faired.csv", "airfoil_fair.png"])
    approx = Summary(f"airfoil: fewest arcs within {arc_tol} mm of the faired points", len(faired.points),
                     deviation_note=f" mm (tol {arc_tol}, certified)")
    arcs = work.draw(approx, out / "airfoil_arcs.dxf", _fewest_arcs, faired.points, arc_tol, out)
    png = out / "airfoil_fair.png"
    work.draw(fair, png, curve_figure, png, raw, faired.spline, after=faired.points, tol=fair_tol,
              title=f"NACA 0012, 100 mm chord, measured with 0.05 mm noise: faired within {fair_tol} mm")
    fair.seconds += time.perf_counter() - t0

    def finish(no_cad):
        spline = arcs()
        approx.segments, approx.deviation = len(spline), spline.max_deviation
        approx.inflections = (faired.inflections_after, spline.inflections)
        approx.outputs = ["airfoil_arcs.dxf", "airfoil_arcs.nc", "airfoil_arcs.svg"]

        def step():
            write(spline, out / "airfoil_arcs.step")
            return ["airfoil_arcs.step"]

        _step_files(approx, no_cad, step, after=["airfoil_arcs.png"])
        return fair, approx

    return finish


def _demo_spring(out, work, quiet):
    """spring.json: helix spline -> axis points, swept solid (STEP)."""
    t0 = time.perf_counter()
    spec = read_helix_spec(EXAMPLES / "spring.json")
    segments, wire_radius = spec.segments, spec.wire_radius
    run = helix_from_spec(spec)
    helix = run.helix
    s = Summary("spring: helix spline of spring.json", segments + 1, segments, run.deviation,
                " mm (against an 8x finer spline)", outputs=["spring_axis.csv"])
    write_points(out / "spring_axis.csv", run.axis_points())
    s.seconds += time.perf_counter() - t0

    def step():
        from ..cad.occ import helix_spline_shape

        write(helix_spline_shape(helix, wire_radius), out / "spring.step")
        s.notes.append(f"swept with a circle of radius {wire_radius} mm")
        return ["spring.step"]

    return lambda no_cad: _step_files(s, no_cad, step)


def _demo_compression_spring(out, work, quiet):
    """spring-variable.json: compression spring, closed and ground ends, variable pitch ->
    pitch table, solid and centreline (STEP), figure of the centreline's k and tau."""
    from .plots import helix_figure

    t0 = time.perf_counter()
    raw = load_spring_spec(EXAMPLES / "spring-variable.json")
    spring = spring_from_values({**{k: raw[k] for k in ("mean_diameter", "wire_diameter", "free_length",
                                                         "active_coils", "ends", "pitch")}, "tol": SPRING_TOL})
    lo, hi = spring.active_pitch
    s = SpringSummary(spring, outputs=["compression_spring_pitch.csv"])
    s.what = "compression spring of spring-variable.json: ground ends, variable pitch"
    s.notes.append(f"wire {spring.wire_length:.4g} mm, mass {1000 * spring.mass:.3g} kg, index {spring.spring_index:g}, "
                   f"centreline within {SPRING_TOL:g} D of its design")
    write_points(out / "compression_spring_pitch.csv", spring.pitch_table(), header=("turns", "z", "pitch"))
    png = out / "compression_spring.png"
    work.draw(s, png, helix_figure, png, spring.centerline,
              title=f"compression spring: ground ends, pitch {lo:.3g}-{hi:.3g} mm (curvature and torsion C2)")
    s.seconds += time.perf_counter() - t0

    def step():
        from ..cad.occ_spring import spring_solid

        write(spring_solid(spring), out / "compression_spring.step")
        write(spring.centerline, out / "compression_spring_axis.step")
        return ["compression_spring.step", "compression_spring_axis.step"]

    return lambda no_cad: _step_files(s, no_cad, step, after=["compression_spring.png"])


def _demo_terrain(out, work, quiet):
    """terrain.xyz: thin-plate spline -> grid CSV, B-spline face (STEP), contour figure."""
    from .plots import surface_figure

    t0 = time.perf_counter()
    xyz = read_points(EXAMPLES / "terrain.xyz", dim=3)
    run = scattered_surface(xyz, "tps", smoothing=TERRAIN_SMOOTHING, bounds=(0.0, 1000.0, 0.0, 800.0))
    interp, bounds = run.interpolator, run.bounds
    s = Summary("terrain: thin-plate spline of terrain.xyz", run.count, None, run.residual, " m at the data points",
                outputs=["terrain_grid.csv"])
    png = out / "terrain.png"
    work.draw(s, png, surface_figure, png, interp, bounds, xyz,
              title="terrain: thin-plate spline of 2000 survey points")
    write_points(out / "terrain_grid.csv", sample_on_grid(interp, bounds, (51, 41), quiet=quiet))
    s.seconds += time.perf_counter() - t0

    def step():
        write(surface_face(interp, bounds, (41, 33), TERRAIN_FACE_TOL, quiet=quiet)[0], out / "terrain.step")
        s.notes.append(f"B-spline face within {TERRAIN_FACE_TOL} m of the thin-plate spline")
        return ["terrain.step"]

    return lambda no_cad: _step_files(s, no_cad, step, after=["terrain.png"])


def _step_files(summary, no_cad, step, after=()):
    """A step's finish: ``step()`` writes its STEP files and returns their names (skipped,
    with the note ``no_cad``, when OCP is missing), then the ``after`` outputs are listed;
    its seconds count in ``summary``'s.  Returns ``(summary,)``."""
    t0 = time.perf_counter()
    if no_cad:
        summary.notes.append(no_cad)
    else:
        summary.outputs += step()
    summary.outputs += after
    summary.seconds += time.perf_counter() - t0
    return (summary,)


def _index(entries, total, no_cad):
    lines = ["# geomspline demo", "",
             f"Made by `geomspline demo` in {total:.1f} s from the example data shipped with geomspline."
             + (f" Note: {no_cad}." if no_cad else ""), ""]
    for e in entries:
        lines += [f"## {e.what}", "", e.figures() + ".", ""]
        lines += [f"- `{name}`" for name in e.outputs]
        lines += [f"- note: {note}" for note in e.notes]
        lines.append("")
    return "\n".join(lines)
