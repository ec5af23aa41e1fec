"""One job for FreeCAD's Python, shared by the benchmarks that compare with FreeCAD."""

import json
import os
import shutil
import subprocess
import tempfile


def run_in_freecad(script, job, timeout=600, *, gui=False, workbench=False):
    """Run ``script`` under ``freecadcmd`` (``gui``: ``freecad`` under ``xvfb-run``) with
    ``job`` in the file named by GEOMSPLINE_BENCH_IN; returns what it wrote to
    GEOMSPLINE_BENCH_OUT (JSON), or None when that FreeCAD is not installed.  With
    ``workbench`` it runs in a scratch HOME where this checkout's workbench is installed
    (``geomspline.app.freecad_install``, as the tests do)."""
    names = ("freecad", "xvfb-run") if gui else ("freecadcmd",)
    exes = [shutil.which(n) for n in names]
    if None in exes:
        return None
    command = [exes[1], "-a", exes[0]] if gui else exes
    with tempfile.TemporaryDirectory() as tmp:
        src, job_in, job_out = (os.path.join(tmp, f) for f in ("bench.py", "in.json", "out.json"))
        with open(src, "w") as fh:
            fh.write(script)
        with open(job_in, "w") as fh:
            json.dump(job, fh)
        env = dict(os.environ, GEOMSPLINE_BENCH_IN=job_in, GEOMSPLINE_BENCH_OUT=job_out)
        if workbench:
            from geomspline.app.freecad_install import install

            env = {k: v for k, v in env.items()
                   if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV") and not k.startswith("XDG_")}
            env.update(HOME=os.path.join(tmp, "home"), QTWEBENGINE_CHROMIUM_FLAGS="--no-sandbox")
            saved = {k: os.environ.get(k) for k in ("HOME", "XDG_DATA_HOME")}
            os.environ["HOME"] = env["HOME"]
            os.environ.pop("XDG_DATA_HOME", None)
            try:
                install()
            finally:
                for k, v in saved.items():
                    if v is None:
                        os.environ.pop(k, None)
                    else:
                        os.environ[k] = v
        # (FreeCAD 1.0's GUI may crash in teardown after writing: its exit status is not checked)
        subprocess.run(command + [src], env=env, check=not gui, capture_output=True, timeout=timeout, cwd=tmp)
        with open(job_out) as fh:
            return json.load(fh)
