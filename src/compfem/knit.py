"""Knit architecture of one compression zone, and the paper's presets."""

import math
from dataclasses import dataclass

import numpy as np

from .errors import InputError, check_positive, check_whole


@dataclass(frozen=True)
class Zone:
    """One uniform compression zone of a weft-knitted tube: its knit architecture.

    Unit cells are square in the reference state, h = 1 / Cd high; nc = round(P0 / h) of them round
    the tube; the inlay yarns climb as `helices` helices.

    Parameters
    ----------
    initial_perimeter_mm : float
        P0, the relaxed fabric perimeter (mm), in (0, 10000].
    course_density_per_mm : float
        Cd, inlay courses per mm along the leg (courses per mm), in (0, 100]; unit-cell height h = 1/Cd.
    length_mm : float, optional
        Modelled tube length (mm); the paper's 50.
    thickness_mm : float, optional
        Fabric thickness t0 (mm), in (0, 100].
    helices : int, optional
        Number of inlay feeds (count): each yarn climbs `helices` courses per turn; below the courses.
    name : str, optional
        The zone's name, for reports.

    Raises
    ------
    InputError
        A value outside its range, cells too coarse for the tube (h > length/2 or h > P0/8), or more
        helices than courses.

    See Also
    --------
    Fabric : The zone with its materials.

    Examples
    --------
    >>> import compfem as cf
    >>> zone = cf.Zone(initial_perimeter_mm=160, course_density_per_mm=1.3)
    >>> zone.cells_around, zone.rows, round(zone.cell_height_mm, 4)
    (208, 65, 0.7692)
    """

    initial_perimeter_mm: float
    course_density_per_mm: float
    length_mm: float = 50.0
    thickness_mm: float = 1.0
    helices: int = 2
    name: str = "custom"

    def __post_init__(self):
        for name, label, upper, unit in (("initial_perimeter_mm", "initial_perimeter_mm (P0)", 1e4, "mm"),
                                         ("course_density_per_mm", "course_density_per_mm (Cd)", 100, "/mm"),
                                         ("length_mm", "length_mm", 1e4, "mm"),
                                         ("thickness_mm", "thickness_mm", 100, "mm")):
            object.__setattr__(self, name, check_positive(label, getattr(self, name), upper=upper, unit=unit))
        object.__setattr__(self, "helices", check_whole("helices", self.helices, 0))
        if not isinstance(self.name, str):
            raise InputError(f"zone name must be a string, got {self.name!r}")
        if self.cell_height_mm > self.length_mm / 2 or self.cell_height_mm > self.initial_perimeter_mm / 8:
            raise InputError(
                f"course_density_per_mm (Cd) = {self.course_density_per_mm:g} /mm gives unit cells of "
                f"{self.cell_height_mm:g} mm, too coarse for a {self.length_mm:g} mm x "
                f"{self.initial_perimeter_mm:g} mm tube (need h <= length/2 and h <= P0/8)"
            )
        if self.helices >= self.rows:
            # the seam joins course j to course j + helices: with helices >= rows no course closes
            raise InputError(
                f"helices = {self.helices} must be below the tube's {self.rows} courses "
                f"({self.length_mm:g} mm x Cd {self.course_density_per_mm:g} /mm): the seam joins each course to the "
                f"one `helices` courses higher, so with more helices than courses no course closes round the leg"
            )

    @property
    def helix_rise_mm(self):
        """Rise of one inlay helix per turn in the relaxed tube (mm): helices x h."""
        return self.helices * self.cell_height_mm

    @property
    def helix_angle_deg(self):
        """Angle of the relaxed inlay helix to the hoop direction (deg)."""
        return math.degrees(math.atan2(self.helix_rise_mm, self.initial_perimeter_mm))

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
        return max(2, math.ceil(self.length_mm / self.cell_height_mm - 1e-9))

    # -- the knit along the tube, in fractional courses c from the lower edge (the stocking's protocol) --
    uniform = True  # one P0 and one Cd over the whole tube
    screw_invariant = True  # the same knit and materials in every course: the tube is invariant under its screw motion

    def height_at_course(self, course):
        """Knitted height above the lower edge of fractional course indices.

        Parameters
        ----------
        course : array_like of float
            Fractional course indices from the lower edge (count).

        Returns
        -------
        numpy.ndarray
            Heights (mm).
        """
        return np.asarray(course, float) * self.cell_height_mm

    def perimeter_at_course(self, course):
        """Relaxed perimeter P0 of the tube at fractional course indices.

        Parameters
        ----------
        course : array_like of float
            Fractional course indices from the lower edge (count).

        Returns
        -------
        numpy.ndarray
            P0 (mm).
        """
        return np.full(np.shape(course), self.initial_perimeter_mm)

    def course_height_at_course(self, course):
        """Height of the course each fractional course index lies in.

        Parameters
        ----------
        course : array_like of float
            Fractional course indices from the lower edge (count).

        Returns
        -------
        numpy.ndarray
            Course heights (mm).
        """
        return np.full(np.shape(course), self.cell_height_mm)

    def zone_index_at_course(self, course):
        """Index of the zone each fractional course lies in (a uniform tube has one, 0).

        Parameters
        ----------
        course : array_like of float
            Fractional course indices from the lower edge (count).

        Returns
        -------
        numpy.ndarray
            Zone indices (count), all 0.
        """
        return np.zeros(np.shape(course), int)


#: The paper's ankle zone (its Table 1: women's class II stocking, size M): P0 148 mm, Cd 1.467 courses
#: per mm, 50 mm long, 1 mm thick, 2 inlay helices.
ANKLE = Zone(148.0, 1.467, name="ankle")
#: The paper's calf zone (its Table 1): P0 196 mm, Cd 1.067 courses per mm, 50 mm long, 1 mm thick,
#: 2 inlay helices.
CALF = Zone(196.0, 1.067, name="calf")
PAPER_ZONES = {"ankle": ANKLE, "calf": CALF}

#: Table 2 of the paper: the leg perimeters (mm) of size M at the ankle and the calf, minimal /
#: average / maximal, {zone name: (min, mean, max)}.
PAPER_PERIMETERS_MM = {"ankle": (220.0, 230.0, 240.0), "calf": (330.0, 370.0, 410.0)}
#: Table 3 of the paper: FE average interface pressure (kPa) at those perimeters (here beside them so
#: that the plots can mark them without importing the paper runner, which is above the solvers).
PAPER_FE_KPA = {"ankle": (2.08, 2.16, 2.29), "calf": (1.32, 1.39, 1.56)}


def paper_zone(name):
    """The paper's zone preset `ankle` or `calf`."""
    try:
        return PAPER_ZONES[name]
    except KeyError:
        raise InputError(f"zone must be one of {sorted(PAPER_ZONES)}, got {name!r}") from None
