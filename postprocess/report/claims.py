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

def claim_dimers(file, ns, a=PAPER_DIMER_ALPHA):
    """For alpha <~ a (the paper: 1.15) about half the bridges break (dimers), independent
    of n."""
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
    qs += [Q("C1.end_min", "first α without dimers, smallest over n", "", ".3g", derived="min", of=ends),
           Q("C1.end_max", "first α without dimers, largest over n", "", ".3g", derived="max", of=ends),
           Q("C1.end_spread", "first α without dimers, spread over n (largest − smallest)", "", ".3g",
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


FIT_SELECTION = "first_fragment_length <= 0.5 * (n - 1)"


def per_alpha_table(df):
    """One row per requested α for the fit of C2: the runs with L1 ≤ (n − 1)/2 (clear of
    the cap L1 = n − 1), their median effective α and median L1 over n, how many n."""
    sel = df.query(FIT_SELECTION, engine="python")
    rows = []
    for a, g in sel.groupby("alpha_requested"):
        rows.append({"alpha_requested": a, "alpha": float(g["alpha"].median()),
                     "first_fragment_length": float(g["first_fragment_length"].median()),
                     "n_count": int(g["n"].nunique()),
                     "same_for_every_n": int(g["first_fragment_length"].nunique() == 1)})
    import pandas as pd
    return pd.DataFrame(rows, columns=["alpha_requested", "alpha", "first_fragment_length",
                                       "n_count", "same_for_every_n"])


def claim_exponential(file, per_alpha=None, r2_min=0.95):
    """The first fragment grows nearly exponentially with alpha, independent of n.

    per_alpha: the table of per_alpha_table (one point per α) the fit uses; None: the
    runs of `file` themselves (one point per run)."""
    sel = FIT_SELECTION
    split = 1.5
    fit = dict(file=per_alpha, column="first_fragment_length", x="alpha") if per_alpha \
        else dict(file=file, column="first_fragment_length", x="alpha", query=sel)
    fq = fit.get("query")

    def fitq(extra):
        return {**fit, "query": f"{fq} and {extra}" if fq else extra}
    qs = [Q("C2.a", "a of the fit L1 = a·exp(b α), one point per α (median L1 over n)", "",
            ".3f", agg="expfit_a", **fit),
          Q("C2.b", "b of the fit L1 = a·exp(b α), one point per α", "", ".3f", agg="expfit_b", **fit),
          Q("C2.r2", "R² of ln L1 against α (coefficient of determination of the fit)", "",
            ".3f", agg="expfit_r2", **fit),
          Q("C2.points", "points fitted (α with L1 ≤ (n − 1)/2, clear of the cap L1 = n − 1)",
            "", ".0f", agg="count", **fit),
          Q("C2.b_low", f"b of the fit on α ≤ {split} only, one point per α", "", ".3f", agg="expfit_b",
            **fitq(f"alpha_requested <= {split}")),
          Q("C2.b_high", f"b of the fit on α > {split} only, one point per α", "", ".3f", agg="expfit_b",
            **fitq(f"alpha_requested > {split}")),
          Q("C2.b_ratio", f"ratio of the slopes b (α ≤ {split}) / b (α > {split})", "", ".3g",
            derived="ratio", of=["C2.b_low", "C2.b_high"]),
          Q("C2.b_logratio", f"|ln(b (α ≤ {split}) / b (α > {split}))|", "", ".3g",
            derived="abslogratio", of=["C2.b_low", "C2.b_high"]),
          Q("C2.agree", "fraction of α (with fitted runs of ≥ 2 n) at which every n has the "
            "same L1", "", ".3f", file=file, column="first_fragment_length", agg="all_equal",
            group_by="alpha_requested", query=sel)]
    tests = [Test(f"nearly exponential: R² of ln L1 against α ≥ {r2_min:g}", "C2.r2", ">=",
                  r2_min),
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
    qs += [Q("C3.rho_max", "Spearman ρ(α, broken fraction), largest (least negative) over n", "", ".3f",
             derived="max", of=ids),
           Q("C3.bf_first", "largest broken fraction, n = 32", "", ".3f", file=file,
             column="broken_fraction", agg="max", query="n == 32"),
           Q("C3.bf_last", "smallest broken fraction, n = 32", "", ".3f", file=file,
             column="broken_fraction", agg="min", query="n == 32")]
    tests = [Test("falls: Spearman ρ(α, broken fraction) ≤ −0.9 for every n",
                  "C3.rho_max", "<=", -0.9)]
    return Claim("C3", "the broken fraction falls with α", qs, tests,
                 figure="fig3_broken_fraction")


def claim_front(file, n=FRONT_N, eps=FRONT_EPS_DEFAULT, alpha_min=None, tol=0.03):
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
          Q("C4.offset", f"distance of the α of the smallest front velocity from the paper's {PAPER_FRONT_MINIMUM}", "", ".3g",
            derived="absdiff", of=["C4.alpha_min"], const=PAPER_FRONT_MINIMUM),
          Q("C4.v_low", f"largest front velocity for α ≤ {PAPER_FRONT_MINIMUM - 0.02:.2f}, "
            f"n = {n}", "m/s", ".4g", file=file, column=col, agg="max",
            query=f"n == {n} and alpha_requested <= {PAPER_FRONT_MINIMUM - 0.02:.2f}"),
          Q("C4.rise", f"rise below: largest front velocity for α ≤ {PAPER_FRONT_MINIMUM - 0.02:.2f} / smallest front velocity", "", ".3g", derived="ratio",
            of=["C4.v_low", "C4.vmin"]),
          Q("C4.dimer_vmin", f"smallest front velocity within the dimer regime "
            f"(first fragment 2), n = {n}", "m/s", ".4g", file=file, column=col, agg="min",
            query=f"n == {n} and first_fragment_length == 2"),
          Q("C4.dimer_alpha_min", "α of the smallest front velocity within the dimer regime", "", ".3g", file=file, column=col, agg="argmin",
            query=f"n == {n} and first_fragment_length == 2", **{"return": "alpha"})]
    tests = [Test(f"minimum near {PAPER_FRONT_MINIMUM}: |α_min − {PAPER_FRONT_MINIMUM}| ≤ "
                  f"{tol:g}", "C4.offset", "<=", tol),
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


def check_claims(file, base, ns, per_alpha=None):
    """The four claims evaluated on the paper table `file` (relative to `base`);
    per_alpha: the one-point-per-α table of C2's fit (see claim_exponential)."""
    claims = [claim_dimers(file, ns), claim_exponential(file, per_alpha),
              claim_broken_fraction(file, ns)]
    front = claim_front(file).evaluate(base)
    claims.append(claim_front(file, alpha_min=front.values.get("C4.alpha_min")))
    return [c.evaluate(base) for c in claims]


# --- C5: initial noise -------------------------------------------------------------------------

THERMAL_NOISE = 1e-10       # m: thermal motion of a micro-sphere, order of magnitude
PROJECT_TEST = "this project's test, not the paper's claim"
PROJECT_TESTS = ("C5",)     # claims of the table that are tests of this project
NOISE_CLAIM_N = 256         # the paper's longest chain


def claim_noise(file, amplitudes):
    """The paper: 'validity verified for all results'; here: up to which n the cut, not an
    initial displacement noise of amplitude A, decides the outcome. `file`: one row per
    amplitude (columns noise, longest_decided_n, first_undecided_n, n_max_tested);
    amplitudes: those of the table (floats)."""
    qs, tests = [], []
    small = min(amplitudes)
    below = [a for a in amplitudes if a <= THERMAL_NOISE]
    above = [a for a in amplitudes if a >= THERMAL_NOISE]
    picks = [("small", small)]
    if below and max(below) != small:
        picks.append(("thermal_low", max(below)))
    if above:
        picks.append(("thermal_high", min(above)))
    for key, a in picks:
        qs.append(Q(f"C5.n_ok_{key}", f"longest n whose outcome the cut decides, noise "
                    f"amplitude {a:g} m", "", ".0f", file=file, column="longest_decided_n",
                    agg="first", query=f"noise == {a!r}"))
        qs.append(Q(f"C5.n_bad_{key}", f"smallest n at which the noise ({a:g} m) decides "
                    "some seed", "", ".0f", file=file, column="first_undecided_n",
                    agg="first", query=f"noise == {a!r}"))
    tests.append(Test(f"valid for the paper's chains: a noise of {small:g} m leaves the outcome "
                      f"to the cut up to n = {NOISE_CLAIM_N}", "C5.n_ok_small", ">=",
                      NOISE_CLAIM_N))
    for key, a in picks[1:]:
        tests.append(Test(f"valid at thermal noise: a noise of {a:g} m leaves the outcome to "
                          f"the cut up to n = {NOISE_CLAIM_N}", f"C5.n_ok_{key}", ">=",
                          NOISE_CLAIM_N))
    return Claim("C5", PROJECT_TEST + ": the outcome is decided by the cut, not by the "
                 f"initial state, for every n up to {NOISE_CLAIM_N} (the paper says only "
                 "“validity verified for all results”)", qs, tests, figure="numerics_noise",
                 comment="this project's test, not a claim of the paper")


# --- sensitivity of the verdicts to their thresholds --------------------------------------------

def sensitivity(file, base, ns, per_alpha, alpha_min):
    """[(claim id, what is varied, value, Claim evaluated)] for the thresholds the verdicts
    depend on: C1's dimer boundary, C2's R² threshold, C4's tolerance around 1.12."""
    out = []
    for a in (1.12, PAPER_DIMER_ALPHA):
        c = claim_dimers(file, ns, a=a)
        c.id = f"C1[α≤{a:g}]"
        out.append(("C1", "dimer boundary α", f"{a:g}", c))
    for r2 in (0.90, 0.95, 0.99):
        c = claim_exponential(file, per_alpha, r2_min=r2)
        c.id = f"C2[R²≥{r2:g}]"
        out.append(("C2", "R² threshold", f"{r2:g}", c))
    for tol in (0.03, 0.05, 0.08):
        c = claim_front(file, alpha_min=alpha_min, tol=tol)
        c.id = f"C4[tol={tol:g}]"
        out.append(("C4", f"tolerance around α = {PAPER_FRONT_MINIMUM}", f"{tol:g}", c))
    for _, _, _, c in out:
        c.evaluate(base)
    return out


def summary_line(claims):
    """'C1 holds; C2 partly; ...'."""
    return "; ".join(f"{c.id} {c.verdict}" for c in claims)


def claims_json(claim_sets, extra=None):
    """The JSON document of report/claims.json: every {key: [Claim]} of claim_sets
    (the sections' Section.claims; "claims" is the paper's), then the extra entries."""
    return {"verdict_rule": VERDICT_RULE, "source_format": rs.__doc__,
            **{k: [c.to_json() for c in v] for k, v in claim_sets.items()}, **(extra or {})}
