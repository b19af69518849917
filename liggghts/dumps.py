"""Reading LIGGGHTS's per-step dumps: atoms (dump custom) and pairs (dump local of
compute pair/gran/local)."""
from pathlib import Path

import numpy as np

from .process import LiggghtsError


class Lost(LiggghtsError):
    """A dumped step lists fewer atoms than the chain has: LIGGGHTS lost atoms (they left
    the box), which only a numerical blow-up does. `step`: the first such step."""

    def __init__(self, name, step, count, n):
        super().__init__(f"{name}: step {step} lists {count} of {n} atoms (atoms lost)")
        self.step, self.count, self.n = step, count, n


def _numbers(lines):
    """The numbers of text lines as one float array (numpy's C parser)."""
    text = " ".join(lines)
    return np.fromstring(text, sep=" ") if text.strip() else np.zeros(0)


def read_atoms(path, n):
    """(steps, x, vx, fx or None, lost) of a `dump custom ... id x vx [fx]` file, n atoms a
    step, sorted by id. The steps are those up to the first step that lists fewer than n
    atoms; `lost` is that step's Lost (None if every step is whole)."""
    path = Path(path)
    lines = path.read_text().splitlines()
    steps, body, lost, cols = [], [], None, None
    i = 0
    while i < len(lines):
        if lines[i] != "ITEM: TIMESTEP" or i + 9 > len(lines):
            raise LiggghtsError(f"{path.name}: truncated dump at line {i + 1}")
        step = int(lines[i + 1])
        count = int(lines[i + 3])
        if cols is None:
            cols = len(lines[i + 8].split()) - 2  # "ITEM: ATOMS id x vx [fx]"
        if count < n:
            lost = Lost(path.name, step, count, n)
            break
        if count > n or i + 9 + count > len(lines):
            raise LiggghtsError(f"{path.name}: truncated dump at step {step}")
        steps.append(step)
        body.extend(lines[i + 9:i + 9 + count])
        i += 9 + count
    data = _numbers(body)
    if cols is None:
        cols = 2
    if data.size != len(steps) * n * cols:
        raise LiggghtsError(f"{path.name}: unreadable dump")
    data = data.reshape(len(steps), n, cols)
    if len(steps) and not np.array_equal(data[0, :, 0], np.arange(1, n + 1)):
        raise LiggghtsError(f"{path.name}: atoms missing or out of order")
    steps = np.array(steps, dtype=np.int64)
    return steps, data[:, :, 1], data[:, :, 2], data[:, :, 3] if cols > 3 else None, lost


def read_pairs(path, columns=3):
    """(steps, counts, table) of a `dump local` of compute pair/gran/local: per step the
    number of pairs, and one row of `columns` numbers per pair (ids first)."""
    path = Path(path)
    lines = path.read_text().splitlines()
    steps, counts, body = [], [], []
    i = 0
    while i < len(lines):
        if lines[i] != "ITEM: TIMESTEP" or i + 9 > len(lines):
            raise LiggghtsError(f"{path.name}: unexpected line {lines[i]!r}")
        steps.append(int(lines[i + 1]))
        count = int(lines[i + 3])
        counts.append(count)
        body.extend(lines[i + 9:i + 9 + count])
        i += 9 + count
    data = _numbers(body)
    if data.size != columns * sum(counts):
        raise LiggghtsError(f"{path.name}: unreadable dump")
    return (np.array(steps, dtype=np.int64), np.array(counts, dtype=np.int64),
            data.reshape(-1, columns))


def chain_pairs(counts, id1, id2, n, *values):
    """Per step (rows) and bridge (columns, 0-based: bridge b joins atoms b+1 and b+2):
    `listed` (LIGGGHTS lists the pair: it applies a force) and, for each array in
    `values` (one number per listed pair), its value (0 where not listed), oriented by
    `sign` below; and the number of listed pairs that are not neighbours in the chain.

    Returns (listed, [value tables], others, left_first) where left_first tells, per
    listed pair, whether id1 is the left sphere (the force LIGGGHTS lists acts on id1).
    """
    m = counts.size
    row = np.repeat(np.arange(m), counts)
    lo, hi = np.minimum(id1, id2), np.maximum(id1, id2)
    neighbour = hi == lo + 1
    listed = np.zeros((m, n - 1), dtype=bool)
    b = lo[neighbour] - 1
    r = row[neighbour]
    listed[r, b] = True
    tables = []
    for v in values:
        t = np.zeros((m, n - 1))
        t[r, b] = v[neighbour]
        tables.append(t)
    left = np.zeros((m, n - 1), dtype=bool)
    left[r, b] = id1[neighbour] < id2[neighbour]
    return listed, tables, int(np.count_nonzero(~neighbour)), left


def bridge_table(counts, id1, id2, fx, n):
    """(exists, F, others) for LIGGGHTS's own models: per step and bridge (0-based) whether
    LIGGGHTS lists the pair (a bridge or a contact) and the force it applies (> 0 pulls
    together); others: pairs that are not neighbours (none in a 1D chain)."""
    listed, (f,), others, left = chain_pairs(counts, id1, id2, n, fx)
    # the listed force acts on id1: on the left sphere, +x pulls the pair together
    return listed, np.where(left, f, -f) + 0.0, others  # + 0.0: no -0.0 where unlisted
