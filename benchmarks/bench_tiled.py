"""Tiled surfaces on dask.distributed (geomspline.scattered.tiled) beside one process.

* N = 1e6 (``--n`` for more, e.g. 1e7) points of Franke's function on 1 km x 1 km, read
  from a LAZ file: TiledSurface on a LocalCluster of 2 worker processes (fit + a
  500 x 500 grid) beside single-process PartitionOfUnityTPS (the same surface, fit +
  the same grid) and scipy's RBFInterpolator(neighbors=50) (fit + the same grid); the
  peak memory of each worker and of each single process; the largest difference from
  PartitionOfUnityTPS (relative to the relief); the CPU seconds of all (the client and
  both workers; the child), which a machine shared with other work slows less than the
  wall time.  Target: <= 1x PartitionOfUnityTPS's time (two workers beside one process).
* N = 1e8, extrapolated, not run: with the default 250,000 sites a tile, a tile of 1e8
  points holds as many sites and patches as a tile of 1e6 points at 1e6's density (the
  quadtree is scale-free on such data), so the 1e6 run's tiles are the sample: its
  measured task times (dask's task stream) per kind of task, scaled by the number of
  such tasks at 1e8 (chunks and tiles grow as N, the quadtree's counting rounds as
  chunks x levels), over 2 workers, plus the scheduler's measured overhead per task
  times the tasks at 1e8; the fitted tiles' models (kept on the workers) as N.  Stated
  as such in the row.

    python benchmarks/bench_tiled.py [--n 1e6 1e7]
"""

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

GRID = 500
_CHILD = r"""
import resource, sys, time, numpy as np, laspy
from scipy.interpolate import RBFInterpolator
from geomspline.scattered import PartitionOfUnityTPS, sample_grid
path, kind = sys.argv[1], sys.argv[2]
las = laspy.read(path)
xy, z = np.column_stack([las.x, las.y]), np.asarray(las.z, float)
box = (xy[:, 0].min(), xy[:, 0].max(), xy[:, 1].min(), xy[:, 1].max())
t = time.perf_counter()
f = PartitionOfUnityTPS(xy, z) if kind == "pou" else RBFInterpolator(xy, z, neighbors=50, kernel="thin_plate_spline")
_, _, Z = sample_grid(f, box, (%d, %d))
seconds = time.perf_counter() - t
np.save(sys.argv[3], Z)
use = resource.getrusage(resource.RUSAGE_SELF)
print(seconds, use.ru_maxrss / 2**20, use.ru_utime + use.ru_stime)
""" % (GRID, GRID)


def make_cloud(path, n, seed=0):
    import laspy

    from geomspline.scattered import franke

    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 1000.0
    header = laspy.LasHeader(point_format=3, version="1.2")
    header.scales, header.offsets = [1e-4, 1e-4, 1e-4], [0.0, 0.0, 0.0]
    las = laspy.LasData(header)
    las.x, las.y, las.z = xy[:, 0], xy[:, 1], 30.0 * franke(xy / 1000.0)
    las.classification = np.full(n, 2, dtype=np.uint8)
    las.write(path)


def single(path, kind, out):
    """(seconds, peak GiB, CPU seconds) of one single-process fit + grid, in a child."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    res = subprocess.run([sys.executable, "-c", _CHILD, path, kind, out], capture_output=True, text=True, env=env,
                         check=True)
    return tuple(float(v) for v in res.stdout.split())


def _peak_gib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20


def _model_bytes(piece):
    """Bytes of the arrays a fitted tile keeps (its sites, coefficients, nested fits)."""
    total = 0
    for value in vars(piece).values():
        if isinstance(value, np.ndarray):
            total += value.nbytes
        elif isinstance(value, dict):
            total += sum(_model_bytes(v) for v in value.values() if hasattr(v, "__dict__"))
    return total


def _cpu_s():
    use = resource.getrusage(resource.RUSAGE_SELF)
    return use.ru_utime + use.ru_stime


def tiled(path, workers=2):
    """Fit + grid on a fresh LocalCluster: seconds, workers' peak GiB, grid, task stream."""
    from distributed import get_task_stream

    from geomspline.pointcloud import PointCloud
    from geomspline.scattered import sample_grid
    from geomspline.scattered.tiled import TiledSurface, local_client

    client = local_client(workers)
    try:
        cpu0 = sum(client.run(_cpu_s).values()) + _cpu_s()
        t = time.perf_counter()
        with get_task_stream(client) as stream:
            surface = TiledSurface(PointCloud(path, chunk_points=1 << 20), client=client)
            fit = time.perf_counter() - t
            _, _, Z = sample_grid(surface, surface.bounds, (GRID, GRID))
        seconds = time.perf_counter() - t
        cpu = sum(client.run(_cpu_s).values()) + _cpu_s() - cpu0
        peaks = sorted(client.run(_peak_gib).values())
        model = sum(client.gather(client.map(_model_bytes, surface._pieces)))
        info = dict(model_gib=model / 2**30, cpu_s=cpu, per_task_s=per_task_cost(client), tiles=len(surface.tile_names), sites_per_tile=float(np.mean(surface.tile_sites)), fit_s=fit,
                    patches=surface.n_patches)
        return seconds, peaks, Z, stream.data, info
    finally:
        client.close()
        client.cluster.close()


def _durations(tasks):
    """Seconds of compute and task counts by kind of task (the key's prefix)."""
    out = {}
    for task in tasks:
        kind = task["key"][0] if isinstance(task["key"], tuple) else task["key"]
        kind = kind.rsplit("-", 1)[0]
        for part in task["startstops"]:
            if part["action"] == "compute":
                s, c = out.get(kind, (0.0, 0))
                out[kind] = (s + part["stop"] - part["start"], c + 1)
    return out


def extrapolate(n, seconds, tasks, per_task, workers=2, target=1e8):
    """Seconds of the whole run at ``target`` points (and a grid of as many nodes a point)
    from the run at n: the compute of each kind of task scaled by how that kind grows
    (r = target / n: reading, binning, cutting, tiles, grid blocks as r; the quadtree's
    counting, which searches every level's cells (~N) in every chunk (~N), and the cut
    pieces (chunks x tiles) as r^2) over the workers; plus the wall time the run did
    not spend computing on the workers (the client's quadtree loop and geometry, idle
    workers, transfers) times r; plus dask's measured cost per task times the tasks at
    target.  An estimate, not a run."""
    r = target / n
    by_kind = _durations(tasks)
    square = ("_count", "_sum", "getitem")
    compute = sum(s for s, _ in by_kind.values())
    serial = max(0.0, seconds - compute / workers)
    compute_t = sum(s * (r * r if k in square else r) for k, (s, _) in by_kind.items())
    tasks_t = sum(c * (r * r if k in square else r) for k, (_, c) in by_kind.items())
    return compute_t / workers + serial * r + per_task * tasks_t, serial, tasks_t, by_kind


def _noop(i):
    return i


def per_task_cost(client, count=400):
    """Wall seconds per trivial task submitted and gathered (dask's own cost)."""
    t = time.perf_counter()
    client.gather(client.map(_noop, range(count), pure=False))
    return (time.perf_counter() - t) / count


def run(sizes=(int(1e6),)):
    rows = []
    for n in sizes:
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "cloud.laz")
            make_cloud(path, n)
            seconds, peaks, Z, tasks, info = tiled(path)
            info["own_sites_per_tile"] = n / info["tiles"]
            pou_s, pou_gib, pou_cpu = single(path, "pou", os.path.join(folder, "pou.npy"))
            reference = np.load(os.path.join(folder, "pou.npy"))
            relief = float(np.ptp(reference))
            rows.append(dict(workload=f"TiledSurface, 2 workers, N={n:.0e}: fit + {GRID}x{GRID} grid vs "
                                      "PartitionOfUnityTPS in one process",
                             ours_s=seconds, baseline_s=pou_s, ratio=seconds / pou_s, target="<= 1x",
                             worker_peak_gib=peaks[-1], single_peak_gib=pou_gib, single_cpu_s=pou_cpu,
                             max_diff_rel=float(np.abs(Z - reference).max() / relief), **info))
            if n <= int(1e6):
                rbf_s, rbf_gib, rbf_cpu = single(path, "rbf", os.path.join(folder, "rbf.npy"))
                rows.append(dict(workload=f"TiledSurface, 2 workers, N={n:.0e}: fit + grid vs "
                                          "RBFInterpolator(neighbors=50) in one process",
                                 ours_s=seconds, baseline_s=rbf_s, ratio=seconds / rbf_s, target="",
                                 rbf_peak_gib=rbf_gib, rbf_cpu_s=rbf_cpu))
            if n == sizes[0]:
                est, serial, tasks_t, by_kind = extrapolate(n, seconds, tasks, info["per_task_s"])
                rows.append(dict(workload=f"N=1e8 EXTRAPOLATED (not run) from the N={n:.0e} run's tiles and "
                                          "task times, 2 workers: fit + a grid of 0.25 nodes a point",
                                 ours_s=est, baseline_s=None, ratio=None, target="",
                                 tiles_1e8=info["tiles"] * 1e8 / n,
                                 # the fitted tiles stay on the workers: their models grow as N
                                 model_gib_per_worker_1e8=info["model_gib"] * 1e8 / n / 2,
                                 serial_s=serial, tasks_1e8=tasks_t, per_task_s=info["per_task_s"],
                                 **{f"{k}_s": s for k, (s, _) in by_kind.items()}))
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=float, nargs="+", default=[1e6])
    args = parser.parse_args()
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from benchmarks.__main__ import details

    for row in run(tuple(int(v) for v in args.n)):
        ratio = f"{row['ratio']:.2f}x" if row.get("ratio") else ""
        base = f"{row['baseline_s']:.1f} s" if row.get("baseline_s") else ""
        print(f"{row['workload']}: {row['ours_s']:.1f} s vs {base} {ratio}; {details(row)}")
