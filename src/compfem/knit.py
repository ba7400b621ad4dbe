"""Knit architecture of one compression zone, and the paper's presets."""

from dataclasses import dataclass

from .errors import InputError, check_positive


@dataclass(frozen=True)
class Zone:
    """One uniform compression zone of a weft-knitted tube.

    initial_perimeter_mm    P0, the relaxed fabric perimeter (mm)
    course_density_per_mm   Cd, inlay courses per mm along the leg; unit-cell height h = 1/Cd
    length_mm               modelled tube length (mm)
    thickness_mm            fabric thickness t0 (mm)
    helices                 number of inlay feeds: each yarn climbs `helices` courses per turn
    """

    initial_perimeter_mm: float
    course_density_per_mm: float
    length_mm: float = 50.0
    thickness_mm: float = 1.0
    helices: int = 2
    name: str = "custom"

    def __post_init__(self):
        check_positive("initial_perimeter_mm (P0)", self.initial_perimeter_mm, upper=1e4, unit="mm")
        check_positive("course_density_per_mm (Cd)", self.course_density_per_mm, upper=100, unit="/mm")
        check_positive("length_mm", self.length_mm, upper=1e4, unit="mm")
        check_positive("thickness_mm", self.thickness_mm, upper=100, unit="mm")
        if isinstance(self.helices, bool) or int(self.helices) != self.helices or self.helices < 0:
            raise InputError(f"helices must be a whole number >= 0, got {self.helices!r}")
        if self.cell_height_mm > self.length_mm / 2 or self.cell_height_mm > self.initial_perimeter_mm / 8:
            raise InputError(
                f"course_density_per_mm (Cd) = {self.course_density_per_mm:g} /mm gives unit cells of "
                f"{self.cell_height_mm:g} mm, too coarse for a {self.length_mm:g} mm x "
                f"{self.initial_perimeter_mm:g} mm tube (need h <= length/2 and h <= P0/8)"
            )

    @property
    def cell_height_mm(self):
        """Unit-cell height h = 1/Cd (mm); cells are square in the reference state."""
        return 1.0 / self.course_density_per_mm

    @property
    def cells_around(self):
        """nc = round(P0 / h) unit cells around the circumference."""
        return max(8, round(self.initial_perimeter_mm / self.cell_height_mm))

    @property
    def cell_width_mm(self):
        """Cell width P0 / nc (mm): the connector rest length, equal to h up to rounding of nc."""
        return self.initial_perimeter_mm / self.cells_around

    @property
    def rows(self):
        """Number of unit-cell rows (courses), the fewest that cover the length."""
        import math

        return max(2, math.ceil(self.length_mm / self.cell_height_mm - 1e-9))


#: Table 1 of the paper (women's class II stocking, size M).
ANKLE = Zone(148.0, 1.467, name="ankle")
CALF = Zone(196.0, 1.067, name="calf")
PAPER_ZONES = {"ankle": ANKLE, "calf": CALF}

#: Table 2 of the paper: leg perimeters (mm) for size M, minimal / average / maximal.
PAPER_PERIMETERS_MM = {"ankle": (220.0, 230.0, 240.0), "calf": (330.0, 370.0, 410.0)}


def paper_zone(name):
    """The paper's zone preset `ankle` or `calf`."""
    try:
        return PAPER_ZONES[name]
    except KeyError:
        raise InputError(f"zone must be one of {sorted(PAPER_ZONES)}, got {name!r}") from None
