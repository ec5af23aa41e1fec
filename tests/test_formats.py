"""Every format through the one ``write`` and back through ``read`` / ``read_arc_splines``:
the same curve, with ezdxf's audit for DXF and svgelements (a reader nobody here wrote)
for SVG; the library's errors in its own terms; the G-code words the reader and the
welder share."""

import pickle

import numpy as np
import pytest

from geomspline.formats import InputError, read, read_arc_splines, read_points, write, write_points

from test_export import corner_spline, mixed
from test_readers import hausdorff

pytestmark = pytest.mark.extras  # needs ezdxf, svgelements

# one set of options for every format: the dispatch gives each writer the ones it takes
OPTIONS = dict(units="mm", layer="CUT", feed=100, digits=6, chord_tol=1e-4, line_tol=None)


@pytest.mark.parametrize("ext", [".dxf", ".svg", ".nc", ".gcode", ".ngc", ".tap", ".csv"])
@pytest.mark.parametrize("spline", [mixed(), corner_spline()], ids=["mixed", "corners"])
def test_write_then_read_gives_the_same_curve(spline, ext, tmp_path):
    path = write(spline, tmp_path / f"c{ext}", **OPTIONS)
    assert path == tmp_path / f"c{ext}"
    size = np.abs(spline.sample(n=50)).max()
    points = read_points(path)
    if ext == ".csv":
        assert spline.distance_to(points).max() <= 1e-12 * size
        assert len(points) > len(spline)
        return
    bound = 1e-6 if ext not in (".dxf", ".svg") else 1e-11 * size  # G-code: 6 decimals
    (back,) = read_arc_splines(path)
    assert back.closed == spline.closed
    assert hausdorff(spline, back) <= bound
    assert spline.distance_to(points).max() <= bound + 1e-5 * size  # sampled within 1e-5 of the size
    if ext == ".dxf":
        import ezdxf

        doc = ezdxf.readfile(path)
        auditor = doc.audit()
        assert not auditor.has_errors and not auditor.has_fixes
        assert {e.dxf.layer for e in doc.modelspace()} == {"CUT"}
    if ext == ".svg":
        svgelements = pytest.importorskip("svgelements")
        paths = [e for e in svgelements.SVG.parse(str(path)).elements() if isinstance(e, svgelements.Path)]
        assert len(paths) == 1
        kinds = {type(seg).__name__ for seg in paths[0]}
        assert kinds <= {"Move", "Line", "Arc", "Close"} and "Arc" in kinds
        px_per_mm = 96 / 25.4  # svgelements gives user units of the 96-dpi viewport
        assert paths[0].length(error=1e-12) / px_per_mm == pytest.approx(spline.total_length, rel=1e-6)


def test_points_round_trip_at_full_precision(tmp_path):
    p = np.random.default_rng(0).normal(size=(50, 3)) * 1e3
    write_points(tmp_path / "p.csv", p)
    back = read(tmp_path / "p.csv", dim=3)
    assert np.array_equal(back.points, p)
    assert back.lines.tolist() == list(range(2, 52))  # after the header line


def test_one_dispatch_refuses_unknown_kinds_and_options(tmp_path):
    with pytest.raises(ValueError, match=r"unknown output kind '\.png'; use one of \.csv, \.dxf"):
        write(mixed(), tmp_path / "c.png")
    with pytest.raises(TypeError, match="'colour'"):
        write(mixed(), tmp_path / "c.svg", colour="red")
    with pytest.raises(ValueError, match="HelixSpline is a space curve"):
        from geomspline import helix_spline

        write(helix_spline([0, 3], [2.0], [0.1]), tmp_path / "h.svg")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_library_errors_name_the_keyword_and_the_command_its_option(tmp_path, capsys):
    path = tmp_path / "two.csv"
    path.write_text("0,0\n1,1\n2,0\n")
    with pytest.raises(InputError) as caught:
        read(path, columns=(1, 2))
    exc = caught.value
    assert str(exc) == f"{path}: columns 1,2: the file has columns 0..1" and exc.keyword == "columns"
    again = pickle.loads(pickle.dumps(exc))  # as a dask worker hands it back
    assert (str(again), again.keyword) == (str(exc), "columns")
    assert str(exc.naming("--columns")) == f"{path}: --columns 1,2: the file has columns 0..1"
    from geomspline.app.cli import main

    assert main(["biarc", str(path), "--columns", "1,2", "-q"]) == 2
    assert capsys.readouterr().err == f"geomspline: error: {path}: --columns 1,2: the file has columns 0..1\n"


def test_gcode_reader_and_welder_read_the_same_words(tmp_path):
    """LinuxCNC ends a comment at its ')' even past a ';': both readers take the move."""
    from geomspline.weld.parse import State, follow

    program = ["G17 G21 G90", "G0 X0 Y0", "g1 x10 (a; b) y0 F100", "G3 X10 Y10 I0 J5 ; top", "M2"]
    path = tmp_path / "p.nc"
    path.write_text("\n".join(program) + "\n")
    (spline,) = read_arc_splines(path)
    assert spline.curvatures.tolist() == [0.0, 0.2]
    assert np.allclose(spline.evaluate(spline.total_length), (10, 10))
    state = State()
    for number, line in enumerate(program, start=1):
        follow(state, line, (str(path), number))
    assert (state.pos["X"], state.pos["Y"], state.plane) == (10.0, 10.0, 17)


def test_the_former_homes_hand_on_the_same_functions():
    import geomspline.export as export
    import geomspline.formats as formats
    import geomspline.io as io
    import geomspline.app.specs as specs

    assert export.write_curve is export.write_shape is export.write is formats.write
    assert export.atomic_path is formats.atomic_path and export.FeedWarning is formats.FeedWarning
    assert io.read_curve is formats.read and io.read_arc_splines is formats.read_arc_splines
    assert io.HelixSpec is specs.HelixSpec and io.InputError is formats.InputError
