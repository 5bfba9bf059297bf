# The two commands (README): `make demo` runs the main job, `make test` runs every test tier.
# Both install what a fresh Debian 12 machine lacks first (scripts/setup.sh, idempotent).
SHELL := /bin/bash
OUT ?= out/demo
VENV_PY := .venv/bin/python

.PHONY: setup demo test test-core test-core-system test-fuzz test-interop test-app test-gui test-freecad1 bench clean

setup:
	@bash scripts/setup.sh

demo: setup
	$(VENV_PY) -m freecad_origami demo --out $(OUT)

test: setup
	@bash scripts/test.sh

test-core: setup
	$(VENV_PY) -m pytest tests/core -q

test-core-system: setup
	@bash scripts/test.sh core-system

test-fuzz: setup
	@bash scripts/test.sh fuzz

test-app: setup
	bash tests/app/run.sh

test-gui: setup
	bash tests/gui/run.sh

test-interop: setup
	$(VENV_PY) -m pytest tests/interop -q -p no:cacheprovider

# the app and GUI tiers in FreeCAD 1.0.0 (a Debian 13 chroot, built on first use; root)
test-freecad1:
	bash tests/freecad1/run.sh

bench: setup
	$(VENV_PY) benchmarks/run.py

clean:
	rm -rf out test-output .pytest_cache
