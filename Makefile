# Three commands for a newcomer: `make run`, `make live` and `make test`. All create .venv on first use.
# make run SCENARIO=course_change_30   runs another scenario in lockstep; make run ARGS="--seed 3" passes flags to bringup;
# make live ARGS="--sea ss6" sails the cruise ship's whole bridge in real time until Ctrl-C; make live VESSEL=ore_carrier the other;
# make test ARGS="-k graph" passes flags to pytest; make test WORKERS=2 runs two workers.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
SCENARIO ?= cruise_bridge_ss5
VESSEL ?= cruise_ship
ARGS   ?=
WORKERS ?= 3

.PHONY: run live test install clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(PY) scripts/bringup.py --scenario $(SCENARIO) $(ARGS)

live: $(STAMP)
	$(PY) scripts/bringup.py --live --vessel $(VESSEL) $(ARGS)

# Three pytest workers on two cores: the graph tests mostly wait (discovery, wall-clock pacing), and the suite used two
# thirds of two cores with two workers (measured on one host: 188 s with two, 129 s with three; beside two busy loops,
# three passed in 179 s); --dist loadfile keeps each module (and its one graph session) on one worker.
# WORKERS=2 for fewer; ARGS="-n 0": serial.
test: $(STAMP)
	$(PY) -m pytest -n $(WORKERS) --dist loadfile $(ARGS)

clean:
	rm -rf $(VENV) logs .pytest_cache
