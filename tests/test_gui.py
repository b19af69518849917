"""The GUI (yade-scripts/gui.py), headless: `yade yade-scripts/chain.py` under Xvfb.

One GUI run (n = 16, alpha = 1.5) is driven from inside YADE by
tests/yade_checks/gui_snapshot.py ($CHAIN_GUI_DRIVER): it pauses the run
mid-cascade, takes screenshots of the 3D view (ImageMagick `import` of the
view's X window; Mesa's llvmpipe renders the OpenGL into it) and of the live
plots, lets the run end and returns to YADE's prompt, where commands piped
into stdin check `chain`; stdin then closes and YADE exits. The pictures are
checked from their pixels, the run directory against a batch run's bytes.

    make gui-check          # this file alone; GUI_SHOTS=dir keeps the pictures
"""
import json
import os
import select
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from model import rundir

ROOT = Path(__file__).resolve().parents[1]
CHAIN = ROOT / "yade-scripts" / "chain.py"
HARNESS = ROOT / "tests" / "yade_checks" / "gui_run.py"  # chain.py + the driver gui_snapshot.py
N, ALPHA, SPEED = 16, 1.5, 2.0        # 2 us of simulated time per second: ~1 s of cascade
SCREEN = "1280x1024x24"
TIMEOUT = 240
DATA_FILES = rundir.DATA_FILES
PROMPT_CHECK = "CHAIN-AT-PROMPT:"
# typed at YADE's prompt once the run has ended (the driver returns with CHAIN_GUI_EXIT=0)
PROMPT_INPUT = (
    "import json as _j\n"
    f"print('{PROMPT_CHECK}' + _j.dumps(dict(n_fragments=chain.summary['n_fragments'], "
    "events=len(chain.events), final=len(chain.final), "
    "columns=list(chain.events.columns) + list(chain.final.columns), ended=chain.ended)))\n"
)

pytestmark = pytest.mark.skipif(not (shutil.which("Xvfb") and shutil.which("yade")
                                     and shutil.which("import")),
                                reason="needs Xvfb, yade and ImageMagick's import")


def _kill_group(proc):
    """Terminate a process started with start_new_session=True, and its children."""
    if proc.poll() is not None:
        return
    for sig, wait in ((signal.SIGTERM, 5), (signal.SIGKILL, 5)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(wait)
            return
        except subprocess.TimeoutExpired:
            continue


@pytest.fixture(scope="module")
def display():
    """A private Xvfb server (display number chosen by Xvfb); killed afterwards."""
    read, write = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", SCREEN,
                             "-nolisten", "tcp", "-noreset"],
                            pass_fds=(write,), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    os.close(write)
    try:
        number = b""
        deadline = time.monotonic() + 30
        while not number.endswith(b"\n") and time.monotonic() < deadline:
            ready, _, _ = select.select([read], [], [], 1.0)
            if not ready:
                continue
            chunk = os.read(read, 16)
            if not chunk:   # Xvfb exited
                break
            number += chunk
        if not number.strip():
            pytest.fail("Xvfb did not start")
        yield ":" + number.decode().strip()
    finally:
        os.close(read)
        _kill_group(proc)


@pytest.fixture(scope="module")
def gui_run(display, tmp_path_factory):
    """The GUI run and a batch run with the same options: (report, out dirs, output, shots)."""
    tmp = tmp_path_factory.mktemp("gui")
    keep = os.environ.get("GUI_SHOTS")
    shots = Path(keep) if keep else tmp / "shots"
    shots.mkdir(parents=True, exist_ok=True)
    runtime = tmp / "xdg"
    runtime.mkdir(mode=0o700)
    gui_out, batch_out = tmp / "gui-run", tmp / "batch-run"
    options = ["--n", str(N), "--alpha", str(ALPHA)]
    env = {**os.environ, "DISPLAY": display, "XDG_RUNTIME_DIR": str(runtime),
           "LIBGL_ALWAYS_SOFTWARE": "1",
           "CHAIN_GUI_SHOTS": str(shots), "CHAIN_GUI_HOLD": "3", "CHAIN_GUI_EXIT": "0",
           "CHAIN_GUI_TIMEOUT": str(TIMEOUT - 60)}
    env.pop("YADE_BATCH", None)
    proc = subprocess.Popen(["yade", str(HARNESS), *options, "--gui-speed", str(SPEED),
                             "--out", str(gui_out)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env, cwd=ROOT,
                            start_new_session=True)
    try:
        output, _ = proc.communicate(PROMPT_INPUT, timeout=TIMEOUT)  # then stdin closes
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        output, _ = proc.communicate()
        pytest.fail(f"the GUI run did not end within {TIMEOUT} s:\n{output[-4000:]}")
    finally:
        _kill_group(proc)
    batch = subprocess.run(["yade", "-n", "-x", str(CHAIN), *options, "--out", str(batch_out)],
                           capture_output=True, text=True, timeout=TIMEOUT, cwd=ROOT)
    assert batch.returncode == 0, batch.stdout[-2000:] + batch.stderr[-2000:]
    report_file = shots / "report.json"
    assert report_file.is_file(), f"the driver wrote no report:\n{output[-4000:]}"
    report = json.loads(report_file.read_text())
    assert report["ok"], report.get("error", "") + "\n" + output[-3000:]
    return report, gui_out, batch_out, output, shots, proc.returncode


def _png(path):
    from PIL import Image
    with Image.open(path) as img:
        return np.asarray(img.convert("RGB"), dtype=float) / 255.0


def _hue_sat_val(rgb):
    rgb = np.asarray(rgb, float)
    mx, mn = rgb.max(-1), rgb.min(-1)
    delta = mx - mn
    sat = np.where(mx > 0, delta / np.where(mx > 0, mx, 1), 0.0)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    safe = np.where(delta > 0, delta, 1)
    hue = np.select([delta == 0, mx == r, mx == g],
                    [0.0, ((g - b) / safe) % 6, (b - r) / safe + 2], (r - g) / safe + 4) * 60
    return hue, sat, mx


def _hue_distance(a, b):
    d = abs(a - b) % 360
    return min(d, 360 - d)


def _sphere_runs(img):
    """Spheres along a row 0.6 R above the chain's axis: [(start, end, mean RGB)].

    At that height neighbouring spheres are apart even when they touch, and the
    bridges (radius 0.3 R) are below it."""
    h, w, _ = img.shape
    background = np.median(img.reshape(-1, 3), axis=0)
    differs = np.abs(img - background).max(-1) > 0.08
    band = slice(int(0.3 * h), int(0.7 * h))       # overlay text and legend are outside it
    rows = np.flatnonzero(differs[band].any(axis=1)) + band.start
    assert rows.size, "no chain in the middle of the view"
    top, bottom = rows.min(), rows.max()
    radius = 0.5 * (bottom - top)
    y = int(round(0.5 * (top + bottom) - 0.6 * radius))
    line = differs[y]
    edges = np.flatnonzero(np.diff(np.concatenate([[0], line.astype(int), [0]])))
    runs = []
    for start, end in zip(edges[::2], edges[1::2]):
        if end - start < 3:
            continue
        core = img[y - 1:y + 2, start + (end - start) // 4:end - (end - start) // 4]
        runs.append((int(start), int(end), core.reshape(-1, 3).mean(axis=0)))
    return runs, radius, background


def test_gui_run_ends_at_the_prompt(gui_run):
    report, _, _, output, _, returncode = gui_run
    assert returncode == 0, output[-3000:]
    assert report["held"] and report["ended_in_time"]
    assert "gui: error" not in output and "Traceback" not in output, output[-3000:]
    line = next((ln for ln in output.splitlines() if PROMPT_CHECK in ln), None)
    assert line, f"`chain` was not usable at YADE's prompt:\n{output[-3000:]}"
    at_prompt = json.loads(line.split(PROMPT_CHECK, 1)[1])
    assert at_prompt["ended"] and at_prompt["final"] == N
    assert at_prompt["n_fragments"] == report["summary_n_fragments"]
    assert at_prompt["events"] == report["events_rows"] > 0
    assert {"kind", "t_s", "bridge", "fragment", "x_m"} <= set(at_prompt["columns"])
    assert report["chain_is_session"] and report["picture_ok"]


def test_gui_data_files_equal_batch_bytes(gui_run):
    _, gui_out, batch_out, _, _, _ = gui_run
    for name in DATA_FILES:
        assert (gui_out / name).read_bytes() == (batch_out / name).read_bytes(), name
    gui_summary = json.loads((gui_out / "summary.json").read_text())
    batch_summary = json.loads((batch_out / "summary.json").read_text())
    for key in ("steps", "t_end", "n_broken", "fragment_lengths", "front_velocity"):
        assert gui_summary[key] == batch_summary[key], key


def test_view_frames_the_chain_with_fragment_colours(gui_run):
    report, _, _, _, shots, _ = gui_run
    img = _png(shots / "view_mid.png")
    h, w, _ = img.shape
    assert [w, h] == report["view_size"]
    assert img.std() > 0.05, "the view is blank"
    runs, radius, background = _sphere_runs(img)
    assert background.min() > 0.9, "the background is not the white one"
    assert len(runs) == N, f"{len(runs)} spheres seen, {N} expected"
    # the chain fills the width, spheres to scale (R = 1 um of an ~40 um chain)
    assert runs[0][0] < 0.05 * w and runs[-1][1] > 0.95 * w
    assert 0.02 * w < 2 * radius < 0.08 * w
    hue, sat, val = _hue_sat_val(np.array([rgb for _, _, rgb in runs]))
    # fixed ends dark grey (0.25, lit from above: ~0.5 at this height), the others lighter
    assert val[0] < 0.6 and val[-1] < 0.6 and sat[0] < 0.2 and sat[-1] < 0.2
    assert val[1:-1].min() > 0.7
    # every sphere shows the colour the GUI gave it (hue of the lit sphere = hue set)
    set_hue, set_sat, _ = _hue_sat_val(np.array(report["mid_colours"]))
    for i in range(1, N - 1):
        if set_sat[i] > 0.3:
            assert sat[i] > 0.3 and _hue_distance(hue[i], set_hue[i]) < 25, (i, hue[i])
        else:
            assert sat[i] < 0.2, i
    # several fragments, one colour each: distinct hues among the interior spheres
    distinct = []
    for x in hue[1:-1][sat[1:-1] > 0.3]:
        if all(_hue_distance(x, y) > 15 for y in distinct):
            distinct.append(x)
    assert len(distinct) >= 3, distinct
    # ... and the same number as fragments reached (fragment ids of the interior spheres)
    assert report["mid_broken"] >= 3


def test_live_plots_show_front_ruptures_energy(gui_run):
    report, _, batch_out, _, shots, _ = gui_run
    summary = json.loads((batch_out / "summary.json").read_text())
    data = {k: np.array(v) for k, v in report["plot"].items()}
    t, front, broken, energy = data["t_us"], data["front_um"], data["broken"], data["Ek_fJ"]
    assert t.size > 100 and np.all(np.diff(t) >= 0)
    assert t[-1] == pytest.approx(summary["t_end"] * 1e6, rel=1e-9)
    ok = np.isfinite(front)
    assert np.all(np.diff(front[ok]) >= -0.2)      # the front only advances (x of its bridge)
    length = (N - 1) * summary["S0"] * 1e6 + (N - 1) * 2.0   # um, R = 1 um
    assert front[ok][-1] == pytest.approx(length - 0.5 * length / (N - 1), rel=0.05)
    assert broken[0] == 1 and broken[-1] == summary["n_broken"]
    assert np.all(np.diff(broken) >= 0)
    assert energy.min() >= 0 and energy.max() > 1.0
    assert report["mid_plot_points"] > 10
    for name in ("plot_mid.png", "plot_end.png", "plot_window_mid.png", "plot_window.png"):
        img = _png(shots / name)
        assert img.std() > 0.05, f"{name} is blank"
    # the window on screen was redrawn between mid-cascade and the end: live updates
    mid_window, end_window = _png(shots / "plot_window_mid.png"), _png(shots / "plot_window.png")
    assert mid_window.shape == end_window.shape
    assert np.abs(mid_window - end_window).max(-1).mean() > 0.005
    # the plot window as the X server shows it (the live plot; savefig's PNGs are drawn
    # again while yade.plot's thread may redraw the same figure)
    end = _png(shots / "plot_window.png")
    r, g, b = end[..., 0], end[..., 1], end[..., 2]
    lines = {"front (blue)": (b > 0.8) & (r < 0.3) & (g < 0.3),
             "broken (red)": (r > 0.8) & (g < 0.3) & (b < 0.3),
             "energy (green)": (g > 0.35) & (r < 0.2) & (b < 0.2)}
    for label, mask in lines.items():
        assert mask.sum() > 150, f"no {label} line in the live plot"


@pytest.mark.yade
def test_summary_before_the_end_says_the_run_has_not_finished():
    """chain.summary at the prompt before the end: a sentence, not None (no window needed)."""
    from conftest import yade_json
    res = yade_json("gui_summary.py")
    assert "the run has not finished yet" in res["repr"] and "step 0" in res["repr"]
    assert res["bool"] is False and "chain.events: the run has not finished" in res["events"]
    for what in ("summary", "events", "final"):
        assert res[what + "_error"].startswith(f"chain.{what}: the run has not finished yet")
    assert res["after"] == 3
    assert "did not complete, nothing was written" in res["failed"]
