"""The ``geomspline`` command end to end: each subcommand runs as a subprocess on a small
input and its output file is read back and checked; user errors exit 2 with one line."""

import importlib.util
import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from geomspline.app.cli import main
from geomspline.app.console import Progress
from geomspline.fairing import fair_points
from geomspline.inflections import count_inflections

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # benchmarks/ is a folder of the repository, not installed
    sys.path.insert(0, str(ROOT))
from benchmarks.__main__ import met, run_module, table  # noqa: E402

pytestmark = pytest.mark.extras  # needs matplotlib, ezdxf and build123d for the outputs

HAS_CAD = importlib.util.find_spec("build123d") is not None
needs_cad = pytest.mark.skipif(not HAS_CAD, reason="build123d is not installed")
SCRIPT = Path(sys.executable).with_name("geomspline")


def run(*args, cwd=None, entry_point=False, env=None):
    """Run the command; returns the CompletedProcess (text)."""
    cmd = [str(SCRIPT)] if entry_point else [sys.executable, "-m", "geomspline"]
    return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True, cwd=cwd, timeout=120,
                          env=env)


def ok(*args, **kw):
    """Run the command, assert it succeeded; returns its last stdout line (the summary)."""
    res = run(*args, **kw)
    assert res.returncode == 0, res.stderr
    return res.stdout.strip().splitlines()[-1]


def figures(summary):
    """Numbers of a summary line as a dict."""
    out = {"points": int(re.search(r"(\d+) points", summary).group(1))}
    for key, pattern in (("segments", r"(\d+) segments"), ("deviation", r"max deviation ([0-9.e+-]+)")):
        m = re.search(pattern, summary)
        if m:
            out[key] = float(m.group(1))
    m = re.search(r"inflections (\d+) -> (\d+)", summary)
    if m:
        out["inflections"] = (int(m.group(1)), int(m.group(2)))
    return out


def noisy_ellipse(n=60, noise=0.01, seed=3):
    """An open arc of an ellipse (0 inflections) with noise."""
    t = np.linspace(0.2, 2.8, n)
    p = np.column_stack([3 * np.cos(t), np.sin(t)])
    return p + np.random.default_rng(seed).normal(0, noise, p.shape)


def polyline_distance(q, poly):
    """Distance from each point q to the polyline ``poly``."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    t = np.clip(((q[:, None] - a) * ab).sum(-1) / (ab * ab).sum(-1), 0, 1)
    foot = a + t[..., None] * ab
    return np.linalg.norm(q[:, None] - foot, axis=-1).min(axis=1)


def read_csv(path):
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def dxf_segments(path):
    import ezdxf
    from ezdxf import recover

    doc = ezdxf.readfile(path)
    assert not recover.readfile(path)[1].has_errors
    return [e for e in doc.modelspace() if e.dxftype() in ("LINE", "ARC")]


def png_size(path):
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


# -- subcommands ----------------------------------------------------------------------------
def test_fair_csv_moves_points_within_tol_and_removes_inflections(tmp_path):
    raw = noisy_ellipse()
    np.savetxt(tmp_path / "in.csv", raw, delimiter=",", header="x,y", comments="")
    line = ok("fair", tmp_path / "in.csv", "--tol", 0.03, "-o", tmp_path / "out.csv", entry_point=True)
    out = read_csv(tmp_path / "out.csv")
    assert out.shape == raw.shape
    moved = np.linalg.norm(out - raw, axis=1)
    assert moved.max() <= 0.03 + 1e-12
    f = figures(line)
    assert f["points"] == len(raw) and f["deviation"] == pytest.approx(moved.max(), rel=1e-2)
    assert f["inflections"] == (count_inflections(raw), count_inflections(out))
    assert f["inflections"][0] > 0 and f["inflections"][1] == 0
    tv = re.search(r"curvature TV ([0-9.e+-]+) -> ([0-9.e+-]+)", line)
    ext = re.search(r"curvature extrema (\d+) -> (\d+)", line)
    assert tv and ext and float(tv[2]) < float(tv[1]) and int(ext[2]) < int(ext[1])


def test_fair_with_a_known_noise_reaches_the_library(tmp_path):
    raw = noisy_ellipse()
    np.savetxt(tmp_path / "in.csv", raw, delimiter=",", header="x,y", comments="")
    ok("fair", tmp_path / "in.csv", "--tol", 0.03, "--noise", 0.004, "-o", tmp_path / "out.csv")
    ref = fair_points(raw, 0.03, noise=0.004)
    np.testing.assert_allclose(read_csv(tmp_path / "out.csv"), ref.points, atol=1e-9)
    assert not np.allclose(ref.points, fair_points(raw, 0.03).points, atol=1e-6)


def test_fair_dxf_chain_and_plot(tmp_path):
    raw = noisy_ellipse()
    np.savetxt(tmp_path / "in.txt", raw)
    line = ok("fair", tmp_path / "in.txt", "--tol", 0.03, "-o", tmp_path / "out.dxf", "--plot", tmp_path / "f.png")
    segs = dxf_segments(tmp_path / "out.dxf")
    assert len(segs) == figures(line)["segments"]
    first = segs[0]
    start = first.dxf.start if first.dxftype() == "LINE" else first.start_point
    assert np.linalg.norm(np.array(start)[:2] - raw[0]) <= 0.03 + 1e-9
    assert min(png_size(tmp_path / "f.png")) > 200


def test_dxf_polyline_input_keeps_closed_and_columns_pick_fields(tmp_path):
    import ezdxf

    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    pts = np.column_stack([4 * np.cos(t), 2 * np.sin(t)])
    doc = ezdxf.new()
    doc.modelspace().add_line((0, 0), (1, 1))  # not a polyline: skipped
    doc.modelspace().add_lwpolyline(pts.tolist(), close=True)
    doc.saveas(tmp_path / "in.dxf")
    line = ok("biarc", tmp_path / "in.dxf", "-o", tmp_path / "out.csv")
    assert figures(line)["segments"] == 2 * len(pts)  # closed: one biarc back to the start
    out = read_csv(tmp_path / "out.csv")
    np.testing.assert_allclose(out[0], out[-1], atol=1e-12)
    assert polyline_distance(pts, out).max() < 1e-9
    np.savetxt(tmp_path / "cols.txt", np.column_stack([np.arange(24), pts[:, 1], pts[:, 0]]))
    line = ok("biarc", tmp_path / "cols.txt", "--columns", "2,1", "--closed", "-o", tmp_path / "c.csv")
    assert polyline_distance(pts, read_csv(tmp_path / "c.csv")).max() < 1e-9


def test_biarc_gcode_svg_pass_through_points(tmp_path):
    t = np.linspace(0, 3, 12)
    pts = np.column_stack([10 * t, 5 * np.sin(t)])
    np.savetxt(tmp_path / "in.xyz", np.column_stack([pts, np.full(len(t), 2.0)]))
    line = ok("biarc", tmp_path / "in.xyz", "-o", tmp_path / "out.nc")
    assert figures(line)["segments"] == 2 * (len(pts) - 1)
    ends = [(float(m.group(1)), float(m.group(2))) for m in
            re.finditer(r"^G[0123]\b.*?X(-?[0-9.]+) Y(-?[0-9.]+)", (tmp_path / "out.nc").read_text(), re.M)]
    assert polyline_distance(pts, np.array(ends)).max() < 1e-3  # every data point is a move end
    ok("biarc", tmp_path / "in.xyz", "-o", tmp_path / "out.svg")
    paths = [e for e in ET.parse(tmp_path / "out.svg").iter() if e.tag.endswith("path")]
    assert paths and paths[0].get("d").startswith("M")


@needs_cad
def test_biarc_step_loads_and_holds_the_points(tmp_path):
    from build123d import Vector, import_step

    t = np.linspace(0, 3, 8)
    pts = np.column_stack([10 * t, 5 * np.sin(t)])
    np.savetxt(tmp_path / "in.csv", pts, delimiter=",")
    line = ok("biarc", tmp_path / "in.csv", "-o", tmp_path / "out.step")
    shape = import_step(tmp_path / "out.step")
    assert len(shape.edges()) == figures(line)["segments"]
    assert max(shape.distance_to(Vector(x, y, 0)) for x, y in pts) < 1e-6


def test_approx_within_tol_both_ways(tmp_path):
    s = np.linspace(0, 1, 400)
    pts = np.column_stack([np.cos(3 * s) * (2 + s), np.sin(3 * s) * (2 + s)])
    np.savetxt(tmp_path / "in.csv", pts, delimiter=",")
    line = ok("approx", tmp_path / "in.csv", "--tol", 0.01, "-o", tmp_path / "out.csv", "--chord-tol", 1e-5)
    f = figures(line)
    assert f["deviation"] <= 0.01 and f["segments"] < 40
    out = read_csv(tmp_path / "out.csv")
    assert polyline_distance(pts, out).max() <= 0.01 + 2e-5
    assert polyline_distance(out, pts).max() <= 0.01 + 2e-5
    ok("approx", tmp_path / "in.csv", "--tol", 0.01, "-o", tmp_path / "out.dxf")
    assert len(dxf_segments(tmp_path / "out.dxf")) >= f["segments"]  # long arcs may be split


def test_helix_csv_is_a_helix(tmp_path):
    k, tau, length = 0.1, 0.05, 60.0
    ok("helix", "--curvature", k, "--torsion", "0.5 * k0", "--let", f"k0={k}", "--length", length,
       "--segments", 10, "-o", tmp_path / "h.csv")
    p = read_csv(tmp_path / "h.csv")
    step = length / (len(p) - 1)
    w = np.hypot(k, tau)
    a, b = k / w**2, tau / w**2
    for lag in (1, 7, 40):  # chord of a helix over arc length d: 4a^2 sin^2(wd/2) + (b w d)^2
        d = lag * step
        expect = np.sqrt(4 * a * a * np.sin(w * d / 2) ** 2 + (b * w * d) ** 2)
        np.testing.assert_allclose(np.linalg.norm(p[lag:] - p[:-lag], axis=1), expect, rtol=1e-9)


@needs_cad
def test_helix_step_wire_is_one_wire(tmp_path):
    """`helix -o spring.step` without a wire radius: one open wire of every segment."""
    from build123d import import_step

    ok("helix", "--curvature", "0.2", "--torsion", "0.05*cos(s/10)", "--length", 60, "--segments", 40,
       "-o", tmp_path / "w.step")
    wires = import_step(tmp_path / "w.step").wires()
    assert len(wires) == 1 and not wires[0].is_closed and len(wires[0].edges()) >= 40
    assert wires[0].length == pytest.approx(60.0, rel=1e-9)


@needs_cad
def test_helix_spec_swept_step_is_a_tube(tmp_path):
    from build123d import import_step

    spec = {"let": {"R": 5.0, "b": 1.0}, "curvature": "R / (R**2 + b**2)", "torsion": "b / (R**2 + b**2)",
            "length": 80.0, "segments": 12, "wire_radius": 0.5}
    (tmp_path / "spring.json").write_text(json.dumps(spec))
    ok("helix", "--spec", tmp_path / "spring.json", "-o", tmp_path / "s.step", "--plot", tmp_path / "s.png")
    solids = import_step(tmp_path / "s.step").solids()
    assert len(solids) == 1
    assert solids[0].volume == pytest.approx(np.pi * 0.5**2 * 80.0, rel=1e-3)  # tube: pi r^2 L
    assert min(png_size(tmp_path / "s.png")) > 200


@needs_cad
def test_spring_step_solid_and_centerline_wire_come_back_in_build123d(tmp_path):
    """`spring --spec ... -o s.step --centerline w.step`: STEP read back by build123d is one
    valid solid ground flat at 0 and L0 and one wire as long as the spring's wire."""
    from build123d import GeomType, import_step

    from geomspline.app.specs import load_spring_spec
    from geomspline.springs import compression_spring, pitch_shape

    spec = ROOT / "geomspline" / "examples" / "spring-variable.json"
    line = ok("spring", "--spec", spec, "--tol", "1e-6", "-o", tmp_path / "s.step", "--centerline", tmp_path / "w.step",
              "--load", 20, "--plot", tmp_path / "s.png")
    raw = load_spring_spec(spec)
    d, L0 = raw["wire_diameter"], raw["free_length"]
    spring = compression_spring(raw["mean_diameter"], d, L0, raw["active_coils"], pitch=pitch_shape(raw["pitch"]),
                                tol=1e-6)
    assert f"rate {spring.rate:.4g} N/mm" in line and f"{len(spring.centerline)} helix segments" in line
    assert f"stress {float(spring.shear_stress(20.0)):.4g} MPa" in line   # --load 20
    solids = import_step(tmp_path / "s.step").solids()
    assert len(solids) == 1 and solids[0].is_valid
    flats = sorted(round(f.center().Z, 7) for f in solids[0].faces()
                   if f.geom_type == GeomType.PLANE and abs(f.normal_at().Z) > 1 - 1e-9)
    assert flats == [0.0, L0]
    wire_volume = np.pi * d * d / 4 * spring.wire_length   # less the ground-off ends: under half a turn each
    assert wire_volume - np.pi * raw["mean_diameter"] * np.pi * d * d / 4 < solids[0].volume < wire_volume
    wires = import_step(tmp_path / "w.step").wires()
    assert len(wires) == 1 and len(wires[0].edges()) == len(spring.centerline)
    assert wires[0].length == pytest.approx(spring.wire_length, rel=1e-9)
    ends = np.array([tuple(wires[0].position_at(u)) for u in (0.0, 1.0)])
    np.testing.assert_allclose(ends[:, 2], [0.0, L0], atol=1e-9)     # ground: the tips' centres on the flats
    assert min(png_size(tmp_path / "s.png")) > 200


def test_spring_options_win_over_the_spec_and_csv_is_the_pitch_table(tmp_path):
    from geomspline.springs import compression_spring

    (tmp_path / "s.json").write_text(json.dumps({"mean_diameter": 30, "wire_diameter": 3, "free_length": 80,
                                                 "active_coils": 5, "ends": "closed", "density": 8000}))
    line = ok("spring", "--spec", tmp_path / "s.json", "--free-length", 70, "--pitch", "0:1, 1:2",
              "-o", tmp_path / "t.csv", "--centerline", tmp_path / "c.csv")
    spring = compression_spring(30.0, 3.0, 70.0, 5, ends="closed", pitch=[(0, 1), (1, 2)], density=8000e-12)
    table = read_csv(tmp_path / "t.csv")
    np.testing.assert_allclose(table, spring.pitch_table(), rtol=1e-12, atol=1e-12)
    assert table[-1, 1] == pytest.approx(70.0 - 1.5, abs=1e-9)   # closed, not ground: the tip at L0 - d/2
    lo, hi = spring.active_pitch
    assert f"pitch {lo:.4g}-{hi:.4g}" in line and hi > 1.5 * lo
    points = read_csv(tmp_path / "c.csv")
    assert np.abs(np.hypot(points[:, 0], points[:, 1]) - 15.0).max() < 1e-7 * 30   # on the coil cylinder


def smooth(xy):
    return 1 + 0.5 * np.sin(xy[:, 0]) * np.cos(0.7 * xy[:, 1])


def scattered(tmp_path, n=80, f=smooth):
    xy = np.vstack([[[0, 0], [4, 0], [0, 3], [4, 3]], np.random.default_rng(5).uniform([0, 0], [4, 3], (n, 2))])
    np.savetxt(tmp_path / "pts.xyz", np.column_stack([xy, f(xy)]), fmt="%.17g")
    return xy, f(xy)


@needs_cad
def test_surface_shepard_at_default_tol_stops_with_a_line_per_round(tmp_path, capsys):
    """Shepard at the default --tol (issue 31, item 7): progress lines off a terminal, then
    one error naming --tol and the deviation reached; that --tol then writes the face."""
    from geomspline.scattered import franke

    xy = np.random.default_rng(3).random((200, 2))
    np.savetxt(tmp_path / "s.xyz", np.column_stack([100 * xy, 50 * franke(xy)]))
    assert main(["surface", str(tmp_path / "s.xyz"), "--method", "shepard", "-o", str(tmp_path / "s.step")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) >= 3 and all(re.match(r"surface: round \d+, \d+x\d+ knot lines", ln) for ln in lines[:-1])
    assert lines[-1].startswith("geomspline: error: the B-spline face stays") and "--method tps" in lines[-1]
    reached = float(re.search(r"use --tol ([0-9.e+-]+) or more", lines[-1]).group(1))
    assert not (tmp_path / "s.step").exists()
    assert main(["surface", str(tmp_path / "s.xyz"), "--method", "shepard", "--tol", str(reached),
                 "-o", str(tmp_path / "s.step")]) == 0
    summary = capsys.readouterr().out
    within, tol = map(float, re.search(r"face within ([0-9.e+-]+) of the interpolant \(tol ([0-9.e+-]+)\)",
                                       summary).groups())
    assert within <= tol == reached and (tmp_path / "s.step").stat().st_size > 0


def test_surface_tps_grid_reproduces_a_plane(tmp_path):
    scattered(tmp_path, f=lambda xy: 1 + 2 * xy[:, 0] - xy[:, 1])
    line = ok("surface", tmp_path / "pts.xyz", "--method", "tps", "--grid", "9,7", "-o", tmp_path / "g.csv")
    g = read_csv(tmp_path / "g.csv")
    assert g.shape == (63, 3)
    assert sorted(set(np.round(g[:, 0], 12))) == pytest.approx(np.linspace(0, 4, 9))
    np.testing.assert_allclose(g[:, 2], 1 + 2 * g[:, 0] - g[:, 1], atol=1e-8)  # TPS keeps linear data
    assert figures(line)["deviation"] < 1e-8


def test_surface_shepard_grid_interpolates_and_is_bounded(tmp_path):
    xy, z = scattered(tmp_path)
    ok("surface", tmp_path / "pts.xyz", "--method", "shepard", "--grid", "5,4", "-o", tmp_path / "g.csv")
    g = read_csv(tmp_path / "g.csv")
    assert z.min() - 1e-12 <= g[:, 2].min() and g[:, 2].max() <= z.max() + 1e-12
    corners = {(0, 0): z[0], (4, 0): z[1], (0, 3): z[2], (4, 3): z[3]}
    for (x, y), value in corners.items():
        row = g[(np.abs(g[:, 0] - x) < 1e-9) & (np.abs(g[:, 1] - y) < 1e-9)]
        assert row[0, 2] == pytest.approx(value, abs=1e-12)


@needs_cad
def test_surface_step_face_within_tol_of_the_spline(tmp_path):
    from build123d import import_step

    from geomspline.scattered import ThinPlateSpline

    xy, z = scattered(tmp_path)
    ok("surface", tmp_path / "pts.xyz", "--tol", 1e-3, "-o", tmp_path / "face.step")
    faces = import_step(tmp_path / "face.step").faces()
    assert len(faces) == 1
    uv = np.random.default_rng(0).uniform(0, 1, (40, 2))
    p = np.array([tuple(faces[0].position_at(u, v)) for u, v in uv])
    assert np.abs(ThinPlateSpline(xy, z)(p[:, :2]) - p[:, 2]).max() <= 1e-3


def test_report_curve_and_surface_figures(tmp_path):
    np.savetxt(tmp_path / "c.csv", noisy_ellipse(), delimiter=",")
    line = ok("report", tmp_path / "c.csv", "--tol", 0.03, "--plot", tmp_path / "c.png")
    assert figures(line)["inflections"][1] == 0 and min(png_size(tmp_path / "c.png")) > 200
    scattered(tmp_path)
    ok("report", tmp_path / "pts.xyz", cwd=tmp_path)
    assert min(png_size(tmp_path / "pts-report.png")) > 200


def test_quiet_prints_nothing(tmp_path):
    np.savetxt(tmp_path / "c.csv", noisy_ellipse(), delimiter=",")
    res = run("biarc", tmp_path / "c.csv", "-o", tmp_path / "o.svg", "--quiet")
    assert res.returncode == 0 and res.stdout == "" and res.stderr == ""


def test_freecad_install_writes_a_loader(tmp_path):
    ok("freecad-install", "--mod-dir", tmp_path)
    assert (tmp_path / "GeomSpline" / "freecad" / "geomspline" / "init_gui.py").is_file()
    (tmp_path / "other" / "GeomSpline").mkdir(parents=True)
    res = run("freecad-install", "--mod-dir", tmp_path / "other")
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1


def blocked(tmp_path, module, raising="ImportError('blocked by the test')"):
    """An environment in which ``import module`` raises ``raising`` (ImportError "blocked by
    the test")."""
    (tmp_path / "block").mkdir(exist_ok=True)
    (tmp_path / "block" / f"{module}.py").write_text(f"raise {raising}\n")
    return dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(tmp_path / "block"),
                                                                     os.environ.get("PYTHONPATH")])))


def test_demo_writes_every_file_of_its_index(tmp_path):
    # build123d blocked: the demo's STEP files need OCP only (build123d's import took seconds)
    res = run("demo", "--out", tmp_path / "d", entry_point=True, env=blocked(tmp_path, "build123d"))
    assert res.returncode == 0, res.stderr
    index = (tmp_path / "d" / "index.md").read_text()
    names = re.findall(r"^- `([^`]+)`", index, re.M)
    kinds = {Path(n).suffix for n in names}
    assert {".csv", ".dxf", ".nc", ".svg", ".png"} <= kinds
    assert (".step" in kinds) == HAS_CAD
    for name in names:
        assert (tmp_path / "d" / name).stat().st_size > 0, name
    assert sorted(os.listdir(tmp_path / "d")) == sorted(names + ["index.md"])  # no temporary file left
    from PIL import Image

    for name, inches in (("airfoil_fair.png", (10, 11.4)), ("terrain.png", (13, 5.5))):  # whole, at 110 dpi
        with Image.open(tmp_path / "d" / name) as png:
            png.load()
            assert png.size == tuple(round(110 * x) for x in inches)
    assert len(dxf_segments(tmp_path / "d" / "airfoil_arcs.dxf")) > 0
    faired = read_csv(tmp_path / "d" / "airfoil_faired.csv")
    raw = read_csv(ROOT / "geomspline" / "examples" / "naca0012_noisy.csv")
    assert np.linalg.norm(faired - raw, axis=1).max() <= 0.15
    assert re.search(r"inflections \d+ -> 0", index)
    if HAS_CAD:
        from build123d import import_step

        from geomspline.app.specs import read_helix_spec

        (spring,) = import_step(tmp_path / "d" / "spring.step").solids()
        spec = read_helix_spec(ROOT / "geomspline" / "examples" / "spring.json")
        assert spring.is_valid and np.isclose(spring.volume, np.pi * spec.wire_radius**2 * spec.length, rtol=1e-3)
        assert len(import_step(tmp_path / "d" / "terrain.step").faces()) == 1


def _sigint_default():
    """SIGINT at its default, as in a terminal: a job started in the background by a shell
    without job control (a CI script's ``cmd &``) inherits SIGINT ignored, and Python then
    installs no KeyboardInterrupt handler (the demo ran to its end and exited 0)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_demo(out, busy):
    """The demo started in its own session (a terminal's Ctrl-C reaches the whole group) and
    stopped (SIGSTOP to the group) once it reports the terrain step's sampling (every earlier
    step's drawings handed over), while ``busy(out)`` says the work to interrupt is still
    ahead: the process, the pid of its second process (which ignores SIGINT), and stderr so
    far.  The caller signals it and sends SIGCONT.  A demo that outran the stop (a loaded
    machine) is killed and started again, three times at most."""
    for _ in range(3):
        proc = subprocess.Popen([sys.executable, "-m", "geomspline", "demo", "--out", str(out)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                                preexec_fn=_sigint_default)
        err = []
        while not (err and err[-1].startswith("sampling")):
            err.append(proc.stderr.readline())
            if not err[-1]:
                pytest.fail(f"the demo ended before its terrain step: {''.join(err)}")
        os.killpg(proc.pid, signal.SIGSTOP)
        (pid,) = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
        sigign = re.search(r"SigIgn:\s*(\w+)", Path(f"/proc/{pid}/status").read_text()).group(1)
        assert int(sigign, 16) & (1 << (signal.SIGINT - 1))
        if busy(out):
            return proc, int(pid), "".join(err)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        shutil.rmtree(out)
    pytest.fail("the demo finished the work to interrupt before it could be stopped, three times")


def test_ctrl_c_in_the_demo_is_one_line_and_leaves_no_partial_file(tmp_path):
    proc, child, before = start_demo(tmp_path / "d", lambda out: not (out / "index.md").exists())
    os.killpg(proc.pid, signal.SIGINT)  # parent and drawing process, as a terminal does
    os.killpg(proc.pid, signal.SIGCONT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and out == ""
    lines = (before + err).splitlines()  # progress lines, then one line for the Ctrl-C
    assert lines[-1] == "geomspline: interrupted" and "Traceback" not in err, err
    assert [line for line in lines if line.startswith("geomspline:")] == ["geomspline: interrupted"]
    assert not Path(f"/proc/{child}").exists()  # the second process ended with the first
    made = os.listdir(tmp_path / "d")
    assert "index.md" not in made and not [n for n in made if n.startswith(".")]  # no temporary file
    for name in made:  # what was written is whole
        if name.endswith(".png"):
            assert (tmp_path / "d" / name).read_bytes().endswith(b"IEND\xaeB`\x82"), name


def test_a_dead_drawing_process_is_a_one_line_error(tmp_path):
    proc, child, _ = start_demo(tmp_path / "d", lambda out: not (out / "terrain.png").exists())  # the last drawing
    os.kill(child, signal.SIGKILL)
    os.killpg(proc.pid, signal.SIGCONT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and out == ""
    errors = [line for line in err.splitlines() if line.startswith("geomspline:")]
    assert len(errors) == 1 and "Traceback" not in err, err
    assert re.fullmatch(r"geomspline: error: the demo's second process \(figures, DXF, SVG, G-code\) ended "
                        r"abruptly: \S+ was not written", errors[0])
    assert not (tmp_path / "d" / "index.md").exists()


def test_a_drawing_that_fails_is_a_one_line_error(tmp_path):
    (tmp_path / "d" / "airfoil_arcs.svg").mkdir(parents=True)  # a folder where the demo writes a file
    res = run("demo", "-q", "--out", tmp_path / "d")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "Is a directory" in res.stderr, res.stderr
    made = os.listdir(tmp_path / "d")
    assert "index.md" not in made and not [n for n in made if n.startswith(".")]
    assert "airfoil_arcs.dxf" in made and "airfoil_arcs.nc" in made  # drawn before it


def test_without_ocp_the_demo_goes_on_and_step_output_is_a_user_error(tmp_path):
    env = blocked(tmp_path, "OCP")
    res = run("demo", "--out", tmp_path / "d", env=env)
    assert res.returncode == 0, res.stderr
    index = (tmp_path / "d" / "index.md").read_text()
    assert "OCP (pip install 'geomspline[build123d]') is not available (blocked by the test)" in index
    names = re.findall(r"^- `([^`]+)`", index, re.M)
    assert names and not any(n.endswith(".step") for n in names)
    assert all((tmp_path / "d" / n).stat().st_size > 0 for n in names)
    (tmp_path / "p.csv").write_text("0,0\n1,1\n2,0\n")
    res = run("biarc", tmp_path / "p.csv", "-o", tmp_path / "p.step", env=env)
    assert res.returncode == 2
    assert res.stderr.startswith("geomspline: error: .step output needs OCP") and res.stderr.count("\n") == 1


def test_ctrl_c_while_ocp_imports_is_an_interrupt_not_a_missing_ocp(tmp_path):
    # pybind11 hands a KeyboardInterrupt raised while OCP's module initialises on as
    # ImportError("initialization failed") (seen with SIGINT 0.3 s into the demo's OCP
    # import): the demo went on without STEP and exited 0
    env = blocked(tmp_path, "OCP", "ImportError('initialization failed') from KeyboardInterrupt()")
    res = run("demo", "-q", "--out", tmp_path / "d", env=env)
    assert res.returncode == 130 and res.stderr.strip() == "geomspline: interrupted", res.stderr
    assert not (tmp_path / "d" / "index.md").exists()
    (tmp_path / "p.csv").write_text("0,0\n1,1\n2,0\n")
    res = run("biarc", tmp_path / "p.csv", "-o", tmp_path / "p.step", env=env)
    assert res.returncode == 130 and not (tmp_path / "p.step").exists()


# -- user errors ----------------------------------------------------------------------------
@pytest.fixture
def files(tmp_path):
    (tmp_path / "bad.csv").write_text("x,y\n0,0\n1,oops\n")
    (tmp_path / "ragged.txt").write_text("0 0\n1 1\n2 2 2 2\n")
    (tmp_path / "dup.csv").write_text("0,0\n1,1\n1,1\n2,0\n")
    (tmp_path / "ok.csv").write_text("0,0\n1,1\n2,0\n3,1\n")
    (tmp_path / "big.csv").write_text("0,0\n1e300,1\n2e300,0\n")
    (tmp_path / "plane.xyz").write_text("0 0 0\n2 0 1\n0 1 2\n2 1 3\n1 0.5 1.5\n")
    (tmp_path / "spec.json").write_text('{\n  "curvature": "0.1",\n  "torsion": 0.1,,\n}\n')
    (tmp_path / "spring.json").write_text('{"diameter": 20}')
    (tmp_path / "junk.dxf").write_text("this is not a DXF file\n")
    (tmp_path / "typo.csv").write_text("0,0.O\n1,1\n2,0\n3,1\n")  # a typo, not a header
    import ezdxf

    doc = ezdxf.new()
    doc.modelspace().add_point((0, 0))
    doc.saveas(tmp_path / "lines.dxf")
    return tmp_path


ERRORS = [
    (["fair", "{d}/missing.csv", "--tol", "1"], "{d}/missing.csv: no such file"),
    (["fair", "{d}/bad.csv", "--tol", "1"], "{d}/bad.csv:3: not a number: 'oops'"),
    (["biarc", "{d}/ragged.txt"], "{d}/ragged.txt:3: expected 2 fields like the first point, got 4"),
    (["biarc", "{d}/dup.csv"], "{d}/dup.csv:3: point repeats the one on line 2"),
    (["biarc", "{d}/ok.csv", "-o", "{d}/out.xyz"], "{d}/out.xyz: unknown output kind '.xyz'"),
    (["biarc", "{d}/lines.dxf"], "{d}/lines.dxf: no LINE, ARC, CIRCLE, LWPOLYLINE, POLYLINE or SPLINE in the model space"),
    (["biarc", "{d}/junk.dxf"], "{d}/junk.dxf: not a readable DXF file"),
    (["biarc", "{d}/ok.csv", "-o", "{d}/no/such/dir/out.csv"], "{d}/no/such/dir: No such directory"),
    (["biarc", "{d}/ok.csv", "--columns", "1,2"], "{d}/ok.csv: --columns 1,2: the file has columns 0..1"),
    (["approx", "{d}/ok.csv", "--tol", "1", "--min-radius", "5", "--max-radius", "2"], "{d}/ok.csv: min_radius"),
    (["helix", "--spec", "{d}/spec.json"], "{d}/spec.json:3: "),
    (["helix", "--curvature", "-1", "--torsion", "0", "--length", "1", "--segments", "2"], "curvature(s) must be > 0"),
    (["helix", "--curvature", "__import__('os')", "--torsion", "0", "--length", "1", "--segments", "2"],
     "--curvature: unknown function '__import__'"),
    (["helix", "--curvature", "s.__class__", "--torsion", "0", "--length", "1", "--segments", "2"],
     "--curvature: Attribute is not allowed"),
    (["helix", "--curvature", "1 +", "--torsion", "0", "--length", "1", "--segments", "2"],
     "--curvature: invalid expression '1 +'"),
    (["surface", "{d}/ok.csv"], "{d}/ok.csv:1: expected at least 3 numbers per point, got 2"),
    (["spring", "--mean-diameter", "20", "--free-length", "50", "--active-coils", "6"],
     "spring needs --wire-diameter (or a --spec file giving it)"),
    (["spring", "--mean-diameter", "20", "--wire-diameter", "20", "--free-length", "50", "--active-coils", "6"],
     "wire_diameter 20 must be smaller than mean_diameter 20"),
    (["spring", "--mean-diameter", "20", "--wire-diameter", "2", "--free-length", "10", "--active-coils", "6"],
     "free_length 10 is below the solid height 16.0081"),
    (["spring", "--mean-diameter", "20", "--wire-diameter", "2", "--free-length", "50", "--active-coils", "6",
      "--pitch", "0:1, 0.5:0.05, 1:1"], "active coils: the pitch"),
    (["spring", "--mean-diameter", "20", "--wire-diameter", "2", "--free-length", "50", "--active-coils", "6",
      "--pitch", "1 + open(u)"], "pitch: unknown function 'open'"),
    (["spring", "--mean-diameter", "20", "--wire-diameter", "2", "--free-length", "50", "--active-coils", "6",
      "-o", "{d}/s.dxf"], "{d}/s.dxf: unknown output kind '.dxf' for a spring"),
    (["spring", "--spec", "{d}/spring.json"], "{d}/spring.json: unknown key 'diameter'"),
    # misreads that used to pass silently
    (["biarc", "{d}/typo.csv"], "{d}/typo.csv:1: not a number: '0.O'"),
    (["biarc", "{d}/ok.csv", "--columns", "0,0"], "{d}/ok.csv:1: --columns 0,0: column 0 is given twice"),
    # numbers written plainly (issue 31, item 10), never np.float64(3.5)
    (["helix", "--curvature", "3-s", "--torsion", "0", "--length", "10", "--segments", "10"],
     "curvature(s) must be > 0 for a helix spline; it is -0.5 at s = 3.5"),
    (["helix", "--curvature", "1", "--torsion", "log(s-3)", "--length", "10", "--segments", "10"],
     "torsion(s) is not finite at s = 0.5"),
    # coordinates that would overflow: refused before computing, no file written (item 9)
    (["biarc", "{d}/big.csv", "-o", "{d}/big.dxf"], "{d}/big.csv:2: coordinate 1e+300 is beyond +-1e+15"),
    (["approx", "{d}/big.csv", "--tol", "1", "-o", "{d}/big.svg"], "{d}/big.csv:2: coordinate 1e+300 is beyond"),
    # options the output kind has no use for, data the bounds miss (issue 31, item 10)
    (["biarc", "{d}/ok.csv", "--laser", "100", "-o", "{d}/o.dxf"],
     "--laser is a G-code option: it does nothing for .dxf output (write .nc, .gcode, .ngc, .tap)"),
    (["biarc", "{d}/ok.csv", "--feed", "100", "-o", "{d}/o.svg"], "--feed is a G-code option"),
    (["fair", "{d}/ok.csv", "--tol", "0.1", "--program-end", "M30", "-o", "{d}/o.step"], "--program-end is a G-code option"),
    (["biarc", "{d}/ok.csv", "--chord-tol", "0.1", "-o", "{d}/o.nc"], "--chord-tol is the sampling of .csv output"),
    (["surface", "{d}/plane.xyz", "--bounds", "5,6,0,1"],
     "--bounds 5,6,0,1 holds none of the data (the data span x 0..2, y 0..1)"),
    # a bare function name, values out of range, unbounded counts
    (["helix", "--curvature", "sin", "--torsion", "0", "--length", "1", "--segments", "2"],
     "--curvature 'sin' is not a number"),
    (["helix", "--curvature", "1e300", "--torsion", "0.1", "--length", "10", "--segments", "10", "-o", "{d}/h.csv"],
     "segment 0 turns 1e+300 rad"),
    (["helix", "--curvature", "1", "--torsion", "0", "--length", "1e300", "--segments", "3"], "segment 0 turns"),
]

BAD_OPTIONS = [
    (["helix", "--curvature", "1", "--torsion", "0", "--length", "1", "--segments", "1000000000"],
     "geomspline helix: error: argument --segments: segments must be in [1, 100,000], got 1,000,000,000"),
    (["helix", "--curvature", "1", "--torsion", "0", "--length", "1", "--segments", "1e9"],
     "geomspline helix: error: argument --segments: expected a whole number of segments"),
    (["fair", "{d}/ok.csv", "--tol", "1", "--iterations", "1000000000"],
     "geomspline fair: error: argument --iterations: iterations must be in [0, 100,000], got 1,000,000,000"),
    (["fair", "{d}/ok.csv", "--tol", "1", "--noise", "-0.1"],
     "geomspline fair: error: argument --noise: must be a number >= 0, got '-0.1'"),
    (["surface", "{d}/ok.csv", "--grid", "100000,100000"], "geomspline surface: error: argument --grid: a grid has at most"),
]


@pytest.mark.parametrize("args, message", BAD_OPTIONS)
def test_bad_counts_are_one_line_and_status_2(files, args, message):
    res = run(*[a.format(d=files) for a in args])
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.count("\n") == 1 and res.stderr.startswith(message)


def test_gcode_options_are_checked_before_any_work(files, capsys, monkeypatch):
    """`--digits 0` is refused before the points are even read (issue 31, item 10)."""
    import geomspline.app.commands as commands

    def never(*args, **kwargs):
        raise AssertionError("the input was read before the options were checked")

    monkeypatch.setattr(commands, "read", never)
    for command in (["approx", "--tol", "0.1"], ["biarc"], ["fair", "--tol", "0.1"]):
        assert main([command[0], str(files / "ok.csv"), *command[1:], "--digits", "0", "-o", str(files / "o.nc")]) == 2
        assert capsys.readouterr().err == "geomspline: error: digits must be an integer in 3..9 for mm, got 0\n"
    assert not (files / "o.nc").exists()


def test_iterations_help_and_error_agree_and_zero_runs(files, capsys):
    """--iterations: the range in its help is the one its error states, and 0 (inflection
    removal only, as the library allows) runs (issue 31, item 10)."""
    from geomspline.app.cli import build_parser

    fair = build_parser()._subparsers._group_actions[0].choices["fair"]
    text = " ".join(fair.format_help().split())
    stated = re.search(r"--iterations ITERATIONS .*?\((in \[[0-9, ]+\])\)", text).group(1)
    res = run("fair", files / "ok.csv", "--tol", 1, "--iterations", 10**6)
    assert res.returncode == 2 and f"iterations must be {stated}, got" in res.stderr
    assert main(["fair", str(files / "ok.csv"), "--tol", "0.1", "--iterations", "0"]) == 0
    assert figures(capsys.readouterr().out)["points"] == 4


def test_bounds_beyond_the_data_are_noted(files, capsys):
    assert main(["surface", str(files / "plane.xyz"), "--bounds=-1,2,0,1", "-o", str(files / "g.csv")]) == 0
    assert "--bounds reach beyond the data (the data span x 0..2, y 0..1): extrapolated there" in capsys.readouterr().out
    assert main(["surface", str(files / "plane.xyz"), "--bounds", "0,2,0,1", "-o", str(files / "g.csv")]) == 0
    assert "--bounds" not in capsys.readouterr().out


def test_help_pages_describe_every_command_and_option_with_defaults():
    """Every command page opens with a description, every option has help, and every
    option with a default states it (issue 31, item 14)."""
    from geomspline.app.cli import build_parser

    commands = build_parser()._subparsers._group_actions[0].choices
    for name, parser in commands.items():
        assert parser.description, name
        formatter = parser._get_formatter()
        for action in parser._actions:
            if not action.option_strings or action.dest == "help":
                continue
            assert action.help, (name, action.option_strings)
            if action.default is None or action.default is False:
                continue
            text = formatter._expand_help(action)  # the text the page shows for it
            value = ",".join(map(str, action.default)) if isinstance(action.default, tuple) else str(action.default)
            assert "default" in text and value in text, (name, action.option_strings, text)
    assert {"biarc", "approx"} <= set(commands)


def test_a_failed_run_writes_no_file(files):
    out = files / "h.csv"
    assert main(["helix", "--curvature", "1e300", "--torsion", "0.1", "--length", "10", "--segments", "10",
                 "-o", str(out)]) == 2
    assert not out.exists()


def test_unexpected_exceptions_are_one_line(files, capsys, monkeypatch):
    import geomspline.app.commands as commands

    def boom(*args, **kwargs):
        raise RuntimeError("std::bad_cast")  # what OCCT raised on a full disk

    monkeypatch.setattr(commands, "read", boom)
    assert main(["biarc", str(files / "ok.csv"), "-o", str(files / "x.csv")]) == 2
    err = capsys.readouterr().err
    assert err == "geomspline: error: RuntimeError: std::bad_cast\n"
    assert not (files / "x.csv").exists()


@pytest.mark.parametrize("args, message", ERRORS)
def test_user_errors_give_one_line_and_status_2(files, capsys, args, message):
    assert main([a.format(d=files) for a in args]) == 2  # in-process: the same main() as the script
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith("geomspline: error: " + message.format(d=files))
    assert not (files / "big.dxf").exists() and not (files / "big.svg").exists()


def test_user_error_through_the_script(files):
    res = run("fair", files / "bad.csv", "--tol", 1, entry_point=True)
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr == f"geomspline: error: {files}/bad.csv:3: not a number: 'oops'\n"


def test_bad_option_is_an_argparse_error(tmp_path):
    res = run("fair", tmp_path / "x.csv", "--tol", "-1")
    assert res.returncode == 2
    assert res.stderr.strip().splitlines()[-1].startswith("geomspline fair: error: argument --tol")


# -- progress bar, imports, benchmark runner --------------------------------------------------
class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_bar_on_a_terminal_lines_elsewhere():
    """A bar on a terminal; off one (a log, a pipe) a line when the work starts and one per
    stage, never a carriage return (issue 31, item 7)."""
    term, pipe = Terminal(), io.StringIO()
    for stream in (term, pipe):
        bar = Progress("fairing", stream=stream)
        bar(5, 20)
        bar.stage("fairing: step 2")
        bar(20, 20)
        bar.close()
    assert "[#######" in term.getvalue() and "20/20" in term.getvalue()
    assert term.getvalue().endswith("\r")  # the line is cleared
    assert pipe.getvalue() == "fairing ...\nfairing: step 2\n"
    quiet = Terminal()
    Progress("x", quiet=True, stream=quiet)(1, 2)
    assert quiet.getvalue() == ""


def test_imports_stay_light():
    code = ("import sys, geomspline.app.cli, geomspline.formats, geomspline.io, geomspline.app.plots; "
            "print(sorted(m for m in ('matplotlib', 'ezdxf', 'build123d', 'OCP') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out == "[]\n"


def test_geomspline_package_does_not_import_the_cli():
    code = "import sys, geomspline; print('geomspline.app.cli' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout == "False\n"


def test_benchmark_runner_reports_failures_as_rows(tmp_path, monkeypatch):
    (tmp_path / "bench_broken.py").write_text("import no_such_module_here\n")
    (tmp_path / "bench_raises.py").write_text("def run():\n    raise RuntimeError('boom')\n")
    (tmp_path / "bench_fine.py").write_text(
        "def run():\n    return [dict(workload='w', ours_s=2.0, baseline_s=1.0, ratio=2.0, target='<= 3x', "
        "segments=12, error=0.12345)]\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    rows = [r for name in ("bench_broken", "bench_raises", "bench_fine") for r in run_module(name, package=None)]
    assert rows[0]["workload"].startswith("import failed: ModuleNotFoundError")
    assert rows[1]["workload"].startswith("run failed: RuntimeError: boom")
    assert [met(r) for r in rows] == ["", "", "yes"]
    text = table(rows)
    assert len(text.splitlines()) == 2 + 3 and "| fine " in text and "2.00" in text
    assert "segments=12, error=0.123" in text


def test_biarc_notes_the_inflections_a_g1_curve_must_add(tmp_path):
    """A sampled D-shape (an arc and a line meeting at right angles): the biarc spline adds
    inflections at the corners and the summary says why (issue 31, item 13)."""
    sys.path.insert(0, str(ROOT / "tests"))
    from drawings import sample

    points = sample("d-shape", spacing=0.2)[0]
    np.savetxt(tmp_path / "d.csv", points, delimiter=",")
    line = ok("biarc", tmp_path / "d.csv", "--closed")
    before, after = figures(line)["inflections"]
    assert after > before and f"{after - before} inflections added: a G1 curve must add them" in line
    np.savetxt(tmp_path / "e.csv", noisy_ellipse(), delimiter=",")
    assert "inflections added" not in ok("biarc", tmp_path / "e.csv")


def test_approx_fair_first_gives_the_shape_not_the_noise(tmp_path):
    """`approx --fair TOL` (issue 31, item 12) on the README's noisy NACA 0012 (a convex
    contour): the points faired first, then approximated, come back as a few arcs with no
    inflection, within the stated bound of every input point."""
    from geomspline.formats import read_arc_splines, read_points

    example = ROOT / "geomspline" / "examples" / "naca0012_noisy.csv"
    points = read_points(example)
    line = ok("approx", example, "--fair", 0.15, "--tol", 0.05, "-o", tmp_path / "a.dxf")
    f = figures(line)
    assert f["inflections"][0] > 50 and f["inflections"][1] == 0 and f["segments"] < len(points) / 5
    bound = float(re.search(r"so the arcs are within ([0-9.e+-]+) of the input", line).group(1))
    (spline,) = read_arc_splines(tmp_path / "a.dxf")
    assert spline.distance_to(points).max() <= bound * (1 + 1e-3) and bound <= 0.15 + 0.05


def test_warnings_of_a_run_are_one_line_each(files, capsys, monkeypatch):
    """A warning raised during a run that succeeds is printed as one line
    ``geomspline: warning: ...`` (no source line, no Python category), once."""
    import warnings

    import geomspline.biarc as biarc

    original = biarc.biarc_interpolate

    def warns(*args, **kwargs):
        for _ in range(2):
            warnings.warn("fairing stopped early\nsecond line", RuntimeWarning)
        return original(*args, **kwargs)

    monkeypatch.setattr(biarc, "biarc_interpolate", warns)
    assert main(["biarc", str(files / "ok.csv")]) == 0
    captured = capsys.readouterr()
    assert captured.err == "geomspline: warning: fairing stopped early\n" and captured.out.startswith("biarc:")


def test_ctrl_c_during_approx_is_one_line_and_leaves_no_file(tmp_path, monkeypatch, capsys):
    """Ctrl-C while the arcs are computed (raised here from the progress report, where a
    real one lands too): exit 130, one line on stderr, no output file."""
    import geomspline.approximate as approximate

    real = approximate.approximate_arcs

    def interrupted(*args, progress=None, **kwargs):
        def press(done, total):
            raise KeyboardInterrupt
        return real(*args, progress=press, **kwargs)

    monkeypatch.setattr(approximate, "approximate_arcs", interrupted)
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    src = tmp_path / "c.csv"
    np.savetxt(src, np.c_[np.cos(t), np.sin(t)], delimiter=",")
    out = tmp_path / "c.dxf"
    assert main(["approx", "-q", str(src), "--tol", "1e-3", "--closed", "-o", str(out)]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["geomspline: interrupted"] and not out.exists()
