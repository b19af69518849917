"""Pictures of the GUI of a chain run (gui.py): the 3D view and the live plots as PNG files.

`chain.screenshot(path)` and `chain.save_plot(path)` at YADE's prompt call these;
the GUI tests (tests/test_gui.py) take their screenshots with them.
"""
import subprocess
import time
from pathlib import Path
from shutil import which

from gui import _spin  # Qt events processed while waiting


def screenshot(session, path, what="view", method="x11"):
    """Save a PNG of the 3D view (what='view', with its overlay) or of the live plot
    window (what='plot'). method='x11': the window as the X server shows it
    (ImageMagick's `import -window`; other windows on top of it show too);
    method='gl', or without `import`: the view from its OpenGL frame buffer
    (GLViewer.saveSnapshot, no overlay), the plots with savefig. Returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    widget = session.widget
    if what == "plot":
        widget = getattr(getattr(session.figure, "canvas", None), "manager", None)
        widget = getattr(widget, "window", None)
    _spin(0.3)
    if method == "x11" and widget is not None and which("import"):
        wid = str(int(widget.winId()))
        done = subprocess.run(["import", "-window", wid, str(path)], capture_output=True,
                              timeout=60)
        if done.returncode == 0 and path.is_file():
            return path
    if what == "plot":
        return save_plot(session, path)
    if path.exists():
        path.unlink()
    session.view.saveSnapshot(str(path))   # written at the next redraw
    session.wait(path.is_file, 10)
    _spin(0.2)
    return path


def save_plot(session, path, dpi=100):
    """The live plots' figure as a PNG (matplotlib savefig).

    yade.plot redraws the figure from its own thread: that thread is stopped while
    the figure is saved (it ends at its next round, its draw finishes within the
    wait) and a new one started afterwards."""
    import _thread

    from yade import plot
    live = plot.live
    plot.liveTimeStamp = -1.0   # the running updater returns at its next round
    _spin(max(0.3, min(plot.liveInterval, 1.0)))
    try:
        for attempt in range(3):
            try:
                session.figure.savefig(str(path), dpi=dpi)
                return Path(path)
            except Exception:
                if attempt == 2:
                    raise
                _spin(0.2)
    finally:
        if live and plot.live:
            _thread.start_new_thread(plot.liveUpdate, (time.time(),))
