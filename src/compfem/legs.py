"""Rigid leg surfaces: the Leg protocol (gap, its gradient and Hessian, scaling, symmetry), the circular
and elliptic cylinders, and the sliding leg with a conical lead-in."""

import math
from dataclasses import dataclass

import numpy as np

from .errors import check_positive, check_range


class Leg:
    """What a rigid leg gives the contact (its kinematics only), the protocol every leg implements:

    gap(x, offset_mm)   signed gap (mm) of points (n, 3), negative inside; the contact constraint g >= 0
    gap_gradient(x)     its gradient (n, 3), normal to the surface, pointing out of the leg
    gap_hessian(x)      its second derivative (n, 3, 3), for the contact tangent
    section_radius(theta, z)  the surface's distance from the axis (mm) at angles (rad) and heights (mm)
    perimeter_mm, equivalent_radius_mm (perimeter / 2 pi), with_radius(r): the same shape scaled about
                        its axis to the equivalent radius r (the static solver's load path grows the leg so)
    symmetry()          the motions that map the leg onto itself: "rotation" about its axis, "translation"
                        along it (the scene analysis keeps a screw-periodic sector only with both)
    family()            what stays when the leg is scaled (a sweep continues along one family)

    The legs here are star-shaped about the z axis: the surface is rho = r(theta, z), and the gap is the
    radial level set g = rho - r - offset. Its gradient is normal to the surface (not of unit length off a
    circle), so the contact force t grad g is frictionless, and the normal force is t |grad g|.
    """

    @property
    def equivalent_radius_mm(self):
        return self.perimeter_mm / (2.0 * math.pi)

    def _section(self, theta, z):
        """(r, dr/dtheta, d2r/dtheta2) of the surface at angles theta (rad), heights z (mm)."""
        raise NotImplementedError

    def section_radius(self, theta, z=0.0):
        """Distance of the surface from the axis (mm) at angles theta (rad) and heights z (mm)."""
        return self._section(np.asarray(theta, float), np.asarray(z, float))[0]

    def gap(self, x, offset_mm=0.0):
        """Signed radial gap (mm) of points (n, 3) outside the surface offset by offset_mm; < 0 penetrates."""
        r, _, _ = self._section(np.arctan2(x[:, 1], x[:, 0]), x[:, 2])
        return np.hypot(x[:, 0], x[:, 1]) - r - offset_mm

    def gap_gradient(self, x):
        """grad g (n, 3): e_rho - r'(theta) / rho e_theta, normal to the surface rho = r(theta)."""
        rho = np.hypot(x[:, 0], x[:, 1])
        c, s = x[:, 0] / rho, x[:, 1] / rho
        _, dr, _ = self._section(np.arctan2(x[:, 1], x[:, 0]), x[:, 2])
        g = np.zeros_like(x)
        g[:, 0] = c + dr * s / rho
        g[:, 1] = s - dr * c / rho
        return g

    def gap_hessian(self, x):
        """Second derivative of the gap (n, 3, 3) in the cross-section plane:
        e_t e_t / rho + r' (e_r e_t + e_t e_r) / rho^2 - r'' e_t e_t / rho^2."""
        rho = np.hypot(x[:, 0], x[:, 1])
        e_r = np.zeros_like(x)
        e_r[:, 0], e_r[:, 1] = x[:, 0] / rho, x[:, 1] / rho
        e_t = np.zeros_like(x)
        e_t[:, 0], e_t[:, 1] = -e_r[:, 1], e_r[:, 0]
        _, dr, d2r = self._section(np.arctan2(x[:, 1], x[:, 0]), x[:, 2])
        tt = e_t[:, :, None] * e_t[:, None, :]
        rt = e_r[:, :, None] * e_t[:, None, :]
        return ((1.0 / rho - d2r / rho**2)[:, None, None] * tt + (dr / rho**2)[:, None, None] * (rt + rt.transpose(0, 2, 1)))

    def symmetry(self):
        return frozenset()

    def arc_angles(self, theta0, theta, z, *, samples=2048):
        """Polar angles (rad) of the section points whose arc length from the angle theta0, as a fraction of
        the perimeter, is the fraction (theta - theta0) / 2 pi: the uniform-hoop-stretch map of a circle
        onto this section (exact for frictionless contact on a convex section), at the heights z (mm)."""
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        fraction = ((theta - theta0) % (2.0 * np.pi)) / (2.0 * np.pi)
        grid = theta0 + np.linspace(0.0, 2.0 * np.pi, samples + 1)
        # a prismatic leg has one section; otherwise each height (to a micrometre) its own
        levels = np.zeros_like(z) if "translation" in self.symmetry() else np.round(z, 3)
        out = np.empty_like(theta)
        for level in np.unique(levels):
            at = levels == level
            r, dr, _ = self._section(grid, np.full_like(grid, level))
            speed = np.hypot(r, dr)
            arc = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(grid))])
            out[at] = np.interp(fraction[at] * arc[-1], arc, grid)
        return out


@dataclass(frozen=True)
class Cylinder(Leg):
    """Rigid circular cylinder of the given perimeter (mm), axis along z through the origin."""

    perimeter_mm: float

    def __post_init__(self):
        object.__setattr__(self, "perimeter_mm", check_positive("leg perimeter_mm", self.perimeter_mm, upper=1e4,
                                                                unit="mm"))

    @property
    def radius_mm(self):
        return self.perimeter_mm / (2.0 * math.pi)

    def with_radius(self, radius_mm):
        return Cylinder(2.0 * math.pi * radius_mm)

    def _section(self, theta, z):
        r = np.full(np.broadcast(theta, z).shape, self.radius_mm)
        return r, np.zeros_like(r), np.zeros_like(r)

    # the closed forms of the general star-section formulas (r' = r'' = 0), for speed
    def gap(self, x, offset_mm=0.0):
        return np.hypot(x[:, 0], x[:, 1]) - self.radius_mm - offset_mm

    def gap_gradient(self, x):
        rho = np.hypot(x[:, 0], x[:, 1])
        g = np.zeros_like(x)
        g[:, 0], g[:, 1] = x[:, 0] / rho, x[:, 1] / rho
        return g

    def symmetry(self):
        return frozenset({"rotation", "translation"})

    def family(self):
        return ("cylinder",)

    def inputs(self):
        """The leg as a scene file's [leg] table."""
        return {"shape": "cylinder", "perimeter_mm": self.perimeter_mm}


@dataclass(frozen=True)
class EllipticCylinder(Leg):
    """Rigid elliptic cylinder of the given perimeter (mm, exact: the complete elliptic integral of the
    second kind) and aspect ratio a / b >= 1, semi-axis a along x, axis along z through the origin."""

    perimeter_mm: float
    aspect_ratio: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "perimeter_mm", check_positive("leg perimeter_mm", self.perimeter_mm, upper=1e4,
                                                                unit="mm"))
        object.__setattr__(self, "aspect_ratio", check_range("aspect_ratio (a / b of the ellipse)", self.aspect_ratio,
                                                             1.0, 10.0))

    @property
    def semi_axes_mm(self):
        """(a, b) in mm: 4 a E(1 - 1/k^2) = perimeter, b = a / k."""
        from scipy.special import ellipe

        k = self.aspect_ratio
        a = self.perimeter_mm / (4.0 * float(ellipe(1.0 - 1.0 / k**2)))
        return a, a / k

    def with_radius(self, radius_mm):
        return EllipticCylinder(2.0 * math.pi * radius_mm, self.aspect_ratio)

    def _section(self, theta, z):
        a, b = self.semi_axes_mm
        c, s = np.cos(theta), np.sin(theta)
        q = (b * c) ** 2 + (a * s) ** 2  # r = a b / sqrt(q)
        dq = 2 * (a * a - b * b) * s * c
        d2q = 2 * (a * a - b * b) * (c * c - s * s)
        r = a * b / np.sqrt(q)
        dr = -0.5 * r * dq / q
        d2r = -0.5 * (dr * dq + r * d2q) / q + 0.5 * r * dq * dq / q**2
        return r + 0.0 * z, dr + 0.0 * z, d2r + 0.0 * z

    def curvature_per_mm(self, theta):
        """Curvature of the section (1/mm) at the polar angles theta (rad)."""
        r, dr, d2r = self._section(np.asarray(theta, float), 0.0)
        return (r * r + 2 * dr * dr - r * d2r) / (r * r + dr * dr) ** 1.5

    def symmetry(self):
        return frozenset({"translation"})

    def family(self):
        return ("ellipse", self.aspect_ratio)

    def inputs(self):
        """The leg as a scene file's [leg] table."""
        return {"shape": "ellipse", "perimeter_mm": self.perimeter_mm, "aspect_ratio": self.aspect_ratio}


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
