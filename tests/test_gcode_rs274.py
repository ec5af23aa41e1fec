"""Our G-code run through LinuxCNC's own interpreter, rs274 (Debian's linuxcnc-uspace,
fetched by tests/tools/fetch_rs274.sh = `make rs274`, not installed).  Skipped with the
reason when it cannot be fetched; required (a failure) when GEOMSPLINE_REQUIRE_RS274=1,
as in CI.  Every canonical move it prints must lie on the spline within the program's
stated bound (plus the 4 decimals rs274 prints)."""

import os
import re
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

from geomspline import ArcSpline, biarc_interpolate
from geomspline.formats import gcode_program

from test_export import CASES, corner_spline, curve, mixed

pytestmark = pytest.mark.extras  # needs LinuxCNC's rs274

REQUIRED = os.environ.get("GEOMSPLINE_REQUIRE_RS274") == "1"
FETCH = Path(__file__).parent / "tools" / "fetch_rs274.sh"
PRINTED = 0.5e-4 * np.sqrt(2)  # rs274 prints canonical coordinates with 4 decimals


@pytest.fixture(scope="session")
def rs274():
    try:
        done = subprocess.run(["sh", str(FETCH)], capture_output=True, text=True, timeout=300)
        root = Path(done.stdout.strip().splitlines()[-1]) if done.returncode == 0 and done.stdout.strip() else None
        reason = done.stderr.strip()[-300:] or f"exit {done.returncode}"
    except (OSError, subprocess.TimeoutExpired) as exc:
        root, reason = None, str(exc)
    if root is None or not (root / "usr/bin/rs274").is_file():
        msg = f"LinuxCNC's rs274 could not be fetched ({FETCH.name}: {reason})"
        if REQUIRED:
            pytest.fail(msg + " and GEOMSPLINE_REQUIRE_RS274=1 is set")
        pytest.skip(msg)
    return root


def run(root, text, tmp_path, name="p.ngc"):
    """rs274 on a program -> (exit status, canonical output, messages)."""
    program, canon = tmp_path / name, tmp_path / (name + ".canon")
    program.write_text(text)
    (tmp_path / "rs274.var").write_text("")
    (tmp_path / "tool.tbl").write_text("")
    env = dict(os.environ, LD_LIBRARY_PATH=f"{root}/usr/lib:{root}/usr/lib/x86_64-linux-gnu")
    done = subprocess.run([str(root / "usr/bin/rs274"), "-v", str(tmp_path / "rs274.var"), "-t", str(tmp_path / "tool.tbl"),
                           "-g", str(program), str(canon)], capture_output=True, text=True, env=env, timeout=120)
    return done.returncode, canon.read_text() if canon.exists() else "", done.stdout + done.stderr


CALL = re.compile(r"^\s*\d+ N\.+\s+([A-Z_]+)\((.*)\)\s*$")


def canonical(text):
    """(name, numbers) of each canonical call."""
    out = []
    for line in text.splitlines():
        m = CALL.match(line)
        if m:
            nums = [float(v) for v in re.findall(r"-?\d+\.\d+|-?\d+", m.group(2).split(",CANON")[0])]
            out.append((m.group(1), nums))
    return out


AXES = {"xy": (0, 1), "zx": (2, 0), "yz": (1, 2)}  # (u, v) -> indices of x, y, z in STRAIGHT_FEED


def canonical_path(calls, plane):
    """Sample points (u, v) of every feed move, the traverse targets, and the feed at each move."""
    iu, iv = AXES[plane]
    pos, feed, samples, traverses, feeds = None, 0.0, [], [], []
    for name, v in calls:
        if name == "SET_FEED_RATE":
            feed = v[0]
        elif name == "STRAIGHT_TRAVERSE":
            pos = np.array([v[iu], v[iv]])
            traverses.append(pos)
        elif name == "STRAIGHT_FEED":
            end = np.array([v[iu], v[iv]])
            samples.append(np.linspace(pos, end, 5))
            feeds.append(feed)
            pos = end
        elif name == "ARC_FEED":
            # first/second axis of the plane: XY -> (x, y), XZ -> (z, x), YZ -> (y, z): our (u, v)
            end, centre, turn = np.array(v[0:2]), np.array(v[2:4]), int(v[4])
            a0 = np.arctan2(*(pos - centre)[::-1])
            a1 = np.arctan2(*(end - centre)[::-1])
            sweep = np.mod(a1 - a0, 2 * np.pi) if turn > 0 else -np.mod(a0 - a1, 2 * np.pi)
            r0, r1 = np.linalg.norm(pos - centre), np.linalg.norm(end - centre)
            t = np.linspace(0, 1, 9)
            rho = r0 + (r1 - r0) * t
            a = a0 + sweep * t
            samples.append(centre + rho[:, None] * np.column_stack([np.cos(a), np.sin(a)]))
            feeds.append(feed)
            pos = end
    return np.vstack(samples), traverses, feeds


def check_runs(root, splines, tmp_path, plane="xy", **options):
    program = gcode_program(splines, plane=plane, feed=options.pop("feed", 600.0), **options)
    status, canon, messages = run(root, program.text, tmp_path)
    assert status == 0, messages
    calls = canonical(canon)
    names = [c[0] for c in calls]
    assert "PROGRAM_END" in names
    samples, traverses, feeds = canonical_path(calls, plane)
    assert min(feeds) > 0  # a feed before every cut
    splines = splines if isinstance(splines, list) else [splines]
    assert len(traverses) == len(splines)  # G0 only to the start of each path
    distance = np.min([s.distance_to(samples) for s in splines], axis=0)
    assert distance.max() <= program.max_error + PRINTED
    return program, calls, canon


@pytest.mark.parametrize("spline", CASES + [corner_spline()])
def test_rs274_runs_every_program_on_the_spline(rs274, spline, tmp_path):
    program, _, _ = check_runs(rs274, spline, tmp_path)
    assert program.max_error <= 1.5e-4  # 4 decimals: about the grid 1e-4


def test_rs274_planes_units_laser_and_program_end(rs274, tmp_path):
    spline = mixed()
    for plane, name in (("zx", "CANON_PLANE_XZ"), ("yz", "CANON_PLANE_YZ")):
        _, _, canon = check_runs(rs274, spline, tmp_path, plane=plane)
        assert f"SELECT_PLANE({name})" in canon
    _, calls, _ = check_runs(rs274, [spline, biarc_interpolate(curve(40, closed=True) / 30, closed=True)], tmp_path,
                          units="inch", laser=250.0, program_end="M30", percent=True, feed=20.0)
    names = [c[0] for c in calls]
    assert "START_SPINDLE_COUNTERCLOCKWISE" in names  # M4: grbl's dynamic laser power
    assert names.count("STOP_SPINDLE_TURNING") >= 2  # off after each path
    assert ("SET_SPINDLE_SPEED", [0.0, 250.0]) in calls


def test_rs274_default_feed_program_runs(rs274, tmp_path):
    with pytest.warns(UserWarning, match="feed"):
        program = gcode_program(mixed())
    status, canon, messages = run(rs274, program.text, tmp_path)
    assert status == 0, messages
    assert ("SET_FEED_RATE", [500.0]) in canonical(canon)


def test_rs274_tiny_and_huge_arcs(rs274, tmp_path):
    """Arcs with radii at the output resolution and far beyond it: rs274 accepts all."""
    k = [1 / 1.5e-4, -1 / 3e-4, 1e-7, 0.0, 1 / 2.2e-4, -1e-3]
    length = [np.pi / 2 * 1.5e-4, np.pi * 3e-4, 40.0, 1.0, 0.7 * 2.2e-4, 3.0]
    spline = ArcSpline.from_intrinsic((0.123456, -7.654321), 0.2, k, length)
    for digits in (3, 4, 6):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_runs(rs274, spline, tmp_path, digits=digits)


def test_rs274_runs_what_the_command_writes(rs274, tmp_path):
    """`geomspline approx ... -o x.nc`, with and without --feed, runs unedited; the path it
    runs stays within --tol of the points (certificate + the stated rounding bound)."""
    from geomspline.app.cli import main
    from geomspline.formats import read, read_arc_splines

    example = Path(__file__).resolve().parent.parent / "geomspline" / "examples" / "naca0012_noisy.csv"
    points = read(example).points
    for extra in ([], ["--feed", "900", "--laser", "120", "--program-end", "M30"]):
        out = tmp_path / "x.nc"
        assert main(["approx", str(example), "--tol", "0.05", "-o", str(out), "-q", *extra]) == 0
        status, canon, messages = run(rs274, out.read_text(), tmp_path)
        assert status == 0, messages
        samples, traverses, feeds = canonical_path(canonical(canon), "xy")
        assert len(traverses) == 1 and min(feeds) > 0
        written = read_arc_splines(out)[0]
        assert written.distance_to(points).max() <= 0.05 + PRINTED
