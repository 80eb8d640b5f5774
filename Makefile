# The README's two commands: `make run` and `make test`. Both create .venv and install first.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
# DDS discovery multicasts on every interface: anything that may start a ROS context runs in a
# loopback-only network namespace, with discovery limited to localhost as well.
NETNS   := unshare -n sh -c
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: run test test-inner lint bench clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/gear-vib simulate --duration 1.0 --transient 0.2 --out out/default.npz

test: $(STAMP)
	$(NETNS) 'ip link set lo up && exec $(MAKE) --no-print-directory test-inner'

test-inner:
	$(BIN)/ruff check gear_vib_node tests bench
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check gear_vib_node tests bench

bench: $(STAMP)
	$(BIN)/python bench/bench_solver.py

clean:
	rm -rf $(VENV) out .pytest_cache
