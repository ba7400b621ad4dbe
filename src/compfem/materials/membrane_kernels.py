"""The membrane laws at one quadrature point, compiled (numba): the only implementation of the built-in
laws' energy derivatives and of the stress and tangent built from them.

A law is a code (law_codes.HENCKY_CODE, ...) and four constants (`MembraneLaw.kernel_constants`); the
point functions take them so that one compiled assembly loop (kernels.membrane_assembly) serves every
zone of a stocking. The array wrappers below are what the numpy API (MembraneLaw.derivatives, evaluate)
calls. Units: C dimensionless, W in N/mm, S and D in N/mm.
"""

import math

import numpy as np
from numba import njit

from .law_codes import HENCKY_CODE, SVK_CODE
#: below this x - 1 the Hencky law's acosh(x)^2 is its series (the closed form loses digits at x -> 1)
_ACOSH_SERIES_BELOW = 1e-4
_NEO_HOOKEAN_NEWTON_STEPS = 50


@njit(cache=True, inline="always")
def _acosh_squared(x):
    """f(x) = acosh(x)^2 and its first two derivatives, accurate through x -> 1 (x >= 1)."""
    u = max(x - 1.0, 0.0)
    if u < _ACOSH_SERIES_BELOW:
        f = u * (2 + u * (-1 / 3 + u * (4 / 45 + u * (-1 / 35))))
        f1 = 2 + u * (-2 / 3 + u * (4 / 15 + u * (-4 / 35)))
        f2 = -2 / 3 + u * (8 / 15 + u * (-12 / 35 + u * 64 / 315))
        return f, f1, f2
    xl = 1.0 + u
    a = math.acosh(xl)
    s2 = xl * xl - 1.0
    f1 = 2 * a / math.sqrt(s2)
    return a * a, f1, (2 - xl * f1) / s2


@njit(cache=True, inline="always")
def _hencky(I1, J, K4, nu):
    """W = K/4 [(1 + nu) (ln J)^2 + (1 - nu) acosh(I1 / 2J)^2], K4 = K / 4."""
    L = math.log(J)
    x = I1 / (2 * J)
    f, f1, f2 = _acosh_squared(x)
    JJ = J * J
    W = K4 * ((1 + nu) * L * L + (1 - nu) * f)
    W1 = K4 * (1 - nu) * f1 / (2 * J)
    WJ = K4 * ((1 + nu) * 2 * L / J - (1 - nu) * f1 * x / J)
    W11 = K4 * (1 - nu) * f2 / (4 * JJ)
    W1J = -K4 * (1 - nu) * (x * f2 + f1) / (2 * JJ)
    WJJ = K4 * ((1 + nu) * 2 * (1 - L) / JJ + (1 - nu) * (f2 * x * x + 2 * f1 * x) / JJ)
    return W, W1, WJ, W11, W1J, WJJ


@njit(cache=True, inline="always")
def _svk(I1, J, lame_lambda, mu):
    """W = lambda/8 (I1 - 2)^2 + mu/4 (I1^2 - 2 J^2 - 2 I1 + 2) (thickness in the constants)."""
    W = lame_lambda / 8 * (I1 - 2) ** 2 + mu / 4 * (I1 * I1 - 2 * J * J - 2 * I1 + 2)
    return W, lame_lambda * (I1 - 2) / 4 + mu * (I1 - 1) / 2, -mu * J, lame_lambda / 4 + mu / 2, 0.0, -mu


@njit(cache=True, inline="always")
def neo_hookean_thickness_stretch(J, mu, lame_lambda, nu):
    """l3 solving mu (l3^2 - 1) + lambda ln(J l3) = 0 (Newton from the small-strain guess)."""
    l3 = J ** (-nu / (1 - nu))
    for _ in range(_NEO_HOOKEAN_NEWTON_STEPS):
        g = mu * (l3 * l3 - 1) + lame_lambda * math.log(J * l3)
        step = g / (2 * mu * l3 + lame_lambda / l3)
        l3 = max(l3 - step, 0.5 * l3)
        if abs(step) <= 1e-15 * l3:
            break
    return l3


@njit(cache=True, inline="always")
def _neo_hookean(I1, J, mu, lame_lambda, t0, nu):
    """W = t0 [mu/2 (I1 + l3^2 - 3) - mu ln(J l3) + lambda/2 ln(J l3)^2], l3 condensed (plane stress)."""
    l3 = neo_hookean_thickness_stretch(J, mu, lame_lambda, nu)
    L3 = math.log(J * l3)
    W = t0 * (mu / 2 * (I1 + l3 * l3 - 3) - mu * L3 + lame_lambda / 2 * L3 * L3)
    WJ = t0 * (lame_lambda * L3 - mu) / J
    dl3 = -(lame_lambda / J) / (2 * mu * l3 + lame_lambda / l3)
    WJJ = t0 * (lame_lambda * (1 / J + dl3 / l3) / J - (lame_lambda * L3 - mu) / (J * J))
    return W, t0 * mu / 2, WJ, 0.0, 0.0, WJJ


@njit(cache=True, inline="always")
def law_derivatives(code, p, I1, J):
    """(W, W_1, W_J, W_11, W_1J, W_JJ) of the law `code` with constants p (4,) at (I1, J); any other
    code than Hencky's and SVK's is the neo-Hookean law's."""
    if code == HENCKY_CODE:
        return _hencky(I1, J, p[0], p[1])
    if code == SVK_CODE:
        return _svk(I1, J, p[0], p[1])
    return _neo_hookean(I1, J, p[0], p[1], p[2], p[3])


@njit(cache=True, inline="always")
def invariants(c11, c22, c12):
    """(I1, J) of the in-plane C, J clipped away from 0."""
    return c11 + c22, math.sqrt(max(c11 * c22 - c12 * c12, 1e-300))


@njit(cache=True, inline="always")
def stress_tangent(c11, c22, c12, J, W1, WJ, W11, W1J, WJJ, S, D, k):
    """S[:, k] = 2 dW/dC (Voigt 11, 22, 12) and D[:, k] = 4 d2W/dC2 as (D11, D22, D33, D12, D13, D23)
    (Voigt indices 1..3 = 11, 22, 12), from W's derivatives in (I1, J):
    S = 2 W_1 I + W_J J C^-1, D = 4 W_11 IxI + 2 W_1J J (IxCi + CixI) + (W_JJ J^2 + W_J J) CixCi - 2 W_J J I_Ci."""
    det = J * J
    ci11, ci22, ci12 = c22 / det, c11 / det, -c12 / det
    S[0, k] = 2 * W1 + WJ * J * ci11
    S[1, k] = 2 * W1 + WJ * J * ci22
    S[2, k] = WJ * J * ci12
    if D.shape[0] == 0:
        return
    a = 4 * W11
    b = 2 * W1J * J
    c = WJJ * det + WJ * J
    d = -2 * WJ * J  # the symmetric-product term I_Ci in Voigt form
    D[0, k] = a + 2 * b * ci11 + (c + d) * ci11 * ci11
    D[1, k] = a + 2 * b * ci22 + (c + d) * ci22 * ci22
    D[2, k] = c * ci12 * ci12 + d * 0.5 * (ci11 * ci22 + ci12 * ci12)
    D[3, k] = a + b * (ci22 + ci11) + c * ci11 * ci22 + d * ci12 * ci12
    D[4, k] = b * ci12 + (c + d) * ci11 * ci12
    D[5, k] = b * ci12 + (c + d) * ci12 * ci22


@njit(cache=True)
def derivatives_array(code, p, I1, J):
    """W and its five derivatives (6, n) over flat arrays I1, J (n,)."""
    out = np.empty((6, len(I1)))
    for k in range(len(I1)):
        out[0, k], out[1, k], out[2, k], out[3, k], out[4, k], out[5, k] = law_derivatives(code, p, I1[k], J[k])
    return out


@njit(cache=True)
def stress_tangent_array(c11, c22, c12, J, dW, tangent):
    """S (3, n) and D (6, n) (as stress_tangent; D empty without tangent) over flat arrays, from the
    derivatives dW (6, n) of derivatives_array."""
    n = len(c11)
    S = np.empty((3, n))
    D = np.empty((6 if tangent else 0, n))
    for k in range(n):
        stress_tangent(c11[k], c22[k], c12[k], J[k], dW[1, k], dW[2, k], dW[3, k], dW[4, k], dW[5, k], S, D, k)
    return S, D


@njit(cache=True)
def neo_hookean_thickness_stretch_array(J, mu, lame_lambda, nu):
    out = np.empty(len(J))
    for k in range(len(J)):
        out[k] = neo_hookean_thickness_stretch(J[k], mu, lame_lambda, nu)
    return out
