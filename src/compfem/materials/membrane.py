"""Hyperelastic membrane laws for the knitted loop structure (plane stress, isotropic).

Each law is an energy per reference area W(I1, J) of the in-plane right Cauchy-Green tensor C
(I1 = tr C, J = sqrt(det C) the area stretch), in N/mm. From W and its partial derivatives this
module computes, vectorised over quadrature points,

    S  = 2 dW/dC = 2 W_1 I + W_J J C^-1                       (2nd Piola-Kirchhoff, N/mm)
    CC = 4 d2W/dC2                                            (tangent, Voigt 11, 22, 12)
       = 4 W_11 I(x)I + 2 W_1J J (I(x)Ci + Ci(x)I) + (W_JJ J^2 + W_J J) Ci(x)Ci - 2 W_J J I_Ci

All three laws reduce to plane-stress linear elasticity (E, nu) for small strain.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import check_positive, check_range


#: the paper's loop-structure constants (its Table 1), the default of every membrane law
PAPER_E_MPA = 0.02
PAPER_NU = 0.1
#: the thickness of a law used on its own; a Fabric gives its law the zone's thickness
UNBOUND_THICKNESS_MM = 1.0


@dataclass(frozen=True)
class MembraneLaw:
    """Base: isotropic plane-stress membrane with Young's modulus E (MPa), Poisson ratio nu, thickness t0 (mm).

    thickness_mm None (the default) means "the fabric zone's thickness": a Fabric binds it. A law used on
    its own (hoop_tension, energy) then has 1 mm. A law given its own thickness that differs from the
    zone's is refused by Fabric (one place for the thickness)."""

    E_mpa: float = PAPER_E_MPA
    nu: float = PAPER_NU
    thickness_mm: float | None = None

    name = "base"

    def __post_init__(self):
        object.__setattr__(self, "E_mpa", check_positive("E_mpa (membrane Young's modulus)", self.E_mpa, upper=1e5,
                                                         unit="MPa"))
        object.__setattr__(self, "nu", check_range("nu (membrane Poisson ratio)", self.nu, 0.0, 0.5, unit="",
                                                   high_open=True))
        if self.thickness_mm is not None:
            object.__setattr__(self, "thickness_mm", check_positive("thickness_mm", self.thickness_mm, upper=100,
                                                                    unit="mm"))

    @property
    def t0_mm(self):
        """The thickness the law computes with (mm)."""
        return UNBOUND_THICKNESS_MM if self.thickness_mm is None else self.thickness_mm

    def with_thickness(self, thickness_mm):
        return type(self)(self.E_mpa, self.nu, thickness_mm)

    @property
    def plane_stress_modulus(self):
        """t0 E / (1 - nu^2), the membrane stiffness (N/mm)."""
        return self.t0_mm * self.E_mpa / (1.0 - self.nu**2)

    def derivatives(self, I1, J):
        """(W, W_1, W_J, W_11, W_1J, W_JJ) arrays; W in N/mm."""
        raise NotImplementedError

    def thickness_stretch(self, I1, J):
        """lambda_3 = t / t0 from the plane-stress condition."""
        raise NotImplementedError

    # -- generic stress and tangent ---------------------------------------------------------------
    def energy(self, C):
        """Energy per reference area (N/mm) for C given as (c11, c22, c12) arrays."""
        I1, J = _invariants(C)
        return self.derivatives(I1, J)[0]

    def stress(self, C):
        """2nd Piola-Kirchhoff membrane stress (S11, S22, S12), N/mm."""
        return self.stress_and_tangent(C)[0]

    def stress_and_tangent(self, C, *, tangent=True):
        """(S, D): S as (3, ...) Voigt (11, 22, 12), D as (3, 3, ...) Voigt tangent 4 d2W/dC2."""
        return self.evaluate(C, tangent=tangent)[1:]

    def evaluate(self, C, *, tangent=True):
        """(W, S, D) in one pass: energy per reference area, stress and tangent as in stress_and_tangent."""
        c11, c22, c12 = C
        I1, J = _invariants(C)
        W, W1, WJ, W11, W1J, WJJ = self.derivatives(I1, J)
        det = J * J
        ci11, ci22, ci12 = c22 / det, c11 / det, -c12 / det
        S = np.stack([2 * W1 + WJ * J * ci11, 2 * W1 + WJ * J * ci22, WJ * J * ci12])
        if not tangent:
            return W, S, None
        a = 4 * W11
        b = 2 * W1J * J
        c = WJJ * det + WJ * J
        d = -2 * WJ * J
        ci = (ci11, ci22, ci12)
        eye = (1.0, 1.0, 0.0)
        D = np.empty((3, 3) + np.shape(c11))
        for p in range(3):
            for q in range(p, 3):
                D[p, q] = a * eye[p] * eye[q] + b * (eye[p] * ci[q] + ci[p] * eye[q]) + c * ci[p] * ci[q]
        # the symmetric-product term I_Ci in Voigt form
        D[0, 0] += d * ci11 * ci11
        D[1, 1] += d * ci22 * ci22
        D[0, 1] += d * ci12 * ci12
        D[2, 2] += d * 0.5 * (ci11 * ci22 + ci12 * ci12)
        D[0, 2] += d * ci11 * ci12
        D[1, 2] += d * ci12 * ci22
        for p in range(3):
            for q in range(p):
                D[p, q] = D[q, p]
        return W, S, D

    def hoop_tension(self, hoop_stretch, axial_stretch=1.0):
        """Uniform biaxial state C = diag(l1^2, l2^2): (N1, N2) forces per current length (N/mm)."""
        l1 = np.asarray(hoop_stretch, float)
        l2 = np.asarray(axial_stretch, float) * np.ones_like(l1)
        S = self.stress((l1**2, l2**2, np.zeros_like(l1)))
        # first Piola P = F S; force per current length = P_aa / lambda_other
        return S[0] * l1 / l2, S[1] * l2 / l1


def _invariants(C):
    c11, c22, c12 = C
    det = c11 * c22 - c12 * c12
    return c11 + c22, np.sqrt(np.maximum(det, 1e-300))


def _acosh_squared(x):
    """f(x) = acosh(x)^2 and its first two derivatives, accurate through x -> 1 (x >= 1)."""
    u = np.maximum(np.asarray(x, float) - 1.0, 0.0)
    small = u < 1e-4
    us = np.where(small, u, 0.0)
    f_s = us * (2 + us * (-1 / 3 + us * (4 / 45 + us * (-1 / 35))))
    f1_s = 2 + us * (-2 / 3 + us * (4 / 15 + us * (-4 / 35)))
    f2_s = -2 / 3 + us * (8 / 15 + us * (-12 / 35 + us * 64 / 315))
    xl = np.where(small, 2.0, 1.0 + u)
    a = np.arccosh(xl)
    s2 = xl * xl - 1.0
    f_l = a * a
    f1_l = 2 * a / np.sqrt(s2)
    f2_l = (2 - xl * f1_l) / s2
    return np.where(small, f_s, f_l), np.where(small, f1_s, f1_l), np.where(small, f2_s, f2_l)


@dataclass(frozen=True)
class Hencky(MembraneLaw):
    """Plane-stress Hencky membrane (the default).

    W = t0 E / (2 (1 - nu^2)) (e1^2 + e2^2 + 2 nu e1 e2),  e_a = ln(lambda_a) in-plane principal log strains,
      = K/4 [(1 + nu) (ln J)^2 + (1 - nu) acosh(I1 / 2J)^2],  K = t0 E / (1 - nu^2).
    With the axial stretch held at 1 the hoop force per current length is N = K ln(lambda) / lambda,
    which peaks at lambda = e and falls beyond.
    """

    name = "hencky"

    def derivatives(self, I1, J):
        K4 = 0.25 * self.plane_stress_modulus
        nu = self.nu
        L = np.log(J)
        x = I1 / (2 * J)
        f, f1, f2 = _acosh_squared(x)
        W = K4 * ((1 + nu) * L * L + (1 - nu) * f)
        W1 = K4 * (1 - nu) * f1 / (2 * J)
        WJ = K4 * ((1 + nu) * 2 * L / J - (1 - nu) * f1 * x / J)
        W11 = K4 * (1 - nu) * f2 / (4 * J * J)
        W1J = -K4 * (1 - nu) * (x * f2 + f1) / (2 * J * J)
        WJJ = K4 * ((1 + nu) * 2 * (1 - L) / (J * J) + (1 - nu) * (f2 * x * x + 2 * f1 * x) / (J * J))
        return W, W1, WJ, W11, W1J, WJJ

    def thickness_stretch(self, I1, J):
        # plane stress: e3 = -nu / (1 - nu) (e1 + e2) = -nu / (1 - nu) ln J
        return J ** (-self.nu / (1 - self.nu))


@dataclass(frozen=True)
class SaintVenantKirchhoff(MembraneLaw):
    """Plane-stress St Venant-Kirchhoff membrane.

    W = t0 [l/2 (tr E)^2 + mu tr(E^2)],  E = (C - I)/2,  l = E nu / (1 - nu^2) (plane stress),  mu = E / (2 (1 + nu)).
    Not polyconvex: under large compression it softens; fine for the tensile states of a stocking.
    """

    name = "svk"

    def derivatives(self, I1, J):
        t0, E, nu = self.t0_mm, self.E_mpa, self.nu
        lame_lambda = t0 * E * nu / (1 - nu**2)
        mu = t0 * E / (2 * (1 + nu))
        W = lame_lambda / 8 * (I1 - 2) ** 2 + mu / 4 * (I1 * I1 - 2 * J * J - 2 * I1 + 2)
        W1 = lame_lambda * (I1 - 2) / 4 + mu * (I1 - 1) / 2
        WJ = -mu * J
        W11 = lame_lambda / 4 + mu / 2 + 0 * I1
        W1J = 0 * I1
        WJJ = -mu + 0 * I1
        return W, W1, WJ, W11, W1J, WJJ

    def thickness_stretch(self, I1, J):
        E33 = -self.nu / (1 - self.nu) * 0.5 * (I1 - 2)
        return np.sqrt(np.maximum(1 + 2 * E33, 0.0))


@dataclass(frozen=True)
class NeoHookean(MembraneLaw):
    """Compressible neo-Hookean membrane, plane stress by condensing the thickness stretch lambda_3.

    psi = mu/2 (I1 + l3^2 - 3) - mu ln(J l3) + lame_lambda/2 ln(J l3)^2   per reference volume,
    mu = E / (2 (1 + nu)), lame_lambda = E nu / ((1 + nu)(1 - 2 nu)); l3(J) solves d psi / d l3 = 0,
    i.e. mu (l3^2 - 1) + lame_lambda ln(J l3) = 0, and W(I1, J) = t0 psi(I1, J, l3(J)).
    """

    name = "neo-hookean"

    @property
    def _lame(self):
        E, nu = self.E_mpa, self.nu
        return E / (2 * (1 + nu)), E * nu / ((1 + nu) * (1 - 2 * nu))

    def thickness_stretch(self, I1, J):
        mu, lame_lambda = self._lame
        J = np.asarray(J, float)
        l3 = J ** (-self.nu / (1 - self.nu))
        for _ in range(50):
            g = mu * (l3 * l3 - 1) + lame_lambda * np.log(J * l3)
            dg = 2 * mu * l3 + lame_lambda / l3
            step = g / dg
            l3 = np.maximum(l3 - step, 0.5 * l3)
            if np.all(np.abs(step) <= 1e-15 * l3):
                break
        return l3

    def derivatives(self, I1, J):
        mu, lame_lambda = self._lame
        t0 = self.t0_mm
        l3 = self.thickness_stretch(I1, J)
        L3 = np.log(J * l3)
        W = t0 * (mu / 2 * (I1 + l3 * l3 - 3) - mu * L3 + lame_lambda / 2 * L3 * L3)
        W1 = t0 * mu / 2 + 0 * J
        WJ = t0 * (lame_lambda * L3 - mu) / J
        dl3 = -(lame_lambda / J) / (2 * mu * l3 + lame_lambda / l3)
        WJJ = t0 * (lame_lambda * (1 / J + dl3 / l3) / J - (lame_lambda * L3 - mu) / (J * J))
        return W, W1, WJ, 0 * J, 0 * J, WJJ


MEMBRANE_LAWS = {"hencky": Hencky, "svk": SaintVenantKirchhoff, "neo-hookean": NeoHookean}


def membrane_law(name, E_mpa=None, nu=None, thickness_mm=None):
    """Build a membrane law by name: hencky, svk, neo-hookean; E and nu None take the paper's values."""
    from ..errors import InputError

    if not isinstance(name, str) or name not in MEMBRANE_LAWS:
        raise InputError(f"shell law must be one of {sorted(MEMBRANE_LAWS)}, got {name!r}")
    return MEMBRANE_LAWS[name](PAPER_E_MPA if E_mpa is None else E_mpa, PAPER_NU if nu is None else nu, thickness_mm)
