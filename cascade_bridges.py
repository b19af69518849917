"""The capillary-bridge engine for your own YADE script, under one distinct name.

    import sys
    sys.path.append("/path/to/this/repository")   # append: your own folders stay first
    from cascade_bridges import CapillaryBridges, SceneRecorder

Importing this module imports the engine and its helpers (everything they need,
at once) with the project's import roots first, then puts your sys.path back
in its order with the project's roots at its end, and takes the project's
generic module names (scene, monitor, options, errors, capillary, model, ...)
out of sys.modules: your own `scene.py`, `errors.py`, `model.py` beside your
script is what your `import scene` gets, before and after this import
(layout.isolated_import; YADE does not put your script's folder on sys.path:
add it yourself if your modules live there). The names below are all you need;
docs/capillary-engine.md is the manual.

Inside the project's own commands and tests (layout.py already imported) this
is a plain import.
"""
import importlib.util
import sys
from pathlib import Path

_ROOT = Path(__file__).resolve().parent
MODULES = ("errors", "capillary", "hertz", "capillary_bridges", "scene_record",
           "model.clusters", "model.bridge_events", "model.paraview")


def _project_layout():
    """(layout, the user's sys.path, the user's own `layout` module if any): this
    checkout's layout.py, loaded by its path (a user's layout.py may come first)."""
    held = sys.modules.get("layout")
    if held is not None and getattr(held, "ROOT", None) == _ROOT:
        return held, None, {}
    user_path = list(sys.path)
    spec = importlib.util.spec_from_file_location("layout", _ROOT / "layout.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["layout"] = module
    try:
        spec.loader.exec_module(module)    # puts the import roots first (activate)
    except BaseException:
        sys.path[:] = user_path
        sys.modules.pop("layout", None)
        if held is not None:
            sys.modules["layout"] = held
        raise
    return module, user_path, ({} if held is None else {"layout": held})


def _load():
    layout, user_path, held = _project_layout()
    if user_path is None:                  # the project's own process: a plain import
        return [importlib.import_module(m) for m in MODULES]
    return layout.isolated_import(MODULES, user_path, keep=(__name__,), held=held)


errors, capillary, hertz, capillary_bridges, scene_record, clusters, bridge_events, \
    paraview = _load()

CapillaryBridges = capillary_bridges.CapillaryBridges
BridgeEvent = capillary_bridges.BridgeEvent
effective_radius = capillary_bridges.effective_radius
detection_factor = capillary_bridges.detection_factor
SceneRecorder = scene_record.SceneRecorder
EventLog = bridge_events.EventLog
events_frame = bridge_events.events_frame
bridge_history = bridge_events.bridge_history
cluster_ids = clusters.cluster_ids
body_clusters = clusters.body_clusters
SceneWriter = paraview.SceneWriter
ParameterError = errors.ParameterError
ExtrapolationWarning = errors.ExtrapolationWarning
LAWS = capillary.names()

__all__ = ["CapillaryBridges", "BridgeEvent", "effective_radius", "detection_factor",
           "SceneRecorder", "EventLog", "events_frame", "bridge_history", "cluster_ids",
           "body_clusters", "SceneWriter", "ParameterError", "ExtrapolationWarning", "LAWS",
           "capillary", "hertz"]
