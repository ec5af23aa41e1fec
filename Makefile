# make demo  : set up .venv (when missing) and run the demo on the bundled examples
# make test  : set up .venv (when missing) and run the test suite
# make system-deps : (root) Debian packages for the FreeCAD tests: FreeCAD and Xvfb
VENV   ?= .venv
PYTHON ?= python3
PY      = $(VENV)/bin/python

.PHONY: demo test bench system-deps clean

$(VENV)/.installed: pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[all]'
	touch $@

demo: $(VENV)/.installed
	$(VENV)/bin/geomspline demo --out demo-output

test: $(VENV)/.installed
	$(PY) -m pytest -q

bench: $(VENV)/.installed
	$(PY) -m benchmarks

system-deps:
	apt-get update -q
	DEBIAN_FRONTEND=noninteractive apt-get install -y -q freecad-python3 freecad python3-numpy python3-scipy xvfb xauth

clean:
	rm -rf $(VENV) demo-output
