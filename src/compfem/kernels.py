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

from .materials.membrane_kernels import invariants, law_derivatives, stress_tangent

#: row sums may be reordered into vectorised partial sums (twice as fast); NaN and infinity keep their meaning
ROW_SUMS = {"reassoc", "contract"}


@njit(cache=True, inline="always")
def csr_slot(indptr, indices, row, col):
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
                    data[csr_slot(indptr, indices, row, col)] += blocks[e, r, c]


@njit(cache=True, inline="always")
def _jacobian(q, node, T):
    """T = dx/dq = [[c, -rho s, 0], [s, rho c, 0], [0, 0, 1]] of one node, written into T (3, 3)."""
    c, s, r = np.cos(q[node, 1]), np.sin(q[node, 1]), q[node, 0]
    T[0, 0], T[0, 1], T[1, 0], T[1, 1] = c, -r * s, s, r * c
    T[2, 2] = 1.0


@njit(cache=True, inline="always")
def _thread_share(order, colour_start, c, t, n_threads):
    """Thread t's share of colour c's items (order[colour_start[c]:colour_start[c + 1]])."""
    lo, n = colour_start[c], colour_start[c + 1] - colour_start[c]
    return order[lo + n * t // n_threads:lo + n * (t + 1) // n_threads]


@njit(cache=True, inline="always")
def _add_pulled_back_pair(data, indptr, indices, dofs, e, a, b, T, block, scale, n_cart, mirror):
    """data += scale T_a^T block T_b at the free DOFs (dofs[e], 3 per node) of the local nodes a, b, and
    its transpose at (b, a) with mirror; only the first n_cart Cartesian components of block are used."""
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
                    v += T[a, i, k] * block[i, j] * T[b, j, l]
            data[csr_slot(indptr, indices, row, col)] += scale * v
            if mirror:
                data[csr_slot(indptr, indices, col, row)] += scale * v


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
                        data[csr_slot(indptr, indices, row, col)] += v


@njit(cache=True, parallel=True)
def add_connectors_pulled_back(data, indptr, indices, dofs, nodes, direction, axial, lateral, q, order, colour_start,
                               n_threads):
    """data += the tangents of axial connectors in the cylindrical unknowns: Kc = axial n n^T + lateral
    (1 - n n^T) (N/mm) between the two nodes of each, [[Kc, -Kc], [-Kc, Kc]] pulled back with the nodal
    Jacobians at q. nodes (m, 2), dofs (m, 6) as in add_blocks, direction n (m, 3) unit vectors; the
    connectors taken colour by colour (order, colour_start as in membrane_assembly)."""
    for c in range(len(colour_start) - 1):
        for t in prange(n_threads):
            _add_connectors(_thread_share(order, colour_start, c, t, n_threads), data, indptr, indices, dofs, nodes,
                            direction, axial, lateral, q)


@njit(cache=True)
def _add_connectors(connectors, data, indptr, indices, dofs, nodes, direction, axial, lateral, q):
    """add_connectors_pulled_back's work on the given connectors, in one thread."""
    T = np.zeros((2, 3, 3))
    Kc = np.empty((3, 3))
    for e in connectors:
        for i in range(3):
            for j in range(3):
                nn = direction[e, i] * direction[e, j]
                Kc[i, j] = axial[e] * nn + lateral[e] * ((1.0 if i == j else 0.0) - nn)
        for a in range(2):
            _jacobian(q, nodes[e, a], T[a])
        for a in range(2):
            for b in range(2):
                _add_pulled_back_pair(data, indptr, indices, dofs, e, a, b, T, Kc, 1.0 if a == b else -1.0, 3, False)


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
def _membrane_element(e, Fe, Ge, we, Se, De, q, cells, dofs, indptr, indices, data, forces, n_cart, K, A, T):
    """Element e of a membrane assembly: its nodal forces into `forces` and (data not empty) its tangent
    into `data`, from its deformation gradient Fe (3, n_qp, 2), shape gradients Ge (n_qp, 4, 2), weights
    we (n_qp,), stress Se (3, n_qp) and tangent De (6, n_qp) (membrane_kernels.stress_tangent's layout);
    scratch arrays K (4, 4, 3, 3), A (3, 3, 3), T (4, 3, 3)."""
    n_qp = we.shape[0]
    tangent = data.shape[0] > 0
    K[:] = 0.0
    for p in range(n_qp):
        w = we[p]
        s0, s1, s2 = w * Se[0, p], w * Se[1, p], w * Se[2, p]
        for i in range(3):  # forces f_ai = sum_I G_aI P_iI with P = F S
            g1i, g2i = Fe[i, p, 0], Fe[i, p, 1]
            P1, P2 = g1i * s0 + g2i * s2, g1i * s2 + g2i * s1
            for a in range(4):
                forces[cells[e, a], i] += Ge[p, a, 0] * P1 + Ge[p, a, 1] * P2
        if not tangent:
            continue
        d00, d11, d22 = w * De[0, p], w * De[1, p], w * De[2, p]
        d01, d02, d12 = w * De[3, p], w * De[4, p], w * De[5, p]
        for i in range(n_cart):
            g1i, g2i = Fe[i, p, 0], Fe[i, p, 1]
            for j in range(n_cart):
                g1j, g2j = Fe[j, p, 0], Fe[j, p, 1]
                p11, p22, p12, p21 = g1i * g1j, g2i * g2j, g1i * g2j, g2i * g1j
                A[0, i, j] = d00 * p11 + d02 * (p12 + p21) + d22 * p22
                A[1, i, j] = d11 * p22 + d12 * (p12 + p21) + d22 * p11
                A[2, i, j] = d01 * p12 + d02 * p11 + d12 * p22 + d22 * p21
            A[0, i, i] += s0
            A[1, i, i] += s1
            A[2, i, i] += s2
        for a in range(4):
            Ga1, Ga2 = Ge[p, a, 0], Ge[p, a, 1]
            for b in range(a, 4):
                Gb1, Gb2 = Ge[p, b, 0], Ge[p, b, 1]
                c11, c22, c12, c21 = Ga1 * Gb1, Ga2 * Gb2, Ga1 * Gb2, Ga2 * Gb1
                for i in range(n_cart):
                    for j in range(n_cart):
                        K[a, b, i, j] += c11 * A[0, i, j] + c22 * A[1, i, j] + c12 * A[2, i, j] + c21 * A[2, j, i]
    if not tangent:
        return
    for a in range(4):  # pull back to (rho, theta, z)
        _jacobian(q, cells[e, a], T[a])
    for a in range(4):
        for b in range(a, 4):
            _add_pulled_back_pair(data, indptr, indices, dofs, e, a, b, T, K[a, b], 1.0, n_cart, b != a)


@njit(cache=True, inline="always")
def _membrane_point_states(e, x, Ge, cells, code, constants, Fe, Se, De, we):
    """Fe, Se, De of element e (as _membrane_element takes them) from the nodal positions x (n, 3) and
    the law `code` with its constants; returns the element's energy sum_q w W (N*mm)."""
    n_qp = we.shape[0]
    for i in range(3):
        for p in range(n_qp):
            for I in range(2):
                v = 0.0
                for a in range(4):
                    v += x[cells[e, a], i] * Ge[p, a, I]
                Fe[i, p, I] = v
    energy = 0.0
    for p in range(n_qp):
        c11 = Fe[0, p, 0] ** 2 + Fe[1, p, 0] ** 2 + Fe[2, p, 0] ** 2
        c22 = Fe[0, p, 1] ** 2 + Fe[1, p, 1] ** 2 + Fe[2, p, 1] ** 2
        c12 = Fe[0, p, 0] * Fe[0, p, 1] + Fe[1, p, 0] * Fe[1, p, 1] + Fe[2, p, 0] * Fe[2, p, 1]
        I1, J = invariants(c11, c22, c12)
        W, W1, WJ, W11, W1J, WJJ = law_derivatives(code, constants, I1, J)
        stress_tangent(c11, c22, c12, J, W1, WJ, W11, W1J, WJJ, Se, De, p)
        energy += we[p] * W
    return energy


@njit(cache=True)
def _membrane_elements(elements, x, q, G, weight, element_group, group_codes, group_constants, cells, dofs, indptr,
                       indices, data, forces, n_cart):
    """membrane_assembly's work on the given elements, in one thread (a function of its own: numba compiles
    the parallel loop's body around one call much faster than around the inlined element)."""
    n_qp = weight.shape[1]
    K = np.zeros((4, 4, 3, 3))
    A = np.zeros((3, 3, 3))  # A_11, A_22, A_12 (A_21 = A_12^T)
    T = np.zeros((4, 3, 3))
    Fe = np.empty((3, n_qp, 2))
    Se = np.empty((3, n_qp))
    De = np.empty((6 if data.shape[0] > 0 else 0, n_qp))
    energy = 0.0
    for e in elements:
        Ge = G[0] if G.shape[0] == 1 else G[e]
        g = element_group[e]
        energy += _membrane_point_states(e, x, Ge, cells, group_codes[g], group_constants[g], Fe, Se, De, weight[e])
        if n_cart == 2:  # a literal, so that the inlined loops are unrolled
            _membrane_element(e, Fe, Ge, weight[e], Se, De, q, cells, dofs, indptr, indices, data, forces, 2, K, A, T)
        else:
            _membrane_element(e, Fe, Ge, weight[e], Se, De, q, cells, dofs, indptr, indices, data, forces, 3, K, A, T)
    return energy


@njit(cache=True, parallel=True)
def membrane_assembly(x, q, G, weight, element_group, group_codes, group_constants, cells, dofs, indptr, indices,
                      data, forces, order, colour_start, n_cart, n_threads):
    """Membrane energy (N*mm); its Cartesian nodal forces added into `forces` (n_nodes, 3) and, unless
    `data` is empty, its tangent in the cylindrical unknowns added into `data`, with the membrane laws
    evaluated at the quadrature points on the way (membrane_kernels). x (n_nodes, 3) Cartesian and q
    cylindrical positions; G (e or 1, n_qp, 4, 2) shape gradients, weight (e, n_qp); element e's law is
    group_codes[g], group_constants[g] (4,) with g = element_group[e]; dofs (e, 12) free DOFs.
    The elements are taken colour by colour (order[colour_start[c]:colour_start[c + 1]]), each colour
    split among n_threads threads. n_cart = 2 when every axial DOF is held: then only the x, y
    components of the Cartesian block reach the (rho, theta) unknowns.

    K_ai,bj = sum_q w sum_IK G_aI G_bK A_IK,ij with A_IK = sum_JL Dt_IJKL g_J g_L^T + S_IK 1 (g_J the
    columns of F), then T_a^T K_ab T_b with T = dx/dq. The force-curvature term f . d2x/dq2 is nodal
    and added by the caller.
    """
    energy = np.zeros(n_threads)
    for c in range(len(colour_start) - 1):
        for t in prange(n_threads):
            energy[t] += _membrane_elements(_thread_share(order, colour_start, c, t, n_threads), x, q, G, weight,
                                            element_group, group_codes, group_constants, cells, dofs, indptr, indices,
                                            data, forces, n_cart)
    return energy.sum()


@njit(cache=True, parallel=True)
def membrane_from_states(F, G, weight, S, D, q, cells, dofs, indptr, indices, data, forces, order, colour_start,
                         n_cart, n_threads):
    """membrane_assembly for a law without compiled point functions: the states at the quadrature points
    given, F (e, 3, n_qp, 2), S (3, e, n_qp) and D (6, e, n_qp) (stress_tangent's layout) over the
    elements of `order` (local indices of a chunk: cells, dofs, weight and G cover the chunk)."""
    for c in range(len(colour_start) - 1):
        for t in prange(n_threads):
            _membrane_elements_from_states(_thread_share(order, colour_start, c, t, n_threads), F, G, weight, S, D, q,
                                           cells, dofs, indptr, indices, data, forces, n_cart)


@njit(cache=True)
def _membrane_elements_from_states(elements, F, G, weight, S, D, q, cells, dofs, indptr, indices, data, forces,
                                   n_cart):
    """membrane_from_states' work on the given elements, in one thread."""
    K = np.zeros((4, 4, 3, 3))
    A = np.zeros((3, 3, 3))
    T = np.zeros((4, 3, 3))
    for e in elements:
        Ge = G[0] if G.shape[0] == 1 else G[e]
        if n_cart == 2:
            _membrane_element(e, F[e], Ge, weight[e], S[:, e], D[:, e], q, cells, dofs, indptr, indices, data, forces,
                              2, K, A, T)
        else:
            _membrane_element(e, F[e], Ge, weight[e], S[:, e], D[:, e], q, cells, dofs, indptr, indices, data, forces,
                              3, K, A, T)


@njit(cache=True, parallel=True, fastmath=ROW_SUMS)
def csr_matvec(indptr, indices, data, x, out, n_threads):
    """out = A x for the CSR matrix (indptr, indices, data), its rows split among n_threads threads
    (each row summed by one thread, in vectorised partial sums: the result does not depend on the
    thread count)."""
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
