"""Compression springs (geomspline.springs, CompressionSpring) beside build123d and FreeCAD.

1. A closed-and-ground spring D = 20, d = 2, L0 = 50, n_a = 6 (G2 pitch transitions,
   ends ground flat), as a build123d solid, beside build123d's ``Helix`` of the active
   pitch swept (Frenet) with the same circle: the plain spring those tools make (one
   pitch, no closed or ground ends).  Time, validity, and the centreline's largest
   distance from its cylinder measured on the BREP edges (20 points an edge).
2. A variable-pitch spring (pitch shape 1 + sin(pi u)): ours beside the B-spline a user
   would otherwise fit through 40 points a turn of the same designed curve
   (``Edge.make_spline``) and sweep; distance from the designed curve on the BREP.
3. FreeCAD's ``Part.makeHelix`` (freecadcmd, when installed) of the active pitch, swept
   with ``makePipeShell`` (Frenet): time, validity, distance from the cylinder.
"""

import time

import numpy as np

from benchmarks.freecad_job import run_in_freecad

D, d, L0, NA = 20.0, 2.0, 50.0, 6

FREECAD_SCRIPT = """
import json, math, os, time
import Part, FreeCAD
job = json.load(open(os.environ["GEOMSPLINE_BENCH_IN"]))
t = time.perf_counter()
helix = Part.makeHelix(job["pitch"], job["height"], job["radius"])
wire = Part.Wire(helix.Edges)
edge = helix.Edges[0]
circle = Part.Wire(Part.makeCircle(job["wire_radius"], edge.valueAt(edge.FirstParameter),
                                   edge.tangentAt(edge.FirstParameter)))
solid = wire.makePipeShell([circle], True, True)
elapsed = time.perf_counter() - t
worst = 0.0
for e in wire.Edges:
    for i in range(41):
        p = e.valueAt(e.FirstParameter + (e.LastParameter - e.FirstParameter) * i / 40)
        worst = max(worst, abs(math.hypot(p.x, p.y) - job["radius"]))
json.dump(dict(seconds=elapsed, valid=solid.isValid(), solids=len(solid.Solids), radial=worst,
               edges=len(wire.Edges)), open(os.environ["GEOMSPLINE_BENCH_OUT"], "w"))
"""


def edge_points(wire, per_edge=20):
    return np.array([tuple(e.position_at(u)) for e in wire.edges() for u in np.linspace(0, 1, per_edge + 1)])


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def ground_spring():
    import build123d as bd

    from geomspline.cad.build123d import CompressionSpring

    ours_s, spring = timed(lambda: CompressionSpring(D, d, L0, NA))
    ours_dev = np.abs(np.hypot(*edge_points(spring.centerline)[:, :2].T) - D / 2).max()
    pitch = float(spring.spring.pitch(spring.spring.total_coils / 2))

    def baseline():
        helix = bd.Helix(pitch, pitch * NA, D / 2)
        start = bd.Plane(origin=helix.position_at(0), z_dir=helix.tangent_at(0))
        return helix, bd.sweep(start * bd.Circle(d / 2), path=helix, is_frenet=True)

    base_s, (helix, swept) = timed(baseline)
    base_dev = np.abs(np.hypot(*edge_points(bd.Wire([helix]))[:, :2].T) - D / 2).max()
    return dict(workload=f"closed-and-ground spring (D {D:g}, d {d:g}, L0 {L0:g}, n_a {NA}), build123d solid, vs "
                         "build123d Helix + Frenet sweep (one pitch, plain ends)",
                ours_s=ours_s, baseline_s=base_s, ratio=ours_s / base_s, target="<= 10x",
                ours_valid=spring.is_valid, ours_edges=len(spring.centerline.edges()),
                ours_cylinder_dev_over_D=ours_dev / D, base_valid=swept.is_valid,
                base_cylinder_dev_over_D=base_dev / D, base_solids=len(swept.solids()))


def variable_spring():
    import build123d as bd

    from geomspline.cad.build123d import CompressionSpring

    shape = lambda u: 1 + np.sin(np.pi * u)  # noqa: E731
    ours_s, spring = timed(lambda: CompressionSpring(D, d, 70.0, NA, ends="closed", pitch=shape))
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

    base_s, (path, swept) = timed(baseline)
    base_gap = design_gap(np.array([tuple(path.position_at(u)) for u in np.linspace(0, 1, 4001)]))
    return dict(workload="variable-pitch spring (1 + sin(pi u), closed ends), ours vs a B-spline through "
                         "40 points a turn of the same design + Frenet sweep",
                ours_s=ours_s, baseline_s=base_s, ratio=ours_s / base_s, target="<= 10x",
                ours_valid=spring.is_valid, ours_height_error_over_D=ours_gap / D,
                base_valid=swept.is_valid, base_solids=len(swept.solids()), base_height_error_over_D=base_gap / D)


def freecad_helix():
    from geomspline.springs import compression_spring

    spring = compression_spring(D, d, L0, NA)
    pitch = float(spring.pitch(spring.total_coils / 2))
    job = dict(pitch=pitch, height=pitch * NA, radius=D / 2, wire_radius=d / 2)
    out = run_in_freecad(FREECAD_SCRIPT, job, timeout=300)
    if out is None:
        return dict(workload="FreeCAD Part.makeHelix: freecadcmd is not installed")
    ours_s, solid = timed(lambda: _our_solid(spring))
    return dict(workload="the same spring: ours (geomspline.cad.occ.spring_solid) vs FreeCAD Part.makeHelix + "
                         "makePipeShell (Frenet; one pitch, plain ends)",
                ours_s=ours_s, baseline_s=out["seconds"], ratio=ours_s / out["seconds"], target="<= 10x",
                ours_valid=solid, base_valid=out["valid"], base_solids=out["solids"],
                base_cylinder_dev_over_D=out["radial"] / D, base_edges=out["edges"])


def _our_solid(spring):
    from OCP.BRepCheck import BRepCheck_Analyzer

    from geomspline.cad import occ

    return bool(BRepCheck_Analyzer(occ.spring_solid(spring)).IsValid())


def run():
    try:
        import build123d  # noqa: F401
    except ImportError:
        return [dict(workload="springs: build123d is not installed")]
    return [ground_spring(), variable_spring(), freecad_helix()]


if __name__ == "__main__":
    for row in run():
        print(row)
