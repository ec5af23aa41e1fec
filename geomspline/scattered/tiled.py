"""Tiled scattered-data surfaces on dask.distributed: the partition of unity of
:class:`PartitionOfUnityTPS` (Wang & Wang, Computational Geometry, §6.5, (6.5.4) in
every patch; the blending is beyond the book) with its patches fitted tile by tile on
the workers of a cluster.  dask is imported when a surface is made, never at import.

Every step that looks at the points runs where they are read (a task per chunk); the
client holds sums: the bounding box, the quadtree's cell counts, the patch geometry.
"""

from __future__ import annotations

import math
import operator
import warnings

import numpy as np

from ..core.validation import _duplicate_groups, as_query_points, as_smoothing, finite_surface_values
from . import _tps_kernel as _tk
from .partition import OutOfReach, PartitionOfUnityTPS
from .quadtree import cell_codes, merge_counts, occupied_cells, quadtree_leaves, sparse_count

__all__ = ["TiledSurface", "TileError", "local_client"]

#: a tile first loads the sites within this many fit-region half-widths of its patches,
#: then (for a patch that grows past them: sparse data) twice as many, up to ``max_reach``
FIRST_REACH = 2.0


class TileError(ValueError):
    """A tile that cannot be fitted from its data (the message names the tile)."""


# -- tasks (run on the workers) ----------------------------------------------------
def _array_chunk(xyz):
    return np.ascontiguousarray(xyz, dtype=float).reshape(-1, 3)


def _stats(xyz):
    """(count, xy min, xy max) of a chunk."""
    if len(xyz) == 0:
        return 0, None, None
    return len(xyz), xyz[:, :2].min(axis=0), xyz[:, :2].max(axis=0)


def _normalised(xyz, layout):
    return (xyz[:, :2] - layout["shift"]) / layout["scale"]


def _u_sum(xyz, layout):
    return _normalised(xyz, layout).sum(axis=0)


def _farthest(xyz, layout, a, axis=None):
    """(measure, site) of the chunk's normalised site farthest from site ``a`` (squared
    distance) or, given ``axis``, from the line a + t axis (|cross product|): one step
    of ``_tps_kernel.collinearity`` on a chunk; (-1, None) for an empty chunk."""
    if len(xyz) == 0:
        return -1.0, None
    u = _normalised(xyz, layout)
    d = u - a
    m = (d * d).sum(axis=1) if axis is None else np.abs(d[:, 0] * axis[1] - d[:, 1] * axis[0])
    i = int(np.argmax(m))
    return float(m[i]), u[i]


def _codes(xyz, layout):
    frame = PartitionOfUnityTPS.frame(layout)
    return cell_codes(frame.cells(frame.quadtree_coordinates(xyz[:, :2])), frame._my)


def _cut(xyz, layout, boxes, grid):
    """The chunk's sites within each box (x0, x1, y0, y1) of quadtree coordinates, in
    the chunk's order: a box's sites are looked up among those of the cells of the
    ``grid`` (nx, ny: the tile grid) that it meets, so the work is the chunk's size
    plus the sites found, not the chunk's size per box."""
    frame = PartitionOfUnityTPS.frame(layout)
    z = frame.quadtree_coordinates(xyz[:, :2])
    nx, ny = grid
    size = frame._zmax / [nx, ny]
    c = np.clip(np.floor(z / size).astype(np.int64), 0, [nx - 1, ny - 1])
    order = np.argsort(c[:, 0] * ny + c[:, 1], kind="stable")
    start = np.searchsorted((c[:, 0] * ny + c[:, 1])[order], np.arange(nx * ny + 1))
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
    span = np.clip(np.floor(np.clip(boxes, 0.0, np.repeat(frame._zmax, 2)) / np.repeat(size, 2)), 0,
                   [nx - 1, nx - 1, ny - 1, ny - 1]).astype(np.int64)  # the grid cells each box meets
    zx, zy = z[:, 0], z[:, 1]
    out = []
    for (x0, x1, y0, y1), (i0, i1, j0, j1) in zip(boxes.tolist(), span.tolist()):
        near = np.concatenate([order[start[i * ny + j0]:start[i * ny + j1 + 1]] for i in range(i0, i1 + 1)])
        a, b = zx[near], zy[near]
        out.append(xyz[np.sort(near[(a >= x0) & (a <= x1) & (b >= y0) & (b <= y1)])])
    return out


def _fit_tile(layout, leaves, ids, name, reach, *parts):
    """The PartitionOfUnityTPS piece of one tile: its patches on the sites in reach."""
    xyz = np.concatenate(parts) if parts else np.empty((0, 3))
    groups = _duplicate_groups(xyz[:, :2])
    if groups:
        p = xyz[groups[0][0]]
        more = f" (and {len(groups) - 1} more)" if len(groups) > 1 else ""
        raise TileError(f"tile {name}: duplicate sites at ({p[0]:.17g}, {p[1]:.17g}){more}: remove or average them")
    try:
        return PartitionOfUnityTPS.piece(layout, leaves, ids, xyz[:, :2], xyz[:, 2], reach)
    except OutOfReach as exc:  # a result, not an error: the client loads more
        return OutOfReach(exc.patch, exc.radius, len(xyz))
    except ValueError as exc:  # a degenerate cluster: SingularSystemError and its kind
        raise TileError(f"tile {name}: {exc}") from None


def _summary(piece):
    """(sites loaded, overflow patch ids) of a fitted tile, or its OutOfReach."""
    return piece if isinstance(piece, OutOfReach) else (len(piece.xy), piece.overflow_ids)


def _partial(piece, q):
    return piece.accumulate(q)


def _tile_face(pieces, rect, tol, max_knots):
    """The B-spline face (``fit_bspline_surface``) of the surface over one tile's
    rectangle, from the pieces whose weights reach it (its own first)."""
    from .surface import fit_bspline_surface

    def surface(q):
        num, den = np.zeros(len(q)), np.zeros(len(q))
        for p in pieces:
            a, b = p.accumulate(q)
            num += a
            den += b
        return num / den

    x0, x1, y0, y1 = rect
    xy = pieces[0].xy
    xy = xy[(xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)]
    z = surface(xy) if len(xy) else np.empty(0)
    return fit_bspline_surface(xy, z, tol, bounds=rect, start=16, max_knots=max_knots, function=surface)


# -- the client side -----------------------------------------------------------------
def local_client(workers=2):
    """A dask ``Client`` on a new ``LocalCluster`` of ``workers`` processes, one thread
    each (close both with ``client.close(); client.cluster.close()``)."""
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                           dashboard_address=":0")
    return Client(cluster)


class TiledSurface:
    """:class:`PartitionOfUnityTPS` fitted and evaluated tile by tile on dask.distributed.

    The quadtree, its patches and their local thin-plate splines are those of
    ``PartitionOfUnityTPS(xy, z, ...)`` on the same points and options; the patches are
    grouped by their centres into a grid of tiles, each fitted as one task on the sites
    within reach of its patches (sites that the task's chunk tasks cut out where the
    points were read); every evaluation sums the tiles' shares of the blend (6.5.4 per
    patch, blended by the partition of unity), so the surface is the whole partition's:
    equal to it up to rounding, C^1 across tile borders as across patch borders, and
    the same for any number of workers or task order.

    Parameters
    ----------
    points : PointCloud or (N, 3) array_like
        A :class:`geomspline.formats.pointcloud.PointCloud` (read chunk by chunk on the workers)
        or x, y, z points (cut into chunks and sent to the cluster).
    client : distributed.Client, keyword-only
        Default: :func:`local_client` with ``workers`` processes (closed by :meth:`close`).
    workers : int, keyword-only
        Workers of the default local cluster (default 2).
    tiles : (nx, ny), keyword-only
        The tile grid; default about ``tile_points`` sites a tile, at least two tiles
        a worker.
    tile_points : int, keyword-only
        Sites per tile for the default grid (default 250,000).
    smoothing, leaf_size, overlap, margin, min_points : as for PartitionOfUnityTPS
        (smoothing a scalar).
    max_reach : float, keyword-only
        A tile's task loads the sites within 2 fit-region half-widths of its patches,
        and where a patch must grow past them (sparse data), within 4, 8, ... up to this
        (default 8): the bound on the sites a task holds.  Past it, ``TileError``.
    progress : callable, keyword-only
        ``progress(done, total)`` as tiles are fitted.
    chunk_points : int, keyword-only
        Points per chunk when ``points`` is an array (default 2^18).

    Attributes
    ----------
    n, tile_grid, tile_names, tile_rects (T, 4) (x0, x1, y0, y1 of each tile),
    tile_sites (T,) (sites each tile's task loaded), n_patches, bounds (of the data).

    Raises
    ------
    TileError
        A tile that cannot be fitted from its data: its patches need sites beyond its
        reach (too few points near it), duplicate sites, a degenerate cluster.
    ValueError
        For fewer than 3 points, points all collinear (PartitionOfUnityTPS's test, from
        chunk reductions) or options out of range.
    """

    def __init__(self, points, *, client=None, workers=2, tiles=None, tile_points=250_000,
                 smoothing=0.0, leaf_size=48, overlap=1.5, margin=1.6, min_points=24,
                 max_reach=8.0, progress=None, chunk_points=1 << 18):
        if np.ndim(smoothing) != 0:
            raise ValueError("TiledSurface: smoothing must be one number (the same in every patch)")
        smoothing = as_smoothing(smoothing, 1)
        self._own = client is None
        self.client = client = local_client(workers) if client is None else client
        try:
            self._build(points, tiles, tile_points, smoothing, leaf_size, overlap,
                        margin, min_points, float(max_reach), progress, int(chunk_points))
        except BaseException:
            self.close()
            raise

    def _build(self, points, tiles, tile_points, smoothing, leaf_size, overlap, margin, min_points,
               max_reach, progress, chunk_points):
        client = self.client
        chunks = self._chunks(points, chunk_points)
        every = client.gather(client.map(_stats, chunks))
        chunks = [c for c, s in zip(chunks, every) if s[0]]  # (empty chunks dropped: no site cut from them)
        stats = [s for s in every if s[0]]
        n = sum(s[0] for s in stats)
        if n < 3:
            too_few = getattr(points, "too_few", None)
            raise too_few(n) if too_few else ValueError(f"at least 3 data points are needed, got {n}")
        lo = np.min([s[1] for s in stats], axis=0)
        hi = np.max([s[2] for s in stats], axis=0)
        shift = 0.5 * (lo + hi)  # as normalisation() does: min/max are exact, so is this
        scale = 0.5 * float(np.max(hi - lo))
        if not scale > 0:
            scale = 1.0
        layout = dict(smoothing=smoothing, leaf_size=leaf_size, overlap=overlap, margin=margin,
                      min_points=min_points, n=n, shift=shift, scale=scale,
                      umin=(lo - shift) / scale, umax=(hi - shift) / scale)
        frame = PartitionOfUnityTPS.frame(layout)  # validates the options
        layout = frame.layout()
        self.n, self.bounds, self._frame = n, (lo[0], hi[0], lo[1], hi[1]), frame

        self._refuse_collinear(chunks, layout)
        codes = client.map(_codes, chunks, layout=layout)

        def counts(prefixes, shift):  # one level's cells sent once to each worker, sparse sums there
            prefixes = client.scatter(prefixes, broadcast=True, hash=False)
            parts = client.map(occupied_cells, codes, prefixes=prefixes, shift=shift)
            while len(parts) > 1:
                parts = [client.submit(merge_counts, *parts[i:i + 8]) for i in range(0, len(parts), 8)]
            return parts[0].result()

        def count(start, size):
            return sparse_count(start, size, counts)

        leaves = quadtree_leaves(None, frame._mx, frame._my, frame.leaf_size, frame.border_leaf_size, count=count)
        del codes
        cz, R, Rf, _, _ = frame.patch_geometry(leaves)
        self.n_patches = len(cz)
        zmax = frame._zmax
        if tiles is None:  # about tile_points sites a tile, at least two tiles a worker
            workers = len(client.scheduler_info().get("workers", {})) or 1
            t = max(2 * workers, math.ceil(n / int(tile_points)))
            tx = max(1, round(math.sqrt(t * zmax[0] / zmax[1])))
            tiles = (tx, max(1, math.ceil(t / tx)))
        tx, ty = (int(v) for v in tiles)
        if tx < 1 or ty < 1:
            raise ValueError(f"tiles must be two counts >= 1, got {tiles}")
        cell = np.floor(cz / zmax * [tx, ty]).astype(int)
        tile_of = np.minimum(cell[:, 0], tx - 1) * ty + np.minimum(cell[:, 1], ty - 1)
        keep = [t for t in range(tx * ty) if (tile_of == t).any()]  # tiles holding patches
        self.tile_grid = (tx, ty)
        self._ids = [np.flatnonzero(tile_of == t) for t in keep]
        self.tile_names = [f"({t // ty}, {t % ty})" for t in keep]
        zr = np.array([[t // ty, t // ty + 1, t % ty, t % ty + 1] for t in keep], float) * np.repeat(
            zmax / [tx, ty], 2)
        self.tile_rects = self._to_xy(zr)
        # each tile's share of the blend reaches its patches' weight supports (queries
        # are clipped into the box first, as the partition does)
        self._support = np.array([[np.min(cz[i, 0] - R[i]), np.max(cz[i, 0] + R[i]),
                                   np.min(cz[i, 1] - R[i]), np.max(cz[i, 1] + R[i])] for i in self._ids])
        leaves_f = client.submit(tuple, leaves, pure=False)  # in the graph: made again if its worker is lost

        def reach(i, factor):
            ids = self._ids[i]
            box = np.array([np.min(cz[ids, 0] - factor * Rf[ids]), np.max(cz[ids, 0] + factor * Rf[ids]),
                            np.min(cz[ids, 1] - factor * Rf[ids]), np.max(cz[ids, 1] + factor * Rf[ids])])
            open_ = np.array([box[0] <= 0, box[1] >= zmax[0], box[2] <= 0, box[3] >= zmax[1]])
            return np.where(open_, [-np.inf, np.inf, -np.inf, np.inf], box)

        if not max_reach >= 1.0:
            raise ValueError(f"max_reach must be >= 1, got {max_reach}")
        factors = [min(FIRST_REACH, max_reach)]
        while factors[-1] < max_reach:
            factors.append(min(2 * factors[-1], max_reach))

        # each chunk's box of quadtree coordinates: a tile takes pieces of the chunks it meets
        chunk_boxes = np.array([np.r_[frame.quadtree_coordinates(np.array([s[1], s[2]])).T.ravel()]
                                for s in stats])  # x0, x1, y0, y1

        def submit(tiles_, level):
            boxes = [reach(i, factors[level]) for i in tiles_]
            cuts = client.map(_cut, chunks, layout=layout, boxes=boxes, grid=(tx, ty))
            out = []
            for j, i in enumerate(tiles_):
                x0, x1, y0, y1 = boxes[j]
                meet = ((chunk_boxes[:, 0] <= x1) & (chunk_boxes[:, 1] >= x0) & (chunk_boxes[:, 2] <= y1)
                        & (chunk_boxes[:, 3] >= y0))
                parts = [client.submit(operator.getitem, c, j) for c, m in zip(cuts, meet) if m]
                out.append((i, client.submit(_fit_tile, layout, leaves_f, self._ids[i], self.tile_names[i],
                                             boxes[j], *parts)))
            return out

        from distributed import as_completed

        todo = {}  # summary future -> (tile, level, piece future)
        def launch(tiles_, level):
            for i, piece in submit(tiles_, level):
                todo[client.submit(_summary, piece)] = (i, level, piece)

        launch(range(len(self._ids)), 0)
        self._pieces = [None] * len(self._ids)
        self.tile_sites = np.zeros(len(self._ids), dtype=np.intp)
        overflow = [None] * len(self._ids)
        queue = as_completed(list(todo))
        done = 0
        for fut in queue:
            i, level, piece = todo.pop(fut)
            result = fut.result()  # re-raises a TileError of the tile's data
            if isinstance(result, OutOfReach):
                if level + 1 == len(factors):
                    raise TileError(
                        f"tile {self.tile_names[i]} ({self._rect_text(i)}): too few points near it: patch "
                        f"{result.patch} needs the sites within {result.radius * frame._unit.max() * scale:.6g} "
                        f"of its centre, beyond the {result.sites} sites within {factors[-1]:g} fit regions "
                        "of its patches (max_reach)") from None
                n_before = len(todo)
                launch([i], level + 1)
                queue.update(list(todo)[n_before:])
                continue
            self._pieces[i] = piece
            self.tile_sites[i], overflow[i] = result
            done += 1
            if progress is not None:
                progress(done, len(self._ids))
        self._check_overflow(overflow, cz, R)

    def _refuse_collinear(self, chunks, layout):
        """PartitionOfUnityTPS's check (``_tk.collinearity``, then ``refuse_collinear``)
        from chunk reductions: the centroid from chunk sums, then the farthest sites."""
        client = self.client
        centre = np.sum(client.gather(client.map(_u_sum, chunks, layout=layout)), axis=0) / layout["n"]

        def farthest(a, axis=None):  # the first of equals, in chunk order (as argmax)
            found = client.gather(client.map(_farthest, chunks, layout=layout, a=a, axis=axis))
            return max(found, key=lambda r: r[0])

        a = farthest(centre)[1]
        b = farthest(a)[1]
        axis = b - a
        length = float(np.hypot(axis[0], axis[1]))
        _tk.refuse_collinear(farthest(a, axis)[0] / (length * length) if length else 0.0)

    def _check_overflow(self, overflow, cz, R):
        """Patches fitted by one nested fit must lie in one tile (else refuse)."""
        owner = {int(k): i for i, ks in enumerate(overflow) for k in ks}
        ks = np.array(sorted(owner), dtype=np.intp)
        for a in ks:
            touch = ks[np.abs(cz[ks] - cz[a]).max(axis=1) < R[ks] + R[a]]
            other = [owner[int(b)] for b in touch if owner[int(b)] != owner[int(a)]]
            if other:
                raise TileError(f"tiles {self.tile_names[owner[int(a)]]} and {self.tile_names[other[0]]}: "
                                f"a cluster of near-coincident sites spans both; use other tiles")

    def _chunks(self, points, chunk_points):
        client = self.client
        specs = getattr(points, "chunks", None)
        if specs is not None:  # a PointCloud: read on the workers
            return client.map(points.read, specs)
        xyz = np.asarray(points, dtype=float)
        if xyz.ndim != 2 or xyz.shape[1] != 3:
            raise ValueError(f"points must have shape (N, 3), got shape {xyz.shape}")
        bad = ~np.isfinite(xyz).all(axis=1)
        if bad.any():
            raise ValueError(f"points contain NaN or inf at index {int(np.argmax(bad))}")
        # in the task graph, not scattered: a chunk on a lost worker is made again
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # dask's note on large graphs
            return [client.submit(_array_chunk, xyz[a:a + chunk_points], pure=False)
                    for a in range(0, len(xyz), chunk_points)]

    def _to_xy(self, zr):
        """Boxes (x0, x1, y0, y1) of quadtree coordinates -> the caller's, clipped to the data."""
        f = self._frame
        x = ((zr[:, :2] * f._unit[0] + f._lo[0]) * f._scale + f._shift[0]).clip(self.bounds[0], self.bounds[1])
        y = ((zr[:, 2:] * f._unit[1] + f._lo[1]) * f._scale + f._shift[1]).clip(self.bounds[2], self.bounds[3])
        return np.column_stack([x, y])

    def _rect_text(self, i):
        x0, x1, y0, y1 = self.tile_rects[i]
        return f"x {x0:.6g}..{x1:.6g}, y {y0:.6g}..{y1:.6g}"

    def _tiles_at(self, q):
        """For each tile, the indices of the queries q (M, 2) its share reaches."""
        zc = np.clip(self._frame.quadtree_coordinates(q), 0.0, self._frame._zmax)
        out = []
        for x0, x1, y0, y1 in self._support:
            out.append(np.flatnonzero((zc[:, 0] >= x0) & (zc[:, 0] <= x1) & (zc[:, 1] >= y0) & (zc[:, 1] <= y1)))
        return out

    def __call__(self, xy, *, chunk=1 << 16):
        """Evaluate at query points of shape (..., 2); returns shape (...)."""
        q, lead = as_query_points(xy)
        out = np.empty(len(q))
        for a in range(0, len(q), chunk):
            out[a:a + chunk] = self._evaluate(q[a:a + chunk])
        return finite_surface_values(out, q).reshape(lead)

    def _evaluate(self, q):
        client = self.client
        jobs = [(sel, client.submit(_partial, self._pieces[i], q[sel]))
                for i, sel in enumerate(self._tiles_at(q)) if len(sel)]
        num, den = np.zeros(len(q)), np.zeros(len(q))
        for (sel, _), (a, b) in zip(jobs, client.gather([j for _, j in jobs])):  # in tile order
            num[sel] += a
            den[sel] += b
        if not (den > 0).all():  # the cover argument of PartitionOfUnityTPS says never
            raise RuntimeError("TiledSurface: a query point outside every patch")
        return num / den

    def faces(self, tol, *, max_knots=257):
        """One bicubic B-spline fit (``SurfaceFit``) per tile over its rectangle, each
        within ``tol`` / 2 of the surface, so neighbouring faces meet within ``tol``;
        fitted on the workers.  ``geomspline.cad.occ.fit_face`` makes each a face."""
        client = self.client
        jobs = []
        for i, rect in enumerate(self.tile_rects):
            x0, x1, y0, y1 = rect
            zr = self._frame.quadtree_coordinates(np.array([[x0, y0], [x1, y1]]))
            near = [j for j, (a0, a1, b0, b1) in enumerate(self._support)
                    if j != i and a0 <= zr[1, 0] and a1 >= zr[0, 0] and b0 <= zr[1, 1] and b1 >= zr[0, 1]]
            pieces = [self._pieces[i]] + [self._pieces[j] for j in near]
            jobs.append(client.submit(_tile_face, pieces, tuple(rect), 0.5 * float(tol), int(max_knots)))
        return client.gather(jobs)

    def close(self):
        """Release the tiles; close the client and cluster if this surface made them."""
        self._pieces = None
        if self._own and self.client is not None:
            cluster = self.client.cluster
            self.client.close()
            cluster.close()
            self.client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
