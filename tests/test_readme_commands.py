"""Every command and Python example in the README runs as written on the shipped examples."""

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.extras  # needs build123d, ezdxf and matplotlib

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")


def blocks(language):
    return re.findall(rf"```{language}\n(.*?)```", README, re.S)


COMMANDS = [shlex.split(line, comments=True) for block in blocks("sh") for line in block.splitlines()
            if line.startswith("geomspline ")]


def test_the_readme_has_commands():
    assert len(COMMANDS) >= 6 and any(c[1] == "surface" for c in COMMANDS)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A folder like the repository root: the examples, and nothing else."""
    pytest.importorskip("build123d")  # STEP output
    pytest.importorskip("ezdxf")
    pytest.importorskip("matplotlib")
    folder = tmp_path_factory.mktemp("readme")
    shutil.copytree(ROOT / "geomspline" / "examples", folder / "geomspline" / "examples")
    return folder


def run(args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True, env=env,
                          timeout=600)


def _python(code, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, env=env, timeout=600)


def outputs(args):
    return [args[i + 1] for i, a in enumerate(args[:-1]) if a in ("-o", "--output", "--plot", "--out")]


def test_every_readme_command_runs_as_written(workdir):
    """In README order (later commands read what earlier ones wrote), each exits 0 and
    writes the files it names."""
    for args in COMMANDS:
        done = run(args, workdir)
        assert done.returncode == 0, f"{shlex.join(args)}\n{done.stdout}{done.stderr}"
        for name in outputs(args):
            assert (workdir / name).exists() and (workdir / name).stat().st_size > 0, shlex.join(args)


def test_readme_python_examples_run(workdir):
    for code in blocks("python"):
        done = _python(code, workdir)
        assert done.returncode == 0, done.stderr


def test_the_readme_names_the_freecad_programs_as_debian_installs_them():
    """Debian's binaries are `freecad` and `freecadcmd` (issue 31, item 6): the README says
    so, and where FreeCAD is installed from Debian those are the programs on the PATH."""
    named = set(re.findall(r"`(freecad(?:cmd)?)` \((?:the GUI|headless)\)", README))
    assert named == {"freecad", "freecadcmd"}
    if shutil.which("freecadcmd") and shutil.which("dpkg") and subprocess.run(
            ["dpkg", "-s", "freecad"], capture_output=True).returncode == 0:
        assert all(shutil.which(name) for name in named)
