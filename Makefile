# The README's two commands: `make run` and `make test`. Both create .venv and install first.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
# DDS discovery multicasts on every interface: anything that may start a ROS context runs in a
# loopback-only network namespace, with discovery limited to localhost as well.
NETNS   := unshare -n env ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST sh -c
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: run test test-inner lint bench soak samples reproduce faults crack-models bearings diagnostics \
	diagnostics-benchmark \
	bearing-diagnostics pod layouts clean

# numba's on-disk cache tracks each kernel's own file, not the compilation policy in
# jit.py: a policy change clears the cache
$(STAMP): pyproject.toml gear_vib_node/jit.py
	find gear_vib_node -name '*.nbi' -delete -o -name '*.nbc' -delete
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test,ros,mcap,plot,sweep,foxglove,export]"
	touch $(STAMP)

# ... and the cache is keyed on each kernel's own file, while a kernel carries the code of
# the kernels it calls and inlines (the solver's loop holds the whole right-hand side): an
# edit of any file with kernels clears the cache, so nothing runs stale code (every kernel
# then compiles afresh, 40-80 s)
KERNELS := $(shell grep -rl --include='*.py' '@kernel' gear_vib_node)
KSTAMP  := $(VENV)/.kernels
$(KSTAMP): $(STAMP) $(KERNELS)
	find gear_vib_node -name '*.nbi' -delete -o -name '*.nbc' -delete
	touch $(KSTAMP)

install: $(KSTAMP)

# The node, on the default preset, until Ctrl-C. Discovery stays on this host unless you
# say otherwise: make run ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
run: $(KSTAMP)
	$(BIN)/gear-vib run --set record.enabled=true --set record.path=recordings

# fixed start times: the same bytes on every run (but for the version in the metadata)
samples: $(KSTAMP)
	$(BIN)/gear-vib simulate --duration 0.25 --transient 0.3 --out recordings/healthy.mcap \
		--start-time 2026-12-01T08:00:00Z --quiet
	$(BIN)/gear-vib simulate --duration 0.25 --transient 0.3 --set surface.ra_um=0.6 \
		--out recordings/rough.mcap --start-time 2026-12-01T09:00:00Z --quiet
	$(BIN)/gear-vib simulate --duration 0.25 --transient 0.3 \
		--set mesh.stiffness_model=potential_energy --set fault.crack_depth_mm=1.5 \
		--out recordings/cracked.mcap --start-time 2026-12-01T10:00:00Z --quiet

test: $(KSTAMP)
	$(NETNS) 'ip link set lo up && exec $(MAKE) --no-print-directory test-inner'

# both cores: tests go to two workers one by one, except a group that shares a fixture
# (tests/test_install.py's venv), which stays on one worker
test-inner:
	$(BIN)/ruff check gear_vib_node tests bench
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup

lint: $(STAMP)
	$(BIN)/ruff check gear_vib_node tests bench

bench: $(KSTAMP)
	$(BIN)/python bench/bench_solver.py
	$(BIN)/python bench/bench_speed.py --windows 200 --duration 10
	$(BIN)/python bench/bench_accuracy.py --atol 1e-9 2e-9
	$(BIN)/python bench/bench_measurement.py
	$(NETNS) 'ip link set lo up && $(BIN)/python bench/bench_node.py && \
		$(BIN)/python bench/bench_recording.py && $(BIN)/python bench/bench_sweep.py && \
		exec $(BIN)/python bench/bench_cluster_start.py'

# an hour of the node at factor 1 while recording: memory, drift, overruns (not a test)
soak: $(KSTAMP)
	$(NETNS) 'ip link set lo up && exec $(BIN)/python bench/soak_node.py'

# every figure and number of docs/REPRODUCTION.md (resumable): the contact-line model into
# docs/figures, the potential-energy model into docs/figures/pe
reproduce: $(KSTAMP)
	$(NETNS) 'ip link set lo up && $(BIN)/python -m gear_vib_node.reproduce --out docs/figures \
		--set mesh.stiffness_model=contact_lines && exec $(BIN)/python -m \
		gear_vib_node.reproduce --out docs/figures/pe --set mesh.stiffness_model=potential_energy'
	$(BIN)/python -m gear_vib_node.reproduce --out docs/figures --doc docs/REPRODUCTION.md

# the figures and numbers of docs/FAULTS.md (about 15 s)
faults: $(KSTAMP)
	$(BIN)/python -m gear_vib_node.studies.faults --out docs/figures/faults --doc docs/FAULTS.md

# the root crack's three models side by side (docs/FAULTS.md; about a minute)
crack-models: $(KSTAMP)
	$(BIN)/python -m gear_vib_node.studies.crack_models --out docs/figures/faults --doc docs/FAULTS.md

# the figures of docs/BEARINGS.md (about 15 s)
bearings: $(KSTAMP)
	$(BIN)/python -m gear_vib_node.studies.bearings --out docs/figures/bearings

# docs/DIAGNOSTICS.md's crack sections: the benchmark (a dataset of healthy and cracked
# pinions, its indicators and a baseline classifier; about 2 minutes, the dataset in
# out/diagnostics, a LocalCluster on 127.0.0.1), then the probability of detection (`pod`,
# about 8 minutes)
diagnostics: diagnostics-benchmark pod

diagnostics-benchmark: $(KSTAMP)
	$(BIN)/python -m gear_vib_node.studies.diagnostics --data out/diagnostics \
		--out docs/figures/diagnostics --doc docs/DIAGNOSTICS.md

# docs/DIAGNOSTICS.md, Bearings and shafts: bearing defects and an unbalance at three
# speeds, the envelope indicators' separation and a baseline classifier (the dataset goes
# to out/bearing_diagnostics; a LocalCluster on 127.0.0.1)
bearing-diagnostics: $(KSTAMP)
	$(BIN)/python -m gear_vib_node.studies.bearing_diagnostics --data out/bearing_diagnostics \
		--out docs/figures/bearing_diagnostics --doc docs/DIAGNOSTICS.md

# docs/DIAGNOSTICS.md, Probability of detection: a50, a90 and a90/95 of FM4, NA4, the TSA
# residual's kurtosis and SER for each crack model (MIL-HDBK-1823A hit/miss; about 8
# minutes on 2 cores: 912 members; the dataset goes to out/pod), alone
pod: $(KSTAMP)
	$(BIN)/python -m gear_vib_node.studies.pod --data out/pod --out docs/figures/pod \
		--doc docs/DIAGNOSTICS.md

# layouts/: the Foxglove and PlotJuggler layouts, generated from msgs_doc
layouts: $(KSTAMP)
	$(BIN)/python -m gear_vib_node.viewing.layouts layouts

clean:
	rm -rf $(VENV) out .pytest_cache
	find gear_vib_node -name '*.nbi' -delete -o -name '*.nbc' -delete
