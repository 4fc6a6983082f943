# roughnav: every target creates .venv when missing and installs what it needs.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
OUT    ?= results

.PHONY: demo test test-long bench fuzz clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

# One stamp per extras set; redone when pyproject.toml changes.
$(VENV)/.stamp-base: pyproject.toml | $(PY)
	$(PIP) install --quiet -e .
	touch $@

$(VENV)/.stamp-test: pyproject.toml | $(PY)
	$(PIP) install --quiet -e ".[test]"
	touch $@

$(VENV)/.stamp-bench: pyproject.toml | $(PY)
	$(PIP) install --quiet -e ".[test,bench]"
	touch $@

demo: $(VENV)/.stamp-base
	$(VENV)/bin/roughnav demo --out $(OUT)

test: $(VENV)/.stamp-test
	$(PY) -m pytest -q -m "not slow"

test-long: $(VENV)/.stamp-test
	ROUGHNAV_LONG=1 $(PY) -m pytest -q

bench: $(VENV)/.stamp-bench
	$(PY) benchmarks/run.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .hypothesis
