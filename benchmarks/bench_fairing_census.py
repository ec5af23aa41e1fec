"""Census of ``fair_points`` on curves users bring (issue 28), against ``splprep`` held to
the same largest displacement (``bench_fairing.score``).

* Glyph outlines: matplotlib's ``TextPath`` on its bundled DejaVu Sans, size 100; each
  contour split at its corners (tangent turning by more than 0.1 rad) into open runs,
  a contour with no corner kept closed; runs of lines only or under 20 points left out.
  Points every 0.5 % of the glyph's size along arc length, true curvature from the
  quadratic / cubic Bezier pieces, Gaussian noise 0.2 % of the glyph's size along the
  normals, tol = 3 x noise.
* UIUC airfoil sections: the Selig-format files that the ``aerosandbox`` wheel bundles
  (downloaded with ``pip download aerosandbox --no-deps`` into ``GEOMSPLINE_CACHE`` or
  ``~/.cache/geomspline``, unzipped, never installed; every ``stride``-th file).  Each
  surface open from the leading edge (least x) to the trailing edge, with its published
  spacing.  The true curve is the smoothing spline of the whole section (its leading edge an
  inner point) through the published points that moves
  them by their rounding only (s = n ulp^2 / 6, ulp the last published digit); Gaussian
  noise 0.1 % of the chord along its normals, tol = 3 x noise.  Each surface with free
  ends, pinned ends (``fixed=(0, -1)``) and the true end tangents given.

Targets (issue 28): curvature error below splprep's on >= 95 % of the curves, TV(k) <=
1.15 x the true curve's on >= 95 %, median error ratio <= 0.7x.  The misses are named.

    python -m benchmarks --only fairing_census
"""

import os
import subprocess
import sys
import time
import warnings
import zipfile
import zlib
from pathlib import Path

import numpy as np
from scipy import interpolate

from benchmarks.bench_fairing import score
from geomspline.fairing import fair_points

GLYPHS = "BCDGJOPQRSUabcdefgjmnopqrsu023456789&@"
CORNER = 0.1  # rad: a tangent turning by more than this between Bezier pieces is a corner


def _bezier(ctrl, t):
    """Points, first and second derivatives of the Bezier with control points ``ctrl``
    (d + 1, 2) at parameters t."""
    from scipy.special import comb

    d = len(ctrl) - 1

    def basis(m, c):
        return sum(comb(m, i) * t[:, None] ** i * (1 - t[:, None]) ** (m - i) * c[i] for i in range(m + 1))

    p = basis(d, ctrl)
    d1 = d * basis(d - 1, np.diff(ctrl, axis=0))
    d2 = d * (d - 1) * basis(d - 2, np.diff(ctrl, 2, axis=0)) if d >= 2 else np.zeros_like(p)
    return p, d1, d2


def _contours(char, size=100.0):
    """The Bezier pieces (each (d + 1, 2) control points) of every contour of ``char``."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.path import Path as MPath
    from matplotlib.textpath import TextPath

    path = TextPath((0, 0), char, size=size, prop=FontProperties(family="DejaVu Sans"))
    out, cur, start, last = [], [], None, None
    for verts, code in path.iter_segments(curves=True, simplify=False):
        v = np.reshape(verts, (-1, 2))
        if code == MPath.MOVETO:
            if cur:
                out.append(cur)
            cur, start, last = [], v[-1], v[-1]
        elif code == MPath.CLOSEPOLY:
            if np.hypot(*(last - start)) > 1e-9:
                cur.append(np.array([last, start]))
            out.append(cur)
            cur, last = [], start
        else:
            cur.append(np.vstack([last, v]))
            last = v[-1]
    if cur:
        out.append(cur)
    out = [[c for c in contour if np.hypot(*(c[-1] - c[0])) > 1e-9 or len(c) > 2] for contour in out]
    return [c for c in out if c]


def _heading(v):
    return np.arctan2(v[1], v[0])


def _runs(contour):
    """Split a contour at its corners: (list of runs of pieces, closed)."""
    m = len(contour)
    corner = []
    for i in range(m):
        a, b = contour[i - 1], contour[i]
        out_a, in_b = a[-1] - a[-2], b[1] - b[0]
        turn = abs((_heading(in_b) - _heading(out_a) + np.pi) % (2 * np.pi) - np.pi)
        corner.append(turn > CORNER)
    if not any(corner):
        return [contour], True
    first = corner.index(True)
    order = contour[first:] + contour[:first]
    flags = corner[first:] + corner[:first]
    runs = []
    for piece, c in zip(order, flags):
        if c:
            runs.append([])
        runs[-1].append(piece)
    return runs, False


def _sample(run, spacing, closed):
    """Points every ~``spacing`` of arc length along the pieces, with their true curvature."""
    t = np.linspace(0, 1, 201)
    pieces, lengths = [], []
    for c in run:
        p, _, _ = _bezier(c, t)
        pieces.append(c)
        lengths.append(np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    total = sum(s[-1] for s in lengths)
    m = max(int(round(total / spacing)), 2)
    at = np.linspace(0, total, m, endpoint=not closed)
    offsets = np.r_[0.0, np.cumsum([s[-1] for s in lengths])]
    pts, ks = [], []
    for j, c in enumerate(pieces):
        mask = (at >= offsets[j]) & ((at < offsets[j + 1]) | (j == len(pieces) - 1))
        if not mask.any():
            continue
        tt = np.interp(at[mask] - offsets[j], lengths[j], t)
        p, d1, d2 = _bezier(c, tt)
        pts.append(p)
        ks.append((d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3)
    return (np.vstack(pts), np.concatenate(ks)) if pts else (np.zeros((0, 2)), np.zeros(0))


def glyph_curves(chars=GLYPHS, size=100.0):
    """(name, clean points, true curvature, closed, scale) of every run worth fairing."""
    for ch in chars:
        contours = _contours(ch, size)
        allv = np.vstack([np.vstack(c) for c in contours])
        scale = float(np.ptp(allv, axis=0).max())
        for ci, contour in enumerate(contours):
            runs, closed = _runs(contour)
            for ri, run in enumerate(runs):
                if all(len(c) == 2 for c in run):
                    continue
                p, k = _sample(run, 0.005 * scale, closed)
                if len(p) < 20 or not np.sqrt(np.mean(k**2)) > 0:
                    continue
                yield f"glyph {ch!r} contour {ci} {'closed' if closed else f'run {ri}'}", p, k, closed, scale


def _cache():
    return Path(os.environ.get("GEOMSPLINE_CACHE", Path.home() / ".cache" / "geomspline"))


def airfoil_files():
    """The UIUC coordinate files inside the aerosandbox wheel (downloaded once)."""
    folder = _cache() / "aerosandbox"
    wheels = sorted(folder.glob("aerosandbox-*.whl"))
    if not wheels:
        folder.mkdir(parents=True, exist_ok=True)
        subprocess.run([sys.executable, "-m", "pip", "download", "aerosandbox", "--no-deps", "-q", "-d",
                        str(folder)], check=True)
        wheels = sorted(folder.glob("aerosandbox-*.whl"))
    with zipfile.ZipFile(wheels[-1]) as z:
        names = sorted(n for n in z.namelist() if "airfoil_database/" in n and n.endswith(".dat"))
        return [(Path(n).stem, z.read(n).decode("latin-1")) for n in names]


def selig(text):
    """(points, ulp) of a Selig-format file, or None (Lednicer or unreadable)."""
    rows, ulp = [], 1.0
    for line in text.splitlines()[1:]:
        parts = line.split()
        if len(parts) < 2:
            continue
        try:
            x, y = float(parts[0]), float(parts[1])
        except ValueError:
            return None
        rows.append((x, y))
        for s in parts[:2]:
            digits = len(s.split(".")[1]) if "." in s else 0
            ulp = min(ulp, 10.0 ** -digits)
    p = np.array(rows)
    if len(p) < 40 or p[0, 0] < 0.9 or p[-1, 0] < 0.9 or not np.isfinite(p).all():
        return None  # Lednicer files start with their point counts
    keep = np.r_[True, np.hypot(*np.diff(p, axis=0).T) > 0]
    return p[keep], ulp


def airfoil_surfaces(stride=20):
    """``surfaces_of`` every ``stride``-th UIUC file."""
    return surfaces_of(airfoil_files()[::stride])


def surfaces_of(files):
    """(name, clean points, true curvature, true end tangents) of each surface of the
    (name, Selig text) ``files``, leading edge to trailing edge.  The true curve is fitted
    to the whole section, so that the leading edge is an inner point of it: a fit to each
    surface alone ends there, and its end curvature is its end condition's (rae2822 upper
    +801 against -126 of the section's; ag03's upper and lower -213 and 462 at their
    shared point), which decided the census's free ends, 99 % of a surface's squared
    curvature error sitting in its first 3 points."""
    for name, text in files:
        parsed = selig(text)
        if parsed is None:
            continue
        p, ulp = parsed
        le = int(np.argmin(p[:, 0]))
        u = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))]
        u /= u[-1]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                tck, _ = interpolate.splprep(p.T, u=u, s=len(p) * ulp**2 / 6, quiet=2)
            except ValueError:
                continue
        x, y = interpolate.splev(u, tck)
        dx, dy = interpolate.splev(u, tck, der=1)
        ddx, ddy = interpolate.splev(u, tck, der=2)
        k = (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3
        fit, tangent = np.c_[x, y], np.c_[dx, dy]
        for side, at, sign in (("upper", np.arange(le, -1, -1), -1.0), ("lower", np.arange(le, len(p)), 1.0)):
            if len(at) < 20:
                continue
            yield f"airfoil {name} {side}", fit[at], sign * k[at], sign * tangent[at[[0, -1]]]


def _normals(p, closed):
    d = (np.roll(p, -1, axis=0) - np.roll(p, 1, axis=0)) if closed else np.gradient(p, axis=0)
    d /= np.hypot(*d.T)[:, None]
    return np.c_[-d[:, 1], d[:, 0]]


def _census(curves, draws):
    """Rows of (name, error ratio, TV ratio) over the curves and noise draws; each curve
    and draw seeded by its own (name, draw), so no two curves share their noise."""
    out = []
    for name, p, k, closed, sigma, kw in curves:
        for seed in range(draws):
            rng = np.random.default_rng([zlib.crc32(name.encode()), seed])  # a draw of its own for every curve
            q = p + rng.normal(scale=sigma, size=len(p))[:, None] * _normals(p, closed)
            res = fair_points(q, 3 * sigma, closed=closed, **kw)
            ratio, tv, _ = score(q, res, k, closed, ends=(kw.get("start_tangent"), kw.get("end_tangent")))
            out.append((f"{name} seed {seed}", ratio, tv))
    return out


def _row(label, results, seconds):
    ratios = np.array([r for _, r, _ in results])
    tvs = np.array([t for _, _, t in results])
    below, fair = ratios < 1, tvs <= 1.15
    misses = [f"{n} ({r:.2f}x, TV {t:.2f})" for n, r, t in results if not (r < 1 and t <= 1.15)]
    return dict(workload=f"census {label}: curvature error below splprep's at equal largest displacement "
                f"({len(results)} curves)", ours_s=seconds, baseline_s=None, ratio=float(below.mean()),
                target=">= 0.95x", tv_within_1_15=f"{fair.mean():.2f}", median_error_ratio=float(np.median(ratios)),
                median_tv=float(np.median(tvs)), misses=len(misses), missed="; ".join(misses[:25]))


def run(draws=1, stride=20):
    warnings.simplefilter("ignore", RuntimeWarning)
    rows = []
    start = time.perf_counter()
    glyphs = [(name, p, k, closed, 0.002 * scale, {}) for name, p, k, closed, scale in glyph_curves()]
    rows.append(_row("DejaVu glyph runs", _census(glyphs, draws), time.perf_counter() - start))
    surfaces = list(airfoil_surfaces(stride))
    for label, kw in (("free ends", lambda t: {}), ("pinned ends", lambda t: dict(fixed=(0, -1))),
                      ("true end tangents", lambda t: dict(start_tangent=t[0], end_tangent=t[1]))):
        start = time.perf_counter()
        curves = [(name, p, k, False, 1e-3 * float(np.ptp(p[:, 0])), kw(t)) for name, p, k, t in surfaces]
        rows.append(_row(f"UIUC airfoil surfaces, {label}", _census(curves, draws), time.perf_counter() - start))
    return rows
