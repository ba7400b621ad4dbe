"""Soft-tissue law: nearly incompressible neo-Hookean, split into an isochoric and a volumetric part.

    W(F) = mu/2 (J^(-2/3) I1 - 3) + U(theta),   U(theta) = kappa/4 (theta^2 - 1 - 2 ln theta)

mu = E / (2 (1 + nu)), kappa = E / (3 (1 - 2 nu)), so that small strains give Hooke's law with E and
nu. The isochoric part is evaluated at each quadrature point; the volumetric part on theta, the
element's current volume over its reference volume (the Q1/P0 mixed u-p-theta element with its
pressure and dilatation condensed element by element: Simo, Taylor & Pister, CMAME 51, 1985). One
dilatation per element is what keeps a hexahedron from locking as nu approaches 1/2; the element
pressure p = U'(theta) is the hydrostatic stress.
"""

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, _as_number
from ..units import mpa_from_kpa

#: Poisson's ratio allowed for the compressible law: nu -> 1/2 makes kappa infinite
NU_RANGE = (0.0, 0.5)
#: a tissue modulus above this (kPa) is more likely MPa typed as kPa, or a bone
E_PLAUSIBLE_KPA = 5000.0


@dataclass(frozen=True)
class NeoHookeanTissue:
    """Nearly incompressible neo-Hookean soft tissue (see the module doc for its energy).

    Parameters
    ----------
    E_kpa : float
        Young's modulus (kPa), > 0 (soft tissue: about 5 to 100 kPa).
    nu : float, optional
        Poisson's ratio (dimensionless), in [0, 0.5); 0.45 to 0.499 for soft tissue.

    Raises
    ------
    InputError
        E_kpa not > 0 or nu outside [0, 0.5).
    """

    E_kpa: float
    nu: float = 0.49

    def __post_init__(self):
        E = _as_number("tissue E_kpa", self.E_kpa)
        if not math.isfinite(E) or E <= 0:
            raise InputError(f"tissue E_kpa must be finite and > 0 kPa, got {self.E_kpa!r}")
        nu = _as_number("tissue nu", self.nu)
        if not (NU_RANGE[0] <= nu < NU_RANGE[1]):
            raise InputError(f"tissue nu must lie in [0, 0.5) for the compressible neo-Hookean law (0.5 would "
                             f"make its bulk modulus infinite), got {self.nu!r}")
        object.__setattr__(self, "E_kpa", E)
        object.__setattr__(self, "nu", nu)

    law = "neo-hookean"

    @property
    def E_mpa(self):
        """Young's modulus in MPa, the unit of the solvers (given in kPa, converted here once)."""
        return mpa_from_kpa(self.E_kpa)

    @property
    def shear_modulus_mpa(self):
        """Shear modulus mu = E / (2 (1 + nu)) (MPa)."""
        return self.E_mpa / (2.0 * (1.0 + self.nu))

    @property
    def bulk_modulus_mpa(self):
        """Bulk modulus kappa = E / (3 (1 - 2 nu)) (MPa)."""
        return self.E_mpa / (3.0 * (1.0 - 2.0 * self.nu))

    def warnings(self, where="tissue"):
        """List implausible but possible values, naming the likely mistake.

        Parameters
        ----------
        where : str, optional
            What the warnings name the tissue as.

        Returns
        -------
        list of str
            The warnings (a modulus far above or below soft tissue's).
        """
        out = []
        if self.E_kpa > E_PLAUSIBLE_KPA:
            out.append(f"{where} E_kpa = {self.E_kpa:g} kPa is stiffer than soft tissue (about 5 to 100 kPa): MPa "
                       "typed as kPa? (bone is modelled by the bones, not the tissue)")
        if self.E_kpa < 0.5:
            out.append(f"{where} E_kpa = {self.E_kpa:g} kPa is far below soft tissue (about 5 to 100 kPa): MPa typed "
                       "where kPa is asked?")
        return out


def isochoric(F, mu):
    """(W, J, Finv, I1) of the isochoric part at deformation gradients F (..., 3, 3); mu broadcast to F's
    leading shape (MPa). W in MPa (energy per reference volume)."""
    J = np.linalg.det(F)
    Finv = np.linalg.inv(F)
    I1 = np.einsum("...ij,...ij->...", F, F)
    with np.errstate(invalid="ignore", divide="ignore"):
        W = 0.5 * mu * (np.cbrt(J) ** -2 * I1 - 3.0)
    return W, J, Finv, I1


def volumetric(theta, kappa):
    """(U, U', U'') of the volumetric energy at volume ratios theta (MPa); inf where theta <= 0."""
    with np.errstate(invalid="ignore", divide="ignore"):
        U = np.where(theta > 0, 0.25 * kappa * (theta * theta - 1.0 - 2.0 * np.log(np.maximum(theta, 1e-300))), np.inf)
    dU = 0.5 * kappa * (theta - 1.0 / theta)
    d2U = 0.5 * kappa * (1.0 + 1.0 / (theta * theta))
    return U, dU, d2U
