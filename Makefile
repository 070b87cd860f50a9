# deepsea-gym: build, test and demo. Needs only python3 (3.10+, with pip and venv) and cargo.
#   make venv    .venv with pip and maturin (redone only when pyproject.toml changes)
#   make build   build the Rust extension (release) and install the package editable, with its test, views,
#                ray, docs and sb3 extras (numpy, matplotlib, pytest, plotly, RLlib, MkDocs, ...)
#   make test    build (and Debian's Chromium for the replay page's test), then the lint, the Rust tests and the
#                Python tests on two workers (pytest-xdist, a file to a worker), among them the quick validation report
#                (tests/test_validate.py runs `deepsea validate --quick`: fails if any row leaves its tolerance)
#   make lint    cargo fmt --check, cargo clippy (every target, warnings are errors) and ruff
#   make test-quick  build, then the Rust unit tests and the Python tests not marked slow (under a minute warm)
#   make fuzz    build, then the fuzz groups (tests/test_fuzz.py) with today's seed and 5 times the cases
#   make demo    build, then run every configs/scenarios/*.toml with plots into out/
#   make docs    build, then the docs' generated tables (docs/gen_tables.py) and the site into site/
#   make bench   build, then the miner, pipeline, coupled-system and training benchmarks, and the hot functions
#                one by one (criterion, rust_core/benches/hot.rs; quick mode)
#   make clean   remove .venv, out/, cargo's target/ and the built extension

PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.deps-stamp

.PHONY: venv build browser lint test test-quick fuzz demo docs bench clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --upgrade pip
	$(VPY) -m pip install "maturin>=1.8,<2"
	touch $@

# What the extension is built from: a change to any of these rebuilds it (rust_core/build.rs embeds the
# configs). The Python packages are installed editable, so their edits need no build. maturin also
# installs the package's and the extras' dependencies.
EXT_INPUTS := $(shell find rust_core/src rust_core/build.rs py_env/src configs -type f) \
	Cargo.toml Cargo.lock rust_core/Cargo.toml py_env/Cargo.toml pyproject.toml training/pyproject.toml
EXT_STAMP := $(VENV)/.ext-stamp

build: $(EXT_STAMP)

$(EXT_STAMP): $(STAMP) $(EXT_INPUTS)
	VIRTUAL_ENV=$(CURDIR)/$(VENV) $(VENV)/bin/maturin develop --release --extras test,views,ray,docs,sb3
	$(VPY) -m pip install --quiet -e training
	touch $@

# The replay page's test opens it in a real headless browser: Debian's Chromium, installed once.
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium || \
	  ($(SUDO) apt-get update -q && $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium)

# Format and lint first: they answer in seconds (clippy's first build in a minute or two) and fail before the
# long tests. The lints' allowances and their reasons are in Cargo.toml and pyproject.toml.
lint: build
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check .

test: build browser lint
	cargo test --release -p deepsea_core
	DEEPSEA_REQUIRE_BROWSER=1 $(VPY) -m pytest -q -n 2 --dist loadfile

# The everyday loop: the Rust unit tests and the Python tests not marked slow (pyproject.toml's markers).
test-quick: build
	cargo test --release -p deepsea_core --lib
	$(VPY) -m pytest -q -m "not slow"

fuzz: build
	DEEPSEA_FUZZ_SEED=$$(date -u +%Y%m%d) DEEPSEA_FUZZ_SCALE=5 $(VPY) -m pytest -q tests/test_fuzz.py

demo: build
	$(VENV)/bin/deepsea demo --out out

docs: build
	$(VPY) docs/gen_tables.py
	$(VENV)/bin/mkdocs build --strict

bench: build
	$(VENV)/bin/deepsea bench miner
	$(VENV)/bin/deepsea bench pipe
	$(VENV)/bin/deepsea bench system
	$(VENV)/bin/deepsea bench train
	cargo bench -p deepsea_core --bench hot -- --quick

clean:
	rm -rf $(VENV) out site .pytest_cache
	cargo clean
	find py_env/python -name '*.so' -delete
	find py_env tests -name __pycache__ -type d -prune -exec rm -rf {} +
