# The two commands of the README's quick start. Both install what is missing first.
.PHONY: setup demo test lint bench

VENV := .venv
CGSCALE := $(VENV)/bin/cgscale

setup:
	@bash scripts/setup.sh

demo: setup
	$(CGSCALE) run campaigns/smoke.yaml --out runs

test: setup
	$(VENV)/bin/python -m pytest -q
	$(VENV)/bin/ruff check cgscale tests bench docs

lint: setup
	$(VENV)/bin/ruff check cgscale tests bench docs

bench: setup
	$(VENV)/bin/python -m pip install -q -e ".[dev,bench]"
	$(VENV)/bin/python bench/bench_packing.py
	$(VENV)/bin/python bench/bench_parse.py
	$(VENV)/bin/python bench/bench_campaign.py
	$(VENV)/bin/python bench/bench_deck.py
