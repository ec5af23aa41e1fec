"""``geomspline demo``: the whole product on the example data shipped in
``geomspline/examples/``.

A noisy NACA 0012 airfoil faired (§6.2) and approximated by fewest arcs (DXF, G-code,
SVG, STEP, figures), a spring from a helix spline (§6.3.2) swept into a solid, a
variable-pitch compression spring with closed, ground ends (solid and centreline STEP,
pitch table, figure), and a scattered-data terrain (§6.5) as a B-spline face, listed
with their figures in ``index.md``.  It calls the library (and the terminal helpers of ``console``), not the
command line.
"""

import time
from importlib import resources
from pathlib import Path

import numpy as np

from .console import SpringSummary, Summary, UserError, fair_curve, sample_on_grid, surface_face
from .export import write, write_shape
from .formats import read_points, write_points
from .specs import load_spring_spec, read_helix_spec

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
    STEP files are skipped (with a note in ``index.md``) when OCP is missing.
    """
    for name in ("naca0012_noisy.csv", "terrain.xyz", "spring.json", "spring-variable.json"):
        if not (EXAMPLES / name).is_file():
            raise UserError(f"example data {EXAMPLES / name} is missing (run examples/make_examples.py)")
    out.mkdir(parents=True, exist_ok=True)
    no_cad = cad_missing()
    start = time.perf_counter()
    entries = []
    for step in (_demo_airfoil, _demo_spring, _demo_compression_spring, _demo_terrain):
        for summary in step(out, no_cad, quiet):
            entries.append(summary)
            if not quiet:
                print(summary.line())
    total = time.perf_counter() - start
    _write_index(out / "index.md", entries, total, no_cad)
    return entries, total


def _demo_airfoil(out, no_cad, quiet):
    """Noisy NACA 0012: fair -> fewest arcs -> DXF, G-code, SVG, STEP, figures."""
    from .approximate import approximate_arcs
    from .plots import curve_figure

    t0 = time.perf_counter()
    raw = read_points(EXAMPLES / "naca0012_noisy.csv")
    fair_tol, arc_tol = 0.15, 0.02  # mm: 3 sigma of the noise; a CNC profile tolerance
    faired = fair_curve(raw, fair_tol, closed=False, quiet=quiet)
    write_points(out / "airfoil_faired.csv", faired.points)
    curve_figure(out / "airfoil_fair.png", raw, faired.spline, after=faired.points, tol=fair_tol,
                 title=f"NACA 0012, 100 mm chord, measured with 0.05 mm noise: faired within {fair_tol} mm")
    fair = Summary(f"airfoil: fair within {fair_tol} mm", len(raw), len(faired.spline), faired.max_displacement,
                   f" mm (tol {fair_tol})", (faired.inflections_before, faired.inflections_after),
                   time.perf_counter() - t0, ["airfoil_faired.csv", "airfoil_fair.png"])

    t0 = time.perf_counter()
    arcs = approximate_arcs(faired.points, arc_tol)
    approx = Summary(f"airfoil: fewest arcs within {arc_tol} mm of the faired points", len(faired.points),
                     len(arcs), arcs.max_deviation, f" mm (tol {arc_tol}, certified)",
                     (faired.inflections_after, arcs.inflections))
    names = ["airfoil_arcs.dxf", "airfoil_arcs.nc", "airfoil_arcs.svg"]
    if no_cad:
        approx.notes.append(no_cad)
    else:
        names.append("airfoil_arcs.step")
    for name in names:
        write(arcs, out / name, feed=600)
    curve_figure(out / "airfoil_arcs.png", faired.points, arcs,
                 title=f"faired NACA 0012: {len(arcs)} lines and arcs within {arc_tol} mm")
    approx.outputs = names + ["airfoil_arcs.png"]
    approx.seconds = time.perf_counter() - t0
    return fair, approx


def _demo_spring(out, no_cad, quiet):
    """spring.json: helix spline -> axis points, swept solid (STEP)."""
    from .helix import natural_helix

    t0 = time.perf_counter()
    spec = read_helix_spec(EXAMPLES / "spring.json")
    length, segments, wire_radius = spec.length, spec.segments, spec.wire_radius
    helix, deviation = natural_helix(spec.equations(), length, segments, spec.graded)
    s = Summary("spring: helix spline of spring.json", segments + 1, segments, deviation,
                " mm (against an 8x finer spline)", outputs=["spring_axis.csv"])
    write_points(out / "spring_axis.csv", helix.evaluate(np.linspace(0.0, length, 20 * segments + 1)))
    if no_cad:
        s.notes.append(no_cad)
    else:
        from .cad.occ import helix_spline_shape

        write_shape(helix_spline_shape(helix, wire_radius), out / "spring.step")
        s.outputs.append("spring.step")
        s.notes.append(f"swept with a circle of radius {wire_radius} mm")
    s.seconds = time.perf_counter() - t0
    return (s,)


def _demo_compression_spring(out, no_cad, quiet):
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
    write_points(out / "compression_spring_pitch.csv", spring.pitch_table(), header=("turns", "z", "pitch"))
    if no_cad:
        s.notes.append(no_cad)
    else:
        from .cad.occ_spring import spring_solid

        write_shape(spring_solid(spring), out / "compression_spring.step")
        write_shape(spring.centerline, out / "compression_spring_axis.step")
        s.outputs += ["compression_spring.step", "compression_spring_axis.step"]
    helix_figure(out / "compression_spring.png", spring.centerline,
                 title=f"compression spring: ground ends, pitch {lo:.3g}-{hi:.3g} mm (curvature and torsion C2)")
    s.outputs.append("compression_spring.png")
    s.seconds = time.perf_counter() - t0
    return (s,)


def _demo_terrain(out, no_cad, quiet):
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
    write_points(out / "terrain_grid.csv", sample_on_grid(interp, bounds, (51, 41), quiet=quiet))
    if no_cad:
        s.notes.append(no_cad)
    else:
        write_shape(surface_face(interp, bounds, (41, 33), TERRAIN_FACE_TOL, quiet=quiet)[0], out / "terrain.step")
        s.outputs.append("terrain.step")
        s.notes.append(f"B-spline face within {TERRAIN_FACE_TOL} m of the thin-plate spline")
    surface_figure(out / "terrain.png", interp, bounds, xyz, title="terrain: thin-plate spline of 2000 survey points")
    s.outputs.append("terrain.png")
    s.seconds = time.perf_counter() - t0
    return (s,)


def _write_index(path, entries, total, no_cad):
    lines = ["# geomspline demo", "",
             f"Made by `geomspline demo` in {total:.1f} s from the example data shipped with geomspline."
             + (f" Note: {no_cad}." if no_cad else ""), ""]
    for e in entries:
        lines += [f"## {e.what}", "", e.figures() + ".", ""]
        lines += [f"- `{name}`" for name in e.outputs]
        lines += [f"- note: {note}" for note in e.notes]
        lines.append("")
    Path(path).write_text("\n".join(lines), encoding="utf-8")
