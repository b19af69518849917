"""ParaView files (model/paraview.py) opened by VTK's own XML reader (Debian's python3-vtk9),
clusters (model/clusters.py) and the events table (model/bridge_events.py) against
hand-made cases, and the chain's --vtk-every files from YADE."""
import json
import xml.etree.ElementTree as ET
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import vtk
from vtk.util.numpy_support import vtk_to_numpy

import capillary
from conftest import chain_yade, run_cmd, ROOT
from model import bridge_events, clusters, paraview, parameters


def read_vtp(path):
    """(points, {point field: array}, {cell field: array}, vertex count, line cells)."""
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0, path
    out = reader.GetOutput()
    pd_, cd = out.GetPointData(), out.GetCellData()
    points = vtk_to_numpy(out.GetPoints().GetData()) if out.GetNumberOfPoints() else \
        np.zeros((0, 3))
    lines = []
    cells = out.GetLines()
    if out.GetNumberOfLines():
        conn = vtk_to_numpy(cells.GetConnectivityArray())
        lines = conn.reshape(-1, 2).tolist()
    return (points, {pd_.GetArrayName(i): vtk_to_numpy(pd_.GetArray(i))
                     for i in range(pd_.GetNumberOfArrays())},
            {cd.GetArrayName(i): vtk_to_numpy(cd.GetArray(i))
             for i in range(cd.GetNumberOfArrays())}, out.GetNumberOfVerts(), lines)


def read_pvd(path):
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def _frame(rng, n=7):
    centres = rng.normal(size=(n, 3)) * 1e-3
    return centres, rng.uniform(1e-4, 2e-4, n), rng.normal(size=(n, 3))


def test_vtk_reads_every_field_bit_for_bit(tmp_path):
    rng = np.random.default_rng(3)
    centres, radii, vel = _frame(rng)
    pairs = np.array([[0, 1], [1, 2], [4, 5]])
    force, gap = rng.uniform(0, 1e-6, 3), rng.uniform(-1e-8, 1e-6, 3)
    volume = np.array([1e-12, 2e-12, 3e-12])
    ids = np.array([10, 11, 12, 13, 14, 15, 16])
    w = paraview.SceneWriter(tmp_path / "vtk", prefix="bed-")
    w.write(40, 2.5e-4, centres, radii, velocity=vel, ids=ids, pairs=pairs, force=force,
            gap=gap, volume=volume)
    pts, pdata, cdata, verts, _ = read_vtp(tmp_path / "vtk" / "bed-spheres-000000040.vtp")
    assert verts == 7
    assert np.array_equal(pts, centres)
    assert np.array_equal(pdata["radius"], radii) and np.array_equal(pdata["velocity"], vel)
    assert pdata["id"].tolist() == ids.tolist()
    # clusters: {0, 1, 2}, {3}, {4, 5}, {6}, numbered by their smallest member
    assert pdata["cluster"].tolist() == [0, 0, 0, 1, 2, 2, 3]
    assert pdata["cluster_size"].tolist() == [3, 3, 3, 1, 2, 2, 1]
    pts, _, cdata, _, lines = read_vtp(tmp_path / "vtk" / "bed-bridges-000000040.vtp")
    assert lines == [[0, 1], [2, 3], [4, 5]]
    assert np.array_equal(pts.reshape(-1, 2, 3), centres[pairs])
    assert np.array_equal(cdata["force"], force) and np.array_equal(cdata["gap"], gap)
    assert np.array_equal(cdata["volume"], volume)
    assert cdata["id1"].tolist() == [10, 11, 14] and cdata["id2"].tolist() == [11, 12, 15]


def test_pvd_lists_the_frames_with_their_times_and_bytes_repeat(tmp_path):
    rng = np.random.default_rng(4)
    centres, radii, vel = _frame(rng, 4)
    texts = []
    for folder in ("a", "b"):
        w = paraview.SceneWriter(tmp_path / folder)
        for step, t in ((0, 0.0), (100, 1.25e-6), (200, 2.5e-6)):
            w.write(step, t, centres + step * 1e-6, radii, velocity=vel, pairs=[[0, 1]],
                    force=[1e-7], gap=[1e-8], volume=1e-19)
        w.write(200, 2.5e-6, centres, radii)   # the same step again replaces its entry
        texts.append(sorted((p.name, p.read_bytes()) for p in (tmp_path / folder).iterdir()))
    assert texts[0] == texts[1]
    frames = read_pvd(tmp_path / "a" / "spheres.pvd")
    assert frames == [(0.0, "spheres-000000000.vtp"), (1.25e-6, "spheres-000000100.vtp"),
                      (2.5e-6, "spheres-000000200.vtp")]
    assert [f for _, f in read_pvd(tmp_path / "a" / "bridges.pvd")][-1] == \
        "bridges-000000200.vtp"
    # the replaced last frame has no bridges, but the same fields (empty)
    _, _, cdata, _, lines = read_vtp(tmp_path / "a" / "bridges-000000200.vtp")
    assert lines == [] and set(cdata) == {"force", "gap", "volume", "id1", "id2"}


def test_bad_frames_are_refused(tmp_path):
    w = paraview.SceneWriter(tmp_path)
    with pytest.raises(ValueError, match="pairs"):
        w.write(0, 0.0, np.zeros((2, 3)), np.ones(2), pairs=[[0, 2]], force=[1.0])
    with pytest.raises(ValueError, match="radius"):
        w.write(0, 0.0, np.zeros((2, 3)), np.ones(3))


def test_clusters_by_hand():
    # two triangles joined by nothing, a chain 6-7-8, an isolated sphere 9
    pairs = [[5, 4], [3, 4], [3, 5], [8, 7], [6, 7], [0, 1], [1, 2]]
    assert clusters.cluster_ids(10, pairs).tolist() == [0, 0, 0, 1, 1, 1, 2, 2, 2, 3]
    assert clusters.cluster_sizes([0, 0, 1, 2, 2, 2]).tolist() == [2, 1, 3]
    # body ids: a wall (id 0) and facets (1, 2) are not spheres, their pairs are dropped
    bodies = np.array([3, 4, 7, 9])
    assert clusters.rows_of(bodies, [[0, 3], [3, 4], [7, 9], [2, 9]]).tolist() == [[0, 1],
                                                                                  [2, 3]]
    assert clusters.body_clusters(bodies, [[4, 3], [1, 7]]).tolist() == [0, 0, 1, 2]
    with pytest.raises(ValueError):
        clusters.cluster_ids(3, [[0, 3]])


def _ev(kind, step, time, a, b, volume=1e-12, **kw):
    return SimpleNamespace(kind=kind, step=step, time=time, id1=a, id2=b, pos1=(0, 0, 0),
                           pos2=(1, 0, 0), gap=0.0, volume=volume,
                           reformed=kw.get("reformed", False),
                           preformed=kw.get("preformed", False))


def test_events_frame_and_history_by_hand(tmp_path):
    log = bridge_events.EventLog(tmp_path / "events.csv")
    for ev in [_ev("formed", 0, 0.0, 1, 2, preformed=True), _ev("formed", 0, 0.0, 2, 3,
                                                                 preformed=True),
               _ev("contact_start", 5, 5e-6, 3, 4, volume=None), _ev("formed", 5, 5e-6, 3, 4),
               _ev("ruptured", 9, 8.5e-6, 1, 2), _ev("contact_end", 12, 1.2e-5, 3, 4),
               _ev("formed", 20, 2e-5, 1, 2, reformed=True)]:
        log(ev)
    log.close()
    df = log.frame()
    assert list(df.columns) == list(bridge_events.EVENT_COLUMNS) and len(df) == 7
    assert np.isnan(df["volume_m3"][2]) and df["preformed"].tolist()[:2] == [True, True]
    assert pd.read_csv(tmp_path / "events.csv")["kind"].tolist() == df["kind"].tolist()
    h = bridge_events.bridge_history(df)
    assert h["step"].tolist() == [0, 5, 9, 12, 20]
    assert h["bridges"].tolist() == [2, 3, 2, 2, 3]
    assert h["ruptured"].tolist() == [0, 0, 1, 1, 1]
    assert h["formed"].tolist() == [2, 3, 3, 3, 4]
    assert h["preformed"].tolist() == [2, 2, 2, 2, 2] and h["reformed"].tolist()[-1] == 1
    assert h["contacts"].tolist() == [0, 1, 1, 0, 0]
    assert h["t_s"].tolist() == [0.0, 5e-6, 8.5e-6, 1.2e-5, 2e-5]
    assert bridge_events.bridge_history([]).empty


@pytest.mark.yade
def test_the_chains_vtk_files_have_fragments_and_bridges(tmp_path):
    out = tmp_path / "r"
    proc = chain_yade("--n", 6, "--alpha", 2, "--vtk-every", 500, "--out", out)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    frames = read_pvd(out / "vtk" / "chain-spheres.pvd")
    dt = summary["dt"]
    steps = [int(f.split("-")[-1].split(".")[0]) for _, f in frames]
    assert steps[:2] == [0, 500] and steps[-1] == summary["steps"]
    assert [t for t, _ in frames] == [k * dt for k in steps]
    final = pd.read_csv(out / "final.csv")
    pts, pdata, _, _, _ = read_vtp(out / "vtk" / frames[-1][1])
    assert pdata["fragment"].tolist() == final["fragment"].tolist()
    assert np.array_equal(pts[:, 0], final["x_m"].to_numpy())
    assert np.array_equal(pdata["velocity"][:, 0], final["v_m_s"].to_numpy())
    # at t = 0 every bridge but the cut one, each with the law's force at its gap
    p = parameters.from_mapping({"n": 6, "alpha": 2})[0]
    d = parameters.derive(p)
    _, _, cdata, _, lines = read_vtp(out / "vtk" / "chain-bridges-000000000.vtp")
    assert cdata["id1"].tolist() == [1, 2, 3, 4] and len(lines) == 4
    expected = capillary.force(cdata["gap"], p.capillary, p.volume, p.radius, d.theta, p.gamma)
    assert np.array_equal(cdata["force"], expected)
    assert np.all(cdata["gap"] == d.S0)
    assert np.all(cdata["volume"] == p.volume)


@pytest.mark.yade
@pytest.mark.parametrize("command", [["yade-scripts/chain.py", "--contact", "yade-mindlin"],
                                     ["yade-scripts/native_chain.py"]], ids=["mindlin", "native"])
def test_the_other_yade_chains_write_the_same_files(tmp_path, command):
    out = tmp_path / "r"
    proc = run_cmd(["yade", "-n", "-x", str(ROOT / command[0]), *command[1:], "--n", "5",
                    "--alpha", "2", "--vtk-every", "1000", "--out", str(out)])
    assert proc.returncode == 0, proc.stderr[-2000:]
    frames = read_pvd(out / "vtk" / "chain-bridges.pvd")
    _, _, first, _, _ = read_vtp(out / "vtk" / frames[0][1])
    assert first["id1"].tolist() == [1, 2, 3] and np.all(first["force"] > 0)
    final = pd.read_csv(out / "final.csv")
    _, pdata, _, _, _ = read_vtp(out / "vtk" / read_pvd(out / "vtk" / "chain-spheres.pvd")[-1][1])
    assert pdata["fragment"].tolist() == final["fragment"].tolist()


@pytest.mark.yade
def test_the_wet_agglomerates_vtk_files_match_its_own_logs(tmp_path):
    """wet_agglomerate.py --vtk-every: the bridges of a frame are the engine's (volumes as
    its formed events said), the clusters are the fragments its bridges.csv counts."""
    out = tmp_path / "agg"
    script = str(ROOT / "yade-scripts" / "examples" / "wet_agglomerate.py")
    proc = run_cmd(["yade", "-n", "-x", script, "--steps", "201", "--stats-every", "100",
                    "--vtk-every", "100", "--out", str(out)], timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    frames = read_pvd(out / "vtk" / "bridges.pvd")
    assert [f for _, f in frames] == [f"bridges-{k:09d}.vtp" for k in (0, 100, 200)]
    events = pd.read_csv(out / "events.csv", float_precision="round_trip")
    formed = events[events["kind"] == "formed"].drop_duplicates(["id1", "id2"], keep="last")
    volume = {(a, b): v for a, b, v in zip(formed["id1"], formed["id2"], formed["volume_m3"])}
    stats = pd.read_csv(out / "bridges.csv").set_index("step")
    for _, name in frames:
        _, _, cdata, _, lines = read_vtp(out / "vtk" / name)
        step = int(name.split("-")[1].split(".")[0])
        assert len(lines) == stats.loc[step, "bridges"]
        assert [volume[(a, b)] for a, b in zip(cdata["id1"], cdata["id2"])] == \
            cdata["volume"].tolist()
        _, pdata, _, _, _ = read_vtp(out / "vtk" / name.replace("bridges", "spheres"))
        assert pdata["cluster"].max() + 1 == stats.loc[step, "fragments"]
    bad = run_cmd(["yade", "-n", "-x", script, "--vtk-every", "-1", "--out",
                   str(tmp_path / "bad")], timeout=120)
    assert bad.returncode == 2 and "error: --vtk-every: got -1" in bad.stderr
    assert not (tmp_path / "bad").exists()
