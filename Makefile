# dampath: the two set-up commands are `make demo` and `make test`.
# Each one creates .venv when it is missing and installs the package into it.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

EXTRAS := native,dev,cli,solvers,quadprog,viewer,service,plan

.PHONY: demo test test-fast lint format bench bench-plan images jobs clean

NATIVE_SOURCES := setup.py src/dampath/kernels/_native.pyx src/dampath/distances/_coal.pyx \
	src/dampath/distances/_coal_core.hpp

# The second install builds the compiled modules again in the environment itself, where
# the coal wheel just installed is found (the C++ narrow phase is built against it).
$(STAMP): pyproject.toml $(NATIVE_SOURCES)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[$(EXTRAS)]'
	$(BIN)/python -m pip install --quiet --no-build-isolation --no-deps -e .
	$(BIN)/python -c "import coal, dampath.distances._coal" 2>/dev/null \
	  || echo "warning: the C++ narrow phase was not built; distances go through Pinocchio"
	touch $(STAMP)

demo: $(STAMP)  # the paper's demonstration, then the planned job on the Westinghouse preset (make jobs)
	$(BIN)/dampath simulate configs/nozzle_dam.yaml --method both --animate --out results
	$(BIN)/dampath job configs/jobs/westinghouse_51/install.yaml --method both --animate --out results/install_dam
	$(BIN)/dampath job configs/jobs/westinghouse_51/remove.yaml --method both --animate --out results/remove_dam

jobs: $(STAMP)  # the shipped jobs, planned and verified from configs/plans/ (docs/plants.md)
	$(BIN)/dampath plan configs/plans/westinghouse_51.yaml --out configs/jobs/westinghouse_51
	@echo "the CE preset: no plan found for it yet (docs/plants.md, The CE preset has no job yet); its search may run for hours"
	-$(BIN)/dampath plan configs/plans/ce_2700.yaml --out configs/jobs/ce_2700

images: demo  # the README's pictures, from the demo's results
	mkdir -p docs/images
	cp results/frame.png results/clearance.png results/working_set.png docs/images/

# The suite runs on every core (pytest-xdist), each test file whole on one worker, so that a
# file's module fixtures are made once: CI's 2 cores take it in about half the time.
WORKERS ?= auto

test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(WORKERS) --dist loadfile

test-fast: $(STAMP)  # everything but the whole runs and the tests over 1.5 s (marked slow)
	$(BIN)/python -m pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[$(EXTRAS),bench]'
	$(BIN)/python -m pip install --quiet --no-build-isolation --no-deps -e .
	$(BIN)/dampath bench configs/nozzle_dam.yaml --out benchmarks/results --readme benchmarks/README.md
	$(BIN)/python benchmarks/bench_methods.py
	$(BIN)/python benchmarks/bench_breakdown.py
	$(BIN)/python benchmarks/bench_service.py

bench-plan: $(STAMP)  # dampath plan's phases per shipped plan (about 10 minutes each): benchmarks/results/plan_times/plan_times.json
	$(BIN)/python benchmarks/bench_plan.py

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache .ruff_cache
