"""The Examples sections of the docstrings run: every module of the package, as doctests.

An example that needs an optional package which is not installed (ezdxf, OCP /
build123d, cadquery, matplotlib) is skipped, not counted as passing.
"""

import doctest
import importlib
import pkgutil

import pytest

import geomspline



def _has_examples(info):
    spec = info.module_finder.find_spec(info.name.rpartition(".")[2])
    return spec is not None and spec.origin and ">>> " in open(spec.origin, encoding="utf-8").read()


MODULES = sorted(m.name for m in pkgutil.walk_packages(geomspline.__path__, "geomspline.")
                 if m.name != "geomspline.__main__" and _has_examples(m))


class _Runner(doctest.DocTestRunner):
    """Records examples that fail for a missing optional package apart from real failures."""

    def __init__(self):
        super().__init__(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
        self.missing = []

    def report_unexpected_exception(self, out, test, example, exc_info):
        if issubclass(exc_info[0], ImportError):  # the rest of this docstring cannot run
            self.missing.append(f"{test.name}: {exc_info[1]}")
        super().report_unexpected_exception(out, test, example, exc_info)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    try:
        module = importlib.import_module(name)
    except ImportError as exc:  # a module that imports its optional package at the top
        pytest.skip(f"{name}: {exc}")
    tests = [t for t in doctest.DocTestFinder().find(module, name) if t.examples]
    assert tests, f"{name}: the examples in its source are not found in its docstrings"
    runner, failed = _Runner(), []
    for test in tests:
        report, before = [], len(runner.missing)
        result = runner.run(test, out=report.append)
        if result.failed and len(runner.missing) == before:
            failed.append("".join(report))
    assert not failed, "".join(failed)
    if runner.missing:
        pytest.skip("; ".join(runner.missing))
