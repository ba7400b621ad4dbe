"""The rigid elliptic cylinder, and the ellipse's polar form and exact perimeter the tapered legs share."""

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import check_positive, check_range
from .base import Leg, prism_section
from .registry import register_leg_kind


def ellipse_polar(a, b, theta):
    """(r, dr/dtheta, d2r/dtheta2) of the ellipse x^2/a^2 + y^2/b^2 = 1 in polar form about its centre."""
    c, s = np.cos(theta), np.sin(theta)
    q = (b * c) ** 2 + (a * s) ** 2  # r = a b / sqrt(q)
    dq = 2 * (a * a - b * b) * s * c
    d2q = 2 * (a * a - b * b) * (c * c - s * s)
    r = a * b / np.sqrt(q)
    dr = -0.5 * r * dq / q
    d2r = -0.5 * (dr * dq + r * d2q) / q + 0.5 * r * dq * dq / q**2
    return r, dr, d2r


def ellipse_semi_axes(perimeter_mm, aspect_ratio):
    """(a, b) mm of the ellipse of the given perimeter (exact: 4 a E(1 - 1/k^2)) and aspect k = a / b."""
    from scipy.special import ellipe  # here, not at import: `import compfem` stays fast

    a = perimeter_mm / (4.0 * float(ellipe(1.0 - 1.0 / aspect_ratio**2)))
    return a, a / aspect_ratio


@register_leg_kind
@dataclass(frozen=True)
class EllipticCylinder(Leg):
    """Rigid elliptic cylinder of the given perimeter and aspect ratio, axis along z through the origin.

    The perimeter is exact (the complete elliptic integral of the second kind); the semi-axis a lies
    along x.

    Parameters
    ----------
    perimeter_mm : float
        The leg's girth (mm), in (0, 10000].
    aspect_ratio : float, optional
        a / b of the section (dimensionless), in [1, 10]; 1 is a circle.
    orientation : Orientation, optional
        The leg's anterior and medial directions, for labelled figures; None: unknown.

    Raises
    ------
    InputError
        A perimeter or aspect ratio outside its range.
    """

    shape = "ellipse"
    scene_keys = {"perimeter_mm": "number", "aspect_ratio": "number"}

    perimeter_mm: float
    aspect_ratio: float = 1.0
    orientation: object = None  # legs.orientation.Orientation, or None: not known (figures label it where known)

    @classmethod
    def from_table(cls, table, base_dir="."):
        return cls(table["perimeter_mm"], table.get("aspect_ratio", 1.0)) if "perimeter_mm" in table else None

    def __post_init__(self):
        object.__setattr__(self, "perimeter_mm", check_positive("leg perimeter_mm", self.perimeter_mm, upper=1e4,
                                                                unit="mm"))
        object.__setattr__(self, "aspect_ratio", check_range("aspect_ratio (a / b of the ellipse)", self.aspect_ratio,
                                                             1.0, 10.0))

    @cached_property
    def semi_axes_mm(self):
        """(a, b) in mm: 4 a E(1 - 1/k^2) = perimeter, b = a / k."""
        return ellipse_semi_axes(self.perimeter_mm, self.aspect_ratio)

    def with_radius(self, radius_mm):
        return EllipticCylinder(2.0 * math.pi * radius_mm, self.aspect_ratio)

    def with_perimeter(self, perimeter_mm):
        return EllipticCylinder(perimeter_mm, self.aspect_ratio)

    def section(self, theta, z):
        r, dr, d2r = ellipse_polar(*self.semi_axes_mm, theta)
        zero = 0.0 * np.asarray(z)
        return prism_section(r + zero, dr + zero, d2r + zero)

    def girth_mm(self, z=0.0):
        return self.perimeter_mm

    def symmetry(self):
        return frozenset({"translation"})

    def family(self):
        return ("ellipse", self.aspect_ratio)

    def inputs(self):
        """Return the leg as a scene file's [leg] table.

        Returns
        -------
        dict
            {"shape": "ellipse", ...} with its keys, lengths in mm.
        """
        return {"shape": "ellipse", "perimeter_mm": self.perimeter_mm, "aspect_ratio": self.aspect_ratio}
