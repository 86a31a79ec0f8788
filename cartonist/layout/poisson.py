"""The least-squares (Poisson) solve that places a flat pattern's vertices.

Every edge ``(i, j)`` asks ``p_j - p_i = e_ij``; with vertex 0 fixed at the
origin the normal equations are the graph Laplacian of the edges (vertex 0's
row and column dropped) times the positions, equal to the edge vectors summed
into their end vertices. :func:`solve_positions` assembles that system
directly: the Laplacian in canonical compressed-column form, the right-hand
side summed edge by edge, exactly as the sparse product of the edges'
incidence matrix with itself and with the edge vectors gives them (the same
integer entries, in the same order, and the same sums in the same order), so
SuperLU solves the same system to the bit at a fraction of the cost.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

__all__ = ["solve_positions"]


def solve_positions(edges: list[tuple[int, int]], vectors: np.ndarray, n: int) -> tuple[np.ndarray, float]:
    """Positions (n, 2) of ``n`` vertices, vertex 0 at the origin, best meeting
    ``p_j - p_i = vectors[k]`` for each edge ``edges[k] = (i, j)`` (no edge
    twice, either way round), and the largest residual of an edge."""
    ends = np.array(edges, dtype=np.int64).reshape(-1, 2)
    i, j = ends[:, 0], ends[:, 1]
    rhs = np.asarray(vectors, float).reshape(-1, 2)
    if (i == j).any():  # pragma: no cover - an edge from a vertex to itself: the general sparse route
        return _solve_sparse(i, j, rhs, n)
    # the Laplacian, vertex 0 dropped: each edge adds 1 to its ends' diagonal and -1 between them
    degree = np.bincount(np.concatenate([i, j]), minlength=n)[1:]
    inner = (i > 0) & (j > 0)
    diag = np.nonzero(degree)[0]
    rows = np.concatenate([i[inner] - 1, j[inner] - 1, diag])
    cols = np.concatenate([j[inner] - 1, i[inner] - 1, diag])
    vals = np.concatenate([np.full(2 * int(inner.sum()), -1.0), degree[diag].astype(float)])
    order = np.lexsort((rows, cols))  # column after column, rows ascending
    indptr = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=n - 1))]).astype(np.int32)
    lap = sp.csc_matrix((vals[order], rows[order].astype(np.int32), indptr), shape=(n - 1, n - 1))
    # the edge vectors summed into their ends (-e into i, +e into j), edge after edge
    at = np.stack([i - 1, j - 1], axis=1).ravel()
    signed = np.stack([-rhs, rhs], axis=1).reshape(-1, 2)
    keep = at >= 0
    b = np.zeros((n - 1, 2))
    np.add.at(b, at[keep], signed[keep])
    sol = spsolve(lap, b)
    xy = np.vstack([np.zeros((1, 2)), np.asarray(sol).reshape(-1, 2)])
    # each edge's p_j - p_i, its two terms summed in vertex order
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    s_lo = np.where(lo == i, -1.0, 1.0)[:, None]
    got = (0.0 + s_lo * xy[lo]) + (-s_lo) * xy[hi]
    return xy, float(np.abs(got - rhs).max())


def _solve_sparse(i: np.ndarray, j: np.ndarray, rhs: np.ndarray, n: int) -> tuple[np.ndarray, float]:
    """:func:`solve_positions` through scipy's sparse products."""
    m = len(i)
    a = sp.csr_matrix((np.tile([-1.0, 1.0], m), (np.repeat(np.arange(m), 2), np.stack([i, j], axis=1).ravel())),
                      shape=(m, n))
    ared = a[:, 1:]
    sol = spsolve((ared.T @ ared).tocsc(), ared.T @ rhs)
    xy = np.vstack([np.zeros((1, 2)), np.asarray(sol).reshape(-1, 2)])
    return xy, float(np.abs(a @ xy - rhs).max())
