"""Inverse design: the knitting widths (P0, or course densities) of a stocking's zones that give target
pressures at the measuring points on a leg. The hoop balance gives the first guess zone by zone; a
secant on the FE's own point pressures then corrects each zone until every target is met within the
tolerance (the zones couple only through their transitions, so one secant per zone converges)."""

import time
from dataclasses import dataclass, field


from .errors import ConvergenceError, InputError, check_range
from .graduation import EDGE_MARGIN_MM, covered_mm, measuring_point_heights
from .solvers.static import solve
from .standards import MEASURING_POINTS
from .stocking import knit_hoop_pressure_kpa
from .units import kpa_to_mmhg, mmhg_to_kpa

VARIABLES = ("initial_perimeter_mm", "course_density_per_mm")
DEFAULT_TOLERANCE = 0.005  # relative, on each target point's band mean


@dataclass
class Design:
    """What `design` found: the designed stocking, its FE result, the targets (kPa) with the pressures
    reached, and the iterations (per iteration: the varied values and the point pressures)."""

    stocking: object
    result: object
    targets_kpa: dict
    point_heights_mm: dict
    vary: str
    iterations: list = field(default_factory=list)
    wall_time_s: float = 0.0
    solves: int = 0

    @property
    def reached_kpa(self):
        points = self.result.points()
        return {name: points[name]["mean_pressure_kpa"] for name in self.targets_kpa}

    @property
    def margins(self):
        """Relative error of each target point's pressure (reached / target - 1)."""
        return {name: self.reached_kpa[name] / target - 1 for name, target in self.targets_kpa.items()}

    def summary(self):
        return {"vary": self.vary, "zones": [{"name": z.name, self.vary: getattr(z, self.vary)} for z in self.stocking.zones],
                "targets": {name: {"height_mm": self.point_heights_mm[name], "target_kpa": t,
                                   "target_mmhg": kpa_to_mmhg(t), "reached_kpa": self.reached_kpa[name],
                                   "reached_mmhg": kpa_to_mmhg(self.reached_kpa[name]), "relative_error": self.margins[name]}
                            for name, t in self.targets_kpa.items()},
                "iterations": len(self.iterations), "fe_solves": self.solves, "wall_time_s": self.wall_time_s,
                "history": self.iterations}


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
                             f"needs a yarn strain beyond its data (at the data's end, {max_strain:g}, P0 "
                             f"{lo:.1f} mm gives {kpa_to_mmhg(p_max):.1f} mmHg)")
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


def design(stocking, leg, targets, *, vary="initial_perimeter_mm", points_mm=None, tolerance=DEFAULT_TOLERANCE,
           max_iterations=10, **solve_keywords):
    """A Design: the stocking with each targeted zone's `vary` ("initial_perimeter_mm" or
    "course_density_per_mm") set so that the FE band mean at each target point (targets: {point: kPa})
    is within `tolerance` of its target. Zones without a target keep their values. ConvergenceError if
    max_iterations secant steps do not get there."""
    if vary not in VARIABLES:
        raise InputError(f"vary must be one of {', '.join(VARIABLES)}, got {vary!r}")
    if not targets:
        raise InputError("design needs at least one target (e.g. --target B=25mmHg)")
    t0 = time.perf_counter()
    heights = _point_heights(stocking, leg, targets, points_mm)
    owners = _zone_of_targets(stocking, targets, heights)
    targets = {name: float(p) for name, p in targets.items()}
    x = {k: first_guess(stocking, k, targets[name], leg.girth_mm(heights[name]), vary) for k, name in owners.items()}
    slope = {}
    for k, name in owners.items():  # the hoop balance's own slope starts the secant
        step = 1e-3 * x[k]
        g = leg.girth_mm(heights[name])
        slope[k] = (_hoop(stocking, k, x[k] + step, vary, g) - _hoop(stocking, k, x[k] - step, vary, g)) / (2 * step)
    history, previous = [], {}
    for iteration in range(max_iterations + 1):
        zones = list(stocking.zones)
        for k, value in x.items():
            zones[k] = zones[k].replace(**{vary: float(value)})
        current = stocking.with_zones(zones)
        result = solve(current, leg, points_mm={**heights}, **solve_keywords)
        points = result.points()
        reached = {name: points[name]["mean_pressure_kpa"] for name in targets}
        history.append({"values": {current.zones[k].name: float(v) for k, v in x.items()},
                        "pressures_kpa": reached, "wall_time_s": result.report.get("wall_time_s", 0.0)})
        errors = {name: reached[name] / targets[name] - 1 for name in targets}
        if all(abs(e) <= tolerance for e in errors.values()):
            return Design(current, result, targets, {n: heights[n] for n in targets}, vary, history,
                          time.perf_counter() - t0, len(history))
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
    raise ConvergenceError(f"design did not meet the targets within {100 * tolerance:g} % after {max_iterations} "
                           f"secant steps: last relative errors {', '.join(f'{n} {100 * e:+.2f} %' for n, e in errors.items())}")


def recheck(design_result, *, yarn=None, **solve_keywords):
    """The designed stocking solved again with another yarn curve for every zone (what a yarn change does):
    {point: (designed kPa, with the other yarn kPa, relative change)}."""
    stocking = design_result.stocking
    other = stocking.with_zones([z.replace(yarn=None) for z in stocking.zones], yarn=yarn)
    result = solve(other, design_result.result.leg, points_mm=dict(design_result.point_heights_mm), **solve_keywords)
    before, after = design_result.reached_kpa, result.points()
    return {name: (before[name], after[name]["mean_pressure_kpa"], after[name]["mean_pressure_kpa"] / before[name] - 1)
            for name in before}, result
