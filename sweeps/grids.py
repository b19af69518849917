"""Parameter grids: the paper's, and how a grid is written on the command line.

A grid value list is written as space- or comma-separated items; an item
`a:b:step` is the inclusive range a, a+step, ..., b. Values stay strings
until parameters.py parses them, so a grid is data, never code.
"""
import itertools
import re
from decimal import Decimal, InvalidOperation

from errors import ParameterError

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
        if step <= 0 or hi < lo:
            raise ParameterError(name, f"bad range {item!r}", "a <= b, step > 0")
        k = 0
        while lo + k * step <= hi:
            out.append(str((lo + k * step).normalize()))
            k += 1
    # keep the first occurrence of every value
    seen = set()
    return [v for v in out if not (v in seen or seen.add(v))]


def points(axes, fixed=None):
    """Cartesian product of {name: [values]} as a list of {name: value} mappings."""
    fixed = dict(fixed or {})
    names = list(axes)
    return [dict(fixed, **dict(zip(names, combo)))
            for combo in itertools.product(*(axes[n] for n in names))]
