# dsh: every target documents itself; `make help` lists them.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
DEMO_ARGS ?=
STAMP := $(VENV)/.deps-stamp

.DEFAULT_GOAL := help

.PHONY: help  ## List the targets
help:
	@grep -E '^\.PHONY: [a-z-]+  ## ' $(MAKEFILE_LIST) | sed -E 's/^\.PHONY: ([a-z-]+)  ## (.*)/  \1\t\2/'

# The tools, and the cluster and plot extras: the sweep tests run a local Ray and draw a figure.
$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	$(PIP) install --quiet "maturin>=1.9.4,<2" "numpy>=2" "cyclonedds>=11" "rosbags>=0.10" "pytest>=8" "pytest-timeout>=2" "ruff>=0.6" "mypy>=1.10" "viser>=1.1" "mcap>=1.2" "pillow>=10" "playwright>=1.40"
	$(PIP) install --quiet "ray[tune]>=2.40" "matplotlib>=3.8"
	touch $(STAMP)

.PHONY: venv  ## Create the local virtual environment with the build and test tools
venv: $(STAMP)

.PHONY: build  ## Build dsh._core (release) into the virtual environment, editable
build: $(STAMP)
	rm -f python/dsh/_core*.so
	VIRTUAL_ENV=$(abspath $(VENV)) PATH=$(abspath $(VENV))/bin:$$PATH $(VENV)/bin/maturin develop --release --quiet

.PHONY: demo  ## Run the main job (pass options with DEMO_ARGS="...")
demo: build
	$(VENV)/bin/dsh demo $(DEMO_ARGS)

.PHONY: test-rust  ## Run the Rust test suites of the plain crates
test-rust:
	cargo test --workspace --exclude dsh-py

.PHONY: test-python  ## Run the Python test suite against the built module
test-python: build
	$(PY) -m pytest -q

.PHONY: test  ## Run every test: Rust crates, then Python
test: test-rust test-python

.PHONY: lint  ## cargo fmt --check, clippy with warnings as errors, ruff, mypy, stubtest (builds the module)
lint: $(STAMP)
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check python tests examples
	$(VENV)/bin/ruff format --check python tests examples
	$(VENV)/bin/mypy python/dsh
	$(MAKE) --no-print-directory stubtest

.PHONY: stubtest  ## Check python/dsh/_core.pyi against dsh._core (mypy's stubtest; builds it first)
stubtest: build
	$(PY) -m mypy.stubtest dsh._core

.PHONY: format  ## Format Rust and Python sources in place
format: $(STAMP)
	cargo fmt --all
	$(VENV)/bin/ruff format python tests examples

.PHONY: bench  ## Run the benchmarks (release build); prints figures beside their baselines
bench: build
	$(PIP) install --quiet py_trees
	$(VENV)/bin/dsh bench all

FUZZ_SECONDS ?= 60

.PHONY: fuzz  ## Fuzz dsh-proto's codecs with AFL++, FUZZ_SECONDS (60) per target; prints executions and coverage
fuzz:
	cargo test --quiet --manifest-path fuzz/Cargo.toml
	bash fuzz/run.sh $(FUZZ_SECONDS)
