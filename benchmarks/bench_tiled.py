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
  such tasks at 1e8 (chunks, tiles and the quadtree's sparse counts grow as N, the cut
  pieces of this file in random order as chunks x tiles), over 2 workers, plus the
  scheduler's measured overhead per task times the tasks at 1e8; the fitted tiles'
  models (kept on the workers) as N.  Stated as such in the row.
* The scaling of the counting and the cuts (:func:`scaling`, one process, 1e5-4e6
  points in chunks of 2^16): the sparse counts beside the previous dense ones, the
  grid-cell cuts beside the previous x strips, and the pieces a tile takes.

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

    from geomspline.formats.pointcloud import PointCloud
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
    counting as r too (sparse counts: about N a level), the cut pieces (chunks x tiles
    for a file in random order, as here) as r^2) over the workers; plus the wall time the run did
    not spend computing on the workers (the client's quadtree loop and geometry, idle
    workers, transfers) times r; plus dask's measured cost per task times the tasks at
    target.  An estimate, not a run."""
    r = target / n
    by_kind = _durations(tasks)
    square = ("getitem",)  # chunks x tiles for a file in random order (a LAS file in strips: as r)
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


def _strip_cut(xyz, layout, boxes):
    """The previous cut (the baseline of :func:`scaling`): per box, the chunk's sites in
    the box's x strip (sorted by x), then filtered by y: chunk x (tiles along y) work."""
    from geomspline.scattered.partition import PartitionOfUnityTPS

    z = PartitionOfUnityTPS.frame(layout).quadtree_coordinates(xyz[:, :2])
    order = np.argsort(z[:, 0], kind="stable")
    zx = z[order, 0]
    out = []
    for x0, x1, y0, y1 in boxes:
        strip = order[np.searchsorted(zx, x0, side="left"):np.searchsorted(zx, x1, side="right")]
        out.append(xyz[np.sort(strip[(z[strip, 1] >= y0) & (z[strip, 1] <= y1)])])
    return out


def scaling(sizes=(int(1e5), int(1e6), int(4e6)), chunk=1 << 16, tile=25_000):
    """The two parts of TiledSurface that grew as N^2 / (chunk x leaf), run in one
    process as the workers run them (summed over chunks, no dask): the quadtree's
    counting (dense: every level's cells searched in every chunk, the previous way;
    sparse: each chunk's occupied cells, merged) and the cut of every chunk by every
    tile's reach box (previous: x strips; now: by tile-grid cell), with the pieces a
    tile takes from chunks in file order shuffled (random) and in strips (a LAS file's
    flight lines).  Tiles of ``tile`` sites, so tiles grow as N too."""
    from geomspline.scattered import tiled
    from geomspline.scattered.partition import PartitionOfUnityTPS
    from geomspline.scattered.quadtree import count_in_cells, merge_counts, occupied_cells
    from geomspline.scattered.quadtree import quadtree_leaves, sparse_count

    rows = []
    for n in sizes:
        rng = np.random.default_rng(1)
        xyz = np.column_stack([rng.random((n, 2)) * 1000.0, np.zeros(n)])
        lo, hi = xyz[:, :2].min(axis=0), xyz[:, :2].max(axis=0)
        shift, scale = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
        layout = PartitionOfUnityTPS.frame(dict(smoothing=0.0, leaf_size=48, overlap=1.5, margin=1.6, min_points=24,
                                                n=n, shift=shift, scale=scale, umin=(lo - shift) / scale,
                                                umax=(hi - shift) / scale)).layout()
        frame = PartitionOfUnityTPS.frame(layout)
        chunks = [xyz[a:a + chunk] for a in range(0, n, chunk)]
        codes = [tiled._codes(c, layout) for c in chunks]
        args = (frame._mx, frame._my, frame.leaf_size, frame.border_leaf_size)
        t = time.perf_counter()
        dense = quadtree_leaves(None, *args, count=lambda s, w: np.sum([count_in_cells(c, s, w) for c in codes], 0))
        dense_s = time.perf_counter() - t
        t = time.perf_counter()
        sparse = quadtree_leaves(None, *args, count=lambda s, w: sparse_count(
            s, w, lambda p, k: merge_counts(*(occupied_cells(c, p, k) for c in codes))))
        sparse_s = time.perf_counter() - t
        assert all(np.array_equal(a, b) for a, b in zip(dense, sparse))
        side = round(np.sqrt(n / tile))
        zmax = frame._zmax
        boxes = [np.array([i, i + 1.1, j, j + 1.1]) * np.repeat(zmax / side, 2) - [0.05 * zmax[0] / side, 0,
                                                                                      0.05 * zmax[1] / side, 0]
                 for i in range(side) for j in range(side)]
        t = time.perf_counter()
        old = [_strip_cut(c, layout, boxes) for c in chunks]
        strip_s = time.perf_counter() - t
        t = time.perf_counter()
        new = [tiled._cut(c, layout, boxes, (side, side)) for c in chunks]
        grid_s = time.perf_counter() - t
        assert all(np.array_equal(a, b) for o, w in zip(old, new) for a, b in zip(o, w))
        strips = xyz[np.lexsort((xyz[:, 1], np.floor(xyz[:, 0] / 1000.0 * side)))]  # flight lines along y
        pieces = {}
        for name, cloud in (("random", xyz), ("strips", strips)):
            zb = [frame.quadtree_coordinates(np.array([c[:, :2].min(axis=0), c[:, :2].max(axis=0)])).T.ravel()
                  for c in (cloud[a:a + chunk] for a in range(0, n, chunk))]
            pieces[name] = sum(int(((b[0] <= x1) & (b[1] >= x0) & (b[2] <= y1) & (b[3] >= y0)))
                               for b in zb for x0, x1, y0, y1 in boxes)
        rows.append(dict(workload=f"TiledSurface's quadtree counting, N={n:.0e} in {len(chunks)} chunks: sparse "
                                  "per-chunk counts vs every level's cells in every chunk (one process)",
                         ours_s=sparse_s, baseline_s=dense_s, ratio=sparse_s / dense_s, target="",
                         leaves=len(dense[0])))
        rows.append(dict(workload=f"TiledSurface's cuts, N={n:.0e}, {len(chunks)} chunks x {len(boxes)} tiles: "
                                  "by tile-grid cell vs by x strip (one process)",
                         ours_s=grid_s, baseline_s=strip_s, ratio=grid_s / strip_s, target="",
                         pieces_random_order=pieces["random"], pieces_strip_order=pieces["strips"],
                         pieces_before=len(chunks) * len(boxes)))
    return rows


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
    # last: a worker or child started after this process grew reports its size as its own peak
    # (Linux keeps the high-water mark across fork and exec)
    return rows + scaling()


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
