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

import numpy as np

from .console import SpringSummary, Summary, UserError, fair_curve, sample_on_grid, surface_face
from .export import atomic_path, write, write_shape, write_text
from .io import load_spring_spec, read_helix_spec, read_points, write_points

__all__ = ["run_demo"]

EXAMPLES = resources.files(__package__) / "examples"  # package data, also in the wheel
TERRAIN_SMOOTHING = 10.0  # thin-plate smoothing: residuals about the 5 cm noise
TERRAIN_FACE_TOL = 0.2  # m, B-spline face against the thin-plate spline
SPRING_TOL = 1e-5  # the variable-pitch spring's centreline within 1e-5 D (0.2 um) of its design: 130 segments


def cad_missing():
    """None when OCP (the OpenCASCADE kernel that build123d installs) imports, else why not
    (the demo notes it and goes on).  STEP needs OCP only: build123d's own import takes
    seconds."""
    try:
        import OCP  # noqa: F401
    except ImportError as exc:
        return f"OCP (pip install 'geomspline[build123d]') is not available ({exc}): STEP skipped"
    return None


class Work:
    """The demo's two processes: this one computes every step's numbers, then writes the
    STEP files (``cad``, run by ``finish``); a second one draws the figures and the DXF,
    SVG and G-code files (``draw``) meanwhile, with matplotlib's and ezdxf's imports.

    The second process is forked where the platform can: it then shares this one's numpy,
    scipy and geomspline, which a fresh interpreter imports again.  It ignores Ctrl-C:
    on Ctrl-C or an error here the drawings not begun are dropped, the one in hand ends
    (each file is written whole or not at all) and the exception goes on.  A drawing's
    error is raised here by ``finish``, and a second process that dies is an error naming
    the file it was making.  A summary's seconds are its own work in both processes.
    """

    def __enter__(self):
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else None)
        self._pool = ProcessPoolExecutor(1, mp_context=context, initializer=signal.signal,
                                         initargs=(signal.SIGINT, signal.SIG_IGN))
        self._drawings, self._cad = [], []
        return self

    def __exit__(self, kind, exc, tb):
        self._pool.shutdown(wait=True, cancel_futures=kind is not None)

    def draw(self, summary, path, fn, *args, **kwargs):
        """Make ``path`` by ``fn(*args, **kwargs)`` in the second process; it becomes one of
        ``summary``'s outputs."""
        summary.outputs.append(path.name)
        with warnings.catch_warnings():  # Python >= 3.12 warns of the BLAS library's threads at the fork
            warnings.filterwarnings("ignore", r"This process .* is multi-threaded", DeprecationWarning)
            try:
                future = self._pool.submit(_timed, fn, args, kwargs)
            except BrokenProcessPool:
                raise _died(path) from None
        self._drawings.append((summary, path, future))

    def cad(self, summary, path, fn, *args, note=None):
        """Make ``path`` by ``fn(*args)`` here in ``finish`` (with ``note`` among the
        summary's notes), or leave it out with ``finish``'s reason."""
        summary.outputs.append(path.name)
        self._cad.append((summary, path, fn, args, note))

    def finish(self, no_cad):
        """Write the STEP files (none, with the note ``no_cad``, if that is not None), then
        wait for the drawings; their warnings are issued here."""
        for summary, path, fn, args, note in self._cad:
            if no_cad:
                summary.outputs.remove(path.name)
                if no_cad not in summary.notes:
                    summary.notes.append(no_cad)
                continue
            t0 = time.perf_counter()
            fn(*args)
            summary.seconds += time.perf_counter() - t0
            if note:
                summary.notes.append(note)
        for summary, path, future in self._drawings:
            try:
                seconds, caught = future.result()
            except BrokenProcessPool:
                raise _died(path) from None
            summary.seconds += seconds
            for message in caught:
                warnings.warn(message, stacklevel=2)


def _died(path):
    return ChildProcessError(f"the demo's second process (figures, DXF, SVG, G-code) ended abruptly: {path.name} "
                             "was not written")


def _timed(fn, args, kwargs):
    """``fn(*args, **kwargs)`` in the second process: its seconds and warnings."""
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fn(*args, **kwargs)
    return time.perf_counter() - t0, [w.message for w in caught]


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
    Two processes share the work (``Work``): this one computes every step's numbers, then
    imports OCP and writes the STEP files; a second one draws the figures and the DXF, SVG
    and G-code files meanwhile.  STEP files are skipped (with a note in ``index.md``) when
    OCP is missing.  Every file is written whole or not at all.
    """
    for name in ("naca0012_noisy.csv", "terrain.xyz", "spring.json", "spring-variable.json"):
        if not (EXAMPLES / name).is_file():
            raise UserError(f"example data {EXAMPLES / name} is missing (run examples/make_examples.py)")
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    entries = []
    with Work() as work:
        for step in (_demo_airfoil, _demo_spring, _demo_compression_spring, _demo_terrain):
            entries += step(out, work, quiet)
        no_cad = cad_missing()  # OCP's import (a second) once the second process has its work
        work.finish(no_cad)
    total = time.perf_counter() - start
    if not quiet:
        for summary in entries:
            print(summary.line())
    write_text(out / "index.md", _index(entries, total, no_cad))
    return entries, total


def _demo_airfoil(out, work, quiet):
    """Noisy NACA 0012: fair -> fewest arcs -> DXF, G-code, SVG, STEP, figures."""
    from .approximate import approximate_arcs
    from .plots import curve_figure

    t0 = time.perf_counter()
    raw = read_points(EXAMPLES / "naca0012_noisy.csv")
    fair_tol, arc_tol = 0.15, 0.02  # mm: 3 sigma of the noise; a CNC profile tolerance
    faired = fair_curve(raw, fair_tol, closed=False, quiet=quiet)
    _write_points(out / "airfoil_faired.csv", faired.points)
    fair = Summary(f"airfoil: fair within {fair_tol} mm", len(raw), len(faired.spline), faired.max_displacement,
                   f" mm (tol {fair_tol})", (faired.inflections_before, faired.inflections_after),
                   outputs=["airfoil_faired.csv"])
    png = out / "airfoil_fair.png"
    work.draw(fair, png, curve_figure, png, raw, faired.spline, after=faired.points, tol=fair_tol,
              title=f"NACA 0012, 100 mm chord, measured with 0.05 mm noise: faired within {fair_tol} mm")
    fair.seconds += time.perf_counter() - t0

    t0 = time.perf_counter()
    arcs = approximate_arcs(faired.points, arc_tol)
    approx = Summary(f"airfoil: fewest arcs within {arc_tol} mm of the faired points", len(faired.points),
                     len(arcs), arcs.max_deviation, f" mm (tol {arc_tol}, certified)",
                     (faired.inflections_after, arcs.inflections))
    for path in (out / "airfoil_arcs.dxf", out / "airfoil_arcs.nc", out / "airfoil_arcs.svg"):
        work.draw(approx, path, write, arcs, path, feed=600)
    step = out / "airfoil_arcs.step"
    work.cad(approx, step, write, arcs, step)
    png = out / "airfoil_arcs.png"
    work.draw(approx, png, curve_figure, png, faired.points, arcs,
              title=f"faired NACA 0012: {len(arcs)} lines and arcs within {arc_tol} mm")
    approx.seconds += time.perf_counter() - t0
    return fair, approx


def _demo_spring(out, work, quiet):
    """spring.json: helix spline -> axis points, swept solid (STEP)."""
    from .helix import natural_helix

    t0 = time.perf_counter()
    spec = read_helix_spec(EXAMPLES / "spring.json")
    length, segments, wire_radius = spec.length, spec.segments, spec.wire_radius
    helix, deviation = natural_helix(spec.equations(), length, segments, spec.graded)
    s = Summary("spring: helix spline of spring.json", segments + 1, segments, deviation,
                " mm (against an 8x finer spline)", outputs=["spring_axis.csv"])
    _write_points(out / "spring_axis.csv", helix.evaluate(np.linspace(0.0, length, 20 * segments + 1)))

    def solid(path):
        from .cad.occ import helix_spline_shape

        write_shape(helix_spline_shape(helix, wire_radius), path)

    step = out / "spring.step"
    work.cad(s, step, solid, step, note=f"swept with a circle of radius {wire_radius} mm")
    s.seconds += time.perf_counter() - t0
    return (s,)


def _demo_compression_spring(out, work, quiet):
    """spring-variable.json: compression spring, closed and ground ends, variable pitch ->
    pitch table, solid and centreline (STEP), figure of the centreline's k and tau."""
    from .plots import helix_figure
    from .springs import compression_spring, pitch_shape

    t0 = time.perf_counter()
    raw = load_spring_spec(EXAMPLES / "spring-variable.json")
    spring = compression_spring(raw["mean_diameter"], raw["wire_diameter"], raw["free_length"], raw["active_coils"],
                                ends=raw["ends"], pitch=pitch_shape(raw["pitch"]), tol=SPRING_TOL)
    lo, hi = spring.active_pitch
    s = SpringSummary(spring, outputs=["compression_spring_pitch.csv"])
    s.what = "compression spring of spring-variable.json: ground ends, variable pitch"
    s.notes.append(f"wire {spring.wire_length:.4g} mm, mass {1000 * spring.mass:.3g} kg, index {spring.spring_index:g}, "
                   f"centreline within {SPRING_TOL:g} D of its design")
    _write_points(out / "compression_spring_pitch.csv", spring.pitch_table(), header=("turns", "z", "pitch"))

    def solid(path):
        from .cad.occ import spring_solid

        write_shape(spring_solid(spring), path)

    step, axis, png = out / "compression_spring.step", out / "compression_spring_axis.step", out / "compression_spring.png"
    work.cad(s, step, solid, step)
    work.cad(s, axis, write_shape, spring.centerline, axis)
    work.draw(s, png, helix_figure, png, spring.centerline,
              title=f"compression spring: ground ends, pitch {lo:.3g}-{hi:.3g} mm (curvature and torsion C2)")
    s.seconds += time.perf_counter() - t0
    return (s,)


def _demo_terrain(out, work, quiet):
    """terrain.xyz: thin-plate spline -> grid CSV, B-spline face (STEP), contour figure."""
    from .plots import surface_figure
    from .scattered import make_interpolator

    t0 = time.perf_counter()
    xyz = read_points(EXAMPLES / "terrain.xyz", dim=3)
    interp = make_interpolator(xyz, "tps", smoothing=TERRAIN_SMOOTHING)
    residual = float(np.max(np.abs(interp(xyz[:, :2]) - xyz[:, 2])))
    bounds = (0.0, 1000.0, 0.0, 800.0)
    s = Summary("terrain: thin-plate spline of terrain.xyz", len(xyz), None, residual, " m at the data points",
                outputs=["terrain_grid.csv"])
    _write_points(out / "terrain_grid.csv", sample_on_grid(interp, bounds, (51, 41), quiet=quiet))

    def face(path):
        write_shape(surface_face(interp, bounds, (41, 33), TERRAIN_FACE_TOL, quiet=quiet)[0], path)

    step, png = out / "terrain.step", out / "terrain.png"
    work.cad(s, step, face, step, note=f"B-spline face within {TERRAIN_FACE_TOL} m of the thin-plate spline")
    work.draw(s, png, surface_figure, png, interp, bounds, xyz,
              title="terrain: thin-plate spline of 2000 survey points")
    s.seconds += time.perf_counter() - t0
    return (s,)


def _write_points(path, points, **kwargs):
    """``write_points``, whole or not at all."""
    with atomic_path(path) as tmp:
        write_points(tmp, points, **kwargs)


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
