"""The paper's discretised rigid leg: a regular prism of flat facets."""

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, check_positive
from .base import Leg, prism_section
from .registry import register_leg_kind


@register_leg_kind
@dataclass(frozen=True)
class FacetedLeg(Leg):
    """A cylinder made of flat facets: the paper's discretised rigid leg.

    A regular prism whose section is the polygon of round(perimeter / facet_mm) equal sides and the
    given perimeter; a vertex lies on the x axis. The side actually used is perimeter / sides
    (`side_mm`).

    Parameters
    ----------
    perimeter_mm : float
        The leg's girth (mm), in (0, 10000].
    facet_mm : float
        The facets' size (mm), at most a third of the perimeter.

    Raises
    ------
    InputError
        A perimeter or facet size outside its range.
    """

    shape = "faceted"
    scene_keys = {"perimeter_mm": "number", "facet_mm": "number"}

    perimeter_mm: float
    facet_mm: float

    @classmethod
    def from_table(cls, table, base_dir="."):
        if "perimeter_mm" not in table:
            return None
        if "facet_mm" not in table:
            raise InputError("[leg] shape = 'faceted' needs facet_mm (--facet-mm), the facets' size in mm")
        return cls(table["perimeter_mm"], table["facet_mm"])

    def __post_init__(self):
        object.__setattr__(self, "perimeter_mm", check_positive("leg perimeter_mm", self.perimeter_mm, upper=1e4,
                                                                unit="mm"))
        object.__setattr__(self, "facet_mm", check_positive("facet_mm (the leg's facet size)", self.facet_mm,
                                                            upper=self.perimeter_mm / 3, unit="mm (a third of the perimeter)"))

    @property
    def sides(self):
        """Number of facets round the section, round(perimeter / facet_mm), at least 3 (count)."""
        return max(3, round(self.perimeter_mm / self.facet_mm))

    @property
    def side_mm(self):
        """The side actually used, perimeter / sides (mm)."""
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
        return prism_section(apothem / c + zero, apothem * s / c**2 + zero, apothem * (1 + s * s) / c**3 + zero)

    def girth_mm(self, z=0.0):
        return self.perimeter_mm

    def symmetry(self):
        return frozenset({"translation"})  # rotation by 2 pi / sides only, not by any angle

    def family(self):
        return ("faceted", self.sides)

    def inputs(self):
        """Return the leg as a scene file's [leg] table.

        Returns
        -------
        dict
            {"shape": "faceted", ...} with its keys, lengths in mm.
        """
        return {"shape": "faceted", "perimeter_mm": self.perimeter_mm, "facet_mm": self.facet_mm}
