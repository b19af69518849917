"""ParaView files of a scene of spheres and liquid bridges: VTK XML PolyData, plain numpy.

    writer = SceneWriter("runs/my-scene/vtk")
    writer.write(step, t, centres, radii, velocity=v, pairs=pairs, force=f, gap=S, volume=V)
    # -> spheres-<step>.vtp, bridges-<step>.vtp and the collections spheres.pvd, bridges.pvd

Spheres are the points of one PolyData (one vertex cell each) with point data
`id` (body id), `radius` (m), `velocity` (m/s, 3 components), `cluster` (the
liquid-bonded cluster: a connected component of the bridges written, numbered
from 0 by its smallest member; the chain's fragment) and `cluster_size`
(spheres in it). Bridges are line cells (two points each, the centres of the
two spheres) with cell data `id1`, `id2` (body ids), `force` (N, capillary,
> 0 attracts), `gap` (m, S = |x2 - x1| - r1 - r2) and `volume` (m^3). More
fields: `sphere_data` / `bridge_data`. A `.pvd` collection per series lists
every file with its time (s): open spheres.pvd and bridges.pvd in ParaView
(Glyph: Sphere, Scale Array radius, Scale Factor 2; Tube on the bridges).
The format is VTK's XML file format, version 1.0, inline binary (base64 of a
UInt64 byte count, then of the little-endian values): exact bits, no VTK
library needed. Each file is written to a temporary name and renamed.
"""
import base64
import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from . import clusters

SPHERES, BRIDGES = "spheres", "bridges"
_TYPES = {np.dtype("float64"): "Float64", np.dtype("int64"): "Int64",
          np.dtype("float32"): "Float32", np.dtype("int32"): "Int32",
          np.dtype("uint8"): "UInt8"}


def _array(name, values, components=1):
    """One <DataArray> (inline binary) of `values` (float64 or int64 unless given so)."""
    a = np.asarray(values)
    if a.dtype not in _TYPES:
        a = a.astype(np.float64 if a.dtype.kind == "f" else np.int64)
    a = np.ascontiguousarray(a, dtype=a.dtype.newbyteorder("<"))
    raw = a.tobytes()
    data = (base64.b64encode(np.uint64(len(raw)).astype("<u8").tobytes())
            + base64.b64encode(raw)).decode("ascii")
    comp = f' NumberOfComponents="{components}"' if components != 1 else ""
    return (f'<DataArray type="{_TYPES[a.dtype.newbyteorder("=")]}" Name={quoteattr(name)}'
            f'{comp} format="binary">{data}</DataArray>')


def _field(name, values, count):
    """(components, array) of a field with `count` tuples; ValueError if it has not."""
    a = np.asarray(values)
    if a.ndim == 0 or a.shape[0] != count or a.ndim > 2:
        raise ValueError(f"{name}: {count} values (or rows) expected, got shape {a.shape}")
    return (1 if a.ndim == 1 else a.shape[1]), a


def _data(tag, fields, count):
    parts = []
    for name, values in fields.items():
        if values is None:
            continue
        comp, a = _field(name, values, count)
        parts.append(_array(name, a, comp))
    return f"<{tag}>" + "".join(parts) + f"</{tag}>"


def polydata(points, verts=0, lines=None, point_data=None, cell_data=None):
    """The text of a .vtp file: `points` (k, 3) m, `verts` (the first `verts` points are
    vertex cells), `lines` (m, 2) point indices, and the data dicts {name: values}."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    lines = np.zeros((0, 2), np.int64) if lines is None else \
        np.asarray(lines, np.int64).reshape(-1, 2)
    n_cells = verts + lines.shape[0]
    cells = ""
    if verts:
        cells += ("<Verts>" + _array("connectivity", np.arange(verts, dtype=np.int64))
                  + _array("offsets", np.arange(1, verts + 1, dtype=np.int64)) + "</Verts>")
    if lines.shape[0]:
        cells += ("<Lines>" + _array("connectivity", lines.ravel())
                  + _array("offsets", 2 * np.arange(1, lines.shape[0] + 1, dtype=np.int64))
                  + "</Lines>")
    return ('<?xml version="1.0"?>\n'
            '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
            'header_type="UInt64">\n<PolyData>\n'
            f'<Piece NumberOfPoints="{pts.shape[0]}" NumberOfVerts="{verts}" '
            f'NumberOfLines="{lines.shape[0]}" NumberOfStrips="0" NumberOfPolys="0">\n'
            + _data("PointData", point_data or {}, pts.shape[0]) + "\n"
            + _data("CellData", cell_data or {}, n_cells) + "\n"
            + "<Points>" + _array("Points", pts, 3) + "</Points>\n"
            + cells + "\n</Piece>\n</PolyData>\n</VTKFile>\n")


def collection(entries):
    """The text of a .pvd file: entries [(time s, file name relative to the .pvd)]."""
    rows = "".join(f'<DataSet timestep="{float(t)!r}" group="" part="0" file={quoteattr(f)}/>\n'
                   for t, f in entries)
    return ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" '
            'byte_order="LittleEndian">\n<Collection>\n' + rows + "</Collection>\n</VTKFile>\n")


def _write(path, text):
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(text, encoding="ascii")
    os.replace(tmp, path)


def sphere_fields(radii, velocity=None, cluster=None, ids=None, extra=None):
    """The point data of the spheres file (see the module's docstring)."""
    n = np.asarray(radii).shape[0]
    cluster = np.arange(n) if cluster is None else np.asarray(cluster, np.int64)
    fields = {"id": np.arange(n) if ids is None else ids, "radius": radii,
              "velocity": velocity, "cluster": cluster,
              "cluster_size": clusters.cluster_sizes(cluster)[cluster] if n else cluster}
    fields.update(extra or {})
    return fields


class SceneWriter:
    """A time series of sphere and bridge files in `folder` (created), file names
    <prefix>spheres-<step>.vtp, <prefix>bridges-<step>.vtp and the collections
    <prefix>spheres.pvd, <prefix>bridges.pvd, rewritten after every frame (a run
    that stops early leaves valid collections of the frames written)."""

    def __init__(self, folder, prefix="", digits=9):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.prefix, self.digits = prefix, digits
        self.frames = {SPHERES: [], BRIDGES: []}

    def path(self, kind, step=None):
        """The file of series `kind` (spheres, bridges) at `step`, or its collection."""
        if step is None:
            return self.folder / f"{self.prefix}{kind}.pvd"
        return self.folder / f"{self.prefix}{kind}-{int(step):0{self.digits}d}.vtp"

    def write(self, step, time, centres, radii, velocity=None, ids=None, pairs=None,
              force=None, gap=None, volume=None, cluster=None, sphere_data=None,
              bridge_data=None):
        """One frame: spheres at `centres` (n, 3) m with `radii` (n,) m; bridges between
        the rows `pairs` (k, 2) of centres with force (N), gap (m), volume (m^3) per
        bridge. cluster: the sphere's cluster id (default: connected components of
        `pairs`). ids: body ids (default 0..n-1). Returns the two paths."""
        centres = np.asarray(centres, np.float64).reshape(-1, 3)
        n = centres.shape[0]
        pairs = np.zeros((0, 2), np.int64) if pairs is None else \
            np.asarray(pairs, np.int64).reshape(-1, 2)
        if pairs.size and (pairs.min() < 0 or pairs.max() >= n):
            raise ValueError(f"pairs: row indices of the {n} spheres expected")
        if cluster is None:
            cluster = clusters.cluster_ids(n, pairs)
        ids = np.arange(n) if ids is None else np.asarray(ids, np.int64)
        spheres = polydata(centres, verts=n, point_data=sphere_fields(
            radii, velocity, cluster, ids, sphere_data))
        k = pairs.shape[0]
        ends = centres[pairs.ravel()] if k else np.zeros((0, 3))
        if volume is not None and np.ndim(volume) == 0:
            volume = np.full(k, float(volume))
        cells = {"id1": ids[pairs[:, 0]], "id2": ids[pairs[:, 1]], "force": force, "gap": gap,
                 "volume": volume}
        if not k:   # no bridge: the same fields, empty (ParaView keeps its colouring)
            cells = {name: np.zeros(0) for name in ("force", "gap", "volume")} | \
                {"id1": np.zeros(0, np.int64), "id2": np.zeros(0, np.int64)}
        cells.update(bridge_data or {})
        bridges = polydata(ends, lines=np.arange(2 * k).reshape(-1, 2), cell_data=cells)
        out = []
        for kind, text in ((SPHERES, spheres), (BRIDGES, bridges)):
            path = self.path(kind, step)
            _write(path, text)
            frames = [(t, f) for t, f in self.frames[kind] if f != path.name]
            frames.append((float(time), path.name))
            self.frames[kind] = frames
            _write(self.path(kind), collection(frames))
            out.append(path)
        return tuple(out)
