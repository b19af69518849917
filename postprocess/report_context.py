"""Where the report reads and writes: studies, extra sweeps, data copies, figures.

A `Context` is handed to every section builder. It runs what is missing
through the sweep machinery (sweeps/studies.py `ensure` for the named
studies, sweep.build_points/run_sweep for the report's own small sweeps),
keeps for each study exactly the rows of its current grid (a sweep
directory may also hold runs of older parameter sets), writes those rows to
<report>/data/<study>.csv -- the files every traced number of the report
refers to -- and saves figures into the report directory.
"""
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for sub in ("contact-laws", "postprocess", "fast-engine", "sweeps"):
    if str(ROOT / sub) not in sys.path:
        sys.path.insert(0, str(ROOT / sub))

import pandas as pd  # noqa: E402

import runio  # noqa: E402


def log(msg):
    print(f"report: {msg}", file=sys.stderr, flush=True)


class Context:
    """Inputs and outputs of one report build.

    out:     the (staging) report directory; figures and data/ go there
    root:    directory of the sweeps' run directories (runs/sweeps by default)
    results: directory of the studies' aggregate CSVs (results/ by default)
    tiny:    use the studies' tiny grids (CI)
    jobs:    parallel workers for the sweeps and YADE runs
    """

    def __init__(self, out, root, results, tiny=False, jobs=2):
        self.out = Path(out)
        self.root = Path(root)
        self.results = Path(results)
        self.tiny = tiny
        self.jobs = jobs
        self.data = self.out / "data"
        self.data.mkdir(parents=True, exist_ok=True)
        self.timings = {}
        self.summary = []       # one-line findings the sections add, shown at the top
        self._tables = {}

    # --- studies --------------------------------------------------------------------------

    def study_name(self, name):
        """The sweep name of a study in this mode (tiny grids live in NAME-tiny)."""
        return f"{name}-tiny" if self.tiny else name

    def study(self, name):
        """(file relative to the report, DataFrame) of a study's current grid.

        Runs the missing points (studies.ensure), keeps the rows whose run
        directory belongs to the study's grid as defined now, writes them to
        data/<name>.csv.
        """
        if name in self._tables:
            return self._tables[name]
        import studies
        import sweep
        t0 = time.perf_counter()
        df = studies.ensure(name, tiny=self.tiny, jobs=self.jobs, root=self.root,
                            results=self.results)
        st = studies.STUDIES[name]
        points = sweep.build_points(self.study_name(name), st.engine, st.grid(self.tiny),
                                    st.fixed, root=self.root)
        names = {Path(p.out).name for p in points}
        df = df[df["run"].isin(names)].reset_index(drop=True) if len(df) else df
        if len(df) != len(points):
            raise RuntimeError(f"study {name}: {len(df)} complete runs for {len(points)} points")
        self._tables[name] = (self.write_data(name, df), df)
        self.timings[f"study {name}"] = time.perf_counter() - t0
        log(f"study {name}: {len(df)} runs ({time.perf_counter() - t0:.1f} s)")
        return self._tables[name]

    def runs_dir(self, name):
        """Directory holding the run directories of a study."""
        return self.root / self.study_name(name)

    def run_dir(self, name, run):
        return self.runs_dir(name) / str(run)

    # --- the report's own sweeps ------------------------------------------------------------

    def sweep(self, name, axes, fixed=None, engine="fast"):
        """(file, DataFrame) of an extra sweep of the report (name report-...)."""
        import sweep
        if name in self._tables:
            return self._tables[name]
        t0 = time.perf_counter()
        full = f"{name}-tiny" if self.tiny else name
        points = sweep.build_points(full, engine, axes, fixed or {}, root=self.root)
        rep = sweep.run_sweep(full, points, jobs=self.jobs, progress=False, root=self.root)
        if rep["failed"]:
            raise RuntimeError(sweep.report_line(rep))
        import tempfile
        with tempfile.TemporaryDirectory(prefix="report-aggregate-") as tmp:
            df = sweep.aggregate(full, root=self.root, results=tmp)
        names = {Path(p.out).name for p in points}
        df = df[df["run"].isin(names)].reset_index(drop=True)
        self._tables[name] = (self.write_data(name, df), df)
        self.timings[f"sweep {name}"] = time.perf_counter() - t0
        log(f"sweep {name}: {len(df)} runs ({time.perf_counter() - t0:.1f} s)")
        return self._tables[name]

    def sweep_dir(self, name):
        return self.root / (f"{name}-tiny" if self.tiny else name)

    # --- outputs --------------------------------------------------------------------------

    def write_data(self, name, df):
        """df as data/<name>.csv (atomically); returns the path relative to the report."""
        rel = f"data/{name}.csv"
        runio.atomic_write_text(self.out / rel, df.to_csv(index=False))
        return rel

    def read_data(self, rel):
        return pd.read_csv(self.out / rel, float_precision="round_trip")

    def fig(self, stem):
        """Path of a report figure (PNG) in the report directory."""
        return self.out / f"{stem}.png"

    def save(self, fig, stem):
        """Save a matplotlib figure as <out>/<stem>.png atomically; returns the path."""
        import matplotlib.pyplot as plt
        try:
            return runio.atomic_write(self.fig(stem), lambda tmp: fig.savefig(
                tmp, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None}))
        finally:
            plt.close(fig)
