"""Sparse linear solves for the Newton tangent."""

import numpy as np
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from ..errors import ConvergenceError
from .phases import phases

#: symmetric mode, diagonal pivots: P A P^T = L U, so U's diagonal also gives the inertia
SUPERLU_SYMMETRIC = dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
#: unknowns per diagonal block above which a smoothed-aggregation V-cycle replaces its SuperLU factors:
#: SuperLU's fill grows faster than linearly on these 2-D meshes; its factors take fewer PCG iterations,
#: but on the 1.0M-DOF tube's 502k block they cost more than the V-cycle's extra ones (bench_multigrid.txt:
#: 4.3 s to factor and 102 ms a solve for 9 iterations, against 0.6 s, 40 ms and 25 at 2 threads).
DIRECT_LIMIT = 400_000
#: the radial block's own limit: the bending's second-difference stencils couple each radial unknown to its
#: second neighbours, and SuperLU fills that block far more than the circumferential one of the same size
#: (bench_multigrid_2x200.txt); when it is not diagonally dominant (a tube not yet pressed home) a large one
#: gets the V-cycle
RADIAL_DIRECT_LIMIT = 100_000
#: tangents with at least this many entries are multiplied by the compiled CSR kernel on the caller's
#: threads; smaller ones by scipy on one (the kernel's first call in a process costs more than they gain)
THREADED_MATVEC_NNZ = 2_000_000


def one_blas_thread():
    """Context manager: BLAS on one thread while the compiled kernels' threads have the cores (OpenBLAS's
    idle threads spin after each call and take the cores from numba's; bench_components.py)."""
    return threadpool_limits(limits=1, user_api="blas")


def _splu(K):
    try:
        return spla.splu(K.tocsc(), **SUPERLU_SYMMETRIC)
    except RuntimeError as exc:  # exactly singular
        raise ConvergenceError(f"tangent matrix is singular ({exc}); the tube has an unconstrained mode") from None


#: a block whose rows all (but 1 %) have a diagonal at least this many times their off-diagonal sum is
#: preconditioned by its diagonal: the radial block of a tube in contact, where the penalty dominates
#: (a few more PCG iterations than with its SuperLU factors, and no factorisation: bench_components.txt).
#: Not lower: at 1.25 the 1.0M-DOF tube's radial block (about 1.9) took its diagonal instead of a V-cycle,
#: PCG ran past its cap and the solve took 201 s instead of 61 (bench_scaling.py).
JACOBI_DOMINANCE = 2.0


def _diagonal_dominance(K):
    """1st percentile over the rows of |K_ii| / sum_j!=i |K_ij|."""
    d = np.abs(K.diagonal())
    off = np.asarray(abs(K).sum(axis=1)).ravel() - d
    return float(np.percentile(d / np.maximum(off, 1e-300), 1)) if len(d) else np.inf


def _block_inverse(K, kind):
    """An approximate inverse of one diagonal block: its diagonal ("jacobi"), SuperLU factors, or one
    V-cycle of smoothed aggregation whose near-null space is the constant (for the circumferential
    block, the rigid rotation about the leg axis) on the caller's threads (multigrid.VCycle)."""
    if kind == "jacobi":
        inverse_diagonal = 1.0 / K.diagonal()
        return lambda v: inverse_diagonal * v
    if kind == "superlu":
        return _splu(K).solve
    from .multigrid import VCycle  # only blocks above direct_limit need it (and pyamg)

    return VCycle(K).apply


class BlockSolver:
    """PCG on the symmetric tangent, preconditioned by approximate inverses of its diagonal blocks.

    `groups` split the unknowns by kind (radial, circumferential, axial). On a tube pressed onto a leg
    the radial block is dominated by the contact penalty and couples weakly to the others, so a few
    PCG iterations suffice. Each block gets, when it is (re)built: its diagonal if it is diagonally
    dominant (`jacobi_dominance`, None: never), else SuperLU factors up to `direct_limit` unknowns (one
    limit, or one per group), else a smoothed-aggregation V-cycle (`block_solvers` says which). The
    block preconditioner is kept across Newton iterations and rebuilt when PCG needs more than
    `max_krylov` iterations; if a fresh one does not do either, the whole tangent is factorised
    (`full_factorisations`).
    """

    def __init__(self, groups, *, max_krylov=30, krylov_rtol=1e-8, direct_limit=DIRECT_LIMIT,
                 jacobi_dominance=JACOBI_DOMINANCE):
        limits = np.broadcast_to(np.asarray(direct_limit), (len(groups),))
        self.direct_limits = [int(limit) for g, limit in zip(groups, limits) if len(g)]
        self.groups = [np.asarray(g) for g in groups if len(g)]
        self.max_krylov = max_krylov
        self.krylov_rtol = krylov_rtol
        self.jacobi_dominance = jacobi_dominance
        self.block_solvers = []  # the kind of each block's preconditioner, once built
        self._blocks = None
        self.preconditioner_setups = 0
        self.full_factorisations = 0
        self.krylov_iterations = 0
        self.phases = phases()  # where the time goes (report["phases"])

    @classmethod
    def for_model(cls, model, *, coupled=False, **options):
        """Blocks of a Model's free DOFs by kind: radial, circumferential, axial (the radial one factorised
        up to RADIAL_DIRECT_LIMIT unknowns at most); with `coupled` the radial and circumferential unknowns
        form one block."""
        kind = model.free % 3
        if coupled:
            return cls([np.flatnonzero(kind < 2), np.flatnonzero(kind == 2)], **options)
        limit = options.pop("direct_limit", DIRECT_LIMIT)
        return cls([np.flatnonzero(kind == c) for c in range(3)],
                   direct_limit=[min(limit, RADIAL_DIRECT_LIMIT), limit, limit], **options)

    def _kind(self, block, direct_limit):
        if self.jacobi_dominance is not None and _diagonal_dominance(block) >= self.jacobi_dominance:
            return "jacobi"
        return "superlu" if block.shape[0] <= direct_limit else "amg"

    def _factor_blocks(self, K):
        with self.phases.timing("preconditioner_setup"):
            K = K.tocsr()
            blocks = [K[g][:, g] for g in self.groups]
            self.block_solvers = [self._kind(b, limit) for b, limit in zip(blocks, self.direct_limits)]
            self._blocks = [_block_inverse(b, kind) for b, kind in zip(blocks, self.block_solvers)]
        self.preconditioner_setups += 1

    def _precondition(self, v):
        with self.phases.timing("preconditioner_apply"):
            out = np.empty_like(v)
            for g, apply in zip(self.groups, self._blocks):
                out[g] = apply(v[g])
            return out

    def _pcg(self, K, b, rtol):
        from .. import kernels

        K = K.tocsr()
        n_threads = kernels.threads()
        threaded = n_threads > 1 and K.nnz >= THREADED_MATVEC_NNZ

        def matvec(v):
            with self.phases.timing("matvec"):
                if not threaded:
                    return K @ v
                out = np.empty(K.shape[0])
                kernels.csr_matvec(K.indptr, K.indices, K.data, np.ascontiguousarray(v, dtype=float).ravel(), out, n_threads)
                return out

        A = spla.LinearOperator(K.shape, matvec=matvec, dtype=float)
        M = spla.LinearOperator(K.shape, matvec=self._precondition, dtype=float)
        count = [0]

        def cb(_):
            count[0] += 1

        before = self.phases.snapshot()
        with self.phases.timing("krylov_other"):
            x, info = spla.cg(A, b, rtol=rtol, maxiter=self.max_krylov, M=M, callback=cb)
        for name in ("preconditioner_apply", "matvec"):  # krylov_other is the rest of the CG's time
            self.phases.add("krylov_other", before[0][name] - self.phases.wall_s[name],
                            before[1][name] - self.phases.cpu_s[name])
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
        with self.phases.timing("preconditioner_setup"):
            x = _splu(K).solve(b)
        self.full_factorisations += 1
        if not np.all(np.isfinite(x)):
            raise ConvergenceError("linear solve produced non-finite values (tangent singular or indefinite)")
        return x

    def forget(self):
        self._blocks = None
