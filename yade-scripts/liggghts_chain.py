"""The cascade-crack chain on LIGGGHTS (Debian's liggghts 3.8.0), converted to a run directory.

    /usr/bin/python3 yade-scripts/liggghts_chain.py [options of chain.py] [--liggghts-model washino|easo]

What a LIGGGHTS user gets with its own liquid-bridge models: the deck is
generated from the chain's parameters (cgs units), LIGGGHTS runs it in a
working directory inside the run's hidden temporary directory, driven chunk
by chunk through its standard input, and its per-step dumps (positions,
velocities, and the pair list with the force LIGGGHTS applies) are converted
into this project's run directory: events.csv, snapshots.npy, final.csv,
summary.json with the schema of every other engine (engine "liggghts" for
washino/capillary/viscous, "liggghts-easo" for easo/capillary/viscous).
How the deck is built, the conventions and what differs from the paper's
model: docs/liggghts.md. Exit status: 0 done, 1 LIGGGHTS missing or output
failed, 2 bad input (one line on stderr, nothing written), 3 LIGGGHTS failed,
timed out or a numerical guard stopped the run (no run directory).
"""
import dataclasses
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import numpy as np  # noqa: E402

import capillary  # noqa: E402
from model import chain_rules, command, engines, fragments  # noqa: E402
import hertz  # noqa: E402
from model import options, outcome, parameters, provenance, rundir  # noqa: E402
from errors import NumericalError, ParameterError  # noqa: E402

LIGGGHTS = "/usr/bin/liggghts"
PROG = "/usr/bin/python3 yade-scripts/liggghts_chain.py"
SCRIPT = "yade-scripts/liggghts_chain.py"
DESCRIPTION = ("The cascade-crack chain run by LIGGGHTS 3.8.0 (pair gran, model hertz, cohesion "
               "washino/capillary/viscous or easo/capillary/viscous, cgs units) and converted "
               "into a run directory. Options as chain.py; --capillary must be rabinovich and "
               "--rupture lian (what LIGGGHTS does; both are the defaults here), bridges "
               "always re-form (LIGGGHTS's behaviour).")
MODELS = ("washino", "easo")
ENGINE_OF = {"washino": "liggghts", "easo": "liggghts-easo"}
COHESION = {"washino": "washino/capillary/viscous", "easo": "easo/capillary/viscous"}
CAPILLARY_OF = {"washino": "rabinovich", "easo": "soulie"}  # the law LIGGGHTS applies

# cgs: the unit system in which LIGGGHTS handles these micro-spheres (SI fails, docs/liggghts.md)
CM, DYN, BARYE, DYN_PER_CM, G_PER_CM3, CM3 = 100.0, 1e5, 10.0, 1000.0, 1e-3, 1e6
# LIGGGHTS writes 1000 (4/3) pi r^3 as this literal (cohesion_model_*_capillary_viscous.h)
LIGGGHTS_4000_3 = 1333.333333
TOUCH_OVERLAP = 1e-9          # m, overlap of the easo touch-then-separate start
WASHINO_LB_FRACTION = 0.5     # lbVolumeFraction: V_bond = 0.5 (V_i + V_j) = V_i
MIN_SEPARATION_RATIO = 1.01   # only the viscous force uses it; the viscosity is 0
SKIN_RADII = 0.2              # neighbour skin in radii
LINES_PER_CHUNK = 200_000     # dumped atom lines per chunk of steps
SETUP_TIMEOUT = 120.0         # s of wall time for LIGGGHTS to start and answer
CHUNK_TIMEOUT = 600.0         # s of wall time for one chunk
EXIT_TIMEOUT = 30.0
KIND_ORDER = chain_rules.EVENT_RANK


class LiggghtsError(RuntimeError):
    """LIGGGHTS failed, timed out or did something the conversion cannot follow."""


# --- input ----------------------------------------------------------------------------------

def parse(argv, environ=os.environ):
    """(ChainParams, OutputOptions, model) of a LIGGGHTS command line; ParameterError for
    bad input. The constraints (LIGGGHTS's own law, Lian's rupture distance, bridges
    that re-form) are the engine records' (model/engines.py)."""
    params, output, engine = options.parse_args(argv, PROG, DESCRIPTION, environ,
                                                family=engines.family(SCRIPT))
    return params, output, engine.selector[1]


# --- the laws as LIGGGHTS 3.8.0 evaluates them (SI) -------------------------------------------

def effective_angle(theta_entered_deg):
    """The angle (rad) LIGGGHTS 3.8.0 uses for two spheres of one type entered at
    theta_entered_deg: 0.5 theta_i theta_j (radians), not the documented mean."""
    t = theta_entered_deg * math.pi / 180.0
    return 0.5 * t * t


def entered_angle_deg(theta):
    """The contactAngle (degrees) to enter so that LIGGGHTS 3.8.0 uses theta (rad)."""
    return math.degrees(math.sqrt(2.0 * theta))


def soulie_force(S, V, R, theta, gamma):
    """Capillary force (N) of LIGGGHTS's easo/capillary/viscous (Soulie et al. 2006, eqs.
    13-14) for two spheres of radius R, bridge volume V, angle theta (rad); S <= 0: the
    contact value LIGGGHTS applies (no gap dependence)."""
    S = np.asarray(S, dtype=float)
    vs = V / R ** 3
    a = -1.1 * vs ** -0.53
    b = (-0.148 * math.log(vs) - 0.96) * theta * theta - 0.0082 * math.log(vs) + 0.48
    c = 0.0018 * math.log(vs) + 0.078
    out = math.pi * gamma * R * (np.exp(a * np.maximum(S, 0.0) / R + b) + c)
    return out[()] if out.ndim == 0 else out


def washino_force(S, V, R, theta, gamma):
    """Capillary force (N) of LIGGGHTS's washino/capillary/viscous: Rabinovich 2005 with
    r_eff = R/2 (capillary.rabinovich_force); S <= 0: LIGGGHTS's contact branch
    2 pi r_eff gamma cos(theta) (1 - S sqrt(pi r_eff / (2 V))) (Rabinovich eq. A11)."""
    S = np.asarray(S, dtype=float)
    r_eff = 0.5 * R
    sep = S > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        f_sep = capillary.force(np.where(sep, S, 1.0), "rabinovich", V, r_eff, theta, gamma)
    f_con = 2 * math.pi * r_eff * gamma * math.cos(theta) * (
        1 - S * math.sqrt(math.pi * r_eff / (2 * V)))
    out = np.where(sep, f_sep, f_con)
    return out[()] if out.ndim == 0 else out


LAWS = {"washino": washino_force, "easo": soulie_force}


# --- the setup: every number the deck needs -------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Setup:
    """A LIGGGHTS chain: the model, the numbers of its deck (cgs) and the derived values of
    the law LIGGGHTS applies (SI, in `derived`)."""
    model: str
    derived: object              # parameters.Derived with LIGGGHTS's law and rupture distance
    R: float                     # cm
    x: tuple                     # cm, initial centres
    theta_entered_deg: float
    theta_eff: float             # rad, what LIGGGHTS uses
    liquid_content: float        # surfaceLiquidContentInitial as LIGGGHTS stores it (fraction)
    lb_fraction: float           # lbVolumeFraction (washino)
    bond1000: float              # LIGGGHTS's volBond1000 (1000 V_bond in cm^3)
    bridge_volume: float         # m^3, V_bond
    S_r: float                   # cm, LIGGGHTS's distMax
    max_separation_ratio: float
    restitution: float
    young: float                 # dyn/cm^2
    density: float               # g/cm^3
    gamma: float                 # dyn/cm
    dt: float                    # s
    k_max: int                   # the step at which t >= t_max
    exact: bool                  # positions exact multiples of the spacing, in m and cm


def _vol1000(R, content):
    """LIGGGHTS's volLi1000 = 1333.333333 pi r^3 content, in its order of operations."""
    return LIGGGHTS_4000_3 * math.pi * R * R * R * content


def bridge_liquid(model, V_cm3, R):
    """(liquid content, lbVolumeFraction, volBond1000): the per-sphere liquid whose bridge
    LIGGGHTS makes V_cm3 (cm^3) big.

    The content is a fraction of the sphere volume (the documentation says percent) and
    LIGGGHTS stores it through sprintf("%e"), 7 digits: it is rounded here the same way.
    washino: V_bond = lbVolumeFraction (V_i + V_j) (modifyLbVolume on), and the fraction
    absorbs the rounding; easo: V_bond = sum of 0.5 V_i (1 - sqrt(1 - R_j^2/(R_i + R_j)^2)),
    a fixed geometry, so V_bond is V_cm3 to 7 digits.
    """
    if model == "washino":
        f = WASHINO_LB_FRACTION
        content = float("%e" % (V_cm3 * 1000.0 / (2.0 * f * _vol1000(R, 1.0))))
        vl = _vol1000(R, content)
        f = V_cm3 * 1000.0 / (vl + vl)
        return content, f, (vl + vl) * f
    share = 1.0 - math.sqrt(1.0 - R * R / ((R + R) * (R + R)))
    content = float("%e" % (V_cm3 * 1000.0 / (2.0 * 0.5 * share * _vol1000(R, 1.0))))
    a = 0.5 * _vol1000(R, content) * share
    return content, None, a + a


def prepare(params, derived, output, model):
    """The Setup of a run (ParameterError for input LIGGGHTS cannot run)."""
    if params.poisson < 0:
        raise ParameterError("--poisson", f"{params.poisson!r}: LIGGGHTS requires "
                             "0 <= poissonsRatio <= 0.5", "0 <= nu < 0.5")
    R = params.radius * CM
    theta_in = entered_angle_deg(derived.theta)
    theta_eff = effective_angle(theta_in)
    content, lb, bond1000 = bridge_liquid(model, params.volume * CM3, R)
    if not bond1000 >= 1e-14:  # hard-coded in both models: smaller bridges pull with 0
        raise ParameterError("--volume", f"{params.volume!r} m^3: LIGGGHTS ignores bridges "
                             "below 1e-17 cm^3 (volBond1000 < 1e-14, hard-coded)",
                             "V >= 1e-23 m^3")
    s_r = (1.0 + 0.5 * theta_eff) * math.cbrt(bond1000) * 0.1  # LIGGGHTS's distMax (cm)
    V = bond1000 / 1000.0 / CM3
    law = LAWS[model]
    S_r = s_r / CM
    grid = np.linspace(0.0, S_r, 4001)
    forces = law(np.maximum(grid, S_r * 1e-12), V, params.radius, theta_eff, params.gamma)
    work = float(np.trapz(forces, grid))
    F0 = float(law(derived.S0, V, params.radius, theta_eff, params.gamma))
    f_contact = float(law(0.0, V, params.radius, theta_eff, params.gamma))
    v_ref = math.sqrt(2.0 * work / derived.m_eff)
    t_c = float(hertz.contact_time(v_ref, derived.rho, derived.m_eff))
    dt = t_c / parameters.DT_FRACTION if params.dt is None else params.dt
    dt_limit = t_c / parameters.DT_LIMIT_FRACTION
    if not dt <= dt_limit:
        raise ParameterError("--dt", f"{dt!r} s is above the stability limit",
                             f"0 < dt <= {dt_limit:.4g} s (Hertz contact time / "
                             f"{parameters.DT_LIMIT_FRACTION} for LIGGGHTS's {model} bridge)")
    if not 0 < derived.S0 < S_r:
        raise ParameterError("--alpha", f"S0 = {derived.S0!r} m is not below LIGGGHTS's "
                             f"rupture distance {S_r!r} m", "alpha > 1")
    if not all(map(math.isfinite, (work, F0, f_contact, t_c))) or not F0 > 0:
        raise ParameterError("--volume", f"LIGGGHTS's {model} law is not finite here "
                             f"(F0 = {F0!r} N)", "physical V, R and theta")
    try:
        e = (1.0 if params.dissipation == 0 else
             float(hertz.restitution(params.dissipation, v_ref, derived.rho, derived.m_eff)))
    except RuntimeError:  # the collision never ends: overdamped
        raise ParameterError("--dissipation", f"{params.dissipation!r} s: no restitution at "
                             f"{v_ref:.4g} m/s (overdamped)", "a smaller A") from None
    if not e > 0.05:
        raise ParameterError("--dissipation", f"{params.dissipation!r} s: restitution {e:.4g} "
                             f"at {v_ref:.4g} m/s", "a smaller A: LIGGGHTS requires "
                             "0.05 < coefficientRestitution <= 1")
    d = dataclasses.replace(derived, S_r=S_r, alpha=S_r / derived.S0, F0=F0,
                            contact_force=f_contact, work=work, v_ref=v_ref, t_contact=t_c,
                            dt=dt, dt_limit=dt_limit)
    parameters.check_work(params, d, output.max_work)
    x_m = parameters.initial_positions(params, derived)
    x = tuple(float(v) * CM for v in x_m)
    exact = all(a / CM == b for a, b in zip(x, x_m.tolist()))
    k_max = max(1, math.ceil(params.t_max / dt))
    while (k_max - 1) * dt >= params.t_max and k_max > 1:
        k_max -= 1
    while k_max * dt < params.t_max:
        k_max += 1
    return Setup(model=model, derived=d, R=R, x=x, theta_entered_deg=theta_in,
                 theta_eff=theta_eff, liquid_content=content, lb_fraction=lb,
                 bond1000=bond1000, bridge_volume=V, S_r=s_r,
                 max_separation_ratio=1.0 + s_r / R, restitution=min(e, 1.0),
                 young=params.young * BARYE, density=params.density * G_PER_CM3,
                 gamma=params.gamma * DYN_PER_CM, dt=dt, k_max=k_max, exact=exact)


# --- the deck -------------------------------------------------------------------------------

def pair_style(model):
    extra = " modifyLbVolume on" if model == "washino" else ""
    return (f"pair_style gran model hertz tangential no_history cohesion {COHESION[model]}"
            f"{extra} limitForce on")


def deck_header(setup, params, n, xlo, xhi):
    """Units, box, materials, pair style and time step of a deck (cgs)."""
    s, R = setup, setup.R
    half = 3.0 * R
    e = repr(s.restitution)
    lines = [
        f"# generated by yade-scripts/liggghts_chain.py: n = {n}, alpha = {params.alpha!r}, "
        f"model {s.model}",
        "units cgs",
        "atom_style granular",
        "atom_modify map array",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        "processors 1 1 1",
        "hard_particles yes",
        "soft_particles yes",
        f"region box block {xlo!r} {xhi!r} {-half!r} {half!r} {-half!r} {half!r} units box",
        "create_box 2 box",
        f"neighbor {SKIN_RADII * R!r} bin",
        "neigh_modify delay 0",
        f"fix m1 all property/global youngsModulus peratomtype {s.young!r} {s.young!r}",
        f"fix m2 all property/global poissonsRatio peratomtype {params.poisson!r} "
        f"{params.poisson!r}",
        f"fix m3 all property/global coefficientRestitution peratomtypepair 2 {e} {e} {e} {e}",
        "fix m4 all property/global coefficientFriction peratomtypepair 2 0.0 0.0 0.0 0.0",
        f"fix m5 all property/global surfaceTension scalar {s.gamma!r}",
        f"fix m6 all property/global contactAngle peratomtype {s.theta_entered_deg!r} "
        f"{s.theta_entered_deg!r}",
        "fix m7 all property/global fluidViscosity scalar 0.0",
        f"fix m8 all property/global minSeparationDistanceRatio scalar {MIN_SEPARATION_RATIO!r}",
        f"fix m9 all property/global maxSeparationDistanceRatio scalar "
        f"{s.max_separation_ratio!r}",
        f"fix m10 all property/global surfaceLiquidContentInitial scalar {s.liquid_content!r}",
    ]
    if s.model == "washino":
        lines.append(f"fix m11 all property/global lbVolumeFraction scalar {s.lb_fraction!r}")
    lines += [pair_style(s.model), "pair_coeff * *", f"timestep {s.dt!r}"]
    return lines


def chain_deck(setup, params, cut=True):
    """The setup deck of the chain: spheres, fixed ends, 1D motion, the cut bridge 1
    (cut=False: every bridge, for the test of the exact equilibrium).

    washino (bridges exist wherever the gap is below S_r, no contact needed):
    sphere 1 is of type 2 and excluded from every pair interaction, so bridge 1
    never exists; a cohesionless Hertz plane at x_1 + R stands in for its surface.
    easo (a bridge forms only at contact): spheres 2..n are put in a touching row
    (overlap TOUCH_OVERLAP), one `run 0` lets the model create their bridges,
    then they are moved to the equilibrium positions; sphere 1, never touched,
    has no bridge.
    """
    s, R, n = setup, setup.R, params.n
    x = s.x
    xlo, xhi = x[0] - 3.0 * R, x[-1] + 3.0 * R
    lines = deck_header(s, params, n, xlo, xhi)
    if s.model == "easo":
        touch = 2.0 * R - TOUCH_OVERLAP * CM
        first = 1 if cut else 0  # the first sphere of the touching row
        start = list(x[:first]) + [x[first] + i * touch for i in range(n - first)]
    else:
        start = list(x)
    for i, xi in enumerate(start):
        kind = 2 if (i == 0 and s.model == "washino" and cut) else 1
        lines.append(f"create_atoms {kind} single {xi!r} 0.0 0.0 units box")
    lines += [
        f"set atom * diameter {2.0 * R!r} density {s.density!r}",
        f"group ends id 1 {n}",
        "group mobile subtract all ends",
        "fix frz ends freeze",
        "fix integr all nve/sphere",
        "fix oned mobile setforce NULL 0.0 0.0",
    ]
    if s.model == "washino" and cut:
        lines += ["neigh_modify exclude type 1 2",
                  f"fix wall1 mobile wall/gran model hertz tangential no_history "
                  f"primitive type 1 xplane {x[0] + R!r} limitForce on"]
    lines += ["compute pl all pair/gran/local id force",
              "thermo_style custom step atoms",
              "thermo 1000000000"]
    if s.model == "easo":
        lines += ["run 0"]
        lines += [f"set atom {i + 1} x {xi!r}" for i, xi in enumerate(x) if xi != start[i]]
        lines += ["velocity all set 0.0 0.0 0.0"]
    return "\n".join(lines) + "\n"


def chunk_commands(index, steps, forces=False):
    """Dump every step of the next `steps` steps into a_<index>.txt (atoms: id x vx, and fx
    if `forces`) and p_<index>.txt (pairs: ids and the force LIGGGHTS applies).

    Chunks after the first run with `pre no`: a setup would recompute the forces with
    the full-step velocities (the contact damping differs from the half-step ones of
    velocity Verlet), so the trajectory would depend on where the chunks end.
    """
    cols, fmt = ("id x vx fx", "%d %.17g %.17g %.17g") if forces else ("id x vx", "%d %.17g %.17g")
    return "\n".join([
        f"dump da all custom 1 a_{index}.txt {cols}",
        f'dump_modify da format "{fmt}" sort id',
        f"dump dp all local 1 p_{index}.txt c_pl[1] c_pl[2] c_pl[4]",
        'dump_modify dp format "%.17g %.17g %.17g"',
        f"run {steps}" + ("" if index == 0 else " pre no post no"),
        "undump da",
        "undump dp",
    ]) + "\n"


# --- LIGGGHTS as a process ------------------------------------------------------------------

class Liggghts:
    """One LIGGGHTS process in `work`, fed commands through its standard input. Every batch
    of commands (submit) ends with `print ... file mark_<k>.txt`; wait(k) returns once that
    file is written, so the next batch can run while the last one's dumps are read."""

    def __init__(self, work, binary=LIGGGHTS):
        self.work = Path(work)
        self.work.mkdir(parents=True, exist_ok=True)
        self.log = self.work / "log.liggghts"
        self.err = open(self.work / "stderr.txt", "w")
        self.marks = 0
        self.started = time.perf_counter()
        try:
            self.proc = subprocess.Popen(
                [binary, "-echo", "none", "-screen", "none", "-log", str(self.log), "-nocite"],
                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self.err,
                cwd=self.work, text=True)
        except OSError as exc:
            self.err.close()
            raise LiggghtsError(f"cannot start {binary}: {exc.strerror or exc}") from None

    def failure(self):
        """The last ERROR line of LIGGGHTS's log (or of its stderr), else a description."""
        for path in (self.work / "log.run", self.log, self.work / "stderr.txt"):
            try:
                lines = path.read_text(errors="replace").splitlines()
            except OSError:
                continue
            errs = [ln.strip() for ln in lines if "ERROR" in ln]
            if errs:
                return errs[-1]
        code = self.proc.poll()
        return f"LIGGGHTS exited with status {code}" if code is not None else "no answer"

    def submit(self, text, what):
        """Send `text` and a marker; returns the marker's number for wait()."""
        k = self.marks
        self.marks += 1
        try:
            self.proc.stdin.write(text + f'print "mark {k}" file mark_{k}.txt\n')
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            raise LiggghtsError(f"{what}: {self.failure()}") from None
        return k

    def wait(self, k, timeout, what):
        """Wait until LIGGGHTS has done batch k (LiggghtsError if it fails or times out)."""
        mark = self.work / f"mark_{k}.txt"
        deadline = time.monotonic() + timeout
        pause = 0.0005
        while True:
            try:
                if mark.read_text().strip():
                    mark.unlink()
                    return
            except OSError:
                pass
            if self.proc.poll() is not None:
                raise LiggghtsError(f"{what}: {self.failure()}")
            if time.monotonic() > deadline:
                raise LiggghtsError(f"{what}: no answer from LIGGGHTS within {timeout:g} s")
            time.sleep(pause)
            pause = min(2 * pause, 0.005)

    def send(self, text, timeout, what):
        """submit() and wait()."""
        self.wait(self.submit(text, what), timeout, what)

    def version(self):
        try:
            head = self.log.read_text(errors="replace").splitlines()[0]
        except (OSError, IndexError):
            return None
        m = re.search(r"Version\s+([^,)]+)", head)
        return m.group(1).strip() if m else head.strip()

    def close(self, finish=False):
        """End LIGGGHTS: with `finish`, EOF on its input and wait; else (or if it lingers)
        kill it. Never raises."""
        try:
            if self.proc.poll() is None:
                try:
                    self.proc.stdin.close()
                except OSError:
                    pass
                if not finish:
                    self.proc.kill()
                try:
                    self.proc.wait(timeout=EXIT_TIMEOUT)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait()
        finally:
            self.err.close()


# --- reading the dumps ----------------------------------------------------------------------

def _numbers(lines):
    """The numbers of text lines as one float array (numpy's C parser)."""
    text = " ".join(lines)
    return np.fromstring(text, sep=" ") if text.strip() else np.zeros(0)


def read_atoms(path, n):
    """(steps, x, vx, fx or None) of a `dump custom ... id x vx [fx]` file, n atoms a step."""
    lines = Path(path).read_text().splitlines()
    block = 9 + n
    if not lines or len(lines) % block:
        raise LiggghtsError(f"{Path(path).name}: truncated dump ({len(lines)} lines)")
    cols = len(lines[8].split()) - 2  # "ITEM: ATOMS id x vx [fx]"
    steps = np.array([int(s) for s in lines[1::block]], dtype=np.int64)
    body = []
    for b in range(len(steps)):
        body.extend(lines[b * block + 9:(b + 1) * block])
    data = _numbers(body)
    if data.size != len(steps) * n * cols:
        raise LiggghtsError(f"{Path(path).name}: unreadable dump")
    data = data.reshape(len(steps), n, cols)
    if not np.array_equal(data[0, :, 0], np.arange(1, n + 1)):
        raise LiggghtsError(f"{Path(path).name}: atoms missing or out of order")
    return steps, data[:, :, 1], data[:, :, 2], data[:, :, 3] if cols > 3 else None


def read_pairs(path):
    """(steps, counts, id1, id2, fx) of a `dump local` of compute pair/gran/local id force."""
    lines = Path(path).read_text().splitlines()
    steps, counts, body = [], [], []
    i = 0
    while i < len(lines):
        if lines[i] != "ITEM: TIMESTEP":
            raise LiggghtsError(f"{Path(path).name}: unexpected line {lines[i]!r}")
        steps.append(int(lines[i + 1]))
        count = int(lines[i + 3])
        counts.append(count)
        body.extend(lines[i + 9:i + 9 + count])
        i += 9 + count
    data = _numbers(body)
    if data.size != 3 * sum(counts):
        raise LiggghtsError(f"{Path(path).name}: unreadable dump")
    data = data.reshape(-1, 3)
    return (np.array(steps, dtype=np.int64), np.array(counts, dtype=np.int64),
            data[:, 0].astype(np.int64), data[:, 1].astype(np.int64), data[:, 2])


def bridge_table(counts, id1, id2, fx, n):
    """(exists, F, others): per step and bridge (0-based) whether LIGGGHTS lists the pair
    (a bridge or a contact) and the force it applies (dyn, > 0 pulls together); others:
    pairs that are not neighbours (none in a 1D chain)."""
    m = counts.size
    row = np.repeat(np.arange(m), counts)
    lo, hi = np.minimum(id1, id2), np.maximum(id1, id2)
    neighbour = hi == lo + 1
    exists = np.zeros((m, n - 1), dtype=bool)
    F = np.zeros((m, n - 1))
    b = lo[neighbour] - 1
    r = row[neighbour]
    exists[r, b] = True
    # the listed force acts on id1: on the left sphere, +x pulls the pair together
    F[r, b] = np.where(id1[neighbour] < id2[neighbour], fx[neighbour], -fx[neighbour])
    return exists, F, int(np.count_nonzero(~neighbour))


# --- the conversion -------------------------------------------------------------------------

class Converter:
    """Turns LIGGGHTS's per-step states into the run directory's events and snapshots, and
    decides when the run ends (docs/liggghts.md: the end rule)."""

    def __init__(self, params, setup, writer, snapshot_every):
        self.p, self.s, self.writer, self.every = params, setup, writer, snapshot_every
        n = params.n
        self.n = n
        self.two_r = 2.0 * setup.R
        self.eps = np.asarray(params.front_eps, dtype=float)
        self.two_sided = params.front_criterion == "two-sided"
        self.reached = np.zeros((self.eps.size, n - 1), dtype=bool)
        self.front_t = np.full((self.eps.size, n - 1), np.nan)
        self.rupture_t = np.full(n - 1, np.nan)
        self.last_step = -1
        self.exists = self.S = self.contact = self.F0 = None
        self.n_ruptures = self.n_reformed = self.n_contact_events = 0
        self.t_last_rupture = None
        self.fragments_last_rupture = None
        self.first_ruptures = {}
        self.t0 = {}
        self.other_pairs = 0
        self.x = self.v = None
        self.end = None  # (step, ended_by)
        self.settle = params.end == "settled"
        self.paper_end_step = None
        self.fragments_paper_end = None

    # -- per chunk -----------------------------------------------------------------------
    def feed(self, steps, X, V, FA, counts, id1, id2, fx):
        """Process one chunk of dumped steps; returns the end (step, ended_by) or None."""
        keep = steps > self.last_step  # a chunk repeats the step it starts at
        steps, X, V = steps[keep], X[keep], V[keep]
        FA = None if FA is None else FA[keep]
        exists, F, others = bridge_table(counts, id1, id2, fx, self.n)
        exists, F = exists[keep], F[keep]
        self.other_pairs += others
        if steps.size == 0:
            return None
        if not np.array_equal(np.diff(steps), np.ones(steps.size - 1, dtype=np.int64)) or (
                self.last_step >= 0 and steps[0] != self.last_step + 1):
            raise LiggghtsError(f"dumps skip steps between {self.last_step} and {steps[-1]}")
        dx = X[:, 1:] - X[:, :-1]
        rsq = dx * dx
        S = np.sqrt(rsq) - self.two_r            # LIGGGHTS's dist = r - (r_i + r_j)
        contact = rsq < self.two_r * self.two_r  # LIGGGHTS's contact test
        self._guard(steps, X, S)
        if self.last_step < 0:
            self._first(steps[0], X[0], FA[0], exists[0], F[0], S[0])
        end_row, ended_by = self._find_end(steps, V, exists, contact)
        last = steps.size if end_row is None else end_row + 1
        steps, X, V, exists, F, S, contact = (a[:last] for a in
                                              (steps, X, V, exists, F, S, contact))
        self._events(steps, X, exists, F, S, contact)
        self._snapshots(steps, X, V, end_row is not None)
        self.last_step = int(steps[-1])
        self.exists, self.S, self.contact = exists[-1].copy(), S[-1].copy(), contact[-1].copy()
        self.x, self.v = X[-1] / CM, V[-1] / CM
        if end_row is not None:
            self.end = (int(steps[-1]), ended_by)
        return self.end

    def _guard(self, steps, X, S):
        bad = ~np.all(np.isfinite(X), axis=1)
        over = np.any(chain_rules.guard_violated(S, chain_rules.OVERLAP_LIMIT * self.s.R), axis=1)
        rows = np.nonzero(bad | over)[0]
        if rows.size:
            r = rows[0]
            k = int(steps[r])
            overlap = None if bad[r] else float(-S[r].min()) / CM
            raise NumericalError(chain_rules.guard_message(k, k * self.s.dt, self.s.dt, overlap))

    def _first(self, step, x, fa, exists, F, S):
        if step != 0:
            raise LiggghtsError(f"the first dump is of step {step}, not 0")
        n = self.n
        want = np.ones(n - 1, dtype=bool)
        want[0] = False
        if not np.array_equal(exists, want):
            missing = [b + 1 for b in np.nonzero(want & ~exists)[0]]
            extra = [b + 1 for b in np.nonzero(~want & exists)[0]]
            raise LiggghtsError(f"bridges at t = 0: missing {missing}, unexpected {extra}")
        law = LAWS[self.s.model]
        expected = law(S / CM, self.s.bridge_volume, self.p.radius, self.s.theta_eff,
                       self.p.gamma) * DYN
        F0 = F.copy()
        F0[0] = expected[0]  # the force the cut bridge would have had
        self.F0 = F0
        interior = np.ones(n, dtype=bool)
        interior[[0, 1, n - 1]] = False  # sphere 2 feels the cut
        rel = np.abs(F[1:] / expected[1:] - 1.0)
        self.t0 = {"max_abs_interior_net_force_N": float(np.max(np.abs(fa[interior]),
                                                               initial=0.0)) / DYN,
                   "sphere2_net_force_N": float(fa[1]) / DYN,
                   "bridge_force_N": float(F[1]) / DYN,
                   "bridge_force_expected_N": float(expected[1]) / DYN,
                   "max_rel_bridge_force_error": float(np.max(rel, initial=0.0)),
                   "n_bridges": int(exists.sum())}
        self.exists, self.S = exists.copy(), S.copy()
        self.contact = np.zeros(n - 1, dtype=bool)  # contacts from step 0 on are events
        self._emit([(0, 0.0, "cut", 0, None, x)])

    def _find_end(self, steps, V, exists, contact):
        """(row, ended_by) of the first step that ends the run in this chunk, or (None, None).

        The paper's rule holds when every bridge LIGGGHTS has is in contact; with
        --end paper the run ends there (collapsed). With --end settled it goes on until,
        in addition, no broken bridge is closing: the centre-of-mass velocities of the
        fragments on its two sides (0 for a fragment held by a fixed end) do not
        approach, so no bridge can re-form (settled). time_limit: t >= t_max.
        """
        limit = np.nonzero(steps >= self.s.k_max)[0]
        stop = limit[0] + 1 if limit.size else steps.size
        paper = ~np.any(exists & ~contact, axis=1) & (steps > 0)
        for r in np.nonzero(paper[:stop])[0]:
            if self.paper_end_step is None:
                self.paper_end_step = int(steps[r])
                self.fragments_paper_end = fragments.fragment_lengths(exists[r])
            if not self.settle:
                return int(r), "collapsed"
            if not self._closing(exists[r], V[r]):
                return int(r), "settled"
        if limit.size:
            return int(limit[0]), "time_limit"
        return None, None

    def _closing(self, exists, v):
        ids = fragments.fragment_ids(exists)
        counts = np.bincount(ids)
        vf = np.bincount(ids, weights=v) / np.maximum(counts, 1)
        vf[ids[0]] = vf[ids[-1]] = 0.0  # held by a fixed end sphere
        broken = np.nonzero(~exists)[0]
        return bool(np.any(vf[ids[broken + 1]] - vf[ids[broken]] < 0.0))

    def _events(self, steps, X, exists, F, S, contact):
        dt = self.s.dt
        ex = np.vstack([self.exists, exists])
        SS = np.vstack([self.S, S])
        ct = np.vstack([self.contact, contact])
        events = []
        gone = ex[:-1] & ~ex[1:]
        for r, b in zip(*np.nonzero(gone)):
            k = int(steps[r])
            tr = chain_rules.rupture_time(k, dt, SS[r, b], SS[r + 1, b], self.s.S_r)
            events.append((k, tr, "rupture", b, None, X[r]))
            if not math.isfinite(self.rupture_t[b]):
                self.rupture_t[b] = tr
                self.first_ruptures[int(b)] = (tr, 0.5 * (X[r, b] + X[r, b + 1]) / CM)
            self.n_ruptures += 1
            self.t_last_rupture = tr
            self.fragments_last_rupture = fragments.fragment_lengths(exists[r])
        new = ~ex[:-1] & ex[1:]
        for r, b in zip(*np.nonzero(new)):
            events.append((int(steps[r]), int(steps[r]) * dt, "reform", b, None, X[r]))
            self.n_reformed += 1
        # front: the first step at which the force LIGGGHTS applies leaves F0 by > eps
        if not self.reached.all():
            with np.errstate(divide="ignore", invalid="ignore"):
                dev = chain_rules.front_deviation(F, self.F0, self.two_sided)
            for e, eps in enumerate(self.eps):
                hit = (dev > eps) & ~self.reached[e]
                cols = np.nonzero(hit.any(axis=0))[0]
                for b in cols:
                    r = int(np.argmax(hit[:, b]))
                    t = int(steps[r]) * dt
                    self.reached[e, b] = True
                    self.front_t[e, b] = t
                    events.append((int(steps[r]), t, "front", b, float(eps), X[r]))
        changed = ct[:-1] != ct[1:]
        for r, b in zip(*np.nonzero(changed)):
            kind = "contact_start" if ct[r + 1, b] else "contact_end"
            events.append((int(steps[r]), int(steps[r]) * dt, kind, b, None, X[r]))
            self.n_contact_events += 1
        # in time order: by step, then kind, then the time (ruptures are interpolated)
        events.sort(key=lambda ev: (ev[0], KIND_ORDER[ev[2]], ev[1],
                                    -1.0 if ev[4] is None else ev[4], ev[3]))
        self._emit(events)

    def _emit(self, events):
        for k, t, kind, b, eps, x in events:
            self.writer.event(k, t, kind, int(b) + 1, eps, x[b] / CM, x[b + 1] / CM)

    def _snapshots(self, steps, X, V, ends):
        rows = list(np.nonzero(steps % self.every == 0)[0])
        if ends and (not rows or rows[-1] != steps.size - 1):
            rows.append(steps.size - 1)
        for r in rows:
            k = int(steps[r])
            self.writer.snapshot(k, k * self.s.dt, X[r] / CM, V[r] / CM)

    # -- the end ---------------------------------------------------------------------------
    def result(self, wall):
        k, ended_by = self.end
        return outcome.RunResult(steps=k, t_end=k * self.s.dt, ended_by=ended_by,
                                 intact=self.exists.copy(), x=self.x, v=self.v,
                                 rupture_t=self.rupture_t, front_t=self.front_t,
                                 n_reformed=self.n_reformed, wall_time_s=wall,
                                 paper_end_step=self.paper_end_step)

    def rupture_sequence_velocity(self):
        """m/s: slope of a least-squares line through (first rupture time, bridge midpoint),
        the speed at which the ruptures run down the chain (None with fewer than 3)."""
        if len(self.first_ruptures) < 3:
            return None
        t, x = np.array(list(self.first_ruptures.values())).T
        return float(np.polyfit(t, x, 1)[0])


def chunk_steps(n):
    return int(min(20_000, max(200, LINES_PER_CHUNK // n)))


def run_chain(params, setup, writer, snapshot_every, work, binary=LIGGGHTS):
    """Run the chain in LIGGGHTS chunk by chunk, converting as it goes; (converter, info).

    LIGGGHTS computes chunk k + 1 while chunk k's dumps are read and converted;
    it is stopped as soon as the converter finds the end of the run.
    """
    conv = Converter(params, setup, writer, snapshot_every)
    deck = chain_deck(setup, params)
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    (work / "in.chain").write_text(deck)
    lg = Liggghts(work, binary)
    size = chunk_steps(params.n)
    spans = []  # (first step, steps) of each chunk submitted
    try:
        # a new log: LIGGGHTS closes the first, whose head has the version
        lg.send("include in.chain\nlog log.run\n", SETUP_TIMEOUT, "setup")
        version = lg.version()

        def submit():
            first = spans[-1][0] + spans[-1][1] if spans else 0
            steps = min(size, setup.k_max - first)
            k = len(spans)
            spans.append((first, steps))
            return lg.submit(chunk_commands(k, steps, forces=k == 0), f"steps {first}+")

        marks = [submit()]
        k = 0
        while conv.end is None:
            first, steps = spans[k]
            lg.wait(marks[k], CHUNK_TIMEOUT, f"steps {first} to {first + steps}")
            if first + steps < setup.k_max:
                marks.append(submit())  # LIGGGHTS goes on while this chunk is converted
            a_file, p_file = work / f"a_{k}.txt", work / f"p_{k}.txt"
            a = read_atoms(a_file, params.n)
            pr = read_pairs(p_file)
            a_file.unlink()
            p_file.unlink()
            if not np.array_equal(a[0], pr[0]):
                raise LiggghtsError("atom and pair dumps of different steps")
            conv.feed(*a, *pr[1:])
            k += 1
            if conv.end is None and first + steps >= setup.k_max:
                raise LiggghtsError(f"no end by step {first + steps} (t_max)")
    finally:
        lg.close()
    return conv, {"deck": deck, "chunks": k, "chunk_steps": size, "version": version,
                  "wall_s": time.perf_counter() - lg.started}


# --- a two-sphere probe (tests, docs) -------------------------------------------------------

def probe(params, setup, gaps, binary=LIGGGHTS, work=None):
    """Forces (N) LIGGGHTS applies between two spheres at the gaps (m), visited in order.

    Sphere 1 fixed at 0, sphere 2 moved to each gap and the forces evaluated
    with `run 0` (no time step); easo bridges are first made at contact.
    Returns an array of the force on sphere 2 toward sphere 1 (0: no bridge).
    """
    import tempfile
    own = work is None
    work = Path(tempfile.mkdtemp(prefix="liggghts-probe-")) if own else Path(work)
    R = setup.R
    gaps = [float(g) * CM for g in gaps]
    lines = deck_header(setup, params, 2, -3 * R, 2 * R + max(gaps + [0.0]) + 3 * R)
    first = 2 * R - TOUCH_OVERLAP * CM if setup.model == "easo" else 2 * R + gaps[0]
    lines += ["create_atoms 1 single 0.0 0.0 0.0 units box",
              f"create_atoms 1 single {first!r} 0.0 0.0 units box",
              f"set atom * diameter {2 * R!r} density {setup.density!r}",
              "group one id 1", "fix frz one freeze", "fix integr all nve/sphere",
              "variable f equal fx[2]",
              "thermo_style custom step atoms", "thermo 1000000000"]
    if setup.model == "easo":
        lines.append("run 0")
    out = work / "forces.txt"
    for g in gaps:
        lines += [f"set atom 2 x {2 * R + g!r}", "run 0", 'print "${f}" append forces.txt']
    lg = Liggghts(work, binary)
    try:
        lg.send("\n".join(lines) + "\n", SETUP_TIMEOUT, "probe")
        values = np.array([float(v) for v in out.read_text().split()])
    finally:
        lg.close(finish=True)
        if own:
            shutil.rmtree(work, ignore_errors=True)
    return -values / DYN


# --- output ---------------------------------------------------------------------------------

def liggghts_notes(params, setup, conv, info):
    s, d = setup, setup.derived
    force0 = conv.t0.get("max_abs_interior_net_force_N")
    model = s.model
    notes = [
        f"LIGGGHTS {info.get('version') or '3.8.0'}: pair gran model hertz, cohesion "
        f"{COHESION[model]}, cgs units, converted from its per-step dumps (positions, "
        "velocities, and the pairs and forces of compute pair/gran/local); not the paper's "
        "model, differences below",
        ("capillary force: Rabinovich et al. 2005 with r_eff = R/2 (washino), not Bagheri "
         f"2024; F0 = {d.F0:.5g} N at S0" if model == "washino" else
         "capillary force: Soulie et al. 2006 (easo), not Bagheri 2024; "
         f"F0 = {d.F0:.5g} N at S0"),
        f"bridges form and break at Lian's distance S_r = (1 + theta/2) V^(1/3) = "
        f"{d.S_r:.6g} m (alpha is relative to it), not Willett's",
        ("no lasting rupture: a washino bridge exists whenever the gap is below S_r, so a "
         "broken bridge re-forms as soon as its spheres come back within S_r, without "
         "contact" if model == "washino" else
         "no lasting rupture: an easo bridge re-forms whenever its spheres touch again"),
        f"contact angle: LIGGGHTS 3.8.0 uses theta_i theta_j / 2 (radians) where its "
        f"documentation says the mean; contactAngle {s.theta_entered_deg:.6g} deg is entered "
        f"so that the angle in use is {math.degrees(s.theta_eff):.6g} deg",
        f"contact: LIGGGHTS's Hertz (stiffness rho as the project's), damping proportional to "
        f"delta^(1/4) v_n (restitution {s.restitution:.4f} at every speed: the project's "
        f"A = {params.dissipation:g} s gives it at v_ref = {d.v_ref:.4g} m/s only), "
        "limitForce on; the capillary force stays on in contact"
        + (" (Rabinovich eq. A11, growing with the overlap)" if model == "washino" else
           " (Soulie's contact value)"),
        ("cut bridge 1: sphere 1 is excluded from every pair interaction (neigh_modify "
         "exclude), a cohesionless Hertz plane at x_1 + R stands in for its surface"
         if model == "washino" else
         "bridges made by touch-then-separate: spheres 2..n touching (overlap "
         f"{TOUCH_OVERLAP:g} m), one run 0, then moved to the equilibrium positions; sphere 1 "
         "was never touched, so bridge 1 is cut"),
        f"t = 0: max interior net force {force0!r} N (exact equilibrium "
        f"{'holds' if force0 == 0 else 'does not hold'}), bridge force rel. error vs the law "
        f"{conv.t0.get('max_rel_bridge_force_error'):.2g}",
        ("end rule settled (this engine's, not the energy rule of the others): every bridge "
         "LIGGGHTS has is in contact and no broken bridge is closing (centre-of-mass velocities "
         "of the fragments on either side), so the set of bridges cannot change any more"
         if conv.settle else
         "end rule collapsed (the paper's): every bridge LIGGGHTS has is in contact; LIGGGHTS "
         "would re-form bridges later (--end settled runs on until it cannot)"),
        "velocities are LIGGGHTS's velocity-Verlet v(t_k), not YADE's v(t_k - dt/2); front "
        "from the total pair force LIGGGHTS applies (capillary + contact)",
    ]
    if conv.fragments_last_rupture is not None:
        notes.append(f"{conv.n_ruptures} ruptures and {conv.n_reformed} re-formations in all; "
                     f"at the last rupture (t = {conv.t_last_rupture:.4g} s) the fragments were "
                     + " ".join(map(str, conv.fragments_last_rupture))
                     + "; fragments and broken fraction are those of the final state")
    return notes


def linear_front_velocity(params, setup):
    """v* (m/s) of the linear front theory (contact-laws/front_linear.py) for the law
    LIGGGHTS applies: its slope F'(S0) by a central difference (None if unavailable)."""
    try:
        import front_linear
    except ImportError:
        return None
    d, s = setup.derived, setup
    law = LAWS[s.model]
    h = 1e-4 * d.S0
    f = [float(law(d.S0 + k * h, s.bridge_volume, params.radius, s.theta_eff, params.gamma))
         for k in (-2, -1, 1, 2)]
    slope = (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h)
    try:
        return float(front_linear.spreading_speed(slope, d.mass, d.spacing))
    except (ParameterError, AttributeError, TypeError):
        return None


def liggghts_info(params, setup, conv, info):
    s = setup
    return {
        "version": info.get("version"), "binary": LIGGGHTS, "model": s.model,
        "capillary_law": CAPILLARY_OF[s.model], "pair_style": pair_style(s.model),
        "units": "cgs", "deck": info["deck"],
        "contact_angle_entered_deg": s.theta_entered_deg,
        "contact_angle_effective_deg": math.degrees(s.theta_eff),
        "surface_liquid_content": s.liquid_content, "lb_volume_fraction": s.lb_fraction,
        "bridge_volume_m3": s.bridge_volume, "rupture_distance_m": s.S_r / CM,
        "max_separation_distance_ratio": s.max_separation_ratio,
        "restitution": s.restitution, "restitution_matched_at_m_s": s.derived.v_ref,
        "exact_positions": s.exact, "t0_check": conv.t0,
        "n_ruptures_total": conv.n_ruptures, "n_reformed": conv.n_reformed,
        "n_contact_events": conv.n_contact_events,
        "t_last_rupture": conv.t_last_rupture,
        "fragment_lengths_at_last_rupture": conv.fragments_last_rupture,
        "n_fragments_at_last_rupture": (None if conv.fragments_last_rupture is None
                                        else len(conv.fragments_last_rupture)),
        "rupture_sequence_velocity": conv.rupture_sequence_velocity(),
        "paper_end_step": conv.paper_end_step,
        "fragment_lengths_at_paper_end": conv.fragments_paper_end,
        "front_velocity_linear": linear_front_velocity(params, setup),
        "non_neighbour_pairs": conv.other_pairs,
        "chunks": info["chunks"], "chunk_steps": info["chunk_steps"],
        "liggghts_wall_s": info["wall_s"],
    }


def summary_extra(params, setup, conv, info):
    """summary.json fields of this engine: the "liggghts" block, and the fields whose
    generic value would be the project's law's, not LIGGGHTS's."""
    block = liggghts_info(params, setup, conv, info)
    extra = {"capillary": CAPILLARY_OF[setup.model], "liggghts": block}
    if block["front_velocity_linear"] is not None:
        extra["front_velocity_linear"] = block["front_velocity_linear"]
    if conv.paper_end_step is not None:  # the states are known here, re-formed or not
        k = conv.paper_end_step
        extra["paper_end"] = {"step": k, "t": k * setup.dt,
                              "fragment_lengths": conv.fragments_paper_end,
                              "n_broken": len(conv.fragments_paper_end) - 1}
    return extra


def start(params, derived, output, out, setup):
    """Run the chain in LIGGGHTS and write the run directory; the exit status."""
    if not os.access(LIGGGHTS, os.X_OK):
        print(f"error: liggghts: {LIGGGHTS} is not installed (valid: Debian's liggghts, "
              "apt-get install liggghts)", file=sys.stderr)
        return 1
    d = setup.derived
    print(command.header(d, f"LIGGGHTS {COHESION[setup.model]}, restitution "
                            f"{setup.restitution:.6g} (at {d.v_ref:.4g} m/s), contactAngle "
                            f"{setup.theta_entered_deg:.6g} deg entered"), flush=True)
    draw = None
    if output.picture:
        from model.picture import final_picture as draw
    t0 = time.perf_counter()
    with rundir.RunWriter(out, output.snapshot_format) as writer:
        work = writer.tmp / "liggghts"
        try:
            conv, info = run_chain(params, setup, writer, output.snapshot_every, work,
                                   binary=LIGGGHTS)
        except LiggghtsError as exc:
            print(f"error: liggghts: {exc}; nothing written", file=sys.stderr)
            return 3
        except NumericalError as exc:
            print(f"error: numerical: {exc}; nothing written", file=sys.stderr)
            return 3
        shutil.rmtree(work, ignore_errors=True)
        versions = provenance.versions(liggghts=info.get("version"))
        summary = outcome.finalize(
            writer, params, d, ENGINE_OF[setup.model],
            conv.result(time.perf_counter() - t0), versions, draw,
            notes=liggghts_notes(params, setup, conv, info),
            extra=summary_extra(params, setup, conv, info))
    print(outcome.describe(summary, out))
    return 0


def main(argv):
    """--liggghts-model picks the engine (model/engines.py): washino or easo."""
    return command.main([str(a) for a in argv], PROG, DESCRIPTION,
                        {name: start for name in ENGINE_OF.values()},
                        prepare=lambda p, d, o, engine: prepare(p, d, o, engine.selector[1]))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
