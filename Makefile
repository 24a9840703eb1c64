# Two commands do all set-up: `make reproduce` (full reproduction) and `make test`.
# Both create .venv from the pinned requirements.txt (and the tests' requirements-test.txt)
# when it is missing or outdated.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
JOBS ?= 2
# profiles/default (cores, rerun-incomplete) is found by Snakemake itself, as for a bare run.
SNAKEMAKE := $(BIN)/snakemake -j$(JOBS)

.PHONY: venv reproduce run check-config test test-fast lint docs bench bench-membrane bench-pyvisco clean

$(STAMP): requirements.txt requirements-test.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -r requirements.txt
	$(BIN)/python -m pip install -q -r requirements-test.txt
	$(BIN)/python -m pip install -q --no-deps -e .
	touch $(STAMP)

venv: $(STAMP)

reproduce: $(STAMP)
	$(SNAKEMAKE)
	$(SNAKEMAKE) --report reports/snakemake-report.html

# Own data: `make run CONFIG=my.yaml`. Snakemake parses --configfile before the Snakefile
# runs and names no line for a YAML error; the package's reader checks the file first.
check-config: $(STAMP)
	@test -n "$(CONFIG)" || { echo "InputError: give the config file, CONFIG=my.yaml"; exit 2; }
	$(BIN)/python -m smpvisco.core.config_file $(CONFIG)

run: check-config
	$(SNAKEMAKE) --configfile $(CONFIG)

# One BLAS thread per test process, as the Snakefile sets for every job: the tests that
# compare in-memory results with the workflow's digit for digit need the same summation
# order (a multithreaded BLAS changes the last bits of the least-squares card), and the
# -n $(JOBS) workers already use the cores.
# The FE material update keeps its membrane.solver.threads (2) on numba's OpenMP layer, but
# its idle threads sleep instead of spinning (OMP_WAIT_POLICY=PASSIVE): with both cores
# taken by the workers, a spinning thread only burns the other worker's CPU (the CI-mesh
# protocol of tests/test_fe_protocol.py: 19-26 s of CPU spinning, 13 s passive, bitwise the
# same results). Not set in the Snakefile: a run alone on the machine gains wall time from
# the spinning (docs/fe-membrane.md).
BLAS_ENV := OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 OMP_WAIT_POLICY=PASSIVE
# Work units in the order tests/conftest.py sorts them (the shared run's readers and the slow
# modules first): pytest-xdist would otherwise put the groups with the most tests first,
# whatever they cost. --dist loadgroup keeps each xdist group (the shared run's readers, a
# module fixture's users) on one worker.
XDIST := -n $(JOBS) --dist loadgroup --no-loadscope-reorder

# The numba kernels compiled (or loaded) once before the workers start: else in a clean
# clone both xdist workers, and Snakemake's jobs, compile the same kernels at the same time.
WARM := $(BLAS_ENV) $(BIN)/python -m smpvisco.fe.warm

# --durations: the slowest tests named in every run's log, where the suite's minutes go
test: $(STAMP)
	$(WARM)
	$(BLAS_ENV) $(BIN)/pytest $(XDIST) -q --durations=30

# the unit tests: nothing slow, no Snakemake, no browser, no cluster
test-fast: $(STAMP)
	$(WARM)
	$(BLAS_ENV) $(BIN)/pytest -n $(JOBS) -q -m "not slow and not workflow and not browser and not slurm"

lint: $(STAMP)
	$(BIN)/ruff check src scripts tests benchmarks
	$(BIN)/ruff format --check src scripts tests benchmarks
	$(BIN)/snakefmt --check Snakefile workflow/rules
	$(BIN)/snakemake --lint

# docs/configuration.md: every configuration key, rendered from the schemas' descriptions
# (tests/test_config_guide.py fails when the committed file is stale)
docs: $(STAMP)
	$(BIN)/python -m smpvisco.core.config_guide docs/configuration.md

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_identification.py
	$(BIN)/python benchmarks/bench_uniaxial.py

# benchmark-only packages (FElupe), installed like the venv: once, when the pins change
$(VENV)/.bench-installed: requirements-bench.txt requirements-bench-nodeps.txt $(STAMP)
	$(BIN)/python -m pip install -q -r requirements-bench.txt
	$(BIN)/python -m pip install -q --no-deps -r requirements-bench-nodeps.txt
	touch $@

bench-membrane: $(VENV)/.bench-installed
	$(BIN)/python benchmarks/bench_membrane.py
	$(BIN)/python benchmarks/bench_membrane.py --protocol --meshes mesh

bench-pyvisco: $(VENV)/.bench-installed
	$(BIN)/python benchmarks/bench_pyvisco.py

clean:
	rm -rf results logs reports/*.html reports/figures .snakemake
