"""Parameter grids: the paper's, and how a grid is written on the command line.

A grid value list is written as space- or comma-separated items; an item
`a:b:step` is the inclusive range a, a+step, ..., b. Values stay strings
until parameters.py parses them, so a grid is data, never code.
"""
import dataclasses
import itertools
import re
from decimal import Decimal, InvalidOperation
from pathlib import Path

import layout
from model import engines, parameters, rundir
from errors import ParameterError

RUNS_ROOT = layout.RUNS / "sweeps"
SWEEP_SNAPSHOT_EVERY = 1000
MAX_POINTS = 100_000     # points of one grid, and values of one range
# committed tables (results/NAME.csv, kept in git; .gitignore lists the same) and the
# target that owns each: no sweep of another grid may write them
COMMITTED_TABLES = {"paper": "make paper", "crosscheck": "make crosscheck",
                    "convergence": "make crosscheck"}
NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")

# The paper's alpha range 1.01 ... 4.5, dense below 1.3 where the outcome changes fastest
PAPER_ALPHAS = "1.01:1.30:0.01 1.35:2.0:0.05 2.1:3.0:0.1 3.25:4.5:0.25"
PAPER_NS = "16 32 64 128 256"
# Figure 1b and 5 of the paper
FIG1B_ALPHAS = (1.15, 1.2, 1.25, 1.5, 2.0, 2.5, 3.0)
FIG5_ALPHAS = (2.0, 1.1, 1.01)
CROSSCHECK_ALPHAS = "1.01 1.05 1.1 1.15 1.2 1.25 1.5 2 2.5 3"


def expand(text, name="grid"):
    """The list of value strings of a grid specification."""
    out = []
    for item in [t for t in re.split(r"[,\s]+", str(text).strip()) if t]:
        if ":" not in item:
            out.append(item)
            continue
        try:
            lo, hi, step = (Decimal(x) for x in item.split(":"))
        except (ValueError, InvalidOperation):
            raise ParameterError(name, f"bad range {item!r}", "a:b:step with numbers") from None
        if not all(v.is_finite() for v in (lo, hi, step)) or step <= 0 or hi < lo:
            raise ParameterError(name, f"bad range {item!r}", "finite a <= b, step > 0")
        count = int((hi - lo) / step) + 1
        if count > MAX_POINTS:
            raise ParameterError(name, f"range {item!r} has {count} values",
                                 f"at most {MAX_POINTS} values per range")
        out += [str((lo + k * step).normalize()) for k in range(count)]
    # keep the first occurrence of every value
    seen = set()
    return [v for v in out if not (v in seen or seen.add(v))]


def points(axes, fixed=None):
    """Cartesian product of {name: [values]} as a list of {name: value} mappings."""
    fixed = dict(fixed or {})
    names = list(axes)
    count = 1
    for n in names:
        count *= len(axes[n])
    if count > MAX_POINTS:
        raise ParameterError("grid", f"{count} points", f"at most {MAX_POINTS} points per sweep")
    return [dict(fixed, **dict(zip(names, combo)))
            for combo in itertools.product(*(axes[n] for n in names))]


def build_points(name, engine, axes, fixed, root=RUNS_ROOT):
    """The validated parameters.RunSpec of every point of a sweep, each with its run
    directory root/name/<engine>-n<N>-a<ALPHA>-<hash> (ParameterError names the first
    bad value; dt and tables are checked too, before anything runs). Points that
    are the same run (e.g. alpha 1.5 and 1.50) are one point. The engine's
    defaults fill what the grid does not give; a value it cannot run is refused
    (model/engines.py), so every point is exactly the run its directory records."""
    check_name(name)
    record = engines.engine(engine)
    out, seen = [], set()
    for mapping in points(axes, fixed):
        mapping = dict(mapping)
        mapping.setdefault("snapshot_every", SWEEP_SNAPSHOT_EVERY)
        mapping.pop("out", None)
        p, o = parameters.from_mapping(mapping, record)
        run_dir = Path(root) / name / rundir.run_name(p.to_dict(), engine)
        if run_dir in seen:
            continue
        seen.add(run_dir)
        spec = parameters.RunSpec(engine, p, dataclasses.replace(o, out=str(run_dir)))
        parameters.check_work(p, record.derive(p), o.max_work)  # derives: a bad dt fails now
        out.append(spec)
    return out


def check_name(name):
    """ParameterError unless `name` is a usable sweep name (a plain file name)."""
    if not isinstance(name, str) or not NAME_RE.fullmatch(name):
        raise ParameterError("sweep name", f"{name!r} is not a plain name",
                             "letters, digits, '.', '_', '-', starting with a letter or digit, "
                             "at most 100 characters")


def adhoc_name(specs):
    """The name of a sweep the user did not name: 'sweep-' and a hash of its points."""
    import hashlib
    text = "\n".join(sorted(Path(s.out).name for s in specs))
    return "sweep-" + hashlib.sha256(text.encode()).hexdigest()[:10]
