"""Recording a running YADE scene with liquid bridges: ParaView files, statistics, events.

    recorder = SceneRecorder(bridges, every=500, vtk="runs/my-scene/vtk")
    O.engines = [..., bridges.runner(), recorder.runner(), NewtonIntegrator(...)]
    O.run(20000, True)
    recorder.check()
    recorder.statistics()     # DataFrame: bridges, contacts, clusters, ... every 500 steps
    recorder.events()         # DataFrame: every engine event (model/bridge_events.py)
    recorder.clusters()       # cluster id of every sphere now (model/clusters.py)

`SceneRecorder` works with any scene that has a capillary_bridges.CapillaryBridges
engine, facets and walls included (YADE's own VTKRecorder with "intr" crashes
there); it uses the engine's public API only (bridged_pairs, pair_forces,
stats, on). `ChainRecorder` writes the same files for the paper's chain
(`--vtk-every` of chain.py and native_chain.py: fragment ids, intact bridges with
their force, gap and volume). The files are model/paraview.py's: spheres with
id, radius, velocity, cluster (and the chain's `fragment`, numbered from 1 as
in final.csv), bridges as lines with force, gap, volume; `.pvd` collections
with the times. A recorder's PyRunner goes after the engine that computes the
bridge forces, so a frame's forces are those of its positions.
"""
import builtins
import itertools
import sys

import numpy as np
import yade
from yade.wrapper import PyRunner

from model import bridge_events, chain_rules, clusters, fragments, paraview

O = yade.Omega()
_serial = itertools.count()
STATS_COLUMNS = ("step", "t_s", "bridges", "contacts", "formed", "preformed", "reformed",
                 "ruptured", "clusters", "largest_cluster", "mean_bridges_per_sphere")


def _slot(obj, prefix):
    name = f"_{prefix}{next(_serial)}"
    setattr(builtins, name, obj)
    return name


class SceneRecorder:
    """Every `every` steps: a row of bridge statistics and (vtk: a folder) a ParaView frame.

    bridges: the scene's CapillaryBridges; spheres: body ids of the spheres to record
    (default: every sphere body, read at the first record); events: the kinds of events
    to keep ("*": all, including contacts; None: none; "ruptured", ...), registered now,
    so create the recorder before the run to see the pre-formed bridges; prefix: of the
    file names. A bridge's volume is the one its `formed` event reported.
    An exception in a record is kept (check() re-raises it), printed, the run paused.
    """

    def __init__(self, bridges, every=1000, vtk=None, spheres=None, events="*", prefix=""):
        if not (isinstance(every, int) and every >= 1):
            raise ValueError(f"every: an integer >= 1 expected, got {every!r}")
        self.bridges, self.every = bridges, every
        self.writer = paraview.SceneWriter(vtk, prefix) if vtk is not None else None
        self.spheres = None if spheres is None else np.asarray(spheres, np.int64)
        self.rows = []
        self.error = None
        self._volumes = {}
        self.log = bridge_events.EventLog() if events else None
        bridges.on("formed", self._formed)
        if self.log is not None:
            bridges.on(events, self.log)
        self.slot = _slot(self, "scene_recorder")

    def _formed(self, ev):
        self._volumes[(ev.id1, ev.id2)] = ev.volume

    def runner(self, label=None):
        """The PyRunner that records every `every` steps (put it after bridges.runner())."""
        return PyRunner(command=f"{self.slot}.record()", iterPeriod=self.every, initRun=True,
                        label=label or self.slot.lstrip("_"))

    def _sphere_ids(self):
        if self.spheres is None:
            self.spheres = np.array([b.id for b in O.bodies
                                     if type(b.shape).__name__ == "Sphere"], np.int64)
        return self.spheres

    def bridges_now(self):
        """(pairs (k, 2) body ids, gap (m), force (N), volume (m^3)) of the intact bridges
        between recorded spheres, at the last engine step."""
        ids = self._sphere_ids()
        pairs = self.bridges.bridged_pairs()
        id1, id2, gap, force = self.bridges.pair_forces()
        pairs = pairs[np.isin(pairs[:, 0], ids) & np.isin(pairs[:, 1], ids)]
        key = dict(zip(zip(id1.tolist(), id2.tolist()), range(id1.size)))
        where = np.array([key.get(p, -1) for p in map(tuple, pairs.tolist())], np.int64)
        pairs = pairs[where >= 0]   # a bridge formed by form() before YADE saw the pair
        where = where[where >= 0]
        fallback = self.bridges.volume if not callable(self.bridges.volume) else np.nan
        volume = np.array([self._volumes.get(p, fallback) for p in map(tuple, pairs.tolist())],
                          float)
        return pairs, gap[where], force[where], volume

    def clusters(self):
        """Cluster id (0, 1, ... by smallest member) of every recorded sphere, now."""
        return clusters.body_clusters(self._sphere_ids(), self.bridges.bridged_pairs())

    def record(self):
        """One record (PyRunner); never raises into YADE's loop."""
        if self.error is not None:
            return
        try:
            self._record()
        except Exception as exc:  # noqa: BLE001 - kept and re-raised by check()
            self.error = exc
            print(f"error: SceneRecorder at step {O.iter}: {type(exc).__name__}: {exc}",
                  file=sys.stderr, flush=True)
            O.pause()

    def _record(self):
        k, t = O.iter, O.time
        ids = self._sphere_ids()
        pairs, gap, force, volume = self.bridges_now()
        rows = clusters.rows_of(ids, pairs)
        cluster = clusters.cluster_ids(ids.size, rows)
        sizes = clusters.cluster_sizes(cluster)
        st = self.bridges.stats()
        self.rows.append((k, t, st["bridges"], st["contacts"], st["formed"], st["preformed"],
                          st["reformed"], st["ruptured"], int(sizes.size),
                          int(sizes.max(initial=0)), 2.0 * st["bridges"] / max(ids.size, 1)))
        if self.writer is not None:
            bodies = [O.bodies[int(i)] for i in ids]
            centres = np.array([b.state.pos for b in bodies], float).reshape(-1, 3)
            vel = np.array([b.state.vel for b in bodies], float).reshape(-1, 3)
            radii = np.array([b.shape.radius for b in bodies], float)
            self.writer.write(k, t, centres, radii, velocity=vel, ids=ids, pairs=rows,
                              force=force, gap=gap, volume=volume, cluster=cluster)

    def statistics(self):
        """The records as a pandas DataFrame (STATS_COLUMNS)."""
        import pandas as pd
        return pd.DataFrame(self.rows, columns=list(STATS_COLUMNS))

    def events(self):
        """Every event kept (see `events`) as a DataFrame (bridge_events.EVENT_COLUMNS)."""
        if self.log is None:
            raise ValueError("events: this recorder keeps no events (events=None)")
        return self.log.frame()

    def check(self):
        """Re-raise an exception a record kept."""
        if self.error is not None:
            raise self.error


def chain_bridges(monitor, x):
    """(intact, gap S (m), capillary force (N, 0 where broken)) of a chain monitor's
    bridges at positions x: the plugin (bridge_engine) and the Hertz-Mindlin chain have
    `intact` and `capillary_forces`; the native chain reads YADE's interactions."""
    S = chain_rules.gap(x[:-1], x[1:], 2.0 * monitor.params.radius)
    if hasattr(monitor, "read_bridges"):          # native_chain.NativeMonitor
        intact, force = monitor.read_bridges()
        return intact, S, np.where(intact, force, 0.0)
    intact = np.array(monitor.intact, dtype=bool)
    return intact, S, np.where(intact, monitor.capillary_forces(S), 0.0)


class ChainRecorder:
    """The chain's ParaView files (`--vtk-every`): every `every` steps and at the end.

    monitor: a callable giving the running chain monitor (scene.attach sets it);
    folder, prefix: where the files go (model/paraview.SceneWriter). Sphere point data
    adds `fragment` (1-based, as final.csv); the bridges are the intact ones. Time of a
    frame: k dt, as in the run's files."""

    def __init__(self, folder, prefix, every, monitor):
        self.writer = paraview.SceneWriter(folder, prefix)
        self.every, self.monitor = int(every), monitor
        self.last = None          # the step of the last frame
        self.slot = _slot(self, "chain_recorder")

    def runner(self):
        """A PyRunner every step (the last frame is the step the run ends at)."""
        return PyRunner(command=f"{self.slot}.record()", iterPeriod=1, initRun=True,
                        label="vtkRecorder")

    def record(self):
        monitor = self.monitor()
        k = O.iter
        if monitor.error or monitor.exception is not None or self.last == k or (
                monitor.done and self.last == monitor.steps):
            return
        if k % self.every and not monitor.done:
            return
        try:
            self._record(monitor, k)
        except Exception as exc:  # never into YADE's loop: the monitor reports it
            monitor.exception = exc
            monitor._stop(k, "error")

    def _record(self, monitor, k):
        n = monitor.n
        bodies = [O.bodies[i] for i in range(n)]
        centres = np.array([b.state.pos for b in bodies], float)
        vel = np.array([b.state.vel for b in bodies], float)
        intact, S, force = chain_bridges(monitor, centres[:, 0])
        p = monitor.params
        b = np.flatnonzero(intact)
        self.writer.write(k, k * monitor.derived.dt, centres, np.full(n, p.radius),
                          velocity=vel, pairs=np.stack([b, b + 1], axis=1), force=force[b],
                          gap=S[b], volume=np.full(b.size, p.volume),
                          sphere_data={"fragment": fragments.fragment_ids(intact)})
        self.last = k
