# The commands CI runs (.ci/run calls the README's test command, which is `make test`).
# Run from a checkout with the package installed (`pip install ".[test]"`).

PYTHON ?= python3
RUST_LINT_FLAGS = -D warnings
# Test builds without debug info: the dependencies are built at opt-level 3 in the dev profile,
# and their debug info was about 30 % of the cold `cargo test` build (776 -> 554 CPU-s on the
# 2-core machine). Exported, so the cargo commands that the docs' code blocks run under pytest
# build with the same profile and reuse the test build instead of compiling again.
export CARGO_PROFILE_DEV_DEBUG = 0
# Python folders that exist in this checkout (ruff fails on a missing path).
PY_DIRS = $(wildcard python tests benchmarks examples tools)

.PHONY: test lint diary fmt rust-test py-test bench develop

test: lint rust-test py-test

lint: diary
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- $(RUST_LINT_FLAGS)
	$(PYTHON) -m ruff check $(PY_DIRS)
	$(PYTHON) -m ruff format --check $(PY_DIRS)

# Phrases that tell how the work was organised instead of what the product does (file:line).
diary:
	$(PYTHON) tools/check_diary.py

fmt:
	cargo fmt --all
	$(PYTHON) -m ruff format $(PY_DIRS)

# The default members (bo-core, fox-sim, rmp-sim; the bindings crate has no Rust tests). Their
# feature set is the one `cargo run --example NAME` (without -p) builds, so the docs' example
# runs under pytest find every crate fresh; `-p bo-core` alone would resolve other features.
rust-test:
	cargo test

# Two xdist workers (the CI machine has two cores); tests that build on each other share a
# worker (tests/conftest.py). A test that hangs fails after 15 minutes instead of blocking CI.
py-test:
	$(PYTHON) -m pytest -q -n 2 --dist loadgroup --timeout 900 --durations 25

# Editable development install (dev profile: dependencies optimized, our crates quick to rebuild).
develop:
	maturin develop

bench:
	cargo bench -p bo-core
	cargo bench -p fox-sim
