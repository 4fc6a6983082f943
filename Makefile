# roughnav: every target creates .venv when missing and installs what it needs.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
OUT    ?= results

.PHONY: demo docs lint typecheck test test-long test-browser bench bench-gdal examples simulate fuzz clean

# The Python trees ruff checks and formats (configured in pyproject.toml); mypy reads its files there too.
LINT_PATHS := src tests benchmarks fuzz examples

# The venv's own pip (ensurepip's) installs everything here: no upgrade, which would cost a download and
# ~5 s on every fresh clone.
$(PY):
	$(PYTHON) -m venv $(VENV)

# One stamp per extras set; redone when pyproject.toml changes.
$(VENV)/.stamp-base: pyproject.toml | $(PY)
	$(PIP) install --quiet -e .
	touch $@

$(VENV)/.stamp-test: pyproject.toml | $(PY)
	$(PIP) install --quiet -e ".[test]"
	touch $@

$(VENV)/.stamp-browser: pyproject.toml | $(PY)
	$(PIP) install --quiet -e ".[test,browser]"
	touch $@

$(VENV)/.stamp-bench: pyproject.toml | $(PY)
	$(PIP) install --quiet -e ".[test,bench]"
	touch $@

demo: $(VENV)/.stamp-base
	$(VENV)/bin/roughnav demo --out $(OUT)

# Regenerate the key tables of docs/problem-format.md from the parameter metadata (a test checks them).
docs: $(VENV)/.stamp-base
	$(PY) -m roughnav.io.docgen

lint: $(VENV)/.stamp-test
	$(VENV)/bin/ruff check $(LINT_PATHS)
	$(VENV)/bin/ruff format --check $(LINT_PATHS)

typecheck: $(VENV)/.stamp-test
	$(VENV)/bin/mypy

# Test processes (pytest-xdist): one per CPU this process may use, at most 4 (each compiles the numba kernels
# it meets on a cold cache; the cache in __pycache__ is shared and safe across processes). TEST_JOBS=0: none.
TEST_JOBS ?= $(shell $(PYTHON) -c "import os; a = getattr(os, 'sched_getaffinity', None); print(min(len(a(0)) if a else os.cpu_count() or 1, 4))")

# Lint, format check and type check first, then the tests and the package's doctests.
test: lint typecheck
	$(PY) -m pytest -q -m "not slow" -n $(TEST_JOBS) --dist loadfile --doctest-modules src/roughnav tests

test-long: lint typecheck
	ROUGHNAV_LONG=1 $(PY) -m pytest -q --doctest-modules src/roughnav tests

# plan.html in a real browser: Debian's chromium (apt-get when missing: needs root), driven headless by
# playwright (the `browser` extra; it downloads no browser). Here a missing browser fails the test, not skips it.
test-browser: $(VENV)/.stamp-browser
	command -v chromium >/dev/null || (apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium)
	ROUGHNAV_BROWSER_REQUIRED=1 $(PY) -m pytest -q tests/test_viewer_browser.py

bench: $(VENV)/.stamp-bench
	$(PY) benchmarks/run.py

# GDAL's Python bindings, for the viewshed comparison in `make bench` and the cross-check test
# (optional: both skip without them). Needs root for apt-get.
bench-gdal: $(VENV)/.stamp-bench
	apt-get update && apt-get install -y libgdal-dev
	$(PIP) install --quiet wheel
	$(PIP) install --no-build-isolation "gdal==$$(gdal-config --version)"

EXAMPLES := two-landmarks real-terrain narrow-passage srtm-geotiff single-landmark line-of-sight

examples: $(VENV)/.stamp-base
	for e in $(EXAMPLES); do $(VENV)/bin/roughnav plan examples/$$e/problem.toml --out $(OUT)/$$e || exit 1; done

# The README's Monte Carlo tables: success rates and the calibration of the realized I(s) (printed;
# simulate.json, simulate_fans.png, simulate_error.png and simulate_calibration.png in each directory).
simulate: $(VENV)/.stamp-base
	$(VENV)/bin/roughnav simulate examples/two-landmarks/problem.toml --runs 200 --out $(OUT)/simulate/two-landmarks
	$(VENV)/bin/roughnav simulate examples/real-terrain/problem.toml --runs 200 --out $(OUT)/simulate/real-terrain

# Fuzz the problem and raster loaders (atheris when it installs, seeded byte mutations otherwise),
# then the command line (extreme values in every problem key, damaged plan.json for figures).
FUZZ_SECONDS ?= 600
fuzz: $(VENV)/.stamp-test
	$(PIP) install --quiet -e ".[test,fuzz]" || echo "atheris unavailable: fuzz/fuzz_loaders.py falls back to --engine random"
	$(PY) fuzz/fuzz_loaders.py --seconds $(FUZZ_SECONDS)
	$(PY) fuzz/fuzz_cli.py --seconds $(FUZZ_SECONDS)

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .hypothesis
