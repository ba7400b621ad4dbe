"""Frictionless augmented-Lagrangian contact between the fabric's nodes and a deformable skin.

The skin is a C1 surface through the tissue's skin nodes (`SkinSurface`): uniform Catmull-Rom cubics
(they interpolate the nodes; their tangents are the neighbours' central differences) round the section,
periodic, and along the leg (3-D: bicubic patches of 4 x 4 nodes, a row beyond the tissue's end
extrapolated linearly), or the section's closed curve in plane strain (extruded along the leg: the node's
height plays no part). A faceted skin would leave the fabric
straight over each facet, carrying no pressure there and no radial stiffness, and the pressure
concentrated on its edges; the Catmull-Rom skin puts the undeformed section's nodes on the leg's surface
and is within 1e-5 of its girth at 64 nodes round an ellipse of aspect 1.3 (the error falls as h^4).

As on the rigid legs the gap is radial: along the horizontal ray from the leg's axis through the fabric
node p, from the skin point S(u) on that ray to p,

    g = rho - p_xy . S_xy / rho,  with c(u) = (p_x S_y - p_y S_x, S_z - p_z) = 0 fixing u = (s, t),

rho = |p_xy|, S = sum_a W_a(u) X_a over the patch's control nodes X_a. Its gradient and Hessian in
(p, X) come in closed form through the implicit u(p, X): with L = g + mu . c and mu such that
L_u = 0, grad = L_q and Hess = L_qq + L_qu u_q + u_q^T L_uq + u_q^T L_uu u_q, u_q = -c_u^-1 c_q. The
energy per node is contact.py's (ramp(lam - eps g) with its rounding), so the coupled tangent is
symmetric; the normal force is t |grad_p g|.

Per fabric node these are a few thousand products on a 51 x 51 block (3-D), compiled (numba) one node at
a time; the tangent is added a skin patch per thread, the skin-skin entries summed per patch first.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit, prange

from .contact import ramp
from .errors import InvalidTrial
from .kernels import csr_slot, csr_pattern

HORIZONTAL = np.diag([1.0, 1.0, 0.0])
LOCATE_ROUNDS = 6  # patch shifts while a node's parameter leaves its patch
LOCATE_NEWTON = 30  # Newton iterations on c(u) = 0 per round
LOCATE_TOL = 1e-13  # on the parameter change


# --- compiled: one fabric node's ray point, gap, gradient and Hessian (module doc) ---------------------------
@njit(cache=True, inline="always")
def _catmull_rom_at(s, B, dB, d2B):
    """catmull_rom's weights at one s, written into B, dB, d2B (4,)."""
    s2, s3 = s * s, s * s * s
    B[0], B[1], B[2], B[3] = 0.5 * (-s3 + 2 * s2 - s), 0.5 * (3 * s3 - 5 * s2 + 2), 0.5 * (-3 * s3 + 4 * s2 + s), 0.5 * (s3 - s2)
    dB[0], dB[1], dB[2], dB[3] = 0.5 * (-3 * s2 + 4 * s - 1), 0.5 * (9 * s2 - 10 * s), 0.5 * (-9 * s2 + 8 * s + 1), 0.5 * (3 * s2 - 2 * s)
    d2B[0], d2B[1], d2B[2], d2B[3] = 0.5 * (-6 * s + 4), 0.5 * (18 * s - 10), 0.5 * (-18 * s + 8), 0.5 * (6 * s - 2)


@njit(cache=True, inline="always")
def _fold_ghost_row(B, low, high):
    """A missing end row (k-1 where `low`, k+2 where `high`) as the linear extrapolation of its two neighbours
    (X_(k-1) = 2 X_k - X_(k+1)): its weight moves onto the rows that exist."""
    if low:
        B[1] += 2.0 * B[0]
        B[2] -= B[0]
        B[0] = 0.0
    if high:
        B[1] -= B[3]
        B[2] += 2.0 * B[3]
        B[3] = 0.0


@njit(cache=True)
def _surface(X, u, low, high, W, W_u, W_uu, S, S_u, S_uu):
    """Into W (c,), W_u (c, d), W_uu (c, d, d): the weights of the patch's control nodes X (c, 3) at u (d,),
    Catmull-Rom round (d = 1) or bicubic rows x round (d = 2, row by row, ghost rows folded); into S (3,),
    S_u (d, 3), S_uu (d, d, 3): the patch's point and its derivatives."""
    d = len(u)
    B, dB, d2B = np.empty(4), np.empty(4), np.empty(4)
    _catmull_rom_at(u[0], B, dB, d2B)
    if d == 1:
        W[:], W_u[:, 0], W_uu[:, 0, 0] = B, dB, d2B
    else:
        C, dC, d2C = np.empty(4), np.empty(4), np.empty(4)
        _catmull_rom_at(u[1], C, dC, d2C)
        _fold_ghost_row(C, low, high)
        _fold_ghost_row(dC, low, high)
        _fold_ghost_row(d2C, low, high)
        for r in range(4):
            for a in range(4):
                i = 4 * r + a
                W[i] = C[r] * B[a]
                W_u[i, 0], W_u[i, 1] = C[r] * dB[a], dC[r] * B[a]
                W_uu[i, 0, 0], W_uu[i, 1, 1] = C[r] * d2B[a], d2C[r] * B[a]
                W_uu[i, 0, 1] = W_uu[i, 1, 0] = dC[r] * dB[a]
    S[:], S_u[:], S_uu[:] = 0.0, 0.0, 0.0
    for a in range(X.shape[0]):
        for i in range(3):
            S[i] += W[a] * X[a, i]
            for k in range(d):
                S_u[k, i] += W_u[a, k] * X[a, i]
                for m in range(d):
                    S_uu[k, m, i] += W_uu[a, k, m] * X[a, i]


@njit(cache=True, inline="always")
def _constraint(p, S, S_u, c, c_u):
    """c (d,) and c_u (d, d) of the ray condition at the patch point S, S_u."""
    d = len(c)
    c[0] = p[0] * S[1] - p[1] * S[0]
    for k in range(d):
        c_u[0, k] = p[0] * S_u[k, 1] - p[1] * S_u[k, 0]
    if d == 2:
        c[1] = S[2] - p[2]
        c_u[1, 0], c_u[1, 1] = S_u[0, 2], S_u[1, 2]


@njit(cache=True, inline="always")
def _solve_small(A, b, out, transpose):
    """out = A^-1 b (A^-T b where `transpose`) for d = 1, 2 (out NaN where A is singular)."""
    if len(b) == 1:
        out[0] = b[0] / A[0, 0] if A[0, 0] != 0.0 else np.nan
        return
    a01, a10 = (A[1, 0], A[0, 1]) if transpose else (A[0, 1], A[1, 0])
    det = A[0, 0] * A[1, 1] - a01 * a10
    if det == 0.0:
        out[:] = np.nan
        return
    out[0] = (A[1, 1] * b[0] - a01 * b[1]) / det
    out[1] = (A[0, 0] * b[1] - a10 * b[0]) / det


@njit(cache=True)
def _ray_parameters(p, X, u, low, high):
    """Newton on c(u) = 0 from u (in place, steps clipped to half a patch); u NaN where it does not converge."""
    d, c = len(u), X.shape[0]
    W, W_u, W_uu = np.empty(c), np.empty((c, d)), np.empty((c, d, d))
    S, S_u, S_uu = np.empty(3), np.empty((d, 3)), np.empty((d, d, 3))
    cv, c_u, du = np.empty(d), np.empty((d, d)), np.empty(d)
    for _ in range(LOCATE_NEWTON):
        _surface(X, u, low, high, W, W_u, W_uu, S, S_u, S_uu)
        _constraint(p, S, S_u, cv, c_u)
        _solve_small(c_u, cv, du, False)
        done = True
        for k in range(d):
            step = min(0.5, max(-0.5, -du[k])) if np.isfinite(du[k]) else 0.0
            u[k] += step
            done = done and abs(step) <= LOCATE_TOL
        if done:
            return
    _surface(X, u, low, high, W, W_u, W_uu, S, S_u, S_uu)
    _constraint(p, S, S_u, cv, c_u)
    size = max(1.0, abs(p[0]), abs(p[1]), abs(p[2]))
    for k in range(d):
        if not abs(cv[k]) <= 1e-9 * size:
            u[:] = np.nan


@njit(cache=True)
def _gap_at(p, X, u, low, high, grad, H):
    """The radial gap of p (3,) from the patch X (c, 3) at its ray parameters u (d,); into grad (n,), n = 3 + 3c,
    its gradient in (p, X_1 .. X_c), and into H (n, n) its Hessian unless H is empty (module doc)."""
    d, nc = len(u), X.shape[0]
    n = 3 + 3 * nc
    W, W_u, W_uu = np.empty(nc), np.empty((nc, d)), np.empty((nc, d, d))
    S, S_u, S_uu = np.empty(3), np.empty((d, 3)), np.empty((d, d, 3))
    c, c_u = np.empty(d), np.empty((d, d))
    _surface(X, u, low, high, W, W_u, W_uu, S, S_u, S_uu)
    _constraint(p, S, S_u, c, c_u)
    ph = np.array([p[0], p[1], 0.0])
    Sh = np.array([S[0], S[1], 0.0])
    rho = np.sqrt(p[0] * p[0] + p[1] * p[1])
    e = ph / rho
    pS = ph[0] * S[0] + ph[1] * S[1]
    Jp = np.array([-p[1], p[0], 0.0])  # dc1/dS
    g_q, c_q = np.zeros(n), np.zeros((d, n))
    g_q[:3] = e - Sh / rho + (pS / rho**3) * ph
    c_q[0, 0], c_q[0, 1] = S[1], -S[0]
    for a in range(nc):
        for i in range(3):
            g_q[3 + 3 * a + i] = -W[a] * e[i]
            c_q[0, 3 + 3 * a + i] = W[a] * Jp[i]
        if d == 2:
            c_q[1, 3 + 3 * a + 2] = W[a]
    if d == 2:
        c_q[1, 2] = -1.0
    g_u = np.empty(d)
    for k in range(d):
        g_u[k] = -(ph[0] * S_u[k, 0] + ph[1] * S_u[k, 1]) / rho
    mu = np.empty(d)
    _solve_small(c_u, -g_u, mu, True)  # L_u = g_u + c_u^T mu = 0
    for j in range(n):
        grad[j] = g_q[j]
        for k in range(d):
            grad[j] += mu[k] * c_q[k, j]
    g = rho - pS / rho
    if H.shape[0] == 0:
        return g
    # u_q = -c_u^-1 c_q (d, n); L_qu (n, d); L_uu (d, d); H = L_qq + L_qu u_q + (L_qu u_q)^T + u_q^T L_uu u_q
    u_q = np.empty((d, n))
    col, out = np.empty(d), np.empty(d)
    for j in range(n):
        for k in range(d):
            col[k] = -c_q[k, j]
        _solve_small(c_u, col, out, False)
        u_q[:, j] = out
    L_qu = np.zeros((n, d))
    for k in range(d):
        pSu = ph[0] * S_u[k, 0] + ph[1] * S_u[k, 1]
        L_qu[0, k] = -(S_u[k, 0] / rho - pSu / rho**3 * ph[0]) + mu[0] * S_u[k, 1]
        L_qu[1, k] = -(S_u[k, 1] / rho - pSu / rho**3 * ph[1]) - mu[0] * S_u[k, 0]
        for a in range(nc):
            for i in range(3):
                L_qu[3 + 3 * a + i, k] = W_u[a, k] * (mu[0] * Jp[i] - e[i])
            if d == 2:
                L_qu[3 + 3 * a + 2, k] += mu[1] * W_u[a, k]
    L_uu = np.empty((d, d))
    for k in range(d):
        for m in range(d):
            L_uu[k, m] = (-(ph[0] * S_uu[k, m, 0] + ph[1] * S_uu[k, m, 1]) / rho
                          + mu[0] * (p[0] * S_uu[k, m, 1] - p[1] * S_uu[k, m, 0]))
            if d == 2:
                L_uu[k, m] += mu[1] * S_uu[k, m, 2]
    V = np.zeros((d, n))  # L_uu u_q
    for k in range(d):
        for m in range(d):
            for j in range(n):
                V[k, j] += L_uu[k, m] * u_q[m, j]
    for r in range(n):
        for s in range(r, n):
            v = 0.0
            for k in range(d):
                v += L_qu[r, k] * u_q[k, s] + L_qu[s, k] * u_q[k, r] + u_q[k, r] * V[k, s]
            H[r, s] = H[s, r] = v
    # L_qq: g's (p, p) and (p, X) blocks, c1's (p, X) block
    r3 = rho**3
    for i in range(3):
        for j in range(3):
            horizontal = 1.0 if (i == j and i < 2) else 0.0
            I_h = horizontal - e[i] * e[j]
            f_pp = (-(Sh[i] * ph[j] + ph[i] * Sh[j]) / r3 - pS / r3 * horizontal
                    + 3 * pS / rho**5 * ph[i] * ph[j])
            H[i, j] += I_h / rho - f_pp
            J = 1.0 if (i == 0 and j == 1) else (-1.0 if (i == 1 and j == 0) else 0.0)  # d2c1/dp_i dS_j
            for a in range(nc):
                v = W[a] * (-I_h / rho + mu[0] * J)
                H[i, 3 + 3 * a + j] += v
                H[3 + 3 * a + j, i] += v
    return g


@njit(cache=True, parallel=True)
def _gaps(p, X, u, low, high, hessian):
    """radial_gap over m points (rows of p, X, u, low, high) in parallel; u updated in place."""
    m, nc = X.shape[0], X.shape[1]
    n = 3 + 3 * nc
    g, grad = np.empty(m), np.empty((m, n))
    H = np.empty((m, n, n) if hessian else (m, 0, 0))
    for a in prange(m):
        _ray_parameters(p[a], X[a], u[a], low[a], high[a])
        if np.isfinite(u[a, 0]):
            g[a] = _gap_at(p[a], X[a], u[a], low[a], high[a], grad[a], H[a])
        else:
            g[a], grad[a] = np.nan, np.nan
    return g, grad, H


@njit(cache=True, parallel=True)
def _ray_parameters_all(p, X, u, low, high):
    for a in prange(len(p)):
        _ray_parameters(p[a], X[a], u[a], low[a], high[a])


@njit(cache=True)
def _catmull_rom_all(s, B, dB, d2B):
    for i in range(len(s)):
        _catmull_rom_at(s[i], B[i], dB[i], d2B[i])


@njit(cache=True, parallel=True)
def _add_tangent(p, X, u, low, high, stiffness, t, T, rows, order, patch_start, indptr, indices, data):
    """data += stiffness G G^T - t H of every fabric node (G, H: its gap's gradient and Hessian in (p, X) at the
    converged parameters u) on the joint DOFs rows (m, 3 + 3c) (negative: held), the fabric node's rows and
    columns pulled back to its own unknowns by T (m, 3, 3) (K_qq = T^T K_xx T). The fabric nodes `order`ed by
    patch (patch q: order[patch_start[q]:patch_start[q + 1]]) are taken a patch per thread: a fabric node's
    rows, and the skin rows' entries in its columns, are its own; the skin-skin blocks are summed per patch
    and added after."""
    nc = X.shape[1]
    n, n_patches = 3 + 3 * nc, len(patch_start) - 1
    skin = np.zeros((n_patches, n - 3, n - 3))
    for q in prange(n_patches):
        G, H, K, row3 = np.empty(n), np.empty((n, n)), np.empty((n, n)), np.empty(3)
        for i in range(patch_start[q], patch_start[q + 1]):
            a = order[i]
            _gap_at(p[a], X[a], u[a], low[a], high[a], G, H)
            for r in range(n):
                for s in range(n):
                    K[r, s] = stiffness[a] * G[r] * G[s] - t[a] * H[r, s]
            for s in range(n):  # rows: K[:3] <- T^T K[:3]
                for k in range(3):
                    row3[k] = T[a, 0, k] * K[0, s] + T[a, 1, k] * K[1, s] + T[a, 2, k] * K[2, s]
                K[:3, s] = row3
            for r in range(n):  # columns: K[:, :3] <- K[:, :3] T
                for k in range(3):
                    row3[k] = K[r, 0] * T[a, 0, k] + K[r, 1] * T[a, 1, k] + K[r, 2] * T[a, 2, k]
                K[r, :3] = row3
            for r in range(n):
                row = rows[a, r]
                if row < 0:
                    continue
                for s in range(n):
                    col = rows[a, s]
                    if col < 0:
                        continue
                    if r < 3 or s < 3:
                        data[csr_slot(indptr, indices, row, col)] += K[r, s]
                    else:
                        skin[q, r - 3, s - 3] += K[r, s]
    for q in range(n_patches):
        a = order[patch_start[q]]
        for r in range(3, n):
            row = rows[a, r]
            if row < 0:
                continue
            for s in range(3, n):
                col = rows[a, s]
                if col >= 0:
                    data[csr_slot(indptr, indices, row, col)] += skin[q, r - 3, s - 3]


def patch_groups(nodes):
    """(order, start): the fabric nodes sorted by the skin patch they touch (patch q: order[start[q]:start[q +
    1]]), from each one's patch nodes (m, c); a patch is named by its own corner node (j, k), the second of
    its four round (c = 4) or the sixth of its sixteen (row k, node j: c = 16)."""
    key = nodes[:, 1 if nodes.shape[1] == 4 else 5]
    order = np.argsort(key, kind="stable")
    start = np.flatnonzero(np.diff(key[order])) + 1
    return order, np.concatenate([[0], start, [len(key)]])


def catmull_rom(s):
    """Uniform Catmull-Rom weights of the four control points (j-1 .. j+2) at s in [0, 1] and their first
    and second derivatives in s: three (m, 4) arrays."""
    s = np.atleast_1d(np.asarray(s, float))
    B, dB, d2B = np.empty((len(s), 4)), np.empty((len(s), 4)), np.empty((len(s), 4))
    _catmull_rom_all(s, B, dB, d2B)
    return B, dB, d2B


def _ends(ends, m):
    return tuple(np.zeros(m, bool) if e is None else np.ascontiguousarray(e, bool) for e in ends)


def solve_parameters(p, X, u, ends=(None, None)):
    """The patch parameters u (m, d) where the horizontal ray through p (m, 3) meets the patches with control
    nodes X (m, c, 3) (c(u) = 0), by Newton from u; NaN where it does not converge."""
    u = np.array(u, float)
    _ray_parameters_all(np.ascontiguousarray(p, float), np.ascontiguousarray(X, float), u, *_ends(ends, len(p)))
    return u


def radial_gap(p, X, u, ends=(None, None), *, hessian=True):
    """(g (m,), gradient (m, n), Hessian (m, n, n) or None, parameters u (m, d)) of the radial gap (module
    doc) of the points p (m, 3) from the patches with control nodes X (m, c, 3), n = 3 + 3c, in the
    variables (p, X_1, ..., X_c); u (m, d) starts the search for the ray's point (d = 1: plane strain, the
    heights play no part); ends: the patches at the bottom / top row (low, high) (m,) (ghost rows there)."""
    u = np.array(u, float)
    g, grad, H = _gaps(np.ascontiguousarray(p, float), np.ascontiguousarray(X, float), u, *_ends(ends, len(p)),
                       hessian)
    return g, grad, (H if hessian else None), u


class SkinSurface:
    """The tissue's skin as the C1 surface of the module doc: `rings` (n_rows, n_around) are the skin's node
    ids row by row along the leg (one row in plane strain), counter-clockwise round it."""

    def __init__(self, rings, plane_strain):
        self.rings = np.asarray(rings, int)
        self.plane_strain = bool(plane_strain)

    def patch(self, j, k):
        """(the control nodes (m, 4 or 16), patch_weights' ends) of the patches from node j round (to j + 1)
        at row k (to k + 1): nodes j-1 .. j+2 round, of rows k-1 .. k+2 in 3-D (an end row repeated where
        the row beyond is missing; its weight is then 0)."""
        n_z, n_t = self.rings.shape
        around = (j[:, None] + np.arange(-1, 3)) % n_t
        if self.plane_strain:
            return self.rings[k[:, None], around], (None, None)
        rows = np.clip(k[:, None] + np.arange(-1, 3), 0, n_z - 1)
        nodes = self.rings[rows[:, :, None], around[:, None, :]].reshape(len(j), 16)
        return nodes, (k == 0, k == n_z - 2)

    def _start(self, p, y):
        """Each point's patch (j, k) and starting parameters from the skin nodes' angles about the axis and
        the rows' mean heights."""
        n_z, n_t = self.rings.shape
        if self.plane_strain:
            k, t = np.zeros(len(p), int), None
        else:
            z_rows = y[self.rings, 2].mean(axis=1)
            k = np.clip(np.searchsorted(z_rows, p[:, 2]) - 1, 0, n_z - 2)
            t = (p[:, 2] - z_rows[k]) / (z_rows[k + 1] - z_rows[k])
        angle = np.arctan2(y[self.rings, 1], y[self.rings, 0])  # (n_z, n_t)
        start = angle[:, :1]
        around = np.mod(angle - start, 2 * np.pi)  # increasing from 0 round each row
        mine = np.mod(np.arctan2(p[:, 1], p[:, 0]) - start[k, 0], 2 * np.pi)
        key = around + 2 * np.pi * np.arange(n_z)[:, None]  # one sorted array over all rows
        j = np.clip(np.searchsorted(key.ravel(), mine + 2 * np.pi * k, side="right") - 1 - k * n_t, 0, n_t - 1)
        nxt = np.where(j + 1 < n_t, around[k, (j + 1) % n_t], 2 * np.pi)
        s = (mine - around[k, j]) / (nxt - around[k, j])
        return j, k, (s[:, None] if t is None else np.column_stack([s, t]))

    def locate(self, p, y):
        """(the patch nodes (m, c), parameters u (m, d), patch_weights' ends) where the horizontal ray from the
        axis through each point p (m, 3) meets the skin with nodes at y (n, 3) mm: Newton on c(u) = 0 in the
        starting patch, moved to the neighbouring patch while the parameter leaves [0, 1]."""
        j, k, u = self._start(p, y)
        n_z = self.rings.shape[0]
        q, Y = (p @ HORIZONTAL, y @ HORIZONTAL) if self.plane_strain else (p, y)
        for _ in range(LOCATE_ROUNDS):
            nodes, ends = self.patch(j, k)
            u = solve_parameters(q, Y[nodes], u, ends)
            if not np.all(np.isfinite(u)):
                raise FloatingPointError("a fabric node's ray misses the skin")
            shift_j = np.floor(u[:, 0]).astype(int)
            shift_j = np.where((u[:, 0] >= 1.0) & (u[:, 0] < 1.0 + 1e-12), 0, shift_j)  # s = 1: its own patch's end
            shift_k = np.zeros(len(p), int)
            if not self.plane_strain:
                shift_k = np.clip(np.floor(u[:, 1]).astype(int), -k, n_z - 2 - k)
                shift_k = np.where((u[:, 1] >= 1.0) & (u[:, 1] < 1.0 + 1e-12), 0, shift_k)
            if not (np.any(shift_j) or np.any(shift_k)):
                break
            j, k = (j + shift_j) % self.rings.shape[1], k + shift_k
            u = u - np.column_stack([shift_j, shift_k])[:, : u.shape[1]]
        else:  # still leaving after the rounds (a node on a patch border both sides pass on): the last patch's
            nodes, ends = self.patch(j, k)  # cubic a hair past its end is as smooth there
            u = solve_parameters(q, Y[nodes], u, ends)
        return nodes, u, ends


@dataclass
class SkinContact:
    """Augmented-Lagrangian contact of fabric nodes with the tissue's skin (a SkinSurface): multipliers (N),
    penalties (N/mm) and the rounding half-width (N) per fabric node, the gap offset (mm) of the fabric's
    contact surface."""

    skin: SkinSurface
    multiplier_n: np.ndarray
    penalty_n_per_mm: np.ndarray
    offset_mm: float = 0.0
    smoothing_n: float = 0.0

    def _gap(self, x, y):
        """(g - offset, gradient, each fabric node's patch: its tissue nodes (m, c), parameters, ends)."""
        nodes, u, ends = self.skin.locate(x, y)
        g, grad, _, u = radial_gap(x, y[nodes], u, ends, hessian=False)
        return g - self.offset_mm, grad, (nodes, u, ends)

    def evaluate(self, x, y, *, tangent=True):
        """At fabric positions x (m, 3) and skin (tissue node) positions y (n, 3) mm: (energy N*mm, forces on the
        fabric nodes (m, 3), on the tissue nodes (n, 3), each fabric node's patch nodes (m, c), and
        add_tangent(data, indptr, indices, rows, T, groups) or None: it adds the coupled tangent into a CSR
        matrix's data on the joint DOFs rows (m, 3 + 3c) of each fabric node and its patch's nodes (negative:
        held), the fabric node's pulled back to its own unknowns by T (m, 3, 3); groups: patch_groups(nodes)).
        Forces are dPi/dx (residual convention)."""
        g, grad, (nodes, u, ends) = self._gap(x, y)
        t, dt, T = self._ramp(g)
        energy = float(np.sum((T - 0.5 * self.multiplier_n**2) / self.penalty_n_per_mm))
        local = -t[:, None] * grad
        f_skin = np.bincount((3 * nodes[:, :, None] + np.arange(3)).ravel(), local[:, 3:].ravel(),
                             minlength=3 * len(y)).reshape(-1, 3)
        stiffness = dt * self.penalty_n_per_mm

        def add_tangent(data, indptr, indices, rows, T_pullback, groups):
            _add_tangent(np.ascontiguousarray(x, float), y[nodes], u, *_ends(ends, len(x)), stiffness, t,
                         np.ascontiguousarray(T_pullback, float), rows, *groups, indptr, indices, data)

        return energy, local[:, :3], f_skin, nodes, (add_tangent if tangent else None)

    def _ramp(self, g):
        u = self.multiplier_n - self.penalty_n_per_mm * g
        if self.smoothing_n > 0:
            return ramp(u, self.smoothing_n)
        t = np.maximum(u, 0.0)
        return t, (u > 0).astype(float), 0.5 * t * t

    def gaps_mm(self, x, y):
        """Each fabric node's radial gap (mm) to the skin."""
        return self._gap(x, y)[0]

    def normal_force_n(self, x, y):
        """Normal contact force t_a |grad_p g_a| (N) of every fabric node."""
        g, grad, _ = self._gap(x, y)
        return self._ramp(g)[0] * np.linalg.norm(grad[:, :3], axis=1)

    def update_multipliers(self, x, y):
        """Uzawa: multiplier <- ramp(multiplier - eps g)."""
        self.multiplier_n = self._ramp(self.gaps_mm(x, y))[0]

    def gap_error_mm(self, x, y):
        """Largest penetration, or open gap where the full (unrounded) force acts (mm)."""
        g = self.gaps_mm(x, y)
        active = self.multiplier_n - self.penalty_n_per_mm * g >= self.smoothing_n
        open_gap = float(g[active].max()) if np.any(active) else 0.0
        return max(0.0, -float(g.min()), open_gap)

    def penetration_mm(self, x, y):
        return float(max(0.0, -self.gaps_mm(x, y).min()))


class ContactPattern:
    """The CSR pattern of the skin contact's tangent over the joint free DOFs, and the fabric nodes grouped by
    skin patch, rebuilt only when a fabric node changes patch (they are then the same across Newton
    iterations and stiffness steps). A fabric node couples its own rows to its patch's skin rows; the skin
    rows couple among themselves once per patch."""

    def __init__(self, n):
        self.n, self._nodes, self._pattern, self.groups = n, None, None, None

    def get(self, nodes, rows):
        """(indptr, indices) for the fabric nodes' patch nodes (m, c) and joint rows (m, 3 + 3c)."""
        if self._nodes is None or not np.array_equal(nodes, self._nodes):
            self.groups = patch_groups(nodes)
            first = self.groups[0][self.groups[1][:-1]]  # a fabric node of each patch
            self._nodes = nodes.copy()
            self._pattern = csr_pattern(self.n, [rows[:, :3], rows[first, 3:]], cross=[(rows[:, :3], rows[:, 3:])])
        return self._pattern


class SkinContactItem:
    """The skin contact (a SkinContact) as an item of the System over the fabric's and the tissue's
    unknowns; `pattern` (a ContactPattern of the joint size) is kept across steps."""

    unknowns = ("fabric", "tissue")

    def __init__(self, contact, pattern):
        self.contact, self.pattern = contact, pattern

    def assemble(self, state, out):
        system = out.system
        m, body = system.model, system.tissue
        try:
            energy, f_fabric, f_skin, nodes, add_tangent = self.contact.evaluate(state.x, state.tissue_positions_mm,
                                                                                  tangent=out.tangent)
        except FloatingPointError:  # a trial that folds the skin so that a fabric node's ray misses it
            raise InvalidTrial("a fabric node's ray misses the skin") from None
        out.add_energy(energy)
        out.add_cartesian_force(f_fabric, external=True)
        out.add_tissue_force(f_skin, external=True)
        if out.tangent:
            n_fabric = system.n_fabric
            tissue_rows = body.free_index[3 * nodes[:, :, None] + np.arange(3)].reshape(len(state.q), -1)
            rows = np.concatenate([m.free_index.reshape(-1, 3), np.where(tissue_rows >= 0, tissue_rows + n_fabric, -1)],
                                  axis=1)
            indptr, indices = self.pattern.get(nodes, rows)
            data = np.zeros(len(indices))
            add_tangent(data, indptr, indices, rows, state.jacobian, self.pattern.groups)
            out.add_coupling(sp.csr_matrix((data, indices, indptr), shape=(system.n, system.n)))

    def update(self, state):
        self.contact.update_multipliers(state.x, state.tissue_positions_mm)

    def constraint_error_mm(self, state):
        return self.contact.gap_error_mm(state.x, state.tissue_positions_mm)
