"""Bad input, numerical guards, interruptions and determinism, through the real commands."""
import json
import math
import os
import random
import signal
import subprocess
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import capillary as cap
from fast_engine import kernel
from model import parameters as P
from model import rundir
from conftest import PY, ROOT, fast_chain, chain_yade, run_cmd
from errors import ParameterError
from model.outcome import deterministic_part

# (command-line arguments, parameter the error must name)
BAD_INPUT = [
    (["--n", "abc"], "--n"),                    # non-numeric
    (["--alpha", "nan"], "--alpha"),            # NaN
    (["--radius", "inf"], "--radius"),          # inf
    (["--radius", "-1e-6"], "--radius"),        # negative size
    (["--volume", "0"], "--volume"),            # zero size
    (["--density", "0"], "--density"),
    (["--n", "2"], "--n"),                      # n < 3
    (["--alpha", "1"], "--alpha"),              # alpha <= 1
    (["--alpha", "0.7"], "--alpha"),
    (["--theta-deg", "90"], "--theta-deg"),     # theta outside [0, 90)
    (["--theta-deg", "-5"], "--theta-deg"),
    (["--volume", "2e-18"], "--volume"),        # outside the Bagheri fit domain
    (["--dt", "1e-8"], "--dt"),                 # above the stability limit
    (["--capillary", "laplace"], "--capillary"),  # unknown law
    (["--rupture", "griffith"], "--rupture"),
    (["--front-criterion", "one-sided"], "--front-criterion"),
    (["--front-eps", "1e-3,1.5"], "--front-eps"),
    (["--gamma", "-0.07"], "--gamma"),
    (["--bogus", "3"], "command line"),         # unknown option
]


def _assert_one_line_error(proc, param):
    assert proc.returncode == 2, (proc.stdout[-500:], proc.stderr[-500:])
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, proc.stderr
    assert errors[0] == proc.stderr.splitlines()[-1]  # YADE's banner may come before
    assert errors[0].startswith(f"error: {param}: ") and "(valid: " in errors[0]
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("args, param", BAD_INPUT, ids=[" ".join(a) for a, _ in BAD_INPUT])
@pytest.mark.parametrize("engine", ["fast", "yade"])
def test_bad_input_rejected(engine, args, param, tmp_path):
    run = fast_chain if engine == "fast" else chain_yade
    proc = run(*args, "--out", tmp_path / "run")
    _assert_one_line_error(proc, param)
    assert list(tmp_path.iterdir()) == []  # nothing written, not even a temp directory


def test_unwritable_output_rejected(tmp_path):
    (tmp_path / "file").write_text("x")
    for run in (fast_chain, chain_yade):
        proc = run("--n", 5, "--out", tmp_path / "file" / "run")
        _assert_one_line_error(proc, "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_default_output_nothing_written_on_error():
    before = sorted((ROOT / "runs").iterdir()) if (ROOT / "runs").exists() else []
    proc = fast_chain("--alpha", "1.0")
    _assert_one_line_error(proc, "--alpha")
    after = sorted((ROOT / "runs").iterdir()) if (ROOT / "runs").exists() else []
    assert before == after


def test_sweep_and_extract_reject_bad_input(tmp_path):
    proc = run_cmd([PY, str(ROOT / "sweeps" / "sweep.py"), "run", "bad", "--alphas", "1.2 0.9",
                    "--ns", "16"])
    _assert_one_line_error(proc, "--alpha")
    proc = run_cmd([PY, str(ROOT / "sweeps" / "sweep.py"), "run", "bad", "--alphas", "1:2:-1"])
    _assert_one_line_error(proc, "--alphas")
    proc = run_cmd([PY, str(ROOT / "sweeps" / "sweep.py"), "run", "bad", "--ns", "16",
                    "--alphas", "1.5", "--theta-deg", "95"])
    _assert_one_line_error(proc, "--theta-deg")
    assert not (ROOT / "runs" / "sweeps" / "bad").exists()


# --- numerical guards ---------------------------------------------------------------------

@pytest.mark.parametrize("engine", ["fast", "yade"])
def test_overlap_guard(engine, tmp_path):
    """Soft spheres: impacts go far beyond Hertz's small overlaps; the run stops, no summary."""
    run = fast_chain if engine == "fast" else chain_yade
    proc = run("--n", 16, "--alpha", 2, "--young", "1e6", "--out", tmp_path / "run")
    assert proc.returncode == 3
    assert "error: numerical:" in proc.stderr and "overlap" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_nonfinite_guard_fast_kernel():
    """NaN positions stop a chain with status NONFINITE and leave the others running."""
    from fast_engine import batch
    p = P.make(n=6, alpha=2.0)
    chains, state = batch.pack([P.RunSpec("fast", p, P.OutputOptions())] * 2)
    state.x[3] = math.nan
    kernel.advance(chains, state, batch.buffers(chains, 4096, 128), 10)
    assert state.status.tolist() == [kernel.NONFINITE, kernel.RUNNING]


def test_time_limit_through_sweep(tmp_path):
    from sweeps import executors
    from sweeps import grids
    pts = grids.build_points("tl", "fast", {"alpha": ["2"], "n": ["16"]}, {"t_max": "1e-7"},
                             root=tmp_path)
    rep = executors.run_sweep("tl", pts, progress=False, root=tmp_path)
    assert rep["time_limit"] == 1 and "1 hit the time limit" in executors.report_line(rep)


# --- property-based ---------------------------------------------------------------------------

finite = dict(allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(s=st.floats(-1e-7, 2e-6, **finite), v=st.floats(1e-6, 0.1), r=st.floats(1e-7, 1e-3),
       theta=st.floats(0, math.radians(50)), gamma=st.floats(1e-3, 1.0))
def test_laws_finite_and_nonnegative_in_domain(s, v, r, theta, gamma):
    V = v * r ** 3
    S = s * r  # gaps scaled with the sphere
    for law in (cap.bagheri_force, cap.willett_numeric_force, cap.willett_analytic_force,
                cap.rabinovich_force):
        f = law(S, V, r, theta, gamma)
        assert np.isfinite(f) and f >= 0
    s_r = cap.rupture_distance(V, r, theta)
    assert cap.bagheri_force(min(S, s_r), V, r, theta, gamma) >= cap.bagheri_force(s_r, V, r, theta, gamma)


@pytest.mark.filterwarnings("ignore::errors.ExtrapolationWarning")
@settings(max_examples=300, deadline=None)
@given(args=st.tuples(st.floats(), st.floats(), st.floats(), st.floats(), st.floats()))
def test_laws_raise_only_our_error(args):
    for law in (cap.bagheri_force, cap.rabinovich_force):
        try:
            with np.errstate(all="ignore"):
                law(*args)
        except ParameterError:
            pass


NAMES = ["n", "alpha", "radius", "theta_deg", "volume", "dt", "front_eps", "capillary", "seed",
         "noise", "poisson", "t_max", "reform_bridges"]


@settings(max_examples=400, deadline=None)
@given(values=st.dictionaries(st.sampled_from(NAMES),
                              st.one_of(st.text(max_size=12), st.floats(), st.integers(-5, 10 ** 6),
                                        st.booleans()), max_size=4))
def test_validation_raises_only_our_error(values):
    try:
        p, _ = P.from_mapping({k: v if not isinstance(v, bool) else str(v) for k, v in values.items()})
    except ParameterError as exc:
        assert "\n" not in str(exc) and "(valid: " in str(exc)
        return
    P.validate(p)


# --- interruptions ------------------------------------------------------------------------------

def _kill_at_random(cmd, delay_range, seed):
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    time.sleep(random.Random(seed).uniform(*delay_range))
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


@pytest.mark.parametrize("engine", ["yade", "fast"])
def test_kill9_run_then_rerun(engine, tmp_path):
    """kill -9 mid-run leaves no directory that looks whole; a rerun equals a clean run."""
    args = ["--n", "32", "--alpha", "1.5"] if engine == "yade" else ["--n", "512", "--alpha", "3"]
    script = (["yade", "-n", "-x", str(ROOT / "yade-scripts" / "chain.py")] if engine == "yade"
              else [PY, str(ROOT / "fast_engine" / "fast_chain.py")])
    out = tmp_path / "run"
    for attempt in range(3):
        _kill_at_random(script + args + ["--out", str(out)], (0.5, 2.0), attempt)
        assert not out.exists() or rundir.is_complete(out)
    proc = run_cmd(script + args + ["--out", str(out)])
    assert proc.returncode == 0, proc.stderr
    clean = tmp_path / "clean"
    assert run_cmd(script + args + ["--out", str(clean)]).returncode == 0
    assert (deterministic_part(rundir.check_complete(out))
            == deterministic_part(rundir.check_complete(clean)))


# --- determinism --------------------------------------------------------------------------------

@pytest.mark.parametrize("engine", ["fast", "yade"])
def test_same_inputs_same_outputs(engine, tmp_path):
    run = fast_chain if engine == "fast" else chain_yade
    for name in ("a", "b"):
        assert run("--n", 12, "--alpha", 1.3, "--out", tmp_path / name).returncode == 0
    sa, sb = (json.loads((tmp_path / n / "summary.json").read_text()) for n in "ab")
    assert json.dumps(deterministic_part(sa)) == json.dumps(deterministic_part(sb))
    for f in rundir.DATA_FILES:
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()


def test_noise_reproducible_from_seed(tmp_path):
    for name, seed in (("a", 7), ("b", 7), ("c", 8)):
        proc = fast_chain("--n", 24, "--alpha", 1.5, "--noise", "1e-12", "--seed", seed,
                          "--out", tmp_path / name)
        assert proc.returncode == 0, proc.stderr
    s = {n: json.loads((tmp_path / n / "summary.json").read_text()) for n in "abc"}
    assert deterministic_part(s["a"]) == deterministic_part(s["b"])
    assert (tmp_path / "a" / "final.csv").read_bytes() == (tmp_path / "b" / "final.csv").read_bytes()
    assert (tmp_path / "a" / "final.csv").read_bytes() != (tmp_path / "c" / "final.csv").read_bytes()
    assert any("random initial displacements" in note for note in s["a"]["notes"])
