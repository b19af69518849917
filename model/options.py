"""The command line of a chain run, shared by every engine's entry point.

Help texts (with units), the argparse parser, negative-number handling,
the yade-batch table row of $YADE_BATCH, and `to_argv`, which turns
parameters back into options. Values are validated by parameters.py.
"""
import argparse
import dataclasses
import os
import re
import sys

import capillary
from . import batch_table
from errors import ParameterError
from .parameters import (DEFAULT_FRONT_EPS, ChainParams,
                        OutputOptions, flag, from_mapping, normalized)

# (attribute, metavar/unit, help). The flag is --attribute with '-' for '_'.
HELP = {
    "n": ("N", "number of spheres in the chain, ends fixed (>= 3)"),
    "alpha": ("ALPHA", "initial stretch S_r/S0 (> 1); the spacing is rounded for exact "
              "equilibrium and the effective alpha reported"),
    "radius": ("M", "sphere radius R in m"),
    "density": ("KG/M3", "sphere density in kg/m^3"),
    "young": ("PA", "elastic (Young's) modulus E in Pa"),
    "poisson": ("NU", "Poisson ratio (-1 < nu < 0.5)"),
    "theta_deg": ("DEG", "contact angle in degrees (0 <= theta < 90)"),
    "gamma": ("N/M", "surface tension in N/m"),
    "volume": ("M3", "liquid volume of one bridge in m^3"),
    "dissipation": ("S", "dissipative constant A of the viscoelastic Hertz force in s"),
    "capillary": ("LAW", lambda: "capillary force law: " + ", ".join(capillary.names())),
    "rupture": ("MODEL", "rupture distance: willett (Willett 2000 eq. 15), lian (Lian 1993) or "
                "young-laplace (largest gap with a Young-Laplace solution); alpha is relative to it"),
    "reform_bridges": (None, "re-form a broken bridge when its spheres touch again "
                       "(off by default, as in the paper)"),
    "front_eps": ("EPS", "front thresholds eps on |F/F(0) - 1|, a comma- or space-separated "
                  "list in (0, 1); front_velocity uses the smallest"),
    "front_criterion": ("RULE", "two-sided: |F/F0 - 1| > eps; paper-literal: |F/F0| - 1 > eps "
                        "(sees only a force that grows)"),
    "dt": ("S", "time step in s (default: Hertz contact time / 50 at the fastest "
           "possible impact; at most contact time / 10)"),
    "t_max": ("S", "simulated time limit in s; a run that reaches it ends with "
              "ended_by = time_limit"),
    "seed": ("INT", "random seed for --noise (>= 0)"),
    "noise": ("M", "amplitude in m of uniform random initial displacements of the "
              "interior spheres (default 0: exact equilibrium)"),
    "naive_spacing": (None, "place the spheres at (i-1)(2R + S0) without rounding the spacing: "
                      "rounding errors of ~1e-21 m then break the exact equilibrium "
                      "(SPEC.md section 2; for demonstrations)"),
    "positions": ("MODE", "absolute: integrate the sphere positions x_i, as YADE and the paper "
                  "do (motion below half an ulp of x is lost); displacements: integrate "
                  "u_i = x_i - (i-1) d, which keeps it (fast engine only)"),
    "end": ("RULE", "when a run ends: paper (the paper's rule: every intact bridge collapsed, "
            "S <= 0) or settled (run on until no bridge can break any more: the mechanical "
            "energy is below half the work to break one bridge; docs/end-rule.md)"),
    "allow_extrapolation": (None, "run the Bagheri law outside its fit domain "
                            "(1e-6 <= V/R^3 <= 0.1, theta <= 50 deg) with a warning"),
    "out": ("DIR", "run directory (default runs/<engine>-n<N>-a<ALPHA>-<hash>), written "
            "atomically; it must be new, empty, or a run directory, which is replaced"),
    "snapshot_every": ("STEPS", "write all sphere positions every STEPS steps (>= 1)"),
    "snapshot_format": ("FORMAT", "npy: snapshots.npy, NumPy's binary .npy (one record per "
                        "snapshot: step, t_s, x_m[n], v_m_s[n]); csv: snapshots.csv.gz, text "
                        "rows step,t_s,sphere,x_m,v_m_s"),
    "vtk_every": ("STEPS", "write VTK files for ParaView every STEPS steps (0 = never)"),
    "picture": (None, "also draw the final configuration as final.png in the run directory"),
    "gui_speed": ("US_PER_S", "slow motion in YADE's GUI: simulated microseconds per "
                  "wall-clock second (0: no slow motion; the default makes the default "
                  "chain's 3.07 us last ~25 s); ignored with -n and by the fast engine"),
    "max_work": ("SPHERE_STEPS", "refuse a run that could take more than this many sphere-steps "
                 "(n x t_max/dt) before it starts"),
}



class Parser(argparse.ArgumentParser):
    """argparse that reports a mistake as the one-line ParameterError of every command,
    naming the option when argparse names one."""

    def error(self, message):
        m = re.fullmatch(r"argument ([^:]+): (.*)", message, re.S)
        if m is None:
            raise ParameterError("command line", message, "see --help")
        option, problem = m.group(1).split("/")[-1], m.group(2)
        choice = re.fullmatch(r"invalid choice: (.*) \(choose from (.*)\)", problem, re.S)
        if choice:
            raise ParameterError(option, f"invalid choice {choice.group(1)}",
                                 choice.group(2).replace("'", ""))
        raise ParameterError(option, problem, "see --help")


def build_parser(prog, description):
    """The argparse parser of a chain run, shared by both engines' commands."""
    parser = Parser(prog=prog, description=description)
    defaults = {**ChainParams().to_dict(), **dataclasses.asdict(OutputOptions())}
    defaults["front_eps"] = ",".join(f"{e:g}" for e in DEFAULT_FRONT_EPS)
    for name, (metavar, text) in HELP.items():
        text = text() if callable(text) else text  # the law registry as it is now
        if metavar is None:
            parser.add_argument(flag(name), dest=name, action="store_true", help=text)
        else:
            shown = "" if "default" in text else f" (default: {defaults[name]})"
            parser.add_argument(flag(name), dest=name, metavar=metavar, default=None,
                                help=text + shown)
    return parser


def _glue_negative_values(argv):
    """['--radius', '-1e-6'] -> ['--radius=-1e-6']: argparse would take '-1e-6' for an option."""
    valued = {flag(name) for name, (metavar, _) in HELP.items() if metavar is not None}
    out, i = [], 0
    while i < len(argv):
        token = str(argv[i])
        if token in valued and i + 1 < len(argv) and str(argv[i + 1]).startswith("-"):
            try:
                float(argv[i + 1])
            except ValueError:
                pass
            else:
                out.append(f"{token}={argv[i + 1]}")
                i += 2
                continue
        out.append(token)
        i += 1
    return out


def parse_args(argv, prog, description, environ=os.environ, family=None):
    """(ChainParams, OutputOptions) from a command line, or with `family` (the
    model/engines.py Engines of one command) (ChainParams, OutputOptions, Engine).

    Values come from, in increasing priority: the defaults (the engine's, then
    the model's), the row of a yade-batch table named by $YADE_BATCH
    ('file:line'), the command line. The engine is the one of `family` whose
    selector option (e.g. --contact) the command line gives, or the first; a
    value it cannot run is refused (Engine.check).
    """
    parser = build_parser(prog, description)
    selector = None
    if family and family[0].selector:
        selector = family[0].selector[0]
        choices = {e.selector[1]: e for e in family}
        parser.add_argument(selector, dest="_selector", metavar="NAME", default=None,
                            choices=list(choices),
                            help="engine: " + "; ".join(f"{v} ({e.name}: {e.about})"
                                                         for v, e in choices.items())
                            + f" (default: {family[0].selector[1]})")
    args = vars(parser.parse_args(_glue_negative_values(argv)))
    engine = None
    if family:
        engine = choices[args.pop("_selector") or family[0].selector[1]] if selector else family[0]
    row = batch_table.table_row(environ["YADE_BATCH"]) if environ.get("YADE_BATCH") else {}
    mapping = normalized(row)
    for name, value in args.items():
        if value is not None and value is not False:
            mapping[name] = value  # the command line wins over the table row
    params, output = from_mapping(mapping, engine)
    return (params, output) if family is None else (params, output, engine)


def fail(exc, stream=sys.stderr):
    """Print a ParameterError as the one-line message every command uses."""
    print(f"error: {exc}", file=stream)


def to_argv(params, output=None):
    """Command-line options that reproduce `params` (and `output`) exactly."""
    argv = []
    values = params.to_dict()
    if output is not None:
        values.update(dataclasses.asdict(output))
    for name, value in values.items():
        if name not in HELP or value is None:
            continue
        if isinstance(value, bool):
            if value:
                argv.append(flag(name))
            continue
        if name == "front_eps":
            value = ",".join(repr(float(e)) for e in value)
        elif isinstance(value, float):
            value = repr(value)
        argv += [flag(name), str(value)]
    return argv
