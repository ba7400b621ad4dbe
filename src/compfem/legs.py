"""Rigid leg surfaces: the Leg protocol (gap, its gradient and Hessian, scaling, symmetry) and the
analytic legs: circular and elliptic cylinders, tapered profiles, faceted cylinders, and the sliding
leg with a conical lead-in. A scanned surface is in `scan`."""

import math
from dataclasses import dataclass, replace
from functools import cached_property
from typing import NamedTuple

import numpy as np

from .errors import InputError, check_positive, check_range

#: a section's girth outside this range (mm) is not a leg in millimetres
GIRTH_RANGE_MM = (50.0, 1500.0)
SECTION_SAMPLES = 2048  # points round a section for its perimeter and arc-length map


class Section(NamedTuple):
    """The surface rho = r(theta, z) and its derivatives at given angles (rad) and heights (mm), mm."""

    r: np.ndarray
    r_t: np.ndarray
    r_tt: np.ndarray
    r_z: np.ndarray
    r_zz: np.ndarray
    r_tz: np.ndarray


def _prism(r, r_t, r_tt):
    zero = np.zeros_like(r)
    return Section(r, r_t, r_tt, zero, zero, zero)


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
    from scipy.special import ellipe

    a = perimeter_mm / (4.0 * float(ellipe(1.0 - 1.0 / aspect_ratio**2)))
    return a, a / aspect_ratio


class Leg:
    """What a rigid leg gives the contact (its kinematics only), the protocol every leg implements:

    gap(x, offset_mm)   signed gap (mm) of points (n, 3), negative inside; the contact constraint g >= 0
    gap_gradient(x)     its gradient (n, 3), normal to the surface, pointing out of the leg
    gap_hessian(x)      its second derivative (n, 3, 3), for the contact tangent
    section_radius(theta, z)  the surface's distance from the axis (mm) at angles (rad) and heights (mm)
    perimeter_mm        the girth (mm) where the fabric's centre sits (a tape's: the convex hull's), and
                        equivalent_radius_mm = perimeter / 2 pi; with_radius(r): the same shape scaled
                        about its axis to that equivalent radius (the static solver's load path)
    symmetry()          the motions that map the leg onto itself: "rotation" about its axis, "translation"
                        along it (the scene analysis keeps a screw-periodic sector only with both)
    family()            what stays when the leg is scaled (a sweep continues along one family)
    height_range_mm     (low, high) heights the surface is defined over (None: unbounded)
    fabric_center_height_mm  where the fabric's centre sits on the leg (0 on a prismatic leg)
    to_input_frame(x)   points of the leg's own frame (z along its axis) in the frame it was given in

    centreline(z)       None for a leg about a straight axis; for a leg that follows its bend (a scanned
                        leg from ankle to thigh), the centre of each section and its first and second
                        derivatives along z, ((n, 2) mm, (n, 2), (n, 2) 1/mm): r(theta, z) is then about it
    to_local(x)         points (n, 3) relative to their height's section centre (x itself if straight)
    underlying          the leg without what breaks its symmetry locally (a probe's): its equilibrium
                        seeds this leg's whole tube (self for a leg without one)

    The legs here are star-shaped about the z axis (or the centreline): the surface is rho = r(theta, z),
    and the gap is the radial level set g = rho - r - offset. Its gradient is normal to the surface (not of unit length off a
    circle), so the contact force t grad g is frictionless, and the normal force is t |grad g|.
    """

    fabric_center_height_mm = 0.0
    height_range_mm = None

    @property
    def underlying(self):
        return self

    @property
    def equivalent_radius_mm(self):
        return self.perimeter_mm / (2.0 * math.pi)

    def with_perimeter(self, perimeter_mm):
        """The same shape scaled about its axis to the given perimeter (mm) where the fabric sits."""
        return self.with_radius(perimeter_mm / (2.0 * math.pi))

    def section(self, theta, z):
        """Section (r and its first and second derivatives in theta and z) at angles (rad), heights (mm)."""
        raise NotImplementedError

    def section_radius(self, theta, z=0.0):
        """Distance of the surface from the axis (mm) at angles theta (rad) and heights z (mm)."""
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        return self.section(theta, z).r

    def centreline(self, z):
        """None: the sections are about the z axis (see the class doc)."""
        return None

    def to_local(self, x):
        """Points (n, 3) relative to their height's section centre (mm): x itself about a straight axis."""
        return self._local(x)[0]

    def _local(self, x):
        """(to_local(x), the centreline at x's heights or None), the centreline evaluated once."""
        found = self.centreline(x[:, 2])
        if found is None:
            return x, None
        local = np.array(x, float)
        local[:, :2] -= found[0]
        return local, found

    def gap(self, x, offset_mm=0.0):
        """Signed radial gap (mm) of points (n, 3) outside the surface offset by offset_mm; < 0 penetrates."""
        x = self.to_local(x)
        r = self.section(np.arctan2(x[:, 1], x[:, 0]), x[:, 2]).r
        return np.hypot(x[:, 0], x[:, 1]) - r - offset_mm

    def _frames(self, x):
        rho = np.hypot(x[:, 0], x[:, 1])
        e_r = np.zeros_like(x)
        e_r[:, 0], e_r[:, 1] = x[:, 0] / rho, x[:, 1] / rho
        e_t = np.zeros_like(x)
        e_t[:, 0], e_t[:, 1] = -e_r[:, 1], e_r[:, 0]
        return rho, e_r, e_t, self.section(np.arctan2(x[:, 1], x[:, 0]), x[:, 2])

    def gap_gradient(self, x):
        """grad g (n, 3) = e_rho - r_theta / rho e_theta - r_z e_z, normal to the surface rho = r(theta, z)
        (about the centreline c(z): the axial part less grad_xy g . c')."""
        local, found = self._local(x)
        rho, e_r, e_t, s = self._frames(local)
        g = e_r - (s.r_t / rho)[:, None] * e_t
        g[:, 2] = -s.r_z
        if found is not None:
            g[:, 2] -= np.einsum("nk,nk->n", g[:, :2], found[1])
        return g

    def gap_hessian(self, x):
        """Second derivative of g = rho - r(theta, z) (n, 3, 3), with grad theta = e_theta / rho:
        (1/rho - r_tt/rho^2) e_t e_t + r_t/rho^2 (e_r e_t + e_t e_r) - r_tz/rho (e_t e_z + e_z e_t) - r_zz e_z e_z.
        About a centreline c(z), g(x) = G(x_xy - c(z), z): H = J^T H_G J - (grad_xy G . c'') e_z e_z with
        J = d(x_xy - c, z)/dx."""
        local, found = self._local(x)
        rho, e_r, e_t, s = self._frames(local)
        tt = e_t[:, :, None] * e_t[:, None, :]
        rt = e_r[:, :, None] * e_t[:, None, :]
        H = (1.0 / rho - s.r_tt / rho**2)[:, None, None] * tt + (s.r_t / rho**2)[:, None, None] * (rt + rt.transpose(0, 2, 1))
        tz = -(s.r_tz / rho)[:, None] * e_t  # the e_t e_z + e_z e_t part
        H[:, :, 2] += tz
        H[:, 2, :] += tz
        H[:, 2, 2] -= s.r_zz
        if found is None:
            return H
        _, slope, bend = found
        J = np.broadcast_to(np.eye(3), H.shape).copy()
        J[:, :2, 2] = -slope
        grad_xy = e_r[:, :2] - (s.r_t / rho)[:, None] * e_t[:, :2]
        H = np.einsum("nji,njk,nkl->nil", J, H, J)
        H[:, 2, 2] -= np.einsum("nk,nk->n", grad_xy, bend)
        return H

    def curvature_per_mm(self, theta, z=None):
        """Curvature of the section (1/mm) at polar angles theta (rad), heights z (mm; default the fabric's
        centre): (r^2 + 2 r'^2 - r r'') / (r^2 + r'^2)^1.5, negative where the section is concave."""
        z = self.fabric_center_height_mm if z is None else z
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        s = self.section(theta, z)
        return (s.r**2 + 2 * s.r_t**2 - s.r * s.r_tt) / (s.r**2 + s.r_t**2) ** 1.5

    def section_points(self, z, samples=SECTION_SAMPLES):
        """(samples, 2) points (mm) of the section at height z (mm), counter-clockwise from theta = 0."""
        theta = np.linspace(0.0, 2 * np.pi, samples, endpoint=False)
        r = self.section_radius(theta, np.full_like(theta, z))
        return np.column_stack([r * np.cos(theta), r * np.sin(theta)])

    def girth_mm(self, z):
        """A tape's girth (mm) at height z (mm): the perimeter of the section's convex hull (the fabric
        bridges a concave part of the section)."""
        from scipy.spatial import ConvexHull

        p = self.section_points(z)
        hull = p[ConvexHull(p).vertices]
        return float(np.sum(np.linalg.norm(hull - np.roll(hull, 1, axis=0), axis=1)))

    def symmetry(self):
        return frozenset()

    def to_input_frame(self, x):
        """Points (n, 3) of the leg's frame in the frame the leg was given in (the identity here)."""
        return np.asarray(x, float)

    def check_covers(self, low_mm, high_mm):
        """InputError unless the surface is defined over the heights [low, high] (mm)."""
        if self.height_range_mm is None:
            return
        lo, hi = self.height_range_mm
        if low_mm < lo - 1e-9 or high_mm > hi + 1e-9:
            raise InputError(
                f"fabric_center_height_mm {self.fabric_center_height_mm:g}: the fabric spans z = {low_mm:.4g} to "
                f"{high_mm:.4g} mm, outside the leg's height range [{lo:.4g}, {hi:.4g}] mm")

    def at_height(self, fabric_center_height_mm):
        """The same leg with the fabric's centre at the given height (mm); perimeter_mm is the girth there."""
        if self.height_range_mm is None:
            return self
        lo, hi = self.height_range_mm
        z = check_range("fabric_center_height_mm", fabric_center_height_mm, lo, hi, unit="mm (the leg's height range)")
        return replace(self, fabric_center_height_mm=z)

    def wrap(self, theta0, theta, z, *, samples=SECTION_SAMPLES, levels=33):
        """Where a tube wrapped tight round the leg puts its points: the polar angles (rad) and radii (mm)
        of the points of the section's convex hull whose arc length from the angle theta0, as a fraction
        of the hull's perimeter, is (theta - theta0) / 2 pi. The uniform hoop stretch of frictionless
        contact on a prism (exact where the section is convex; across a concave part the tube bridges
        straight). A leg that varies along its height is wrapped at `levels` heights and interpolated."""
        from scipy.spatial import ConvexHull

        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        fraction = ((theta - theta0) % (2.0 * np.pi)) / (2.0 * np.pi)

        def wrapped_at(level):
            grid = theta0 + np.linspace(0.0, 2.0 * np.pi, samples, endpoint=False)
            r = self.section_radius(grid, np.full_like(grid, level))
            p = np.column_stack([r * np.cos(grid), r * np.sin(grid)])
            hull = p[np.sort(ConvexHull(p).vertices)]  # counter-clockwise from theta0, as the grid
            # start on the ray at theta0 (where the tube's node 0 is held): cut the hull's closing edge there
            a, b, d = hull[-1], hull[0], np.array([np.cos(theta0), np.sin(theta0)])
            t = (a[0] * d[1] - a[1] * d[0]) / ((a[0] - b[0]) * d[1] - (a[1] - b[1]) * d[0])
            first = a + t * (b - a)
            closed = np.vstack([first, hull, first])
            arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
            s = fraction * arc[-1]
            x, y = np.interp(s, arc, closed[:, 0]), np.interp(s, arc, closed[:, 1])
            return np.arctan2(y, x), np.hypot(x, y)

        if "translation" in self.symmetry() or z.size == 0 or np.ptp(z) == 0:
            a, r = wrapped_at(float(z.flat[0]) if z.size else 0.0)
            return theta + np.angle(np.exp(1j * (a - theta))), r
        heights = np.linspace(z.min(), z.max(), levels)
        below = np.clip(np.searchsorted(heights, z, side="right") - 1, 0, levels - 2)
        w = (z - heights[below]) / (heights[1] - heights[0])
        angle, radius = np.zeros_like(theta), np.zeros_like(theta)
        for k in range(levels):  # per level, not per node; angles blended on the unit circle
            a, r = wrapped_at(heights[k])
            weight = np.where(below == k, 1 - w, 0.0) + np.where(below == k - 1, w, 0.0)
            angle += weight * np.angle(np.exp(1j * (a - theta)))
            radius += weight * r
        return theta + angle, radius

    def screw_mismatch_mm(self, rise_mm, low_mm, high_mm, samples=64):
        """Largest change of the surface radius (mm) over one screw rise along the heights [low, high]:
        what a screw-periodic sector leaves out on this leg (0 on a prismatic leg)."""
        if "translation" in self.symmetry():
            return 0.0
        z = np.linspace(low_mm, high_mm - rise_mm, samples)
        theta = np.zeros_like(z)
        return float(np.max(np.abs(self.section_radius(theta, z + rise_mm) - self.section_radius(theta, z))))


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

    def with_perimeter(self, perimeter_mm):
        return Cylinder(perimeter_mm)

    def section(self, theta, z):
        r = np.full(np.broadcast(theta, z).shape, self.radius_mm)
        return _prism(r, np.zeros_like(r), np.zeros_like(r))

    # the closed forms of the general star-section formulas (r' = r'' = 0), for speed
    def gap(self, x, offset_mm=0.0):
        return np.hypot(x[:, 0], x[:, 1]) - self.radius_mm - offset_mm

    def gap_gradient(self, x):
        rho = np.hypot(x[:, 0], x[:, 1])
        g = np.zeros_like(x)
        g[:, 0], g[:, 1] = x[:, 0] / rho, x[:, 1] / rho
        return g

    def gap_hessian(self, x):
        """e_t e_t / rho (the general formula with r_t = r_tt = r_z = 0)."""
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
        return _prism(r + zero, dr + zero, d2r + zero)

    def girth_mm(self, z=0.0):
        return self.perimeter_mm

    def symmetry(self):
        return frozenset({"translation"})

    def family(self):
        return ("ellipse", self.aspect_ratio)

    def inputs(self):
        """The leg as a scene file's [leg] table."""
        return {"shape": "ellipse", "perimeter_mm": self.perimeter_mm, "aspect_ratio": self.aspect_ratio}


def _numbers(name, values):
    try:
        out = np.asarray(values, float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a list of numbers, got {values!r}") from None
    if isinstance(values, (str, bytes)) or not np.all(np.isfinite(out)):
        raise InputError(f"{name} must be a list of finite numbers, got {values!r}")
    return out


@dataclass(frozen=True)
class LegProfile(Leg):
    """An axisymmetric (aspect_ratio 1) or elliptic tapered leg from girths (mm) at heights (mm) along its
    axis, e.g. the standards' measuring points cB, cB1, cC, cD: the girth between them is the monotone-
    preserving cubic (PCHIP) through the points, every section an ellipse of that perimeter and aspect
    a / b (semi-axis a along x). The fabric's centre sits at fabric_center_height_mm (default: midway);
    scale is the load path's homotopy (1: the leg as given)."""

    heights_mm: tuple
    girths_mm: tuple
    aspect_ratio: float = 1.0
    fabric_center_height_mm: float | None = None
    scale: float = 1.0

    def __post_init__(self):
        h = _numbers("heights_mm", self.heights_mm)
        g = _numbers("girths_mm", self.girths_mm)
        if len(h) < 2:
            raise InputError(f"heights_mm needs at least two heights, got {len(h)}")
        if len(g) != len(h):
            raise InputError(f"girths_mm has {len(g)} values for {len(h)} heights_mm: give one girth per height")
        if np.any(np.diff(h) <= 0):
            k = int(np.argmax(np.diff(h) <= 0))
            raise InputError(f"heights_mm must increase, got {h[k]:g} then {h[k + 1]:g} mm")
        if np.any(g <= 0):
            raise InputError(f"girths_mm must be > 0 mm, got {g[np.argmax(g <= 0)]:g}")
        object.__setattr__(self, "heights_mm", tuple(map(float, h)))
        object.__setattr__(self, "girths_mm", tuple(map(float, g)))
        object.__setattr__(self, "aspect_ratio", check_range("aspect_ratio (a / b of the sections)", self.aspect_ratio,
                                                             1.0, 10.0))
        z = 0.5 * (h[0] + h[-1]) if self.fabric_center_height_mm is None else self.fabric_center_height_mm
        object.__setattr__(self, "fabric_center_height_mm",
                           check_range("fabric_center_height_mm", z, h[0], h[-1], unit="mm (the leg's height range)"))
        object.__setattr__(self, "scale", check_positive("leg scale", self.scale, upper=1e3))

    @property
    def height_range_mm(self):
        return self.heights_mm[0], self.heights_mm[-1]

    @cached_property
    def _girth(self):
        from scipy.interpolate import PchipInterpolator

        f = PchipInterpolator(self.heights_mm, self.girths_mm, extrapolate=True)
        return f, f.derivative(), f.derivative(2)

    @cached_property
    def _unit_axes(self):
        """Semi-axes of the section of perimeter 2 pi (its polar radius times girth / 2 pi is the leg)."""
        return ellipse_semi_axes(2 * math.pi, self.aspect_ratio)

    def section(self, theta, z):
        z = np.clip(z, *self.height_range_mm)
        g, dg, d2g = (f(z) * self.scale / (2 * math.pi) for f in self._girth)
        u, du, d2u = ellipse_polar(*self._unit_axes, theta)
        return Section(g * u, g * du, g * d2u, dg * u, d2g * u, dg * du)

    @property
    def perimeter_mm(self):
        return self.girth_mm(self.fabric_center_height_mm)

    def girth_mm(self, z):
        return float(self._girth[0](np.clip(z, *self.height_range_mm))) * self.scale

    def with_radius(self, radius_mm):
        return replace(self, scale=self.scale * radius_mm / self.equivalent_radius_mm)

    def symmetry(self):
        prismatic = np.ptp(self.girths_mm) == 0
        return frozenset({"rotation"} if self.aspect_ratio == 1 else set()) | ({"translation"} if prismatic else set())

    def family(self):
        return ("profile", self.heights_mm, self.girths_mm, self.aspect_ratio, self.fabric_center_height_mm)

    def inputs(self):
        """The leg as a scene file's [leg] table (its girths at scale 1)."""
        return {"shape": "profile", "heights_mm": list(self.heights_mm),
                "girths_mm": [g * self.scale for g in self.girths_mm], "aspect_ratio": self.aspect_ratio,
                "fabric_center_height_mm": self.fabric_center_height_mm}


@dataclass(frozen=True)
class FacetedLeg(Leg):
    """A cylinder made of flat facets, the paper's discretised rigid leg: a regular prism whose section is
    the polygon of round(perimeter / facet_mm) equal sides and the given perimeter (mm). A vertex lies
    on the x axis. The side actually used is perimeter / sides (`side_mm`)."""

    perimeter_mm: float
    facet_mm: float

    def __post_init__(self):
        object.__setattr__(self, "perimeter_mm", check_positive("leg perimeter_mm", self.perimeter_mm, upper=1e4,
                                                                unit="mm"))
        object.__setattr__(self, "facet_mm", check_positive("facet_mm (the leg's facet size)", self.facet_mm,
                                                            upper=self.perimeter_mm / 3, unit="mm (a third of the perimeter)"))

    @property
    def sides(self):
        return max(3, round(self.perimeter_mm / self.facet_mm))

    @property
    def side_mm(self):
        return self.perimeter_mm / self.sides

    def with_radius(self, radius_mm):
        return self.with_perimeter(2.0 * math.pi * radius_mm)

    def with_perimeter(self, perimeter_mm):
        return FacetedLeg(perimeter_mm, perimeter_mm / self.sides)

    def section(self, theta, z):
        n = self.sides
        apothem = 0.5 * self.side_mm / math.tan(math.pi / n)
        # angle from the middle of the facet the ray hits (facets centred at pi/n + 2 pi k/n)
        phi = np.mod(theta, 2 * math.pi / n) - math.pi / n
        c, s = np.cos(phi), np.sin(phi)
        zero = 0.0 * np.asarray(z)
        return _prism(apothem / c + zero, apothem * s / c**2 + zero, apothem * (1 + s * s) / c**3 + zero)

    def girth_mm(self, z=0.0):
        return self.perimeter_mm

    def symmetry(self):
        return frozenset({"translation"})  # rotation by 2 pi / sides only, not by any angle

    def family(self):
        return ("faceted", self.sides)

    def inputs(self):
        """The leg as a scene file's [leg] table."""
        return {"shape": "faceted", "perimeter_mm": self.perimeter_mm, "facet_mm": self.facet_mm}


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
