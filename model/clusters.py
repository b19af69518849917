"""Clusters of liquid-bonded spheres: connected components of the bridge graph (any scene).

A cluster is a maximal set of spheres joined, directly or through others, by
intact bridges; a sphere without a bridge is a cluster of one. For a chain it
is the fragment of SPEC.md section 8 (there model/fragments.py, numbered from 1
along the chain). Here spheres are rows 0..n-1 (body ids go through `rows_of`).
"""
import numpy as np


def cluster_ids(n, pairs):
    """Cluster id of each of n spheres (int64, shape (n,)) from the bridged pairs
    (k, 2) of row indices; clusters are numbered 0, 1, ... in the order of their
    smallest row (so the numbering depends only on the graph)."""
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    parent = np.arange(n, dtype=np.int64)
    if pairs.size:
        if pairs.min() < 0 or pairs.max() >= n:
            raise ValueError(f"pairs: row indices 0..{n - 1} expected")
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        parent = connected_components(graph, directed=False)[1].astype(np.int64)
    # renumber by smallest member (connected_components' labels are not documented so)
    first = np.full(n, n, dtype=np.int64)
    np.minimum.at(first, parent, np.arange(n))
    used = np.unique(parent)
    order = used[np.argsort(first[used], kind="stable")]
    label = np.empty(parent.max() + 1 if n else 0, dtype=np.int64)
    label[order] = np.arange(order.size)
    return label[parent] if n else parent


def cluster_sizes(ids):
    """Spheres in each cluster (index: cluster id)."""
    ids = np.asarray(ids, dtype=np.int64)
    return np.bincount(ids) if ids.size else np.zeros(0, dtype=np.int64)


def rows_of(body_ids, pairs):
    """The pairs of body ids `pairs` (k, 2) as rows of `body_ids`; pairs with a body not
    in body_ids (a wall, a facet) are left out."""
    body_ids = np.asarray(body_ids, dtype=np.int64)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    if not pairs.size:
        return pairs
    index = np.full(max(int(body_ids.max(initial=-1)), int(pairs.max())) + 1, -1, np.int64)
    index[body_ids] = np.arange(body_ids.size)
    rows = index[pairs]
    return rows[(rows >= 0).all(axis=1)]


def body_clusters(body_ids, pairs):
    """Cluster id of each body of `body_ids` from bridged pairs of body ids (e.g.
    CapillaryBridges.bridged_pairs())."""
    return cluster_ids(len(body_ids), rows_of(body_ids, pairs))
