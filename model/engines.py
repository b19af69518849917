"""The engines a chain runs on: one record each, with what it can and cannot do.

Every consumer reads the constraints from here and nowhere else: an engine's
command line (options.parse_args refuses an option value the engine cannot
honour, before any work), the sweeps and yade-batch tables (every grid point
and row is checked the same way) and `make chain` (sweeps/make_entry.py runs
the record's command). An unknown engine is an error, never another engine.
"""
import sys
from dataclasses import dataclass, field

import capillary
from errors import ParameterError

PYTHON = sys.executable or "/usr/bin/python3"
YADE = ("yade", "-n", "-x")


def _compiled_laws():
    return tuple(entry.name for entry in capillary.LAWS if entry.compiles)


@dataclass(frozen=True)
class Engine:
    """One engine. name: its name (summary.json `engine`, --engine, ENGINE=);
    command: the argv that runs one chain, the chain options follow (paths relative
    to the repository root); selector: (option, value) that picks this engine among
    those of one command (e.g. ("--contact", "yade-mindlin")); defaults: {parameter:
    value} used when a run does not give one; allowed: {parameter: values, or a
    callable giving them} the engine can run, with why[parameter] saying why no other;
    vtk: writes VTK files (--vtk-every); batched: sweeps run many chains in one call;
    derivation: "module:function" of this package giving the run's Derived from its
    ChainParams when its force curve is not the law's own ("": parameters.derive).
    """
    name: str
    about: str
    command: tuple
    selector: tuple = ()
    defaults: dict = field(default_factory=dict)
    allowed: dict = field(default_factory=dict)
    why: dict = field(default_factory=dict)
    vtk: bool = True
    batched: bool = False
    derivation: str = ""

    def values(self, name):
        """The values of parameter `name` this engine runs (None: any valid one)."""
        allowed = self.allowed.get(name)
        return allowed() if callable(allowed) else allowed

    def check(self, params, output=None):
        """ParameterError naming the option of the first value this engine cannot run."""
        from .parameters import flag
        for name in self.allowed:
            value, allowed = getattr(params, name), self.values(name)
            if value not in allowed:
                shown = str(value).lower() if isinstance(value, bool) else value
                raise ParameterError(flag(name), f"{shown}: the {self.name} engine cannot run "
                                     f"it ({self.why.get(name, 'not implemented there')})",
                                     ", ".join(str(v).lower() if isinstance(v, bool) else str(v)
                                               for v in allowed))
        if output is not None and output.vtk_every and not self.vtk:
            raise ParameterError("--vtk-every", f"the {self.name} engine writes no VTK files",
                                 "0 (the yade engine writes them)")

    def derive(self, params):
        """The Derived quantities of a run of this engine (ParameterError if it cannot
        run these parameters: e.g. an alpha at which its law holds no bridge)."""
        import importlib
        if not self.derivation:
            from . import parameters
            return parameters.derive(params)
        module, function = self.derivation.split(":")
        return getattr(importlib.import_module(f".{module}", __package__), function)(params)

    def argv(self, root):
        """The command of one chain with absolute paths under `root` (options to follow)."""
        return [str(root / a) if a.endswith(".py") else a for a in self.command] + \
            list(self.selector)


_ABSOLUTE = {"positions": ("absolute",)}
_WHY_ABSOLUTE = {"positions": "it integrates absolute positions, as YADE does"}
_LIGGGHTS = dict(
    defaults={"capillary": "rabinovich", "rupture": "lian", "reform_bridges": True},
    allowed={"capillary": ("rabinovich",), "rupture": ("lian",), "reform_bridges": (True,),
             **_ABSOLUTE},
    why={"capillary": "LIGGGHTS applies its own law: washino Rabinovich 2005, easo Soulie 2006 "
                      "(--capillary rabinovich stands for both)",
         "rupture": "LIGGGHTS forms and breaks bridges at Lian's distance (1 + theta/2) V^(1/3)",
         "reform_bridges": "LIGGGHTS re-forms a bridge at every contact", **_WHY_ABSOLUTE},
    vtk=False)

ENGINES = {e.name: e for e in (
    Engine("fast", "the compiled engine (numba), bit-identical to the YADE plugin",
           (PYTHON, "fast_engine/fast_chain.py"),
           allowed={"capillary": _compiled_laws},
           why={"capillary": "no compiled branch for this law (capillary.Law.compiles)"},
           vtk=False, batched=True),
    Engine("yade", "YADE with this project's plugin engine (bridge_engine.py)",
           YADE + ("yade-scripts/chain.py",), selector=("--contact", "hertz"),
           allowed=_ABSOLUTE, why=_WHY_ABSOLUTE),
    Engine("yade-mindlin", "YADE's Hertz-Mindlin contact with this project's capillary bridges",
           YADE + ("yade-scripts/chain.py",), selector=("--contact", "yade-mindlin"),
           allowed=_ABSOLUTE, why=_WHY_ABSOLUTE),
    Engine("yade-capillarity", "YADE's own capillary law (Law2_ScGeom_CapillaryPhys_Capillarity) "
           "on Hertz-Mindlin, with this project's capillary files, at the suction that gives "
           "the paper's volume at S0",
           YADE + ("yade-scripts/chain.py",), selector=("--contact", "yade-capillarity"),
           defaults={"capillary": "young-laplace"},
           allowed={"capillary": ("young-laplace",), "rupture": ("willett",),
                    "allow_extrapolation": (False,), **_ABSOLUTE},
           why={"capillary": "YADE's capillary law applies its capillary files, exact "
                             "Young-Laplace bridges at a fixed suction",
                "rupture": "YADE's capillary law breaks a bridge where its files end at the "
                           "suction (the stability limit); alpha is measured against "
                           "Willett's S_r",
                "allow_extrapolation": "this engine runs no fitted law", **_WHY_ABSOLUTE},
           derivation="suction_chain:derive"),
    Engine("yade-native", "YADE's own ViscElCapMat liquid bridges",
           YADE + ("yade-scripts/native_chain.py",),
           defaults={"capillary": "willett-numeric", "reform_bridges": True, "end": "settled"},
           allowed={"capillary": ("willett-numeric", "willett-analytic", "rabinovich"),
                    "rupture": ("willett",), "reform_bridges": (True,), "end": ("settled",),
                    **_ABSOLUTE},
           why={"capillary": "YADE's ViscElCapMat has only these laws",
                "rupture": "YADE's ViscElCapPhys.sCrit is always Willett 2000 eq. 15",
                "reform_bridges": "YADE re-forms a bridge at every contact",
                "end": "with bridges that re-form the run goes on until none can break or "
                       "re-form (docs/native-chain.md)", **_WHY_ABSOLUTE}),
    Engine("liggghts", "Debian's LIGGGHTS 3.8.0, washino/capillary/viscous",
           (PYTHON, "liggghts/liggghts_chain.py"), selector=("--liggghts-model", "washino"),
           **_LIGGGHTS),
    Engine("liggghts-easo", "Debian's LIGGGHTS 3.8.0, easo/capillary/viscous",
           (PYTHON, "liggghts/liggghts_chain.py"), selector=("--liggghts-model", "easo"),
           **_LIGGGHTS),
    Engine("liggghts-bagheri", "LIGGGHTS 3.8.0 with this project's models (cohesion bagheri, "
           "model hertz/brilliantov; make liggghts-bagheri)",
           (PYTHON, "liggghts/liggghts_chain.py"), selector=("--liggghts-model", "bagheri"),
           allowed={"capillary": ("bagheri", "willett-analytic", "rabinovich"),
                    "rupture": ("willett", "lian"), **_ABSOLUTE},
           why={"capillary": "cohesion bagheri has these laws (liggghts/models/)",
                "rupture": "cohesion bagheri breaks bridges at Willett's or Lian's distance",
                **_WHY_ABSOLUTE},
           vtk=False),
)}


def engine(name):
    """The Engine called `name`; ParameterError for an unknown one."""
    if name not in ENGINES:
        raise ParameterError("--engine", f"unknown engine {name!r}", ", ".join(ENGINES))
    return ENGINES[name]


def family(script):
    """The engines run by the command script `script` (a path relative to the root),
    in registry order."""
    return [e for e in ENGINES.values() if e.command[-1] == script]
