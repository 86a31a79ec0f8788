# `make demo` and `make test` each bootstrap .venv on a fresh machine.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/cartonist generate 120x80x50 --seed 7 -o out/
	@echo "Demo files are in $(CURDIR)/out/"

test: $(STAMP)
	$(BIN)/python -m pytest -q cartonist tests README.md

bench: $(STAMP)
	$(BIN)/python benchmarks/synthesis_rate.py

clean:
	rm -rf $(VENV) out .pytest_cache .hypothesis
