"""build123d CompressionSpring, checked on the BREP it builds (OCCT measures it)."""

import numpy as np
import pytest

bd = pytest.importorskip("build123d")

from geomspline.cad import build123d as gb  # noqa: E402
from geomspline.formats import write_step  # noqa: E402

pytestmark = pytest.mark.extras  # needs build123d

D, d, L0, NA = 20.0, 2.0, 50.0, 6


@pytest.fixture(scope="module")
def ground():
    return gb.CompressionSpring(D, d, L0, NA, tol=1e-6)


def mass(part):
    """Volume properties integrated to 1e-9 (OCCT's default is good to about 1e-4 on the
    pipe faces and moves with the faces' layout)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(part.wrapped, props, 1e-9)
    return props


def volume(part):
    return mass(part).Mass()


def check_ground(ground, D):
    assert ground.is_valid and len(ground.solids()) == 1
    planes = [f for f in ground.faces() if f.geom_type == bd.GeomType.PLANE]
    ends = [f for f in planes if abs(f.normal_at().Z) > 1 - 1e-12]  # normal to the axis
    heights = sorted(round(f.center().Z, 9) for f in ends)
    assert heights == [0.0, L0]
    for f in ends:  # every vertex of a ground face on its plane
        assert max(abs(v.Z - f.center().Z) for v in f.vertices()) < 1e-7
        assert f.area > 0.25 * np.pi * D * d  # the ground flat runs over about half a turn
    zs = [v.Z for v in ground.vertices()]
    assert min(zs) > -1e-7 and max(zs) < L0 + 1e-7
    slab = bd.Box(3 * D, 3 * D, 1.0, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MAX))
    for z in (0.0, L0 + 1.0):  # no material below z = 0 or above the free length
        assert not (ground & bd.Pos(0, 0, z) * slab).solids()
    box = ground.bounding_box(optimal=True)
    for lo, hi in ((box.min.X, box.max.X), (box.min.Y, box.max.Y)):  # outside diameter D + d
        assert hi - lo == pytest.approx(D + d, abs=1e-4)
    assert ground.rate == pytest.approx(79_300.0 * d**4 / (8 * D**3 * NA), rel=1e-14)
    assert ground.centerline.length == pytest.approx(ground.spring.wire_length, rel=1e-9)
    # the wire's volume, less the ground-off parts (a bit under half the wire for half a turn per end)
    full = np.pi * d * d / 4 * ground.spring.wire_length
    assert full - 2 * np.pi * d * d / 8 * np.pi * D / 2 < volume(ground) < full


def test_ground_spring_is_one_valid_solid_with_flat_ends_at_zero_and_free_length(ground):
    check_ground(ground, D)


def test_centerline_wire_lies_on_its_cylinder(ground):
    h = ground.spring.centerline
    edges = ground.centerline.edges()
    assert len(edges) == len(h)
    exact = np.abs(h.radii - D / 2) < 1e-12 * D  # the closed coils' and the uniform active coils' helices
    assert 3 <= exact.sum() < len(h)
    for edge, on in zip(edges, exact):  # on the BREP edges (OCCT's 3D curves of the helices)
        p = np.array([tuple(edge.position_at(u)) for u in np.linspace(0, 1, 41)])
        assert np.abs(np.hypot(p[:, 0], p[:, 1]) - D / 2).max() <= (1e-9 if on else 1e-6) * D  # blends: tol


def test_wide_ground_spring_is_ground_too():
    # D/d = 20: OCCT's common of a whole end coil with the slab left the flat INTERNAL, in a
    # shell of its own, and the coil unground below z = 0 (a valid solid, 1.4 % too large)
    check_ground(gb.CompressionSpring(2 * D, d, L0, NA), 2 * D)


def test_builder_and_algebra_mode_agree(ground):
    with bd.BuildPart() as part:
        with bd.Locations((40, 0, 0)):
            gb.CompressionSpring(D, d, L0, NA, tol=1e-6)
    assert part.part.is_valid
    assert volume(part.part) == pytest.approx(volume(ground), rel=1e-7)  # integration: ~1e-8 apart
    assert mass(part.part).CentreOfMass().X() == pytest.approx(mass(ground).CentreOfMass().X() + 40, abs=1e-6)
    moved = bd.Pos(40, 0, 0) * ground
    assert volume(moved) == pytest.approx(volume(part.part), rel=1e-7)


def test_left_handed_open_spring_is_the_mirror_image():
    right = gb.CompressionSpring(D, d, 30.0, 4, ends="open")
    left = gb.CompressionSpring(D, d, 30.0, 4, ends="open", handedness="left")
    assert left.is_valid and len(left.solids()) == 1
    assert left.volume == pytest.approx(right.volume, rel=1e-9)
    mirrored = right.mirror(bd.Plane.XZ)
    assert (left - mirrored).volume < 1e-6 * left.volume  # the same solid


def test_variable_pitch_measured_on_the_solid():
    table = [[0, 1.0], [0.5, 2.0], [1, 1.0]]
    spring = gb.CompressionSpring(D, d, 70.0, NA, ends="closed", pitch=table, tol=1e-6)
    assert spring.is_valid and len(spring.solids()) == 1
    # cut by the half plane x = 0, y > 0: one section a turn (at a quarter turn past each
    # whole one), centred on the centreline
    plane = bd.Plane(origin=(0, D / 2, 35.0), x_dir=(0, 1, 0), z_dir=(1, 0, 0))
    sections = sorted((spring & bd.Face.make_rect(2 * d, 80.0, plane)).faces(), key=lambda f: f.center().Z)
    assert len(sections) == int(spring.spring.total_coils)
    turns = np.arange(len(sections)) + 0.25
    z = np.array([f.center().Z for f in sections])
    np.testing.assert_allclose(z, spring.spring.height(turns), atol=2e-3 * d)
    measured = np.diff(z)
    assert measured.max() > 1.5 * measured.min()  # a real variable pitch ...
    np.testing.assert_allclose(measured, np.diff(spring.spring.height(turns)), atol=4e-3 * d)  # ... the design's
    helix_angle = np.arctan(spring.spring.pitch(turns) / (np.pi * D))
    areas = np.array([f.area for f in sections])  # the wire cut at its helix angle: an ellipse, nearly
    np.testing.assert_allclose(areas, np.pi * d * d / 4 / np.cos(helix_angle), rtol=2e-3)


def test_step_export_of_the_solid_and_of_the_centerline_as_one_wire(ground, tmp_path):
    solid_path, wire_path = tmp_path / "spring.step", tmp_path / "centerline.step"
    write_step(ground, str(solid_path))
    write_step(ground.spring.centerline, str(wire_path))
    back = bd.import_step(str(solid_path))
    assert len(back.solids()) == 1 and back.solids()[0].is_valid
    assert back.volume == pytest.approx(ground.volume, rel=1e-6)
    wire = bd.import_step(str(wire_path))
    assert len(wire.wires()) == 1
    assert wire.wires()[0].length == pytest.approx(ground.spring.wire_length, rel=1e-9)
    assert "COMPOSITE_CURVE" in wire_path.read_text()


def test_bad_input_is_a_value_error_and_builds_nothing():
    with pytest.raises(ValueError, match="smaller than mean_diameter"):
        gb.CompressionSpring(10.0, 10.0, 50.0, 5)
    with pytest.raises(ValueError, match="below the solid height"):
        gb.CompressionSpring(D, d, 10.0, NA)
    with pytest.raises(ValueError, match="coils would intersect"):
        gb.CompressionSpring(D, d, 25.0, NA, pitch=[[0, 1], [0.5, 0.1], [1, 1]])
    with bd.BuildPart() as part:
        with pytest.raises(ValueError, match="free_length must be a finite number > 0"):
            gb.CompressionSpring(D, d, -1.0, NA)
    assert part.part is None or not part.part.solids()


def test_spring_object_is_a_part_object():
    from geomspline.cad import build123d_objects

    assert gb.CompressionSpring is build123d_objects.CompressionSpring
    assert issubclass(gb.CompressionSpring, bd.BasePartObject)
    assert "Args:" in gb.CompressionSpring.__doc__ and "CompressionSpring" in dir(gb)
