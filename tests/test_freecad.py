"""The FreeCAD workbench in real FreeCAD: headless with ``freecadcmd`` and in the GUI with
``freecad`` under ``xvfb-run``.  Each runs one script from tests/freecad_scripts/ against
a scratch HOME where ``geomspline.app.freecad_install.install()`` put the workbench (links to
this checkout's ``freecad/geomspline`` and ``geomspline``, the layout of an Addon Manager
clone), and the tests assert on what the script measured.  Without FreeCAD these tests skip (and fail
when GEOMSPLINE_REQUIRE_FREECAD=1, as in CI)."""

import ast
import json
import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zlib
from pathlib import Path

import numpy as np
import pytest

from geomspline.app.freecad_install import PACKAGE_DIR, WORKBENCH_DIR, install

pytestmark = pytest.mark.freecad  # needs FreeCAD

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = Path(__file__).resolve().parent / "freecad_scripts"
REQUIRED = os.environ.get("GEOMSPLINE_REQUIRE_FREECAD") == "1"
ARC_TYPES = {"Circle", "Line"}


def _need(*programs):
    """Path of each program (any of its spellings), else skip (or fail when required)."""
    found = [next(filter(None, map(shutil.which, names)), None) for names in programs]
    missing = [names[0] for names, path in zip(programs, found) if path is None]
    if missing:
        msg = (f"{', '.join(missing)} not found: FreeCAD tests need Debian's freecad-python3, "
               "freecad, xvfb and xauth (`make system-deps`)")
        if REQUIRED:
            pytest.fail(msg + " and GEOMSPLINE_REQUIRE_FREECAD=1 is set")
        pytest.skip(msg)
    return found


def _run_freecad(command, script, workdir, timeout):
    """Install the workbench into a scratch HOME, run ``script``, return (result, log)."""
    home = workdir / "home"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HOME", str(home))
        mp.delenv("XDG_DATA_HOME", raising=False)
        written = install()
    assert home / ".local" / "share" / "FreeCAD" / "Mod" / "GeomSpline" in written
    out = workdir / "result.json"
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV") and not k.startswith("XDG_")}
    env.update(HOME=str(home), GEOMSPLINE_FC_OUT=str(out), QTWEBENGINE_CHROMIUM_FLAGS="--no-sandbox")
    proc = subprocess.run(command + [str(script)], env=env, cwd=workdir, capture_output=True,
                          text=True, timeout=timeout)
    log = proc.stdout + proc.stderr
    assert out.is_file(), f"{script.name} wrote no result (exit {proc.returncode}):\n{log[-4000:]}"
    return json.loads(out.read_text()), log


@pytest.fixture(scope="module")
def headless(tmp_path_factory):
    freecadcmd, = _need(("freecadcmd", "FreeCADCmd"))
    return _run_freecad([freecadcmd], SCRIPTS / "headless.py", tmp_path_factory.mktemp("fc"), 120)


@pytest.fixture(scope="module")
def gui(tmp_path_factory):
    freecad, xvfb = _need(("freecad", "FreeCAD"), ("xvfb-run",))
    workdir = tmp_path_factory.mktemp("fcgui")
    result, log = _run_freecad([xvfb, "-a", freecad], SCRIPTS / "gui.py", workdir, 180)
    keep = os.environ.get("GEOMSPLINE_ARTEFACTS")      # screenshots kept for CI
    if keep:
        os.makedirs(keep, exist_ok=True)
        for png in workdir.glob("*.png"):
            shutil.copy(png, keep)
    assert "error" not in result, result["error"]
    result["log"] = log
    return result


def gui_section(gui, name):
    assert name not in gui.get("errors", {}), gui["errors"][name]
    return gui[name]


def _unexpected_errors(text):
    """Exceptions a text reports (Python tracebacks and FreeCAD's one-line
    ``file(line)<class 'X'>: ...``) other than GeomSplineError, the one a feature in
    error raises from execute() for FreeCAD to mark it (0.20 prints its traceback)."""
    lines = text.splitlines()
    found = []
    for i, line in enumerate(lines):
        if line.strip().startswith("Traceback (most recent call last)"):
            end = next((j for j in range(i + 1, len(lines)) if lines[j][:1] not in (" ", "\t")), len(lines) - 1)
            found.append(lines[end])
        elif re.search(r"\(\d+\)<class '", line):
            found.append(line)
    return [f for f in found if "GeomSplineError" not in f]


def section(headless, name):
    result, _ = headless
    assert name not in result["errors"], result["errors"][name]
    return result[name]


def _same_shape(a, b, tol=1e-9):
    if a.get("null") or b.get("null"):
        return a == b
    va, vb = np.array(a["vertices"]), np.array(b["vertices"])
    return (a["types"] == b["types"] and a["faces"] == b["faces"] and va.shape == vb.shape
            and np.allclose(va, vb, atol=tol * max(1.0, np.abs(va).max()))
            and np.isclose(a["length"], b["length"], rtol=tol) and np.isclose(a["area"], b["area"], rtol=tol))


# -- without FreeCAD -----------------------------------------------------------------

def test_install_links_the_packages_and_refuses_foreign_folders(tmp_path):
    (folder,) = install(target=tmp_path)
    assert (folder / "freecad" / "geomspline").resolve() == WORKBENCH_DIR.resolve()
    assert (folder / "geomspline").resolve() == PACKAGE_DIR.resolve()
    assert not (folder / "freecad" / "__init__.py").exists()   # FreeCAD's own freecad package extends
    assert (folder / "freecad" / "geomspline" / "icons" / "GeomSpline.svg").is_file()
    assert install(target=tmp_path) == [folder]          # re-running replaces its own folder
    foreign = tmp_path / "other"
    (foreign / "GeomSpline").mkdir(parents=True)
    (foreign / "GeomSpline" / "Init.py").write_text("print('mine')\n")
    with pytest.raises(FileExistsError, match="not made by geomspline"):
        install(target=foreign)
    assert (foreign / "GeomSpline" / "Init.py").read_text() == "print('mine')\n"


def _version(text):
    return tuple(int(part) for part in text.split("."))


def test_package_xml_is_what_the_addon_manager_needs_and_every_path_resolves():
    import geomspline

    ns = {"p": "https://wiki.freecad.org/Package_Metadata"}
    root = ET.parse(ROOT / "package.xml").getroot()
    assert root.tag == "{%s}package" % ns["p"] and root.get("format") == "1"

    def one(node, tag):
        found = node.findall(f"p:{tag}", ns)
        assert len(found) == 1, f"<{tag}>: {len(found)} elements"
        return found[0]
    for tag in ("name", "description", "version", "date", "license"):
        assert one(root, tag).text.strip(), tag
    assert re.fullmatch(r"\d{4}-\d{2}-\d{2}", one(root, "date").text)
    assert "@" in one(root, "maintainer").get("email")
    assert (ROOT / one(root, "license").get("file")).is_file()
    # one version: package.xml = geomspline.__version__ = what the wheel is built as
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert one(root, "version").text == geomspline.__version__
    assert re.search(r'^version = \{attr = "geomspline.__version__"\}', pyproject, re.M)
    urls = {u.get("type"): u for u in root.findall("p:url", ns)}
    assert urls["repository"].text.startswith("https://") and urls["repository"].get("branch")
    assert (ROOT / one(root, "icon").text).is_file()            # package icon: from the root
    requires = re.search(r'^requires-python = ">=([\d.]+)"', pyproject, re.M).group(1)
    deps = {re.split(r"[<>=!~ \[]", d)[0] for d in re.findall(r'"([^"]+)"', re.search(
        r"^dependencies = \[(.*?)\]", pyproject, re.M).group(1))}
    for node in (root, *one(root, "content")):                   # the package and each content item
        assert _version(one(node, "freecadmin").text) <= (0, 20, 0)
        assert _version(one(node, "pythonmin").text) == _version(requires)
    (wb,) = one(root, "content").findall("p:workbench", ns)
    sub = ROOT / one(wb, "subdirectory").text
    assert sub.is_dir()
    assert (sub / one(wb, "icon").text).is_file()                # content icon: from its subdirectory
    # FreeCAD imports the freecad.* namespace packages below the subdirectory
    init_gui = sub / "freecad" / "geomspline" / "init_gui.py"
    assert not (sub / "freecad" / "__init__.py").exists()
    classes = [n.name for n in ast.parse(init_gui.read_text()).body if isinstance(n, ast.ClassDef)]
    assert one(wb, "classname").text in classes
    python_deps = {d.text for d in wb.findall("p:depend", ns) if d.get("type") == "python"}
    assert python_deps == deps == {"numpy", "scipy", "threadpoolctl"}


# -- headless ------------------------------------------------------------------------

def test_installed_workbench_loads_in_freecadcmd(headless):
    result, _ = headless
    assert result["modules"], "FreeCAD did not import freecad.geomspline from the installed Mod folder"
    assert result["package"].endswith("Mod/GeomSpline/geomspline/__init__.py"), result["package"]


def test_biarc_spline_is_exact_arcs_through_the_sketch_vertices(headless):
    r = section(headless, "biarc")
    assert r["state"] == ["Up-to-date"] and r["valid"]
    assert set(r["types"]) <= ARC_TYPES and r["segments"] == 2 * (r["points"] - 1)
    assert r["through"] < 1e-9 and r["plane"] < 1e-9
    assert r["g1"] < 1e-7 < 0.5 < r["sketch_g1"]    # the spline is G1, the polyline is not


def test_closed_sketch_gives_a_closed_g1_spline(headless):
    r = section(headless, "biarc_closed")
    assert r["state"] == ["Up-to-date"] and r["valid"] and set(r["types"]) <= ARC_TYPES
    assert r["closed_property"] and r["closed"] and r["segments"] == 8 and r["g1"] < 1e-7


def test_moving_a_sketch_vertex_rebuilds_the_spline(headless):
    before, after = section(headless, "biarc"), section(headless, "biarc_moved")
    assert after["state"] == ["Up-to-date"] and after["valid"]
    assert after["through_new"] < 1e-9
    assert abs(after["length"] - before["length"]) > 1.0


def test_a_long_spline_is_still_one_ordered_g1_wire(headless):
    r = section(headless, "long_chain")
    for closed in ("False", "True"):
        c = r[closed]
        assert c["state"] == ["Up-to-date"] and c["wires"] == 1, closed
        assert c["edges"] == c["segments"] > r["fast_wire"] and c["closed"] == (closed == "True"), closed
        assert c["g1"] < 1e-7 and c["through"] < 1e-9, closed
    assert np.allclose(r["False"]["start"], [35, 0, 0], atol=1e-9)   # open: from the first point


def test_curvature_comb_is_a_compound_of_lines_scaled_by_curvature(headless):
    r = section(headless, "comb")
    assert r["state"] == ["Up-to-date"] and r["valid"] and r["shape_type"] == "Compound"
    assert set(r["types"]) == {"Line"} and r["segments"] >= 10 * r["edges_source"]
    assert r["max_curvature"] == pytest.approx(r["expected"], rel=1e-9)


def test_arc_approximation_of_a_points_cloud_stays_within_tolerance(headless):
    r = section(headless, "approx")
    assert r["state"] == ["Up-to-date"] and r["valid"]
    assert set(r["types"]) <= ARC_TYPES and r["segments"] < r["points"] / 4
    assert r["through"] <= 0.05 * (1 + 1e-9) and r["g1"] < 1e-7
    assert np.allclose(r["z"], 3.0, atol=1e-9)


def test_bad_tolerance_reports_once_marks_error_and_keeps_the_shape(headless):
    r = section(headless, "bad_tolerance")
    assert "Invalid" in r["state"] and r["kept"]
    assert "Tolerance must be > 0" in r["status"]
    _, log = headless
    # one line names the feature and the error (FreeCAD >= 1.0 prints it, 0.20 does not);
    # the traceback's last line names the exception class
    printed = [line for line in log.splitlines() if "Tolerance must be > 0, got 0" in line
               and "ArcApproximation" in line and "GeomSplineError" not in line]
    assert len(printed) == 1, printed
    assert section(headless, "recovered") == {"state": ["Up-to-date"], "same": True}


def test_missing_scipy_says_what_to_install(headless):
    r = section(headless, "no_scipy")
    assert "Invalid" in r["state"]
    assert "'scipy' is missing from FreeCAD's Python" in r["status"] and "python3-scipy" in r["status"]
    assert "\n" not in r["status"]


def test_automatic_and_no_limit_are_stored_choices_that_reach_the_library(headless):
    r = section(headless, "choices")
    assert r["states"] == [["Up-to-date"]] * 3
    assert r["free"] == [True, True, True] and r["capped"] == [False, 80.0]
    # the limit reaches the library: every arc of the capped one within it, the free one beyond
    assert r["capped_radius"] <= 80.0 * (1 + 1e-9) < r["free_radius"]
    assert r["plain"] == [False, 3]
    assert r["plain_displacement"] == pytest.approx(r["ref_displacement"], rel=1e-12, abs=1e-12)
    # a known noise reaches the library; the maker's default leaves it to the estimate
    assert r["told"] == [False, 0.05, True, ["Up-to-date"]]
    told, ref_told, ref_estimated = r["told_displacement"]
    assert told == pytest.approx(ref_told, rel=1e-6) and ref_told != pytest.approx(ref_estimated, rel=1e-3)
    # a value whose choice is made shows read-only in the property editor; no doc explains a magic 0
    assert r["modes"] == {"Iterations": [], "MaxRadius": [], "MinRadius": ["ReadOnly"]}
    assert r["magic_zero"] == []
    assert "MinRadiusNoLimit" not in r["panel_fields"] and "MinRadius" in r["panel_fields"]


def test_too_few_points_and_nan_give_clear_errors(headless):
    r = section(headless, "bad_points")
    assert "Invalid" in r["FewPoints"]["state"] and r["FewPoints"]["null"]
    assert "at least 2" in r["FewPoints"]["status"]
    assert "Invalid" in r["NaNPoints"]["state"] and "non-finite" in r["NaNPoints"]["status"]


def test_faired_spline_moves_points_at_most_the_tolerance(headless):
    r = section(headless, "faired")
    assert r["state"] == ["Up-to-date"] and r["valid"] and set(r["types"]) <= ARC_TYPES
    assert r["max_displacement"] <= r["tolerance"] * (1 + 1e-9)
    assert r["through"] <= r["tolerance"] * (1 + 1e-6) and r["g1"] < 1e-7


def test_helix_spline_follows_geomspline_and_rejects_unsafe_expressions(headless):
    r = section(headless, "helix")
    assert r["state"] == ["Up-to-date"] and r["valid"] and r["segments"] == 12
    assert r["max_error"] < 1e-6 and r["g1"] < 1e-6
    assert r["length"] == pytest.approx(60.0, rel=1e-6)
    expr = section(headless, "helix_expr")
    assert expr["valid"] and expr["length"] == pytest.approx(60.0, rel=1e-6)
    unsafe = section(headless, "helix_unsafe")
    assert "Invalid" in unsafe["state"] and "only plain calls" in unsafe["status"]


def test_long_helix_segments_keep_their_length_in_freecad(headless):
    """The workbench builds the OCP adapter's edge plan: long segments cut (a circle in
    half turns, a helix in 8), so no periodic range wraps and no whole turn's ends are
    two vertices closer than FreeCAD tells apart."""
    for r in section(headless, "helix_edges"):
        assert r["valid"] and r["edges"] == r["planned"] > 1
        assert r["length_error"] < 1e-9 and r["off_cylinder"] < 1e-7


def test_helix_expressions_know_length_and_let_definitions_as_the_command_does(headless):
    r = section(headless, "helix_let")
    assert r["state"] == ["Up-to-date"] and r["valid"]
    assert r["end_gap"] < 1e-9       # the same spline as geomspline.app.specs.HelixSpec's equations give
    bad = section(headless, "helix_bad_let")
    assert "Invalid" in bad["state"] and "expected NAME = EXPRESSION" in bad["status"] and "\n" not in bad["status"]


def test_lines_and_arcs_are_counted_by_the_rule_the_wire_is_built_by(headless):
    r = section(headless, "line_rule")
    assert r["state"] == ["Up-to-date"] and r["built"][0] > 0     # nearly flat arcs built as lines
    assert r["counted"] == r["built"] and sum(r["counted"]) == r["edges"]


def test_double_helix_joins_edge_ends_with_their_tangents(headless):
    r = section(headless, "double_helix")
    assert r["state"] == ["Up-to-date"] and r["valid"] and r["segments"] == 2 and r["g1"] < 1e-6
    assert np.allclose(r["start"], [10, 0, 0], atol=1e-7) and np.allclose(r["end"], [20, 10, 5], atol=1e-7)
    assert np.allclose(r["start_tangent"], [1, 0, 0], atol=1e-6)
    assert np.allclose(r["end_tangent"], [0, 1, 0], atol=1e-6)
    moved = section(headless, "double_helix_moved")
    assert moved["valid"] and np.allclose(moved["end"], [20, 10, 9], atol=1e-7)


def test_compression_spring_is_one_ground_solid_with_the_librarys_numbers(headless):
    r = section(headless, "spring")
    assert r["state"] == ["Up-to-date"] and r["valid"] and r["solids"] == 1
    assert r["flats"] == [0.0, 50.0]                      # ground flat, normal to the axis, at 0 and L0
    assert r["z"][0] > -1e-7 and r["z"][1] < 50.0 + 1e-7   # no vertex beyond them
    assert r["gaps"] == [pytest.approx(1.0, abs=5e-5)] * 2   # outside diameter D + d, inside D - d (sweep within 2e-5)
    assert r["rate"] == pytest.approx(79_300.0 * 2.0**4 / (8 * 20.0**3 * 6), rel=1e-12) == r["ref_rate"]
    assert r["solid_height"] == pytest.approx(r["ref_solid"], rel=1e-12)
    assert r["wire_length"] == pytest.approx(r["ref_wire"], rel=1e-12) and r["segments"] == r["ref_segments"]
    # the wire's volume less the ground-off ends, each under half a wire turn
    wire = np.pi * 2.0**2 / 4 * r["ref_wire"]
    assert wire - np.pi * 20.0 * np.pi * 2.0**2 / 4 < r["volume"] < wire
    step = r["step"]   # read back: the same faces through the same vertices (volumes: OCC's integration, ~1e-4)
    assert step["solids"] == 1 and step["valid"] and step["faces"][0] == step["faces"][1] and step["gap"] < 1e-6
    assert step["volume"] == pytest.approx(r["volume"], rel=5e-4)
    assert "rate 3.304 N/mm" in r["summary"] and "solid height" in r["summary"] and "warning" not in r["summary"]
    assert r["hidden"] == [] and r["warning"] == ""


def test_compression_spring_variable_pitch_touching_coils_and_bad_input(headless):
    v = section(headless, "spring_variable")
    assert v["state"] == ["Up-to-date"] and v["valid"]
    assert len(v["heights"]) == len(v["design"]) == 8           # one wire section a turn
    # the sections' centroids at the designed heights (the first one is ground: above it)
    np.testing.assert_allclose(v["heights"][1:], v["design"][1:], atol=0.01)
    assert v["heights"][0] > v["design"][0]
    assert [v["min"], v["max"]] == pytest.approx(v["ref"], rel=1e-12) and v["max"] > 1.5 * v["min"]
    touching = section(headless, "spring_touching")
    assert touching["state"] == ["Up-to-date"] and "nearly touch" in touching["warning"]
    assert "warning: the active coils nearly touch" in touching["summary"]
    bad = section(headless, "spring_bad")
    assert "Invalid" in bad["state"] and "below the solid height" in bad["status"] and "\n" not in bad["status"]
    assert bad["valid"]                                         # the last good shape is kept
    plain = section(headless, "spring_open")
    assert plain["state"] == ["Up-to-date"] and plain["solids"] == 1
    assert plain["hidden"] == ["DeadCoils", "DeadCoilsAutomatic", "Transition"]
    assert plain["flats"] == 0                                      # open ends: not ground
    left = section(headless, "spring_left")      # the mirror image of the right-handed spring
    r = section(headless, "spring")
    assert left["state"] == ["Up-to-date"] and left["valid"] and left["volume"] == pytest.approx(r["volume"], rel=1e-9)
    assert left["z"][0] > -1e-7 and left["z"][1] < 50.0 + 1e-7 and left["mirror_gap"] < 1e-7


def test_freecad_reads_the_spring_commands_step_solid_and_one_wire(tmp_path):
    """The STEP files of `geomspline spring` (written with OCP) read by FreeCAD: one valid
    solid ground flat at 0 and L0, the centreline one wire of every segment."""
    pytest.importorskip("build123d", reason="the spring command's STEP output needs OCP (build123d)")
    freecadcmd, = _need(("freecadcmd", "FreeCADCmd"))
    from geomspline.app.cli import main
    from geomspline.springs import compression_spring

    assert main(["spring", "-q", "--mean-diameter", "20", "--wire-diameter", "2", "--free-length", "50",
                 "--active-coils", "6", "--pitch", "0:1, 1:2", "-o", str(tmp_path / "spring.step"),
                 "--centerline", str(tmp_path / "spring-axis.step")]) == 0
    spring = compression_spring(20.0, 2.0, 50.0, 6, pitch=[(0, 1), (1, 2)])
    r, _ = _run_freecad([freecadcmd], SCRIPTS / "step_import.py", tmp_path, 120)
    assert r["solids"] == 1 and r["valid"] and r["flats"] == [0.0, 50.0]
    wire = np.pi * 2.0**2 / 4 * spring.wire_length      # less the ground-off ends, under half a wire turn each
    assert wire - np.pi * 20.0 * np.pi * 2.0**2 / 4 < r["volume"] < wire
    assert r["wires"] == 1 and r["wire_edges"] == r["edges"] == len(spring.centerline)
    assert r["length"] == pytest.approx(spring.wire_length, rel=1e-9)
    np.testing.assert_allclose(np.array(r["ends"])[:, 2], [0.0, 50.0], atol=1e-7)


def test_scattered_surface_is_a_bspline_face_within_its_tolerance_of_the_data(headless):
    r = section(headless, "surface")
    for method in ("ThinPlate", "Shepard"):
        s = r[method]
        assert s["state"] == ["Up-to-date"] and s["valid"], method
        # an adaptive least-squares B-spline (refined where the error is): the distance is what counts
        assert s["faces"] == ["BSplineSurface"] and s["points"] == 80 and s["poles"] >= 8 * 8
        # both interpolate (data deviation at rounding level), the face is within tol of them
        assert s["data_deviation"] < 1e-6 * s["z_range"], method
        assert s["max_data_distance"] <= s["tol"] * (1 + 1e-6) + s["data_deviation"], method
    # the choice "no limit" hides with the radius it stands for
    assert r["ThinPlate"]["hidden"] == ["Power", "Radius", "RadiusNoLimit"] and r["Shepard"]["hidden"] == ["Smoothing"]
    assert r["switched"] == ["Power", "Radius", "RadiusNoLimit"]


def test_document_of_version_0_1_reopens_migrated(headless):
    r = section(headless, "legacy")
    assert set(r["proxies"].values()) == {f"freecad.geomspline.objects.{m}" for m in
                                          ("planar.FairedSpline", "planar.ArcApproximation",
                                           "surface.ScatteredSurface", "helix.HelixSpline")}
    assert r["grid"] == 16 and not r["old_grid"] and r["hidden"] == ["Smoothing"]
    assert r["min_length"] and r["graded"] and r["fixed_ends"] is True   # a saved value stays
    # a stored 0 became its named choice, with the value offered beside it; other values stay
    assert r["choices"] == {"iterations": [True, 20], "noise": True, "approx": [True, False, 500.0, True],
                            "radius": [True, 10.0]}
    assert r["faired_same"]                                   # = the library's automatic schedule
    edges, segments, deviation, ref_deviation = r["approx_same"]   # = no MinRadius limit, MaxRadius 500
    assert edges == segments and deviation == pytest.approx(ref_deviation, rel=1e-12)
    for name, state in r["states"].items():
        assert state == ["Up-to-date"] and r["valid"][name], name


def test_saved_document_reopens_and_recomputes_to_the_same_shapes(headless):
    r = section(headless, "reopen")
    assert set(r["proxies"].values()) == {"BiarcSpline", "CurvaturePlot", "ArcApproximation", "FairedSpline",
                                          "HelixSpline", "DoubleHelix", "CompressionSpring", "ScatteredSurface"}
    for name in r["names"]:
        assert r["states"][name] == ["Up-to-date"], name
        assert _same_shape(r["before"][name], r["restored"][name]), name
        assert _same_shape(r["before"][name], r["after"][name]), name


def test_document_saved_before_the_split_reopens_and_recomputes_to_its_shapes(headless):
    # presplit.FCStd: one of each feature saved by the GUI with e215001's code, whose
    # proxies lived in freecad.geomspline.features (tests/freecad_scripts/make_presplit.py)
    r = section(headless, "presplit")
    modules = {"BiarcSpline": "planar", "FairedSpline": "planar", "ArcApproximation": "planar",
               "HelixSpline": "helix", "DoubleHelix": "helix", "CompressionSpring": "spring",
               "ScatteredSurface": "surface", "CurvaturePlot": "comb"}
    assert r["proxies"] == {n: f"freecad.geomspline.objects.{m}.{n}" for n, m in modules.items()}
    for name in modules:
        assert r["states"][name] == ["Up-to-date"], name
        assert not r["stored"][name].get("null") and r["after"][name]["valid"], name
        # the double helix's optimum was then found to SLSQP's ftol 1e-9, which left it 1e-6
        # apart between scipy 1.10 and 1.17; now to 1e-14 (agreeing to 1e-9)
        tol = 1e-5 if name == "DoubleHelix" else 1e-9
        if name == "ArcApproximation":  # a better search may move the junctions: the promise is
            # no more segments, and within tol of the same points as the stored chain (2 tol apart)
            assert len(r["after"][name]["types"]) <= len(r["stored"][name]["types"])
            assert r["apart"][name] <= 2 * r["tolerance"][name] + 1e-9
            continue
        assert _same_shape(r["stored"][name], r["after"][name], tol), name


# -- GUI -------------------------------------------------------------------------------

COMMANDS = ["ArcApproximation", "BiarcSpline", "CompressionSpring", "CurvaturePlot", "DoubleHelix", "FairedSpline",
            "HelixSpline", "ScatteredSurface"]


def test_no_traceback_in_the_report_view_or_on_stderr(gui):
    assert gui["report_view"] is not None, "no report view found"
    assert _unexpected_errors(gui["report_view"]) == [] and _unexpected_errors(gui["log"]) == []
    assert "already deleted" not in gui["report_view"] + gui["log"]


def test_cancel_removes_a_new_feature_and_another_close_keeps_it(gui):
    r = gui_section(gui, "lifecycle")
    for case in ("helix", "biarc", "invalid"):
        c = r["cancel_" + case]
        assert c["made"] == 1 and c["opened"] and c["closed"] and c["removed"], case
    assert r["cancel_invalid"]["invalid"] and not r["cancel_biarc"]["invalid"]
    for case in ("close_dialog", "reset_edit"):      # kept as it is (an undo could take more), edit mode ends
        assert r[case] == {"made": 1, "closed": True, "removed": False, "not_editing": True}, case


def test_an_ok_waiting_for_its_result_is_kept_whatever_closes_the_panel(gui):
    r = gui_section(gui, "lifecycle")
    for case, tolerance in (("another_command", 0.4), ("closed_after_ok", 0.5)):
        c = r[case]
        assert c["waits"] and c["tolerance"] == pytest.approx(tolerance, rel=1e-12), case
        assert c["state"] == ["Up-to-date"] and c["closed"] and c["not_editing"], case
        assert c["combs"] == [[0, 0], [0, 0]], case      # the panel's combs went with it
    assert r["another_command"]["refused"]     # neither another command nor another edit started meanwhile


def test_stop_ends_a_runaway_surface_and_ok_after_it_does_not_restart_it(gui):
    r = gui_section(gui, "shepard_stop")
    assert r["reported"] and r["ended"] and not r["error"]    # the refinement reports and stops
    assert "stopped" in r["text"] and "unchanged" in r["text"]
    assert r["accepted"] is True and not r["rerun"] and r["closed"]
    assert r["method"] == "ThinPlate" and r["unchanged"]


def test_panels_fit_the_default_task_view(gui):
    # the Tasks tab beside the model (0.20, 1.0), the Tasks overlay on the right (1.1)
    for command in COMMANDS:
        assert gui["runs"]["GeomSpline_" + command]["panel"]["cut_off"] == [], command
    assert gui["background"]["busy_cut_off"] == []      # progress bar and Stop
    assert gui_section(gui, "noisy")["cut_off"] == []     # the automatic boxes


def test_noisy_points_show_the_estimate_keep_the_source_comb_near_and_say_fair_first(gui):
    r = gui_section(gui, "noisy")
    assert r["automatic"] and r["noise_field"] == pytest.approx(r["estimate"], rel=1e-3) and r["estimate"] > 0
    # the source's comb at the result's scale, its noise spikes capped at the result's longest tooth
    # (a fifth of the part's diagonal: the box grows by at most that on each side)
    bound = r["part"] * (1 + 2 * 2 ** 0.5 * 0.2) * (1 + 1e-6)
    assert 0 < r["source_comb"] <= bound and r["comb"] <= bound
    a = r["approx"]
    assert a["state"] == ["Up-to-date"] and a["noise"] > a["tolerance"] / 3
    assert "fair them first" in a["text"]


def test_double_helix_summary_names_each_helix_and_the_length(gui):
    r = gui_section(gui, "double_helix")
    found = [tuple(map(float, m)) for m in re.findall(r"k ([-\d.e+]+) tau ([-\d.e+]+)", r["text"])]
    assert found == [pytest.approx((k, t), rel=1e-3, abs=1e-9) for k, t in zip(r["curvatures"], r["torsions"])]
    assert len(found) == 2
    length = float(re.search(r"length ([\d.]+) mm", r["text"]).group(1))
    assert length == pytest.approx(r["length"], rel=1e-3)


def test_workbench_activates_with_every_command_and_icon(gui):
    assert gui["listed"] and gui["active"] == "GeomSplineWorkbench"
    assert sorted(gui["commands"]) == ["GeomSpline_" + c for c in COMMANDS]
    for name, info in gui["commands"].items():
        assert Path(info["pixmap"]).resolve() == WORKBENCH_DIR / "icons" / (name.split("_")[1] + ".svg")
        assert info["icon_pixels"] > 50 and len(info["tooltip"]) > 20, name
    assert len(gui["toolbar"]) == len(COMMANDS) and all(has_icon for _, has_icon in gui["toolbar"])


def test_every_command_runs_on_a_prepared_selection(gui):
    for command in COMMANDS:
        run = gui["runs"]["GeomSpline_" + command]
        assert run["created"] == [command], command
        assert run["state"] == ["Up-to-date"] and run["valid"] and run["icon"], command
        assert run["dialog"] and run["dialog_closed"], command


def test_every_panel_takes_units_shows_the_result_and_refuses_bad_input(gui):
    words = {"BiarcSpline": "points ->", "FairedSpline": "inflections", "ArcApproximation": "certified deviation",
             "HelixSpline": "error estimate", "DoubleHelix": "segments", "ScatteredSurface": "poles",
             "CurvaturePlot": "curvature", "CompressionSpring": "N/mm"}
    for command in COMMANDS:
        p = gui["runs"]["GeomSpline_" + command]["panel"]
        assert p["fields"] and p["tooltips"], command
        assert words[command] in p["result"], (command, p["result"])
        assert p["accepted"] and p["final_state"] == ["Up-to-date"], command
        assert _read_png(p["picture"]).shape[0] > 50, command
        if command in ("FairedSpline", "ArcApproximation", "HelixSpline", "ScatteredSurface", "CompressionSpring"):
            assert p["scheduled"], command                       # a change starts the delayed preview
            assert p["value"] == pytest.approx(p["wanted"], rel=1e-9), command   # inches, full precision
            assert p["changed_result"] != p["result"] and p["state"] == ["Up-to-date"], command
            assert p["red"] and p["invalid"] and p["accept_refused"], command
            assert "must be > 0" in p["error"] and "\n" not in p["error"], command
            # the task view's own OK button: enabled, greyed out while invalid, enabled again
            assert p["ok_at_start"] and p["ok_disabled"] and p["ok_enabled_again"], command
            assert p["valid_again"] and p["final_value"] == pytest.approx(p["wanted"], rel=1e-9), command
    faired = gui["runs"]["GeomSpline_FairedSpline"]["panel"]
    assert "Iterations" in faired["fields"]    # with an "automatic" box instead of a magic 0
    for command in ("BiarcSpline", "FairedSpline", "ArcApproximation"):
        p = gui["runs"]["GeomSpline_" + command]["panel"]
        (result_points, _), (source_points, _) = p["combs"]   # while the panel is open: both combs
        assert result_points > 0 and source_points > 0, command
        assert p["combs_after"] == [[0, 0], [0, 0]], command   # closed: the view option (off) rules


def test_a_slow_preview_shows_progress_and_stop_leaves_the_feature_unchanged(gui):
    b = gui["background"]
    assert b["busy"] == [True, True, True, True]       # "computing...", progress bar, Stop
    stopped = b["stopped"]
    assert stopped["idle"] and stopped["unchanged"] and stopped["tolerance"] != 0.2
    assert "stopped" in stopped["text"] and "unchanged" in stopped["text"]
    # the same preview run to the end is applied, and the document's recompute takes its result
    assert b["finished"] and b["applied"]["tolerance"] == pytest.approx(0.2, rel=1e-12)
    assert b["applied"]["state"] == ["Up-to-date"] and b["applied"]["changed"]
    assert b["applied"]["calls"] == 2 and b["recompute_calls"] == 2   # the stopped one ran out unseen
    assert "certified deviation" in b["applied"]["text"]
    # OK while computing: the panel stays until the result is in, then closes with it
    assert b["deferred"] and b["closed"] == {"dialog": False, "tolerance": pytest.approx(0.3, rel=1e-12),
                                             "state": ["Up-to-date"]}
    # fairing counts its steps: Stop ends the library call; the unapplied choice was not stored
    assert b["edit_again"]                      # after that close, another panel opens
    fs = b["fair_stop"]
    assert fs["ended"] and 0 < fs["step"][0] < fs["step"][1] == 10 ** 6
    assert fs["unchanged"] and fs["automatic"] is True
    assert b["fair_plain"] == {"automatic": False, "iterations": 4, "state": ["Up-to-date"], "changed": True}
    assert b["fair_cancel"] == {"automatic": True, "same": True, "dialog": False}   # Cancel: as it was


def test_curvature_comb_is_a_view_option_of_planar_features(gui):
    c = gui["comb_view"]
    assert c["properties"] == ["CurvatureComb", "CombScale", "CombDensity"] and c["none_on_3d"]
    assert c["off"] == c["hidden"] == [0, 0]
    # per edge of the curve, density teeth + 1 (none where it is straight) and an envelope of
    # density lines; every line drawn from its two end points
    edges = c["edges"]
    for (points, lines), density in ((c["on"], 8), (c["sparser"], 4)):
        assert points == 2 * lines and density * edges <= lines <= (2 * density + 1) * edges, density
    # teeth far shorter than OCC's precision are drawn too (from the samples, not OCC edges)
    t = gui_section(gui, "tiny_comb")
    assert t["tiny"] == t["before"] == c["sparser"] and t["extent"] <= t["part"] * (1 + 1e-3)


def test_document_saved_without_the_gui_gets_view_providers_and_panels(gui):
    r = gui["restored"]
    assert r["providers"] == ["ViewProvider"] * 4 and r["icon"] and r["comb_property"]
    assert r["panel"] == sorted(["Closed", "Tolerance", "Iterations", "Mu", "Lambda", "Noise", "FixedEnds"])
    # a document the GUI saved before the split: its view providers come from gui.viewprovider
    assert r["presplit"] == ["freecad.geomspline.gui.viewprovider.ViewProvider"]
    assert r["presplit_icons"] and r["presplit_comb"]


def test_task_panel_edits_and_recomputes(gui):
    panel = gui_section(gui, "panel")
    assert panel["fields"] == ["Curvature", "Graded", "Length", "Let", "Segments", "Torsion"]
    assert panel["segments"] == panel["built"] == 5 and panel["torsion"] == "0.1"
    assert panel["let"] == ["k0 = 0.2", "k1 = k0/2"] and panel["curvature"] == "k0 - k1*s/length"
    assert panel["state"] == ["Up-to-date"] and panel["accepted"] and panel["closed"]


def _read_png(path):
    """RGB(A) pixels of an 8-bit non-interlaced PNG as a (h, w, c) uint8 array."""
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        n = int.from_bytes(data[pos:pos + 4], "big")
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        header = body if kind == b"IHDR" else header
        idat += body if kind == b"IDAT" else b""
        pos += 12 + n
    w, h = int.from_bytes(header[:4], "big"), int.from_bytes(header[4:8], "big")
    depth, color, interlace = header[8], header[9], header[12]
    assert depth == 8 and color in (2, 6) and interlace == 0
    c = 3 if color == 2 else 4
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + w * c)
    out = np.zeros((h, w * c), dtype=np.int32)
    prev = np.zeros(w * c, dtype=np.int32)
    for y in range(h):
        kind, row = raw[y, 0], raw[y, 1:].astype(np.int32)
        if kind == 0:
            cur = row
        elif kind == 2:
            cur = (row + prev) % 256
        elif kind == 1:        # Sub: a running sum per channel
            cur = np.cumsum(row.reshape(w, c), axis=0).reshape(-1) % 256
        else:                  # Average / Paeth need the left neighbour: pixel by pixel
            cur = np.zeros_like(row)
            for x in range(w * c):
                a = cur[x - c] if x >= c else 0
                b, d = prev[x], prev[x - c] if x >= c else 0
                if kind == 3:
                    cur[x] = (row[x] + (a + b) // 2) % 256
                else:
                    p = a + b - d
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - d)
                    cur[x] = (row[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else d)) % 256
        out[y], prev = cur, cur
    return out.reshape(h, w, c).astype(np.uint8)


def test_screenshot_shows_the_features(gui):
    pixels = _read_png(gui["screenshot"])[..., :3].astype(float)
    assert pixels.shape == (360, 480, 3)
    gray = pixels.mean(axis=2)
    assert gray.std() > 5.0                                # not a blank image
    assert (gray < 200).mean() > 0.01                      # something is drawn on the white
    blue = (pixels[..., 2] > pixels[..., 0] + 60).sum()    # spline / surface colour
    orange = (pixels[..., 0] > pixels[..., 2] + 60).sum()  # curvature comb colour
    assert blue > 500 and orange > 100
