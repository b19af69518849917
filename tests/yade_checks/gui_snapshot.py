"""Drive the GUI of a chain run from inside YADE: screenshots and a report, then exit.

Run by the harness tests/yade_checks/gui_run.py (a gui.ON_START hook), e.g.

    CHAIN_GUI_SHOTS=/tmp/shots yade tests/yade_checks/gui_run.py --n 16 --alpha 1.5 \\
        --gui-speed 2 --out /tmp/run

with `chain` (gui.Session) in its globals. It pauses the run once
$CHAIN_GUI_HOLD bridges are broken (cut included; default 3), or at the
simulated time $CHAIN_GUI_HOLD_T (us) if that is set, and saves view_mid.png
(the 3D view), plot_mid.png (savefig) and plot_window_mid.png (the plot window
on screen); resumes, waits for the end and saves view_end.png, plot_end.png and
plot_window.png; checks the `chain` object (picture.png: what chain.picture()
shows) and writes report.json to $CHAIN_GUI_SHOTS. Then it exits the process
(status 0), unless CHAIN_GUI_EXIT=0: then YADE goes on to its prompt.
"""
import builtins
import json
import os
import sys
import time
import traceback
from pathlib import Path

import numpy as np
import yade
from yade import plot

O = yade.Omega()
session = globals()["chain"]
shots = Path(os.environ.get("CHAIN_GUI_SHOTS", "gui-shots"))
shots.mkdir(parents=True, exist_ok=True)
hold = int(os.environ.get("CHAIN_GUI_HOLD", "3"))
timeout = float(os.environ.get("CHAIN_GUI_TIMEOUT", "240"))
report = {"ok": False, "n": session.n, "hold": hold}
started = time.monotonic()


def broken(engine):
    return int(np.count_nonzero(~engine.intact))


def sphere_state():
    return [list(map(float, b.shape.color)) for b in O.bodies][:session.n]


try:
    hold_t = os.environ.get("CHAIN_GUI_HOLD_T")   # or at a simulated time, in us
    if hold_t:
        report["hold_t_us"] = float(hold_t)
        session.hold_when = lambda engine: O.iter * session.derived.dt * 1e6 >= float(hold_t)
    else:
        session.hold_when = lambda engine: broken(engine) >= hold
    # paused by hold_when, or the run ended first (then the end is the "mid" picture)
    session.wait(lambda: (not O.running and O.iter > 0) or session.ended, timeout)
    report["held"] = session.hold_when is None and not session.ended
    report["mid_step"] = O.iter
    report["mid_broken"] = broken(session.engine)
    session.spin(0.8)   # let the view redraw the paused state
    report["mid_colours"] = sphere_state()
    report["view_size"] = list(session.view.screenSize)
    session.screenshot(shots / "view_mid.png")
    session.save_plot(shots / "plot_mid.png")
    session.screenshot(shots / "plot_window_mid.png", what="plot")
    report["mid_plot_points"] = len(plot.data.get("t_us", []))
    if not session.ended:
        O.run()
    report["ended_in_time"] = session.wait(lambda: session.ended, timeout)
    session.spin(1.0)   # the live plot thread redraws every 0.5 s
    report["end_step"] = O.iter
    report["end_colours"] = sphere_state()
    session.screenshot(shots / "view_end.png")
    session.save_plot(shots / "plot_end.png")
    session.screenshot(shots / "plot_window.png", what="plot")
    data = plot.data
    report["plot"] = {k: [float(v) for v in data[k]] for k in ("t_us", "front_um", "broken",
                                                                "Ek_fJ")}
    c = getattr(builtins, "chain", None)
    report["chain_is_session"] = c is session
    report["summary_n_fragments"] = (c.summary or {}).get("n_fragments") if c else None
    report["summary_n_broken"] = (c.summary or {}).get("n_broken") if c else None
    report["events_rows"] = int(len(c.events)) if c is not None and c.events is not None else 0
    report["final_rows"] = int(len(c.final)) if c is not None and c.final is not None else 0
    report["final_fragments"] = (c.final["fragment"].tolist()
                                 if c is not None and c.final is not None else [])
    fig = c.picture()
    fig.savefig(str(shots / "picture.png"))
    report["picture_ok"] = fig is not None
    report["repr"] = repr(c)
    report["wall_s"] = time.monotonic() - started
    report["ok"] = True
except Exception:
    report["error"] = traceback.format_exc()
finally:
    (shots / "report.json").write_text(json.dumps(report, indent=1))
    print("gui_snapshot: report in", shots / "report.json", "ok" if report["ok"] else "FAILED",
          flush=True)
    if os.environ.get("CHAIN_GUI_EXIT", "1") != "0":
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0 if report["ok"] else 1)
