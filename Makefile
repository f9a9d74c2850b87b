# From a fresh clone: `make demo` runs the main job, `make test` the test suite; each sets
# up (or reuses) the virtual environment first (scripts/install.sh).
VENV ?= .venv
BIN := $(VENV)/bin
export SDL_VIDEODRIVER ?= dummy
export MUJOCO_GL ?= egl

.PHONY: install demo test lint docs ci

install:
	scripts/install.sh $(VENV)

demo: install
	$(BIN)/tcl demo $(ARGS)

test: install
	$(BIN)/pytest -n 2 $(ARGS)

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

docs: install
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir "$$(mktemp -d)"

ci: lint test docs
