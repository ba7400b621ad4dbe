"""Sparse linear solves for the Newton tangent."""

import numpy as np
import pyamg
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError

#: symmetric mode, diagonal pivots: P A P^T = L U, so U's diagonal also gives the inertia
SUPERLU_SYMMETRIC = dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
#: unknowns per diagonal block above which smoothed-aggregation AMG replaces its SuperLU factors.
#: SuperLU's fill grows faster than linearly on these 2-D meshes (block set-up 1.2 s at 90k DOFs,
#: 14 s at 359k), but its factors make a far better preconditioner: at 359k DOFs AMG blocks needed
#: 22.5 s per Newton iteration (1151 PCG iterations, 19 set-ups) against 8.7 s with SuperLU blocks.
#: AMG is kept for the sizes where SuperLU's memory becomes the limit.
DIRECT_LIMIT = 400_000


def _splu(K):
    try:
        return spla.splu(K.tocsc(), **SUPERLU_SYMMETRIC)
    except RuntimeError as exc:  # exactly singular
        raise ConvergenceError(f"tangent matrix is singular ({exc}); the tube has an unconstrained mode") from None


def _block_inverse(K, kind):
    """An approximate inverse of one diagonal block: SuperLU factors, or one V-cycle of smoothed
    aggregation whose near-null space is the constant (for the circumferential block, the rigid
    rotation about the leg axis)."""
    if kind == "superlu":
        return _splu(K).solve
    ml = pyamg.smoothed_aggregation_solver(K.tocsr(), B=np.ones((K.shape[0], 1)), symmetry="symmetric",
                                           max_coarse=2000)
    return ml.aspreconditioner(cycle="V").matvec


class BlockSolver:
    """PCG on the symmetric tangent, preconditioned by SuperLU factors of its diagonal blocks.

    `groups` split the unknowns by kind (radial, circumferential, axial). On a tube pressed onto a leg
    the radial block is dominated by the contact penalty and couples weakly to the others, so a few
    PCG iterations suffice; each block is a quarter of the size of the whole and factorises several
    times faster. The block factors are kept across Newton iterations and refreshed when PCG needs
    more than `max_krylov` iterations; if fresh factors do not do either, the whole tangent is
    factorised (`full_factorisations`). Blocks larger than `direct_limit` unknowns are preconditioned
    by a pyamg smoothed-aggregation V-cycle instead of SuperLU factors (`block_solvers` says which).
    """

    def __init__(self, groups, *, max_krylov=30, krylov_rtol=1e-8, direct_limit=DIRECT_LIMIT):
        self.groups = [np.asarray(g) for g in groups if len(g)]
        self.max_krylov = max_krylov
        self.krylov_rtol = krylov_rtol
        self.direct_limit = direct_limit
        self.block_solvers = ["superlu" if len(g) <= direct_limit else "amg" for g in self.groups]
        self._blocks = None
        self.factorisations = 0  # block-preconditioner set-ups
        self.full_factorisations = 0
        self.krylov_iterations = 0

    @classmethod
    def for_model(cls, model, **options):
        """Blocks of a Model's free DOFs by kind: radial, circumferential, axial."""
        return cls([np.flatnonzero(model.free % 3 == c) for c in range(3)], **options)

    def _factor_blocks(self, K):
        K = K.tocsr()
        self._blocks = [_block_inverse(K[g][:, g], kind) for g, kind in zip(self.groups, self.block_solvers)]
        self.factorisations += 1

    def _precondition(self, v):
        out = np.empty_like(v)
        for g, apply in zip(self.groups, self._blocks):
            out[g] = apply(v[g])
        return out

    def _pcg(self, K, b, rtol):
        M = spla.LinearOperator(K.shape, matvec=self._precondition, dtype=float)
        count = [0]

        def cb(_):
            count[0] += 1

        x, info = spla.cg(K, b, rtol=rtol, maxiter=self.max_krylov, M=M, callback=cb)
        self.krylov_iterations += count[0]
        return x if info == 0 and np.all(np.isfinite(x)) else None

    def solve(self, K, b, rtol=None):
        """Solve K x = b to the relative residual rtol (default krylov_rtol)."""
        rtol = rtol or self.krylov_rtol
        fresh = self._blocks is None
        if fresh:
            self._factor_blocks(K)
        x = self._pcg(K, b, rtol)
        if x is None and not fresh:
            self._factor_blocks(K)
            x = self._pcg(K, b, rtol)
        return x if x is not None else self.solve_once(K, b)

    def solve_once(self, K, b):
        """Direct solve with a factorisation of the whole matrix (not kept)."""
        x = _splu(K).solve(b)
        self.full_factorisations += 1
        if not np.all(np.isfinite(x)):
            raise ConvergenceError("linear solve produced non-finite values (tangent singular or indefinite)")
        return x

    def forget(self):
        self._blocks = None
