"""The GUI of a chain run: watch the cascade in YADE's 3D view, with live plots, in slow motion.

    yade yade-scripts/chain.py --n 32 --alpha 1.5 [--gui-speed 0.12]

chain.py calls `watch` instead of running in batch when YADE has a display
(no -n). It opens

- the 3D view (yade.qt): orthographic, looking across the chain along -z,
  the chain filling the width. Spheres at rest (the front, at the smallest
  eps, has not reached them) are light grey; once reached, a sphere takes
  the colour of its fragment (the colours of final.png: tab10 by fragment
  id, with tab10's grey replaced by gold), recoloured at every rupture. The
  fixed end spheres are dark grey. Intact liquid bridges are drawn as
  cylinders between the spheres whose thickness and colour follow the
  capillary force: thick and blue at F(S0), thinning to green as the bridge
  is stretched towards S_r; a broken bridge is not drawn. A text overlay
  gives t, the front (bridge and x), the broken bridges and the fragments.
- live plots (yade.plot): the front position and the number of broken
  bridges against time, and the kinetic energy of the spheres.
- slow motion: a PyRunner sleeps so that simulated time advances at
  `speed` microseconds per wall-clock second (DEFAULT_SPEED: the default
  chain, n = 32, alpha = 1.5, whose run lasts 3.07 us, takes about 25 s).

Nothing here changes a force or a position: the bridges are drawn from
YADE interactions with no InteractionLoop (no engine computes them), and
the PyRunner only reads state, sets colours and sleeps, so the run
directory is byte-identical to the batch run's (tests/test_gui.py).

At the prompt, `chain` (builtins) is the session: chain.speed changes the
slow motion while it runs; when the run has ended chain.summary,
chain.events, chain.final (pandas) and chain.picture() hold the result.
"""
import builtins
import math
import sys
import time
import traceback
from pathlib import Path

import numpy as np
import yade
import yade._utils
from yade.wrapper import (Gl1_NormPhys, Gl1_Sphere, Ig2_Sphere_Sphere_ScGeom, InteractionLoop,
                          Ip2_FrictMat_FrictMat_FrictPhys, PyRunner)

O = yade.Omega()

DEFAULT_SPEED = 0.12      # simulated microseconds per wall-clock second
SLOT = "_chain_gui"       # the builtins name the PyRunner evaluates
NAME = "chain"            # the builtins name of the session at the prompt
ON_START = []             # callables(session) run once the run has started (a driver)

# tab10 by fragment id (final.png's colours), its grey replaced by gold: grey means "at rest"
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
           "#8c564b", "#e377c2", "#e6ab02", "#bcbd22", "#17becf")
AT_REST = (0.72, 0.72, 0.72)    # not reached by the front yet
FIXED = (0.25, 0.25, 0.25)      # the fixed end spheres
BACKGROUND = (1.0, 1.0, 1.0)
BRIDGE_RADIUS = 0.3             # cylinder radius at F(S0), in sphere radii
THINNEST = 0.12                 # cylinder radius at F(S_r), relative to the one at F(S0)
VIEW_HEIGHT = 420               # pixels; the width is the screen's (at most 1240)
FRAME_HZ = 30                   # refresh of the overlay (Qt timer), per second


def _rgb(hex_colour):
    h = hex_colour.lstrip("#")
    return tuple(int(h[i:i + 2], 16) / 255.0 for i in (0, 2, 4))


PALETTE_RGB = tuple(_rgb(c) for c in PALETTE)


def fragment_colour(fragment_id):
    """RGB (0..1) of fragment `fragment_id` (1-based from sphere 1, as in final.csv)."""
    return PALETTE_RGB[(int(fragment_id) - 1) % len(PALETTE_RGB)]


def sphere_colours(intact, reached):
    """Colour of every sphere: fixed ends dark grey, spheres the front has not reached
    light grey, the others the colour of their fragment. intact: (n-1,) bridges;
    reached: (n-1,) bridges the front has reached."""
    intact = np.asarray(intact, bool)
    reached = np.asarray(reached, bool)
    n = intact.size + 1
    frag = np.concatenate([[1], 1 + np.cumsum(~intact)])
    hit = np.zeros(n, bool)
    hit[:-1] |= reached
    hit[1:] |= reached
    colours = [fragment_colour(f) if hit[j] else AT_REST for j, f in enumerate(frag)]
    colours[0] = colours[-1] = FIXED
    return colours


def _qt():
    from PyQt5 import QtCore, QtWidgets
    return QtCore, QtWidgets


def _spin(seconds=0.0):
    """Process Qt events for `seconds` (at least once)."""
    _, QtWidgets = _qt()
    app = QtWidgets.QApplication.instance()
    end = time.monotonic() + seconds
    while True:
        app.processEvents()
        if time.monotonic() >= end:
            return
        time.sleep(0.01)


def _keep_interactive_backend():
    """Ignore matplotlib.use('Agg') from modules imported later (e.g. the final picture's):
    switching pyplot's backend closes every figure, the live plots included. A figure
    saves to PNG on any backend, so those modules work unchanged."""
    import matplotlib
    if getattr(matplotlib.use, "_chain_gui", False):
        return
    real_use = matplotlib.use

    def use(backend, *args, **kwargs):
        if str(backend).lower() in ("agg", "pdf", "svg", "ps", "cairo", "template"):
            return None
        return real_use(backend, *args, **kwargs)

    use._chain_gui = True
    matplotlib.use = use
    import matplotlib.pyplot as plt
    if matplotlib.get_backend().lower() in ("agg", "pdf", "svg", "ps", "cairo", "template"):
        plt.switch_backend("QtAgg")


class NotFinished:
    """What chain.summary, chain.events and chain.final are until the run has ended: it
    says so when shown, is false, and raises RuntimeError with that sentence when used
    as data (chain.summary["n_fragments"] before the end)."""

    def __init__(self, session, what):
        self._session, self._what = session, what

    def _message(self):
        s = self._session
        if s.ended:
            return (f"chain.{self._what}: the run did not complete, nothing was written to "
                    f"{s.out}")
        state = "running" if O.running else "paused"
        return (f"chain.{self._what}: the run has not finished yet ({state}, step "
                f"{s.step()}, t = {s.time():.4g} s); it is filled in when the run ends "
                "(chain.ended)")

    def __repr__(self):
        return self._message()

    __str__ = __repr__

    def __bool__(self):
        return False

    def __getitem__(self, key):
        raise RuntimeError(self._message())

    def __len__(self):
        raise RuntimeError(self._message())

    def __iter__(self):
        raise RuntimeError(self._message())

    def __getattr__(self, name):
        if name.startswith("_"):   # Python's and IPython's probes: a plain AttributeError
            raise AttributeError(name)
        raise RuntimeError(self._message())


class Session:
    """The chain run in the GUI, as `chain` at YADE's prompt.

    While it runs:
        chain.speed = 0.5       slow motion, simulated us per wall second (0: no pacing)
        chain.hold_when = f     pause once f(engine) is true (checked every chain.period
                                steps, paused within 1/30 s); O.run() resumes
        chain.screenshot(path)  PNG of the 3D view (what='plot': the live plots)
        chain.summary           says that the run has not finished (NotFinished)
    After the run (chain.ended):
        chain.summary           the summary dict (summary.json)
        chain.events            events.csv as a pandas DataFrame
        chain.final             final.csv as a pandas DataFrame
        chain.snapshots()       the snapshots as a pandas DataFrame
        chain.picture()         show final.png (drawn from final.csv if the run has none)
        chain.out               the run directory
    """

    def __init__(self, engine, params, derived, out_dir, finish, speed):
        self.engine, self.params, self.derived = engine, params, derived
        self.out = Path(out_dir)
        self._finish = finish
        self.speed = DEFAULT_SPEED if speed is None else float(speed)
        self.hold_when = None
        self._hold_asked = False
        self.ended = False          # finish has run (the run directory is written, or failed)
        self._data = {}             # summary, events, final once the run is written
        self.view = self.widget = self.label = self.legend = self.figure = None
        self._engine_done = False   # set in YADE's loop by engine.on_finish
        self._timer = None
        self._pace = None           # (wall time, simulated time, rate) of the pacing
        self._tick_error = None
        self._plot_ok = False
        n = params.n
        self.n = n
        self._e_front = int(np.argmin(np.asarray(engine.eps, float)))
        self._eps_front = float(np.asarray(engine.eps, float)[self._e_front])
        # SPEC.md section 7: with absolute positions, thresholds below ~1e-12 are not resolved
        self._eps_note = ", unresolved below ~1e-12" if self._eps_front < 1e-12 else ""
        self._shown = None          # (intact, reached) last drawn
        self._bridges = []          # the interactions drawn as bridges
        self._force_lo = self._force_hi = None
        self.period = max(20, n)    # steps between two ticks

    summary = property(lambda self: self._got("summary"), lambda self, v: self._put("summary", v),
                       doc="summary.json of the run (a dict), once it has ended")
    events = property(lambda self: self._got("events"), lambda self, v: self._put("events", v),
                      doc="events.csv of the run (a DataFrame), once it has ended")
    final = property(lambda self: self._got("final"), lambda self, v: self._put("final", v),
                     doc="final.csv of the run (a DataFrame), once it has ended")

    def _got(self, what):
        value = self._data.get(what)
        return NotFinished(self, what) if value is None else value

    def _put(self, what, value):
        self._data[what] = value

    def __repr__(self):
        state = ("ended" if self.ended else "running" if O.running else "paused")
        return (f"<chain n = {self.n}, {state}, step {self.step()}: chain.summary, chain.events, "
                f"chain.final, chain.picture(), chain.speed = {self.speed:g} us/s; "
                f"help(chain) for more>")

    # -- state of the chain --------------------------------------------------------------------
    def positions(self):
        coords = yade._utils.coordsAndDisplacements(0)[0]
        return np.fromiter(coords, float, len(coords))[:self.n]

    def front(self, x=None):
        """(bridge index 0-based, x of its middle in m) of the front, or (None, None)."""
        row = self.engine.reached[self._e_front]
        hit = np.flatnonzero(row)
        if not hit.size:
            return None, None
        k = int(hit[-1])
        x = self.positions() if x is None else x
        return k, 0.5 * (x[k] + x[k + 1])

    def time(self):
        """Simulated time (s): of the last step once the engine has ended (as in summary.json;
        YADE's counter is one further), else of YADE's current iteration."""
        e = self.engine
        return (e.steps if e.done else O.iter) * self.derived.dt

    def step(self):
        e = self.engine
        return e.steps if e.done else O.iter

    def kinetic_energy(self, v=None):
        m = self.derived.mass
        if v is None:
            v = [O.bodies[i].state.vel[0] for i in range(self.n)]
        return float(sum(0.5 * m * vi ** 2 for vi in v[1:-1]))

    # -- setting up ----------------------------------------------------------------------------
    def start(self):
        """Open the view and the plots, add the PyRunner, start the run."""
        engine = self.engine
        engine.on_finish = self._engine_finished
        # bridge_engine keeps the Python thread state of YADE's loop between steps; in the
        # GUI a pause and resume (Controller, Return key, hold_when) then segfaults YADE.
        # Only the speed of PyRunner depends on it, never a value.
        if hasattr(engine, "keep_thread_state"):
            engine.keep_thread_state = False
        self._make_bridges()
        try:
            self._open_view()
        except Exception:  # no view: the run and the plots go on
            print("gui: the 3D view could not be set up:\n" + traceback.format_exc(),
                  file=sys.stderr)
        try:
            self._open_plots()
        except Exception:
            print("gui: the live plots could not be opened:\n" + traceback.format_exc(),
                  file=sys.stderr)
        self._update_visuals(force=True)
        setattr(builtins, SLOT, self)
        setattr(builtins, NAME, self)
        taken = getattr(sys.modules.get("__main__"), NAME, self)
        if taken is not self:   # the prompt's globals would hide the builtin
            print(f"gui: `{NAME}` is already defined at the prompt; the session is "
                  f"builtins.{NAME}", file=sys.stderr)
        O.engines = O.engines + [PyRunner(command=SLOT + ".tick()", iterPeriod=self.period,
                                          initRun=True, label="gui")]
        QtCore, _ = _qt()
        self._timer = QtCore.QTimer()
        self._timer.timeout.connect(self._on_timer)
        self._timer.start(int(1000 / FRAME_HZ))
        pace = (f"slow motion {self.speed:g} us of simulated time per second"
                if self.speed > 0 else "no slow motion")
        print(f"gui: {pace}; `{NAME}` at the prompt (chain.speed = ... to change it; "
              f"after the run chain.summary, chain.events, chain.final, chain.picture())",
              flush=True)
        O.run()
        for hook in list(ON_START):
            hook(self)

    def _make_bridges(self):
        """One interaction per bridge, drawn by Gl1_NormPhys; no engine ever computes them.

        utils.createInteraction needs an InteractionLoop in O.engines for its functors:
        one is there only while the interactions are created, never while the run runs.
        """
        from yade import utils
        engines = O.engines
        O.engines = engines + [InteractionLoop([Ig2_Sphere_Sphere_ScGeom()],
                                               [Ip2_FrictMat_FrictMat_FrictPhys()], [])]
        try:
            self._bridges = [utils.createInteraction(k, k + 1) for k in range(self.n - 1)]
        except Exception as exc:   # e.g. a scene with interactions of its own
            self._bridges = []
            print(f"gui: bridges not drawn ({exc})", file=sys.stderr)
        finally:
            O.engines = engines
        S = np.array([self.derived.S0, self.derived.S_r])
        try:
            f0, fr = (float(f) for f in self.engine.capillary_forces(S))
        except Exception:
            f0, fr = 1.0, 1.0
        self._force_hi, self._force_lo = f0, min(fr, f0 * 0.999)
        Gl1_NormPhys.maxFn = f0
        Gl1_NormPhys.maxRadius = BRIDGE_RADIUS * self.params.radius
        Gl1_NormPhys.signFilter = 0
        Gl1_NormPhys.slices = 24
        Gl1_NormPhys.stacks = 1

    def _open_view(self):
        from yade import qt
        QtCore, QtWidgets = _qt()
        r = qt.Renderer()
        r.bgColor = BACKGROUND
        r.intrPhys = True
        r.intrGeom = False
        r.lightColor = (0.75, 0.75, 0.75)
        r.light2Color = (0.35, 0.35, 0.35)
        Gl1_Sphere.quality = 3
        Gl1_Sphere.stripes = False
        self.view = qt.views()[0] if qt.views() else qt.View()
        _spin(0.05)
        self.widget = next((w for w in QtWidgets.QApplication.topLevelWidgets()
                            if w.metaObject().className() == "yade::GLViewer"), None)
        screen = QtWidgets.QApplication.primaryScreen().availableGeometry()
        width = max(400, min(1240, screen.width() - 20))
        height = VIEW_HEIGHT
        if self.widget is not None:
            self.widget.setWindowTitle(f"chain n = {self.n}, alpha = {self.derived.alpha:.4g}")
            self.widget.resize(width, height)
            self.widget.move(screen.x(), screen.y())
            self._make_overlay()
        controller = getattr(qt, "controller", None)
        if controller is not None:
            controller.move(screen.x(), screen.y() + height + 40)
        _spin(0.1)
        self.frame()

    def frame(self):
        """Orthographic, looking along -z, the whole chain filling the width of the view."""
        v = self.view
        if v is None:
            return
        w, h = v.screenSize
        R = self.params.radius
        L = self.derived.length
        v.ortho = True
        v.viewDir = (0, 0, -1)
        v.upVector = (0, 1, 0)
        v.timeDisp = ""   # t is in the overlay
        half_width = 0.5 * L + 1.6 * R
        v.fitSphere((0.5 * L, 0.0, 0.0), half_width * min(1.0, h / max(w, 1)))

    def _make_overlay(self):
        _, QtWidgets = _qt()
        style = ("QLabel { color: #202020; background-color: rgba(255, 255, 255, 215); "
                 "border: 1px solid #b0b0b0; padding: 3px 7px; font-size: 13px; }")
        self.label = QtWidgets.QLabel(self.widget)
        self.label.setStyleSheet(style)
        self.label.move(170, 8)
        self.label.show()
        self.legend = QtWidgets.QLabel(self.widget)
        self.legend.setStyleSheet(style)
        self.legend.setText(self._legend_html())
        self.legend.adjustSize()
        self.legend.move(8, VIEW_HEIGHT - self.legend.height() - 8)
        self.legend.show()

    def _legend_html(self):
        def dot(rgb):
            return "<span style='color:#%02x%02x%02x'>&#9679;</span>" % tuple(
                int(round(255 * c)) for c in rgb)
        frags = "".join(dot(c) for c in PALETTE_RGB[1:7])
        return (f"{dot(AT_REST)} at rest (front not arrived) &nbsp; {dot(FIXED)} fixed end "
                f"&nbsp; {frags} fragments &nbsp; "
                "<span style='color:#0000ff'>&#9644;</span> liquid bridge: thick blue at "
                "F(S<sub>0</sub>), thin green near rupture (S<sub>r</sub>) &nbsp; "
                f"R = {self.params.radius * 1e6:.3g} &micro;m")

    def _status_html(self):
        e, d = self.engine, self.derived
        x = self.positions()
        k, xf = self.front(x)
        broken = int(np.count_nonzero(~e.intact))
        frags = broken + 1
        head = (f"<b>n = {self.n}, &alpha; = {d.alpha:.4g}</b> &nbsp; "
                f"t = {self.time() * 1e6:.3f} &micro;s (step {self.step()})")
        if self.ended:
            head += " &nbsp; <b>ended</b>" + (f" ({e.ended_by})" if getattr(e, "ended_by", None)
                                                else "")
        elif not O.running:
            head += " &nbsp; <i>paused</i>"
        elif self.speed > 0:
            head += f" &nbsp; slow motion {self.speed:g} &micro;s/s"
        front = ("front: not started" if k is None else
                 f"front (&epsilon; = {self._eps_front:g}{self._eps_note}) at bridge {k + 1} "
                 f"of {self.n - 1}, "
                 f"x = {xf * 1e6:.1f} &micro;m")
        return (f"{head}<br>{front} &nbsp; broken bridges: {broken} of {self.n - 1} "
                f"&nbsp; fragments: {frags}")

    def _open_plots(self):
        _keep_interactive_backend()
        from yade import plot
        plot.resetData()
        plot.plots = {"t_us": (("front_um", "b-"), None, ("broken", "r-")),
                      "t_us ": (("Ek_fJ", "g-"),)}
        plot.labels = {"t_us": "t (µs)", "front_um": "front position x (µm)",
                       "broken": "broken bridges", "Ek_fJ": "kinetic energy of the spheres (fJ)"}
        plot.scientific = False
        plot.legendLoc = ("lower right", "center right")   # the curves rise to the upper right
        plot.liveInterval = 0.5
        self._add_plot_point()
        import warnings
        with warnings.catch_warnings():   # yade.plot gives a line's colour twice
            warnings.filterwarnings("ignore", "color is redundantly defined")
            plot.plot(subPlots=True)
        figs = {ref.line.axes.get_figure() for ref in plot.currLineRefs}
        self.figure = next(iter(figs), None)
        if self.figure is not None:
            from matplotlib.ticker import MaxNLocator
            self.figure.set_size_inches(7.6, 5.6)
            self.figure.suptitle(f"chain n = {self.n}, α = {self.derived.alpha:.4g}: "
                                 f"front (ε = {self._eps_front:g}{self._eps_note}), "
                                 "ruptures, energy", fontsize=11)
            self.figure.subplots_adjust(left=0.11, right=0.89, top=0.9, bottom=0.09, hspace=0.38)
            for ax in self.figure.axes:
                if any(line.get_label() == plot.labels["broken"] for line in ax.get_lines()):
                    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
            try:
                window = self.figure.canvas.manager.window
                _, QtWidgets = _qt()
                screen = QtWidgets.QApplication.primaryScreen().availableGeometry()
                window.resize(760, 560)
                window.move(screen.x() + 370, screen.y() + VIEW_HEIGHT + 40)
            except Exception:
                pass
        self._plot_ok = True

    def _add_plot_point(self, x=None, v=None):
        from yade import plot
        x = self.positions() if x is None else x
        _, xf = self.front(x)
        plot.addData(t_us=self.time() * 1e6,
                     front_um=(xf * 1e6 if xf is not None else float("nan")),
                     broken=int(np.count_nonzero(~self.engine.intact)),
                     Ek_fJ=self.kinetic_energy(v) * 1e15)

    # -- every `period` steps, in YADE's loop ---------------------------------------------------
    def tick(self):
        """The PyRunner: colours, bridges, plot data, hold, slow motion. Reads state only."""
        try:
            engine = self.engine
            if engine.done:
                return
            x = self.positions()
            self._update_visuals(x)
            if self._plot_ok:
                self._add_plot_point(x)
            hold = self.hold_when
            if hold is not None and hold(engine):
                # O.pause() from the Qt main thread (_on_timer), as the Controller's Pause
                # button does; this step waits for it, so the loop stops right after it
                self.hold_when = None
                self._hold_asked = True
                give_up = time.monotonic() + 2.0
                while self._hold_asked and time.monotonic() < give_up:
                    time.sleep(0.002)
                return
            self._slow_down()
        except Exception:  # never unwind into YADE's C++ loop
            if self._tick_error is None:
                self._tick_error = traceback.format_exc()
                print("gui: error in the view update (the run goes on):\n" + self._tick_error,
                      file=sys.stderr, flush=True)

    def _slow_down(self):
        speed = self.speed
        if not speed or speed <= 0:
            self._pace = None
            return
        now = time.perf_counter()
        t = O.iter * self.derived.dt
        rate = speed * 1e-6            # simulated seconds per wall second
        if self._pace is None or self._pace[2] != rate:
            self._pace = (now, t, rate)
            return
        wall0, t0, _ = self._pace
        ahead = wall0 + (t - t0) / rate - now
        if ahead > 0:
            time.sleep(min(ahead, 0.5))
        elif ahead < -0.25:            # paused, or YADE slower than asked: no catching up
            self._pace = (now, t, rate)

    def _update_visuals(self, x=None, force=False):
        engine = self.engine
        intact = engine.intact.copy()
        reached = engine.reached[self._e_front].copy()
        if force or self._shown is None or not (np.array_equal(intact, self._shown[0]) and
                                                np.array_equal(reached, self._shown[1])):
            for body, colour in zip(O.bodies, sphere_colours(intact, reached)):
                body.shape.color = colour
            self._shown = (intact, reached)
        self._update_bridges(self.positions() if x is None else x, intact)

    def _update_bridges(self, x, intact):
        if not self._bridges:
            return
        S = x[1:] - x[:-1] - 2.0 * self.params.radius
        try:
            force = np.asarray(self.engine.capillary_forces(S), float)
        except Exception:
            force = np.full(S.shape, self._force_hi)
        lo, hi = self._force_lo, self._force_hi
        rel = np.clip((force - lo) / (hi - lo), 0.0, 1.0) if hi > lo else np.ones_like(force)
        shown = hi * (THINNEST + (1.0 - THINNEST) * rel)
        for k, inter in enumerate(self._bridges):
            phys, geom = inter.phys, inter.geom
            if not intact[k]:
                if phys.normalForce[0] != 0.0:
                    phys.normalForce = (0.0, 0.0, 0.0)
                continue
            half = 0.5 * (x[k + 1] - x[k])
            geom.contactPoint = (x[k] + half, 0.0, 0.0)
            geom.refR1 = geom.refR2 = half
            phys.normalForce = (-float(shown[k]), 0.0, 0.0)

    # -- in the Qt main thread -----------------------------------------------------------------
    def _engine_finished(self, engine):
        """engine.on_finish, in YADE's loop: only a flag. The run directory is written by
        _after_run in the Qt main thread (matplotlib, and Qt, must not be used from here)."""
        self._engine_done = True

    def _on_timer(self):
        try:
            if self._hold_asked:
                O.pause()                 # the loop stops after the current step
                self._hold_asked = False  # ... which the PyRunner lets finish now
                self._pace = None
            if self._engine_done:
                if O.running:   # Play pressed after the end: nothing may move on
                    O.pause()
                if not self.ended:
                    self._after_run()
            elif not O.running:   # paused: show the state of the last step, not the last tick
                self._update_visuals()
            if self.label is not None:
                self.label.setText(self._status_html())
                self.label.adjustSize()
        except RuntimeError:   # the view was closed: its overlay is gone
            self.label = None
        except Exception:
            if self._tick_error is None:
                self._tick_error = traceback.format_exc()
                print("gui: " + self._tick_error, file=sys.stderr, flush=True)

    def _after_run(self):
        self.ended = True
        engine = self.engine
        try:
            returned = self._finish(engine)
        except Exception:
            returned = None
            engine.failed = getattr(engine, "failed", 0) or 1
            print("gui: finishing the run failed:\n" + traceback.format_exc(), file=sys.stderr)
        reached = engine.reached[self._e_front]
        x, v = getattr(engine, "final_x", None), getattr(engine, "final_v", None)
        x = self.positions() if x is None else np.asarray(x)
        try:
            for body, colour in zip(O.bodies, sphere_colours(engine.intact, reached)):
                body.shape.color = colour
            self._update_bridges(x, engine.intact)
            if self._plot_ok:
                self._add_plot_point(x, v)
        except Exception:
            pass
        if getattr(engine, "failed", False) or not (self.out / "summary.json").is_file():
            print(f"gui: the run did not complete; nothing was written to {self.out}",
                  flush=True)
            return
        try:
            self._load(returned)
        except Exception:
            print("gui: could not read the run directory back:\n" + traceback.format_exc(),
                  file=sys.stderr)
            return
        print(f"gui: run written to {self.out}. At the prompt, `{NAME}`: chain.summary (dict), "
              "chain.events and chain.final (pandas DataFrames), chain.picture(); "
              "help(chain) for more.", flush=True)

    def _load(self, returned=None):
        import json

        import pandas as pd
        self.summary = (returned if isinstance(returned, dict)
                        else json.loads((self.out / "summary.json").read_text()))
        self.events = pd.read_csv(self.out / "events.csv")
        self.final = pd.read_csv(self.out / "final.csv")

    # -- for the user and for tests ------------------------------------------------------------
    def snapshots(self):
        """The run's snapshots as a pandas DataFrame (rundir.read_snapshots)."""
        from model import rundir
        return rundir.read_snapshots(self.out)

    def picture(self):
        """Show final.png of the run in a window; draw the final chain from final.csv if
        the run has no final.png (pass --picture to have one written). Returns the figure."""
        import matplotlib.pyplot as plt
        png = self.out / "final.png"
        if png.is_file():
            img = plt.imread(str(png))
            fig = plt.figure(figsize=(img.shape[1] / 100, img.shape[0] / 100))
            ax = fig.add_axes([0, 0, 1, 1])
            ax.imshow(img)
            ax.set_axis_off()
        else:
            fig = self._draw_final(plt)
        fig.show()
        return fig

    def _draw_final(self, plt):
        from matplotlib.collections import PatchCollection
        from matplotlib.patches import Circle
        if isinstance(self.final, NotFinished):
            raise RuntimeError("the run has not ended yet (see chain.ended)")
        um, R = 1e6, self.params.radius * 1e6
        x = self.final["x_m"].to_numpy() * um
        frag = self.final["fragment"].to_numpy()
        colours = [fragment_colour(f) for f in frag]
        colours[0] = colours[-1] = FIXED
        fig, ax = plt.subplots(figsize=(12, 1.9))
        ax.add_collection(PatchCollection([Circle((xi, 0.0), R) for xi in x],
                                          facecolors=colours, edgecolors="k", linewidths=0.4))
        ax.set_xlim(x[0] - 2 * R, x[-1] + 2 * R)
        ax.set_ylim(-2.5 * R, 2.5 * R)
        ax.set_aspect("equal")
        ax.set_yticks([])
        ax.grid(False)
        ax.set_xlabel("x (µm)")
        s = self.summary or {}
        ax.set_title(f"n = {self.n}, α = {self.derived.alpha:.4g}: "
                     f"{s.get('n_fragments', int(frag.max()))} fragments (final.csv; "
                     "no final.png in the run)", fontsize=11)
        fig.tight_layout()
        return fig

    def spin(self, seconds):
        """Let the GUI run for `seconds` (Qt events processed): for scripts that drive it."""
        _spin(seconds)

    def wait(self, condition, timeout, poll=0.05):
        """Process Qt events until condition() is true (True) or `timeout` s pass (False)."""
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > end:
                return False
            _spin(poll)
        return True

    def screenshot(self, path, what="view", method="x11"):
        """Save a PNG of the 3D view or the live plots (gui_capture.screenshot)."""
        import gui_capture
        return gui_capture.screenshot(self, path, what, method)

    def save_plot(self, path, dpi=100):
        """The live plots' figure as a PNG (gui_capture.save_plot)."""
        import gui_capture
        return gui_capture.save_plot(self, path, dpi)


def watch(engine, params, derived, out_dir, finish, speed=None):
    """Show the run in YADE's GUI and start it; returns None at once, the run going on
    in YADE's loop. When the engine has ended, `finish(engine)` writes the run directory
    (in the Qt main thread) and `chain` at the prompt holds its results.

    speed: slow motion in simulated microseconds per wall-clock second (None:
    DEFAULT_SPEED; 0: as fast as YADE runs). Nothing here changes the physics.
    """
    if speed is not None and not (math.isfinite(float(speed)) and float(speed) >= 0):
        raise ValueError(f"gui speed: {speed!r} (valid: a number >= 0 us/s, 0 = no slow motion)")
    session = Session(engine, params, derived, out_dir, finish, speed)
    session.start()
    return None
