"""Run every ``benchmarks/bench_*.py`` and print one table.

    python -m benchmarks [--only NAME]

Each module's ``run()`` returns rows ``{workload, ours_s, baseline_s, ratio, target}``
(further keys go to the details column).  A module that fails to import or run gets a row saying why; the others still run.
"""

import argparse
import importlib
import re
import sys
import time
import traceback
from pathlib import Path

COLUMNS = ("benchmark", "workload", "ours (s)", "baseline (s)", "ratio", "target", "met", "details")
KEYS = ("benchmark", "workload", "ours_s", "baseline_s", "ratio", "target", "met", "details")


def modules():
    """Names of the bench_*.py modules next to this file, sorted."""
    return sorted(p.stem for p in Path(__file__).resolve().parent.glob("bench_*.py"))


def _why(exc):
    """One line naming the exception and where it was raised."""
    frame = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    where = f" ({Path(frame.filename).name}:{frame.lineno})" if frame else ""
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}{where}"


def run_module(name, package="benchmarks"):
    """Rows of one benchmark module: its results, or one row with the failure."""
    short = name.removeprefix("bench_")
    try:
        module = importlib.import_module(f"{package}.{name}" if package else name)
    except Exception as exc:  # a broken module must not stop the others
        return [dict(benchmark=short, workload=f"import failed: {_why(exc)}")]
    try:
        rows = list(module.run())
    except Exception as exc:
        return [dict(benchmark=short, workload=f"run failed: {_why(exc)}")]
    if not rows:
        return [dict(benchmark=short, workload="run() returned no rows")]
    return [dict(row, benchmark=short) for row in rows]


def met(row):
    """"yes" / "no" for a target "<= Nx" (or ">= Nx"), "" for anything else."""
    found = re.fullmatch(r"\s*([<>]=?)\s*([0-9.]+)\s*x?\s*", str(row.get("target", "")))
    if not found or row.get("ratio") is None:
        return ""
    op, bound = found.group(1), float(found.group(2))
    ok = row["ratio"] <= bound if op.startswith("<") else row["ratio"] >= bound
    return "yes" if ok else "no"


def details(row):
    """Any further keys of a row as ``key=value`` (numbers to 3 digits)."""
    extra = [(k, v) for k, v in row.items() if k not in KEYS and v is not None]
    return ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in extra)


def _cell(row, key):
    if key == "met":
        return met(row)
    if key == "details":
        return details(row)
    value = row.get(key)
    if value is None:
        return ""
    if key in ("ours_s", "baseline_s"):
        return f"{value:.4g}"
    if key == "ratio":
        return f"{value:.2f}"
    return str(value)


def table(rows):
    """A markdown table of the rows."""
    cells = [COLUMNS] + [tuple(_cell(r, k) for k in KEYS) for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(COLUMNS))]
    lines = ["| " + " | ".join(c.ljust(w) for c, w in zip(cells[0], widths)) + " |",
             "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    lines += ["| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |" for r in cells[1:]]
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", metavar="NAME", action="append",
                        help="run only bench_NAME (repeatable), e.g. --only biarc")
    args = parser.parse_args(argv)
    names = modules()
    if args.only:
        wanted = {n.removeprefix("bench_") for n in args.only}
        unknown = wanted - {n.removeprefix("bench_") for n in names}
        if unknown:
            parser.error(f"no benchmark {sorted(unknown)[0]!r}; have {', '.join(n[6:] for n in names)}")
        names = [n for n in names if n.removeprefix("bench_") in wanted]
    start = time.perf_counter()
    rows = [row for name in names for row in run_module(name)]
    print(table(rows))
    print(f"\n{len(names)} modules, {time.perf_counter() - start:.0f} s (python -m benchmarks)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
