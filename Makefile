# Cascade crack in a chain of beads: YADE plugin, fast engine, sweeps, figures, reports.
# Every Python here runs on the system interpreter YADE uses (Debian packages only).
#
# Variables reach the programs as data, exactly as typed: each one of VARS is exported
# unexpanded (make would expand a $(shell ...) in it when exporting it), every recipe that
# takes one runs `make_entry.py TARGET`, which reads it from the environment, and no
# shell ever sees it. PY names the interpreter itself.
PY      := /usr/bin/python3
SUDO    := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
APT_PKGS := yade python3-numpy python3-scipy python3-pandas python3-matplotlib \
            python3-pytest python3-pytest-xdist python3-numba python3-hypothesis python3-tqdm \
            python3-distributed python3-dask python3-pyflakes chromium ffmpeg \
            xvfb xauth imagemagick libgl1-mesa-dri liggghts python3-vtk9 \
            build-essential cmake libopenmpi-dev openmpi-bin ccache
ENTRY   := $(PY) make_entry.py
VARS    := ENGINE N ALPHA OUT ARGS SWEEP ALPHAS NS GRID EXECUTOR DASK_SCHEDULER DASK_FILE \
           DASK_WORKERS JOBS SWEEP_ROOT SWEEP_RESULTS THETA DIR
$(foreach v,$(VARS),$(if $(filter undefined,$(origin $(v))),,$(eval override export $(v) := $$(value $(v)))))

.PHONY: help deps liggghts-bagheri liggghts-agreement test test-quick test-all run chain sweep aggregate batch-table paper \
        figures crosscheck report report-check bench clean gui-check theory \
        bridges-example bridges-bench dask-scheduler dask-worker \
        yade-capillary-files yade-capillary-oracle capillarity-bench

help:  ## this list
	@grep -E '^[a-z-]+:.*##' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | expand -t 18

deps:  ## install YADE, the python3-... and build packages (apt-get update first), build liggghts-bagheri
	@missing=$$(for p in $(APT_PKGS); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null \
	  | grep -q '^install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing:" $$missing; \
	  $(SUDO) apt-get update -q && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends $$missing; \
	else echo "deps: all installed"; fi
	@$(PY) liggghts/build.py

liggghts-bagheri:  ## LIGGGHTS 3.8.0 with the project's models, cached outside the checkout (first build ~14 min, then seconds)
	$(PY) liggghts/build.py

liggghts-agreement: deps  ## LIGGGHTS + the project's models vs the plugin: figure-1b alphas x both end rules x 1, 2 MPI ranks (~12 min): results/liggghts_agreement.csv
	$(PY) liggghts/agreement.py

test: deps  ## every test that guards a promise, on 2 workers (CI runs this; README: tiers)
	$(PY) -m pytest -p no:cacheprovider -n 2 tests

test-quick: deps  ## the edit loop: no YADE, LIGGGHTS, GUI or report build
	$(PY) -m pytest -p no:cacheprovider -n 2 -m "not slow and not yade and not liggghts and not gui and not report" tests

test-all: deps  ## test, plus the slow tier (equivalence matrices, long hypothesis runs)
	$(PY) -m pytest -p no:cacheprovider -n 2 --run-slow tests

run: deps  ## the default chain in YADE: n = 32, alpha = 1.5, output in runs/, with a picture
	@$(ENTRY) run

chain: deps  ## one chain: ENGINE (make_entry.py: fast, yade, yade-mindlin, yade-capillarity, yade-native, liggghts, liggghts-easo, liggghts-bagheri), N, ALPHA, OUT, ARGS="--option value ..."
	@$(ENTRY) chain

sweep: deps  ## run a parameter grid SWEEP, ALPHAS, NS, GRID="key=list ...", ENGINE, ARGS (resumable; make -jN)
	@$(ENTRY) sweep

aggregate:  ## rebuild results/SWEEP.csv from the run directories of its grid
	@$(ENTRY) aggregate

batch-table: deps  ## write results/SWEEP.table for yade-batch from the same grid
	@$(ENTRY) batch-table

paper: deps  ## the paper's whole grid on the fast engine, then every figure (figures/)
	@$(ENTRY) paper

figures:  ## redraw every figure from results/paper.csv and its run directories
	@$(ENTRY) figures

crosscheck: deps  ## YADE plugin vs fast engine, and dt convergence: results/crosscheck.csv, convergence.csv
	@$(ENTRY) crosscheck

report: deps  ## comparison report: report/index.html (self-contained) + report/report.md
	@$(ENTRY) report

report-check:  ## load report/index.html in headless Chromium: no console errors, not blank
	@$(ENTRY) report-check

theory: deps  ## front velocity in the long-chain limit (resumable): results/theory*.csv, figures/theory_*.png
	@$(ENTRY) theory

bridges-example: deps  ## the 3D wet agglomerate (runs/wet-agglomerate) and its picture
	@$(ENTRY) bridges-example

bridges-bench: deps  ## µs per step of the 3D capillary engine vs YADE native, N = 100, 1000, 4000
	@$(ENTRY) bridges-bench

yade-capillary-files: deps  ## YADE's capillary files M(r=1..10) + README.txt for contact angle THETA (deg) into DIR (default runs/yade-capillary-files/theta-THETA), ~1 min
	@$(ENTRY) yade-capillary-files

yade-capillary-oracle: deps  ## the bridges of the capillary files against YADE's own solver (solveLiqBridge.py, installed with yade)
	@$(ENTRY) yade-capillary-oracle

capillarity-bench: deps  ## µs per step of YADE's capillary law (with these files) vs CapillaryBridges, N = 1000 and 4000
	@$(ENTRY) capillarity-bench

gui-check: deps  ## the GUI headless under Xvfb: screenshots checked from pixels, data = batch bytes
	$(PY) -m pytest -q -p no:cacheprovider tests/test_gui.py

bench: deps  ## benchmarks: bench/results.md, results.json (ARGS=--quick: shorter)
	@$(ENTRY) bench

clean:  ## remove run directories and the generated report (results/ and figures/ are kept)
	rm -rf runs report

dask-scheduler: deps  ## start a Dask scheduler here (address in runs/dask-scheduler.json) for EXECUTOR=dask
	@$(ENTRY) dask-scheduler

dask-worker: deps  ## start DASK_WORKERS single-threaded Dask workers for DASK_SCHEDULER (default: the file)
	@$(ENTRY) dask-worker
