"""The paper's claims (SPEC.md section 8) as threshold tests on traced numbers.

A `Claim` holds the paper's words, its numbers (sources.Quantity), the tests,
the verdict by VERDICT_RULE and its figure; the robustness conclusions of
models.py are Claims too. `claims_json` is report/claims.json.
"""
import math
import operator
from dataclasses import dataclass, field

from . import sources as rs

OPS = {"<=": operator.le, ">=": operator.ge, "<": operator.lt, ">": operator.gt,
       "==": operator.eq}
VERDICT_RULE = ("holds: every test passes; partly: at least one test passes, not all; "
                "does not hold: no test passes; not testable: no test has a number "
                "(a test whose number is n/a does not pass)")
FRONT_EPS_DEFAULT = "1e-16"
PAPER_FRONT_MINIMUM = 1.12     # paper: the front velocity falls down to alpha ~ 1.12
PAPER_DIMER_ALPHA = 1.15       # paper: dimers for alpha <~ 1.15
FRONT_N = 32                   # the paper's figure 4 is for n = 32


@dataclass
class Test:
    """number `op` threshold; passed is None when the number is n/a."""
    text: str
    number: str
    op: str
    threshold: float
    passed: bool = None

    def check(self, values):
        v = values.get(self.number)
        if v is None or not math.isfinite(v):
            self.passed = None
        else:
            self.passed = bool(OPS[self.op](v, self.threshold))
        return self.passed

    def to_json(self):
        return {"text": self.text, "number": self.number, "op": self.op,
                "threshold": self.threshold, "passed": self.passed}

    def mark(self):
        return {True: "✓", False: "✗", None: "n/a"}[self.passed]


def verdict(tests):
    """The verdict of VERDICT_RULE from tests already checked."""
    passed = [t.passed for t in tests]
    if all(p is None for p in passed):
        return "not testable"
    if all(p is True for p in passed):
        return "holds"
    if any(p is True for p in passed):
        return "partly"
    return "does not hold"


@dataclass
class Claim:
    """One claim: the paper's words, numbers with sources, tests, figure."""
    id: str
    claim: str
    quantities: list
    tests: list
    figure: str = ""
    comment: str = ""
    verdict: str = ""
    values: dict = field(default_factory=dict)

    def evaluate(self, base):
        self.values = rs.evaluate_all(self.quantities, base)
        for t in self.tests:
            t.check(self.values)
        self.verdict = verdict(self.tests)
        return self

    def quantity(self, qid):
        return next(q for q in self.quantities if q.id == qid)

    def to_json(self):
        return {"id": self.id, "claim": self.claim, "figure": self.figure,
                "comment": self.comment, "verdict": self.verdict, "rule": VERDICT_RULE,
                "numbers": [q.to_json() for q in self.quantities],
                "tests": [t.to_json() for t in self.tests]}


def Q(qid, label, unit, fmt=".4g", note="", **source):
    """Shorthand for a Quantity."""
    return rs.Quantity(qid, label, unit, source, fmt=fmt, note=note)


# --- the four claims ---------------------------------------------------------------------------

def claim_dimers(file, ns):
    """For alpha <~ 1.15 about half the bridges break (dimers), independent of n."""
    a = PAPER_DIMER_ALPHA
    qs = [Q("C1.nondimer", f"runs with α ≤ {a} whose first fragment is not 2 (all n)", "",
            ".0f", file=file, column="first_fragment_length", agg="count",
            query=f"alpha_requested <= {a} and first_fragment_length != 2"),
          Q("C1.bf_min", f"smallest broken fraction, α ≤ {a}, all n", "", ".4f",
            file=file, column="broken_fraction", agg="min", query=f"alpha_requested <= {a}"),
          Q("C1.bf_max", f"largest broken fraction, α ≤ {a}, all n", "", ".4f",
            file=file, column="broken_fraction", agg="max", query=f"alpha_requested <= {a}")]
    ends = []
    for n in ns:
        qid = f"C1.end_n{n}"
        ends.append(qid)
        qs.append(Q(qid, f"smallest α without dimers (first fragment ≠ 2), n = {n}", "", ".3g",
                    file=file, column="alpha", agg="min",
                    query=f"n == {n} and first_fragment_length != 2"))
    qs += [Q("C1.end_min", "smallest of these over n", "", ".3g", derived="min", of=ends),
           Q("C1.end_max", "largest of these over n", "", ".3g", derived="max", of=ends),
           Q("C1.end_spread", "spread of the end of the dimer regime over n", "", ".3g",
             derived="range", of=ends)]
    tests = [Test(f"every run with α ≤ {a} has a first fragment of 2 (dimers)",
                  "C1.nondimer", "==", 0),
             Test("about half the bridges break: broken fraction ≥ 0.45", "C1.bf_min", ">=", 0.45),
             Test("about half the bridges break: broken fraction ≤ 0.55", "C1.bf_max", "<=", 0.55),
             Test(f"the dimer regime ends near {a}: first non-dimer α ≥ {a - 0.05:.2f}",
                  "C1.end_min", ">=", round(a - 0.05, 6)),
             Test(f"the dimer regime ends near {a}: first non-dimer α ≤ {a + 0.05:.2f}",
                  "C1.end_max", "<=", round(a + 0.05, 6)),
             Test("independent of n: the end of the dimer regime varies by ≤ 0.02 over n",
                  "C1.end_spread", "<=", 0.02)]
    return Claim("C1", f"for α ≲ {a} about half the bridges break (dimers), independent of n",
                 qs, tests, figure="fig3_broken_fraction")


def claim_exponential(file):
    """The first fragment grows nearly exponentially with alpha, independent of n."""
    sel = "first_fragment_length <= 0.5 * (n - 1)"
    split = 1.5
    qs = [Q("C2.a", "a of the fit L1 = a·exp(b α)", "", ".3f", file=file,
            column="first_fragment_length", agg="expfit_a", x="alpha", query=sel),
          Q("C2.b", "b of the fit", "", ".3f", file=file, column="first_fragment_length",
            agg="expfit_b", x="alpha", query=sel),
          Q("C2.r2", "R² of ln L1 against α", "", ".3f", file=file,
            column="first_fragment_length", agg="expfit_r2", x="alpha", query=sel),
          Q("C2.points", "runs fitted (L1 ≤ (n − 1)/2, clear of the cap L1 = n − 1)", "", ".0f",
            file=file, column="first_fragment_length", agg="count", query=sel),
          Q("C2.b_low", f"b fitted on α ≤ {split} only", "", ".3f", file=file,
            column="first_fragment_length", agg="expfit_b", x="alpha",
            query=f"{sel} and alpha_requested <= {split}"),
          Q("C2.b_high", f"b fitted on α > {split} only", "", ".3f", file=file,
            column="first_fragment_length", agg="expfit_b", x="alpha",
            query=f"{sel} and alpha_requested > {split}"),
          Q("C2.b_ratio", "ratio of the two slopes (low / high)", "", ".3g",
            derived="ratio", of=["C2.b_low", "C2.b_high"]),
          Q("C2.b_logratio", "|ln| of that ratio", "", ".3g",
            derived="abslogratio", of=["C2.b_low", "C2.b_high"]),
          Q("C2.agree", "fraction of α (with fitted runs of ≥ 2 n) at which every n has the "
            "same L1", "", ".3f", file=file, column="first_fragment_length", agg="all_equal",
            group_by="alpha_requested", query=sel)]
    tests = [Test("nearly exponential: R² of ln L1 against α ≥ 0.95", "C2.r2", ">=", 0.95),
             Test("one exponential: slopes below and above α = 1.5 agree within a factor 2 "
                  "(|ln ratio| ≤ ln 2)", "C2.b_logratio", "<=", round(math.log(2), 4)),
             Test("independent of n: same L1 for every n at ≥ 90 % of the shared α",
                  "C2.agree", ">=", 0.9)]
    return Claim("C2", "the first fragment grows nearly exponentially with α, independent of n",
                 qs, tests, figure="fig2_first_fragment_length")


def claim_broken_fraction(file, ns):
    """The broken fraction falls with alpha."""
    qs, ids = [], []
    for n in ns:
        qid = f"C3.rho_n{n}"
        ids.append(qid)
        qs.append(Q(qid, f"Spearman rank correlation of broken fraction with α, n = {n}", "",
                    ".3f", file=file, column="broken_fraction", agg="spearman", x="alpha",
                    query=f"n == {n}"))
    qs += [Q("C3.rho_max", "largest (least negative) of these over n", "", ".3f",
             derived="max", of=ids),
           Q("C3.bf_first", "largest broken fraction, n = 32", "", ".3f", file=file,
             column="broken_fraction", agg="max", query="n == 32"),
           Q("C3.bf_last", "smallest broken fraction, n = 32", "", ".3f", file=file,
             column="broken_fraction", agg="min", query="n == 32")]
    tests = [Test("falls: Spearman ρ(α, broken fraction) ≤ −0.9 for every n",
                  "C3.rho_max", "<=", -0.9)]
    return Claim("C3", "the broken fraction falls with α", qs, tests,
                 figure="fig3_broken_fraction")


def claim_front(file, n=FRONT_N, eps=FRONT_EPS_DEFAULT, alpha_min=None):
    """Front velocity falls from alpha = 2 down to ~1.12 and rises sharply below.

    alpha_min: the alpha of the minimum (computed first, see check_claims), put
    literally into the query of the 'falls' test so that the source stays a
    plain filter.
    """
    col = f"front_velocity_eps_{eps}"
    base = f"n == {n} and alpha_requested <= 2"
    qs = [Q("C4.vmin", f"smallest front velocity, n = {n}, α ≤ 2, ε = {eps}", "m/s", ".4g",
            file=file, column=col, agg="min", query=base),
          Q("C4.alpha_min", "α of the smallest front velocity", "", ".3g", file=file,
            column=col, agg="argmin", query=base, **{"return": "alpha"}),
          Q("C4.offset", f"distance of that α from the paper's {PAPER_FRONT_MINIMUM}", "", ".3g",
            derived="absdiff", of=["C4.alpha_min"], const=PAPER_FRONT_MINIMUM),
          Q("C4.v_low", f"largest front velocity for α ≤ {PAPER_FRONT_MINIMUM - 0.02:.2f}, "
            f"n = {n}", "m/s", ".4g", file=file, column=col, agg="max",
            query=f"n == {n} and alpha_requested <= {PAPER_FRONT_MINIMUM - 0.02:.2f}"),
          Q("C4.rise", "rise below: that velocity / the smallest", "", ".3g", derived="ratio",
            of=["C4.v_low", "C4.vmin"]),
          Q("C4.dimer_vmin", f"smallest front velocity within the dimer regime "
            f"(first fragment 2), n = {n}", "m/s", ".4g", file=file, column=col, agg="min",
            query=f"n == {n} and first_fragment_length == 2"),
          Q("C4.dimer_alpha_min", "its α", "", ".3g", file=file, column=col, agg="argmin",
            query=f"n == {n} and first_fragment_length == 2", **{"return": "alpha"})]
    tests = [Test(f"minimum near {PAPER_FRONT_MINIMUM}: |α_min − {PAPER_FRONT_MINIMUM}| ≤ 0.03",
                  "C4.offset", "<=", 0.03),
             Test("rises sharply below: v(α ≤ 1.10) / v_min ≥ 1.2", "C4.rise", ">=", 1.2)]
    if alpha_min is not None and math.isfinite(alpha_min):
        qs.append(Q("C4.falls", f"Spearman ρ(α, v) for α_min ≤ α ≤ 2 (α_min = {alpha_min:.6g})",
                    "", ".3f", file=file, column=col, agg="spearman", x="alpha",
                    query=f"n == {n} and alpha >= {alpha_min!r} and alpha_requested <= 2"))
        tests.insert(1, Test("falls from α = 2 down to the minimum: Spearman ρ(α, v) ≥ 0.9",
                             "C4.falls", ">=", 0.9))
    return Claim("C4", f"the front velocity falls as α goes from 2 down to about "
                 f"{PAPER_FRONT_MINIMUM} and rises sharply below (n = {n}, ε = {eps})",
                 qs, tests, figure="fig4_front_velocity")


def check_claims(file, base, ns):
    """The four claims evaluated on the paper table `file` (relative to `base`)."""
    claims = [claim_dimers(file, ns), claim_exponential(file), claim_broken_fraction(file, ns)]
    front = claim_front(file).evaluate(base)
    claims.append(claim_front(file, alpha_min=front.values.get("C4.alpha_min")))
    return [c.evaluate(base) for c in claims]


def summary_line(claims):
    """'C1 holds; C2 partly; ...'."""
    return "; ".join(f"{c.id} {c.verdict}" for c in claims)


def claims_json(claim_sets, extra=None):
    """The JSON document of report/claims.json: every {key: [Claim]} of claim_sets
    (the sections' Section.claims; "claims" is the paper's), then the extra entries."""
    return {"verdict_rule": VERDICT_RULE, "source_format": rs.__doc__,
            **{k: [c.to_json() for c in v] for k, v in claim_sets.items()}, **(extra or {})}
