"""Section 7 of the report: every parameter, the derived values, versions, date, command.

Inputs from parameters.ChainParams and options.HELP, derived values from
parameters.derive at the defaults, versions from git, YADE and the libraries.
"""
import dataclasses
import datetime
import json
import platform
import re
import shutil
import subprocess
import sys

import layout
from model import options, parameters
from model import provenance  # model/provenance.py

from .document import Code, Paragraph, Section, Table

DERIVED = [("mass", "sphere mass m", "kg"), ("m_eff", "reduced mass m/2", "kg"),
           ("rho", "Hertz constant ρ", "N m^-3/2"), ("damp", "(3/2) A ρ", "N s m^-3/2"),
           ("S_r", "rupture distance S_r (Willett)", "m"),
           ("spacing", "centre spacing d (24 significant bits)", "m"),
           ("S0", "initial gap S0 = d − 2R", "m"), ("alpha", "effective α = S_r/S0", ""),
           ("length", "chain length L = (n − 1) d", "m"),
           ("contact_force", "capillary force frozen in contact F_c(0)", "N"),
           ("F0", "initial bridge force F_c(S0)", "N"),
           ("work", "work to break one bridge ∫F_c dS", "J"),
           ("v_ref", "impact speed if that work became kinetic", "m/s"),
           ("t_contact", "Hertz contact time at v_ref", "s"),
           ("dt", "time step (t_contact/50)", "s"),
           ("dt_limit", "largest accepted time step", "s")]


def yade_version():
    """YADE's version string, or that recorded by the cross-check runs, or None."""
    if shutil.which("yade"):
        try:
            out = subprocess.run(["yade", "--version"], capture_output=True, text=True,
                                 timeout=60).stdout
            m = re.search(r"Yade version:\s*(\S+)", out)
            if m:
                return m.group(1)
        except (OSError, subprocess.SubprocessError):
            pass
    for s in sorted((layout.RUNS / "sweeps" / "crosscheck-engines").glob("yade-*/summary.json")):
        try:
            return json.loads(s.read_text())["versions"]["yade"] + " (from the cross-check runs)"
        except (OSError, ValueError, KeyError):
            continue
    return None


def library_versions():
    import matplotlib
    import numpy
    import pandas
    import scipy
    out = {"python": platform.python_version(), "numpy": numpy.__version__,
           "scipy": scipy.__version__, "pandas": pandas.__version__,
           "matplotlib": matplotlib.__version__}
    try:
        import numba
        out["numba"] = numba.__version__
    except ImportError:
        out["numba"] = "not installed"
    return out


def parameter_table():
    p = parameters.ChainParams()
    rows = []
    for f in dataclasses.fields(p):
        value = getattr(p, f.name)
        if f.name == "front_eps":
            value = ", ".join(f"{e:g}" for e in value)
        elif value is None:
            value = "auto"
        unit, text = options.HELP.get(f.name, (None, ""))
        rows.append([f"`{parameters.flag(f.name)}`", str(value), unit or "flag", text])
    return Table(["option", "default", "unit / metavar", "meaning"], rows,
                 "Every input of a run (model/parameters.py ChainParams; SPEC §1)")


def derived_table():
    p = parameters.ChainParams()
    d = parameters.derive(p)
    rows = [[name, f"{getattr(d, key):.6g}", unit] for key, name, unit in DERIVED]
    return Table(["derived quantity", "value", "unit"], rows,
                 f"Derived values at the defaults (n = {p.n}, α = {p.alpha:g}; parameters.derive)")


def provenance_table(ctx):
    versions = library_versions()
    rows = [["project version (git describe)", provenance.project_version()],
            ["YADE", yade_version() or "not installed"],
            ["built (UTC)", datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec="seconds")],
            ["host", platform.node()],
            ["interpreter", sys.executable],
            ["libraries", ", ".join(f"{k} {v}" for k, v in versions.items())],
            ["run directories", str(ctx.root)],
            ["study tables", str(ctx.results)],
            ["mode", "TINY (CI grids)" if ctx.tiny else "full grids"]]
    rows += [[f"time: {k}", f"{v:.1f} s"] for k, v in ctx.timings.items()]
    return Table(["item", "value"], rows, "Provenance")


def git_state():
    """(dirty?, [porcelain lines]) of the working tree, or (None, [reason])."""
    try:
        out = subprocess.run(["git", "status", "--porcelain"], cwd=layout.ROOT,
                             capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError) as exc:
        return None, [f"git status failed: {exc}"]
    if out.returncode:
        return None, [out.stderr.strip() or "not a git work tree"]
    lines = [ln for ln in out.stdout.splitlines() if ln.strip()]
    return bool(lines), lines


def git_blocks():
    dirty, lines = git_state()
    if dirty is None:
        return [Paragraph(f"Working tree: unknown ({lines[0]}).")]
    if not dirty:
        return [Paragraph("Working tree: **clean** (`git status --porcelain` is empty): the "
                          "page was built from the committed code of the version above.")]
    return [Paragraph(f"Working tree: **dirty**: {len(lines)} files differ from the commit "
                      "of the version above (`git status --porcelain`; M modified, ?? not "
                      "tracked), so the page was built from code that is not committed:"),
            Code("\n".join(lines))]


def data_table(ctx):
    rows = []
    for f in sorted(ctx.data.glob("*.csv")):
        n = sum(1 for _ in open(f)) - 1
        rows.append([f"data/{f.name}", str(n)])
    return Table(["file (in the report directory)", "rows"], rows,
                 "The rows of every study and sweep the report used")


def build(ctx):
    sec = Section("provenance", "Appendix D. Parameters, command line and provenance")
    sec.add(parameter_table(), derived_table(), provenance_table(ctx))
    sec.add(*git_blocks())
    sec.add(data_table(ctx))
    sec.p("Rebuild this page (runs only what is missing; YADE is needed for section 3):")
    sec.add(Code(ctx.rebuild))
    return sec
