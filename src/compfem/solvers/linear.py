"""Sparse linear solves for the Newton tangent."""

import numpy as np
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError


class DirectSolver:
    """SuperLU factorisation of the symmetric tangent, with a count of factorisations.

    `reuse=True` keeps the last factorisation and uses it as a preconditioner for CG on the
    next tangent; it refactorises when CG needs more than `max_krylov` iterations.
    """

    def __init__(self, *, reuse=True, max_krylov=10, krylov_rtol=1e-8):
        self.reuse = reuse
        self.max_krylov = max_krylov
        self.krylov_rtol = krylov_rtol
        self._lu = None
        self.factorisations = 0
        self.krylov_iterations = 0

    def factor(self, K):
        try:
            self._lu = spla.splu(K.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                 options={"SymmetricMode": True})
        except RuntimeError as exc:  # exactly singular
            raise ConvergenceError(f"tangent matrix is singular ({exc}); the tube has an unconstrained mode") from None
        self.factorisations += 1

    def solve(self, K, b, rtol=None):
        """Solve K x = b; with a reused factorisation, to the relative residual rtol (default krylov_rtol)."""
        if self.reuse and self._lu is not None:
            M = spla.LinearOperator(K.shape, matvec=self._lu.solve, dtype=float)
            count = [0]

            def cb(_):
                count[0] += 1

            x, info = spla.cg(K, b, rtol=rtol or self.krylov_rtol, maxiter=self.max_krylov, M=M, callback=cb)
            self.krylov_iterations += count[0]
            if info == 0 and np.all(np.isfinite(x)):
                return x
        self.factor(K)
        x = self._lu.solve(b)
        if not np.all(np.isfinite(x)):
            raise ConvergenceError("linear solve produced non-finite values (tangent singular or indefinite)")
        return x

    def solve_once(self, K, b):
        """Solve with a fresh factorisation that is not kept (for a modified matrix)."""
        saved, self._lu = self._lu, None
        self.factor(K)
        x = self._lu.solve(b)
        self._lu = saved
        return x

    def forget(self):
        self._lu = None
