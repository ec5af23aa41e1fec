"""One job for FreeCAD's Python, shared by the benchmarks that compare with FreeCAD."""

import json
import os
import shutil
import subprocess
import tempfile


def run_in_freecad(script, job, timeout=600):
    """Run ``script`` under ``freecadcmd`` with ``job`` in the file named by
    GEOMSPLINE_BENCH_IN; returns what it wrote to GEOMSPLINE_BENCH_OUT (JSON), or None
    when freecadcmd is not installed."""
    exe = shutil.which("freecadcmd")
    if exe is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        src, job_in, job_out = (os.path.join(tmp, f) for f in ("bench.py", "in.json", "out.json"))
        with open(src, "w") as fh:
            fh.write(script)
        with open(job_in, "w") as fh:
            json.dump(job, fh)
        env = dict(os.environ, GEOMSPLINE_BENCH_IN=job_in, GEOMSPLINE_BENCH_OUT=job_out)
        subprocess.run([exe, src], env=env, check=True, capture_output=True, timeout=timeout)
        with open(job_out) as fh:
            return json.load(fh)
