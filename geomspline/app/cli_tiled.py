"""``geomspline surface CLOUD --tiled``: a TiledSurface on dask.distributed, written as
an elevation grid (GeoTIFF, or .npy + world file), grid points (CSV) or one B-spline
face per tile (STEP/BREP)."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from .console import Progress, Summary, UserError, need_ocp
from ..formats.raster import RASTER_SUFFIXES
from ..formats import write, write_points

__all__ = ["cmd_surface_tiled", "TILED_OUTPUTS"]

TILED_OUTPUTS = RASTER_SUFFIXES + (".csv", ".step", ".stp", ".brep")


def _client(args):
    try:
        from distributed import Client
    except ImportError:
        raise UserError("--tiled needs dask.distributed: pip install 'geomspline[dask]'") from None
    from ..scattered.tiled import local_client

    logging.getLogger("distributed").setLevel(logging.ERROR)  # lost workers are retried: no log lines
    if args.scheduler == "local":
        workers = args.workers or 2
        return local_client(workers), f"a local cluster of {workers} workers"
    try:
        client = Client(args.scheduler, timeout=20)
    except (OSError, TimeoutError) as exc:
        raise UserError(f"--scheduler {args.scheduler}: no dask scheduler there ({exc})") from None
    return client, f"the dask scheduler at {args.scheduler} ({len(client.scheduler_info()['workers'])} workers)"


def _crs_name(crs):
    """An EPSG code as it is, a WKT by its name (the first quoted string)."""
    return crs if crs.startswith("EPSG:") else crs.split('"')[1] if crs.count('"') >= 2 else "(WKT)"


def cmd_surface_tiled(args):
    """Fit the tiled surface of ``args.input`` and write ``args.output``."""
    from ..formats.pointcloud import GROUND, LAS_SUFFIXES, PointCloud
    from ..scattered.tiled import TiledSurface

    if args.workers is not None and args.scheduler != "local":
        raise UserError(f"--workers starts local workers; the scheduler at {args.scheduler} has its own "
                        "(start them with `dask worker ADDRESS`)")
    if args.method != "tps":
        raise UserError("--tiled fits thin-plate splines (--method tps)")
    ext = Path(args.output).suffix.lower() if args.output else None
    if ext is not None and ext not in TILED_OUTPUTS:
        raise UserError(f"{args.output}: unknown output kind {ext!r} for a tiled surface; use one of "
                        f"{', '.join(TILED_OUTPUTS)}")
    if ext in (".step", ".stp", ".brep"):
        need_ocp(f"{ext} output")
    las = args.input.lower().endswith(LAS_SUFFIXES)
    classes = None
    if las and args.classes != "all":
        try:
            classes = [int(c) for c in (args.classes or str(GROUND)).split(",")]
        except ValueError:
            raise UserError(f"--classes: expected classification numbers such as 2,9 or 'all', got {args.classes!r}") from None
    elif not las and args.classes not in (None, "all"):
        raise UserError("--classes selects points of LAS/LAZ files only")
    cloud = PointCloud(args.input, classes=classes, columns=args.columns)
    start = time.perf_counter()
    client, where = _client(args)
    bar = Progress("surface: fitting tiles", quiet=args.quiet)
    try:
        surface = TiledSurface(cloud, client=client, tiles=args.tiles, smoothing=args.smoothing, progress=bar)
        bar.close()
        notes = [f"{len(surface.tile_names)} tiles ({surface.n_patches} patches) on {where}"]
        summary = Summary("surface (tps, tiled)", surface.n, notes=notes)
        x0, x1, y0, y1 = args.bounds or surface.bounds
        if args.output:
            nx, ny = args.grid
            if ext in (".step", ".stp", ".brep"):
                from ..cad.occ import fit_faces

                fits = surface.faces(args.tol)
                write(fit_faces(fits), args.output)
                notes.append(f"{len(fits)} B-spline faces, each within {max(f.deviation for f in fits):.3g} "
                             f"of the surface, neighbours within {args.tol:g} of each other")
                summary.outputs.append(args.output)
            else:
                from ..scattered import sample_grid

                X, Y, Z = sample_grid(surface, (x0, x1, y0, y1), (ny, nx))
                if ext == ".csv":
                    write_points(args.output, np.column_stack([X.ravel(), Y.ravel(), Z.ravel()]))
                    summary.outputs.append(args.output)
                else:
                    from ..formats.raster import write_elevation

                    try:
                        written = write_elevation(args.output, X[0], Y[:, 0], Z, crs=cloud.crs)
                    except ValueError as exc:
                        raise UserError(f"{args.input}: {exc}") from None
                    summary.outputs.extend(map(str, written))
                    if written[0].suffix == ".npy" and ext != ".npy":
                        notes.append("rasterio is not installed: wrote .npy + world file (no CRS)")
                    elif written[0].suffix != ".npy":
                        notes.append(f"CRS {_crs_name(cloud.crs)} from {Path(args.input).name}" if cloud.crs else
                                     f"{Path(args.input).name} has no CRS: none written")
        summary.seconds = time.perf_counter() - start
        return summary
    finally:
        bar.close()
        if args.scheduler == "local":
            cluster = client.cluster
            client.close()
            cluster.close()
        else:
            client.close()
