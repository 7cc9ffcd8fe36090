# Two commands for a fresh machine: `make demo` (install + the quick study + its report)
# and `make test` (install + the test suite, the plugins' included). Both create ./.venv
# on first use from the lock, requirements/lock.txt: every package pinned and hashed, the
# CPU build of PyTorch included; then adaptsamp and every package of plugins/ (editable).
PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
OUT ?= results/quick
LOCK := requirements/lock.txt
# Every plugin package: plugins/<name>/pyproject.toml.
PLUGINS := $(wildcard plugins/*/pyproject.toml)
# The default suite: both cores, the 15 slowest tests named at the end.
PYTEST_ARGS ?= -n auto --durations=15

.PHONY: install plugins demo paper test test-all lint bench lock clean

$(VENV)/.installed: pyproject.toml $(LOCK)
	@echo "make: creating $(VENV) with $(PYTHON); installing the locked environment ($(LOCK), about 2 minutes the first time)"
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --require-hashes --no-deps -r $(LOCK)
	@echo "make: installing adaptsamp (editable)"
	$(PIP) install -q --no-deps --no-build-isolation -e .
	touch $@

$(VENV)/.plugins: $(VENV)/.installed $(PLUGINS)
	@echo "make: installing the plugin packages of plugins/ (editable)"
	$(PIP) install -q --no-deps --no-build-isolation $(addprefix -e ,$(dir $(PLUGINS)))
	$(PIP) check
	touch $@

plugins: $(VENV)/.plugins

install: $(VENV)/.installed $(VENV)/.plugins

demo: install
	$(VENV)/bin/adaptsamp run configs/quick.yaml --out $(OUT)
	$(VENV)/bin/adaptsamp report $(OUT)

paper: install
	$(VENV)/bin/adaptsamp run configs/paper.yaml --out results/paper

test: install
	$(PY) -m pytest -q $(PYTEST_ARGS)

test-all: install
	$(PY) -m pytest -q -m "" $(PYTEST_ARGS)

lint: install
	$(VENV)/bin/ruff check adaptsamp tests benchmarks examples plugins
	$(VENV)/bin/ruff format --check adaptsamp tests benchmarks examples plugins
	$(VENV)/bin/mypy

bench: install
	$(PY) benchmarks/bench_engine.py

# Re-resolve the lock from pyproject.toml's ranges (newest releases that fit, CPU PyTorch
# as requirements/torch-cpu.txt pins it), with pip-tools in a throwaway environment.
lock:
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/pip install -q pip-tools
	.venv-lock/bin/pip-compile --generate-hashes --allow-unsafe --strip-extras \
		--extra dev --extra dask --constraint requirements/torch-cpu.txt \
		--no-emit-index-url --no-emit-find-links -q -o $(LOCK) pyproject.toml
	rm -rf .venv-lock

clean:
	rm -rf $(VENV) results
