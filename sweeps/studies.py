"""The named studies behind the figures and the comparison report.

Each study is a sweep (runs/sweeps/<name>, results/<name>.csv) with a full
grid and a tiny one for CI. `ensure(name)` runs what is missing through the
sweep machinery and returns the aggregate table.
"""
from dataclasses import dataclass, field

import capillary
from . import grids
from model import parameters

MODEL_ALPHAS = "1.01 1.03 1.05 1.08 1.1 1.12 1.15 1.18 1.2 1.25 1.3 1.4 1.5 1.75 2 2.5 3 3.5 4"
TINY_ALPHAS = "1.01 1.1 1.15 1.2 1.25 1.5 2 2.5 3"
NOISE_AMPLITUDES = "1e-18 1e-15 1e-12 1e-9"


def closed_form_laws():
    """The registry's closed-form laws, as a grid (the exact Young-Laplace one has a study
    of its own); read when the grid is built, so a law registered later is in it."""
    return " ".join(entry.name for entry in capillary.LAWS if not entry.tabulated)
# the front velocity in the long-chain limit (postprocess/front_study.py, docs/front-theory.md):
# t_max reaches past the slowest front of the longest chain; one snapshot at each end only
FRONT_ALPHAS = "1.01 1.05 1.1 1.15 1.2 1.3 1.5 2 3 4.5"
FRONT_POSITIONS = "absolute displacements"
FRONT_FIXED = {"t_max": "1e-3", "snapshot_every": "100000000"}
FRONT_DT_HALF = repr(parameters.derive(parameters.make()).dt / 2)  # half the default step


@dataclass(frozen=True)
class Study:
    name: str
    about: str
    axes: dict                      # swept options: grid text (or a callable giving it)
    fixed: dict = field(default_factory=dict)
    tiny_axes: dict = None          # the CI version (defaults to axes)
    engine: str = "fast"

    def grid(self, tiny=False):
        axes = self.tiny_axes if tiny and self.tiny_axes is not None else self.axes
        return {k: grids.expand(v() if callable(v) else v, k) for k, v in axes.items()}


STUDIES = {s.name: s for s in [
    Study("paper", "the paper's grid: alpha 1.01 ... 4.5 for n = 16 ... 256",
          {"alpha": grids.PAPER_ALPHAS, "n": grids.PAPER_NS},
          tiny_axes={"alpha": TINY_ALPHAS, "n": "16 32"}),
    Study("models", "capillary laws compared at the same alpha (Willett rupture distance)",
          {"capillary": closed_form_laws, "alpha": MODEL_ALPHAS, "n": "32"},
          tiny_axes={"capillary": closed_form_laws,
                     "alpha": "1.05 1.5 2.5", "n": "16"}),
    Study("young-laplace", "the exact Young-Laplace force and rupture distance",
          {"capillary": "young-laplace bagheri", "alpha": MODEL_ALPHAS, "n": "32"},
          fixed={"rupture": "young-laplace"},
          tiny_axes={"capillary": "young-laplace bagheri", "alpha": "1.05 2", "n": "16"}),
    Study("rupture", "Willett's and Lian's rupture distances",
          {"rupture": "willett lian", "alpha": MODEL_ALPHAS, "n": "32"},
          tiny_axes={"rupture": "willett lian", "alpha": "1.05 2", "n": "16"}),
    Study("reform", "bridges re-forming when spheres touch again, or not",
          {"reform_bridges": "false true", "alpha": MODEL_ALPHAS, "n": "32 64"},
          tiny_axes={"reform_bridges": "false true", "alpha": "1.2 2", "n": "16"}),
    Study("criterion", "the two-sided front criterion against the paper's literal one",
          {"front_criterion": "two-sided paper-literal", "alpha": MODEL_ALPHAS, "n": "32"},
          tiny_axes={"front_criterion": "two-sided paper-literal", "alpha": "1.05 2", "n": "16"}),
    Study("equilibrium", "exact initial equilibrium against naive sphere positions",
          {"naive_spacing": "false true", "alpha": MODEL_ALPHAS, "n": "32 256"},
          tiny_axes={"naive_spacing": "false true", "alpha": "1.05 2", "n": "16"}),
    Study("noise", "random initial displacements: when does noise, not the cut, decide?",
          {"noise": NOISE_AMPLITUDES, "seed": "0:4:1", "n": "16 32 64 128 256 512",
           "alpha": "1.5"},
          tiny_axes={"noise": "1e-15 1e-9", "seed": "0 1", "n": "16", "alpha": "1.5"}),
    Study("noise-free", "the noise study's reference: the same chains without noise",
          {"n": "16 32 64 128 256 512", "alpha": "1.5"},
          tiny_axes={"n": "16", "alpha": "1.5"}),
    # the long-chain limit of the front velocity; n = 2048 is a study of its own so that its
    # heavy chains are spread over the workers (batches never mix chain lengths)
    Study("front-ladder", "front velocity against chain length, n = 32 ... 1024, with "
          "absolute positions (as YADE) and with displacements (sub-ulp motion kept)",
          {"positions": FRONT_POSITIONS, "alpha": FRONT_ALPHAS, "n": "32 64 128 256 512 1024"},
          fixed=FRONT_FIXED,
          tiny_axes={"positions": FRONT_POSITIONS, "alpha": "1.05 2", "n": "16 32"}),
    Study("front-long", "the longest chains of the front-velocity ladder, n = 2048",
          {"positions": FRONT_POSITIONS, "alpha": FRONT_ALPHAS, "n": "2048"},
          fixed=FRONT_FIXED,
          tiny_axes={"positions": FRONT_POSITIONS, "alpha": "1.05 2", "n": "64"}),
    Study("front-dt", "time-step check of the longest chains: n = 2048 again at dt/2",
          {"positions": FRONT_POSITIONS, "alpha": "1.05 1.2 2", "n": "2048"},
          fixed=dict(FRONT_FIXED, dt=FRONT_DT_HALF),
          tiny_axes={"positions": FRONT_POSITIONS, "alpha": "2", "n": "64"}),
    Study("front-crossover", "pushed or pulled: fine alpha scans across the switch near "
          "alpha = 1.19 and towards the paper's largest alpha (displacement positions)",
          {"alpha": "1.17:1.2:0.002 3.5 4 4.25:4.5:0.05", "n": "256 512"},
          fixed=dict(FRONT_FIXED, positions="displacements"),
          tiny_axes={"alpha": "1.15 1.2", "n": "32"}),
]}


def ensure(name, tiny=False, jobs=1, progress=False, root=None, results=None):
    """Run the missing points of a study and return its aggregate DataFrame."""
    from . import aggregate
    from . import executors
    from . import grids
    study = STUDIES[name]
    sweep_name = f"{name}-tiny" if tiny else name
    kw = {} if root is None else {"root": root}
    points = grids.build_points(sweep_name, study.engine, study.grid(tiny), study.fixed, **kw)
    rep = executors.run_sweep(sweep_name, points, jobs=jobs, progress=progress, **kw)
    if rep["failed"]:
        raise RuntimeError(executors.report_line(rep))
    agg_kw = dict(kw, **({} if results is None else {"results": results}))
    return aggregate.rebuild(sweep_name, points=points, **agg_kw)
