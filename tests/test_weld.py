"""geomspline arcweld / weld_gcode on real programs: G1-only 3D-printer G-code from
Debian's prusa-slicer 2.5 (tests/data, absolute and relative E) and a LinuxCNC G1
program cut from line-and-arc drawings.  Each welded program is read back by an
independent reader (tests/gcode_paths.py) and checked: every other line byte for byte,
every path within tol of the input's both ways, E totals, grbl's arc rule."""

import itertools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import geomspline.weld as weld
from geomspline.app.cli import main
from geomspline.formats import InputError
from geomspline.weld import WeldStats, weld_gcode

from drawings import NAMES
from gcode_paths import chains, cnc_program, distance, e_total

DATA = Path(__file__).parent / "data"
SLACK = 5e-5  # the sampled arcs' sag, (tol / 8)^2 / 8r, for radii r >= 0.1 mm


def welded(text, tol, **options):
    stats = WeldStats()
    out = "".join(weld_gcode(text.splitlines(keepends=True), tol, stats=stats, **options))
    return out, stats


def check_welded(before, after, tol):
    """The properties every welded program has; returns (input moves, output moves, arcs)."""
    (bars_in, chains_in), (bars_out, chains_out) = chains(before), chains(after)
    assert bars_out == bars_in  # every other line, byte for byte, in order
    assert len(chains_out) == len(chains_in)
    arcs = 0
    for a, b in zip(chains_in, chains_out):
        assert b["start"] == a["start"] and b["moves"][-1][1] == a["moves"][-1][1]  # the input's vertices
        assert e_total(b) == e_total(a)  # exactly, in the input's decimals
        if b["moves"] == a["moves"]:
            continue
        assert distance(a, b, tol / 8) <= tol + SLACK
        pos = np.asarray(b["start"])
        for g, end, centre, _ in b["moves"]:
            if centre is not None:  # grbl: radii differ by <= 0.005 mm, or 0.1 % of r (<= 0.5 mm)
                r0, r1 = np.hypot(*(pos - centre)), np.hypot(*np.subtract(end, centre))
                assert abs(r0 - r1) <= 0.005 or abs(r0 - r1) <= min(0.5, 1e-3 * r0)
                arcs += 1
            pos = np.asarray(end)
        rates_in = _rates(a)
        if rates_in is not None:  # E stays proportional to length
            lo, hi = rates_in.min(), rates_in.max()
            assert np.all((_rates(b) >= 0.97 * lo) & (_rates(b) <= 1.03 * hi))
    count = sum(len(c["moves"]) for c in chains_in), sum(len(c["moves"]) for c in chains_out)
    return (*count, arcs)


def _rates(chain):
    """E per length of each move of an extruding chain (None if it does not extrude)."""
    if all(m[3] is None for m in chain["moves"]):
        return None
    e = [m[3] for m in chain["moves"]]
    if chain["relative"]:
        inc = [float(v or 0) for v in e]
    else:
        values, last = [], chain["e0"]
        for v in e:
            last = last if v is None else v
            values.append(last)
        inc = np.diff([float(chain["e0"])] + [float(v) for v in values])
    lengths = [np.hypot(*np.subtract(*seg)) for seg in zip(
        [m[1] for m in chain["moves"]], [chain["start"]] + [m[1] for m in chain["moves"][:-1]])]
    arc_len = []
    pos = np.asarray(chain["start"])
    for (g, end, centre, _), chord in zip(chain["moves"], lengths):
        if centre is None:
            arc_len.append(chord)
        else:
            (a0, a1), r = (np.arctan2(*np.subtract(q, centre)[::-1]) for q in (pos, end)), np.hypot(*(pos - centre))
            arc_len.append(r * np.mod(a1 - a0 if g == 3 else a0 - a1, 2 * np.pi))  # G3 counter-clockwise
        pos = np.asarray(end)
    rate = np.asarray(inc) / np.asarray(arc_len)
    return rate[rate > 0] if np.any(rate > 0) else None


@pytest.mark.parametrize("name", ["prusa-torus-m82.gcode", "prusa-torus-m83.gcode"])
@pytest.mark.parametrize("tol, firmware", [(0.02, "marlin"), (0.05, "klipper")])
def test_printer_gcode_from_prusa_slicer(name, tol, firmware):
    before = (DATA / name).read_text()
    after, stats = welded(before, tol, firmware=firmware)
    moves_in, moves_out, arcs = check_welded(before, after, tol)
    assert (moves_in - moves_out, arcs) == (stats.moves_in - stats.moves_out, stats.arcs)
    assert moves_out < moves_in and arcs > 0
    assert 0 < stats.error <= tol
    e_in = sum(e_total(c) for c in chains(before)[1])
    assert sum(e_total(c) for c in chains(after)[1]) == e_in > 0


@pytest.mark.parametrize("names, crlf", [(NAMES, False), (("slot", "tab"), True)])
def test_cnc_program_from_drawings(names, crlf):
    before = cnc_program(names, crlf=crlf)
    after, stats = welded(before, 0.01, firmware="linuxcnc")
    moves_in, moves_out, arcs = check_welded(before, after, 0.01)
    assert arcs > 0 and moves_out < moves_in / 4
    assert all(line.endswith("\r\n" if crlf else "\n") and not line.endswith("\r\r\n")
               for line in after.splitlines(keepends=True))


def test_runs_never_span_other_lines_or_modes():
    """Runs in G91, G93, G41 or G90.1, moves with an expression, a comment, a line
    number or a feed change are left as they are; after a line the welder cannot follow
    it welds again once an absolute move gives the position."""
    circle = [f"G1 X{10 * np.cos(a):.4f} Y{10 * np.sin(a):.4f}\n" for a in np.linspace(0, np.pi, 60)[1:]]
    head = ["G17 G21 G90 G91.1\n", "G0 X10 Y0\n", "F500\n"]
    for mode in (["G91\n"], ["G93\n"], ["G41 D1\n"], ["G90.1\n"]):
        program = "".join(head + mode + circle + ["M2\n"])
        assert welded(program, 0.05)[0] == program
    for forget in ("#<r> = 10\n", "G28\n", "O100 call\n", "G92 X0\n"):  # the position is known again
        program = "".join(head + [forget] + circle + ["M2\n"])  # after the first absolute XY move
        out = welded(program, 0.05)[0]
        assert out.startswith("".join(head + [forget] + circle[:1])) and len(out) < len(program)
    program = "".join(head + ["M117 Printing layer 3\n"] + circle + ["M2\n"])  # a message keeps the position
    assert welded(program, 0.05)[0].startswith("".join(head + ["M117 Printing layer 3\n", "G3 "]))
    expression = [f"G1 X[10 * COS[{a:.3f}]] Y{10 * np.sin(np.radians(a)):.4f}\n" for a in np.linspace(0, 180, 60)[1:]]
    for changed in (expression, [line.rstrip("\n") + " (cut)\n" for line in circle], [f"N{i} {line}" for i, line in enumerate(circle)],
                    [line.rstrip("\n") + f" F{500 + 100 * (i % 2)}\n" for i, line in enumerate(circle)]):
        program = "".join(head + changed + ["M2\n"])
        assert welded(program, 0.05)[0] == program
    program = "".join(head + circle[:20] + ["M3 S1000\n"] + circle[20:] + ["M2\n"])
    out = welded(program, 0.05)[0]
    assert out.count("M3 S1000\n") == 1 and check_welded(program, out, 0.05)[2] >= 2


def test_bounded_memory_stream(monkeypatch):
    """An endless run is welded and written piece by piece: the output starts flowing."""
    monkeypatch.setattr(weld, "MAX_RUN", 200)
    endless = (f"G1 X{10 * np.cos(k / 50):.4f} Y{10 * np.sin(k / 50):.4f}\n" for k in itertools.count(1))
    program = itertools.chain(["G17 G21 G90\n", "G0 X10 Y0\n", "F500\n"], endless)
    out = list(itertools.islice(weld_gcode(program, 0.01), 10))
    assert sum(line.startswith(("G2", "G3")) for line in out) >= 5


def test_bad_input_names_file_and_line(tmp_path):
    good = tmp_path / "in.gcode"
    good.write_text("G21 G90\nG0 X0 Y0\nF100\n" + "".join(f"G1 X{i} Y{i % 2}\n" for i in range(1, 9)))
    for bad_line, what in (("G1 X1.2.3 Y4", "cannot read"), ("G1 X1 X2", "twice"), ("G1 X\0", "NUL")):
        path = tmp_path / "bad.gcode"
        path.write_text(f"G21 G90\nG0 X0 Y0\n{bad_line}\n")
        with pytest.raises(InputError, match=f"^{path}:3: .*{what}"):
            list(weld_gcode(open(path, newline=""), 0.01, source=str(path)))
        target = tmp_path / "out.gcode"
        target.write_text("old")
        assert main(["arcweld", str(path), "-o", str(target), "--tol", "0.01", "-q"]) == 2
        assert target.read_text() == "old" and len(list(tmp_path.glob(".out*"))) == 0
    assert main(["arcweld", str(good), "-o", str(tmp_path / "x.gcode"), "--tol", "0.0005", "-q"]) == 2
    assert not (tmp_path / "x.gcode").exists()


def test_command_file_and_pipe(tmp_path, capsys):
    source = DATA / "prusa-torus-m83.gcode"
    out = tmp_path / "out.gcode"
    assert main(["arcweld", str(source), "-o", str(out), "--tol", "0.02", "--firmware", "marlin"]) == 0
    assert "certified" in capsys.readouterr().out
    piped = subprocess.run([sys.executable, "-m", "geomspline", "arcweld", "-", "-o", "-", "--tol", "0.02"],
                           input=source.read_bytes(), capture_output=True, check=True)
    assert piped.stdout == out.read_bytes() and b"certified" in piped.stderr
    check_welded(source.read_text(), out.read_text(), 0.02)


def test_interrupt_leaves_no_file(tmp_path, monkeypatch):
    """Ctrl-C in the middle of a file: neither the target nor a temporary file is left."""
    import geomspline.app.arcweld as command

    def interrupted(lines, *args, **kwargs):
        for number, line in enumerate(lines):
            if number == 100:
                raise KeyboardInterrupt
            yield line

    monkeypatch.setattr(command, "weld_gcode", interrupted)
    target = tmp_path / "out.gcode"
    assert main(["arcweld", str(DATA / "prusa-torus-m82.gcode"), "-o", str(target), "--tol", "0.02", "-q"]) == 2
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("tol, per_turn", [(0.01, 80), (0.003, 240)])
def test_helical_runs(tol, per_turn):
    """G1 moves with Z linear in the angle become helical G2/G3 with Z; the welded
    path stays within tol of the input's in 3D, both ways (at samples tol/8 apart:
    measured <= tol + tol/16), and ends on its vertices."""
    from scipy.spatial import cKDTree

    from gcode_paths import helix_program, moves_3d, samples_3d

    before = helix_program(moves_per_turn=per_turn)
    after, stats = welded(before, tol, firmware="linuxcnc")
    assert stats.arcs > 0 and stats.moves_out < stats.moves_in / 4 and stats.error <= tol
    assert all(" Z" in line for line in after.splitlines() if line.startswith(("G2", "G3")))
    a, b = moves_3d(before), moves_3d(after)
    assert a[0][0] == b[0][0] and a[-1][1] == b[-1][1]
    step = tol / 8
    pa, pb = samples_3d(a, step), samples_3d(b, step)
    assert max(cKDTree(pa).query(pb)[0].max(), cKDTree(pb).query(pa)[0].max()) <= tol + step / 2


def test_radius_limits():
    before = (DATA / "prusa-torus-m82.gcode").read_text()
    after, stats = welded(before, 0.02, min_radius=1.0, max_radius=4.0)
    check_welded(before, after, 0.02)
    radii = [np.hypot(*np.subtract(m[1], m[2])) for c in chains(after)[1] for m in c["moves"] if m[2] is not None]
    assert radii and 1.0 - 1e-3 <= min(radii) and max(radii) <= 4.0 + 1e-3  # limits, less one output unit


def test_moves_that_go_nowhere_stay_in_the_run():
    """A G1 repeated to where it is (FreeCAD's Adaptive writes them) neither ends the run
    nor is written when the run is welded; with E (an extrusion in place) it ends it."""
    circle = [f"G1 X{10 * np.cos(a):.4f} Y{10 * np.sin(a):.4f}\n" for a in np.linspace(0, np.pi, 60)[1:]]
    head, tail = ["G17 G21 G90 G91.1\n", "G0 X10 Y0\n", "F500\n"], ["M2\n"]
    repeated = [line for k, line in enumerate(circle) for line in [line] * (1 + (k % 3 == 0))]
    assert welded("".join(head + repeated + tail), 0.05)[0] == welded("".join(head + circle + tail), 0.05)[0]
    extruding = circle[:30] + [circle[29].rstrip("\n") + " E0.5\n"] + circle[30:]
    out = welded("".join(head + extruding + tail), 0.05)[0]
    assert circle[29].rstrip("\n") + " E0.5\n" in out
