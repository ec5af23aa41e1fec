"""A small G-code reader for the welder's tests, written apart from geomspline.weld:
the cutting paths of a program (G90, G91.1, XY plane) split at every line that is not a
G1/G2/G3 move, their E, and densely sampled points of each path (arcs as the spiral
LinuxCNC runs when the end radius differs from the start radius)."""

import re
from decimal import Decimal

import numpy as np

from geomspline import ArcSpline

WORD = re.compile(r"([A-Z])\s*([-+]?(?:\d+\.?\d*|\.\d+))")
MOVE = re.compile(r"^G0*([123])(?![\d.])\s*((?:[XYZEFIJ]\s*[-+]?(?:\d+\.?\d*|\.\d+)\s*)+)$")


def chains(text):
    """(barriers, chains): every line that is not an XY move with the position known,
    in order; and each maximal sequence of moves between them as a dict with ``start``
    (x, y), ``e0`` (absolute E before it, Decimal or None), ``relative`` (M83) and
    ``moves`` [(g, end, centre or None, E word as Decimal or None)]."""
    pos, e, relative = [None, None], None, False
    barriers, out, current = [], [], None
    for line in text.splitlines(keepends=True):
        code = line.split(";")[0].split("(")[0].strip()
        m = MOVE.match(code)
        words = {k: Decimal(v) for k, v in WORD.findall(m.group(2))} if m else {}
        if m and pos[0] is not None and pos[1] is not None and ("X" in words or "Y" in words):
            end = (float(words.get("X", pos[0])), float(words.get("Y", pos[1])))
            centre = None if m.group(1) == "1" else (pos[0] + float(words["I"]), pos[1] + float(words["J"]))
            if current is None:
                current = dict(start=tuple(pos), e0=e, relative=relative, moves=[])
                out.append(current)
            current["moves"].append((int(m.group(1)), end, centre, words.get("E")))
            pos = list(end)
            if "E" in words and not relative:
                e = words["E"]
            continue
        barriers.append(line)
        current = None
        relative = {"M83": True, "M82": False}.get(code, relative)
        words = {k: Decimal(v) for k, v in WORD.findall(code)}
        if re.match(r"^G0*[0-3](?![\d.])", code) or code.startswith("G92"):
            pos = [float(words["X"]) if "X" in words else pos[0], float(words["Y"]) if "Y" in words else pos[1]]
            if "E" in words and (code.startswith("G92") or not relative):
                e = words["E"]
        elif code.startswith("G28"):
            pos = [None, None]
    return barriers, out


def samples(start, moves, step):
    """Points along a chain, at most ``step`` apart on lines and arcs."""
    pts, pos = [np.asarray(start)], np.asarray(start)
    for g, end, centre, *_ in moves:
        end = np.asarray(end)
        if centre is None:
            n = max(1, int(np.ceil(np.hypot(*(end - pos)) / step)))
            pts.append(pos + np.linspace(0, 1, n + 1)[1:, None] * (end - pos))
        else:
            c = np.asarray(centre)
            a0, a1 = np.arctan2(*(pos - c)[::-1]), np.arctan2(*(end - c)[::-1])
            sweep = np.mod(a1 - a0, 2 * np.pi) if g == 3 else -np.mod(a0 - a1, 2 * np.pi)
            r0, r1 = np.hypot(*(pos - c)), np.hypot(*(end - c))
            n = max(2, int(np.ceil(abs(sweep) * max(r0, r1) / step)))
            t = np.linspace(0, 1, n + 1)[1:]
            rho, a = r0 + (r1 - r0) * t, a0 + sweep * t
            pts.append(c + rho[:, None] * np.c_[np.cos(a), np.sin(a)])
        pos = end
    return np.vstack(pts)


def polyline(points):
    """An ArcSpline of lines through points (repeated points dropped), for exact distances."""
    p = np.asarray(points, float)
    p = p[np.r_[True, np.any(np.diff(p, axis=0) != 0, axis=1)]]
    d = np.diff(p, axis=0)
    length = np.hypot(*d.T)
    return ArcSpline(p[:-1], d / length[:, None], np.zeros(len(d)), length, corners=range(1, len(d)))


def distance(a, b, step):
    """Largest distance between two chains' paths, both ways, at points ``step`` apart
    on each (each side's points to the other side sampled as a polyline)."""
    pa, pb = samples(a["start"], a["moves"], step), samples(b["start"], b["moves"], step)
    return max(polyline(pa).distance_to(pb).max(), polyline(pb).distance_to(pa).max())


def e_total(chain):
    """E extruded along a chain (Decimal): the last absolute E less the one before, or
    the sum of the relative ones."""
    values = [m[3] for m in chain["moves"] if m[3] is not None]
    if chain["relative"]:
        return sum(values, Decimal(0))
    return values[-1] - chain["e0"] if values else Decimal(0)


def cnc_program(names, *, scale=10.0, spacing=0.2, digits=4, crlf=False, expressions=True, modal=False):
    """A LinuxCNC G1 program cutting the drawings of ``tests/drawings.py`` (scaled to mm,
    side by side), with comments, a named parameter and expressions between the cuts;
    ``modal``: the cuts' moves without their G1 (the modal G1 of the plunge)."""
    from drawings import sample

    eol = "\r\n" if crlf else "\n"
    depth = "[#<depth>]" if expressions else "-1.5"
    lines = ["(G1 program from drawings)", "G17 G21 G90 G94 G91.1 G40 G49 G80"]
    lines += ["#<depth> = -1.5"] * expressions + ["F600"]
    for k, name in enumerate(names):
        p, closed, _, _ = sample(name, spacing=spacing / scale)
        p = (np.vstack([p, p[:1]]) if closed else p) * scale + [30.0 * k, 0.0]
        lines += [f"({name})", "G0 Z5", f"G0 X{p[0, 0]:.{digits}f} Y{p[0, 1]:.{digits}f}",
                  f"G1 Z{depth} F200", "F600"]
        lines += [f"{'' if modal else 'G1 '}X{x:.{digits}f} Y{y:.{digits}f}" for x, y in p[1:]]
    lines += ["G0 Z5", "M2"]
    return eol.join(lines) + eol


def helix_program(turns=3.0, radius=10.0, pitch=1.0, moves_per_turn=80, digits=4):
    """A LinuxCNC helical ramp in G1 moves: Z falls linearly with the angle, then a
    straight ramp out."""
    t = np.linspace(0, 2 * np.pi * turns, int(moves_per_turn * turns) + 1)
    pts = np.c_[radius * np.cos(t), radius * np.sin(t), -pitch * t / (2 * np.pi)]
    ramp = pts[-1] + np.linspace(0, 1, 21)[1:, None] * [8.0, 6.0, -0.5]
    lines = ["G17 G21 G90 G94 G91.1 G40", f"G0 X{radius:.{digits}f} Y0 Z0", "F600"]
    lines += [f"G1 X{x:.{digits}f} Y{y:.{digits}f} Z{z:.{digits}f}" for x, y, z in np.vstack([pts[1:], ramp])]
    return "\n".join(lines + ["G0 Z5", "M2"]) + "\n"


def samples_3d(moves, step):
    """Points at most ``step`` apart along 3D moves [(start, end, centre or None, ccw)]:
    lines, and helices whose Z is linear in the angle (the radius going linearly from
    the start's to the end's)."""
    out = []
    for start, end, centre, ccw in moves:
        start, end = np.asarray(start, float), np.asarray(end, float)
        if centre is None:
            n = max(1, int(np.ceil(np.linalg.norm(end - start) / step)))
            out.append(start + np.linspace(0, 1, n + 1)[:, None] * (end - start))
            continue
        c = np.asarray(centre, float)
        a0, a1 = np.arctan2(*(start[:2] - c)[::-1]), np.arctan2(*(end[:2] - c)[::-1])
        sweep = np.mod(a1 - a0, 2 * np.pi) if ccw else -np.mod(a0 - a1, 2 * np.pi)
        r0, r1 = np.hypot(*(start[:2] - c)), np.hypot(*(end[:2] - c))
        n = max(2, int(np.ceil(np.hypot(abs(sweep) * max(r0, r1), end[2] - start[2]) / step)))
        t = np.linspace(0, 1, n + 1)
        rho, a = r0 + (r1 - r0) * t, a0 + sweep * t
        out.append(np.c_[c + rho[:, None] * np.c_[np.cos(a), np.sin(a)], start[2] + (end[2] - start[2]) * t])
    return np.vstack(out)


def moves_3d(text):
    """The feed moves of a program in absolute XYZ with I/J (the form `helix_program`
    and the welder write): [(start, end, centre or None, ccw)]."""
    pos, out = None, []
    for line in text.splitlines():
        words = {k: float(v) for k, v in WORD.findall(line)}
        g = words.get("G")
        if g in (0, 1, 2, 3):
            end = [words.get(a, pos[i] if pos else 0.0) for i, a in enumerate("XYZ")]
            if g != 0 and pos is not None:
                centre = None if g == 1 else (pos[0] + words["I"], pos[1] + words["J"])
                out.append((pos, end, centre, g == 3))
            pos = end
    return out
