"""Circular legs: the rigid circular cylinder, and the paper's sliding leg with a conical lead-in."""

import math
from dataclasses import dataclass

import numpy as np

from ..errors import check_positive
from .base import Leg, prism_section
from .registry import register_leg_kind


@register_leg_kind
@dataclass(frozen=True)
class Cylinder(Leg):
    """Rigid circular cylinder of the given perimeter, axis along z through the origin.

    Parameters
    ----------
    perimeter_mm : float
        The leg's girth (mm), in (0, 10000].
    orientation : Orientation, optional
        The leg's anterior and medial directions, for labelled figures (see `Leg.oriented`); None: unknown.

    Raises
    ------
    InputError
        A perimeter outside (0, 10000] mm.

    See Also
    --------
    EllipticCylinder : An elliptic section of the same perimeter.
    LegProfile : A leg tapered from girths at heights.

    Examples
    --------
    >>> import compfem as cf
    >>> leg = cf.Cylinder(perimeter_mm=230)
    >>> print(f"{leg.radius_mm:.3f} mm")
    36.606 mm
    >>> leg.with_perimeter(240).inputs()
    {'shape': 'cylinder', 'perimeter_mm': 240.0}
    """

    shape = "cylinder"
    scene_keys = {"perimeter_mm": "number"}

    perimeter_mm: float
    orientation: object = None  # legs.orientation.Orientation, or None: not known (figures label it where known)

    @classmethod
    def from_table(cls, table, base_dir="."):
        return cls(table["perimeter_mm"]) if "perimeter_mm" in table else None

    def __post_init__(self):
        object.__setattr__(self, "perimeter_mm", check_positive("leg perimeter_mm", self.perimeter_mm, upper=1e4,
                                                                unit="mm"))

    @property
    def radius_mm(self):
        """The cylinder's radius perimeter / 2 pi (mm)."""
        return self.perimeter_mm / (2.0 * math.pi)

    def with_radius(self, radius_mm):
        return Cylinder(2.0 * math.pi * radius_mm)

    def with_perimeter(self, perimeter_mm):
        return Cylinder(perimeter_mm)

    def section(self, theta, z):
        r = np.full(np.broadcast(theta, z).shape, self.radius_mm)
        return prism_section(r, np.zeros_like(r), np.zeros_like(r))

    # the closed forms of the general star-section formulas (r' = r'' = 0), for speed
    def gap(self, x, offset_mm=0.0):
        return np.hypot(x[:, 0], x[:, 1]) - self.radius_mm - offset_mm

    def gap_gradient(self, x):
        rho = np.hypot(x[:, 0], x[:, 1])
        g = np.zeros_like(x)
        g[:, 0], g[:, 1] = x[:, 0] / rho, x[:, 1] / rho
        return g

    def gap_hessian(self, x):
        """Second derivative of the gap, e_t e_t / rho (the general formula with r_t = r_tt = r_z = 0).

        Parameters
        ----------
        x : numpy.ndarray
            Points (n, 3) in the leg's frame (mm).

        Returns
        -------
        numpy.ndarray
            The Hessian (n, 3, 3) (1/mm).
        """
        inverse_rho3 = np.hypot(x[:, 0], x[:, 1]) ** -3
        H = np.zeros((len(x), 3, 3))
        H[:, 0, 0] = x[:, 1] ** 2 * inverse_rho3
        H[:, 1, 1] = x[:, 0] ** 2 * inverse_rho3
        H[:, 0, 1] = H[:, 1, 0] = -x[:, 0] * x[:, 1] * inverse_rho3
        return H

    def girth_mm(self, z=0.0):
        return self.perimeter_mm

    def symmetry(self):
        return frozenset({"rotation", "translation"})

    def family(self):
        return ("cylinder",)

    def inputs(self):
        """Return the leg as a scene file's [leg] table.

        Returns
        -------
        dict
            {"shape": "cylinder", ...} with its keys, lengths in mm.
        """
        return {"shape": "cylinder", "perimeter_mm": self.perimeter_mm}


@dataclass(frozen=True)
class LeadInCylinder:
    """The paper's sliding leg: a rigid cylinder `length_mm` long on top of a conical lead-in.

    The cone rises from radius `tip_radius_mm` at z = 0 to the cylinder's radius at z = cone_length_mm;
    the cylinder continues to z = cone_length_mm + length_mm. Below the tip there is no surface.
    On the cylinder the gap is the static solver's (rho - R); on the cone it is the distance to the
    cone's generator, (rho - r(z)) cos(alpha).
    """

    cylinder: Cylinder
    length_mm: float = 70.0
    cone_length_mm: float = 20.0
    tip_radius_mm: float = 10.0

    def __post_init__(self):
        check_positive("leg length_mm", self.length_mm, upper=1e4, unit="mm")
        check_positive("cone_length_mm", self.cone_length_mm, upper=1e4, unit="mm")
        check_positive("cone tip_radius_mm", self.tip_radius_mm, upper=self.cylinder.radius_mm * (1 - 1e-9),
                       unit="mm (below the leg radius)")

    @property
    def radius_mm(self):
        """The cylinder's radius perimeter / 2 pi (mm)."""
        return self.cylinder.radius_mm

    @property
    def top_mm(self):
        return self.cone_length_mm + self.length_mm

    @property
    def cone_slope(self):
        """dr/dz of the cone (tan alpha)."""
        return (self.radius_mm - self.tip_radius_mm) / self.cone_length_mm

    def _profile(self, z):
        """(surface radius r(z) mm, cos alpha, sin alpha) per point; r = -inf below the tip."""
        on_cone = z < self.cone_length_mm
        r = np.where(on_cone, self.tip_radius_mm + self.cone_slope * z, self.radius_mm)
        r = np.where(z < 0.0, -np.inf, r)
        cos_a = 1.0 / math.hypot(1.0, self.cone_slope)
        cos = np.where(on_cone, cos_a, 1.0)
        sin = np.where(on_cone, self.cone_slope * cos_a, 0.0)
        return r, cos, sin

    def gap(self, x, offset_mm=0.0):
        """Signed normal distance (mm) of points (n, 3) outside the surface; +inf below the tip."""
        r, cos, _ = self._profile(x[:, 2])
        return (np.hypot(x[:, 0], x[:, 1]) - r - offset_mm) * cos

    def gap_gradient(self, x):
        """grad g (n, 3): the outward unit normal, radial and downward on the cone."""
        rho = np.hypot(x[:, 0], x[:, 1])
        _, cos, sin = self._profile(x[:, 2])
        n = np.empty_like(x)
        n[:, 0] = cos * x[:, 0] / rho
        n[:, 1] = cos * x[:, 1] / rho
        n[:, 2] = -sin
        return n
