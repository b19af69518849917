"""Numbers that carry their source: a CSV file, a column, a row filter, an aggregation.

Every number of the report's claims table (and of the model-robustness
table) is a `Quantity`: its value is *computed* from a CSV table by
`evaluate(source, base)`, and the same source dict, written to
report/claims.json, lets anyone (tests/test_report.py does) recompute it
from the CSV without running the report.

A source is a plain JSON-able dict:

    {"file": "data/paper.csv",            # relative to the report directory (base)
     "column": "front_velocity_eps_1e-16",
     "query": "n == 32 and alpha_requested <= 2",   # pandas DataFrame.query, optional
     "agg": "argmin", "return": "alpha"}            # aggregation, see AGGREGATIONS

or, for a number computed from other numbers of the same table,

    {"derived": "ratio", "of": ["id_a", "id_b"]}           # a / b
    {"derived": "absdiff", "of": ["id_a"], "const": 1.12}  # |a - const|
    {"derived": "range", "of": ["id_a", "id_b", ...]}      # max - min
    {"derived": "min" or "max", "of": [...]}; {"derived": "difference", "of": [a, b]}  # a - b
    {"derived": "abslogratio", "of": [a, b]}                # |ln(a / b)|

Aggregations (all ignore NaN unless said otherwise):
  min, max, mean, median, count (rows), first (the only row; error if several),
  nunique, argmin / argmax (the value of column `return` at the row where
  `column` is smallest / largest; ties: the smallest `return` value),
  spearman (rank correlation of `column` with column `x`),
  expfit_b, expfit_a, expfit_r2 (least squares ln column = ln a + b x; r2 is the
  coefficient of determination of ln column), and, with "group_by": G,
  all_equal (per group of G with >= 2 rows: 1 if `column` takes one value, else 0;
  then the mean over those groups), group_max_range (per group: max of `column`;
  then max - min over the groups).
Units are those of the column (SI unless the column name says otherwise).
"""
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

AGGREGATIONS = ("min", "max", "mean", "median", "count", "first", "nunique", "argmin",
                "argmax", "spearman", "expfit_a", "expfit_b", "expfit_r2", "all_equal",
                "group_max_range")
DERIVED = ("ratio", "absdiff", "range", "difference", "min", "max", "abslogratio")


class SourceError(ValueError):
    """A source that cannot be evaluated (missing file, column, rows)."""


@dataclass
class Quantity:
    """A number with its source; `value` is NaN when the data do not allow it."""
    id: str
    label: str
    unit: str
    source: dict
    value: float = math.nan
    fmt: str = ".4g"
    note: str = ""

    def text(self):
        """The value formatted for the page ('n/a' for NaN)."""
        if self.value is None or (isinstance(self.value, float) and math.isnan(self.value)):
            return "n/a"
        s = format(self.value, self.fmt)
        return f"{s} {self.unit}".strip()

    def to_json(self):
        v = self.value
        v = None if v is None or (isinstance(v, float) and not math.isfinite(v)) else float(v)
        return {"id": self.id, "label": self.label, "unit": self.unit, "value": v,
                "source": self.source, "note": self.note}


_cache = {}


def read_table(path):
    """A CSV as a DataFrame (cached by path and mtime; full float precision)."""
    path = Path(path)
    if not path.is_file():
        raise SourceError(f"no file {path}")
    key = (str(path.resolve()), path.stat().st_mtime_ns)
    if key not in _cache:
        _cache[key] = pd.read_csv(path, float_precision="round_trip")
    return _cache[key]


def _rows(source, base):
    df = read_table(Path(base) / source["file"])
    q = source.get("query")
    if q:
        df = df.query(q, engine="python")
    col = source["column"]
    if col not in df.columns:
        raise SourceError(f"{source['file']} has no column {col!r}")
    return df


def _expfit(x, y):
    ok = np.isfinite(x) & np.isfinite(y) & (y > 0)
    x, ly = x[ok], np.log(y[ok])
    if len(x) < 3 or np.unique(x).size < 2:
        return math.nan, math.nan, math.nan
    b, ln_a = np.polyfit(x, ly, 1)
    resid = ly - (ln_a + b * x)
    ss_tot = float(np.sum((ly - ly.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else math.nan
    return math.exp(ln_a), float(b), r2


def _arg(df, col, ret, smallest):
    d = df[[col, ret]].dropna()
    if d.empty:
        return math.nan
    target = d[col].min() if smallest else d[col].max()
    return float(d.loc[d[col] == target, ret].min())


def _grouped(df, col, by, agg):
    groups = [g[col].dropna() for _, g in df.groupby(by)]
    if agg == "all_equal":
        flags = [float(g.nunique() == 1) for g in groups if len(g) >= 2]
        return float(np.mean(flags)) if flags else math.nan
    maxima = [float(g.max()) for g in groups if len(g)]
    return max(maxima) - min(maxima) if maxima else math.nan


def aggregate(df, source):
    """The aggregation `source['agg']` of the selected rows `df` (float)."""
    col, agg = source["column"], source["agg"]
    s = df[col]
    if agg in ("min", "max", "mean", "median"):
        s = pd.to_numeric(s, errors="coerce").dropna()
        return float(getattr(s, agg)()) if len(s) else math.nan
    if agg == "count":
        return float(len(df))
    if agg == "nunique":
        return float(s.dropna().nunique())
    if agg == "first":
        if len(df) != 1:
            raise SourceError(f"'first' needs exactly one row, the query selects {len(df)}")
        v = s.iloc[0]
        return math.nan if pd.isna(v) else float(v)
    if agg in ("argmin", "argmax"):
        return _arg(df, col, source["return"], agg == "argmin")
    if agg == "spearman":
        d = df[[source["x"], col]].dropna()
        if len(d) < 3 or d[col].nunique() < 2:
            return math.nan
        return float(d[source["x"]].rank().corr(d[col].rank()))
    if agg.startswith("expfit_"):
        a, b, r2 = _expfit(df[source["x"]].to_numpy(float), s.to_numpy(float))
        return {"expfit_a": a, "expfit_b": b, "expfit_r2": r2}[agg]
    if agg in ("all_equal", "group_max_range"):
        return _grouped(df, col, source["group_by"], agg)
    raise SourceError(f"unknown aggregation {agg!r} (valid: {', '.join(AGGREGATIONS)})")


def derive(source, values):
    """A derived number from the already computed `values` {id: float}."""
    args = [values[k] for k in source["of"]]
    op = source["derived"]
    if any(a is None or not math.isfinite(a) for a in args):
        return math.nan
    if op == "ratio":
        return args[0] / args[1] if args[1] else math.nan
    if op == "abslogratio":
        return abs(math.log(args[0] / args[1])) if args[0] * args[1] > 0 else math.nan
    if op == "difference":
        return args[0] - args[1]
    if op == "absdiff":
        return abs(args[0] - source["const"])
    if op == "range":
        return max(args) - min(args)
    if op == "min":
        return min(args)
    if op == "max":
        return max(args)
    raise SourceError(f"unknown derived operation {op!r} (valid: {', '.join(DERIVED)})")


def evaluate(source, base, values=None):
    """The value of one source; base: directory the source's file is relative to;
    values: {id: value} of numbers computed before (for derived sources)."""
    if "derived" in source:
        return derive(source, values or {})
    df = _rows(source, base)
    return aggregate(df, source)


def evaluate_all(quantities, base):
    """Fill in .value of every Quantity, in order (derived ones may use earlier ids)."""
    values = {}
    for q in quantities:
        q.value = evaluate(q.source, base, values)
        values[q.id] = q.value
    return values


def describe(source):
    """One line saying where a number comes from (for the page)."""
    if "derived" in source:
        op = source["derived"]
        of = ", ".join(f"[{k}]" for k in source["of"])
        return {"ratio": f"ratio {of}", "difference": f"difference {of}",
                "absdiff": f"|{of} − {source.get('const')}|",
                "range": f"max − min of {of}", "min": f"min of {of}",
                "max": f"max of {of}",
                "abslogratio": f"|ln ratio| of {of}"}[op]
    agg = source["agg"]
    what = {"argmin": f"{source.get('return')} at the minimum of {source['column']}",
            "argmax": f"{source.get('return')} at the maximum of {source['column']}",
            "spearman": f"Spearman rank correlation of {source['column']} with {source.get('x')}",
            "expfit_a": f"a of ln {source['column']} = ln a + b·{source.get('x')} (least squares)",
            "expfit_b": f"b of ln {source['column']} = ln a + b·{source.get('x')} (least squares)",
            "expfit_r2": f"R² of ln {source['column']} against {source.get('x')} (least squares)",
            "all_equal": f"fraction of {source.get('group_by')} groups (≥ 2 rows) in which "
                         f"{source['column']} takes a single value",
            "group_max_range": f"max − min over {source.get('group_by')} of the largest "
                               f"{source['column']}",
            "count": "number of rows"}.get(agg, f"{agg} of {source['column']}")
    rows = f" where {source['query']}" if source.get("query") else " (all rows)"
    return f"{source['file']}: {what}{rows}"
