"""Write the example data used by ``geomspline demo`` into ``geomspline/examples/`` (run
once; the files are committed and shipped in the wheel).

    python examples/make_examples.py

* naca0012_noisy.csv : NACA 0012 section, chord 100 mm, trailing edge -> upper surface
  -> leading edge -> lower surface -> trailing edge, measured with normal noise
  (sigma 0.05 mm = 5e-4 chord) and rounded to 0.01 mm like a CMM export.
* terrain.xyz : 2000 scattered survey points x y z (m) of a smooth synthetic terrain
  (two hills, a valley and a slope) with 5 cm vertical noise.
* spring.json : a compression spring as a helix spline: curvature and torsion in s of a
  helix of mean radius R whose pitch ramps from closed end coils to open active coils.
* spring-variable.json : a compression spring as ``geomspline spring`` takes it: closed
  and ground ends, a progressive pitch given as a (u, pitch) table.
"""

import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent.parent / "geomspline" / "examples"
RNG = np.random.default_rng(20240608)


def naca00xx(thickness, n_per_side, chord=100.0):
    """Closed-form NACA 00xx surface points (blunt trailing edge), Selig order, spaced
    densely at the leading edge (x = 1 - cos beta)."""
    beta = np.linspace(0.0, np.pi / 2, n_per_side)
    x = 1 - np.cos(beta)
    y = 5 * thickness * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1015 * x**4)
    upper = np.column_stack([x, y])[::-1]
    lower = np.column_stack([x, -y])[1:]
    return chord * np.vstack([upper, lower])


def noisy_airfoil():
    p = naca00xx(0.12, 70)
    t = np.gradient(p, axis=0)
    normal = np.column_stack([-t[:, 1], t[:, 0]]) / np.linalg.norm(t, axis=1)[:, None]
    q = p + RNG.normal(0.0, 0.05, len(p))[:, None] * normal
    header = "x_mm,y_mm  # NACA 0012, chord 100 mm, measured (noise sigma 0.05 mm)"
    np.savetxt(HERE / "naca0012_noisy.csv", q, fmt="%.2f", delimiter=",", header=header, comments="")


def terrain_height(x, y):
    """Smooth synthetic terrain (m) on [0, 1000] x [0, 800]."""
    hill = 45 * np.exp(-((x - 350) ** 2 + (y - 470) ** 2) / (2 * 150**2))
    knoll = 25 * np.exp(-((x - 760) ** 2 + (y - 230) ** 2) / (2 * 95**2))
    valley = -12 * np.exp(-((y - 120 - 0.25 * x) ** 2) / (2 * 60**2))
    return 120 + 0.02 * x + hill + knoll + valley + 3 * np.sin(x / 170) * np.cos(y / 130)


def terrain():
    n = 2000
    x = RNG.uniform(0, 1000, n)
    y = RNG.uniform(0, 800, n)
    z = terrain_height(x, y) + RNG.normal(0.0, 0.05, n)
    np.savetxt(HERE / "terrain.xyz", np.column_stack([x, y, z]), fmt="%.3f",
               header="x y z (m): synthetic survey, 2000 points, 5 cm noise")


def spring():
    radius, p_end, p_active, turns = 10.0, 2.1, 6.0, 8
    turn = 2 * np.pi * radius
    length = round(turns * np.hypot(turn, p_active), 1)
    spec = {
        "description": "Compression spring: mean radius R, closed end coils (pitch p_end), "
                       "one-turn ramps, active coils (pitch p_active); helix curvature "
                       "R/(R^2+b^2), torsion b/(R^2+b^2), b = pitch/(2 pi). Lengths in mm.",
        "let": {
            "R": radius,
            "p_end": p_end,
            "p_active": p_active,
            "turn": round(turn, 3),
            "u": "clip((minimum(s, length - s) - turn) / turn, 0, 1)",
            "b": "(p_end + (p_active - p_end) * u * u * (3 - 2 * u)) / (2 * pi)",
        },
        "curvature": "R / (R**2 + b**2)",
        "torsion": "b / (R**2 + b**2)",
        "length": length,
        "segments": 20 * turns,
        "graded": True,
        "wire_radius": 0.9,
    }
    (HERE / "spring.json").write_text(json.dumps(spec, indent=2) + "\n")


def variable_spring():
    spec = {
        "description": "Compression spring with a progressive (variable) pitch: closed ends ground flat, the "
                       "active coils' pitch rising from the bottom to twice that at the top, scaled to the "
                       "free length. Lengths in mm.",
        "mean_diameter": 20.0,
        "wire_diameter": 2.0,
        "free_length": 60.0,
        "active_coils": 7,
        "ends": "closed_ground",
        "pitch": [[0, 1.0], [0.5, 1.3], [1, 2.0]],
    }
    (HERE / "spring-variable.json").write_text(json.dumps(spec, indent=2) + "\n")


if __name__ == "__main__":
    noisy_airfoil()
    terrain()
    spring()
    variable_spring()
