# The README's two commands: `make app` and `make test`. Both set up .venv first.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python

.PHONY: setup app test lint bench demo

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	$(VENV)/bin/pip install -q -e ".[app,test,dask]"
	touch $@

setup: $(VENV)/.installed

# Until the web app lands this runs the embedded demo simulation.
app: setup
	$(PY) -m fibersim simulate --bending-stiffness 20 --orbit-constant inf --periods 2 --progress

demo: app

test: setup
	$(PY) -m pytest -q
	$(VENV)/bin/ruff check fibersim tests benchmarks

lint: setup
	$(VENV)/bin/ruff check fibersim tests benchmarks

bench: setup
	$(PY) -m fibersim bench --out bench-out
