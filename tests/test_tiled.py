"""Tiled surfaces on dask.distributed (geomspline.scattered.tiled): a LocalCluster of two
worker processes, synthetic LAS/LAZ files written by laspy, GeoTIFFs read back by
rasterio, STEP faces read back by build123d."""

import contextlib
import os
import re
import signal
import sys

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")
laspy = pytest.importorskip("laspy")

from geomspline.app.cli import main  # noqa: E402
from geomspline.core.validation import InputError  # noqa: E402
from geomspline.formats.pointcloud import PointCloud  # noqa: E402
from geomspline.scattered import PartitionOfUnityTPS, franke, sample_grid  # noqa: E402
from geomspline.scattered.tiled import TiledSurface, TileError, local_client  # noqa: E402

pytestmark = pytest.mark.extras  # needs dask.distributed, laspy (+ lazrs), rasterio, build123d

SIZE = np.array([400.0, 300.0])  # a 400 m x 300 m survey


def write_las(path, xyz, classes, crs=None):
    """A LAS file by laspy; ``crs`` a rasterio CRS: as an OGC WKT record (LAS 1.4)."""
    header = laspy.LasHeader(point_format=6 if crs else 3, version="1.4" if crs else "1.2")
    header.scales, header.offsets = [1e-3] * 3, [0.0, 0.0, 0.0]
    if crs is not None:
        header.vlrs.append(laspy.vlrs.known.WktCoordinateSystemVlr(crs.to_wkt()))
    las = laspy.LasData(header)
    las.x, las.y, las.z = xyz.T
    las.classification = classes
    las.write(str(path))


def terrain(n, seed):
    """Ground (class 2, 15 %) on 30 m of Franke relief, and vegetation (class 5) 5-15 m above it."""
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * SIZE
    z = 30 * franke(xy / SIZE)
    classes = np.where(rng.random(n) < 0.15, 2, 5)
    z[classes == 5] += 5 + 10 * rng.random(int((classes == 5).sum()))
    return np.column_stack([xy, z]), classes


@pytest.fixture(scope="module")
def client():
    c = local_client(2)
    yield c
    c.close()
    c.cluster.close()


@pytest.fixture(scope="module")
def cloud(tmp_path_factory):
    """A 100,000-point LAZ file (15,000 ground points) and its ground, read by laspy."""
    path = tmp_path_factory.mktemp("tiled") / "survey.laz"
    xyz, classes = terrain(100_000, 1)
    write_las(path, xyz, classes)
    las = laspy.read(str(path))
    ground = np.asarray(las.classification) == 2
    return path, np.column_stack([las.x, las.y, las.z])[ground]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A 16,000-point LAS file in a CRS (ETRS89 / UTM 32N) and its ground, read by laspy."""
    rasterio = pytest.importorskip("rasterio")
    path = tmp_path_factory.mktemp("small") / "small.las"
    xyz, classes = terrain(16_000, 2)
    write_las(path, xyz, classes, crs=rasterio.crs.CRS.from_epsg(25832))
    las = laspy.read(str(path))
    return path, np.column_stack([las.x, las.y, las.z])[np.asarray(las.classification) == 2]


@pytest.fixture(scope="module")
def surface(client, cloud):
    return TiledSurface(PointCloud(cloud[0], classes=[2], chunk_points=20_000), client=client, tiles=(2, 2))


@pytest.fixture(scope="module")
def queries(surface):
    """Random points, points on the tile borders, and the surface there (before any fault)."""
    rng = np.random.default_rng(7)
    x0, x1, y0, y1 = surface.bounds
    q = rng.random((12_000, 2)) * [x1 - x0, y1 - y0] + [x0, y0]
    xb = np.unique(surface.tile_rects[:, 1])[:-1]
    yb = np.unique(surface.tile_rects[:, 3])[:-1]
    t = rng.random(1000)
    border = np.vstack([np.column_stack([np.full(1000, xb[0]), y0 + t * (y1 - y0)]),
                        np.column_stack([x0 + t * (x1 - x0), np.full(1000, yb[0])])])
    q = np.vstack([q, border])
    return q, surface(q)


def test_tiled_surface_equals_the_partition_of_unity_on_the_ground_points(cloud, surface, queries):
    ground = cloud[1]
    assert surface.n == len(ground) and len(surface.tile_names) == 4
    reference = PartitionOfUnityTPS(ground[:, :2], ground[:, 2])
    assert surface.n_patches == reference.n_patches
    q, values = queries
    relief = np.ptp(ground[:, 2])
    assert np.abs(values - reference(q)).max() <= 1e-9 * relief
    sites = ground[::25]
    assert np.abs(surface(sites[:, :2]) - sites[:, 2]).max() <= 1e-9 * relief  # interpolates
    # no task held the cloud: each tile loaded well under half of it
    assert surface.tile_sites.max() < 0.5 * surface.n


def test_a_tile_task_holds_its_own_sites_and_the_overlap_only(surface, cloud):
    """Memory per worker task is bounded by the tile, not the cloud: each tile's fit loads
    the ground sites of its rectangle and of the overlap around it (at 100,000 points,
    15,149 ground, 2 x 2 tiles: 4,779-5,777 each), never the whole ground."""
    ground = len(cloud[1])
    share = ground / len(surface.tile_sites)
    assert surface.tile_sites.min() >= 0.8 * share
    assert surface.tile_sites.max() <= 1.6 * share < ground
    assert surface.tile_sites.sum() <= 1.5 * ground


def test_tiled_surface_is_c1_across_tile_borders(surface):
    x0, x1, y0, y1 = surface.bounds
    xb = np.unique(surface.tile_rects[:, 1])[0]
    ys = np.linspace(y0, y1, 41)[1:-1]

    def one_sided(h):
        at = lambda dx: surface(np.column_stack([np.full_like(ys, xb + dx), ys]))  # noqa: E731
        right, left = (at(2 * h) - at(h)) / h, (at(-h) - at(-2 * h)) / h
        return np.abs(at(h * 1e-3) - at(-h * 1e-3)).max(), np.abs(right - left).max()

    jump1, slope1 = one_sided(1e-2)
    jump2, slope2 = one_sided(1e-3)
    # F continuous, dF/dx continuous: the one-sided difference quotients close in linearly
    assert jump2 < 1e-3 * 1e-1 and slope2 < 0.2 * slope1


def test_the_same_surface_on_one_worker_and_with_other_chunks(client):
    rng = np.random.default_rng(3)
    xy = rng.random((3000, 2))
    xyz = np.column_stack([xy, franke(xy)])
    q = rng.random((3000, 2))
    two = TiledSurface(xyz, client=client, tiles=(3, 2), chunk_points=700)
    with TiledSurface(xyz, workers=1, tiles=(3, 2), chunk_points=2000) as one:
        assert np.array_equal(one(q), two(q))


def test_a_tile_with_too_few_points_near_it_fails_naming_it(client):
    rng = np.random.default_rng(4)
    xy = np.vstack([rng.random((3000, 2)), 20 + 0.1 * rng.random((3, 2))])  # 3 points far out
    with pytest.raises(TileError, match=r"^tile \(\d, \d\) \(x .*\): too few points near it: patch \d+ "
                                        r"needs the sites within"):
        TiledSurface(np.column_stack([xy, franke(xy / 20)]), client=client, tiles=(4, 4), max_reach=2)


def test_bad_input_is_one_clear_line(client, tmp_path, capsys):
    rng = np.random.default_rng(5)
    xyz = np.column_stack([rng.random((400, 2)), rng.random(400)])
    xyz[300, :2] = xyz[100, :2]
    with pytest.raises(TileError, match=r"^tile \(\d, \d\): duplicate sites at \(.*\): remove or average them$"):
        TiledSurface(xyz, client=client, tiles=(2, 2))
    text = tmp_path / "cloud.csv"
    lines = ["x,y,z"] + [f"{a},{b},{c}" for a, b, c in xyz[:250]]
    lines[201] = "0.5,nan,1"
    text.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"cloud.csv:202: non-finite coordinate \(nan or inf\)$"):
        TiledSurface(PointCloud(text, chunk_points=20), client=client)
    fake = tmp_path / "cloud.las"
    fake.write_text("x y z\n0 0 0\n")
    with pytest.raises(InputError, match=r"cloud.las: not a LAS/LAZ file \(Invalid file signature"):
        PointCloud(fake)
    las = tmp_path / "trees.las"
    write_las(las, np.column_stack([xyz[:, :2] * 100, xyz[:, 2]]), np.full(400, 5))
    with pytest.raises(InputError, match=r"trees.las: 0 points of classification 2 \(ground\) among the 400 "):
        TiledSurface(PointCloud(las, classes=[2]), client=client)
    code = main(["surface", "-q", str(las), "--tiled", "--scheduler", client.scheduler.address, "-o",
                 str(tmp_path / "dem.tif")])
    assert code == 2 and not (tmp_path / "dem.tif").exists()
    code = main(["surface", "-q", str(text), "--tiled", "--scheduler", client.scheduler.address, "--workers", "3",
                 "-o", str(tmp_path / "dem.tif")])
    assert code == 2 and "--workers starts local workers" in capsys.readouterr().err


def test_collinear_sites_are_refused_as_the_partition_of_unity_refuses_them(client, tmp_path):
    rng = np.random.default_rng(6)
    t = np.sort(rng.random(900))
    collinear = "all points are collinear (to a relative tolerance of 1e-09)"
    x = 0.4 * np.arange(900) + 0.1
    profile = np.column_stack([x, np.full(900, 150.0), 30 * franke(x / 400, 0.5)])  # one survey line
    write_las(tmp_path / "profile.las", profile, np.full(900, 2))
    text = tmp_path / "diagonal.xyz"
    text.write_text("".join(f"{i} {2 * i} {np.sin(i / 50):.6f}\n" for i in range(900)))
    for cloud in (PointCloud(tmp_path / "profile.las", chunk_points=200), PointCloud(text, chunk_points=200)):
        with pytest.raises(ValueError, match=r"^" + re.escape(collinear)):
            TiledSurface(cloud, client=client, tiles=(2, 1))
    # nearly collinear: refused and accepted on the same side of the threshold as PoU
    for eps, refused in ((5e-10, True), (2e-9, False)):
        xyz = np.column_stack([100 * t, 30 * t + eps * 100 * rng.random(900), np.sin(3 * t)])
        with pytest.raises(ValueError, match=re.escape(collinear)) if refused else contextlib.nullcontext():
            PartitionOfUnityTPS(xyz[:, :2], xyz[:, 2])
        with pytest.raises(ValueError, match=re.escape(collinear)) if refused else contextlib.nullcontext():
            TiledSurface(xyz, client=client, tiles=(2, 1), chunk_points=250)


def test_geotiff_and_world_file_put_each_node_where_rasterio_and_gdal_say(surface, tmp_path, monkeypatch):
    rasterio = pytest.importorskip("rasterio")
    from geomspline.formats.raster import write_elevation

    x0, x1, y0, y1 = surface.bounds
    X, Y, Z = sample_grid(surface, (x0, x1, y0, y1), (31, 41))
    write_elevation(tmp_path / "dem.tif", X[0], Y[:, 0], Z)
    with rasterio.open(tmp_path / "dem.tif") as dem:
        band = dem.read(1)
        rows, cols = np.meshgrid(np.arange(31), np.arange(41), indexing="ij")
        xs, ys = rasterio.transform.xy(dem.transform, rows.ravel(), cols.ravel())
    np.testing.assert_allclose(np.column_stack([xs, ys]), np.column_stack([X[::-1].ravel(), Y[::-1].ravel()]),
                               atol=1e-9 * 400)
    assert np.array_equal(band, Z[::-1])
    monkeypatch.setitem(sys.modules, "rasterio", None)  # not installed: .npy + world file
    written = write_elevation(tmp_path / "dem2.tif", X[0], Y[:, 0], Z)
    assert [p.name for p in written] == ["dem2.npy", "dem2.wld"]
    a, d, b, e, c, f = (float(v) for v in (tmp_path / "dem2.wld").read_text().split())
    grid = np.load(tmp_path / "dem2.npy")
    i, j = 7, 33  # the world file's affine map of pixel (column j, row i) from the top
    assert np.isclose(a * j + b * i + c, X[0, j]) and np.isclose(d * j + e * i + f, Y[::-1][i, 0])
    assert grid[i, j] == Z[::-1][i, j]


def test_step_faces_one_per_tile_meet_within_tol(surface, tmp_path):
    bd = pytest.importorskip("build123d")
    from OCP.BRep import BRep_Tool

    from geomspline.cad.occ import fit_faces
    from geomspline.formats import write as write_shape

    tol = 0.1
    fits = surface.faces(tol)
    write_shape(fit_faces(fits), tmp_path / "tiles.step")
    faces = bd.import_step(str(tmp_path / "tiles.step")).faces()
    assert len(faces) == len(surface.tile_rects) == 4
    surfaces = [BRep_Tool.Surface_s(f.wrapped) for f in faces]

    def height(i, x, y):
        return np.array([surfaces[i].Value(u, v).Z() for u, v in zip(x, y)])

    # each read-back face carries its tile's rectangle; neighbours share an edge
    rects = surface.tile_rects
    order = [int(np.argmin([np.hypot(f.center().X - (r[0] + r[1]) / 2, f.center().Y - (r[2] + r[3]) / 2)
                            for f in faces])) for r in rects]
    rng = np.random.default_rng(9)
    checked = 0
    for a in range(4):
        for b in range(4):
            ra, rb = rects[a], rects[b]
            if ra[1] == rb[0] and ra[2] == rb[2]:  # b right of a
                y = ra[2] + rng.random(200) * (ra[3] - ra[2])
                x = np.full(200, ra[1])
            elif ra[3] == rb[2] and ra[0] == rb[0]:  # b above a
                x = ra[0] + rng.random(200) * (ra[1] - ra[0])
                y = np.full(200, ra[3])
            else:
                continue
            gap = np.abs(height(order[a], x, y) - height(order[b], x, y)).max()
            assert gap <= tol
            checked += 1
    assert checked == 4
    q = rng.random((500, 2)) * (rects[0, 1] - rects[0, 0], rects[0, 3] - rects[0, 2]) + rects[0, [0, 2]]
    assert np.abs(height(order[0], q[:, 0], q[:, 1]) - surface(q)).max() <= tol / 2 * 1.05


def test_the_geotiff_carries_the_crs_of_the_las_file(tmp_path):
    rasterio = pytest.importorskip("rasterio")
    from laspy.vlrs.known import GeoKeyDirectoryVlr, GeoKeyEntryStruct

    from geomspline.formats.raster import write_elevation

    xyz, classes = terrain(10, 3)
    write_las(tmp_path / "wkt.las", xyz, classes, crs=rasterio.crs.CRS.from_epsg(2056))
    keys = GeoKeyDirectoryVlr()  # a GeoTIFF key record: ProjectedCSTypeGeoKey = EPSG 32633
    keys.geo_keys = [GeoKeyEntryStruct(id=3072, tiff_tag_location=0, count=1, value_offset=32633)]
    keys.geo_keys_header.number_of_keys = 1
    header = laspy.LasHeader(point_format=3, version="1.2")
    header.vlrs.append(keys)
    las = laspy.LasData(header)
    las.x, las.y, las.z = xyz.T
    las.write(str(tmp_path / "keys.las"))
    write_las(tmp_path / "none.las", xyz, classes)
    for name, epsg in (("wkt", 2056), ("keys", 32633), ("none", None)):
        crs = PointCloud(tmp_path / f"{name}.las").crs
        write_elevation(tmp_path / f"{name}.tif", [0.0, 1.0], [0.0, 1.0], np.zeros((2, 2)), crs=crs)
        with rasterio.open(tmp_path / f"{name}.tif") as dem:
            assert (dem.crs is None) if epsg is None else dem.crs.to_epsg() == epsg


def test_command_on_a_scheduler_address_writes_the_geotiff(client, small, tmp_path, capsys):
    rasterio = pytest.importorskip("rasterio")
    path, ground = small
    out = tmp_path / "dem.tif"
    code = main(["surface", str(path), "--tiled", "--scheduler", client.scheduler.address,
                 "--grid", "41,31", "-o", str(out)])
    assert code == 0, capsys.readouterr().err
    out_text = capsys.readouterr().out
    assert f"{len(ground)} points" in out_text and "CRS ETRS89 / UTM zone 32N from small.las" in out_text
    box = (ground[:, 0].min(), ground[:, 0].max(), ground[:, 1].min(), ground[:, 1].max())
    _, _, Z = sample_grid(PartitionOfUnityTPS(ground[:, :2], ground[:, 2]), box, (31, 41))
    with rasterio.open(out) as dem:
        assert np.abs(dem.read(1) - Z[::-1]).max() <= 1e-9 * np.ptp(ground[:, 2])
        assert dem.crs.to_epsg() == 25832
    xyz, classes = terrain(3000, 4)
    write_las(tmp_path / "plain.las", xyz, classes)
    code = main(["surface", str(tmp_path / "plain.las"), "--tiled", "--scheduler", client.scheduler.address,
                 "--tiles", "1,1", "--grid", "5,5", "-o", str(tmp_path / "plain.tif")])
    assert code == 0 and "plain.las has no CRS: none written" in capsys.readouterr().out
    with rasterio.open(tmp_path / "plain.tif") as dem:
        assert dem.crs is None


def test_a_worker_killed_mid_run_changes_nothing(client, small):
    pids = list(client.run(os.getpid).values())

    def kill_one(done, total):
        if done == 1:
            os.kill(pids[0], signal.SIGKILL)

    cloud = PointCloud(small[0], classes=[2], chunk_points=3000)
    q = np.random.default_rng(8).random((5000, 2)) * SIZE
    values = TiledSurface(cloud, client=client, tiles=(3, 2))(q)
    again = TiledSurface(cloud, client=client, tiles=(3, 2), progress=kill_one)
    assert pids[0] not in client.run(os.getpid).values()  # the worker is gone (its nanny made another)
    assert np.array_equal(again(q), values)
