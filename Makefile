# The README's two commands: `make app` and `make test`. Both set up .venv first.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python

.PHONY: setup app test lint bench demo reproduce-docs

# Two stamps: the app needs only the core packages (viser and trimesh are core), the tests add
# the `test` and `dask` extras (pytest, ruff, import-linter, playwright, MDAnalysis, dask).
$(VENV)/.created:
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	touch $@

$(VENV)/.installed-app: pyproject.toml $(VENV)/.created
	$(VENV)/bin/pip install -q -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml $(VENV)/.installed-app
	$(VENV)/bin/pip install -q -e ".[test,dask]"
	touch $@

setup: $(VENV)/.installed-test

# The web app on http://127.0.0.1:8080 (embedded default: the paper's S-turn fiber).
app: $(VENV)/.installed-app
	$(PY) -m app

# A terminal demo without the browser.
demo: $(VENV)/.installed-app
	$(PY) -m fibersim simulate --bending-stiffness 20 --orbit-constant inf --periods 2 --progress

test: $(VENV)/.installed-test
	$(PY) -m pytest -q
	$(VENV)/bin/ruff check fibersim app tests benchmarks
	$(VENV)/bin/lint-imports

lint: $(VENV)/.installed-test
	$(VENV)/bin/ruff check fibersim app tests benchmarks
	$(VENV)/bin/lint-imports

bench: $(VENV)/.installed-app
	$(PY) -m fibersim bench --out bench-out

# The outputs docs/VALIDATION.md quotes (Markdown and CSV, not the trajectories), regenerated:
# every paper result and Table II in the equivalent C0 reading, about 40 min on 2 cores;
# tests/test_docs_numbers.py checks the quotes.
reproduce-docs: setup
	$(PY) -m fibersim reproduce all --out out/paper
	$(PY) -m fibersim reproduce table2 --c0-mapping equivalent --out out/paper-equivalent
	mkdir -p docs/reproduce
	cp out/paper/*.md out/paper/*.csv docs/reproduce/
	cp out/paper-equivalent/table2.md docs/reproduce/table2-equivalent.md
	cp out/paper-equivalent/table2.csv docs/reproduce/table2-equivalent.csv
