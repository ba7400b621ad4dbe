"""The compiled V-cycle: pyamg's own cycle when sequential, symmetric and positive definite when the
smoothing runs in parallel blocks, the same at every thread count, and a preconditioner PCG converges with."""

import numpy as np
import pyamg
import pytest
import scipy.sparse.linalg as spla
from numba import set_num_threads

from compfem.kernels import threads
from compfem.solvers import multigrid
from compfem.solvers.multigrid import VCycle

POISSON = pyamg.gallery.poisson((120, 120), format="csr")  # 14 400 unknowns, 4 levels at max_coarse 200


def test_one_block_per_level_is_pyamgs_v_cycle(monkeypatch, rng):
    """With every level smoothed as one block (sequential symmetric Gauss-Seidel) the cycle is pyamg's
    V-cycle with its default smoother, on the same hierarchy, to round-off."""
    monkeypatch.setattr(multigrid, "BLOCK_ROWS", 10**9)
    hierarchy = pyamg.smoothed_aggregation_solver(POISSON, B=np.ones((POISSON.shape[0], 1)), symmetry="symmetric",
                                                  max_coarse=200, coarse_solver="splu")
    cycle = VCycle.from_hierarchy(hierarchy)
    assert len(cycle.levels) >= 3 and all(level.n_blocks == 1 for level in cycle.levels)
    b = rng.standard_normal(POISSON.shape[0])
    reference = hierarchy.aspreconditioner(cycle="V").matvec(b)
    assert np.allclose(cycle.apply(b), reference, rtol=0, atol=1e-12 * np.abs(reference).max())


def test_the_hierarchy_is_the_same_from_one_run_to_the_next(rng):
    b = rng.standard_normal(POISSON.shape[0])
    np.random.seed(7)
    before = np.random.get_state()[1].copy()
    first = VCycle(POISSON, max_coarse=200).apply(b)
    assert np.array_equal(np.random.get_state()[1], before)  # the caller's random state untouched
    assert np.array_equal(VCycle(POISSON, max_coarse=200).apply(b), first)


def test_parallel_blocks_keep_the_cycle_symmetric_positive_and_thread_independent(monkeypatch, rng):
    monkeypatch.setattr(multigrid, "BLOCK_ROWS", 1000)  # 8 blocks on the finest level, fewer below
    cycle = VCycle(POISSON, max_coarse=200)
    assert cycle.levels[0].n_blocks == multigrid.MAX_BLOCKS and cycle.levels[1].n_blocks < multigrid.MAX_BLOCKS
    x, y = rng.standard_normal((2, POISSON.shape[0]))
    Mx, My = cycle.apply(x), cycle.apply(y)
    assert abs(x @ My - y @ Mx) <= 1e-12 * abs(x @ My)
    assert x @ Mx > 0 and y @ My > 0
    try:
        set_num_threads(1)
        one_thread = cycle.apply(x)
    finally:
        threads()  # back to the caller's
    assert np.array_equal(one_thread, Mx)
    # as PCG's preconditioner: far fewer iterations than the diagonal
    b = POISSON @ rng.standard_normal(POISSON.shape[0])
    counts = {}
    for name, M in (("v-cycle", cycle.apply), ("jacobi", lambda v: v / POISSON.diagonal())):
        count = [0]
        x, info = spla.cg(POISSON, b, rtol=1e-10, maxiter=1000, M=spla.LinearOperator(POISSON.shape, matvec=M),
                          callback=lambda _: count.__setitem__(0, count[0] + 1))
        assert info == 0 and np.linalg.norm(POISSON @ x - b) <= 1e-10 * np.linalg.norm(b)
        counts[name] = count[0]
    assert counts["v-cycle"] <= 20 < 5 * counts["v-cycle"] <= counts["jacobi"]


@pytest.mark.parametrize("n", [1, 50])
def test_a_level_too_small_to_coarsen_is_solved_exactly(n, rng):
    A = pyamg.gallery.poisson((n,), format="csr") if n > 1 else POISSON[:1, :1].tocsr()
    cycle = VCycle(A)
    b = rng.standard_normal(n)
    assert len(cycle.levels) == 1
    assert np.allclose(A @ cycle.apply(b), b, rtol=0, atol=1e-12 * np.abs(b).max())
