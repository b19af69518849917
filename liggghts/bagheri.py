"""The chain on this project's LIGGGHTS models (cohesion bagheri, normal hertz/brilliantov):
what a run can be asked and the numbers of its deck (SI units).

LIGGGHTS then runs the paper's model itself, so the parameters derived by
model/parameters.py (S_r, F0, the time step, ...) are the run's, unchanged:
the headers in liggghts/models/ evaluate the laws of contact-laws/ in the
same order of operations. The options the headers cannot honour are refused.
"""
import dataclasses

from errors import ParameterError
from model import parameters

from . import build
from .laws import time_limit_step

MODEL = "bagheri"
ENGINE = "liggghts-bagheri"
PAIR_STYLE = "pair_style gran model hertz/brilliantov tangential no_history cohesion bagheri"
# the laws and rupture distances the cohesion model has, and the settings that select them
# (the engine record's allowed values; tests/test_liggghts_bagheri.py keeps them equal)
LAW_SETTINGS = {"bagheri": (), "willett-analytic": ("willettAnalytic", "on"),
                "rabinovich": ("rabinovich", "on")}
RUPTURE_SETTINGS = {"willett": (), "lian": ("ruptureLian", "on")}
MAX_RANKS = 64


@dataclasses.dataclass(frozen=True)
class Setup:
    """A chain on the project's models: the project's derived values (SI) and the deck's."""
    derived: object           # parameters.Derived: what LIGGGHTS computes too
    x: tuple                  # m, initial centres (exactly the project's)
    dt: float                 # s
    k_max: int                # the step at which t >= t_max
    settings: tuple           # pair_style settings after `cohesion bagheri`
    ranks: int                # MPI ranks
    binary: str               # the project's LIGGGHTS build
    build_hash: str
    model: str = MODEL
    exact: bool = True        # SI: the deck's positions are the project's to the bit


def settings_of(params, preform_gap):
    """The pair_style settings that make the cohesion model the run's: the law, the
    rupture distance, pre-formed bridges up to preform_gap, re-forming as asked.

    formAtContact follows reformBridges: in the chain every neighbour pair is
    pre-formed or cut at t = 0, so a pair without a bridge is one whose history
    LIGGGHTS dropped (docs/liggghts.md), and it must then behave as a broken bridge."""
    onoff = "on" if params.reform_bridges else "off"
    out = [*LAW_SETTINGS[params.capillary], *RUPTURE_SETTINGS[params.rupture],
           "preformGap", repr(float(preform_gap)), "reformBridges", onoff, "formAtContact", onoff]
    if params.allow_extrapolation:
        out += ["extrapolate", "on"]
    return tuple(out)


def check(params, output, ranks):
    """ParameterError for what the engine record (model/engines.py, which refuses the laws,
    rupture distances and options the models do not have) cannot say: LIGGGHTS's range of
    the Poisson ratio and the MPI ranks."""
    if params.poisson < 0:
        raise ParameterError("--poisson", f"{params.poisson!r}: LIGGGHTS requires "
                             "0 <= poissonsRatio <= 0.5", "0 <= nu < 0.5")
    if not (isinstance(ranks, int) and 1 <= ranks <= min(MAX_RANKS, params.n)):
        raise ParameterError("--liggghts-ranks", f"{ranks!r} MPI ranks",
                             f"1 <= ranks <= {min(MAX_RANKS, params.n)}")


def prepare(params, derived, output, ranks=1, cache=None):
    """The Setup of a run (ParameterError for input the models cannot run). The binary
    is looked up, not built: start() refuses to run without it."""
    check(params, output, ranks)
    exe = build.binary(cache)
    return Setup(derived=derived, x=tuple(parameters.initial_positions(params, derived).tolist()),
                 dt=derived.dt, k_max=time_limit_step(params.t_max, derived.dt),
                 settings=settings_of(params, derived.S_r), ranks=ranks,
                 binary=str(exe) if exe else None, build_hash=build.inputs_hash())
