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
from .law_codes import HENCKY_CODE, NEO_HOOKEAN_CODE, SVK_CODE  # the compiled point functions' codes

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

    #: the compiled point functions' law code (membrane_kernels), 0 for a law written in numpy only
    kernel_code = 0

    @property
    def kernel_constants(self):
        """The four constants the compiled point function of this law takes."""
        raise NotImplementedError

    def derivatives(self, I1, J):
        """(W, W_1, W_J, W_11, W_1J, W_JJ) arrays of the shape of I1; W in N/mm. A law with a kernel_code
        evaluates its compiled point function; a law written in numpy overrides this."""
        if not self.kernel_code:
            raise NotImplementedError(f"{type(self).__name__} has no compiled point function: override derivatives")
        from . import membrane_kernels

        I1, J = np.broadcast_arrays(np.asarray(I1, float), np.asarray(J, float))
        out = membrane_kernels.derivatives_array(self.kernel_code, self.kernel_constants, I1.ravel(), J.ravel())
        return tuple(out.reshape((6,) + I1.shape))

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
        """(W, S, D) in one pass: energy per reference area, stress and tangent as in stress_and_tangent
        (built from the law's derivatives by membrane_kernels.stress_tangent, the formula of the module doc)."""
        from . import membrane_kernels

        c11, c22, c12 = np.broadcast_arrays(*(np.asarray(c, float) for c in C))
        I1, J = _invariants((c11, c22, c12))
        dW = self.derivatives(I1, J)
        flat = [np.ravel(v) for v in (c11, c22, c12, J)]
        S, D6 = membrane_kernels.stress_tangent_array(*flat, np.stack([np.ravel(v) for v in dW]), tangent)
        shape = c11.shape
        if not tangent:
            return dW[0], S.reshape((3,) + shape), None
        D = np.empty((3, 3, D6.shape[1]))
        for k, (p, q) in enumerate(VOIGT_PAIRS):
            D[p, q] = D[q, p] = D6[k]
        return dW[0], S.reshape((3,) + shape), D.reshape((3, 3) + shape)

    def hoop_tension(self, hoop_stretch, axial_stretch=1.0):
        """Uniform biaxial state C = diag(l1^2, l2^2): (N1, N2) forces per current length (N/mm)."""
        l1 = np.asarray(hoop_stretch, float)
        l2 = np.asarray(axial_stretch, float) * np.ones_like(l1)
        S = self.stress((l1**2, l2**2, np.zeros_like(l1)))
        # first Piola P = F S; force per current length = P_aa / lambda_other
        return S[0] * l1 / l2, S[1] * l2 / l1


#: the order of membrane_kernels.stress_tangent's six tangent components (Voigt index pairs)
VOIGT_PAIRS = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def _invariants(C):
    """(I1, J) as membrane_kernels.invariants, over arrays."""
    c11, c22, c12 = C
    det = c11 * c22 - c12 * c12
    return c11 + c22, np.sqrt(np.maximum(det, 1e-300))


@dataclass(frozen=True)
class Hencky(MembraneLaw):
    """Plane-stress Hencky membrane (the default).

    The energy per reference area::

        W = t0 E / (2 (1 - nu^2)) (e1^2 + e2^2 + 2 nu e1 e2),  e_a = ln(lambda_a) in-plane principal log strains,
          = K/4 [(1 + nu) (ln J)^2 + (1 - nu) acosh(I1 / 2J)^2],  K = t0 E / (1 - nu^2).

    With the axial stretch held at 1 the hoop force per current length is N = K ln(lambda) / lambda,
    which peaks at lambda = e and falls beyond.
    """

    name = "hencky"
    kernel_code = HENCKY_CODE

    @property
    def kernel_constants(self):
        return np.array([0.25 * self.plane_stress_modulus, self.nu, 0.0, 0.0])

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
    kernel_code = SVK_CODE

    @property
    def kernel_constants(self):
        t0, E, nu = self.t0_mm, self.E_mpa, self.nu
        return np.array([t0 * E * nu / (1 - nu**2), t0 * E / (2 * (1 + nu)), 0.0, 0.0])  # lambda, mu (x t0)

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
    kernel_code = NEO_HOOKEAN_CODE

    @property
    def _lame(self):
        E, nu = self.E_mpa, self.nu
        return E / (2 * (1 + nu)), E * nu / ((1 + nu) * (1 - 2 * nu))

    @property
    def kernel_constants(self):
        return np.array([*self._lame, self.t0_mm, self.nu])

    def thickness_stretch(self, I1, J):
        from . import membrane_kernels

        J = np.asarray(J, float)
        return membrane_kernels.neo_hookean_thickness_stretch_array(J.ravel(), *self._lame, self.nu).reshape(J.shape)


MEMBRANE_LAWS = {"hencky": Hencky, "svk": SaintVenantKirchhoff, "neo-hookean": NeoHookean}


def membrane_law(name, E_mpa=None, nu=None, thickness_mm=None):
    """Build a membrane law by name: hencky, svk, neo-hookean; E and nu None take the paper's values."""
    from ..errors import InputError

    if not isinstance(name, str) or name not in MEMBRANE_LAWS:
        raise InputError(f"shell law must be one of {sorted(MEMBRANE_LAWS)}, got {name!r}")
    return MEMBRANE_LAWS[name](PAPER_E_MPA if E_mpa is None else E_mpa, PAPER_NU if nu is None else nu, thickness_mm)
