# Quickstart targets. Each creates the local virtual environment .venv on first use
# and installs the project (editable) with what that target needs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SCENARIO ?= ch3_sim1_infinity

.PHONY: demo test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# The main job: the QGV twin tracks the thesis's infinity trajectory in MuJoCo physics
# (ch3_sim1_infinity, ideal sensors) and in the lab configuration (ch3_exp1_infinity:
# OptiTrack latency, noise and dropouts, radio delay and loss). Outputs land in runs/.
demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/twin run ch3_sim1_infinity ch3_exp1_infinity --out runs

test: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -q

bench: $(STAMP)
	MPLBACKEND=Agg $(BIN)/twin bench --out bench.json

clean:
	rm -rf runs renders bench.json
