# Two commands for a fresh machine: `make demo` (install + the quick study + its report)
# and `make test` (install + the test suite, the plugins' included). Both create ./.venv
# on first use; `install` also installs every package of plugins/ (editable).
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
OUT ?= results/quick
# The CPU build of PyTorch first, so the project's torch range installs nothing more.
TORCH_SPEC ?= torch==2.13.0
# Every plugin package: plugins/<name>/pyproject.toml.
PLUGINS := $(wildcard plugins/*/pyproject.toml)

.PHONY: install plugins demo paper test test-all lint bench clean

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q "$(TORCH_SPEC)"
	$(PIP) install -q -e ".[dev]"
	touch $@

$(VENV)/.plugins: $(VENV)/.installed $(PLUGINS)
	$(PIP) install -q $(addprefix -e ,$(dir $(PLUGINS)))
	touch $@

plugins: $(VENV)/.plugins

install: $(VENV)/.installed $(VENV)/.plugins

demo: install
	$(VENV)/bin/adaptsamp run configs/quick.yaml --out $(OUT)
	$(VENV)/bin/adaptsamp report $(OUT)

paper: install
	$(VENV)/bin/adaptsamp run configs/paper.yaml --out results/paper

test: install
	$(PY) -m pytest -q

test-all: install
	$(PY) -m pytest -q -m ""

lint: install
	$(VENV)/bin/ruff check adaptsamp tests benchmarks examples plugins
	$(VENV)/bin/ruff format --check adaptsamp tests benchmarks examples plugins
	$(VENV)/bin/mypy

bench: install
	$(PY) benchmarks/bench_engine.py

clean:
	rm -rf $(VENV) results
