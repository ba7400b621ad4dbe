"""A tapered leg from girths at heights along its axis (the standards' measuring points), round or elliptic."""

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from ..errors import InputError, check_positive, check_range
from .base import Leg, Section, accepts_center_spelling, finite_numbers
from .ellipse import ellipse_polar, ellipse_semi_axes
from .registry import register_leg_kind


@register_leg_kind
@accepts_center_spelling
@dataclass(frozen=True)
class LegProfile(Leg):
    """A tapered leg from girths at heights along its axis, round or elliptic.

    E.g. the standards' measuring points cB, cB1, cC, cD: the girth between them is the monotone-
    preserving cubic (PCHIP) through the points, every section an ellipse of that perimeter and
    aspect a / b (semi-axis a along x).

    Parameters
    ----------
    heights_mm : tuple of float
        Heights of the measured girths along the axis (mm), increasing.
    girths_mm : tuple of float
        The girths there (mm).
    aspect_ratio : float, optional
        a / b of every section (dimensionless; 1, the default, is axisymmetric).
    fabric_centre_height_mm : float, optional
        Where the fabric's centre sits (mm); default midway between the lowest and highest heights.
    scale : float, optional
        The load path's homotopy: the radii times this (dimensionless; 1 is the leg as given).
    orientation : Orientation, optional
        The leg's anterior and medial directions, for labelled figures; None: unknown.

    Raises
    ------
    InputError
        Fewer than two heights, heights not increasing, a girth per height missing or not > 0, an aspect
    ratio outside [1, 10] or a centre off the measured heights.
    """

    shape = "profile"
    scene_keys = {"heights_mm": "numbers", "girths_mm": "numbers", "aspect_ratio": "number",
                  "fabric_centre_height_mm": "number", "scale": "number"}

    heights_mm: tuple
    girths_mm: tuple
    aspect_ratio: float = 1.0
    fabric_centre_height_mm: float | None = None
    scale: float = 1.0
    orientation: object = None  # legs.orientation.Orientation, or None: not known (figures label it where known)

    @classmethod
    def from_table(cls, table, base_dir="."):
        for key in ("heights_mm", "girths_mm"):
            if key not in table:
                raise InputError(f"[leg] shape = 'profile' needs heights_mm and girths_mm (missing {key})")
        leg = cls(tuple(table["heights_mm"]), tuple(table["girths_mm"]), table.get("aspect_ratio", 1.0),
                  table.get("fabric_centre_height_mm"))
        return leg.scaled(table.get("scale", 1.0))

    def __post_init__(self):
        h = finite_numbers("heights_mm", self.heights_mm)
        g = finite_numbers("girths_mm", self.girths_mm)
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
        z = 0.5 * (h[0] + h[-1]) if self.fabric_centre_height_mm is None else self.fabric_centre_height_mm
        object.__setattr__(self, "fabric_centre_height_mm",
                           check_range("fabric_centre_height_mm", z, h[0], h[-1], unit="mm (the leg's height range)"))
        object.__setattr__(self, "scale", check_positive("leg scale", self.scale, upper=1e3))

    @property
    def height_range_mm(self):
        """(lowest, highest) measured heights (mm): the span the surface is defined over."""
        return self.heights_mm[0], self.heights_mm[-1]

    @cached_property
    def _girth(self):
        from scipy.interpolate import PchipInterpolator  # here, not at import: `import compfem` stays fast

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
        """The girth at the fabric's centre (mm)."""
        return self.girth_mm(self.fabric_centre_height_mm)

    def girth_mm(self, z):
        return float(self._girth[0](np.clip(z, *self.height_range_mm))) * self.scale

    def with_radius(self, radius_mm):
        return replace(self, scale=self.scale * radius_mm / self.equivalent_radius_mm)

    def symmetry(self):
        prismatic = np.ptp(self.girths_mm) == 0
        return frozenset({"rotation"} if self.aspect_ratio == 1 else set()) | ({"translation"} if prismatic else set())

    def family(self):
        return ("profile", self.heights_mm, self.girths_mm, self.aspect_ratio, self.fabric_centre_height_mm)

    def inputs(self):
        """Return the leg as a scene file's [leg] table (its girths at scale 1).

        Returns
        -------
        dict
            {"shape": "profile", "heights_mm", "girths_mm", "aspect_ratio", "fabric_centre_height_mm"}.
        """
        return {"shape": "profile", "heights_mm": list(self.heights_mm),
                "girths_mm": [g * self.scale for g in self.girths_mm], "aspect_ratio": self.aspect_ratio,
                "fabric_centre_height_mm": self.fabric_centre_height_mm}
