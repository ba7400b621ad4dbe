"""Fill-reducing ordering for the direct block solves: geometric nested dissection.

The tangent's blocks live on the tube's surface, a 2-D mesh. Nested dissection numbers each
separator after the two halves it splits, which bounds the fill of a 2-D mesh to O(n log n) and the
factorisation to O(n^1.5); SuperLU's minimum-degree orderings fill more, and the gap grows with n
(README: measured).
"""

import numpy as np
import scipy.sparse as sp

LEAF_SIZE = 64  # parts this small are not split further


def nested_dissection(pattern, points):
    """Elimination order (a permutation) of the unknowns of the symmetric sparse `pattern` (n x n),
    unknown i sitting at the 2-D point points[i]: each part is split at the median of its longer
    extent, and its separator (the nodes of one half with a neighbour in the other) is numbered
    after both halves. Works on periodic meshes too: both cuts of a ring are found as neighbours."""
    A = sp.csr_matrix(pattern)
    n = A.shape[0]
    indptr, indices = A.indptr, A.indices
    points = np.asarray(points, float)
    mark = np.full(n, -1, np.int64)
    order, stack, token = [], [(np.arange(n), True)], 0
    while stack:
        part, split = stack.pop()
        if not split or len(part) <= LEAF_SIZE:
            order.append(part)
            continue
        extent = np.ptp(points[part], axis=0)
        c = points[part, int(np.argmax(extent))]
        median = np.median(c)
        upper = c > median
        if upper.all() or not upper.any():
            upper = c >= median
        if upper.all() or not upper.any():  # all on one point: nothing to split
            order.append(part)
            continue
        token += 1
        mark[part[upper]] = token
        lower = part[~upper]
        counts = indptr[lower + 1] - indptr[lower]
        owner = np.repeat(np.arange(len(lower)), counts)
        offset = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        neighbour = indices[np.repeat(indptr[lower], counts) + offset]
        on_cut = np.bincount(owner, weights=mark[neighbour] == token, minlength=len(lower)) > 0
        # post-order: lower half, upper half, then the separator
        stack += [(lower[on_cut], False), (part[upper], True), (lower[~on_cut], True)]
    return np.concatenate(order)
