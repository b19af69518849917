"""YADE's capillary files: Young-Laplace bridges tabulated for YADE's capillary law.

YADE's capillary law (Scholtes et al. 2009) reads, from its working
directory, ten files M(r=1), M(r=1.1), ..., M(r=10) (RATIOS, in the order it
loads them), one per radius ratio r = R2/R1 >= 1. Each holds, for a list of
gaps, the bridges at a list of suctions, all made dimensionless with the
larger radius R2 (suction_bridge.py). The format, as YADE's loader reads it
(capillarylaw::fill, Tableau, TableauD in
pkg/dem/Law2_ScGeom_CapillaryPhys_Capillarity.cpp):

    r                       the radius ratio (`file >> R`)
    n_D                     the number of gap blocks
    then n_D blocks, gaps ascending, the first at D* = 0:
    n  [anything to the end of the line, <= 200 characters]
    n rows of 8 numbers:    D*  u*  V*  F*  delta1  delta2  nn11  nn33
                            (delta in degrees, delta1 on the smaller sphere;
                            u* strictly ascending within a block; the block's
                            gap is the D* of its last row)

YADE interpolates (interpolate, Interpolate2, Interpolate3): between the two
files around r, linearly in r; in a file, between the blocks around D*,
linearly in D* (a gap below the first block is undefined: the first block must
be at 0); in a block, between the rows around u*, linearly in u*. A suction
above every row of a block gives V = 0 ("no bridge"), and so does a gap beyond
the last block, u* = 0 itself, and a suction below the first row
is extrapolated. `interpolate` reproduces this, operation for operation.

What this module writes (`build_table`): each block ends with the bridge at the
stability limit at that gap (the largest suction with a bridge there, the
fold), so that at a fixed suction YADE's table ends where the bridge becomes
unstable, up to one gap interval (then the force fades linearly to 0 over that
interval: `rupture_gap`); rows are exact Young-Laplace solutions at their
(D*, u*) nodes, nothing is interpolated. The format holds no comments: the
README written next to the files (`readme`) records the parameters, the code
version and the measured interpolation error.
"""
import dataclasses
import hashlib
import math
from pathlib import Path

import numpy as np

import suction_bridge as sb
from errors import ParameterError

# the radius ratios YADE loads, spelled as its postLoad spells the file names
RATIOS = ("1", "1.1", "1.25", "1.5", "1.75", "2", "3", "4", "5", "10")
COLUMNS = ("D*", "u*", "V*", "F*", "delta1_deg", "delta2_deg", "nn11", "nn33")
SHARP_GAP = 1e-9       # relative: a sharp suction's table ends this far beyond its fold


def file_name(ratio):
    """'M(r=1.1)': the file YADE's postLoad opens for a ratio of RATIOS."""
    if ratio not in RATIOS:
        raise ParameterError("ratio", f"got {ratio!r}", ", ".join(RATIOS))
    return f"M(r={ratio})"


@dataclasses.dataclass(frozen=True)
class Grid:
    """The nodes of one file.

    suctions: positive suction nodes, geometric from u_min to u_max, u_max the suction
    at which the stable bridge between touching spheres has the mean filling angle
    min_filling_deg (YADE's files stop at 0.7 deg); u* = 0 is always a node. Gap
    nodes: `distances` uniform on [0, D*_max], D*_max the largest gap at which a bridge
    exists at zero suction (the fold at u* = 0), and the stability limit (fold) of
    every suction node, where the table at that suction then ends.
    extra_suctions: u* nodes added exactly; sharp_suctions: u* nodes with a gap node
    SHARP_GAP beyond their fold too, so that YADE's force at that suction falls to 0
    within SHARP_GAP D* of the limit rather than over a whole interval;
    extra_distances: D* nodes added exactly. u_max: the largest suction node, if not
    from min_filling_deg. limit_rows: end every gap block with the bridge at the
    stability limit at that gap (else only the blocks at the folds of the suction
    nodes have it; the others end at the largest suction node below their limit).
    """
    distances: int = 101
    suctions: int = 200
    u_min: float = 1e-3
    min_filling_deg: float = 0.7
    extra_suctions: tuple = ()
    sharp_suctions: tuple = ()
    extra_distances: tuple = ()
    u_max: float = None
    limit_rows: bool = True

    def check(self):
        for name, value, lo in (("distances", self.distances, 3), ("suctions", self.suctions, 2)):
            if not (isinstance(value, int) and not isinstance(value, bool) and lo <= value
                    <= 100000):
                raise ParameterError(name, f"got {value!r}", f"integer, {lo} .. 100000")
        if self.u_max is not None and not (isinstance(self.u_max, (int, float)) and
                                           math.isfinite(self.u_max) and self.u_max > 0):
            raise ParameterError("u_max", f"got {self.u_max!r}", "None or finite, > 0")
        for name, value, ok, valid in (
                ("u_min", self.u_min, lambda x: x > 0, "finite, > 0"),
                ("min_filling_deg", self.min_filling_deg, lambda x: 0 < x < 45,
                 "0 < deg < 45")):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and ok(value)):
                raise ParameterError(name, f"got {value!r}", valid)
        for name, values in (("extra_suctions", self.extra_suctions),
                             ("sharp_suctions", self.sharp_suctions),
                             ("extra_distances", self.extra_distances)):
            a = np.asarray(values, dtype=float)
            if a.ndim != 1 or not np.all(np.isfinite(a)) or np.any(a <= 0):
                raise ParameterError(name, f"got {values!r}", "a tuple of finite numbers > 0")
        return self


@dataclasses.dataclass
class Table:
    """One capillary file in memory: ratio (the string of RATIOS, or the number read),
    blocks: list of (D*, rows (n, 8) array of COLUMNS), info: how it was built."""
    ratio: str
    blocks: list
    info: dict = dataclasses.field(default_factory=dict)

    @property
    def r(self):
        return float(self.ratio)

    def gaps(self):
        return np.array([d for d, _ in self.blocks])

    def rows(self):
        return sum(len(rows) for _, rows in self.blocks)


def _contact_filling(r, theta, u):
    """Mean filling angle (rad) of the stable bridges between touching spheres at the
    suctions u* (array; +inf where beyond the supported filling angles)."""
    b = sb.stable(r, theta, u, 0.0)
    m = 0.5 * (b.delta1 + b.delta2)
    return np.where(np.isfinite(m), m, np.inf)


def largest_suction(r, theta, min_filling_deg):
    """The u* at which the stable bridge at contact has the mean filling angle
    min_filling_deg (degrees): the top of a file's suction range (to 1e-6, relative)."""
    from scipy.optimize import brentq
    target = math.radians(min_filling_deg)
    x = np.linspace(-3.0, 8.0, 23)                   # log10 u*
    f = _contact_filling(r, theta, 10.0 ** x) - target
    k = np.flatnonzero((f[:-1] > 0) & (f[1:] <= 0))
    if not k.size:
        raise ParameterError("min_filling_deg", "no suction in 1e-3 .. 1e8 gives the bridge "
                             f"between touching spheres a mean filling angle of "
                             f"{min_filling_deg!r} deg", "0 < deg < 45")
    g = lambda y: float(_contact_filling(r, theta, np.array([10.0 ** y]))[0] - target)  # noqa
    return 10.0 ** brentq(g, x[k[0]], x[k[0] + 1], xtol=4e-7)


def build_table(ratio, theta, grid=Grid(), chunk=20000):
    """The capillary file of radius ratio `ratio` (a string of RATIOS) for contact angle
    theta (rad, 0 <= theta < pi/2) on `grid`: a Table of exact Young-Laplace bridges."""
    grid.check()
    r = float(file_name(ratio)[4:-1])
    if not (isinstance(theta, (int, float)) and 0 <= theta < 0.5 * math.pi):
        raise ParameterError("theta", f"got {theta!r}", "0 <= theta < pi/2 rad")
    theta = float(theta)
    u_max = (largest_suction(r, theta, grid.min_filling_deg) if grid.u_max is None
             else float(grid.u_max))
    if not grid.u_min < u_max:
        raise ParameterError("u_min", f"{grid.u_min!r} is not below the largest suction "
                             f"{u_max:.6g} of ratio {ratio}", f"0 < u_min < {u_max:.6g}")
    extra = [u for u in tuple(grid.extra_suctions) + tuple(grid.sharp_suctions) if u <= u_max]
    u = np.unique(np.concatenate([[0.0], np.geomspace(grid.u_min, u_max, grid.suctions),
                                  np.asarray(extra, float)]))
    fold_d, fold_D, _ = sb.folds(r, theta, u)
    if not (np.all(np.isfinite(fold_D)) and np.all(np.diff(fold_D) < 0)):
        raise ArithmeticError(f"ratio {ratio}: the fold gap does not fall with the suction")
    D_max = float(fold_D[0])
    # gap nodes: uniform, the folds of the suction nodes (so that at those suctions the
    # table ends at their stability limit), just beyond the folds of the sharp ones
    sharp = set(map(float, grid.sharp_suctions)) & set(u.tolist())
    limit = {float(D): (float(s), float(d)) for s, d, D in zip(u, fold_d, fold_D)}
    D = np.unique(np.concatenate([
        np.linspace(0.0, D_max, grid.distances),
        [x for x in map(float, grid.extra_distances) if x < D_max], fold_D,
        [D * (1 + SHARP_GAP) for s, D in zip(u, fold_D) if float(s) in sharp and s > 0]]))
    D = D[D <= D_max]
    # the stability limit at every gap node: its suction and filling angle
    P_max, d_max = np.full(D.size, np.inf), np.full(D.size, np.nan)
    known = np.array([float(x) in limit for x in D])
    for j in np.flatnonzero(known):
        P_max[j], d_max[j] = limit[float(D[j])]
    todo = np.flatnonzero(~known & (D > 0) & grid.limit_rows)
    if todo.size:
        P, d = sb.rupture_suctions(r, theta, D[todo], u, (fold_d, fold_D))
        P_max[todo], d_max[todo] = np.where(np.isfinite(P), P, np.inf), d
    # every (suction, gap) node with a stable bridge: gap below the suction's fold
    K, J = np.nonzero(D[None, :] < fold_D[:, None])
    found = {}
    for lo in range(0, K.size, chunk):
        k, j = K[lo:lo + chunk], J[lo:lo + chunk]
        b = sb.stable(r, theta, u[k], D[j], fold_at=(fold_d[k], fold_D[k]))
        for key, ok, row in zip(zip(j.tolist(), k.tolist()), b.valid, _rows(b, D[j])):
            if ok:
                found[key] = row
    missing = int(K.size - len(found))
    limited = np.flatnonzero(P_max <= u_max)
    tops = dict(zip(limited.tolist(), _rows(sb.bridges(r, theta, P_max[limited],
                                                       d_max[limited]), D[limited])))
    blocks, fold_rows = [], 0
    for j, Dj in enumerate(D):
        rows = [found[(j, k)] for k in range(u.size) if (j, k) in found]
        if j in tops and (not rows or tops[j][1] > rows[-1][1]):
            rows.append(tops[j])
            fold_rows += 1
        if not rows:
            raise ArithmeticError(f"ratio {ratio}: no bridge at D* = {Dj!r}")
        block = np.array(rows)
        if not (np.all(np.isfinite(block)) and np.all(np.diff(block[:, 1]) > 0)):
            raise ArithmeticError(f"ratio {ratio}: block D* = {Dj!r} is not a valid table")
        blocks.append((float(Dj), block))
    above = int(np.count_nonzero(P_max[1:] > u_max))
    info = {"ratio": ratio, "theta_rad": theta, "D_max": D_max, "u_max": u_max,
            "gap_nodes": int(D.size), "suction_nodes": int(u.size),
            "rows": int(sum(len(b) for _, b in blocks)), "fold_rows": fold_rows,
            "nodes_without_stable_bridge": missing,
            "gaps_whose_limit_is_above_u_max": above,
            "sharp_suctions": sorted(sharp)}
    return Table(ratio, blocks, info)


def _rows(b, D):
    """Rows of COLUMNS from a Bridge, the gap column set to the nodes D exactly."""
    return np.column_stack([D, b.u, b.V, b.F, np.degrees(b.delta1), np.degrees(b.delta2),
                            b.nn11, b.nn33])


def build_set(theta, grid=Grid(), grids=None, progress=None):
    """The ten Tables (RATIOS order) for contact angle theta (rad); grids: {ratio: Grid}
    overriding `grid` for some ratios; progress(ratio) is called before each."""
    out = []
    for ratio in RATIOS:
        if progress is not None:
            progress(ratio)
        out.append(build_table(ratio, theta, (grids or {}).get(ratio, grid)))
    return out


# --- the text YADE reads ------------------------------------------------------------------

def _num(x):
    """Shortest text that reads back as the same double (C++ >> rounds correctly)."""
    x = float(x)
    return "0" if x == 0 else repr(x)


def render(table):
    """The file's text (reproducible: the same table gives the same bytes)."""
    out = [f"{table.ratio}\n{len(table.blocks)}\n"]
    for _, rows in table.blocks:
        out.append(f"{len(rows)}\t0\t0\t0\t0\t0\t0\t0\n")
        out.append("".join("\t".join(map(_num, row)) + "\n" for row in rows.tolist()))
    return "".join(out)


def parse(text, name="capillary file"):
    """A Table from a file's text, read as YADE reads it (ParameterError if YADE could not
    read it: counts that do not match, rows of the wrong length, gaps or suctions out of
    order, a first gap other than 0)."""
    lines = text.splitlines()
    try:
        ratio = lines[0].split()[0]
        n_blocks = int(lines[1].split()[0])
        blocks, i = [], 2
        for _ in range(n_blocks):
            n = int(float(lines[i].split()[0]))
            if n < 1:
                raise ValueError(f"a block of {n} rows")
            rows = np.array([[float(t) for t in ln.split()] for ln in lines[i + 1:i + 1 + n]])
            if rows.shape != (n, 8):
                raise ValueError(f"block {len(blocks) + 1}: not {n} rows of 8 numbers")
            blocks.append((float(rows[-1, 0]), rows))
            i += n + 1
    except (IndexError, ValueError) as exc:
        raise ParameterError(name, f"not a YADE capillary file ({exc})", "the format of "
                             "capillary_files.py") from None
    if any(ln.strip() for ln in lines[i:]):
        raise ParameterError(name, "text after the last block", "exactly n_D blocks")
    gaps = np.array([d for d, _ in blocks])
    if gaps[0] != 0 or np.any(np.diff(gaps) <= 0):
        raise ParameterError(name, "gap blocks not ascending from 0", "D*_1 = 0 < D*_2 < ...")
    if any(np.any(np.diff(rows[:, 1]) <= 0) for _, rows in blocks):
        raise ParameterError(name, "suctions not ascending in a block", "u* ascending")
    return Table(ratio, blocks)


# --- YADE's interpolation -----------------------------------------------------------------

_ZERO = np.zeros(6)   # V, F, delta1, delta2, nn11, nn33 of "no bridge"


def _in_block(rows, P):
    """Tableau D::Interpolate3: the row values (V, F, d1, d2, nn11, nn33) at suction P."""
    p = rows[:, 1]
    k = int(np.searchsorted(p, P, side="right"))     # first row with p > P
    if k < p.size and k >= 1:
        lo, hi = rows[k - 1], rows[k]
        # Vinf + ((Vsup - Vinf) / (Psup - Pinf)) * (P - Pinf), column by column
        return lo[2:] + ((hi[2:] - lo[2:]) / (hi[1] - lo[1])) * (P - lo[1])
    if k == 0 and p.size >= 2:                       # below the first row: extrapolated
        lo, hi = rows[0], rows[1]
        return lo[2:] + ((hi[2:] - lo[2:]) / (hi[1] - lo[1])) * (P - lo[1])
    if k == p.size and p.size >= 2 and p[-1] == P:   # exactly the last row
        return rows[-1, 2:].copy()
    return _ZERO.copy()


def interpolate_table(table, D, P):
    """YADE's Tableau::Interpolate2 at gap D* >= 0 and suction u* = P > 0: the array
    (V*, F*, delta1, delta2, nn11, nn33); zeros where YADE finds no bridge."""
    gaps = table.gaps()
    i = int(np.searchsorted(gaps, D, side="right"))  # first block with gap > D
    if i >= gaps.size:
        if gaps[-1] == D:
            return _in_block(table.blocks[-1][1], P)
        return _ZERO.copy()
    if i == 0:
        raise ParameterError("D*", f"{D!r} is below the first block", ">= 0")
    if gaps[i - 1] == D:
        return _in_block(table.blocks[i - 1][1], P)
    rD = (D - gaps[i - 1]) / (gaps[i] - gaps[i - 1])
    inf, sup = _in_block(table.blocks[i - 1][1], P), _in_block(table.blocks[i][1], P)
    return inf * (1 - rD) + rD * sup


def interpolate(tables, R1, R2, D, P):
    """YADE's capillarylaw::interpolate for spheres of radii R1, R2 (any units, one
    scale), D* = gap / max(R1, R2), P = suction * max(R1, R2) / gamma: the values of
    interpolate_table, between the two files around r = max/min (linear in r)."""
    if not P > 0:
        return _ZERO.copy()                          # YADE: P = 0 is "no bridge"
    lo, hi = sorted((R1, R2))
    r = hi / lo
    ratios = [t.r for t in tables]
    for i, tr in enumerate(ratios):
        if tr > r:
            if i == 0:
                raise ParameterError("r", f"{r!r} is below the first file's ratio", ">= 1")
            w = (r - ratios[i - 1]) / (tr - ratios[i - 1])
            a = interpolate_table(tables[i - 1], D, P)
            b = interpolate_table(tables[i], D, P)
            return a * (1 - w) + w * b
        if tr == r:
            return interpolate_table(tables[i], D, P)
    return _ZERO.copy()   # beyond the last file (YADE returns its default result)


def rupture_gap(table, P):
    """The gap node at which YADE's interpolation at suction P first gives no bridge
    (the block after the last that holds P); the force fades linearly to 0 over the
    interval before it. None if every block holds P."""
    for D, rows in table.blocks:
        if P > rows[-1, 1]:
            return D
    return None


def force_curve(table, P, points_per_interval=1):
    """(D*, F*) of YADE's piecewise-linear force at suction P, on the gap nodes up to
    rupture_gap(table, P) (where F* = 0): exactly YADE's curve between the nodes."""
    end = rupture_gap(table, P)
    gaps = table.gaps()
    nodes = gaps[gaps <= end] if end is not None else gaps
    if points_per_interval > 1:
        nodes = np.unique(np.concatenate([np.linspace(a, b, points_per_interval + 1)
                                          for a, b in zip(nodes[:-1], nodes[1:])]))
    F = np.array([interpolate_table(table, float(x), P)[1] for x in nodes])
    return nodes, F


# --- how good the interpolation is ---------------------------------------------------------

def interpolation_error(table, theta, samples=2000, seed=0, away=0.95):
    """YADE's interpolation against exact bridges at cell midpoints of the table.

    Cells (gap interval x suction interval, suctions > 0) whose four corners hold
    a bridge; a sample of `samples` of them (numpy default_rng(seed)) is evaluated at
    (D* midpoint, geometric u* midpoint). Returns a dict: the largest and root-mean-
    square relative errors of F* and V*, over all sampled cells and over those whose
    upper gap is below `away` times the stability limit at their upper suction (the
    force and volume have an infinite slope at the limit: a linear interpolation is
    worst next to it); and for the limit itself, how far beyond the exact fold YADE's
    table ends (rupture_gap), relative, over the table's suctions.
    """
    r = table.r
    gaps = table.gaps()
    cells = []
    for j in range(gaps.size - 1):
        common = np.intersect1d(table.blocks[j][1][:, 1], table.blocks[j + 1][1][:, 1])
        common = common[common > 0]
        cells += [(j, a, b) for a, b in zip(common[:-1], common[1:])]
    rng = np.random.default_rng(seed)
    pick = np.sort(rng.choice(len(cells), size=min(samples, len(cells)), replace=False)) \
        if cells else np.array([], int)
    j = np.array([cells[i][0] for i in pick], int)
    P_hi = np.array([cells[i][2] for i in pick])
    Dm = 0.5 * (gaps[j] + gaps[j + 1])
    Pm = np.sqrt(np.array([cells[i][1] for i in pick]) * P_hi)
    exact = sb.stable(r, theta, Pm, Dm)
    yade = np.array([interpolate_table(table, d, p) for d, p in zip(Dm, Pm)]).reshape(-1, 6)
    far = gaps[j + 1] < away * sb.folds(r, theta, P_hi)[1] if pick.size else np.zeros(0, bool)
    ok = exact.valid & (yade[:, 0] > 0)
    out = {"cells": int(len(cells)), "sampled": int(pick.size), "compared": int(ok.sum()),
           "compared_away": int((ok & far).sum()), "away": away}
    for k, name in ((1, "F"), (0, "V")):
        for tag, sel in (("", ok), ("_away", ok & far)):
            e = np.abs(yade[sel, k] / exact[name][sel] - 1.0)
            out[f"max_rel_err_{name}{tag}"] = float(e.max()) if e.size else math.nan
            out[f"rms_rel_err_{name}{tag}"] = float(np.sqrt(np.mean(e * e))) if e.size \
                else math.nan
            if e.size:
                i = int(np.argmax(e))
                out[f"where_max_{name}{tag}"] = {"D*": float(Dm[sel][i]),
                                                 "u*": float(Pm[sel][i])}
    # the end of the table at each positive suction node (those of the contact block)
    # and at the geometric midpoints between them, against the exact fold
    P = table.blocks[0][1][:, 1]
    P = P[P > 0]
    P = np.sort(np.concatenate([P, np.sqrt(P[1:] * P[:-1])]))
    ends = np.array([rupture_gap(table, p) or math.nan for p in P])
    fold_P = sb.folds(r, theta, P)[1] if P.size else np.zeros(0)
    late = (ends - fold_P) / fold_P
    out["max_rel_late_end"] = float(np.nanmax(late)) if P.size else math.nan
    out["min_rel_late_end"] = float(np.nanmin(late)) if P.size else math.nan
    out["gap_step_max"] = float(np.max(np.diff(gaps)))
    return out


# --- the README next to the files -----------------------------------------------------------

def generator_version():
    """SHA-256 (16 hex digits) of this module and suction_bridge.py: the code that
    determines the bytes of the files."""
    h = hashlib.sha256()
    for path in (Path(__file__), Path(sb.__file__)):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def readme(tables, theta, texts, errors, versions, command=None):
    """The README.txt written next to the files: parameters, code version, the files'
    SHA-256, the measured interpolation error, and how YADE uses them.

    tables: the Tables; texts: {file name: text}; errors: {ratio: interpolation_error};
    versions: {name: version} (generator, project, numpy, scipy)."""
    t0 = tables[0]
    lines = [
        "YADE capillary files (Law2_ScGeom_CapillaryPhys_Capillarity), written by this "
        "project's",
        "contact-laws/capillary_files.py from exact Young-Laplace bridges "
        "(contact-laws/suction_bridge.py).",
        "",
        f"contact angle theta = {math.degrees(theta)!r} deg ({theta!r} rad)",
        "columns: D* u* V* F* delta1(deg) delta2(deg) nn11 nn33, every quantity made "
        "dimensionless",
        "  with the larger radius R2 and the surface tension gamma: D* = gap/R2, "
        "u* = suction R2/gamma,",
        "  V* = V/R2^3, F* = F/(2 pi gamma R2); delta1 on the smaller sphere.",
        "rows: the stable (larger-volume) bridge at every (gap, suction) node; each gap block "
        "ends",
        "  with the bridge at the stability limit at that gap (the largest suction with a "
        "bridge).",
        "Only suctions >= 0 (concave bridges); delta2 + theta <= 90 deg on the larger sphere, "
        "and on the",
        "  smaller one as long as the profile widens towards the larger one (past delta1 + "
        "theta = 90 deg",
        "  for large r at small gaps: YADE's own generator stops there).",
        "",
        "versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()),
    ]
    if command:
        lines.append(f"command: {command}")
    lines += ["", "file          rows   gap nodes  D*_max        suction nodes  u*_max        "
              "sha256"]
    for t in tables:
        name = file_name(t.ratio)
        i = t.info
        lines.append(f"{name:<12}  {t.rows():>6} {len(t.blocks):>6}     {i.get('D_max', 0):<12.8g}"
                     f"  {i.get('suction_nodes', 0):>6}         {i.get('u_max', 0):<12.8g}  "
                     f"{hashlib.sha256(texts[name].encode()).hexdigest()}")
    away = next(iter(errors.values()), {}).get("away", 0.95)
    lines += ["", "YADE's interpolation error (linear in D* and u*), measured at random cell "
              "midpoints against exact",
              f"bridges; 'away': cells whose upper gap is below {away:g} times the stability "
              "limit at their upper",
              "suction (next to the limit force and volume have an infinite slope); 'end': how "
              "far beyond the",
              "exact limit YADE's table ends, at the suction nodes and between them (relative):",
              "file          cells  max|dF|/F  rms|dF|/F  away: max|dF|/F  max|dV|/V  rms|dV|/V  "
              "away: max|dV|/V  end"]
    for t in tables:
        e = errors.get(t.ratio)
        if e is None:
            continue
        lines.append(f"{file_name(t.ratio):<12} {e['sampled']:>6}  {e['max_rel_err_F']:<9.3g}  "
                     f"{e['rms_rel_err_F']:<9.3g}  {e['max_rel_err_F_away']:<15.3g}  "
                     f"{e['max_rel_err_V']:<9.3g}  {e['rms_rel_err_V']:<9.3g}  "
                     f"{e['max_rel_err_V_away']:<15.3g}  {e['min_rel_late_end']:.3g} .. "
                     f"{e['max_rel_late_end']:.3g} (gap step <= {e['gap_step_max']:.3g})")
    lines += [
        "",
        "At a fixed suction YADE's table ends at the first gap node beyond the stability "
        "limit; the force",
        "fades linearly to zero over the interval before it.",
        "",
        "Use: YADE opens the files in its working directory when the law is constructed",
        "  (os.chdir(this directory) before Law2_ScGeom_CapillaryPhys_Capillarity("
        "capillaryPressure=...)).",
        f"grid of M(r=1): {t0.info.get('gap_nodes')} gap nodes, "
        f"{t0.info.get('suction_nodes')} suction nodes.",
    ]
    return "\n".join(lines) + "\n"
