# Cascade crack in a chain of beads: YADE plugin, fast engine, sweeps, figures, reports.
# Every Python here runs on the system interpreter YADE uses (Debian packages only).
PY      := /usr/bin/python3
YADE    := yade
SUDO    := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
APT_PKGS := yade python3-numpy python3-scipy python3-pandas python3-matplotlib \
            python3-pytest python3-numba python3-hypothesis python3-tqdm \
            python3-distributed python3-dask chromium ffmpeg \
            xvfb xauth imagemagick libgl1-mesa-dri liggghts

# one chain:  make chain ENGINE=yade|fast|yade-native|yade-mindlin|yade-capillarity|liggghts|liggghts-easo N=32 ALPHA=1.5 OUT=runs/x ARGS="--theta-deg 20"
ENGINE ?= fast
N      ?= 32
ALPHA  ?= 1.5
OUT    ?=
ARGS   ?=
CHAIN_ARGS = --n "$(N)" --alpha "$(ALPHA)" $(if $(OUT),--out "$(OUT)") $(ARGS)

# sweeps:  make [-j2] sweep SWEEP=name ALPHAS="1.1 1.2:1.5:0.1" NS="16 32" ENGINE=fast GRID="theta_deg=10,20"
# (no SWEEP: the sweep is named sweep-<hash of its grid>; results/paper.csv is make paper's)
SWEEP    ?=
ALPHAS   ?= 1.01:1.30:0.01 1.35:2.0:0.05 2.1:3.0:0.1 3.25:4.5:0.25
NS       ?= 16 32 64 128 256
GRID     ?=
EXECUTOR ?= local
DASK_SCHEDULER ?=
JOBS     ?=
NPROC    := $(shell nproc 2>/dev/null || echo 2)
SWEEP_ARGS = $(if $(SWEEP),"$(SWEEP)") --engine $(ENGINE) --alphas "$(ALPHAS)" --ns "$(NS)" \
             $(foreach g,$(GRID),--grid $(g)) --executor $(EXECUTOR) \
             $(if $(DASK_SCHEDULER),--scheduler $(DASK_SCHEDULER)) $(if $(JOBS),--jobs $(JOBS)) $(ARGS)

.PHONY: help deps test run chain sweep aggregate batch-table paper figures crosscheck report \
        report-check bench clean gui-check theory bridges-example bridges-bench \
        yade-capillary-files yade-capillary-oracle capillarity-bench

help:  ## this list
	@grep -E '^[a-z-]+:.*##' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | expand -t 16

deps:  ## install YADE and the python3-... packages (apt-get update first; quick if present)
	@missing=$$(for p in $(APT_PKGS); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null \
	  | grep -q '^install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing:" $$missing; \
	  $(SUDO) apt-get update -q && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends $$missing; \
	else echo "deps: all installed"; fi

test: deps  ## run the test suite (pytest on /usr/bin/python3; no tests = failure)
	$(PY) -m pytest -q -p no:cacheprovider tests

run: deps  ## the default chain in YADE: n = 32, alpha = 1.5, output in runs/, with a picture
	$(YADE) -n -x yade-scripts/chain.py --n 32 --alpha 1.5 --picture $(ARGS)

chain: deps  ## one chain on ENGINE=yade|fast|yade-native|yade-mindlin|yade-capillarity|liggghts|liggghts-easo with N, ALPHA, OUT and ARGS="--option value ..."
ifeq ($(ENGINE),yade)
	$(YADE) -n -x yade-scripts/chain.py $(CHAIN_ARGS)
else ifeq ($(ENGINE),fast)
	$(PY) fast-engine/fast_chain.py $(CHAIN_ARGS)
else ifeq ($(ENGINE),yade-native)
	$(YADE) -n -x yade-scripts/native_chain.py $(CHAIN_ARGS)
else ifeq ($(ENGINE),yade-mindlin)
	$(YADE) -n -x yade-scripts/chain.py --contact yade-mindlin $(CHAIN_ARGS)
else ifeq ($(ENGINE),yade-capillarity)
	$(YADE) -n -x yade-scripts/chain.py --contact yade-capillarity $(CHAIN_ARGS)
else ifeq ($(ENGINE),liggghts)
	$(PY) yade-scripts/liggghts_chain.py $(CHAIN_ARGS)
else ifeq ($(ENGINE),liggghts-easo)
	$(PY) yade-scripts/liggghts_chain.py --liggghts-model easo $(CHAIN_ARGS)
else
	@echo "error: ENGINE: unknown engine '$(ENGINE)' (valid: yade, fast, yade-native, yade-mindlin, yade-capillarity, liggghts, liggghts-easo)" >&2; exit 2
endif

sweep: deps  ## run a parameter grid (resumable; parallel with make -jN); results/<SWEEP>.csv
	$(PY) sweeps/sweep.py run $(SWEEP_ARGS)

aggregate:  ## rebuild results/$(SWEEP).csv from the run directories of its grid
	$(PY) sweeps/sweep.py aggregate "$(SWEEP)"

batch-table: deps  ## write results/$(SWEEP).table for yade-batch from the same grid
	$(PY) sweeps/sweep.py table $(SWEEP_ARGS)

paper: deps  ## the paper's whole grid on the fast engine, then every figure (figures/)
	$(PY) sweeps/sweep.py run paper --jobs $(or $(JOBS),$(NPROC))
	$(PY) postprocess/figures.py --sweep paper --out figures

figures:  ## redraw every figure from results/paper.csv and its run directories
	$(PY) postprocess/figures.py --sweep paper --out figures

crosscheck: deps  ## YADE plugin vs fast engine, and dt convergence: results/crosscheck.csv, convergence.csv
	$(PY) postprocess/crosscheck.py --jobs $(or $(JOBS),$(NPROC))

report: deps  ## comparison report: report/index.html (self-contained) + report/report.md
	$(PY) postprocess/make_report.py --jobs $(or $(JOBS),$(NPROC))

report-check:  ## load report/index.html in headless Chromium: no console errors, not blank
	$(PY) postprocess/check_report.py --page report/index.html

theory: deps  ## front velocity in the long-chain limit (about 3 min on 2 cores, resumable): results/theory*.csv, figures/theory_*.png
	$(PY) postprocess/front_study.py --jobs $(or $(JOBS),$(NPROC))

bridges-example: deps  ## the 3D wet agglomerate (runs/wet-agglomerate) and its picture
	$(YADE) -n -x yade-scripts/examples/wet_agglomerate.py $(ARGS)
	$(PY) yade-scripts/examples/plot_wet_agglomerate.py runs/wet-agglomerate

bridges-bench: deps  ## µs per step of the 3D capillary engine vs YADE native, N = 100, 1000, 4000
	$(YADE) -n -x bench/bridges_bench.py $(ARGS)

# YADE's capillary files:  make yade-capillary-files THETA=27.5 [DIR=runs/yade-capillary-files/theta-27.5]
# THETA and DIR reach the program as data, through the environment (never a shell): a '$'
# or a quote in them is a character of the angle or the directory name
unexport THETA DIR
yade-capillary-files: export CAPFILES_THETA = $(value THETA)
yade-capillary-files: export CAPFILES_DIR = $(value DIR)
yade-capillary-files: deps  ## YADE capillary files M(r=1..10) + README.txt for contact angle THETA (deg) into DIR (default runs/yade-capillary-files/theta-THETA), about 1 min
	$(PY) model/yade_capillary_files.py --from-environment

yade-capillary-oracle: deps  ## the bridges of the capillary files against YADE's own solver (solveLiqBridge.py, installed with yade)
	$(PY) postprocess/capillary_oracle.py

capillarity-bench: deps  ## µs per step of YADE's capillary law vs the CapillaryBridges engine, N = 1000 and 4000 (interleaved)
	$(YADE) -n -x bench/capillarity_bench.py

gui-check: deps  ## the GUI headless under Xvfb: screenshots checked from pixels, data = batch bytes (~10 s)
	$(PY) -m pytest -q -p no:cacheprovider tests/test_gui.py

bench: deps  ## benchmarks (about 4 min; ARGS=--quick about 1.5 min): bench/results.md, results.json
	$(PY) bench/bench.py $(ARGS)

clean:  ## remove run directories and the generated report (results/ and figures/ are kept)
	rm -rf runs report

# Dask: a scheduler and workers for EXECUTOR=dask (docs/cluster.md)
DASK            := /usr/bin/dask
DASK_FILE       ?= $(CURDIR)/runs/dask-scheduler.json
DASK_WORKERS    ?= $(NPROC)
DASK_TARGET      = $(if $(DASK_SCHEDULER),$(if $(filter %.json,$(DASK_SCHEDULER)),--scheduler-file $(DASK_SCHEDULER),$(DASK_SCHEDULER)),--scheduler-file $(DASK_FILE))
.PHONY: dask-scheduler dask-worker
dask-scheduler: deps  ## start a Dask scheduler here (address in runs/dask-scheduler.json) for EXECUTOR=dask
	@mkdir -p $(dir $(DASK_FILE))
	$(DASK) scheduler --no-dashboard --scheduler-file $(DASK_FILE)

dask-worker: deps  ## start DASK_WORKERS single-threaded Dask workers here for DASK_SCHEDULER (default: the file)
	$(DASK) worker $(DASK_TARGET) --nworkers $(DASK_WORKERS) \
	  --nthreads 1 --local-directory $${TMPDIR:-/tmp}/dask-worker-$$(id -u)
