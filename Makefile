# kiriskin: two entry points that work on a fresh machine with only python3.
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed
# a second venv with every declared minimum version (scripts/min_constraints.py)
MINVENV ?= .venv-min
MINSTAMP = $(MINVENV)/.installed
# the tests of the optional layers (maps, fab, sim I/O) that the minimum versions must pass
MINTESTS = tests/test_maps_store.py tests/test_maps_cli.py tests/test_fab_mesh.py tests/test_fab_cli.py \
           tests/test_fab_layout.py tests/test_sim_io.py tests/test_outputs.py

.PHONY: demo paper test test-min venv bench clean

# the test extra is BSD-only; CI also installs the GPL cholmod extra to exercise CHOLMOD
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	$(PY) -m pip install --quiet -e '.[cholmod]'
	touch $(STAMP)

$(MINSTAMP): pyproject.toml scripts/min_constraints.py
	$(PYTHON) -m venv $(MINVENV)
	$(PYTHON) scripts/min_constraints.py > $(MINVENV)/constraints.txt
	$(MINVENV)/bin/python -m pip install --quiet -c $(MINVENV)/constraints.txt -e '.[test]'
	touch $(MINSTAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/kiriskin demo --out out

# the paper's eight 5 x 4 tubes to 2 cm (Fig. 8) with their jaggedness; too long for the demo.
# Resumable: a tube whose CSV and JSON exist in out/paper is not run again.
paper: $(STAMP)
	$(VENV)/bin/kiriskin simulate --paper-tubes --refine --out out/paper

test: $(STAMP) test-min
	$(PY) -m pytest -q -n auto --dist loadfile --durations=25

# installs the declared minimum of every dependency and runs the optional layers' tests
test-min: $(MINSTAMP)
	$(MINVENV)/bin/python -m pytest -q -p no:cacheprovider $(MINTESTS)

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) $(MINVENV) out .pytest_cache .hypothesis
