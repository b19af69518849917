"""Every input of a chain run: defaults, validation, derived values, parsing.

The single place for the parameters of SPEC.md section 1, the run options
shared by both engines (the YADE plugin and the fast engine), their units and
valid ranges, and the quantities derived from them (mass, Hertz constant,
rupture distance, exactly representable initial spacing, time step). Every
entry point parses through `parse_args` or `from_mapping`, so a bad value
gets the same one-line ParameterError everywhere, before anything is written.
"""
import argparse
import dataclasses
import functools
import math
import os
import re
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import capillary
import hertz
from errors import ExtrapolationWarning, ParameterError

CAPILLARY_LAWS = tuple(capillary.LAW_CODES)
RUPTURE_MODELS = ("willett", "lian", "young-laplace")
FRONT_CRITERIA = ("two-sided", "paper-literal")
DEFAULT_FRONT_EPS = (1e-16, 1e-12, 1e-8, 1e-4, 1e-2)

# Bits kept in the initial sphere spacing d: with 24 significant bits every
# (i-1)*d and every difference of neighbours is exact (SPEC.md section 2).
SPACING_BITS = 24
DT_FRACTION = 50        # default dt = t_c / 50 (SPEC.md section 10)
DT_LIMIT_FRACTION = 10  # refuse dt > t_c / 10: a collision would take < 10 steps
OVERLAP_LIMIT = 0.2     # a run stops with an error once an overlap exceeds 0.2 R
N_MAX = 1 << 20


@dataclass(frozen=True)
class ChainParams:
    """The inputs of one run, in the units of the command-line options."""
    n: int = 32
    alpha: float = 1.5
    radius: float = 1e-6
    density: float = 1050.0
    young: float = 3.2e9
    poisson: float = 0.3
    theta_deg: float = 27.5
    gamma: float = 0.0728
    volume: float = 1e-19
    dissipation: float = 2.53e-9
    capillary: str = "bagheri"
    rupture: str = "willett"
    reform_bridges: bool = False
    front_eps: tuple = DEFAULT_FRONT_EPS
    front_criterion: str = "two-sided"
    dt: float = None
    t_max: float = 2e-4
    seed: int = 0
    noise: float = 0.0
    naive_spacing: bool = False
    allow_extrapolation: bool = False

    def to_dict(self):
        d = dataclasses.asdict(self)
        d["front_eps"] = list(self.front_eps)
        return d


@dataclass(frozen=True)
class OutputOptions:
    """Options that change what is written, never the numbers of a run."""
    out: str = None
    snapshot_every: int = 200
    vtk_every: int = 0
    picture: bool = False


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
    "capillary": ("LAW", "capillary force law: " + ", ".join(CAPILLARY_LAWS)),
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
    "allow_extrapolation": (None, "run the Bagheri law outside its fit domain "
                            "(1e-6 <= V/R^3 <= 0.1, theta <= 50 deg) with a warning"),
    "out": ("DIR", "output directory (default runs/<engine>-n<N>-a<ALPHA>-<hash>); "
            "written atomically, replaced if it exists"),
    "snapshot_every": ("STEPS", "write all sphere positions every STEPS steps (>= 1)"),
    "vtk_every": ("STEPS", "write VTK files for ParaView every STEPS steps (0 = never)"),
    "picture": (None, "also draw the final configuration as final.png in the run directory"),
}
FLAGS = {name: "--" + name.replace("_", "-") for name in HELP}
FLAGS["theta_deg"] = "--theta-deg"


def _flag(name):
    return FLAGS.get(name, name)


def _number(name, text, kind=float):
    try:
        value = kind(text) if kind is float else int(str(text), 10)
    except (TypeError, ValueError):
        raise ParameterError(_flag(name), f"not {'an integer' if kind is int else 'a number'}: "
                             f"{text!r}", _valid(name)) from None
    return value


_VALID = {
    "n": f"integer, 3 <= n <= {N_MAX}",
    "alpha": "alpha > 1",
    "radius": "finite, > 0 m",
    "density": "finite, > 0 kg/m^3",
    "young": "finite, > 0 Pa",
    "poisson": "-1 < nu < 0.5",
    "theta_deg": "0 <= theta < 90 deg",
    "gamma": "finite, > 0 N/m",
    "volume": "finite, > 0 m^3",
    "dissipation": "finite, >= 0 s",
    "capillary": ", ".join(CAPILLARY_LAWS),
    "rupture": ", ".join(RUPTURE_MODELS),
    "front_eps": "numbers in (0, 1)",
    "front_criterion": ", ".join(FRONT_CRITERIA),
    "dt": "finite, > 0 s",
    "t_max": "finite, > 0 s",
    "seed": "integer >= 0",
    "noise": "finite, >= 0 m",
    "snapshot_every": "integer >= 1",
    "vtk_every": "integer >= 0",
    "out": "a writable directory path",
}


def _valid(name):
    return _VALID.get(name, "see --help")


def _require(ok, name, problem):
    if not ok:
        raise ParameterError(_flag(name), problem, _valid(name))


def _positive(name, value, allow_zero=False):
    _require(math.isfinite(value) and (value >= 0 if allow_zero else value > 0), name,
             f"got {value!r}")


def _parse_bool(name, text):
    if isinstance(text, bool):
        return text
    t = str(text).strip().lower()
    if t in ("1", "true", "yes", "on"):
        return True
    if t in ("0", "false", "no", "off", ""):
        return False
    raise ParameterError(_flag(name), f"not a boolean: {text!r}", "true/false, 1/0, yes/no")


def _parse_eps(text):
    if isinstance(text, (list, tuple)):
        items = list(text)
    else:
        items = [t for t in re.split(r"[,\s]+", str(text).strip()) if t]
    _require(items, "front_eps", "empty list")
    values = sorted({_number("front_eps", t) for t in items})
    for v in values:
        _require(math.isfinite(v) and 0 < v < 1, "front_eps", f"got {v!r}")
    return tuple(values)


def _convert(name, value):
    """Turn a string (or an already typed value) into the field's type."""
    f = {f.name: f for f in dataclasses.fields(ChainParams) + dataclasses.fields(OutputOptions)}
    if name not in f:
        raise ParameterError(name, "unknown parameter", ", ".join(sorted(f)))
    default = f[name].default
    if name == "front_eps":
        return _parse_eps(value)
    if isinstance(default, bool):
        return _parse_bool(name, value)
    if name in ("n", "seed", "snapshot_every", "vtk_every"):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        return _number(name, value, int)
    if name in ("capillary", "rupture", "front_criterion", "out"):
        return None if value is None else str(value)
    if name == "dt" and (value is None or str(value).strip().lower() in ("", "auto")):
        return None
    return _number(name, value)


def validate(p):
    """Raise ParameterError for the first invalid field of ChainParams `p`."""
    _require(3 <= p.n <= N_MAX, "n", f"got {p.n}")
    _require(math.isfinite(p.alpha) and p.alpha > 1, "alpha",
             f"got {p.alpha!r}; alpha <= 1 puts every bridge beyond rupture")
    for name in ("radius", "density", "young", "gamma", "volume"):
        _positive(name, getattr(p, name))
    _positive("dissipation", p.dissipation, allow_zero=True)
    _require(math.isfinite(p.poisson) and -1 < p.poisson < 0.5, "poisson", f"got {p.poisson!r}")
    _require(math.isfinite(p.theta_deg) and 0 <= p.theta_deg < 90, "theta_deg",
             f"got {p.theta_deg!r}")
    _require(p.capillary in CAPILLARY_LAWS, "capillary", f"unknown law {p.capillary!r}")
    _require(p.rupture in RUPTURE_MODELS, "rupture", f"unknown model {p.rupture!r}")
    _require(p.front_criterion in FRONT_CRITERIA, "front_criterion",
             f"unknown criterion {p.front_criterion!r}")
    for v in p.front_eps:
        _require(math.isfinite(v) and 0 < v < 1, "front_eps", f"got {v!r}")
    if p.dt is not None:
        _positive("dt", p.dt)
    _positive("t_max", p.t_max)
    _require(p.seed >= 0, "seed", f"got {p.seed}")
    _positive("noise", p.noise, allow_zero=True)
    if p.capillary == "bagheri":
        theta = math.radians(p.theta_deg)
        if not capillary.in_bagheri_domain(p.volume, p.radius, theta):
            v = p.volume / p.radius ** 3
            where = f"V/R^3 = {v:.4g}, theta = {p.theta_deg:g} deg"
            if not p.allow_extrapolation:
                raise ParameterError("--volume", f"Bagheri law outside its fit domain ({where}); "
                                     "pass --allow-extrapolation to run anyway",
                                     "1e-6 <= V/R^3 <= 0.1 and theta <= 50 deg")
            capillary.check_bagheri_domain(p.volume, p.radius, theta)


def validate_output(o):
    """Raise ParameterError if the output options are invalid or not writable."""
    _require(o.snapshot_every >= 1, "snapshot_every", f"got {o.snapshot_every}")
    _require(o.vtk_every >= 0, "vtk_every", f"got {o.vtk_every}")
    if o.out is not None:
        check_writable(o.out)


def check_writable(path):
    """ParameterError unless `path` could be created (or replaced) by this user."""
    target = Path(path).resolve()
    if target.exists() and not target.is_dir():
        raise ParameterError("--out", f"{path} exists and is not a directory", _valid("out"))
    parent = target.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise ParameterError("--out", f"cannot write in {parent}", _valid("out"))


@dataclass(frozen=True)
class Derived:
    """Quantities derived from ChainParams (SI, angles in rad)."""
    theta: float
    mass: float              # kg, (4/3) pi R^3 rho_s
    m_eff: float             # kg, reduced mass of two spheres
    rho: float               # N m^-3/2, Hertz constant
    damp: float              # N s m^-3/2, (3/2) A rho
    S_r: float               # m, rupture distance of the chosen model
    spacing: float           # m, centre distance d = 2R + S0, 24 significant bits
    S0: float                # m, initial gap as the engines compute it, d - 2R
    alpha: float             # effective S_r / S0
    length: float            # m, L = (n - 1) d
    law: int                 # capillary law code
    coeffs: np.ndarray = field(repr=False)
    contact_force: float = 0.0  # N, capillary force frozen for S <= 0
    table: np.ndarray = field(default=None, repr=False)
    F0: float = 0.0          # N, initial capillary force of every bridge
    work: float = 0.0        # J, integral of F_c from 0 to S_r
    v_ref: float = 0.0       # m/s, impact speed if one bridge's work became kinetic
    t_contact: float = 0.0   # s, Hertz contact time at v_ref
    dt: float = 0.0          # s, time step in use
    dt_limit: float = 0.0    # s, largest accepted time step
    dt_auto: bool = True
    extrapolated: bool = False


def exact_spacing(d, bits=SPACING_BITS):
    """Round d (m) to `bits` significant bits, so multiples and differences are exact."""
    mant, expo = math.frexp(d)
    return math.ldexp(round(mant * (1 << bits)), expo - bits)


def rupture_distance(p, theta):
    """S_r (m) of the rupture model of `p` (SPEC.md section 3, or the exact one)."""
    if p.rupture == "young-laplace":
        import young_laplace
        return float(young_laplace.rupture_distance(p.volume, p.radius, theta))
    return float(capillary.rupture_distance(p.volume, p.radius, theta, p.rupture))


def capillary_table(p, S_max, points=2001):
    """(2, points) gap/force table of the Young-Laplace law from 0 to S_max (m)."""
    return _table(p.volume, p.radius, p.theta_deg, p.gamma, S_max, points).copy()


@functools.lru_cache(maxsize=64)
def _table(volume, radius, theta_deg, gamma, S_max, points):
    import young_laplace
    S = np.linspace(0.0, S_max, points)
    return np.vstack([S, young_laplace.force_curve(S, volume, radius, math.radians(theta_deg),
                                                   gamma)])


def derive(p):
    """Derived quantities of validated ChainParams `p` (raises ParameterError for dt)."""
    theta = math.radians(p.theta_deg)
    R = p.radius
    mass = 4.0 / 3.0 * math.pi * R ** 3 * p.density
    rho = float(hertz.stiffness(p.young, p.poisson, R, R))
    S_r = rupture_distance(p, theta)
    spacing = 2 * R + S_r / p.alpha
    if not p.naive_spacing:
        spacing = exact_spacing(spacing)
    S0 = spacing - 2.0 * R
    _require(S0 < S_r, "alpha", f"effective alpha {S_r / S0!r} after rounding the spacing "
             "is not > 1")
    table = None
    if p.capillary == "young-laplace":
        table = capillary_table(p, S_r)
        if not np.all(np.isfinite(table[1])):
            raise ParameterError("--rupture", f"{p.rupture} puts S_r = {S_r:.5g} m beyond the "
                                 "largest gap at which a Young-Laplace bridge exists",
                                 "young-laplace or lian with --capillary young-laplace")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        law, coeffs, f_contact, table = capillary.prepare(p.capillary, p.volume, R, theta,
                                                          p.gamma, table)
        grid = np.linspace(0.0, S_r, 4001)[1:]
        forces = capillary.separated_kernel(grid, law, coeffs, table)
        F0 = float(capillary.separated_kernel(np.array([S0]), law, coeffs, table)[0])
    work = float(np.trapz(np.concatenate([[f_contact], forces]), dx=S_r / 4000))
    m_eff = mass / 2
    v_ref = math.sqrt(2 * work / m_eff)
    t_c = float(hertz.contact_time(v_ref, rho, m_eff))
    dt_limit = t_c / DT_LIMIT_FRACTION
    dt = t_c / DT_FRACTION if p.dt is None else p.dt
    if dt > dt_limit:
        raise ParameterError("--dt", f"{dt!r} s is above the stability limit",
                             f"0 < dt <= {dt_limit:.4g} s (Hertz contact time / "
                             f"{DT_LIMIT_FRACTION})")
    extrapolated = p.capillary == "bagheri" and not bool(
        capillary.in_bagheri_domain(p.volume, R, theta))
    return Derived(theta=theta, mass=mass, m_eff=m_eff, rho=rho, damp=1.5 * p.dissipation * rho,
                   S_r=S_r, spacing=spacing, S0=S0, alpha=S_r / S0, length=(p.n - 1) * spacing,
                   law=law, coeffs=coeffs, contact_force=float(f_contact), table=table, F0=F0,
                   work=work, v_ref=v_ref, t_contact=t_c, dt=dt, dt_limit=dt_limit,
                   dt_auto=p.dt is None, extrapolated=extrapolated)


def guard_message(step, t, dt, overlap=None):
    """The error of a run stopped by a numerical guard (overlap in m, None: non-finite)."""
    what = ("non-finite positions" if overlap is None else
            f"overlap {overlap:.3g} m > {OVERLAP_LIMIT} R")
    return (f"step {step}, t = {t:.6g} s: {what}; beyond the small overlaps of Hertz's law: "
            f"the time step dt = {dt:.4g} s is too large for this impact or the spheres are "
            "too soft")


def initial_positions(p, d):
    """Initial x (m) of the sphere centres: (i-1) d exactly, plus --noise if asked.

    The noise is uniform in [-noise, noise] on interior spheres, drawn from
    numpy's default_rng(seed), so a seed reproduces the run.
    """
    x = np.arange(p.n, dtype=float) * d.spacing
    if p.noise > 0:
        rng = np.random.default_rng(p.seed)
        x[1:-1] += rng.uniform(-p.noise, p.noise, p.n - 2)
    return x


def make(**kw):
    """ChainParams from keyword values (strings or typed), validated."""
    values = {k: _convert(k, v) for k, v in kw.items()}
    unknown = set(values) - {f.name for f in dataclasses.fields(ChainParams)}
    if unknown:
        raise ParameterError(sorted(unknown)[0], "unknown parameter",
                             ", ".join(f.name for f in dataclasses.fields(ChainParams)))
    p = ChainParams(**values)
    validate(p)
    return p


def from_mapping(mapping):
    """(ChainParams, OutputOptions) from a mapping of names to strings, validated.

    Used for parameter-table rows and sweep grids: values are parsed as data
    (numbers, names, booleans), never evaluated as Python.
    """
    out_names = {f.name for f in dataclasses.fields(OutputOptions)}
    values = {}
    for k, v in mapping.items():
        key = k.strip().lstrip("-").replace("-", "_")
        values[key] = _convert(key, v)
    o = OutputOptions(**{k: values.pop(k) for k in list(values) if k in out_names})
    p = make(**values)
    validate_output(o)
    return p, o


# --- yade-batch parameter tables, read as data --------------------------------------------

def read_table(path):
    """Rows of a yade-batch parameter table: {line number: {column: text}}.

    The format of YADE's utils.TableParamReader: '#' starts a comment, the
    first non-empty line holds column names (a trailing '!' is dropped),
    '=' repeats the value of the previous row, and a 'description' column is
    optional. Unlike YADE's readParamsFromTable, nothing is eval()'d.
    """
    try:
        lines = Path(path).read_text().splitlines()
    except OSError as exc:
        raise ParameterError("table", f"cannot read {path}: {exc.strerror}", "a readable file")
    rows, head, previous = {}, None, None
    for number, raw in enumerate(lines, start=1):
        cells = re.sub(r"#.*", "", raw).split()
        if not cells:
            continue
        if head is None:
            head = [c[:-1] if c.endswith("!") else c for c in cells]
            continue
        if len(cells) != len(head):
            raise ParameterError("table", f"{path}:{number} has {len(cells)} values for "
                                 f"{len(head)} columns", "one value per column")
        row = {}
        for col, cell in zip(head, cells):
            if cell == "=":
                if previous is None:
                    raise ParameterError("table", f"{path}:{number} uses '=' on the first row",
                                         "a value")
                cell = previous[col]
            row[col] = cell
        rows[number] = previous = row
    return rows


def table_row(spec):
    """The parameter mapping of a 'file:line' spec (as in $YADE_BATCH)."""
    path, _, line = spec.rpartition(":")
    try:
        number = int(line)
    except ValueError:
        raise ParameterError("YADE_BATCH", f"not 'table:line': {spec!r}", "file:line") from None
    rows = read_table(path)
    if number not in rows:
        raise ParameterError("YADE_BATCH", f"{path} has no parameter row on line {number}",
                             ", ".join(map(str, rows)) or "a table with rows")
    return {k: v for k, v in rows[number].items() if k != "description" and not k.startswith("!")}


# --- command line ---------------------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    """argparse that reports a mistake as one line and exits with status 2."""

    def error(self, message):
        raise ParameterError("command line", message, "see --help")


def build_parser(prog, description):
    """The argparse parser of a chain run, shared by both engines' commands."""
    parser = _Parser(prog=prog, description=description)
    defaults = {**ChainParams().to_dict(), **dataclasses.asdict(OutputOptions())}
    defaults["front_eps"] = ",".join(f"{e:g}" for e in DEFAULT_FRONT_EPS)
    for name, (metavar, text) in HELP.items():
        if metavar is None:
            parser.add_argument(_flag(name), dest=name, action="store_true", help=text)
        else:
            shown = "" if "default" in text else f" (default: {defaults[name]})"
            parser.add_argument(_flag(name), dest=name, metavar=metavar, default=None,
                                help=text + shown)
    return parser


def _glue_negative_values(argv):
    """['--radius', '-1e-6'] -> ['--radius=-1e-6']: argparse would take '-1e-6' for an option."""
    valued = {_flag(name) for name, (metavar, _) in HELP.items() if metavar is not None}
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


def parse_args(argv, prog, description, environ=os.environ):
    """(ChainParams, OutputOptions) from a command line.

    Values come from, in increasing priority: the defaults, the row of a
    yade-batch table named by $YADE_BATCH ('file:line'), the command line.
    """
    args = vars(build_parser(prog, description).parse_args(_glue_negative_values(argv)))
    mapping = table_row(environ["YADE_BATCH"]) if environ.get("YADE_BATCH") else {}
    for name, value in args.items():
        if value is not None and value is not False:
            mapping[name] = value
    return from_mapping(mapping)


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
                argv.append(_flag(name))
            continue
        if name == "front_eps":
            value = ",".join(repr(float(e)) for e in value)
        elif isinstance(value, float):
            value = repr(value)
        argv += [_flag(name), str(value)]
    return argv
