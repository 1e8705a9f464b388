# The two commands a newcomer needs: `make gripper` and `make test`.
#
# Interpreter: PYTHON if given (command line or environment), otherwise the first of
# PYTHON_CANDIDATES that runs and is Python 3.11 or newer. It is looked up only when a
# virtual environment has to be created, and only once per make run.
PYTHON_CANDIDATES := python3.13 python3.12 python3.11 python3
MIN_PYTHON        := 3.11
VERSION_OK        := import sys; sys.exit(sys.version_info < (3, 11))
ifeq ($(origin PYTHON),undefined)
PYTHON = $(eval PYTHON := $(shell for p in $(PYTHON_CANDIDATES); do \
  $$p -c '$(VERSION_OK)' >/dev/null 2>&1 && { echo $$p; break; }; done))$(PYTHON)
endif
# "python3.12 3.12.1, python3 3.10.13" for the error message when nothing fits.
PYTHONS_FOUND = $(or $(shell for p in $(PYTHON_CANDIDATES); do \
  v=$$($$p -c 'import platform; print(platform.python_version())' 2>/dev/null) && printf '%s %s, ' $$p $$v; \
  done | sed 's/, $$//'),none)

VENV  ?= .venv
BIN   := $(VENV)/bin
STAMP := $(VENV)/.installed
# Exact versions with hashes of every runtime, test and build dependency, for Python 3.11 to
# 3.13 alike; pyproject.toml keeps the ranges. Refresh with `make lock`.
LOCK  := requirements.lock
# Locked packages that PyPI publishes only as a source archive (pure Python, test-only); every
# other package is installed from wheels. Their hashes are in LOCK all the same.
SDIST_ONLY := urdf-parser-py
# The resolver that writes LOCK, installed into its own environment by `make lock` only.
UV_VERSION := 0.13.15
LOCKVENV   := .venv-lock

.PHONY: gripper test test-golden bench venv lock python clean

# Byte-compiled at install, in parallel: the installed packages minus their own test suites
# (never imported here; compiled on first import if ever), and cadgen's sources. pip compiles
# every file one after the other (19 s CPU, most of the install); this is 11 s on both cores.
# Python would compile the rest on import, and with PYTHONDONTWRITEBYTECODE set (as on CI) on
# every import of every process.
COMPILE_SKIP := /tests?/
# The environment: exactly the locked wheels (hashes checked, no source builds, no resolver),
# then cadgen itself without dependencies. Rebuilt whenever pyproject.toml or LOCK changes.
$(STAMP): pyproject.toml $(LOCK)
	@py='$(PYTHON)'; \
	if [ -z "$$py" ]; then \
	  echo "error: cadgen needs Python $(MIN_PYTHON) or newer; found: $(PYTHONS_FOUND) (install one, or set PYTHON=...)" >&2; exit 2; \
	fi; \
	if ! $$py -c '$(VERSION_OK)' >/dev/null 2>&1; then \
	  echo "error: PYTHON=$$py is $$($$py -c 'import platform; print(platform.python_version())' 2>/dev/null || echo 'not found or not runnable'); cadgen needs Python $(MIN_PYTHON) or newer" >&2; exit 2; \
	fi; \
	echo "creating $(VENV) with $$py ($$($$py -c 'import platform; print(platform.python_version())'))"; \
	rm -rf $(VENV) && $$py -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-compile --no-deps --only-binary :all: --no-binary $(SDIST_ONLY) --require-hashes -r $(LOCK)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-compile --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check --disable-pip-version-check
	$(BIN)/python -m compileall -q -j 0 -x '$(COMPILE_SKIP)' $$($(BIN)/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])') cadgen >/dev/null
	@touch $(STAMP)

venv: $(STAMP)

# Which interpreter a new environment would be created with.
python:
	@echo '$(PYTHON)'

gripper: $(STAMP)
	$(BIN)/cadgen gripper templates/default.toml --out out/gripper

# Both cores (pytest-xdist): each test file runs on one worker; the files that share the
# pipeline fixture (tests/conftest.py: first_run) are one group, so it is computed once, and so
# are the two that share velo-paper's written build (velo_written).
# A serial run: `make test TEST_ARGS=`.
TEST_ARGS ?= -n 2 --dist loadgroup
test: $(STAMP)
	$(BIN)/python -m pytest -q $(TEST_ARGS)

# The golden smoke test alone, e.g. `make test-golden PYTHON=python3.13 VENV=.venv-3.13`.
test-golden: $(STAMP)
	$(BIN)/python -m pytest -q tests/test_golden.py

# Every bench; those that read a finished output get make gripper's (run first; the cache makes
# a repeat quick), kinetic_eval_cost the stored kinetic result.
bench: gripper
	for b in bench/*.py; do \
	  case $$b in \
	    bench/asbuilt_check.py) args="out/gripper out/gripper/design.toml";; \
	    bench/envelop_check.py|bench/envelop_force_check.py|bench/pictures.py) args="out/gripper";; \
	    bench/kinetic_eval_cost.py) args="tests/data/kinetics-result.toml";; \
	    *) args="";; \
	  esac; \
	  echo "== $$b $$args"; $(BIN)/python $$b $$args || exit 1; \
	done

# Re-resolve LOCK from pyproject.toml's ranges (runtime, [test] and build-system requires) for
# every Python from 3.11 on, one version of each package for all of them. Versions already in
# LOCK are kept while they still fit; `make lock LOCK_ARGS=--upgrade` moves everything to the
# newest that fits (which may change designs: check tests/test_golden.py).
lock:
	@[ -x $(LOCKVENV)/bin/uv ] || { $(or $(PYTHON),python3) -m venv $(LOCKVENV) && \
	  $(LOCKVENV)/bin/python -m pip install --quiet --disable-pip-version-check uv==$(UV_VERSION); }
	$(LOCKVENV)/bin/python -c 'import tomllib; print("\n".join(tomllib.load(open("pyproject.toml", "rb"))["build-system"]["requires"]))' \
	  > $(LOCKVENV)/build-requires.in
	if [ -f $(LOCK) ]; then cp $(LOCK) $(LOCK).new; else rm -f $(LOCK).new; fi
	$(LOCKVENV)/bin/uv pip compile pyproject.toml $(LOCKVENV)/build-requires.in --extra test \
	  --universal --python-version $(MIN_PYTHON) --fork-strategy fewest --generate-hashes \
	  --no-header --quiet $(LOCK_ARGS) --output-file $(LOCK).new
	{ echo "# Exact versions and hashes for Python $(MIN_PYTHON)+ on every platform; written by 'make lock'"; \
	  echo "# (uv $(UV_VERSION): uv pip compile pyproject.toml <build-system requires> --extra test"; \
	  echo "#  --universal --python-version $(MIN_PYTHON) --fork-strategy fewest --generate-hashes)."; \
	  echo "# Do not edit by hand: change the ranges in pyproject.toml and run 'make lock'."; \
	  cat $(LOCK).new; } > $(LOCK) && rm $(LOCK).new

clean:
	rm -rf $(VENV) $(LOCKVENV) out .pytest_cache

# --- slicing (optional tool prusa-slicer): print time and filament of every part -------------
SLICE_TEMPLATE ?= templates/default.toml
.PHONY: slice
slice: $(STAMP)
	$(BIN)/cadgen build $(SLICE_TEMPLATE) --out out/slice --no-render --slice
# --- end of slicing ---------------------------------------------------------------------------
