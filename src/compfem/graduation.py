"""What a stocking's result says along the leg: the pressure profile p(z) course by course, the mean
at the standards' measuring points (B, B1, C, D, E, F, G), the graduation relative to B and the class
checks of compfem.standards."""

import copy
import csv
import json
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .errors import InputError, check_range
from .observables import headline_pressure_kpa
from .results import Result
from .standards import MEASURING_POINTS, check_all
from .units import kpa_to_mmhg

#: a measuring point's pressure is the band mean over this height of fabric centred on it (mm): a few
#: courses, the size of a pressure probe's footprint, and mesh-independent like the 30 mm band
POINT_BAND_MM = 10.0
#: how far inside the stocking's cut edges a measuring point must lie (mm): the edges' own disturbance
EDGE_MARGIN_MM = 10.0
GIRTH_SAMPLE_MM = 2.0
CALF_DROP = 0.01  # C is the widest girth before the girth falls by this fraction below it (towards the knee)
#: a zone boundary whose step in the profile exceeds this fraction of B's pressure is warned about (design)
MAX_ZONE_STEP_OF_B = 0.10
_CELL_SAMPLES = np.linspace(-0.5, 0.5, 9)  # the one-unit-cell window of the smoothed profile, in cell heights
_CELL_WEIGHTS = np.r_[0.5, np.ones(7), 0.5] / 8.0  # trapezoid rule over it


def check_point_heights(points_mm):
    """{name: height mm} with names among MEASURING_POINTS and finite heights, else InputError."""
    if points_mm is None:
        return {}
    if not isinstance(points_mm, dict):
        raise InputError(f"points must be a table of measuring point = height_mm, got {points_mm!r}")
    out = {}
    for name, height in points_mm.items():
        if name not in MEASURING_POINTS:
            raise InputError(f"points: unknown measuring point {name!r}; the points are {', '.join(MEASURING_POINTS)}")
        out[name] = check_range(f"points.{name} (height mm on the leg)", height, -3000, 3000, unit="mm")
    heights = [out[n] for n in MEASURING_POINTS if n in out]
    if any(b <= a for a, b in zip(heights, heights[1:])):
        raise InputError("points must rise in the order " + " < ".join(n for n in MEASURING_POINTS if n in out)
                         + f", got {', '.join(f'{n} = {out[n]:g}' for n in MEASURING_POINTS if n in out)} mm")
    return out


def find_measuring_points(leg, low_mm=None, high_mm=None):
    """Heights (mm) of B and C found on the leg's tape girth between low_mm and high_mm (default: the
    leg's height range): B the narrowest girth in the lowest 40 % of the range, C the widest girth
    above it before the girth falls by CALF_DROP below it (towards the knee), or the top. The other points need anatomy the girth alone does
    not show: give them ([points] / points_mm). A leg without a height range (a cylinder) gives none."""
    if leg.height_range_mm is None:
        return {}
    lo, hi = leg.height_range_mm
    lo, hi = max(lo, low_mm if low_mm is not None else lo), min(hi, high_mm if high_mm is not None else hi)
    z = np.arange(lo, hi + 1e-9, GIRTH_SAMPLE_MM)
    if len(z) < 5:
        return {}
    girth = np.array([leg.girth_mm(h) for h in z])
    lower = z <= lo + 0.4 * (hi - lo)
    b = int(np.argmin(np.where(lower, girth, np.inf)))
    above = girth[b:]
    fallen = np.flatnonzero(above < (1.0 - CALF_DROP) * np.maximum.accumulate(above))  # past the calf's widest
    c = b + int(np.argmax(above[:fallen[0]] if len(fallen) else above))
    return {"B": float(z[b]), "C": float(z[c])} if c > b else {"B": float(z[b])}


def covered_mm(stocking):
    """(lowest, highest) leg height (mm) a measuring point may take: the stocking's zones less the edge margin."""
    zones = stocking.zones
    return zones[0].start_height_mm + EDGE_MARGIN_MM, zones[-1].end_height_mm - EDGE_MARGIN_MM


def transitions_mm(stocking):
    """[(zone below, zone above, lowest, highest leg height (mm))] of the ramps between a stocking's zones,
    each centred on its boundary (StockingKnit.transition_lengths_mm; a ramp of 0 courses is the boundary)."""
    zones = stocking.zones
    return [(below, above, below.end_height_mm - 0.5 * length, below.end_height_mm + 0.5 * length)
            for below, above, length in zip(zones, zones[1:], stocking.zone.transition_lengths_mm)]


def boundary_point_warnings(stocking, heights):
    """Warnings (messages) for the measuring points ({point: height mm}) whose band of POINT_BAND_MM overlaps a
    transition between two zones: the pressure read there is the ramp's, neither zone's."""
    out = []
    for name, h in heights.items():
        for below, above, low, high in transitions_mm(stocking):
            if h + 0.5 * POINT_BAND_MM > low and h - 0.5 * POINT_BAND_MM < high:
                out.append(f"point {name} at {_mm(h)} mm lies on the boundary of zones {below.name!r} and "
                           f"{above.name!r} (transition {_mm(low)}-{_mm(high)} mm): its pressure is the "
                           f"transition's, not a zone's; measure it inside a zone (its {POINT_BAND_MM:g} mm band "
                           f"clear of the transition)")
    return out


def _mm(value):
    return f"{round(float(value), 1):g}"


def measuring_point_heights(stocking, leg, given=None):
    """{point: height mm} from the ankle up: the given ones, and B and C found on the leg's girth over the
    stocking less its edges (find_measuring_points) where not given."""
    heights = {**find_measuring_points(leg, *covered_mm(stocking)), **check_point_heights(given)}
    return {name: heights[name] for name in MEASURING_POINTS if name in heights}


def cut_edge_connectors(mesh):
    """Which connectors lie within EDGE_MARGIN_MM of knit of a stocking's cut edges.

    There the helix ends and the seam's notch steps the edge: a whole tube on a taper stretches its edge courses
    past the hoop balance (the small stocking on a 128 mm leg: 1.31 at the seam's corner, 1.12 from 10 mm in).
    The yarn's range check reads the connectors inside, as a measuring point's band and the compression check do.

    Parameters
    ----------
    mesh : TubeMesh
        The knit's mesh (a sector's too: its column spans the tube's courses).

    Returns
    -------
    numpy.ndarray
        (n_connectors,) bool, True within the margin; all False on a tube with no knit clear of both margins.
    """
    Z = mesh.material_coordinates[1][mesh.connectors].mean(axis=1)
    if not Z.size:
        return np.zeros(0, bool)
    low, high = Z.min() + EDGE_MARGIN_MM, Z.max() - EDGE_MARGIN_MM
    if low > high:
        return np.zeros(len(Z), bool)
    return (Z < low) | (Z > high)


@dataclass
class StockingResult(Result):
    """A Result along a whole stocking: also the profile, the measuring points and the class checks.

    What `solve` returns for a Stocking. Its headline (``mean_pressure_kpa``) is the band mean at
    point B, what the classes are read at.

    Parameters
    ----------
    fabric : Fabric or Stocking
        The fabric solved.
    leg : Leg
        The leg it was solved on.
    positions_mm : numpy.ndarray
        (n_nodes, 3) deformed positions (mm).
    contact_pressure_kpa : numpy.ndarray
        (n_nodes,) nodal contact pressure (kPa).
    nodal_area_mm2 : numpy.ndarray
        (n_nodes,) tributary areas on the leg (mm^2).
    yarn_force_n : numpy.ndarray
        (n_connectors,) inlay-yarn forces (N).
    yarn_strain : numpy.ndarray
        (n_connectors,) inlay-yarn strains (dimensionless).
    element_fields : dict
        Per-element stretches (dimensionless) and thickness_mm (mm).
    laplace : UniformState or None
        The exact hoop balance of a uniform zone; None along a stocking.
    converged : bool
        Whether the solve converged.
    extrapolated : bool
        A yarn strain went past the curve's data.
    report : dict, optional
        What was solved and how.
    history : SlideHistory, optional
        An explicit slide's history.
    friction_force_n : numpy.ndarray, optional
        With friction, the leg's (hoop, axial) tangential force per node (N); None without.
    warnings : list of str, optional
        Implausible inputs or results.
    point_heights_mm : dict, optional
        The measuring points given, {point: height (mm on the leg)}; others are found on the leg's girth.

    See Also
    --------
    Result : The fields and band statistics it shares.
    Stocking : What it is the result of.
    """

    point_heights_mm: dict = field(default_factory=dict)

    @property
    def range_checked_yarn_strain(self):
        """The yarn strains the curve's data range is checked on (dimensionless).

        Those within EDGE_MARGIN_MM of a cut edge read 0 (`cut_edge_connectors`; the solve warns of them on
        their own).
        """
        strain = np.asarray(self.yarn_strain, float)
        edge = cut_edge_connectors(self.fabric.mesh)
        return np.where(edge, 0.0, strain) if len(edge) == len(strain) else strain

    @cached_property
    def band_mask(self):
        """A stocking's band is all of it but EDGE_MARGIN_MM at each cut edge (its band statistics and maps)."""
        low, high = self.covered_mm
        z = self.positions_mm[:, 2]
        return (z >= low - 1e-9) & (z <= high + 1e-9)

    @property
    def mean_pressure_kpa(self):
        """A stocking's headline (kPa): the band mean over POINT_BAND_MM at point B (None without B).

        What its classes are read at; the mean over the whole stocking is stocking_band_mean_pressure_kpa.
        """
        return headline_pressure_kpa(self)

    @property
    def stocking_band_mean_pressure_kpa(self):
        """The normal force over the area of the whole stocking less its cut edges (kPa): no standard reads it."""
        return Result.mean_pressure_kpa.fget(self)

    # -- along the leg -----------------------------------------------------------------------------
    def _course_rows(self):
        """(course row of each node's share, weight) pairs: node row b of an r-times refined mesh counts
        for course round(b / r), half to each neighbour when it lies midway (the trapezoid rule)."""
        mesh = self.fabric.mesh
        t = mesh.node_rows / mesh.refine
        k = np.floor(t + 0.5).astype(int)
        midway = np.abs(t - np.floor(t) - 0.5) < 1e-9
        first = (np.where(midway, k - 1, k), np.where(midway, 0.5, 1.0))
        second = (k[midway], np.full(midway.sum(), 0.5))
        nodes = (np.arange(len(t)), np.flatnonzero(midway))
        return [(n, row, w) for n, (row, w) in zip(nodes, (first, second))]

    def profile(self):
        """Compute the pressure profile course row by course row (each row follows its inlay helix once round).

        Returns
        -------
        dict
            Arrays: height_mm (mean height on the leg, mm), mean_pressure_kpa (the row's normal force over
            its area, kPa), std/min/max_pressure_kpa (of the local pressure round the leg, kPa),
            contact_fraction (dimensionless), hoop_reference_kpa (the local hoop balance on the leg's girth
            at that height, kPa).
        """
        p, area, local = self.contact_pressure_kpa, self.nodal_area_mm2, self.local_pressure
        z = self.positions_mm[:, 2]
        n_rows = int(self.fabric.mesh.node_rows.max() // self.fabric.mesh.refine) + 2
        sums = {k: np.zeros(n_rows) for k in ("w", "force", "z", "p2", "p1", "touch")}
        low, high = np.full(n_rows, np.inf), np.full(n_rows, -np.inf)
        for nodes, row, w in self._course_rows():
            wa = w * area[nodes]
            for key, value in (("w", wa), ("force", wa * p[nodes]), ("z", wa * z[nodes]), ("p1", wa * local[nodes]),
                               ("p2", wa * local[nodes] ** 2), ("touch", wa * (p[nodes] > 0))):
                sums[key] += np.bincount(row, value, minlength=n_rows)
            np.minimum.at(low, row, local[nodes])
            np.maximum.at(high, row, local[nodes])
        keep = sums["w"] > 0
        w = sums["w"][keep]
        mean_local = sums["p1"][keep] / w
        height = sums["z"][keep] / w
        return {"height_mm": height, "mean_pressure_kpa": sums["force"][keep] / w,
                "std_pressure_kpa": np.sqrt(np.maximum(sums["p2"][keep] / w - mean_local**2, 0.0)),
                "min_pressure_kpa": low[keep], "max_pressure_kpa": high[keep],
                "contact_fraction": sums["touch"][keep] / w, "hoop_reference_kpa": self.hoop_reference_kpa(height)}

    def hoop_reference_kpa(self, heights_mm):
        """Compute the local hoop balance at leg heights: the knit there on the leg's girth there.

        Parameters
        ----------
        heights_mm : array_like of float
            Heights on the leg (mm).

        Returns
        -------
        numpy.ndarray
            Pressures (kPa).
        """
        from .stocking import hoop_pressure_kpa

        knit = self.fabric.zone
        heights = np.atleast_1d(np.asarray(heights_mm, float))
        course_heights = knit.height_at_course(np.arange(knit.rows + knit.helices + 1)) + knit.lower_edge_height_mm
        course = np.interp(heights, course_heights, np.arange(len(course_heights)))
        girth = np.array([self.leg.girth_mm(h) for h in heights])
        offset = 0.5 * knit.thickness_mm if self.report.get("contact_surface") == "inner" else 0.0
        return hoop_pressure_kpa(self.fabric, course, girth, offset_mm=offset)

    @property
    def covered_mm(self):
        """(low, high) heights (mm) the stocking gives pressure over: its zones less EDGE_MARGIN_MM at each cut edge."""
        return covered_mm(self.fabric)

    def point_heights(self):
        """Return the heights of the measuring points this result reports.

        Returns
        -------
        dict
            {point: height (mm)}, given or found on the leg's girth.
        """
        return dict(self._memo("heights", lambda: measuring_point_heights(self.fabric, self.leg, self.point_heights_mm)))

    def _memo(self, name, compute):
        """compute() once per given point heights (a result's summary asks for its points many times)."""
        key = (name, json.dumps(self.point_heights_mm or {}, sort_keys=True))
        memo = self.__dict__.setdefault("_point_memo", {})
        if key not in memo:
            memo[key] = compute()
        return memo[key]

    def point_pressure(self, height_mm):
        """Pressure statistics over POINT_BAND_MM of fabric centred on a leg height.

        Parameters
        ----------
        height_mm : float
            The height on the leg (mm).

        Returns
        -------
        tuple of float
            (band mean, std of the local pressure, its min, its max), all kPa.
        """
        z = self.positions_mm[:, 2]
        band = np.abs(z - height_mm) <= 0.5 * POINT_BAND_MM + 1e-9
        weights = self.weights_in_band(band)
        mean = self._stats(weights, local=False)[0]
        std = self._stats(weights)[1]
        local = self.local_pressure[band]
        return mean, std, float(local.min()), float(local.max())

    def points(self):
        """Report each measuring point on the stocking.

        A point outside the stocking (less EDGE_MARGIN_MM) is listed with "outside": true and no pressure.

        Returns
        -------
        dict
            {point: {height_mm (mm), zone, girth_mm (mm), mean_pressure_kpa (kPa) and _mmhg (mmHg, the band
            mean over POINT_BAND_MM), std/min/max_pressure_kpa (kPa), hoop_reference_kpa (kPa),
            max_yarn_strain, extrapolated, ratio_to_B}} (a copy).
        """
        return copy.deepcopy(self._memo("points", self._points))  # a copy: callers may change it

    def _points(self):
        low, high = self.covered_mm
        out = {}
        for name, h in self.point_heights().items():
            if not low <= h <= high:
                out[name] = {"height_mm": h, "outside": True,
                             "note": f"outside the stocking's {low:g}-{high:g} mm (its zones less {EDGE_MARGIN_MM:g} mm at each edge)"}
                continue
            mean, std, pmin, pmax = self.point_pressure(h)
            k = int(self.fabric.zone.zone_index_at_height(h))
            strain, past = self.point_yarn_strain(h, k)
            out[name] = {"height_mm": h, "zone": self.fabric.zones[k].name, "girth_mm": self.leg.girth_mm(h),
                         "mean_pressure_kpa": mean, "mean_pressure_mmhg": kpa_to_mmhg(mean), "std_pressure_kpa": std,
                         "min_pressure_kpa": pmin, "max_pressure_kpa": pmax,
                         "hoop_reference_kpa": float(self.hoop_reference_kpa(h)[0]), "max_yarn_strain": strain,
                         "extrapolated": past}
        if "B" in out and not out["B"].get("outside"):
            pB = out["B"]["mean_pressure_kpa"]
            for entry in out.values():
                if "mean_pressure_kpa" in entry:
                    entry["ratio_to_B"] = entry["mean_pressure_kpa"] / pB if pB > 0 else None
        return out

    def point_yarn_strain(self, height_mm, zone_index):
        """Largest inlay-yarn strain over POINT_BAND_MM of fabric centred on a height, and if it is past the data.

        Parameters
        ----------
        height_mm : float
            The height on the leg (mm).
        zone_index : int
            The zone the height lies in (count from the ankle, 0 first), whose yarn curve is read.

        Returns
        -------
        strain : float or None
            The largest strain (dimensionless); None without connectors there.
        past : bool
            True if it lies past the data of the zone's yarn curve (the point's pressure then rests on an
            extrapolated curve).
        """
        strain = np.asarray(self.yarn_strain, float)
        pairs = self.fabric.mesh.connectors
        if not strain.size or len(pairs) != len(strain):
            return None, False
        middle = self.positions_mm[pairs, 2].mean(axis=1)
        band = np.abs(middle - height_mm) <= 0.5 * POINT_BAND_MM + 1e-9
        if not band.any():
            return None, False
        yarn = self.fabric.zone_yarn(zone_index)
        return float(strain[band].max()), yarn is not None and yarn.past_data(strain[band])

    def round_profile(self):
        """Compute the profile graduation is checked on: averaged round the leg per course row, smoothed over one cell.

        The mean of `profile`'s mean_pressure_kpa, linear between rows, over the local course height 1/Cd
        centred on each row, on the stocking less its EDGE_MARGIN_MM edges.

        Returns
        -------
        dict
            Arrays height_mm (mm, rising), pressure_kpa (kPa), pressure_mmhg (mmHg).
        """
        prof = self.profile()
        z, p = prof["height_mm"], prof["mean_pressure_kpa"]
        order = np.argsort(z)
        z, p = z[order], p[order]
        cell = 1.0 / np.asarray(self.fabric.zone.course_density_at(z), float)
        samples = z[:, None] + cell[:, None] * _CELL_SAMPLES[None, :]
        smooth = np.interp(samples, z, p) @ _CELL_WEIGHTS
        low, high = self.covered_mm
        keep = (z >= low - 1e-9) & (z <= high + 1e-9)
        return {"height_mm": z[keep], "pressure_kpa": smooth[keep], "pressure_mmhg": kpa_to_mmhg(smooth[keep])}

    def profile_from_B(self, B_height_mm=None):
        """Return `round_profile` from B's height upward (its first entry interpolated at B), for the profile checks.

        Parameters
        ----------
        B_height_mm : float, optional
            B's height (mm); default the points' B.

        Returns
        -------
        dict or None
            {"height_mm" (mm), "pressure_mmhg" (mmHg), "smoothing", "zones"}; None without B on the stocking.
        """
        if B_height_mm is None:
            B = self.points().get("B", {})
            if "mean_pressure_kpa" not in B:
                return None
            B_height_mm = B["height_mm"]
        prof = self.round_profile()
        z, p = prof["height_mm"], prof["pressure_mmhg"]
        above = z > B_height_mm
        return {"height_mm": np.r_[B_height_mm, z[above]], "pressure_mmhg": np.r_[np.interp(B_height_mm, z, p), p[above]],
                "smoothing": "pressure averaged round the leg course by course, smoothed over one unit cell of height",
                "zones": [(z.name, z.start_height_mm, z.end_height_mm) for z in self.fabric.zones]}

    def zone_steps(self):
        """Measure the pressure step at each zone boundary.

        A step above MAX_ZONE_STEP_OF_B of B is a visible ring on the leg.

        Returns
        -------
        list of dict
            Per boundary: height_mm (mm), the zones, below/above_height_mm (mm, one unit cell past the
            transition ramp), below/above_mmhg (mmHg, the smoothed profile there), step_mmhg (above - below,
            mmHg), step_of_B (dimensionless; None without B).
        """
        prof, knit = self.round_profile(), self.fabric.zone
        z, p = prof["height_mm"], prof["pressure_mmhg"]
        points = self.points()
        pB = points.get("B", {}).get("mean_pressure_mmhg")
        zones = self.fabric.zones
        out = []
        if z.size < 2:
            return out
        for k, width in enumerate(knit.transition_lengths_mm):
            boundary = zones[k + 1].start_height_mm
            below_mm = boundary - 0.5 * width - zones[k].cell_height_mm
            above_mm = boundary + 0.5 * width + zones[k + 1].cell_height_mm
            lo, hi = np.interp([below_mm, above_mm], z, p)
            out.append({"height_mm": boundary, "zones": [zones[k].name, zones[k + 1].name],
                        "below_height_mm": below_mm, "above_height_mm": above_mm, "below_mmhg": float(lo),
                        "above_mmhg": float(hi), "step_mmhg": float(hi - lo),
                        "step_of_B": float(abs(hi - lo) / pB) if pB else None})
        return out

    def classes(self):
        """Check every standard on the points' pressures and the profile from B upward.

        Returns
        -------
        dict or None
            {standard key: its check (class and graduation verdicts)}; None without B.
        """
        found = self.points()
        points = {k: v["mean_pressure_mmhg"] for k, v in found.items() if "mean_pressure_mmhg" in v}
        if "B" not in points:
            return None
        return check_all(points, self.profile_from_B(found["B"]["height_mm"]))

    def write_export_files(self, folder):
        """Write a stocking's own files of an export (`Result.export` calls it).

        Its pressure profile along the leg (pressure_profile.png) and the measuring points (points.json,
        points.csv).

        Parameters
        ----------
        folder : pathlib.Path
            The folder to write into.
        """
        plot_profile(self, folder / "pressure_profile.png")
        points = self.points()
        (folder / "points.json").write_text(json.dumps(points, indent=2))
        with open(folder / "points.csv", "w", newline="") as f:
            csv.writer(f).writerows(points_table_rows(points))

    def profile_figure(self, standard=None):
        """The figure of pressure_profile.png (profile_figure).

        Parameters
        ----------
        standard : str, optional
            the class standard whose class at B is shaded (default standards.DEFAULT_STANDARD)

        Returns
        -------
        matplotlib.figure.Figure
        """
        return profile_figure(self, standard)

    def zone_table(self):
        """Tabulate the zones.

        Returns
        -------
        list of dict
            Per zone: name, start/end_height_mm (mm), initial_perimeter_mm (mm), course_density_per_mm
            (courses per mm), middle_height_mm (mm), middle_pressure_kpa (kPa, the band mean there).
        """
        rows = []
        for z in self.fabric.zones:
            middle = 0.5 * (z.start_height_mm + z.end_height_mm)
            rows.append({"name": z.name, "start_height_mm": z.start_height_mm, "end_height_mm": z.end_height_mm,
                         "initial_perimeter_mm": z.initial_perimeter_mm, "course_density_per_mm": z.course_density_per_mm,
                         "middle_height_mm": middle, "middle_pressure_kpa": self.point_pressure(middle)[0]})
        return rows

    @property
    def point_band_mm(self):
        """The height of fabric (mm) a measuring point's pressure is the band mean over (POINT_BAND_MM)."""
        return POINT_BAND_MM


def points_table_rows(points):
    """The points dict as CSV rows (name first), for result exports."""
    keys = ["height_mm", "zone", "girth_mm", "mean_pressure_kpa", "mean_pressure_mmhg", "std_pressure_kpa",
            "min_pressure_kpa", "max_pressure_kpa", "hoop_reference_kpa", "ratio_to_B", "max_yarn_strain", "extrapolated"]
    return [["point"] + keys] + [[name] + [entry.get(k, "") for k in keys] for name, entry in points.items()]


def profile_figure(res, standard=None):
    """The figure of pressure_profile.png (see plot_profile), titled with the headline (B's height, girth and
    pressure), the legend below the axes (it covers no data)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .observables import headline_label
    from .standards import DEFAULT_STANDARD, standard as standard_of
    from .units import mmhg_to_kpa

    prof, points = res.profile(), res.points()
    fig, ax = plt.subplots(figsize=(5.2, 7.4), layout="constrained")
    z, p, s = prof["height_mm"], prof["mean_pressure_kpa"], prof["std_pressure_kpa"]
    std = standard_of(standard or DEFAULT_STANDARD)
    if "B" in points and "mean_pressure_mmhg" in points["B"]:
        name = std.compression_class(points["B"]["mean_pressure_mmhg"])
        if name is not None:  # the class B falls in, its range over the whole height (the class is read at B)
            low, high = std.classes_mmhg[name]
            ax.axvspan(mmhg_to_kpa(low), mmhg_to_kpa(high if high is not None else 1.3 * low), color="tab:green",
                       alpha=0.10, lw=0, label=f"range of {std.name} class {name}, the class at B")
    ax.fill_betweenx(z, p - s, p + s, color="tab:blue", alpha=0.25, label="spread round the leg (1 std)")
    ax.plot(p, z, color="tab:blue", lw=1.2, label="band mean per course row")
    ax.plot(prof["hoop_reference_kpa"], z, "k--", lw=0.8, label="local hoop balance")
    for name, entry in points.items():
        if "mean_pressure_kpa" in entry:
            ax.plot(entry["mean_pressure_kpa"], entry["height_mm"], "o", color="tab:red")
            ax.annotate(name, (entry["mean_pressure_kpa"], entry["height_mm"]), textcoords="offset points", xytext=(6, 2))
    for zone in res.fabric.zones[1:]:
        ax.axhline(zone.start_height_mm, color="0.6", lw=0.6, ls=":")
    ax.set_xlabel("interface pressure (kPa)")
    ax.set_ylabel("height on the leg (mm)")
    fig.suptitle(headline_label(res), fontsize=9)  # above the mmHg axis (an axes' title would overlap it)
    top = ax.secondary_xaxis("top", functions=(kpa_to_mmhg, mmhg_to_kpa))
    top.set_xlabel("mmHg")
    ax.set_xlim(0, 1.15 * float(np.percentile(p, 99)))
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncols=1, frameon=False)
    ax.grid(alpha=0.3)
    return fig


def plot_profile(res, path, standard=None):
    """The pressure profile p(z) along the stocking (band mean per course row, the spread round the leg
    shaded), the measuring points, the range of the class at B of `standard` (default
    standards.DEFAULT_STANDARD) shaded over the height, the hoop balance dashed; mmHg beside kPa; titled with
    the headline."""
    import matplotlib.pyplot as plt

    fig = profile_figure(res, standard)
    fig.savefig(path, dpi=120)
    plt.close(fig)

