"""Inverse design: the knitting widths (P0, or course densities) of a stocking's zones that give target
pressures at the measuring points on a leg. The hoop balance gives the first guess zone by zone; a
secant on the FE's own point pressures then corrects each zone until every target is met within the
tolerance (the zones couple only through their transitions, so one secant per zone converges).

Before designing, the targets are read against the standard's classes (default RAL): a target at B
within the tolerance of a class limit is moved inside the class (exact=True keeps it), and a target
outside every class, a reversed graduation (C above B) or a ratio to B above a sourced rule is warned
about. What was designed is reported with each point's class or rule margin, the standard's profile
checks (compfem.standards) and a warning for each zone boundary whose step exceeds 10 % of B."""

import math
import time
import warnings
from dataclasses import dataclass, field

from . import plausibility
from .observables import EXTRAPOLATED_FOOTNOTE, extrapolated_note, point_extrapolated_note
from .errors import ConvergenceError, InputError, check_range
from .graduation import EDGE_MARGIN_MM, MAX_ZONE_STEP_OF_B, covered_mm, measuring_point_heights
from .plausibility import PlausibilityWarning
from .solvers.static import solve
from .standards import (DEFAULT_STANDARD, MEASURING_POINTS, STANDARDS, class_text, graduation_hint, near,
                        standard as standard_of, verdict_text)
from .stocking import knit_hoop_pressure_kpa
from .units import kpa_to_mmhg, mmhg_to_kpa

VARIABLES = ("initial_perimeter_mm", "course_density_per_mm")
VARIABLE_WORDS = {"initial_perimeter_mm": ("P0", "mm"), "course_density_per_mm": ("Cd", "/mm")}
DEFAULT_TOLERANCE = 0.005  # relative, on each target point's band mean


@dataclass
class Design:
    """What `design` found: the designed stocking, its FE result, the targets and the pressures reached.

    Parameters
    ----------
    stocking : Stocking
        The designed stocking.
    result : StockingResult
        Its FE result on the leg.
    targets_kpa : dict
        {point: target (kPa)} (a target moved inside a class, as moved).
    point_heights_mm : dict
        {point: height (mm on the leg)} of the targets.
    vary : str
        What was varied: "initial_perimeter_mm" or "course_density_per_mm".
    iterations : list of dict, optional
        Per iteration: the varied values (mm or courses per mm) and the point pressures (kPa).
    wall_time_s : float, optional
        Wall time of the design (s).
    solves : int, optional
        FE solves (count).
    standard : str, optional
        The key of the standard it was read against.
    moved_targets : dict, optional
        The targets moved inside a class: {point: {given_kpa, moved_kpa, reason}} (kPa).
    warnings : list of str, optional
        Its warnings (each also issued as a PlausibilityWarning).
    designed_zones : tuple of str, optional
        The names of the zones with a target (the others kept their values).
    """

    stocking: object
    result: object
    targets_kpa: dict
    point_heights_mm: dict
    vary: str
    iterations: list = field(default_factory=list)
    wall_time_s: float = 0.0
    solves: int = 0
    standard: str = DEFAULT_STANDARD
    moved_targets: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    designed_zones: tuple = ()  # the names of the zones with a target (the others kept their values)

    @property
    def reached_kpa(self):
        """The band mean reached at each target point, {point: kPa}."""
        points = self.result.points()
        return {name: points[name]["mean_pressure_kpa"] for name in self.targets_kpa}

    @property
    def margins(self):
        """Relative error of each target point's pressure, reached / target - 1 (dimensionless)."""
        return {name: self.reached_kpa[name] / target - 1 for name, target in self.targets_kpa.items()}

    def points(self):
        """Report each measuring point of the designed stocking against its target and the design's standard.

        Returns
        -------
        dict
            {point: {height_mm, girth_mm (mm), reached_mmhg, target_mmhg (mmHg, or None), ratio_to_B, and at B
            the class (``classify``'s one answer) and class_margin_mmhg (mmHg, to the nearest edge of the
            class interval; negative outside every class), elsewhere each sourced ratio rule's max_ratio and
            ratio_margin (max_ratio - ratio)}}.
        """
        std = standard_of(self.standard)
        found = self.result.points()
        out = {}
        for name, p in found.items():
            if "mean_pressure_kpa" not in p:
                continue
            entry = {"height_mm": p["height_mm"], "girth_mm": p["girth_mm"], "reached_mmhg": p["mean_pressure_mmhg"],
                     "ratio_to_B": p.get("ratio_to_B"),
                     "target_mmhg": kpa_to_mmhg(self.targets_kpa[name]) if name in self.targets_kpa else None}
            if name == "B":
                entry.update({"class": std.classify(p["mean_pressure_mmhg"]),
                              "class_margin_mmhg": std.margin_mmhg(p["mean_pressure_mmhg"])})
                entry.update(published_margin(std, p["mean_pressure_mmhg"]))
            else:
                rules = [r for r in std.rules if r.kind == "max_ratio" and r.status != "unsourced" and name in r.points]
                if rules and entry["ratio_to_B"] is not None:
                    entry.update({"max_ratio": rules[0].max_ratio, "ratio_margin": rules[0].max_ratio - entry["ratio_to_B"]})
            out[name] = entry
        return out

    def checks(self):
        """Check every standard on what was designed (its points and its profile from B upward).

        Returns
        -------
        dict or None
            {standard key: its check}, as `StockingResult.classes`; None without B.
        """
        return self.result.classes()

    def zone_steps(self):
        """Measure the designed profile's step at each zone boundary.

        Returns
        -------
        list of dict
            As `StockingResult.zone_steps` (heights mm, pressures mmHg).
        """
        return self.result.zone_steps()

    def summary(self):
        """Return the design as a JSON-ready dict (what ``compfem design --json`` writes).

        Returns
        -------
        dict
            vary, the zones, the targets (kPa and mmHg, reached, relative error), the standard, moved
            targets, points, classes, zone steps, warnings, iterations, FE solves, wall_time_s (s).
        """
        return {"vary": self.vary, "zones": [{"name": z.name, self.vary: getattr(z, self.vary), **self._kept(z.name)}
                                             for z in self.stocking.zones],
                "targets": {name: {"height_mm": self.point_heights_mm[name], "target_kpa": t,
                                   "target_mmhg": kpa_to_mmhg(t), "reached_kpa": self.reached_kpa[name],
                                   "reached_mmhg": kpa_to_mmhg(self.reached_kpa[name]), "relative_error": self.margins[name]}
                            for name, t in self.targets_kpa.items()},
                "standard": self.standard, "moved_targets": self.moved_targets, "points": self.points(),
                "classes": self.checks(), "zone_steps": self.zone_steps(), "warnings": list(self.warnings),
                "extrapolated": bool(self.result.extrapolated), "yarn_past_data": self.result.yarn_past_data(),
                "iterations": len(self.iterations), "fe_solves": self.solves, "wall_time_s": self.wall_time_s,
                "history": self.iterations}

    def _kept(self, name):
        """{"designed": True} for a zone with a target, else designed False and kept "no target in this zone"."""
        return {"designed": True} if name in self.designed_zones else {"designed": False, "kept": "no target in this zone"}

    def text(self):
        """Return the lines ``compfem design`` prints.

        The zones, the targets reached, each point's class or rule margin, every standard's class at B and
        graduation verdict (its profile checks), the zone steps.

        Returns
        -------
        list of str
            The lines.
        """
        std = standard_of(self.standard)
        label = VARIABLE_WORDS[self.vary]
        lines = [f"zone {z.name:>8s}  {self.vary} = {getattr(z, self.vary):.4g} {label[1]}"
                 + ("" if z.name in self.designed_zones else "  kept (no target in this zone)") for z in self.stocking.zones]
        for name, moved in self.moved_targets.items():
            lines.append(f"  note: {moved['reason']}")
        for name, t in self.targets_kpa.items():
            reached = self.reached_kpa[name]
            lines.append(f"  {name}: target {kpa_to_mmhg(t):.2f} mmHg ({t:.4f} kPa), reached {kpa_to_mmhg(reached):.2f} "
                         f"mmHg ({reached:.4f} kPa, {100 * self.margins[name]:+.2f} %)")
        lines.append(f"  {'point':>5s} {'z mm':>6s} {'girth':>6s} {'mmHg':>6s} {'/B':>5s}  {std.name}")
        solved = self.result.points()
        for name, p in self.points().items():
            if name == "B":
                margin = p["class_margin_mmhg"]
                where = ("class " + p["class"] + (f", {p['published_text']}" if "published_text" in p else ", open above")
                         if margin >= 0 and p["class"] in std.classes_mmhg else f"{p['class']}, {-margin:.2f} mmHg from the nearest class")
            elif "max_ratio" in p:
                where = (f"ratio {p['ratio_to_B']:.2f} {'<=' if p['ratio_margin'] >= 0 else '>'} {p['max_ratio']:.2f} "
                         f"(margin {p['ratio_margin']:+.2f})")
            else:
                where = "no ratio limit sourced here (only the profile rule applies)"
            mark = " *" if solved[name].get("extrapolated") else ""
            lines.append(f"  {name:>5s} {p['height_mm']:6.0f} {p['girth_mm']:6.1f} {p['reached_mmhg']:6.2f} "
                         f"{p['ratio_to_B'] or 0:5.2f}  {where}{mark}")
        hints = []
        for key, check in (self.checks() or {}).items():
            if key in STANDARDS:
                lines.append(f"  {check['standard']}: {class_text(check)}; {verdict_text(check)}"
                             + point_extrapolated_note(solved))
                hints.append(graduation_hint(check))
        if any(hints):
            lines.append(f"  hint: {next(h for h in hints if h)}")
        for step in self.zone_steps():
            ratio = (f" (a step of {near(step['step_of_B'], MAX_ZONE_STEP_OF_B)} x B)"
                     if step["step_of_B"] is not None else "")
            lines.append(f"  zone boundary {step['zones'][0]} | {step['zones'][1]} at {step['height_mm']:.1f} mm: "
                         f"{step['below_mmhg']:.1f} -> {step['above_mmhg']:.1f} mmHg{ratio}")
        if any(p.get("extrapolated") for p in solved.values()):
            lines.append("  " + EXTRAPOLATED_FOOTNOTE)
        lines.append(f"{self.solves} FE solve{'s' if self.solves != 1 else ''}, {self.wall_time_s:.1f} s"
                     + extrapolated_note(self.result))
        return lines


def parse_targets(texts):
    """--target values (each 'B=25mmHg' or 'C=2.1kPa') -> {point: pressure kPa}; InputError for a point given twice."""
    out, given = {}, {}
    for text in texts:
        name, value = parse_target(text)
        if name in out:
            raise InputError(f"--target {name} is given twice ({given[name]}, {text}): one target per point")
        out[name], given[name] = value, text
    return out


def parse_target(text):
    """'B=25mmHg' or 'C=2.1kPa' -> (point, pressure kPa)."""
    if not isinstance(text, str) or "=" not in text:
        raise InputError(f"--target must look like B=25mmHg or C=2.1kPa, got {text!r}")
    name, value = (t.strip() for t in text.split("=", 1))
    unit = "mmhg" if value.lower().endswith("mmhg") else "kpa" if value.lower().endswith("kpa") else None
    if unit is None:
        raise InputError(f"--target {text}: give the unit, mmHg or kPa (e.g. {name}=25mmHg)")
    digits = value[:-4] if unit == "mmhg" else value[:-3]
    try:
        number = float(digits)
    except ValueError:
        raise InputError(f"--target {text}: {digits!r} is not a number") from None
    number = check_range(f"target at {name} ({unit})", number, 0, 1000 if unit == "mmhg" else 150, low_open=True)
    return name, mmhg_to_kpa(number) if unit == "mmhg" else number


def _point_heights(stocking, leg, targets, points_mm):
    heights = measuring_point_heights(stocking, leg, points_mm)
    for name in targets:
        if name not in MEASURING_POINTS:
            raise InputError(f"target point {name!r} is not a measuring point ({', '.join(MEASURING_POINTS)})")
        if name not in heights:
            raise InputError(f"target {name}: its height is not known; give it ([points] {name} = height_mm)")
    return heights


def _zone_of_targets(stocking, targets, heights):
    """{zone index: target point}: each target lies in one zone, at most one target per zone."""
    out = {}
    for name in targets:
        k = int(stocking.zone.zone_index_at_height(heights[name]))
        z = stocking.zones[k]
        low, high = covered_mm(stocking)
        if not low <= heights[name] <= high:
            raise InputError(f"target {name} at {heights[name]:g} mm lies outside the stocking less its "
                             f"{EDGE_MARGIN_MM:g} mm edges ({low:g}-{high:g} mm)")
        if k in out:
            raise InputError(f"targets {out[k]} and {name} both lie in zone {z.name!r}: one target per zone "
                             "(split the zone to give each its own)")
        out[k] = name
    return out


def _hoop(stocking, k, value, vary, girth):
    """The hoop balance (kPa) of zone k with its varied input at `value`, on a section of the girth (mm)."""
    z = stocking.zones[k].replace(**{vary: float(value)})
    return float(knit_hoop_pressure_kpa(stocking.zone_shell(k), stocking.zone_yarn(k), z.initial_perimeter_mm,
                                        z.course_density_per_mm, girth))


def first_guess(stocking, k, target_kpa, girth_mm, vary):
    """The zone's varied input (P0 mm or Cd /mm) whose hoop balance on the girth gives the target; InputError
    naming why a target cannot be reached."""
    from scipy.optimize import brentq

    zone = stocking.zones[k]
    yarn = stocking.zone_yarn(k)
    if vary == "initial_perimeter_mm":
        max_strain = yarn.max_strain if yarn is not None else 10.0
        lo, hi = girth_mm / (1 + max_strain), girth_mm * (1 - 1e-9)
        p_max = _hoop(stocking, k, lo, vary, girth_mm)
        if target_kpa >= p_max:
            raise InputError(f"target {kpa_to_mmhg(target_kpa):.1f} mmHg in zone {zone.name!r} (girth {girth_mm:.0f} mm) "
                             f"is out of reach: it needs a yarn strain beyond its data; the tightest knit the data "
                             f"allow (P0 {lo:.1f} mm, yarn strain {max_strain:.3g}) gives at most "
                             f"{kpa_to_mmhg(p_max):.2f} mmHg there: lower the target, or use a stiffer yarn")
        return brentq(lambda P0: _hoop(stocking, k, P0, vary, girth_mm) - target_kpa, lo, hi, xtol=1e-6)
    shell_only = _hoop(stocking, k, 1e-9, vary, girth_mm)
    per_cd = _hoop(stocking, k, 1.0, vary, girth_mm) - shell_only
    if per_cd <= 0:
        raise InputError(f"zone {zone.name!r}: P0 {zone.initial_perimeter_mm:g} mm is not below the girth "
                         f"{girth_mm:.0f} mm there, so no course density gives a pressure (no contact)")
    cd = (target_kpa - shell_only) / per_cd
    if cd <= 0:
        raise InputError(f"zone {zone.name!r}: the shell alone gives {kpa_to_mmhg(shell_only):.1f} mmHg, more than the "
                         f"target {kpa_to_mmhg(target_kpa):.1f} mmHg: no course density reaches it")
    return cd


def published_margin(std, pressure_mmhg):
    """{published_margin_mmhg, published_text}: a pressure's distance (mmHg) to the nearest published limit of
    its class (std.published_mmhg; positive inside the published band, negative in the rounding half-step
    outside it), e.g. "0.23 mmHg above the published 23"; {} outside every class or in an open-topped class
    far above its floor."""
    name = std.compression_class(pressure_mmhg)
    if name is None or name not in std.published_mmhg:
        return {}
    low, high = std.published_mmhg[name]
    if high is None or pressure_mmhg - low <= high - pressure_mmhg:
        margin, text = pressure_mmhg - low, f"the published {low:g}"
        side = "above" if margin >= 0 else "below"
    else:
        margin, text = high - pressure_mmhg, f"the published {high:g}"
        side = "below" if margin >= 0 else "above"
    return {"published_margin_mmhg": margin, "published_text": f"{abs(margin):.2f} mmHg {side} {text}"}


def class_safe_target(std, target_mmhg, tolerance):
    """(target mmHg, reason or None): a target at B in a class (or, outside every class, within `tolerance`
    (relative) of the nearest class's interval) that lies within the tolerance of, or outside, that class's
    PUBLISHED band (std.published_mmhg: RAL II 23-32 mmHg, not the classification interval 22.5-32.5 mmHg
    that a measured pressure is classed by) moved inside the published band so that every pressure within
    the tolerance of it is in the band with as much to spare; the target itself where no published limit is
    that near. InputError if the published band is too narrow for the tolerance."""
    name = std.compression_class(target_mmhg)
    band = tolerance * target_mmhg
    if name is None:  # below, between or above: the class of the nearest limit, if it is within the tolerance
        near_limits = [(abs(target_mmhg - edge), k) for k, (low, high) in std.classes_mmhg.items()
                       for edge in (low, high) if edge is not None and abs(target_mmhg - edge) <= band]
        if not near_limits:
            return target_mmhg, None
        name = min(near_limits)[1]
    low, high = std.published_mmhg.get(name, std.classes_mmhg[name])
    lowest, highest = low / (1 - 2 * tolerance), (math.inf if high is None else high / (1 + 2 * tolerance))
    if lowest > highest:
        raise InputError(f"target B {target_mmhg:.2f} mmHg: {std.name} class {name} (published {low:g}-{high:g} mmHg) "
                         f"is too narrow for the design tolerance {100 * tolerance:g} %: give a smaller tolerance or --exact")
    if target_mmhg - low <= band:
        where, moved = f"published lower limit {low:g} mmHg", lowest
    elif high is not None and high - target_mmhg <= band:
        where, moved = f"published upper limit {high:g} mmHg", highest
    else:
        return target_mmhg, None
    outside = target_mmhg < low or (high is not None and target_mmhg > high)
    side = (("below" if target_mmhg < low else "above") if outside
            else f"within the design tolerance ({100 * tolerance:g} %, {band:.2f} mmHg) of")
    published = f"{low:g}-{high:g} mmHg" if high is not None else f"from {low:g} mmHg"
    return moved, (f"target B {target_mmhg:.2f} mmHg lies {side} {std.name} class {name}'s {where}: designed for "
                   f"{moved:.2f} mmHg instead, inside the class's published band {published} with the design "
                   f"tolerance {100 * tolerance:g} % to spare (a measured pressure is classed to the table's rounding "
                   f"step, {std.resolution_mmhg:g} mmHg; --exact, exact=True, keeps the target as given)")


def target_warnings(targets_kpa, std):
    """Warnings about the targets themselves, before designing: B's target outside every class of the
    standard (below, between two classes, above), a reversed graduation (a point's target above the one
    below it, C/B > 1) and a ratio to B above a sourced rule of the standard."""
    out = []
    mmhg = {n: kpa_to_mmhg(targets_kpa[n]) for n in MEASURING_POINTS if n in targets_kpa}
    if "B" in mmhg and std.classes_mmhg:
        answer = std.classify(mmhg["B"])
        if answer not in std.classes_mmhg:
            bands = ", ".join(f"{k} {lo:g}-{hi:g}" if hi is not None else f"{k} from {lo:g}"
                              for k, (lo, hi) in std.classes_mmhg.items())
            what = ("above every class" if answer.startswith("above") else
                    "below every class" if answer.startswith("below") else answer.replace("between", "between classes"))
            out.append(f"target B {mmhg['B']:.2f} mmHg is {what} of {std.name} ({bands} mmHg): the stocking "
                       "designed to it will have no class there")
    names = list(mmhg)
    for lower, upper in zip(names, names[1:]):
        if mmhg[upper] > mmhg[lower]:
            out.append(f"targets: {upper} {mmhg[upper]:.2f} mmHg is above {lower} {mmhg[lower]:.2f} mmHg "
                       f"({upper}/{lower} {mmhg[upper] / mmhg[lower]:.2f} > 1): a reversed graduation (compression "
                       "stockings fall in pressure from the ankle up)")
    if "B" in mmhg:
        for rule in std.rules:
            if rule.kind != "max_ratio" or rule.status == "unsourced":
                continue
            for name in rule.points:
                if name in mmhg and mmhg[name] / mmhg["B"] > rule.max_ratio:
                    out.append(f"targets: {name}/B = {mmhg[name] / mmhg['B']:.2f} is above {std.name}'s "
                               f"{rule.max_ratio:.2f} at {name} (a sourced {rule.status} of the standard: compfem/data/standards.toml)")
    return out


def computed_warnings(messages, designed, vary):
    """The designed result's warnings, said as computed: a zone's P0 or Cd (and the hoop strain from a P0)
    that `design` computed is no input the user could have mistyped (designed: {zone name: (point,
    target mmHg)})."""
    word, _ = VARIABLE_WORDS[vary]
    out = []
    for message in messages:
        for zone, (point, target) in designed.items():
            prefix = f"zone {zone!r}: "
            about = vary in message or (vary == "initial_perimeter_mm" and "hoop strain" in message)
            if message.startswith(prefix) and about:
                body = message[len(prefix):].rsplit(": ", 1)[0]
                message = (f"{prefix}computed by design for the target {point} {target:.1f} mmHg: {body}: the target "
                           f"is hard to knit with this yarn by varying {word}; lower it, or vary "
                           f"{'course_density_per_mm' if vary == 'initial_perimeter_mm' else 'initial_perimeter_mm'}")
                break
        else:
            if message.startswith("band mean pressure"):
                message = "computed: " + message
        out.append(message)
    return out


def step_warnings(steps, max_step_of_B=MAX_ZONE_STEP_OF_B):
    """Warnings for the zone boundaries whose step in the designed profile exceeds max_step_of_B of B."""
    return [f"computed: the designed profile steps from {s['below_mmhg']:.1f} to {s['above_mmhg']:.1f} mmHg at the "
            f"zone boundary {s['zones'][0]} | {s['zones'][1]} ({s['height_mm']:.1f} mm), a step of "
            f"{near(s['step_of_B'], max_step_of_B)} x B, more than {100 * max_step_of_B:g} % of B: a ring on the leg. "
            "Within a zone of constant P0 the pressure rises with the girth (a linear yarn gives p = 2 pi k "
            "(1/P0 - 1/girth)), so where the leg widens the knit must be graded along it (zones of a few mm to a "
            "few cm, each its own P0: the graduation hint says how long); a handful of zones, a moved boundary or "
            "a longer transition will not pass the course-by-course check at 2 % of B"
            for s in steps if s["step_of_B"] is not None and s["step_of_B"] > max_step_of_B]


def _knit(stocking, zones, x, owners, targets, vary):
    """The stocking with the designed zones; InputError in the designer's words when the knit cannot be built."""
    try:
        return stocking.with_zones(zones)
    except InputError as exc:
        word, unit = VARIABLE_WORDS[vary]
        needs = ", ".join(f"target {owners[k]} {kpa_to_mmhg(targets[owners[k]]):.1f} mmHg needs {word} "
                          f"{float(v):.3g} {unit} in zone {stocking.zones[k].name!r}" for k, v in x.items())
        others = ", ".join(f"{z.name} {getattr(z, vary):.3g} {unit}" for k, z in enumerate(stocking.zones) if k not in x)
        why = ("a knit whose cells would be more than 8 times higher than wide beside the other zones"
               + (f" ({others})" if others else "") if "higher than wide" in str(exc) else f"a knit that cannot be built ({exc})")
        other = "course_density_per_mm" if vary == "initial_perimeter_mm" else "initial_perimeter_mm"
        raise InputError(f"the targets are out of reach by varying {vary}: {needs}, {why}; lower the target or "
                         f"vary {other}") from None


def design(stocking, leg, targets, *, vary="initial_perimeter_mm", points_mm=None, tolerance=DEFAULT_TOLERANCE,
           max_iterations=10, standard=DEFAULT_STANDARD, exact=False, **solve_keywords):
    """Design a stocking's zones for target pressures at measuring points (inverse design).

    Each targeted zone's `vary` ("initial_perimeter_mm" or "course_density_per_mm") is set by secant
    steps, started from the hoop balance, until the FE band mean at each target point is within
    `tolerance` of its target. Zones without a target keep their values. Read against the `standard`:
    a target at B within the tolerance of a class limit is moved inside the class unless `exact`
    (``Design.moved_targets`` says so); targets outside every class or against the graduation are
    warned about before designing, and what was designed is checked (``Design.points()``,
    ``.checks``, ``.zone_steps``, ``.warnings``).

    Parameters
    ----------
    stocking : Stocking
        The stocking to design (its zones' other values are kept).
    leg : Leg
        The leg it is designed on (lengths in mm).
    targets : dict
        {measuring point: band-mean pressure (kPa)}, e.g. {"B": 2.9, "C": 2.0}; one target per zone.
    vary : str, optional
        "initial_perimeter_mm" (the knitting width P0, default) or "course_density_per_mm".
    points_mm : dict, optional
        {point: height (mm on the leg)} of points not found from the leg's girth.
    tolerance : float, optional
        Relative tolerance on each target (dimensionless), in (0, 0.1]; default 0.005.
    max_iterations : int, optional
        Most secant steps (count).
    standard : str, optional
        Key of the standard the targets and the result are read against ("fr", "ral", "uk"; default "ral").
    exact : bool, optional
        Keep a target at B even within the tolerance of a class limit.
    **solve_keywords
        Keywords of `solve` for every trial solve.

    Returns
    -------
    Design
        ``stocking`` (the designed one), ``result`` (its Result), ``targets_kpa``, ``reached_kpa`` and
        ``margins``, ``point_heights_mm``, ``iterations``, ``solves``, ``moved_targets``, ``warnings``;
        ``points()`` per measuring point.

    Raises
    ------
    InputError
        An unknown vary or standard, no targets, a target that is not a measuring point or has no
        known height, lies outside the stocking, or shares its zone with another.
    ConvergenceError
        The targets are not met after max_iterations secant steps.

    See Also
    --------
    Stocking : The stocking designed.
    SizeChart : Check the designed stocking against a size chart.

    Examples
    --------
    >>> import compfem as cf
    >>> stocking = cf.Stocking([
    ...     cf.StockingZone("ankle", 0, 40, initial_perimeter_mm=150, course_density_per_mm=1.4),
    ...     cf.StockingZone("calf", 40, 80, initial_perimeter_mm=190, course_density_per_mm=1.1)])
    >>> leg = cf.LegProfile(heights_mm=(0, 100), girths_mm=(230, 330))
    >>> designed = cf.design(stocking, leg, {"B": 2.6}, tolerance=0.01)
    >>> ankle = designed.stocking.zones[0]
    >>> print(f"P0 {ankle.initial_perimeter_mm:.1f} mm gives {designed.reached_kpa['B']:.2f} kPa at B")
    P0 133.8 mm gives 2.60 kPa at B
    """
    if vary not in VARIABLES:
        raise InputError(f"vary must be one of {', '.join(VARIABLES)}, got {vary!r}")
    if not targets:
        raise InputError("design needs at least one target (e.g. --target B=25mmHg)")
    std = standard_of(standard)
    tolerance = check_range("tolerance (relative)", tolerance, 0, 0.1, low_open=True)
    t0 = time.perf_counter()
    heights = _point_heights(stocking, leg, targets, points_mm)
    owners = _zone_of_targets(stocking, targets, heights)
    targets = {name: float(p) for name, p in targets.items()}
    before = target_warnings(targets, std)
    moved = {}
    if "B" in targets and not exact and std.classes_mmhg:
        mmhg, reason = class_safe_target(std, kpa_to_mmhg(targets["B"]), tolerance)
        if reason is not None:
            moved["B"] = {"given_kpa": targets["B"], "moved_kpa": mmhg_to_kpa(mmhg), "reason": reason}
            targets["B"] = mmhg_to_kpa(mmhg)
    plausibility.issue(before, stacklevel=2)
    x = {k: first_guess(stocking, k, targets[name], leg.girth_mm(heights[name]), vary) for k, name in owners.items()}
    slope = {}
    for k, name in owners.items():  # the hoop balance's own slope starts the secant
        step = 1e-3 * x[k]
        g = leg.girth_mm(heights[name])
        slope[k] = (_hoop(stocking, k, x[k] + step, vary, g) - _hoop(stocking, k, x[k] - step, vary, g)) / (2 * step)
    history, previous = [], {}
    with warnings.catch_warnings():  # the trial solves' warnings are not the design's: the last one's are said below
        warnings.simplefilter("ignore", PlausibilityWarning)
        for iteration in range(max_iterations + 1):
            zones = list(stocking.zones)
            for k, value in x.items():
                zones[k] = zones[k].replace(**{vary: float(value)})
            current = _knit(stocking, zones, x, owners, targets, vary)
            result = solve(current, leg, points_mm={**heights}, **solve_keywords)
            points = result.points()
            reached = {name: points[name]["mean_pressure_kpa"] for name in targets}
            history.append({"values": {current.zones[k].name: float(v) for k, v in x.items()},
                            "pressures_kpa": reached, "wall_time_s": result.report.get("wall_time_s", 0.0)})
            errors = {name: reached[name] / targets[name] - 1 for name in targets}
            if all(abs(e) <= tolerance for e in errors.values()):
                break
            new_x = {}
            for k, name in owners.items():
                if k in previous and previous[k][0] != x[k]:
                    s = (reached[name] - previous[k][1]) / (x[k] - previous[k][0])
                    slope[k] = s if s * slope[k] > 0 else slope[k]  # keep the hoop balance's sign
                new_x[k] = x[k] + (targets[name] - reached[name]) / slope[k]
                if vary == "initial_perimeter_mm":
                    new_x[k] = min(new_x[k], leg.girth_mm(heights[name]) * (1 - 1e-6))
                new_x[k] = max(new_x[k], 0.5 * x[k])
                previous[k] = (x[k], reached[name])
            x = new_x
        else:
            raise ConvergenceError(f"design did not meet the targets within {100 * tolerance:g} % after {max_iterations} "
                                   f"secant steps: last relative errors "
                                   f"{', '.join(f'{n} {100 * e:+.2f} %' for n, e in errors.items())}")
    designed = {current.zones[k].name: (name, kpa_to_mmhg(targets[name])) for k, name in owners.items()}
    result.warnings = computed_warnings(result.warnings, designed, vary)
    after = result.warnings + step_warnings(result.zone_steps())
    plausibility.issue(after, stacklevel=2)
    return Design(current, result, targets, {n: heights[n] for n in targets}, vary, history,
                  time.perf_counter() - t0, len(history), std.key, moved, before + after,
                  tuple(current.zones[k].name for k in owners))


def recheck(design_result, *, yarn=None, **solve_keywords):
    """The designed stocking solved again with another yarn curve for every zone (what a yarn change does):
    {point: (designed kPa, with the other yarn kPa, relative change)}."""
    stocking = design_result.stocking
    other = stocking.with_zones([z.replace(yarn=None) for z in stocking.zones], yarn=yarn)
    result = solve(other, design_result.result.leg, points_mm=dict(design_result.point_heights_mm), **solve_keywords)
    before, after = design_result.reached_kpa, result.points()
    return {name: (before[name], after[name]["mean_pressure_kpa"], after[name]["mean_pressure_kpa"] / before[name] - 1)
            for name in before}, result
