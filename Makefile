# make demo  : set up .venv (when missing) and run the demo on the bundled examples
# make test  : set up .venv (when missing) and run the test suite, then the algorithm
#              tests again on Debian's python3 when it has numpy, scipy and pytest
# make system-deps : (root) Debian packages for the FreeCAD tests: FreeCAD and Xvfb
# make test-system-python : the algorithm tests on Debian's python3 (numpy 1.24, scipy 1.10)
# make rs274 : fetch LinuxCNC's G-code interpreter from Debian (not installed) for the G-code tests
# make test-trixie / test-forky : (root) the FreeCAD tests (headless and GUI) and the algorithm
#              tests in a Debian trixie (FreeCAD 1.0) / forky (FreeCAD 1.1) root under $(ROOTS),
#              built first by `make root-trixie` / `make root-forky` (mmdebstrap, ~2 min each)
# make wheel-check : build the wheel, install it into a fresh venv, run `geomspline demo` and
#              `geomspline freecad-install` from another directory, load it in freecadcmd
VENV   ?= .venv
PYTHON ?= python3
PY      = $(VENV)/bin/python

ROOTS  ?= /var/tmp/geomspline-roots
SUITES  = trixie forky

.PHONY: demo test test-system-python bench system-deps rs274 clean wheel-check \
	$(addprefix root-,$(SUITES)) $(addprefix test-,$(SUITES))

$(VENV)/.installed: pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[all]'
	touch $@

demo: $(VENV)/.installed
	$(VENV)/bin/geomspline demo --out demo-output

test: $(VENV)/.installed
	$(PY) -m pytest -q
	@if /usr/bin/python3 -c "import numpy, scipy, pytest, hypothesis" 2>/dev/null; then \
		$(MAKE) --no-print-directory test-system-python; \
	else echo "skipped: algorithm tests on Debian's python3 (needs make system-deps)"; fi

# the algorithm layer on Debian's python3 with numpy 1.24 / scipy 1.10 (FreeCAD 0.20's Python):
# every test and docstring example marked core (conftest.py: all that are not extras/freecad)
test-system-python:
	PYTHONPATH=$(CURDIR) /usr/bin/python3 -m pytest -q -p no:cacheprovider -m core

# one root per Debian suite, outside the repository (about 2 GB each)
$(addprefix root-,$(SUITES)): root-%:
	.ci/freecad-root build $* $(ROOTS)/$*

$(addprefix test-,$(SUITES)): test-%: root-%
	GEOMSPLINE_ARTEFACTS=$${GEOMSPLINE_ARTEFACTS:+artefacts/$*} \
	.ci/freecad-root run $(ROOTS)/$* $(CURDIR) python3 -m pytest -q -p no:cacheprovider -m "core or freecad"

wheel-check:
	.ci/wheel-check

bench: $(VENV)/.installed
	$(PY) -m benchmarks

# unpacked into $(RS274_DIR); the tests find it there (tests/tools/fetch_rs274.sh)
RS274_DIR ?= $(HOME)/.cache/geomspline/rs274
rs274:
	GEOMSPLINE_RS274_DIR=$(RS274_DIR) sh tests/tools/fetch_rs274.sh

system-deps:
	apt-get update -q
	DEBIAN_FRONTEND=noninteractive apt-get install -y -q freecad-python3 freecad python3-numpy python3-scipy python3-pytest python3-hypothesis python3-threadpoolctl xvfb xauth mmdebstrap

clean:
	rm -rf $(VENV) demo-output
