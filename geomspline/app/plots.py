"""PNG figures for the command line: curves with curvature combs, curvature and
displacement plots, surfaces with their data, helix splines.

matplotlib is imported inside the functions and drawn with its Agg canvas (no pyplot,
no display needed).
"""

import numpy as np

from ..export import atomic_path
from ..fairing import fairness_text

__all__ = ["curve_figure", "surface_figure", "helix_figure"]


def _figure(size):
    """An Agg figure of ``size`` (w, h) inches, laid out by hand in inches (``_grid``,
    ``_axes``): a fixed layout draws once, where a constrained one measured every label
    first (most of a figure's time)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig


def _grid(fig, rows, *, left=0.85, right=0.2, bottom=0.55, top=0.75, gap=0.7):
    """``rows`` subplots in one column, with margins and gaps in inches."""
    w, h = fig.get_size_inches()
    cell = (h - top - bottom - (rows - 1) * gap) / rows
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h, hspace=gap / cell)
    return fig.subplots(rows, 1)


def _axes(fig, left, bottom, width, height, **kwargs):
    """Axes at a rectangle given in inches from the lower left corner."""
    w, h = fig.get_size_inches()
    return fig.add_axes((left / w, bottom / h, width / w, height / h), **kwargs)


def _save(fig, path):
    """Write the PNG whole or not at all."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path


_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")


def _power_of_ten(value, _pos=None):
    """A symlog tick label as plain text, 0 or +-10 with a superscript power: matplotlib's
    mathtext labels are parsed again for every figure (a sixth of a curve figure's time)."""
    if value == 0:
        return "0"
    power = int(np.round(np.log10(abs(value))))
    if not np.isclose(abs(value), 10.0**power):
        return f"{value:.3g}".replace("-", "\u2212")
    return ("\u2212" if value < 0 else "") + "10" + str(power).translate(_SUPERSCRIPT)


def _spline_samples(spline, per_segment=8, total=600):
    """Arc lengths inside every segment (never on a joint), in order."""
    n = max(per_segment, int(np.ceil(total / len(spline))))
    frac = (np.arange(n) + 0.5) / n
    return (spline.breaks[:-1, None] + frac[None, :] * spline.lengths[:, None]).ravel()


def _comb(ax, points, normals, k, extent, color):
    """Curvature comb: teeth of length proportional to k on the convex side, with their
    outline; the median tooth is 5% of the extent, none longer than 15%."""
    ref = np.median(np.abs(k[k != 0])) if np.any(k) else 1.0
    scale = 0.05 * extent / ref
    tips = points - np.clip(scale * k, -0.15 * extent, 0.15 * extent)[:, None] * normals
    teeth = np.stack([points, tips], axis=1)
    from matplotlib.collections import LineCollection

    ax.add_collection(LineCollection(teeth, colors=color, linewidths=0.5, alpha=0.6))
    ax.plot(tips[:, 0], tips[:, 1], color=color, lw=0.6, alpha=0.8)


def _arc_lengths(points):
    step = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(step)])


def curve_figure(path, before, spline, *, after=None, tol=None, closed=False, title="", fairing=None):
    """Write a PNG of a planar curve: points and spline with curvature combs, and curvature
    against arc length before and after.

    Parameters
    ----------
    path : str or os.PathLike
        The PNG to write.
    before : (n, 2) array_like
        The input points.
    spline : ArcSpline
        The result.
    after : (n, 2) array_like, optional, keyword-only
        The moved points (fairing); with ``tol`` a panel of each point's displacement
        against the tolerance is added.
    tol : float, optional, keyword-only
    closed : bool, keyword-only
    title : str, keyword-only
    fairing : FairingResult, optional, keyword-only
        Adds its fairness figures (curvature total variation and extrema, before ->
        after) to the curvature plot.

    Returns
    -------
    path

    Examples
    --------
    >>> import os, tempfile
    >>> from geomspline import biarc_interpolate
    >>> pts = [[0, 0], [10, 5], [20, 0], [30, -4]]
    >>> path = os.path.join(tempfile.mkdtemp(), "curve.png")
    >>> curve_figure(path, pts, biarc_interpolate(pts), title="biarc") == path
    True
    >>> open(path, "rb").read(8)[1:4]
    b'PNG'
    """
    before = np.asarray(before, float)
    rows = 4 if after is not None else 3
    fig = _figure((10, 2.6 * rows + 1))
    fig.suptitle(title)
    axes = _grid(fig, rows)
    extent = float(np.ptp(before, axis=0).max())

    from ..biarc import optimal_tangents
    from ..fairing import discrete_curvature

    t0 = optimal_tangents(before, closed=closed)
    k0 = discrete_curvature(before, t0, closed=closed)
    ax = axes[0]
    ax.set_title(f"input: {len(before)} points, comb of their discrete curvature (6.2.1)")
    ax.plot(before[:, 0], before[:, 1], ".-", color="0.35", ms=2.5, lw=0.6)
    _comb(ax, before, np.column_stack([-t0[:, 1], t0[:, 0]]), k0, extent, "tab:red")

    s = _spline_samples(spline)
    p, t, k1 = spline.evaluate(s), spline.tangent(s), spline.curvature(s)
    ax = axes[1]
    ax.set_title(f"result: {len(spline)} segments (lines and arcs), curvature comb")
    ax.plot(before[:, 0], before[:, 1], ".", color="0.6", ms=2)
    ax.plot(p[:, 0], p[:, 1], color="tab:blue", lw=1.0)
    _comb(ax, p, np.column_stack([-t[:, 1], t[:, 0]]), k1, extent, "tab:green")
    for ax in axes[:2]:
        ax.set_aspect("equal", adjustable="datalim")
        ax.autoscale_view()

    ax = axes[2]
    s0 = _arc_lengths(before)
    ax.plot(s0 * spline.total_length / s0[-1], k0, color="tab:red", lw=0.7, label="input points")
    ax.step(spline.breaks, np.append(spline.curvatures, spline.curvatures[-1]), where="post",
            color="tab:blue", lw=1.0, label="result spline")
    nonzero = np.abs(spline.curvatures[spline.curvatures != 0])
    ax.set_yscale("symlog", linthresh=float(np.median(nonzero)) if len(nonzero) else 1.0, linscale=3)
    ax.yaxis.set_major_formatter(_power_of_ten)
    ax.axhline(0.0, color="0.5", lw=0.5)
    ax.set_xlabel("arc length")
    ax.set_ylabel("curvature (symlog)")
    ax.legend(loc="upper right", fontsize=8)
    if fairing is not None:
        figure = fairness_text(fairing.curvature_tv_before, fairing.curvature_tv_after)
        ax.set_title(f"discrete curvature at the points: {figure}, extrema {fairing.extrema_before} -> "
                     f"{fairing.extrema_after}, inflections {fairing.inflections_before} -> "
                     f"{fairing.inflections_after}", fontsize=9)

    if after is not None:
        ax = axes[3]
        d = np.linalg.norm(np.asarray(after, float) - before, axis=1)
        ax.plot(d, ".-", color="tab:purple", ms=2.5, lw=0.6, label="displacement")
        if tol is not None:
            ax.axhline(tol, color="tab:red", ls="--", lw=1.0, label=f"tolerance {tol:g}")
        ax.set_xlabel("point index")
        ax.set_ylabel("|moved - input|")
        ax.set_ylim(0, max(d.max(), tol or 0) * 1.1 or 1.0)
        ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path)


def surface_figure(path, interpolator, bounds, xyz, *, shape=(121, 121), title=""):
    """Write a PNG of a surface z = F(x, y): a contour map over ``bounds`` with the data points,
    and a shaded 3D view.

    Parameters
    ----------
    path : str or os.PathLike
    interpolator : callable
        (q, 2) -> (q,).
    bounds : (xmin, xmax, ymin, ymax)
    xyz : (N, 3) array_like
        The data points, drawn on the map.
    shape : (ny, nx), keyword-only
        Sampling grid.
    title : str, keyword-only
    """
    import mpl_toolkits.mplot3d  # noqa: F401  (registers the 3d projection)
    from matplotlib.colors import LightSource

    xyz = np.asarray(xyz, float)
    x0, x1, y0, y1 = bounds
    gx, gy = np.meshgrid(np.linspace(x0, x1, shape[0]), np.linspace(y0, y1, shape[1]))
    z = np.asarray(interpolator(np.column_stack([gx.ravel(), gy.ravel()])), float).reshape(gx.shape)
    fig = _figure((13, 5.5))
    fig.suptitle(title)
    ax = _axes(fig, 0.45, 0.4, 5.6, 4.5)
    filled = ax.contourf(gx, gy, z, levels=20, cmap="terrain")
    ax.contour(gx, gy, z, levels=20, colors="k", linewidths=0.3)
    ax.scatter(xyz[:, 0], xyz[:, 1], s=1.5, c="k", alpha=0.5, label=f"{len(xyz)} data points")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    fig.colorbar(filled, cax=_axes(fig, 6.35, 0.4, 0.17, 4.5), label="z")
    ax = _axes(fig, 7.0, 0.15, 5.4, 4.9, projection="3d")
    rgb = LightSource(azdeg=315, altdeg=45).shade(z, cmap=_cmap("terrain"), vert_exag=2, blend_mode="soft")
    ax.add_collection3d(_surface_blocks(gx, gy, z, rgb))
    ax.auto_scale_xyz(gx, gy, z, had_data=False)
    ax.set_box_aspect((1, (y1 - y0) / (x1 - x0), 0.35))
    return _save(fig, path)


def _surface_blocks(gx, gy, z, colors, step=2):
    """Poly3DCollection of a gridded surface in blocks of ``step`` x ``step`` cells, each
    drawn as its boundary in the colour of its first node: what ``plot_surface`` draws with
    that stride, built with whole arrays instead of a Python loop and a colour
    conversion per block."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    ring = np.r_[np.zeros(step), np.arange(step), np.full(step, step), np.arange(step, 0, -1)]
    di, dj = ring.astype(int), np.roll(ring, -step).astype(int)  # its boundary, in plot_surface's order
    rows, cols = np.arange(0, gx.shape[0] - 1, step), np.arange(0, gx.shape[1] - 1, step)
    i = np.minimum(rows[:, None, None] + di, gx.shape[0] - 1)  # the last block may be narrower
    j = np.minimum(cols[None, :, None] + dj, gx.shape[1] - 1)
    i, j = np.broadcast_arrays(i, j)
    verts = np.stack([gx[i, j], gy[i, j], z[i, j]], axis=-1).reshape(-1, 4 * step, 3)
    face = colors[rows[:, None], cols[None, :]].reshape(-1, colors.shape[-1])
    return Poly3DCollection(verts, facecolors=face, linewidths=0, antialiased=False)


def _cmap(name):
    from matplotlib import colormaps

    return colormaps[name]


def helix_figure(path, helix, *, title=""):
    """Write a PNG of a HelixSpline: the curve in 3D (segments coloured alternately) and its
    piecewise-constant curvature and torsion against arc length.

    Parameters
    ----------
    path : str or os.PathLike
    helix : HelixSpline
    title : str, keyword-only
    """
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    fig = _figure((12, 5.5))
    fig.suptitle(title)
    ax = _axes(fig, 0.3, 0.4, 5.4, 4.6, projection="3d")
    b = helix.breaks
    s = b[:-1, None] + np.linspace(0.0, 1.0, 24)[None, :] * helix.lengths[:, None]
    p = helix.evaluate(s.ravel())
    colors = np.resize(["tab:blue", "tab:orange"], len(helix))  # segments alternately
    ax.add_collection3d(Line3DCollection(p.reshape(len(helix), 24, 3), colors=colors, linewidths=1.2))
    ax.auto_scale_xyz(p[:, 0], p[:, 1], p[:, 2], had_data=False)
    p = helix.evaluate(np.linspace(0, helix.total_length, 200))
    ax.set_box_aspect(tuple(np.maximum(np.ptp(p, axis=0), 1e-9 * np.ptp(p))))
    ax = _axes(fig, 6.6, 0.55, 5.2, 4.35)
    ax.step(b, np.append(helix.curvatures, helix.curvatures[-1]), where="post", label="curvature k")
    ax.step(b, np.append(helix.torsions, helix.torsions[-1]), where="post", label="torsion tau")
    ax.set_xlabel("arc length")
    ax.legend(fontsize=8)
    return _save(fig, path)
