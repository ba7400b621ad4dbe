"""Compiled (numba) element loops of the tangent assembly.

Assembling a 12 x 12 membrane block per element, turning it into the cylindrical unknowns and adding
it into the CSR pattern are a handful of small products per element; as numpy array operations they
stream gigabytes through memory, as one compiled loop they stay in registers (README: measured).
The kernels add into the `data` array of a CSR matrix whose pattern already holds every entry;
a local DOF whose free index is negative (held) is skipped, and image DOFs of a sector, which share
their master's free index, simply add up. Importing this module imports numba (about 0.2 s), and the
first call in a process loads numba's typing context (about 0.35 s even from the on-disk cache), so
the model imports it only when a Model is built.
"""

import numpy as np
from numba import get_num_threads, njit, prange


@njit(cache=True, inline="always")
def _slot(indptr, indices, row, col):
    """Position of (row, col) in the CSR pattern (binary search in the row's sorted columns)."""
    lo, hi = indptr[row], indptr[row + 1] - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if indices[mid] < col:
            lo = mid + 1
        else:
            hi = mid
    return lo


def csr_pattern(n, block_dofs, cross=()):
    """(indptr, indices) int32 of the n x n pattern that couples every pair of free DOFs of each
    local block; block_dofs: arrays (m, k) of free DOF indices, negative where held; cross: pairs of
    arrays (a (m, ka), b (m, kb)) whose rows a_e and b_e couple to each other (not within themselves)."""
    pairs = [(d, d) for d in block_dofs] + [p for a, b in cross for p in ((a, b), (b, a))]
    counts = np.zeros(n, np.int64)
    for rows, cols in pairs:
        _count_pairs(rows, cols, counts)
    start = np.zeros(n + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    columns = np.empty(start[-1], np.int32)
    fill = start[:-1].copy()
    for rows, cols in pairs:
        _fill_pairs(rows, cols, fill, columns)
    return _compact_rows(start, columns)


@njit(cache=True)
def _count_pairs(rows, cols, counts):
    m, k = cols.shape
    for e in range(m):
        free = 0
        for c in range(k):
            free += cols[e, c] >= 0
        for r in range(rows.shape[1]):
            if rows[e, r] >= 0:
                counts[rows[e, r]] += free


@njit(cache=True)
def _fill_pairs(rows, cols, fill, columns):
    m, k = cols.shape
    for e in range(m):
        for r in range(rows.shape[1]):
            row = rows[e, r]
            if row < 0:
                continue
            for c in range(k):
                if cols[e, c] >= 0:
                    columns[fill[row]] = cols[e, c]
                    fill[row] += 1


@njit(cache=True)
def _compact_rows(start, columns):
    """Sort each row's candidate columns and drop repeats: the CSR (indptr, indices), int32."""
    n = len(start) - 1
    indptr = np.zeros(n + 1, np.int32)
    out = 0
    seen = np.full(n, -1, np.int64)  # seen[c] == row: column c already kept for this row
    for row in range(n):
        first = out
        for i in range(start[row], start[row + 1]):
            c = columns[i]
            if seen[c] != row:
                seen[c] = row
                columns[out] = c
                out += 1
        for i in range(first + 1, out):  # insertion sort of the row's few distinct columns
            c, j = columns[i], i - 1
            while j >= first and columns[j] > c:
                columns[j + 1] = columns[j]
                j -= 1
            columns[j + 1] = c
        indptr[row + 1] = out
    return indptr, columns[:out].copy()


@njit(cache=True)
def add_blocks(data, indptr, indices, dofs, blocks):
    """data += the local blocks (m, k, k) on the free DOF indices dofs (m, k) (negative: held)."""
    m, k = dofs.shape
    for e in range(m):
        for r in range(k):
            row = dofs[e, r]
            if row < 0:
                continue
            for c in range(k):
                col = dofs[e, c]
                if col >= 0:
                    data[_slot(indptr, indices, row, col)] += blocks[e, r, c]


@njit(cache=True, inline="always")
def _jacobian(q, node, T):
    """T = dx/dq = [[c, -rho s, 0], [s, rho c, 0], [0, 0, 1]] of one node, written into T (3, 3)."""
    c, s, r = np.cos(q[node, 1]), np.sin(q[node, 1]), q[node, 0]
    T[0, 0], T[0, 1], T[1, 0], T[1, 1] = c, -r * s, s, r * c
    T[2, 2] = 1.0


@njit(cache=True)
def add_blocks_pulled_back(data, indptr, indices, dofs, nodes, blocks, q):
    """data += T^T B T for Cartesian local blocks B (m, 3k, 3k) over node tuples nodes (m, k), with
    the nodal Jacobians T = dx/dq at the cylindrical positions q; dofs (m, 3k) as in add_blocks."""
    m, k = nodes.shape
    T = np.zeros((k, 3, 3))
    for e in range(m):
        for a in range(k):
            _jacobian(q, nodes[e, a], T[a])
        for a in range(k):
            for kk in range(3):
                row = dofs[e, 3 * a + kk]
                if row < 0:
                    continue
                for b in range(k):
                    for l in range(3):
                        col = dofs[e, 3 * b + l]
                        if col < 0:
                            continue
                        v = 0.0
                        for i in range(3):
                            for j in range(3):
                                v += T[a, i, kk] * blocks[e, 3 * a + i, 3 * b + j] * T[b, j, l]
                        data[_slot(indptr, indices, row, col)] += v


@njit(cache=True)
def colour_elements(cells, n_nodes):
    """Greedy colouring: no two elements of one colour share a node, so each colour can be
    assembled in parallel without write conflicts. Colours (n_el,) in 0..63."""
    used = np.zeros(n_nodes, np.uint64)  # bit c set: an element of colour c touches the node
    colour = np.empty(len(cells), np.int64)
    for e in range(len(cells)):
        mask = np.uint64(0)
        for a in range(cells.shape[1]):
            mask |= used[cells[e, a]]
        c = 0
        while (mask >> np.uint64(c)) & np.uint64(1):
            c += 1
        colour[e] = c
        for a in range(cells.shape[1]):
            used[cells[e, a]] |= np.uint64(1) << np.uint64(c)
    return colour


@njit(cache=True, inline="always")
def _membrane_element(e, F, G, weight, S, D, q, cells, dofs, indptr, indices, data, forces, n_cart, K, A, T):
    """One element of membrane_cylindrical, with scratch arrays K (4, 4, 3, 3), A (3, 3, 3), T (4, 3, 3)."""
    n_qp = weight.shape[1]
    g_e = 0 if G.shape[0] == 1 else e
    K[:] = 0.0
    for p in range(n_qp):
        w = weight[e, p]
        d00, d11, d22 = w * D[0, 0, e, p], w * D[1, 1, e, p], w * D[2, 2, e, p]
        d01, d02, d12 = w * D[0, 1, e, p], w * D[0, 2, e, p], w * D[1, 2, e, p]
        s0, s1, s2 = w * S[0, e, p], w * S[1, e, p], w * S[2, e, p]
        for i in range(n_cart):
            g1i, g2i = F[e, i, p, 0], F[e, i, p, 1]
            for j in range(n_cart):
                g1j, g2j = F[e, j, p, 0], F[e, j, p, 1]
                p11, p22, p12, p21 = g1i * g1j, g2i * g2j, g1i * g2j, g2i * g1j
                A[0, i, j] = d00 * p11 + d02 * (p12 + p21) + d22 * p22
                A[1, i, j] = d11 * p22 + d12 * (p12 + p21) + d22 * p11
                A[2, i, j] = d01 * p12 + d02 * p11 + d12 * p22 + d22 * p21
            A[0, i, i] += s0
            A[1, i, i] += s1
            A[2, i, i] += s2
        for i in range(3):  # forces f_ai = sum_I G_aI P_iI with P = F S
            g1i, g2i = F[e, i, p, 0], F[e, i, p, 1]
            P1, P2 = g1i * s0 + g2i * s2, g1i * s2 + g2i * s1
            for a in range(4):
                forces[cells[e, a], i] += G[g_e, p, a, 0] * P1 + G[g_e, p, a, 1] * P2
        for a in range(4):
            Ga1, Ga2 = G[g_e, p, a, 0], G[g_e, p, a, 1]
            for b in range(a, 4):
                Gb1, Gb2 = G[g_e, p, b, 0], G[g_e, p, b, 1]
                c11, c22, c12, c21 = Ga1 * Gb1, Ga2 * Gb2, Ga1 * Gb2, Ga2 * Gb1
                for i in range(n_cart):
                    for j in range(n_cart):
                        K[a, b, i, j] += c11 * A[0, i, j] + c22 * A[1, i, j] + c12 * A[2, i, j] + c21 * A[2, j, i]
    for a in range(4):  # pull back to (rho, theta, z)
        _jacobian(q, cells[e, a], T[a])
    for a in range(4):
        for b in range(a, 4):
            for k in range(3):
                row = dofs[e, 3 * a + k]
                if row < 0:
                    continue
                for l in range(3):
                    col = dofs[e, 3 * b + l]
                    if col < 0:
                        continue
                    v = 0.0
                    for i in range(n_cart):
                        for j in range(n_cart):
                            v += T[a, i, k] * K[a, b, i, j] * T[b, j, l]
                    data[_slot(indptr, indices, row, col)] += v
                    if b != a:
                        data[_slot(indptr, indices, col, row)] += v


@njit(cache=True, parallel=True)
def csr_matvec(indptr, indices, data, x, out, n_threads):
    """out = A x for the CSR matrix (indptr, indices, data), its rows split among n_threads threads
    (each row summed in order: the result does not depend on the thread count)."""
    n = len(indptr) - 1
    for t in prange(n_threads):
        for i in range(n * t // n_threads, n * (t + 1) // n_threads):
            s = 0.0
            for k in range(indptr[i], indptr[i + 1]):
                s += data[k] * x[indices[k]]
            out[i] = s


def threads():
    """Threads the parallel kernels use: the caller's (compfem.execution), at most numba's (NUMBA_NUM_THREADS).
    numba's pool is narrowed to them for the calling thread: an OpenMP pool wider than the work spins on
    the cores another process (a Dask worker beside this one) is using."""
    from numba import config, set_num_threads

    from .execution import kernel_threads

    n = kernel_threads(config.NUMBA_NUM_THREADS)
    if get_num_threads() != n:
        set_num_threads(n)
    return n


@njit(cache=True, parallel=True)
def membrane_cylindrical(F, G, weight, S, D, q, cells, dofs, indptr, indices, data, forces, order, colour_start,
                         n_cart, n_threads):
    """Membrane tangent in the cylindrical unknowns added into `data`, Cartesian nodal forces into
    `forces` (n_nodes, 3), for elements with deformation gradient F (e, 3, n_qp, 2), shape gradients
    G (e or 1, n_qp, 4, 2), weights (e, n_qp), stress S (3, e, n_qp) and Voigt tangent D (3, 3, e, n_qp)
    at the quadrature points, nodal cylindrical positions q (n_nodes, 3) and free DOFs dofs (e, 12).
    The elements are taken colour by colour (order[colour_start[c]:colour_start[c + 1]]), each
    colour split among n_threads threads. n_cart = 2 when every axial DOF is held: then only the x, y
    components of the Cartesian block reach the (rho, theta) unknowns.

    K_ai,bj = sum_q w sum_IK G_aI G_bK A_IK,ij with A_IK = sum_JL Dt_IJKL g_J g_L^T + S_IK 1 (g_J the
    columns of F), then T_a^T K_ab T_b with T = dx/dq. The force-curvature term f . d2x/dq2 is nodal
    and added by the caller.
    """
    for c in range(len(colour_start) - 1):
        lo, n = colour_start[c], colour_start[c + 1] - colour_start[c]
        for t in prange(n_threads):
            K = np.zeros((4, 4, 3, 3))
            A = np.zeros((3, 3, 3))  # A_11, A_22, A_12 (A_21 = A_12^T)
            T = np.zeros((4, 3, 3))
            for idx in range(lo + n * t // n_threads, lo + n * (t + 1) // n_threads):
                if n_cart == 2:  # a literal, so that the inlined loops are unrolled
                    _membrane_element(order[idx], F, G, weight, S, D, q, cells, dofs, indptr, indices, data, forces,
                                      2, K, A, T)
                else:
                    _membrane_element(order[idx], F, G, weight, S, D, q, cells, dofs, indptr, indices, data, forces,
                                      3, K, A, T)
