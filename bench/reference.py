"""The limit for the fast engine: minimal compiled loops doing the same arithmetic.

Two references for one chain (sorted front_eps, two-sided criterion, no
re-forming), both without event or snapshot buffers:

- `run_c`: bench/reference.c, built here with gcc -O3 -march=native
  -ffp-contract=off (no FMA contraction: numpy's and numba's rounding);
- `run_simd`: bench/reference_simd.c, the same step split into loops over the
  bridges that gcc vectorizes (same flags; `build_simd` returns gcc's
  -fopt-info-vec report too), with the fast engine's quiet tail;
- `run_numba`: the same loop in numba on the project's own laws, compiled
  as the fast engine compiles them (kernel.cap_force and
  kernel.contact_force: inlined, numpy error model), the single source.

Both return the final state, which bench.py compares bit for bit with the
fast engine's (same arithmetic in the same order means identical bits), and
the time of the loop alone.
"""
import ctypes
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from . import numba_cache

numba_cache.configure()  # before kernel: bench's own cache directory

import numba  # noqa: E402
import numpy as np  # noqa: E402

from fast_engine import kernel  # noqa: E402
from model import chain_rules, parameters  # noqa: E402

BENCH = Path(__file__).resolve().parent
C_SOURCE = BENCH / "reference.c"
SIMD_SOURCE = BENCH / "reference_simd.c"
# -fno-math-errno: sqrt need not set errno, so gcc may vectorize it (no value changes)
C_FLAGS = ["-O3", "-march=native", "-ffp-contract=off", "-fno-math-errno", "-shared", "-fPIC"]
P_DT, P_TWO_R, P_S_R, P_CONTACT, P_MASS, P_RHO, P_DAMP, P_T_MAX, P_OVERLAP = range(9)
N_PAR = 14  # + the five Bagheri coefficients c0..c4


@dataclass
class RefResult:
    steps: int          # the step at which the run ended (-1: numerical guard)
    seconds: float      # the loop alone
    x: np.ndarray
    v: np.ndarray
    intact: np.ndarray
    rupture_t: np.ndarray
    front_t: np.ndarray


def build_c(build_dir):
    """Compile reference.c into build_dir; returns the ctypes function."""
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    lib = build_dir / "libreference.so"
    if not lib.exists() or lib.stat().st_mtime < C_SOURCE.stat().st_mtime:
        subprocess.run(["gcc", "-O3", "-march=native", "-ffp-contract=off", "-shared", "-fPIC",
                        "-o", str(lib), str(C_SOURCE), "-lm"], check=True)
    fn = ctypes.CDLL(str(lib)).reference_run
    fn.restype = ctypes.c_long
    fn.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * 11 + [ctypes.c_long, ctypes.c_void_p,
                                                              ctypes.c_long]
    return fn


def build_simd(build_dir):
    """Compile reference_simd.c into build_dir; returns (ctypes function, vectorization report).

    The report is gcc's -fopt-info-vec-optimized (which loops were vectorized, how wide)."""
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    lib = build_dir / "libreference_simd.so"
    proc = subprocess.run(["gcc", *C_FLAGS, "-fopt-info-vec-optimized", "-o", str(lib),
                           str(SIMD_SOURCE), "-lm"], check=True, capture_output=True, text=True)
    fn = ctypes.CDLL(str(lib)).reference_simd_run
    fn.restype = ctypes.c_long
    fn.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * 11 + [ctypes.c_long, ctypes.c_void_p,
                                                              ctypes.c_long]
    report = [line.replace(str(SIMD_SOURCE), SIMD_SOURCE.name).replace(": optimized: ", ": ")
              for line in proc.stderr.splitlines() if "optimized" in line]
    return fn, report


def _state(p, d):
    n, nb = p.n, p.n - 1
    eps = np.ascontiguousarray(p.front_eps, dtype=float)
    if np.any(np.diff(eps) <= 0) or p.front_criterion != "two-sided" or p.reform_bridges:
        raise ValueError("the reference loop needs sorted eps, two-sided, no re-forming")
    if p.capillary != "bagheri":
        raise ValueError("the C reference implements the Bagheri law only")
    par = np.zeros(N_PAR)
    par[:9] = (d.dt, 2.0 * p.radius, d.S_r, d.contact_force, d.mass, d.rho, d.damp, p.t_max,
               chain_rules.OVERLAP_LIMIT * p.radius)
    par[9:] = d.coeffs[:5]
    intact = np.ones(nb, np.uint8)
    intact[0] = 0
    return dict(x=parameters.initial_positions(p, d), v=np.zeros(n), intact=intact,
                s_prev=np.zeros(nb), f0=np.zeros(nb), S=np.zeros(nb), force=np.zeros(nb),
                reached=np.zeros((eps.size, nb), np.uint8), front_t=np.full((eps.size, nb), np.nan),
                rupture_t=np.full(nb, np.nan), eps=eps, par=par)


def _result(steps, seconds, st):
    return RefResult(int(steps), seconds, st["x"], st["v"], st["intact"].astype(bool),
                     st["rupture_t"], st["front_t"])


def run_c(fn, p, d, max_steps=1 << 40):
    """Run the C reference on ChainParams p (Derived d)."""
    st = _state(p, d)
    ptr = lambda a: a.ctypes.data  # noqa: E731
    t0 = time.perf_counter()
    steps = fn(p.n, ptr(st["x"]), ptr(st["v"]), ptr(st["intact"]), ptr(st["s_prev"]),
               ptr(st["f0"]), ptr(st["S"]), ptr(st["force"]), ptr(st["reached"]),
               ptr(st["front_t"]), ptr(st["rupture_t"]), ptr(st["eps"]), st["eps"].size,
               ptr(st["par"]), max_steps)
    return _result(steps, time.perf_counter() - t0, st)


def run_simd(fn, p, d, max_steps=1 << 40):
    """Run the SIMD C reference (from build_simd) on ChainParams p."""
    return run_c(fn, p, d, max_steps)


cap_force, contact_force = kernel.cap_force, kernel.contact_force


@numba.njit(cache=True, error_model="numpy")
def _numba_loop(x, v, intact, s_prev, f0, S, force, reached, front_t, rupture_t, eps, par,
                law, coeffs, table, max_steps):
    dt, two_r, s_r, f_contact = par[P_DT], par[P_TWO_R], par[P_S_R], par[P_CONTACT]
    mass, rho, damp, t_max, overlap = par[P_MASS], par[P_RHO], par[P_DAMP], par[P_T_MAX], par[P_OVERLAP]
    n = x.size
    nb = n - 1
    n_eps = eps.size
    left = nb
    for k in range(max_steps):
        t = k * dt
        bad = False
        for i in range(nb):
            S[i] = x[i + 1] - x[i] - two_r
            bad |= not np.isfinite(S[i]) or -S[i] > overlap
        if bad:
            return -1
        if k == 0:
            for i in range(nb):
                s_prev[i] = S[i]
        finished = True
        for i in range(nb):
            s_i = S[i]
            fc = cap_force(s_i, law, coeffs, table) if s_i > 0 else f_contact
            if k == 0:
                f0[i] = fc
            if intact[i] and s_i > s_r:
                rupture_t[i] = (k - 1 + (s_r - s_prev[i]) / (s_i - s_prev[i])) * dt if k > 0 else 0.0
                intact[i] = False
            if not intact[i]:
                fc = 0.0
            if left > 0 and not reached[n_eps - 1, i]:
                dev = abs(fc / f0[i] - 1.0)
                for e in range(n_eps):
                    if not reached[e, i] and dev > eps[e]:
                        reached[e, i] = True
                        front_t[e, i] = t
                        if e == n_eps - 1:
                            left -= 1
            if s_i <= 0:
                fc = fc + contact_force(-s_i, -(v[i + 1] - v[i]), rho, damp)
            force[i] = fc
            finished = finished and not (intact[i] and s_i > 0)
        if finished or t >= t_max:
            return k
        for j in range(1, n - 1):
            f = force[j] - force[j - 1]
            if f != 0.0:
                v[j] = v[j] + dt * (f / mass)
            x[j] = x[j] + v[j] * dt
        for i in range(nb):
            s_prev[i] = S[i]
    return max_steps


def run_numba(p, d, max_steps=1 << 40):
    """Run the numba reference (the project's compiled laws) on ChainParams p."""
    st = _state(p, d)
    intact = st["intact"].astype(np.bool_)
    reached = st["reached"].astype(np.bool_)
    args = (st["x"], st["v"], intact, st["s_prev"], st["f0"], st["S"], st["force"], reached,
            st["front_t"], st["rupture_t"], st["eps"], st["par"], d.law, d.coeffs, d.table)
    t0 = time.perf_counter()
    steps = _numba_loop(*args, max_steps)
    seconds = time.perf_counter() - t0
    st["intact"], st["reached"] = intact, reached
    return _result(steps, seconds, st)


def warm_up():
    """Compile (or load) the numba reference; returns seconds."""
    t0 = time.perf_counter()
    p = parameters.make(n=4, alpha=2.0)
    run_numba(p, parameters.derive(p), max_steps=3)
    return time.perf_counter() - t0
