# The two commands of the README's quick start. Both install what is missing first.
.PHONY: setup demo test test-fast lint bench

VENV := .venv
CGSCALE := $(VENV)/bin/cgscale
# pytest-xdist workers of make test and make test-fast (the suite is timed on 2 cores);
# --dist loadgroup keeps each xdist_group (the Slurm tests, see tests/conftest.py) on one worker
TEST_WORKERS ?= 2
PYTEST := $(VENV)/bin/python -m pytest -q -n $(TEST_WORKERS) --dist loadgroup

setup:
	@bash scripts/setup.sh

demo: setup
	$(CGSCALE) run campaigns/smoke.yaml --out runs

test: setup
	$(PYTEST)
	$(VENV)/bin/ruff check cgscale tests bench docs

# the edit loop, under a minute: no test that runs LIGGGHTS or Slurm, nor the other slow ones
# (the README examples, the study scripts of docs/results; markers in pyproject.toml)
test-fast: setup
	$(PYTEST) -m "not liggghts and not slurm and not slow"
	$(VENV)/bin/ruff check cgscale tests bench docs

lint: setup
	$(VENV)/bin/ruff check cgscale tests bench docs

bench: setup
	$(VENV)/bin/python -m pip install -q -e ".[dev,bench]"
	$(VENV)/bin/python bench/bench_packing.py
	$(VENV)/bin/python bench/bench_parse.py
	$(VENV)/bin/python bench/bench_campaign.py
	$(VENV)/bin/python bench/bench_deck.py
