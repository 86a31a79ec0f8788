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

The Laplacian depends on the edges alone, not on their vectors: its SuperLU
factors (the ones :func:`scipy.sparse.linalg.spsolve` computes and solves with,
in the same column order) are kept per edge list, so the many designs of one
topology factor it once and only solve.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu, spsolve

__all__ = ["solve_positions"]


class _System:
    """What the solve of one edge list needs besides its edge vectors: the
    Laplacian's factors, where each edge's vector is summed, and how each
    edge's residual is taken."""

    __slots__ = ("lu", "at", "src", "sign", "lo", "hi", "s_lo", "s_hi")

    def __init__(self, i: np.ndarray, j: np.ndarray, n: int) -> None:
        # the Laplacian, vertex 0 dropped: each edge adds 1 to its ends' diagonal and -1 between them
        degree = np.bincount(np.concatenate([i, j]), minlength=n)[1:]
        inner = (i > 0) & (j > 0)
        ii, jj = i[inner] - 1, j[inner] - 1
        diag = np.flatnonzero(degree)
        rows = np.concatenate([ii, jj, diag])
        cols = np.concatenate([jj, ii, diag])
        vals = np.concatenate([np.full(2 * len(ii), -1.0), degree[diag].astype(float)])
        order = np.argsort(cols * n + rows)  # column after column, rows ascending (no entry twice)
        indptr = np.zeros(n, np.int32)
        np.cumsum(np.bincount(cols, minlength=n - 1), out=indptr[1:])
        lap = sp.csc_matrix((vals[order], rows[order].astype(np.int32), indptr), shape=(n - 1, n - 1))
        self.lu = splu(lap)  # spsolve's factorization: the default column order, pivoting and panels
        # the edge vectors summed into their ends (-e into i, +e into j), edge after edge: each
        # kept term's place in the flat right-hand side, its place in the flat edge vectors, its sign
        at = np.stack([i - 1, j - 1], axis=1).ravel()
        keep = np.flatnonzero(at >= 0)
        self.at = (2 * at[keep][:, None] + np.arange(2)).ravel()
        self.src = (2 * (keep // 2)[:, None] + np.arange(2)).ravel()
        self.sign = np.where(keep % 2 == 0, -1.0, 1.0).repeat(2)
        # each edge's p_j - p_i, its two terms summed in vertex order
        self.lo, self.hi = np.minimum(i, j), np.maximum(i, j)
        self.s_lo = np.where(self.lo == i, -1.0, 1.0)[:, None]
        self.s_hi = -self.s_lo


@lru_cache(maxsize=2048)
def _system(edges: tuple[tuple[int, int], ...], n: int) -> _System | None:
    """The :class:`_System` of ``edges`` on ``n`` vertices, or None for an edge
    from a vertex to itself or a singular Laplacian (a vertex no edge reaches):
    those take the general sparse route, which warns and gives NaN as
    :func:`~scipy.sparse.linalg.spsolve` does."""
    ends = np.array(edges, dtype=np.int64).reshape(-1, 2)
    i, j = ends[:, 0], ends[:, 1]
    if (i == j).any():  # pragma: no cover - an edge from a vertex to itself
        return None
    try:
        return _System(i, j, n)
    except RuntimeError:  # splu: "Factor is exactly singular"
        return None


def solve_positions(edges: list[tuple[int, int]], vectors: np.ndarray, n: int) -> tuple[np.ndarray, float]:
    """Positions (n, 2) of ``n`` vertices, vertex 0 at the origin, best meeting
    ``p_j - p_i = vectors[k]`` for each edge ``edges[k] = (i, j)`` (no edge
    twice, either way round), and the largest residual of an edge."""
    rhs = np.asarray(vectors, float).reshape(-1, 2)
    system = _system(tuple(edges), n)
    if system is None:  # an edge from a vertex to itself, or a vertex no edge reaches: the general sparse route
        ends = np.array(edges, dtype=np.int64).reshape(-1, 2)
        return _solve_sparse(ends[:, 0], ends[:, 1], rhs, n)
    # bincount adds its weights one by one in order from 0, as np.add.at would
    b = np.bincount(system.at, system.sign * rhs.ravel()[system.src], 2 * (n - 1)).reshape(n - 1, 2)
    sol = system.lu.solve(b)
    xy = np.empty((n, 2))
    xy[0] = 0.0
    xy[1:] = sol
    got = (0.0 + system.s_lo * xy[system.lo]) + system.s_hi * xy[system.hi]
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
