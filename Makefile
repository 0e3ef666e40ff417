# `make test` and `make reports` each create .venv and install the project first.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: test reports campaigns bench browser bytecode clean

$(PY):
	$(PYTHON) -m venv $(VENV)

# Reinstall only when the project metadata changed (editable install: code edits need no reinstall).
# The packages' bytecode is compiled on every core, without their own test suites (pip compiles
# one file after another, tests included: 41 s -> 28 s for the whole install, measured); it is
# only a cache: a file it cannot compile is compiled when imported, as without it.
$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q --no-compile -e '.[test]'
	-$(PY) -m compileall -q -j 0 -x '/tests?/' $(VENV)/lib >/dev/null 2>&1
	touch $(STAMP)

# The browser test drives Debian's chromium (no browser download): install it where we can,
# otherwise say why the browser test will be skipped.
browser:
	@if command -v chromium >/dev/null 2>&1 || [ -n "$$WORKBENCH_CHROMIUM" ]; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "installing Debian's chromium for the browser test ..."; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) >/dev/null 2>&1 \
	    || echo "chromium could not be installed: the browser test will be skipped"; \
	else echo "no chromium and no root apt-get: the browser test will be skipped"; fi

# The project's bytecode, written once: where PYTHONDONTWRITEBYTECODE is set (as on this
# project's machines), every test worker and every subprocess would otherwise compile the
# workbench's ~60,000 lines again (measured: 48 s of the suite's CPU time, 3 min 24 s -> 2 min
# 52 s on a fresh clone). Only changed files are recompiled.
bytecode: $(STAMP)
	@$(PY) -m compileall -q -j 0 workbench cases tests

# one pytest worker per core (pytest-xdist), a test file's tests on one worker so that its
# module fixtures (the analysed cases) are computed once; the files sharing the session's case
# runs are one group (tests/conftest.py), so those runs are computed once too
test: $(STAMP) browser bytecode
	MPLBACKEND=Agg $(PY) -m pytest -n auto --dist loadgroup

reports: $(STAMP) browser bytecode
	MPLBACKEND=Agg $(VENV)/bin/workbench run all --out reports
	$(PY) -m workbench.report.readme_numbers reports --write
	$(PY) -m workbench.report.browser reports

# tolerance campaigns of the cases (Dask LocalCluster, one worker per core); resumable
campaigns: $(STAMP)
	$(VENV)/bin/workbench campaign electrodynamic_isolator --samples 10000 --resume --out reports/campaigns/electrodynamic_isolator
	$(VENV)/bin/workbench campaign servo_body_6dof --samples 2000 --resume --out reports/campaigns/servo_body_6dof
	$(VENV)/bin/workbench campaign mre_mount --evaluate closed_loop --samples 200 --resume --out reports/campaigns/mre_mount

bench: $(STAMP)
	$(PY) -m pip install -q -e '.[bench]'
	for b in benchmarks/*.py; do MPLBACKEND=Agg $(PY) $$b || exit 1; done

# the compiled-kernel cache of workbench.native (symbolic kernels, MSTMM kernels, multibody and MPC
# code; WORKBENCH_CACHE_DIR overrides the folder); `make clean` empties it
KERNEL_CACHE := $(or $(WORKBENCH_CACHE_DIR),$(or $(XDG_CACHE_HOME),$(HOME)/.cache)/workbench)/kernels

clean:
	rm -rf $(VENV) reports/*/ reports/index.html reports/screenshots
	rm -rf "$(KERNEL_CACHE)"
