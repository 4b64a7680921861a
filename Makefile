# MUTE console: two commands do all set-up.
#   make run   - create the venv if needed, install, start the console on the default scenario
#   make test  - create the venv if needed, install, lint (ruff, mypy), run the test suite
#   make test-long - the cases left out of make test for time (marker "long": each over 40 s)
#   make fuzz  - the long robustness profile (hypothesis, random; MUTE_FUZZ_EXAMPLES per property, 400)
SHELL := /bin/sh
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
SCENARIO ?= scenarios/C1M2.yaml

.PHONY: run test test-long venv lint bench fuzz clean-venv

$(STAMP): pyproject.toml constraints.txt
	@PYTHON=$$(tools/find-python.sh) || exit 1; \
	if [ ! -x $(PY) ]; then echo "creating $(VENV) with $$PYTHON"; "$$PYTHON" -m venv $(VENV) || exit 1; fi
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[dev]'
	@touch $(STAMP)

venv: $(STAMP)

run: $(STAMP)
	$(VENV)/bin/mute serve --scenario $(SCENARIO)

test: $(STAMP)
	@tools/ensure-chromium.sh
	$(PY) -m ruff check .
	@tools/test-and-typecheck.sh $(PY) -m "not long"

test-long: $(STAMP)
	@tools/ensure-chromium.sh
	$(PY) -m pytest -q -m long

fuzz: $(STAMP)
	MUTE_FUZZ_PROFILE=fuzz MUTE_FUZZ_REPORT=$${MUTE_FUZZ_REPORT:-docs/results/robustness_fuzz.json} \
	  $(PY) -m pytest -q -s -p no:cacheprovider tests/cli/test_robust_properties.py tests/cli/test_robust_faults.py

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy

bench: $(STAMP)
	@for b in bench/*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean-venv:
	rm -rf $(VENV)
