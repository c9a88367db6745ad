# Quickstart targets. Each creates the local virtual environment .venv on first use and installs the
# project (editable) with what that target needs, every package at the version constraints.txt pins (the
# lock: `make lock` makes it anew from pyproject.toml at the newest releases).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
LOCK := constraints.txt
# the build backend comes from the lock too (installed first, then used without build isolation)
PIP_INSTALL := $(BIN)/python -m pip install --quiet --no-build-isolation -c $(LOCK)

.PHONY: demo test bench videos lock clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): pyproject.toml $(LOCK) | $(BIN)/python
	$(BIN)/python -m pip install --quiet -c $(LOCK) pip hatchling editables
	$(PIP_INSTALL) -e '.[test,docs]'
	touch $(STAMP)

# The main job: the QGV twin tracks the thesis's infinity trajectory in MuJoCo physics
# (ch3_sim1_infinity, ideal sensors) and in the lab configuration (ch3_exp1_infinity:
# OptiTrack latency, noise and dropouts, radio delay and loss). Outputs land in runs/.
demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/twin run ch3_sim1_infinity ch3_exp1_infinity --out runs

# Lint, format and type checks and the documentation site's strict build first (seconds), then the suite on
# every core.
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -n auto

bench: $(STAMP)
	$(PIP_INSTALL) -e '.[test,docs,bench]'
	MPLBACKEND=Agg $(BIN)/twin bench --out bench.json

# Every scenario of scenarios/ (twin list) run and filmed into renders/<id>/video.mp4 (1280x720, 30 fps),
# then the gallery renders/index.html. A failed run still gets its video and card; make exits 1 after.
videos: $(STAMP)
	MPLBACKEND=Agg $(BIN)/twin run $$($(BIN)/twin list | cut -d' ' -f1) --out renders --video; \
	status=$$?; $(BIN)/python -m twin.outputs.gallery renders && exit $$status

# The lock anew at the newest releases that pyproject.toml allows, every extra included; then `make test`.
lock: | $(BIN)/python
	$(BIN)/python -m pip install --quiet pip-tools
	$(BIN)/pip-compile --quiet --upgrade --all-extras --allow-unsafe --strip-extras \
		--no-emit-index-url --no-emit-find-links --no-emit-trusted-host -o $(LOCK) pyproject.toml

clean:
	rm -rf runs renders bench.json site sweeps real sim gap calibration.yaml take1.mcap my_infinity.yaml \
		scenario.schema.json
