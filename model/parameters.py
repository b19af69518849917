"""The inputs of a chain run: defaults, valid ranges, validation, derived values.

The single place for the parameters of SPEC.md section 1 and the run options
shared by every engine, their units and valid ranges, and the quantities
derived from them (mass, Hertz constant, rupture distance, exactly
representable initial spacing, time step). Entry points parse through
options.parse_args, tables and sweeps through `from_mapping`, so a bad value
gets the same one-line ParameterError everywhere, before anything is written.
"""
import dataclasses
import functools
import math
import re
import warnings
from dataclasses import dataclass, field

import numpy as np

import capillary
import hertz
from . import rundir
from errors import ExtrapolationWarning, ParameterError

RUPTURE_MODELS = capillary.RUPTURE_MODELS
FRONT_CRITERIA = ("two-sided", "paper-literal")
POSITIONS = ("absolute", "displacements")
END_RULES = ("paper", "settled")
SETTLED_MARGIN = 0.5    # --end settled: stop once E < SETTLED_MARGIN W - (n-1)|U_min|
DEFAULT_FRONT_EPS = (1e-16, 1e-12, 1e-8, 1e-4, 1e-2)

# Bits kept in the initial sphere spacing d: with 24 significant bits every
# (i-1)*d and every difference of neighbours is exact (SPEC.md section 2).
SPACING_BITS = 24
DT_FRACTION = 50        # default dt = t_c / 50 (SPEC.md section 10)
DT_LIMIT_FRACTION = 10  # refuse dt > t_c / 10: a collision would take < 10 steps
N_MAX = 1 << 20
INT_MAX = 1 << 62       # bound of every other integer option (numpy's int64 holds it)
ALPHA_RTOL = 1e-6       # the effective alpha must be this close to the requested one
MAX_WORK = 1e11         # default bound on spheres x steps (--max-work): ~20 min of the fast engine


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
    positions: str = "absolute"
    end: str = "paper"

    def to_dict(self):
        d = dataclasses.asdict(self)
        d["front_eps"] = list(self.front_eps)
        return d


@dataclass(frozen=True)
class OutputOptions:
    """Options that change what is written, never the numbers of a run."""
    out: str = None
    snapshot_every: int = 200
    snapshot_format: str = rundir.DEFAULT_SNAPSHOT_FORMAT
    vtk_every: int = 0
    picture: bool = False
    max_work: float = MAX_WORK
    gui_speed: float = 0.12


@dataclass(frozen=True)
class RunSpec:
    """One run to do: the engine that runs it, its inputs, its output options
    (output.out: its run directory). `derived` is computed once, on first use."""
    engine: str
    params: ChainParams
    output: OutputOptions

    @property
    def out(self):
        return self.output.out

    @functools.cached_property
    def derived(self):
        return derive(self.params)


def flag(name):
    """The command-line option of parameter `name` ('theta_deg' -> '--theta-deg')."""
    return "--" + name.replace("_", "-") if name.isidentifier() else name


def _number(name, text, kind=float):
    try:
        value = kind(text) if kind is float else int(str(text), 10)
    except (TypeError, ValueError):
        raise ParameterError(flag(name), f"not {'an integer' if kind is int else 'a number'}: "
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
    "capillary": lambda: ", ".join(capillary.names()),  # the registry as it is now
    "rupture": ", ".join(RUPTURE_MODELS),
    "front_eps": "numbers in (0, 1)",
    "front_criterion": ", ".join(FRONT_CRITERIA),
    "positions": ", ".join(POSITIONS),
    "end": ", ".join(END_RULES),
    "dt": "finite, > 0 s",
    "t_max": "finite, > 0 s",
    "seed": "integer, 0 <= seed < 2^63",
    "noise": "finite, >= 0 m",
    "snapshot_every": f"integer, 1 <= STEPS <= {INT_MAX}",
    "snapshot_format": ", ".join(rundir.SNAPSHOT_FORMATS),
    "vtk_every": f"integer, 0 <= STEPS <= {INT_MAX}",
    "max_work": "finite, > 0 sphere-steps",
    "gui_speed": "finite, >= 0 us of simulated time per second",
    "out": "a new or empty directory, or a run directory to replace",
}


def _valid(name):
    valid = _VALID.get(name, "see --help")
    return valid() if callable(valid) else valid


def _require(ok, name, problem):
    if not ok:
        raise ParameterError(flag(name), problem, _valid(name))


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
    raise ParameterError(flag(name), f"not a boolean: {text!r}", "true/false, 1/0, yes/no")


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
    if name in ("capillary", "rupture", "front_criterion", "positions", "end", "out",
                "snapshot_format"):
        return None if value is None else str(value)
    if name == "dt" and (value is None or str(value).strip().lower() in ("", "auto")):
        return None
    return _number(name, value)


def validate(p):
    """Raise ParameterError for the first invalid field of ChainParams `p`."""
    _require(3 <= p.n <= N_MAX, "n", f"got {p.n}")
    _require(math.isfinite(p.alpha) and p.alpha > 1, "alpha", f"got {p.alpha!r}" + (
        "; alpha <= 1 puts every bridge beyond rupture" if p.alpha <= 1 else ""))
    for name in ("radius", "density", "young", "gamma", "volume"):
        _positive(name, getattr(p, name))
    _positive("dissipation", p.dissipation, allow_zero=True)
    _require(math.isfinite(p.poisson) and -1 < p.poisson < 0.5, "poisson", f"got {p.poisson!r}")
    _require(math.isfinite(p.theta_deg) and 0 <= p.theta_deg < 90, "theta_deg",
             f"got {p.theta_deg!r}")
    _require(p.capillary in capillary.names(), "capillary", f"unknown law {p.capillary!r}")
    _require(p.rupture in RUPTURE_MODELS, "rupture", f"unknown model {p.rupture!r}")
    _require(p.front_criterion in FRONT_CRITERIA, "front_criterion",
             f"unknown criterion {p.front_criterion!r}")
    _require(p.positions in POSITIONS, "positions", f"unknown {p.positions!r}")
    _require(p.end in END_RULES, "end", f"unknown rule {p.end!r}")
    _require(not (p.naive_spacing and p.positions == "displacements"), "positions",
             "displacements from exact lattice sites have no naive spacing")
    for v in p.front_eps:
        _require(math.isfinite(v) and 0 < v < 1, "front_eps", f"got {v!r}")
    if p.dt is not None:
        _positive("dt", p.dt)
    _positive("t_max", p.t_max)
    _require(0 <= p.seed < 1 << 63, "seed", f"got {p.seed}")
    _positive("noise", p.noise, allow_zero=True)
    if p.capillary == "bagheri":
        theta = math.radians(p.theta_deg)
        if not capillary.in_bagheri_domain(p.volume, p.radius, theta):
            with np.errstate(all="ignore"):  # numpy: R^3 may overflow to inf, never raise
                v = np.float64(p.volume) / np.float64(p.radius) ** 3
            where = f"V/R^3 = {v:.4g}, theta = {p.theta_deg:g} deg"
            # blame what is outside: the angle, or the volume (relative to the radius)
            culprit = ("--theta-deg" if capillary.in_bagheri_domain(p.volume, p.radius, 0.0)
                       else "--volume")
            if not p.allow_extrapolation:
                raise ParameterError(culprit, f"Bagheri law outside its fit domain ({where}); "
                                     "pass --allow-extrapolation to run anyway",
                                     "1e-6 <= V/R^3 <= 0.1 and theta <= 50 deg")
            capillary.check_bagheri_domain(p.volume, p.radius, theta)


def validate_output(o):
    """Raise ParameterError if the output options are invalid or not writable."""
    _require(1 <= o.snapshot_every <= INT_MAX, "snapshot_every", f"got {o.snapshot_every}")
    _require(o.snapshot_format in rundir.SNAPSHOT_FORMATS, "snapshot_format",
             f"unknown format {o.snapshot_format!r}")
    _require(0 <= o.vtk_every <= INT_MAX, "vtk_every", f"got {o.vtk_every}")
    _positive("max_work", o.max_work)
    _positive("gui_speed", o.gui_speed, allow_zero=True)
    if o.out is not None:
        check_writable(o.out)


def check_writable(path):
    """ParameterError unless a run may be written to `path` (rundir.target_problem)."""
    problem = rundir.target_problem(path)
    if problem is not None:
        raise ParameterError("--out", problem, _valid("out"))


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
    potential: np.ndarray = field(default=None, repr=False)  # J, U(S) on 4001 points of [0, S_r]
    u_min: float = 0.0       # J, minimum of capillary + Hertz energy of a collapsed bridge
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
    return float(capillary.rupture_distance(p.volume, p.radius, theta, p.rupture))


def capillary_table(p, S_max, points=2001):
    """(2, points) gap/force table of a tabulated law (capillary.table) from 0 to S_max (m),
    None for a closed-form law."""
    try:
        out = _table(p.capillary, p.volume, p.radius, p.theta_deg, p.gamma, S_max, points)
    except ParameterError as exc:
        raise ParameterError("--rupture", f"--rupture {p.rupture}: {exc.problem}",
                             "young-laplace, or lian with --capillary young-laplace") from None
    return None if out is None else out.copy()


@functools.lru_cache(maxsize=64)
def _table(law, volume, radius, theta_deg, gamma, S_max, points):
    return capillary.table(law, volume, radius, math.radians(theta_deg), gamma, S_max, points)


# what a law or formula calls a parameter -> the option the user gave
_LAW_NAMES = {"V": "volume", "v": "volume", "V/R^3": "volume", "R": "radius",
              "theta": "theta_deg", "gamma": "gamma"}
# the inputs that enter derived quantities, in the order a culprit is looked for
_PHYSICAL = ("radius", "volume", "theta_deg", "density", "young", "poisson", "gamma",
             "dissipation", "alpha", "dt")


def derive(p, table=None):
    """Derived quantities of validated ChainParams `p` (SI, Derived).

    table: for a tabulated law (--capillary young-laplace), a (2, N) gap/force table
    (m, N) to use instead of the law's own (an engine whose bridges follow another
    curve, e.g. YADE's capillary law at a fixed suction, model/suction_chain.py).

    Every failure becomes a one-line ParameterError naming the option the
    user gave: an arithmetic failure (overflow, a domain error), a
    non-finite or non-positive derived quantity (mass, Hertz constant, S_r,
    F0, contact time, dt), an effective alpha more than ALPHA_RTOL away from
    the request, noise that overlaps spheres, a dt above the stability limit.
    """
    try:
        return _checked(_derive(p, table), p)
    except ParameterError as exc:
        if exc.param.lstrip("-") in _LAW_NAMES or exc.param in ("table",):
            raise _blame(p, exc.problem) from None
        raise
    except (ArithmeticError, ValueError) as exc:
        raise _blame(p, f"derived quantities cannot be computed ({exc})") from None


def _blame(p, problem):
    """ParameterError naming the input whose default value would have made derive work."""
    defaults = ChainParams()
    changed = [f for f in _PHYSICAL if getattr(p, f) != getattr(defaults, f)]
    for name in changed:
        q = dataclasses.replace(p, **{name: getattr(defaults, name)})
        try:
            _checked(_derive(q), q)
        except (ArithmeticError, ValueError):
            continue
        return ParameterError(flag(name), f"{problem} with {flag(name)} {getattr(p, name)!r}",
                              _valid(name))
    names = ", ".join(flag(f) for f in changed) or "the defaults"
    return ParameterError(flag(changed[0]) if changed else "parameters",
                          f"{problem} (from {names})", "physical values")


def _checked(d, p):
    """d, after the checks derive() promises."""
    for name, value in (("mass", d.mass), ("rho", d.rho), ("S_r", d.S_r), ("F0", d.F0),
                        ("contact force", d.contact_force), ("work", d.work),
                        ("t_contact", d.t_contact), ("dt", d.dt)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r}")
    if not (d.S0 > 0 and abs(d.alpha / p.alpha - 1) <= ALPHA_RTOL):
        raise ParameterError("--alpha", f"S0 = S_r/alpha = {d.S0!r} m is not resolved by the "
                             f"sphere spacing: effective alpha {d.alpha!r} instead of {p.alpha!r}",
                             f"an alpha resolved to {ALPHA_RTOL:g}, which every 1 < alpha <= "
                             f"{_alpha_max(p, d):.3g} is for this radius")
    if p.noise > 0 and not 2 * p.noise < d.S0:
        raise ParameterError("--noise", f"{p.noise!r} m can make neighbours touch at t = 0",
                             f"0 <= noise < S0/2 = {d.S0 / 2:.4g} m")
    if d.dt > d.dt_limit:
        raise ParameterError("--dt", f"{d.dt!r} s is above the stability limit",
                             f"0 < dt <= {d.dt_limit:.4g} s (Hertz contact time / "
                             f"{DT_LIMIT_FRACTION})")
    return d


def _alpha_max(p, d):
    """The largest alpha whose effective value the spacing resolves to ALPHA_RTOL."""
    bits = 53 if p.naive_spacing else SPACING_BITS
    half_ulp = math.ldexp(0.5, math.frexp(d.spacing)[1] - bits)
    return d.S_r * ALPHA_RTOL / half_ulp


def check_work(params, derived, max_work):
    """ParameterError if the run could take more than max_work sphere-steps (n x t_max/dt)."""
    steps = params.t_max / derived.dt
    work = params.n * steps
    if not work <= max_work:
        raise ParameterError("--t-max", f"up to {steps:.3g} steps x {params.n} spheres = "
                             f"{work:.3g} sphere-steps (t_max / dt = {params.t_max:g} s / "
                             f"{derived.dt:.4g} s) is more than --max-work {max_work:g}",
                             "a smaller --t-max or --n, a larger --dt, or a larger --max-work")


def _derive(p, table=None):
    theta = math.radians(p.theta_deg)
    R = p.radius
    mass = 4.0 / 3.0 * math.pi * R ** 3 * p.density
    rho = float(hertz.stiffness(p.young, p.poisson, R, R))
    S_r = rupture_distance(p, theta)
    spacing = 2 * R + S_r / p.alpha
    if not p.naive_spacing:
        spacing = exact_spacing(spacing)
    S0 = spacing - 2.0 * R
    if table is None or not capillary.law(p.capillary).tabulated:
        table = capillary_table(p, S_r)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        law, coeffs, f_contact, table = capillary.prepare(p.capillary, p.volume, R, theta,
                                                          p.gamma, table)
        grid = np.linspace(0.0, S_r, 4001)[1:]
        forces = capillary.separated_kernel(grid, law, coeffs, table)
        F0 = float(capillary.separated_kernel(np.array([S0]), law, coeffs, table)[0])
    f_all = np.concatenate([[f_contact], forces])
    work = float(np.trapz(f_all, dx=S_r / 4000))
    potential = np.concatenate([[0.0], np.cumsum(0.5 * (f_all[1:] + f_all[:-1]) * (S_r / 4000))])
    # a collapsed bridge: -F_c(0) xi + (2/5) rho xi^(5/2), least at xi* = (F_c(0)/rho)^(2/3)
    xi_star = (f_contact / rho) ** (2.0 / 3.0)
    u_min = -0.6 * f_contact * xi_star
    m_eff = mass / 2
    v_ref = math.sqrt(2 * work / m_eff)
    t_c = float(hertz.contact_time(v_ref, rho, m_eff))
    dt_limit = t_c / DT_LIMIT_FRACTION
    dt = t_c / DT_FRACTION if p.dt is None else p.dt
    extrapolated = p.capillary == "bagheri" and not bool(
        capillary.in_bagheri_domain(p.volume, R, theta))
    return Derived(theta=theta, mass=mass, m_eff=m_eff, rho=rho, damp=1.5 * p.dissipation * rho,
                   S_r=S_r, spacing=spacing, S0=S0, alpha=S_r / S0, length=(p.n - 1) * spacing,
                   law=law, coeffs=coeffs, contact_force=float(f_contact), table=table, F0=F0,
                   work=work, potential=potential, u_min=float(u_min), v_ref=v_ref, t_contact=t_c, dt=dt, dt_limit=dt_limit,
                   dt_auto=p.dt is None, extrapolated=extrapolated)


def initial_positions(p, d):
    """Initial x (m) of the sphere centres: (i-1) d exactly, plus --noise if asked.

    The noise is uniform in [-noise, noise] on interior spheres, drawn from
    numpy's default_rng(seed), so a seed reproduces the run.
    """
    return np.arange(p.n, dtype=float) * d.spacing + initial_displacements(p)


def initial_displacements(p):
    """Initial displacements (m) from the lattice sites (i-1) d: the --noise, else 0."""
    u = np.zeros(p.n)
    if p.noise > 0:
        rng = np.random.default_rng(p.seed)
        u[1:-1] = rng.uniform(-p.noise, p.noise, p.n - 2)
    return u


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


def normalized(mapping):
    """The mapping with every name as its field name ('--theta-deg' -> 'theta_deg');
    ParameterError for a name given twice under two spellings."""
    out, given = {}, {}
    for k, v in mapping.items():
        key = str(k).strip().lstrip("-").replace("-", "_")
        if key in given:
            raise ParameterError(flag(key), f"given twice (as {given[key]!r} and {k!r})",
                                 "each parameter once")
        given[key] = k
        out[key] = v
    return out


def from_mapping(mapping, engine=None):
    """(ChainParams, OutputOptions) from a mapping of names to strings, validated.

    Used for command lines, parameter-table rows and sweep grids: values are
    parsed as data (numbers, names, booleans), never evaluated as Python. A
    name given twice (theta_deg and --theta-deg) is refused. With `engine` (a
    model/engines.py Engine) its defaults fill what the mapping does not give,
    and a value it cannot run is refused (Engine.check).
    """
    out_names = {f.name for f in dataclasses.fields(OutputOptions)}
    values = {key: _convert(key, v) for key, v in normalized(mapping).items()}
    if engine is not None:
        values = {**{k: _convert(k, v) for k, v in engine.defaults.items()}, **values}
    o = OutputOptions(**{k: values.pop(k) for k in list(values) if k in out_names})
    p = make(**values)
    validate_output(o)
    if engine is not None:
        engine.check(p, o)
    return p, o


