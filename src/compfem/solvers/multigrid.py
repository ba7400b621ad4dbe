"""A smoothed-aggregation V-cycle whose work runs on the caller's threads.

pyamg builds the hierarchy (aggregates, smoothed prolongators P, Galerkin operators R A P); the cycle
itself is compiled here: symmetric Gauss-Seidel smoothing in a fixed number of row blocks relaxed in
parallel (Gauss-Seidel within a block, Jacobi between blocks: nearly as good a smoother as one
sequential sweep when the blocks are large), threaded CSR
products for the residual, R and P, and SuperLU on the coarsest level. The smoother is a forward and a
backward sweep before and after the coarse correction, so the cycle is symmetric, as PCG needs.
"""

import numpy as np
import scipy.sparse.linalg as spla
from numba import njit, prange

from ..kernels import ROW_SUMS, csr_matvec, threads

#: unknowns of the coarsest level, solved by SuperLU
MAX_COARSE = 2000
#: a level's rows are smoothed in blocks of at least this many rows, at most MAX_BLOCKS of them (fixed
#: by the level's size, not the threads: the same cycle on any number of threads)
BLOCK_ROWS = 20_000
MAX_BLOCKS = 8
HIERARCHY_SEED = 0
#: the prolongators' Jacobi smoothing weighted by each row's absolute sum instead of an estimate of the
#: spectral radius (half of pyamg's set-up time on the 1.0M-DOF tube, the same PCG iterations)
PROLONGATION_SMOOTHER = ("jacobi", {"omega": 4.0 / 3.0, "weighting": "local"})


@njit(cache=True, parallel=True, fastmath=ROW_SUMS)
def gauss_seidel(indptr, indices, data, inverse_diagonal, x, b, n_blocks, backward, x_before):
    """One sweep of A x = b, in place: Gauss-Seidel within each of n_blocks contiguous row blocks (rows
    in reverse order if backward), the other blocks' unknowns taken from before the sweep (x_before,
    scratch). The blocks are relaxed in parallel; the result does not depend on the thread count."""
    n = len(indptr) - 1
    x_before[:] = x
    for t in prange(n_blocks):
        lo, hi = n * t // n_blocks, n * (t + 1) // n_blocks
        for m in range(hi - lo):
            i = hi - 1 - m if backward else lo + m
            s = b[i]
            for k in range(indptr[i], indptr[i + 1]):
                j = indices[k]
                if j != i:
                    s -= data[k] * (x[j] if lo <= j < hi else x_before[j])
            x[i] = s * inverse_diagonal[i]


class _Level:
    def __init__(self, A, P=None):
        A = A.tocsr()
        A.sort_indices()
        self.A = (A.indptr, A.indices, A.data)
        self.inverse_diagonal = 1.0 / A.diagonal()
        n = A.shape[0]
        self.n_blocks = int(np.clip(n // BLOCK_ROWS, 1, MAX_BLOCKS))
        self.x, self.b, self.r, self.scratch = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
        if P is not None:
            P = P.tocsr()
            R = P.T.tocsr()
            self.P, self.R = (P.indptr, P.indices, P.data), (R.indptr, R.indices, R.data)


class VCycle:
    """One V-cycle of smoothed aggregation for the symmetric positive definite A (CSR), with the near-null
    space B (n, k) (default: the constant); `apply(b)` is the preconditioner. pyamg options pass through.
    The hierarchy is the same from one run to the next (pyamg's spectral-radius estimates start from
    random vectors: they are drawn from a fixed seed, the global random state is left as it was)."""

    def __init__(self, A, B=None, **pyamg_options):
        import pyamg

        B = np.ones((A.shape[0], 1)) if B is None else B
        options = dict(symmetry="symmetric", max_coarse=MAX_COARSE, coarse_solver="splu", smooth=PROLONGATION_SMOOTHER)
        options |= pyamg_options
        state = np.random.get_state()
        try:
            np.random.seed(HIERARCHY_SEED)
            hierarchy = pyamg.smoothed_aggregation_solver(A.tocsr(), B=B, **options)
        finally:
            np.random.set_state(state)
        self._take_levels(hierarchy)

    @classmethod
    def from_hierarchy(cls, hierarchy):
        """The cycle on a pyamg MultilevelSolver's levels."""
        cycle = cls.__new__(cls)
        cycle._take_levels(hierarchy)
        return cycle

    def _take_levels(self, hierarchy):
        levels = hierarchy.levels
        self.levels = [_Level(level.A, level.P) for level in levels[:-1]] + [_Level(levels[-1].A)]
        self._coarse = spla.splu(levels[-1].A.tocsc())
        self.operator_complexity = hierarchy.operator_complexity()

    def apply(self, b):
        """An approximate solution of A x = b (a new array)."""
        levels, n_threads = self.levels, threads()
        levels[0].b[:] = b
        for fine, coarse in zip(levels[:-1], levels[1:]):
            fine.x[:] = 0.0
            self._smooth(fine)
            csr_matvec(*fine.A, fine.x, fine.r, n_threads)
            np.subtract(fine.b, fine.r, out=fine.r)  # the residual
            csr_matvec(*fine.R, fine.r, coarse.b, n_threads)
        levels[-1].x[:] = self._coarse.solve(levels[-1].b)
        for fine, coarse in zip(levels[-2::-1], levels[:0:-1]):
            csr_matvec(*fine.P, coarse.x, fine.scratch, n_threads)
            fine.x += fine.scratch
            self._smooth(fine)
        return levels[0].x.copy()

    @staticmethod
    def _smooth(level):
        """A forward and a backward sweep (symmetric Gauss-Seidel): level.x improved in place."""
        for backward in (False, True):
            gauss_seidel(*level.A, level.inverse_diagonal, level.x, level.b, level.n_blocks, backward,
                         level.scratch)
