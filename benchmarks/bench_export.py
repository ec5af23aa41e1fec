"""Writing large arc splines: DXF (target: 1e6 segments within 30 s) against ezdxf adding
the same LINE / ARC entities one by one and saving; G-code and SVG of 1e6 segments."""

import os
import tempfile

import numpy as np

from .timing import best_of

TARGET_S = 30.0


def _spline(segments):
    from geomspline import biarc_interpolate

    t = np.linspace(0.0, 2 * np.pi, segments // 2 + 1)[:-1]
    r = 40 + 5 * np.cos(9 * t)
    return biarc_interpolate(np.column_stack([r * np.cos(t), r * np.sin(t)]), closed=True)


def _ezdxf_one_by_one(table, path):
    """The baseline: the same rows through ezdxf's layout API and ``saveas``."""
    import ezdxf

    doc = ezdxf.new("R2010")
    msp = doc.modelspace()
    a0 = np.degrees(np.where(table.sweep > 0, table.start_angle, table.end_angle))
    a1 = a0 + np.degrees(np.abs(table.sweep))
    for is_arc, p0, p1, c, r, s0, s1 in zip(table.is_arc.tolist(), table.start.tolist(), table.end.tolist(),
                                            table.centre.tolist(), table.radius.tolist(), a0.tolist(), a1.tolist()):
        if is_arc:
            msp.add_arc(c, r, s0, s1)
        else:
            msp.add_line(p0, p1)
    doc.saveas(path)


def run():
    from geomspline.formats import write_dxf, write_gcode, write_svg

    rows = []
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "x")
        small = _spline(200_000)
        table = small.segments(max_sweep=2 * np.pi * (1 - 1e-9))
        ours = best_of(lambda: write_dxf(small, path + ".dxf"), repeat=1)
        base = best_of(lambda: _ezdxf_one_by_one(table, path + "b.dxf"), repeat=1)
        rows.append({"workload": f"write_dxf, {len(small):,} segments, vs ezdxf add_line/add_arc + saveas",
                     "ours_s": ours, "baseline_s": base, "ratio": ours / base, "target": "< 1x"})
        big = _spline(1_000_000)
        for name, write, ext in (("write_dxf", write_dxf, ".dxf"), ("write_gcode", write_gcode, ".nc"),
                                 ("write_svg", write_svg, ".svg")):
            options = {"feed": 1000.0} if ext == ".nc" else {}
            seconds = best_of(lambda: write(big, path + ext, **options), repeat=1)
            rows.append({"workload": f"{name}, {len(big):,} segments ({os.path.getsize(path + ext) / 1e6:.0f} MB)",
                         "ours_s": seconds, "baseline_s": TARGET_S, "ratio": seconds / TARGET_S,
                         "target": f"<= {TARGET_S:g} s" if ext == ".dxf" else "-"})
    return rows


if __name__ == "__main__":
    for row in run():
        print(f"{row['workload']}: ours {row['ours_s']:.2f} s, baseline {row['baseline_s']:.2f} s, "
              f"ratio {row['ratio']:.2f} (target {row['target']})")
