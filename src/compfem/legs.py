"""Rigid leg surfaces: gap, outward normal and curvature (for the contact tangent)."""

import math
from dataclasses import dataclass

import numpy as np

from .errors import check_positive


@dataclass(frozen=True)
class Cylinder:
    """Rigid circular cylinder of the given perimeter (mm), axis along z through the origin."""

    perimeter_mm: float

    def __post_init__(self):
        check_positive("leg perimeter_mm", self.perimeter_mm, upper=1e4, unit="mm")

    @property
    def radius_mm(self):
        return self.perimeter_mm / (2.0 * math.pi)

    def with_radius(self, radius_mm):
        return Cylinder(2.0 * math.pi * radius_mm)

    def gap(self, x, offset_mm=0.0):
        """Signed distance (mm) of points (n, 3) outside the surface offset by offset_mm; < 0 penetrates."""
        return np.hypot(x[:, 0], x[:, 1]) - self.radius_mm - offset_mm

    def normal(self, x):
        """Outward unit normal at the closest surface point, (n, 3), and the radial distance rho (mm)."""
        rho = np.hypot(x[:, 0], x[:, 1])
        n = np.zeros_like(x)
        n[:, 0] = x[:, 0] / rho
        n[:, 1] = x[:, 1] / rho
        return n, rho

    def gap_hessian(self, x):
        """Second derivative of the gap, (n, 3, 3): (I - n n) / rho in the cross-section plane."""
        n, rho = self.normal(x)
        H = -n[:, :, None] * n[:, None, :]
        H[:, 0, 0] += 1.0
        H[:, 1, 1] += 1.0
        return H / rho[:, None, None]
