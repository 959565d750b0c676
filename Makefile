# Two entry points, each sets itself up from nothing (Python 3.11 + network to PyPI).
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed

.PHONY: demo test lint venv urdf docs clean

$(STAMP): pyproject.toml setup.py src/control/core/fastpath/_kernels.cpp
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

## make demo: the main job: circle90 under adaptive control -> out/demo/ (table, plots, playback.html)
demo: $(STAMP)
	$(PY) tools/demo.py --out out/demo

## make test: ruff, the import-layer contracts, the type checker, then pytest (which also runs
## `mkdocs build --strict` and every code block of the README and the docs)
test: $(STAMP)
	$(PY) -m ruff check .
	$(VENV)/bin/lint-imports
	$(PY) -m mypy
	$(PY) -m pytest

## make urdf: regenerate the committed URDFs from the xacro sources
urdf: $(STAMP)
	$(PY) tools/generate_urdf.py --write-all

## make docs: regenerate the measured tables in docs/results/ and build the site into site/
docs: $(STAMP)
	$(PY) tools/update_docs.py
	$(PY) -m mkdocs build --strict

clean:
	rm -rf $(VENV) out .pytest_cache build *.egg-info src/*.egg-info
