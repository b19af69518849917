"""Fragments of a chain from the state of its bridges (SPEC.md section 8).

A fragment is a maximal group of consecutive spheres joined by intact
bridges; bridge i (1-based) joins spheres i and i+1. Arrays are 0-based:
intact[k] is bridge k+1.
"""
import numpy as np


def fragment_ids(intact):
    """Fragment id (1-based, from sphere 1) of every sphere, shape (n,)."""
    intact = np.asarray(intact, dtype=bool)
    return np.concatenate([[1], 1 + np.cumsum(~intact)]).astype(int)


def fragment_lengths(intact):
    """Number of spheres in each fragment, from sphere 1 to sphere n."""
    return np.bincount(fragment_ids(intact))[1:].tolist()


def first_fragment_length(intact):
    """Spheres in the fragment that contains sphere 2 (sphere 1 is cut off at t = 0)."""
    ids = fragment_ids(intact)
    return int(np.count_nonzero(ids == ids[1]))


def broken_fraction(intact):
    """Broken bridges / (n - 1), the cut bridge included."""
    intact = np.asarray(intact, dtype=bool)
    return float(np.count_nonzero(~intact)) / intact.size
