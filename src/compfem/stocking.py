"""A graduated stocking: several compression zones knitted as one continuous tube along the leg.

A circular knitting machine keeps its needle count from the ankle to the thigh; what the designer
varies along the leg is the knitting width (the relaxed perimeter P0) and the course density Cd. The
stocking's mesh does the same: one column count N round the leg (by default the largest
round(P0 Cd) of its zones, so that no cell is wider than it is high and the mesh is at least as fine
as each zone alone), cells P0(z) / N wide and 1 / Cd(z) high, the inlay helices running on through
every zone. Between two zones P0 and Cd change smoothly (a half-sine ramp over `transition_courses`
courses centred on the boundary); each course takes the yarn curve and shell law of the zone its
middle lies in. A stocking of one zone whose N is that zone's round(P0 Cd) is exactly that zone's tube.
"""

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import plausibility
from .errors import InputError, check_positive, check_range, check_whole
from .knit import Zone
from .materials.membrane import MembraneLaw
from .materials.yarn import YarnCurve, default_yarn_curve
from .model import PAPER_SHELL, Fabric
from .units import mpa_to_kpa

DEFAULT_TRANSITION_COURSES = 4
HEIGHT_LIMIT_MM = 3000.0


@dataclass(frozen=True)
class StockingZone:
    """One zone of a stocking: where it lies on the leg, its knitting width and course density.

    Parameters
    ----------
    name : str
        The zone's name (non-empty, unique in its stocking).
    start_height_mm : float
        Where the zone starts on the leg's height axis (mm).
    end_height_mm : float
        Where it ends (mm), above start_height_mm.
    initial_perimeter_mm : float
        Knitting width P0, the relaxed perimeter (mm), in (0, 10000].
    course_density_per_mm : float
        Course density Cd (courses per mm), in (0, 100].
    yarn : YarnCurve, optional
        The zone's own inlay-yarn curve; None takes the stocking's.
    shell : MembraneLaw, optional
        The zone's own membrane law; None takes the stocking's.

    Raises
    ------
    InputError
        An empty name, heights not increasing, or a P0, Cd, yarn or shell outside the above.
    """

    name: str
    start_height_mm: float
    end_height_mm: float
    initial_perimeter_mm: float
    course_density_per_mm: float
    yarn: YarnCurve | None = None
    shell: MembraneLaw | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"zone name must be a non-empty string, got {self.name!r}")
        where = f"zone {self.name!r}: "
        for key in ("start_height_mm", "end_height_mm"):
            object.__setattr__(self, key, check_range(where + key, getattr(self, key), -HEIGHT_LIMIT_MM,
                                                      HEIGHT_LIMIT_MM, unit="mm"))
        if self.end_height_mm <= self.start_height_mm:
            raise InputError(f"{where}end_height_mm ({self.end_height_mm:g}) must lie above start_height_mm "
                             f"({self.start_height_mm:g}) on the leg")
        object.__setattr__(self, "initial_perimeter_mm", check_positive(where + "initial_perimeter_mm (P0)",
                                                                        self.initial_perimeter_mm, upper=1e4, unit="mm"))
        object.__setattr__(self, "course_density_per_mm", check_positive(where + "course_density_per_mm (Cd)",
                                                                         self.course_density_per_mm, upper=100, unit="/mm"))
        if self.yarn is not None and not isinstance(self.yarn, YarnCurve):
            raise InputError(f"{where}yarn must be a YarnCurve or None, got {self.yarn!r}")
        if self.shell is not None and not isinstance(self.shell, MembraneLaw):
            raise InputError(f"{where}shell must be a membrane law or None, got {self.shell!r}")

    @property
    def length_mm(self):
        """The zone's length along the leg, end - start (mm)."""
        return self.end_height_mm - self.start_height_mm

    @property
    def cell_height_mm(self):
        """Unit-cell height h = 1 / Cd (mm)."""
        return 1.0 / self.course_density_per_mm

    def replace(self, **changes):
        """Return a copy with some fields changed.

        Parameters
        ----------
        **changes
            New values of any of the fields (lengths in mm, Cd in courses per mm).

        Returns
        -------
        StockingZone
            The changed copy.
        """
        from dataclasses import replace

        return replace(self, **changes)


def _first(implausible):
    """The implausible inputs said first in an error they cause ('' where none): '<warnings>; so ' ."""
    return "; ".join(implausible) + "; so " if implausible else ""


def _ramp(t):
    """0 below t = -1/2, 1 above t = 1/2, a half sine between (continuous slope)."""
    t = np.clip(t, -0.5, 0.5)
    return 0.5 + 0.5 * np.sin(np.pi * t)


@dataclass(frozen=True, eq=False)
class StockingKnit:
    """The knit of a whole stocking (the mesh's protocol of `knit.Zone`, varying along the tube):
    courses numbered from the lower edge (at zones[0].start_height_mm on the leg), their knitted
    heights and relaxed perimeters, one column count round the leg."""

    zones: tuple
    transition_courses: float = DEFAULT_TRANSITION_COURSES
    thickness_mm: float = 1.0
    helices: int = 2
    columns: int | None = None
    name: str = "stocking"

    uniform = False

    @property
    def screw_invariant(self):
        """A stocking of one zone is that zone's uniform tube."""
        return len(self.zones) == 1

    def __post_init__(self):
        zones = tuple(self.zones)
        if not zones or not all(isinstance(z, StockingZone) for z in zones):
            raise InputError("a stocking needs a list of one or more StockingZone ([[zone]] tables), from the ankle up")
        object.__setattr__(self, "zones", zones)
        names = [z.name for z in zones]
        if len(set(names)) != len(names):
            raise InputError(f"zone names must differ, got {names}")
        for below, above in zip(zones, zones[1:]):
            if above.start_height_mm < below.end_height_mm - 1e-9:
                what = "overlap" if above.end_height_mm > below.start_height_mm else "are not sorted from the ankle up"
                raise InputError(f"zone {above.name!r}: start_height_mm {above.start_height_mm:g} lies below the end of "
                                 f"zone {below.name!r} (end_height_mm {below.end_height_mm:g}): zones {below.name!r} "
                                 f"({below.start_height_mm:g} to {below.end_height_mm:g} mm) and {above.name!r} "
                                 f"({above.start_height_mm:g} to {above.end_height_mm:g} mm) {what}")
            if above.start_height_mm > below.end_height_mm + 1e-9:
                raise InputError(f"zone {above.name!r} starts at {above.start_height_mm:g} mm but zone {below.name!r} ends at "
                                 f"{below.end_height_mm:g} mm: a stocking is one tube, give its knit everywhere "
                                 "(each zone starts where the one below ends)")
        object.__setattr__(self, "transition_courses", check_range("transition_courses", self.transition_courses, 0, 1e3))
        object.__setattr__(self, "thickness_mm", check_positive("thickness_mm", self.thickness_mm, upper=100, unit="mm"))
        object.__setattr__(self, "helices", check_whole("helices", self.helices, 0))
        if self.columns is not None:
            object.__setattr__(self, "columns", check_whole("columns (needles round the leg)", self.columns, 8, 100000))
        # a zone's implausible inputs (P0 in cm, Cd per cm, heights in cm) are said before the checks they trip
        implausible = [m for z in zones for m in plausibility.stocking_zone_warnings(z)]
        for zone, below, above in zip(zones, (0.0,) + self.transition_lengths_mm, self.transition_lengths_mm + (0.0,)):
            # each ramp is centred on its boundary: a zone holds half of each, and no ramp may be longer than it
            if max(below, above, below / 2 + above / 2) > zone.length_mm + 1e-9:
                raise InputError(_first(implausible) + f"zone {zone.name!r} is {zone.length_mm:g} mm long, shorter "
                                 f"than its transitions ({max(below, above):.3g} mm, {self.transition_courses:g} "
                                 "courses): use fewer transition_courses or a longer zone")
            if zone.cell_height_mm > zone.length_mm / 2:
                raise InputError(_first(implausible) + f"zone {zone.name!r}: course_density_per_mm "
                                 f"{zone.course_density_per_mm:g} /mm gives courses {zone.cell_height_mm:g} mm high, "
                                 f"too coarse for a {zone.length_mm:g} mm zone")
        # a cell's height over its width is N / (P0 Cd)
        if self.cells_around > 8 * min(z.initial_perimeter_mm * z.course_density_per_mm for z in zones):
            raise InputError(_first(implausible) + f"columns = {self.cells_around} makes cells more than 8 times "
                             "higher than wide in some zone")
        if self.helices >= self.rows:
            raise InputError(f"helices = {self.helices} must be below the stocking's {self.rows} courses")

    # -- along the leg ---------------------------------------------------------------------------------
    @property
    def lower_edge_height_mm(self):
        return self.zones[0].start_height_mm

    @cached_property
    def transition_lengths_mm(self):
        """Length (mm) of the ramp at each boundary between two zones: transition_courses of their mean height."""
        return tuple(self.transition_courses * 0.5 * (a.cell_height_mm + b.cell_height_mm)
                     for a, b in zip(self.zones, self.zones[1:]))

    def _blend(self, height_mm, values):
        """A zone-wise constant quantity, blended across each boundary by the ramp, at leg heights (mm)."""
        h = np.asarray(height_mm, float)
        out = np.full(h.shape, float(values[0]))
        for k, length in enumerate(self.transition_lengths_mm):
            boundary = self.zones[k].end_height_mm
            step = _ramp((h - boundary) / length) if length > 0 else (h >= boundary).astype(float)
            out += (values[k + 1] - values[k]) * step
        return out

    def course_density_at(self, height_mm):
        """Cd (/mm) at leg heights (mm)."""
        return self._blend(height_mm, [z.course_density_per_mm for z in self.zones])

    def perimeter_at(self, height_mm):
        """P0 (mm) at leg heights (mm)."""
        return self._blend(height_mm, [z.initial_perimeter_mm for z in self.zones])

    @cached_property
    def _courses(self):
        """(course boundary heights on the leg (mm), their P0 (mm)) for courses 0 .. rows + helices + 2: the
        course index is the integral of Cd along the leg, inverted at the whole numbers."""
        low = self.lower_edge_height_mm
        top_h = self.zones[-1].cell_height_mm
        high = self.zones[-1].end_height_mm + (self.helices + 4) * top_h
        step = min(z.cell_height_mm for z in self.zones) / 16
        z = np.linspace(low, high, int(np.ceil((high - low) / step)) + 1)
        cd = self.course_density_at(z)
        course = np.concatenate([[0.0], np.cumsum(0.5 * (cd[1:] + cd[:-1]) * np.diff(z))])
        k = np.arange(int(np.floor(course[-1])) + 1)
        heights = np.interp(k, course, z)
        return heights, self.perimeter_at(heights)

    @cached_property
    def rows(self):
        """Courses: the fewest that cover the zones."""
        heights = self._courses[0]
        return int(np.searchsorted(heights, self.zones[-1].end_height_mm - 1e-9))

    @property
    def length_mm(self):
        """Knitted length of the courses (mm)."""
        return float(self._courses[0][self.rows] - self._courses[0][0])

    @cached_property
    def cells_around(self):
        """N, the columns round the leg (needles): given, or the largest round(P0 Cd) of the zones."""
        if self.columns is not None:
            return self.columns
        return max(8, max(round(z.initial_perimeter_mm * z.course_density_per_mm) for z in self.zones))

    def height_at_course(self, course):
        """Knitted height (mm) above the lower edge of the fractional course index `course`."""
        heights = self._courses[0]
        return np.interp(course, np.arange(len(heights)), heights - heights[0])

    def perimeter_at_course(self, course):
        """Relaxed perimeter P0 (mm) at the fractional course index `course`."""
        return np.interp(course, np.arange(len(self._courses[1])), self._courses[1])

    def course_height_at_course(self, course):
        """Height (mm) of the course floor(course) lies in."""
        heights = self._courses[0]
        k = np.clip(np.floor(np.asarray(course, float)).astype(int), 0, len(heights) - 2)
        return heights[k + 1] - heights[k]

    def zone_index_at_course(self, course):
        """Index of the zone that the middle of course floor(course) lies in."""
        heights = self._courses[0]
        k = np.clip(np.floor(np.asarray(course, float)).astype(int), 0, len(heights) - 2)
        middle = 0.5 * (heights[k] + heights[k + 1])
        ends = np.array([z.end_height_mm for z in self.zones[:-1]])
        return np.searchsorted(ends, middle, side="right")

    def zone_index_at_height(self, height_mm):
        """Index of the zone holding each leg height (mm)."""
        ends = np.array([z.end_height_mm for z in self.zones[:-1]])
        return np.searchsorted(ends, np.asarray(height_mm, float), side="right")


@dataclass(frozen=True, eq=False, init=False)
class Stocking(Fabric):
    """A graduated stocking: zones along the leg knitted as one tube.

    The materials are shared by every zone unless it has its own (shell: membrane law; yarn: inlay-yarn
    curve). Across each zone boundary P0 and Cd ramp over `transition_courses` courses. Its headline
    is the pressure at the measuring point B (``res.summary()["points"]``).

    Parameters
    ----------
    zones : sequence of StockingZone
        The zones, from the ankle up, abutting.
    transition_courses : int, optional
        Courses over which P0 and Cd ramp from one zone to the next (count, default 4).
    thickness_mm : float, optional
        Fabric thickness, all zones (mm).
    helices : int, optional
        Inlay feeds (count): each yarn climbs `helices` courses per turn, through every zone.
    columns : int, optional
        Columns (needles) round the leg (count); default the largest round(P0 Cd) of the zones.
    shell : MembraneLaw, optional
        The membrane law the zones share (default the paper's Hencky).
    yarn : YarnCurve or None or str, optional
        The inlay-yarn curve the zones share; "default" (the paper's identified curve) or None (no inlay).
    refine : int, optional
        Elements per unit-cell edge (count), as for Fabric.
    bending : bool, optional
        Include the shell's bending stiffness, as for Fabric.
    yarn_ends : str, optional
        "anchored" or "free", as for Fabric.

    Raises
    ------
    InputError
        No zones, zones that overlap or leave gaps, duplicate names, zones too short for their courses,
        or a shell whose thickness is not the stocking's.

    See Also
    --------
    StockingZone : One zone.
    design : Set the zones' widths for target pressures.
    SizeChart : Check a stocking against a size chart.

    Examples
    --------
    >>> import compfem as cf
    >>> stocking = cf.Stocking([
    ...     cf.StockingZone("ankle", 0, 40, initial_perimeter_mm=150, course_density_per_mm=1.4),
    ...     cf.StockingZone("calf", 40, 80, initial_perimeter_mm=190, course_density_per_mm=1.1)])
    >>> leg = cf.LegProfile(heights_mm=(0, 100), girths_mm=(230, 330))
    >>> points = cf.solve(stocking, leg).summary()["points"]
    >>> for name, point in points.items():
    ...     print(f"{name} at {point['height_mm']:g} mm: {point['mean_pressure_kpa']:.2f} kPa")
    B at 10 mm: 2.14 kPa
    C at 70 mm: 1.34 kPa
    """

    zones: tuple = field(default=())

    def __init__(self, zones, *, transition_courses=DEFAULT_TRANSITION_COURSES, thickness_mm=1.0, helices=2,
                 columns=None, shell=PAPER_SHELL, yarn="default", refine=1, bending=True, yarn_ends="anchored"):
        knit = StockingKnit(tuple(zones), transition_courses, thickness_mm, helices, columns)
        yarn = default_yarn_curve() if isinstance(yarn, str) and yarn == "default" else yarn
        object.__setattr__(self, "zones", knit.zones)
        Fabric.__init__(self, knit, shell, yarn, refine, bending, yarn_ends)

    def _check_zone(self):
        if not isinstance(self.zone, StockingKnit):
            raise InputError(f"a Stocking's knit must be a StockingKnit, got {self.zone!r}")
        for z in self.zones:
            if z.shell is not None and z.shell.thickness_mm is not None and z.shell.thickness_mm != self.zone.thickness_mm:
                raise InputError(f"zone {z.name!r}: its shell law has thickness_mm = {z.shell.thickness_mm:g} but the "
                                 f"stocking has {self.zone.thickness_mm:g} mm; give the thickness once, on the stocking")

    @property
    def lower_edge_height_mm(self):
        """Height (mm) on the leg of the stocking's lower edge: where its first zone starts."""
        return self.zone.lower_edge_height_mm

    # -- materials by zone ------------------------------------------------------------------------------
    def zone_shell(self, index):
        """Return a zone's membrane law (its own, or the stocking's), at the stocking's thickness.

        Parameters
        ----------
        index : int
            The zone's index from the ankle (count, 0 first).

        Returns
        -------
        MembraneLaw
            The law.
        """
        law = self.zones[index].shell
        return self.shell if law is None else law.with_thickness(self.zone.thickness_mm)

    def zone_yarn(self, index):
        """Return a zone's inlay-yarn curve (its own, or the stocking's).

        Parameters
        ----------
        index : int
            The zone's index from the ankle (count, 0 first).

        Returns
        -------
        YarnCurve or None
            The curve (None: no inlay).
        """
        z = self.zones[index]
        return self.yarn if z.yarn is None else z.yarn

    def zone_fabric(self, index_or_name):
        """Return one zone alone as a uniform Fabric (its P0, Cd and materials; 50 mm long).

        The hoop balance of `uniform_state` on it is the zone's closed-form reference.

        Parameters
        ----------
        index_or_name : int or str
            The zone's index (count from the ankle, 0 first) or name.

        Returns
        -------
        Fabric
            The zone as a fabric.

        Raises
        ------
        InputError
            No zone of that name.
        """
        index = self.zone_index(index_or_name)
        z = self.zones[index]
        zone = Zone(z.initial_perimeter_mm, z.course_density_per_mm, thickness_mm=self.zone.thickness_mm,
                    helices=self.zone.helices, name=z.name, length_mm=max(50.0, 2 * z.cell_height_mm))
        return Fabric(zone, shell=self.zone_shell(index), yarn=self.zone_yarn(index), refine=self.refine, bending=self.bending, yarn_ends=self.yarn_ends)

    def zone_index(self, index_or_name):
        """Return a zone's index from its name (or its index).

        Parameters
        ----------
        index_or_name : int or str
            The zone's index (count, 0 first) or name.

        Returns
        -------
        int
            The index.

        Raises
        ------
        InputError
            No zone of that name.
        """
        if isinstance(index_or_name, str):
            names = [z.name for z in self.zones]
            if index_or_name not in names:
                raise InputError(f"no zone named {index_or_name!r}; the zones are {names}")
            return names.index(index_or_name)
        return int(index_or_name)

    def material_groups(self, courses):
        """Give the materials of the items at fractional course indices, zone by zone.

        Parameters
        ----------
        courses : array_like of float
            Fractional course indices from the lower edge (count).

        Returns
        -------
        list of tuple
            [(zone index, shell law, yarn curve, boolean mask over `courses`)] for the zones present.
        """
        index = self.zone.zone_index_at_course(courses)
        return [(k, self.zone_shell(k), self.zone_yarn(k), index == k) for k in range(len(self.zones))
                if np.any(index == k)]

    def with_refine(self, refine):
        return self.with_zones(self.zones, refine=refine)

    def with_zones(self, zones, **changes):
        """Return the same stocking with other zones (e.g. redesigned widths).

        Parameters
        ----------
        zones : sequence of StockingZone
            The new zones.
        **changes
            Other Stocking keywords to change (refine, yarn, ...).

        Returns
        -------
        Stocking
            The new stocking.
        """
        keywords = dict(transition_courses=self.zone.transition_courses, thickness_mm=self.zone.thickness_mm,
                        helices=self.zone.helices, columns=self.zone.columns, shell=self.shell, yarn=self.yarn,
                        refine=self.refine, bending=self.bending, yarn_ends=self.yarn_ends)
        return Stocking(zones, **{**keywords, **changes})

    def __repr__(self):
        zones = ", ".join(f"{z.name} {z.start_height_mm:g}-{z.end_height_mm:g} mm P0 {z.initial_perimeter_mm:g}"
                          for z in self.zones)
        return f"Stocking({zones}; {self.zone.cells_around} columns, {self.zone.rows} courses)"


def knit_hoop_pressure_kpa(shell, yarn, perimeter0_mm, course_density_per_mm, girth_mm, *, extrapolate="linear",
                           offset_mm=0.0):
    """The closed-form hoop balance p = N(lambda) / r (kPa) of a knit (shell law, yarn curve or None, P0 mm,
    Cd /mm) on leg sections of the given girths (mm), arrays broadcast: Laplace's law with held axial DOFs."""
    P0, Cd, C = np.broadcast_arrays(*(np.asarray(v, float) for v in (perimeter0_mm, course_density_per_mm, girth_mm)))
    stretch = (C + 2 * math.pi * offset_mm) / P0
    taut = stretch > 1
    N = np.where(taut, shell.hoop_tension(np.maximum(stretch, 1.0), 1.0)[0], 0.0)
    if yarn is not None:
        force = yarn.force_and_stiffness(np.maximum(stretch - 1.0, 0.0), extrapolate=extrapolate)[0]
        N = N + Cd * np.where(taut, force, 0.0)
    return mpa_to_kpa(N / (C / (2 * math.pi)))


def hoop_pressure_kpa(fabric, course, perimeter_mm, *, extrapolate="linear", offset_mm=0.0):
    """The hoop balance (kPa) of the knit at fractional courses `course` on leg sections of the given
    perimeters (mm), each with its own P0, Cd and materials: Laplace's law applied locally, the reference
    for a uniform zone and the first guess along a stocking."""
    course = np.asarray(course, float)
    C = np.broadcast_to(np.asarray(perimeter_mm, float), course.shape)
    knit = fabric.zone
    P0 = knit.perimeter_at_course(course)
    Cd = 1.0 / knit.course_height_at_course(course)
    out = np.zeros(course.shape)
    for _, shell, yarn, mask in fabric.material_groups(course):
        out[mask] = knit_hoop_pressure_kpa(shell, yarn, P0[mask], Cd[mask], C[mask], extrapolate=extrapolate,
                                           offset_mm=offset_mm)
    return out
