"""What every section's build(ctx) gets: the report's inputs, its data and its outputs.

Studies and the report's own sweeps run through the sweep machinery; their
rows go to <report>/data/<name>.csv, the files every traced number refers to.
"""
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from model import rundir


def log(msg):
    print(f"report: {msg}", file=sys.stderr, flush=True)


@dataclass
class Data:
    """The rows of a study or report sweep (one per complete run) and where they are."""
    file: str                   # data/<name>.csv, relative to the report directory
    df: pd.DataFrame
    dir: Path                   # the sweep directory holding the run directories
    specs: list = field(default_factory=list)   # parameters.RunSpec of every point
    failed: dict = field(default_factory=dict)  # {run directory name: reason}

    def run_dir(self, run):
        """The run directory of a row's 'run'."""
        return self.dir / str(run)


class Context:
    """Inputs and outputs of one report build.

    out: the (staging) report directory; root: the sweeps' run directories;
    results: the studies' aggregate CSVs; crosscheck: where crosscheck.csv and
    convergence.csv are; tiny: the studies' tiny grids (CI); jobs: parallel
    workers; run_yade: run the plain-YADE chains; rebuild: the command that
    rebuilds the page. Sections add one-line findings to `summary` (shown at
    the top) and `timings` collects seconds per step.
    """

    def __init__(self, out, root, results, crosscheck, tiny=False, jobs=2, run_yade=True,
                 rebuild=""):
        self.out = Path(out)
        self.root = Path(root)
        self.results = Path(results)
        self.crosscheck = Path(crosscheck)
        self.tiny = tiny
        self.jobs = jobs
        self.run_yade = run_yade
        self.rebuild = rebuild
        self.data = self.out / "data"
        self.data.mkdir(parents=True, exist_ok=True)
        self.timings = {}
        self.summary = []
        self.facts = {}        # structured findings the summary at the top is written from
        self._tables = {}

    def sweep_name(self, name):
        """The sweep name in this mode (tiny grids live in NAME-tiny)."""
        return f"{name}-tiny" if self.tiny else name

    def study(self, name):
        """Data of a study's current grid (studies.ensure runs what is missing)."""
        if name in self._tables:
            return self._tables[name]
        from sweeps import grids
        from sweeps import studies
        t0 = time.perf_counter()
        df = studies.ensure(name, tiny=self.tiny, jobs=self.jobs, root=self.root,
                            results=self.results)
        st = studies.STUDIES[name]
        specs = grids.build_points(self.sweep_name(name), st.engine, st.grid(self.tiny),
                                   st.fixed, root=self.root)
        if len(df) != len(specs):
            raise RuntimeError(f"study {name}: {len(df)} complete runs for {len(specs)} points")
        return self._keep(name, df, specs, {}, f"study {name}", t0)

    def sweep(self, name, axes, fixed=None, engine="fast", run=True, strict=True):
        """Data of one of the report's own sweeps (name report-...).

        run=False: nothing is run, only complete runs are read. strict: a failed
        point raises RuntimeError; otherwise it is left out and listed in .failed.
        """
        if name in self._tables:
            return self._tables[name]
        from sweeps import aggregate
        from sweeps import executors
        from sweeps import grids
        t0 = time.perf_counter()
        full = self.sweep_name(name)
        specs = grids.build_points(full, engine, axes, fixed or {}, root=self.root)
        failed = {}
        if run:
            todo, _ = executors.pending(specs)
            if todo:
                log(f"sweep {full}: {len(todo)} of {len(specs)} runs to do ({engine} engine)")
            rep = executors.run_sweep(full, specs, jobs=self.jobs, progress=False,
                                      root=self.root)
            if rep["failed"] and strict:
                raise RuntimeError(executors.report_line(rep))
            failed = {Path(r["out"]).name: r["reason"] for r in rep["failed"]}
        with tempfile.TemporaryDirectory(prefix="report-aggregate-") as tmp:
            df = aggregate.rebuild(full, root=self.root, results=tmp, points=specs)
        return self._keep(name, df, specs, failed, f"sweep {name}", t0)

    def _keep(self, name, df, specs, failed, what, t0):
        data = Data(self.write_data(name, df), df, self.root / self.sweep_name(name), specs,
                    failed)
        self._tables[name] = data
        self.timings[what] = time.perf_counter() - t0
        log(f"{what}: {len(df)} runs ({time.perf_counter() - t0:.1f} s)")
        return data

    def write_data(self, name, df):
        """df as data/<name>.csv (atomically); returns the path relative to the report."""
        rel = f"data/{name}.csv"
        rundir.atomic_write_text(self.out / rel, df.to_csv(index=False))
        return rel

    def read_data(self, rel):
        return pd.read_csv(self.out / rel, float_precision="round_trip")

    def save(self, fig, stem):
        """Save a matplotlib figure as <out>/<stem>.png atomically; returns the path."""
        import matplotlib.pyplot as plt
        try:
            return rundir.atomic_write(self.out / f"{stem}.png", lambda tmp: fig.savefig(
                tmp, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None}))
        finally:
            plt.close(fig)
