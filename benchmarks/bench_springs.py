"""Compression springs (geomspline.springs, CompressionSpring) beside build123d and FreeCAD.

1. A closed-and-ground spring D = 20, d = 2, L0 = 50, n_a = 6 (G2 pitch transitions,
   ends ground flat), as a build123d solid, beside build123d's ``Helix`` of the active
   pitch swept (Frenet) with the same circle: the plain spring those tools make (one
   pitch, no closed or ground ends).  Time, validity, and the centreline's largest
   distance from its cylinder measured on the BREP edges (20 points an edge).
2. A variable-pitch spring (pitch shape 1 + sin(pi u)): ours beside the B-spline a user
   would otherwise fit through 40 points a turn of the same designed curve
   (``Edge.make_spline``) and sweep; distance from the designed curve on the BREP.
3. In freecadcmd (when installed), the GeomSpline workbench's ground spring
   (``compression_spring`` + ``freecad.geomspline.shapes.spring_solid``, what the
   CompressionSpring feature builds) beside FreeCAD's ``Part.makeHelix`` of the active
   pitch swept with ``makePipeShell`` (Frenet, plain ends): time, validity, distance
   from the cylinder.

Times are the best of three runs on each side (``benchmarks.timing.best_times``; a first
run also pays for importing OCP's modules), the FreeCAD side's inside freecadcmd; the
process CPU times beside them (the machine is shared: wall time moves with its load).
"""

import numpy as np

from benchmarks.freecad_job import run_in_freecad
from benchmarks.timing import best_times

D, d, L0, NA = 20.0, 2.0, 50.0, 6

FREECAD_SCRIPT = """
import json, math, os, sys, time
import Part, FreeCAD
import freecad
job = json.load(open(os.environ["GEOMSPLINE_BENCH_IN"]))
sys.path.insert(0, job["root"])
freecad.__path__.append(os.path.join(job["root"], "freecad"))   # this checkout's workbench
from freecad.geomspline.shapes import spring_solid
from geomspline.springs import compression_spring
ours, ours_cpu = [], []
for _ in range(3):
    t, c = time.perf_counter(), time.process_time()
    spring = compression_spring(*job["spring"])
    ground = spring_solid(spring)
    ours.append(time.perf_counter() - t)
    ours_cpu.append(time.process_time() - c)
elapsed, cpu = [], []
for _ in range(3):
    t, c = time.perf_counter(), time.process_time()
    helix = Part.makeHelix(job["pitch"], job["height"], job["radius"])
    wire = Part.Wire(helix.Edges)
    edge = helix.Edges[0]
    circle = Part.Wire(Part.makeCircle(job["wire_radius"], edge.valueAt(edge.FirstParameter),
                                       edge.tangentAt(edge.FirstParameter)))
    solid = wire.makePipeShell([circle], True, True)
    elapsed.append(time.perf_counter() - t)
    cpu.append(time.process_time() - c)
worst = 0.0
for e in wire.Edges:
    for i in range(41):
        p = e.valueAt(e.FirstParameter + (e.LastParameter - e.FirstParameter) * i / 40)
        worst = max(worst, abs(math.hypot(p.x, p.y) - job["radius"]))
json.dump(dict(seconds=min(elapsed), cpu=min(cpu), ours_cpu=min(ours_cpu), valid=solid.isValid(), solids=len(solid.Solids), radial=worst,
               edges=len(wire.Edges), ours=min(ours), ours_valid=ground.isValid(), ours_solids=len(ground.Solids),
               version=".".join(FreeCAD.Version()[:3])), open(os.environ["GEOMSPLINE_BENCH_OUT"], "w"))
"""


def edge_points(wire, per_edge=20):
    return np.array([tuple(e.position_at(u)) for e in wire.edges() for u in np.linspace(0, 1, per_edge + 1)])


def timed(fn):
    """(best of three wall times, CPU times, the result of the last run)."""
    out = []
    return (*best_times(lambda: out.append(fn())), out[-1])


def cpu_ratio(ours_cpu, base_cpu):
    return dict(ours_cpu_s=ours_cpu, baseline_cpu_s=base_cpu, cpu_ratio=ours_cpu / base_cpu)


def ground_spring():
    import build123d as bd

    from geomspline.cad.build123d import CompressionSpring

    ours_s, ours_cpu, spring = timed(lambda: CompressionSpring(D, d, L0, NA))
    ours_dev = np.abs(np.hypot(*edge_points(spring.centerline)[:, :2].T) - D / 2).max()
    pitch = float(spring.spring.pitch(spring.spring.total_coils / 2))

    def baseline():
        helix = bd.Helix(pitch, pitch * NA, D / 2)
        start = bd.Plane(origin=helix.position_at(0), z_dir=helix.tangent_at(0))
        return helix, bd.sweep(start * bd.Circle(d / 2), path=helix, is_frenet=True)

    base_s, base_cpu, (helix, swept) = timed(baseline)
    base_dev = np.abs(np.hypot(*edge_points(bd.Wire([helix]))[:, :2].T) - D / 2).max()
    return dict(workload=f"closed-and-ground spring (D {D:g}, d {d:g}, L0 {L0:g}, n_a {NA}), build123d solid, vs "
                         "build123d Helix + Frenet sweep (one pitch, plain ends)",
                ours_s=ours_s, baseline_s=base_s, ratio=ours_s / base_s, target="<= 10x",
                ours_valid=spring.is_valid, ours_edges=len(spring.centerline.edges()),
                ours_cylinder_dev_over_D=ours_dev / D, base_valid=swept.is_valid,
                base_cylinder_dev_over_D=base_dev / D, base_solids=len(swept.solids()), **cpu_ratio(ours_cpu, base_cpu))


def variable_spring():
    import build123d as bd

    from geomspline.cad.build123d import CompressionSpring

    shape = lambda u: 1 + np.sin(np.pi * u)  # noqa: E731
    ours_s, ours_cpu, spring = timed(lambda: CompressionSpring(D, d, 70.0, NA, ends="closed", pitch=shape))
    design = spring.spring._design

    def design_gap(points):
        theta = np.unwrap(np.arctan2(points[:, 1], points[:, 0]))
        theta -= 2 * np.pi * np.floor(theta[0] / (2 * np.pi) + 0.5)
        return np.abs(points[:, 2] - design.points(theta)[:, 2]).max()  # height at the same angle

    ours_gap = design_gap(edge_points(spring.centerline))
    theta = np.linspace(0, design.theta_end, int(40 * spring.spring.total_coils) + 1)

    def baseline():
        path = bd.Edge.make_spline([bd.Vector(*p) for p in design.points(theta)])
        start = bd.Plane(origin=path.position_at(0), z_dir=path.tangent_at(0))
        return path, bd.sweep(start * bd.Circle(d / 2), path=path, is_frenet=True)

    base_s, base_cpu, (path, swept) = timed(baseline)
    base_gap = design_gap(np.array([tuple(path.position_at(u)) for u in np.linspace(0, 1, 4001)]))
    return dict(workload="variable-pitch spring (1 + sin(pi u), closed ends), ours vs a B-spline through "
                         "40 points a turn of the same design + Frenet sweep",
                ours_s=ours_s, baseline_s=base_s, ratio=ours_s / base_s, target="<= 10x",
                ours_valid=spring.is_valid, ours_height_error_over_D=ours_gap / D,
                base_valid=swept.is_valid, base_solids=len(swept.solids()), base_height_error_over_D=base_gap / D,
                **cpu_ratio(ours_cpu, base_cpu))


def freecad_helix():
    from pathlib import Path

    from geomspline.springs import compression_spring

    spring = compression_spring(D, d, L0, NA)
    pitch = float(spring.pitch(spring.total_coils / 2))
    job = dict(pitch=pitch, height=pitch * NA, radius=D / 2, wire_radius=d / 2, spring=[D, d, L0, NA],
               root=str(Path(__file__).resolve().parent.parent))
    out = run_in_freecad(FREECAD_SCRIPT, job, timeout=300)
    if out is None:
        return dict(workload="FreeCAD Part.makeHelix: freecadcmd is not installed")
    return dict(workload=f"the same spring in FreeCAD {out['version']} (freecadcmd): ours (compression_spring + the "
                         "workbench's spring_solid) vs Part.makeHelix + makePipeShell (Frenet; one pitch, plain ends)",
                ours_s=out["ours"], baseline_s=out["seconds"], ratio=out["ours"] / out["seconds"], target="<= 10x",
                ours_valid=out["ours_valid"], ours_solids=out["ours_solids"], base_valid=out["valid"],
                base_solids=out["solids"], base_cylinder_dev_over_D=out["radial"] / D, base_edges=out["edges"],
                **cpu_ratio(out["ours_cpu"], out["cpu"]))


def run():
    try:
        import build123d  # noqa: F401
    except ImportError:
        return [dict(workload="springs: build123d is not installed")]
    return [ground_spring(), variable_spring(), freecad_helix()]


if __name__ == "__main__":
    for row in run():
        print(row)
