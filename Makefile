# SkyGrip: `make demo` and `make test` do all set-up into .venv on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: demo test bench lint docs clean venv

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# torch first and pinned: a plain `torch` requirement may pull a multi-GB CUDA build.
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(PY) evaluate.py --env SkyGrip-Align-v0 --agent expert --episodes 5 --seed 0 \
		--json runs/demo/summary.json --plot runs/demo --video runs/demo

test: $(STAMP)
	$(PY) -m pytest -q -n 2 --timeout 900

bench: $(STAMP)
	$(PY) benchmarks/env_speed.py
	$(PY) benchmarks/mppi_speed.py

# the docs site: regenerate the generated pages, then build it (strict: a broken link fails) into site/
docs: $(STAMP)
	$(PY) scripts/make_docs.py
	$(PY) -m mkdocs build --strict

lint: $(STAMP)
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) runs build dist site *.egg-info
