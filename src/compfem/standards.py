"""Compression classes of medical hosiery at the ankle (point B), mmHg, and the graduation rules each
standard publishes, read from data/standards.toml (every class table and rule names its source there;
a rule we could not source is marked "unsourced" and never checked).

A class is a half-open interval of the pressure at B, [low - r/2, high + r/2) for the published band
[low, high] and the step r the table is published to (0.1 mmHg French, 1 mmHg RAL and British): a
published limit stands for the pressures that round to it. Bands one step apart meet (French 15 | 15.1:
15.0996 mmHg is class 2); a wider published gap (RAL 21-23 mmHg) is no class but the explicit answer
"between I and II". Every pressure gets exactly one answer from Standard.classify: a class, "below
<lowest>", "between <a> and <b>" or "above <highest>"; compression_class gives the class or None.

Graduation: a rule is a maximum ratio to B at named points, or (kind "non_increasing") the pressure
profile from B upward falling everywhere within a tolerance (RAL: "at no point higher than at the point
below"). Standard.check reports both, with the profile's largest pressure above B and the heights
whose pressure leaves the class at B's interval; its `passed` includes every sourced rule it could check.
"""

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from .errors import InputError

MEASURING_POINTS = ("B", "B1", "C", "D", "E", "F", "G")  # from the ankle up (RAL-GZ 387 / CEN ENV 12718 names)
RULE_KINDS = ("max_ratio", "non_increasing")


@dataclass(frozen=True)
class GraduationRule:
    """kind "max_ratio": at each of `points`, the pressure is at most `max_ratio` of the pressure at B;
    kind "non_increasing": the profile from B upward rises nowhere by more than `rise_tolerance_of_B` x B
    above its lowest value below. status "summary" or "standard" (checked), or "unsourced" (reported,
    not checked)."""

    points: tuple
    max_ratio: float | None
    status: str
    source: str
    kind: str = "max_ratio"
    rise_tolerance_of_B: float | None = None

    @property
    def label(self):
        """A short name of the rule (for the report's list of sourced rules)."""
        if self.kind == "non_increasing":
            return f"profile non-increasing from B (within {100 * self.rise_tolerance_of_B:g} % of B)"
        if self.status == "unsourced":
            return "profile above B (unsourced)"
        return f"{'/'.join(self.points)} <= {self.max_ratio:.2f} B"


@dataclass(frozen=True)
class Standard:
    """A compression-class standard: its name, its classes at B in rising order as half-open intervals
    [low, high) in mmHg (high None: open) and as published (published_mmhg, closed [low, high]), the step
    the table is published to (resolution_mmhg), its graduation rules and, for a reference profile
    (Sigel), the profile's pressures (mmHg) by point."""

    key: str
    name: str
    classes_mmhg: dict
    classes_source: str = ""
    rules: tuple = ()
    profile_mmhg: dict = field(default_factory=dict)
    profile_source: str = ""
    published_mmhg: dict = field(default_factory=dict)
    resolution_mmhg: float = 0.0

    def compression_class(self, pressure_mmhg):
        """Name of the class whose interval holds `pressure_mmhg` (mmHg), or None (below, between or above them)."""
        for name, (low, high) in self.classes_mmhg.items():
            if pressure_mmhg >= low and (high is None or pressure_mmhg < high):
                return name
        return None

    def classify(self, pressure_mmhg):
        """Exactly one answer for a pressure (mmHg): the class name, or "below <lowest>", "between <a> and
        <b>" (a published gap, no class), "above <highest>" (a table without an open top)."""
        name = self.compression_class(pressure_mmhg)
        if name is not None or not self.classes_mmhg:
            return name
        names = list(self.classes_mmhg)
        lows = [low for low, _ in self.classes_mmhg.values()]
        if pressure_mmhg < lows[0]:
            return f"below {names[0]}"
        above = [k for k, (_, high) in enumerate(self.classes_mmhg.values()) if high is not None and pressure_mmhg >= high]
        k = above[-1]
        return f"above {names[k]}" if k == len(names) - 1 else f"between {names[k]} and {names[k + 1]}"

    def class_index(self, pressures_mmhg):
        """Index (in table order) of the class of each pressure (mmHg, an array), -1 where none: vectorised."""
        p = np.asarray(pressures_mmhg, float)
        out = np.full(p.shape, -1)
        for k, (low, high) in enumerate(self.classes_mmhg.values()):
            out[(p >= low) & (p < (np.inf if high is None else high))] = k
        return out

    def class_band_mmhg(self, name):
        """(low, high) of class `name`: the half-open interval [low, high) in mmHg (high None: open)."""
        if name not in self.classes_mmhg:
            raise InputError(f"{self.name} has the classes {', '.join(self.classes_mmhg) or 'none'}, got {name!r}")
        return self.classes_mmhg[name]

    def margin_mmhg(self, pressure_mmhg):
        """Distance (mmHg) of a pressure to the nearest edge of its class interval (positive), or, outside
        every class, minus the distance to the nearest class (negative)."""
        name = self.compression_class(pressure_mmhg)
        if name is not None:
            low, high = self.classes_mmhg[name]
            return min(pressure_mmhg - low, math.inf if high is None else high - pressure_mmhg)
        return -min(min(abs(pressure_mmhg - low), abs(pressure_mmhg - high) if high is not None else math.inf)
                    for low, high in self.classes_mmhg.values())

    def check(self, points_mmhg, profile=None):
        """The stocking's pressures at the measuring points (mmHg, by point name; B needed) against this
        standard: its class at B (`class_at_B`, None outside every class; `class_text` the one answer of
        classify), the margin (mmHg) to the nearest edge of that class (negative: outside any class, to the
        nearest class), per rule and point pass/fail with the margin in ratio to B (positive: inside the
        rule), the profile checks (`profile`, when a profile is given: {"height_mm": array from B upward,
        "pressure_mmhg": array}, see profile_report), `graduation_passed` (every checked rule passed; None
        where no sourced rule could be checked) and `passed`: a class at B and every checked rule passed. Points the stocking does not reach are left out."""
        if "B" not in points_mmhg:
            raise InputError("a class check needs the pressure at point B")
        pB = float(points_mmhg["B"])
        name = self.compression_class(pB)
        out = {"standard": self.name, "class_at_B": name, "class_text": self.classify(pB), "B_mmhg": pB,
               "classes_source": self.classes_source, "rules": []}
        if self.classes_mmhg:
            out["class_margin_mmhg"] = self.margin_mmhg(pB)
        report = profile_report(profile, pB, self.classes_mmhg.get(name)) if profile is not None else None
        out["profile"] = report
        for rule in self.rules:
            if rule.status == "unsourced":
                out["rules"].append({"points": list(rule.points), "kind": rule.kind, "status": "unsourced",
                                     "checked": False, "note": rule.source})
                continue
            if rule.kind == "non_increasing":
                entry = {"kind": "non_increasing", "rise_tolerance_of_B": rule.rise_tolerance_of_B,
                         "status": rule.status, "source": rule.source}
                if report is None or report["largest_rise"] is None:
                    entry.update(checked=False, note="needs the pressure profile from B upward (a stocking's result)")
                else:
                    rise = report["largest_rise"]
                    entry.update(checked=True, passed=rise["rise_of_B"] <= rule.rise_tolerance_of_B,
                                 margin=rule.rise_tolerance_of_B - rise["rise_of_B"], largest_rise=rise,
                                 rises=[r for r in report.get("zone_rises") or []
                                        if r["rise_of_B"] > rule.rise_tolerance_of_B]
                                 or ([rise] if rise["rise_of_B"] > rule.rise_tolerance_of_B else []))
                out["rules"].append(entry)
                continue
            for point in rule.points:
                if point not in points_mmhg:
                    continue
                ratio = float(points_mmhg[point]) / pB if pB > 0 else math.inf
                out["rules"].append({"point": point, "kind": "max_ratio", "max_ratio": rule.max_ratio, "ratio": ratio,
                                     "passed": ratio <= rule.max_ratio, "margin": rule.max_ratio - ratio,
                                     "status": rule.status, "source": rule.source, "checked": True})
        for point, reference in self.profile_mmhg.items():
            if point in points_mmhg and point != "B":
                ratio = float(points_mmhg[point]) / pB if pB > 0 else math.inf
                target = reference / self.profile_mmhg["B"]
                out["rules"].append({"point": point, "reference_ratio": target, "ratio": ratio,
                                     "margin": target - ratio, "status": "reference profile",
                                     "source": self.profile_source, "checked": False})
        out["sourced_rules"] = [r.label for r in self.rules if r.status != "unsourced"]
        out["unsourced_rules"] = [r.source for r in self.rules if r.status == "unsourced"]
        checked = [r["passed"] for r in out["rules"] if r.get("checked")]
        out["graduation_passed"] = all(checked) if checked else None  # None: no sourced rule could be checked
        out["passed"] = all(r.get("passed", True) for r in out["rules"]) and (name is not None or not self.classes_mmhg)
        return out


def profile_report(profile, pB_mmhg, interval_mmhg=None):
    """The profile checks of a pressure profile from B upward (profile: {"height_mm", "pressure_mmhg"}
    arrays, rising heights, its first entry at B's height) against B's pressure (mmHg, the point's band
    mean) and the class interval at B ((low, high) mmHg or None): vectorised over the profile.

    max_above_B     the largest pressure above B: height_mm, pressure_mmhg, ratio_to_B
    largest_rise    the largest rise of the profile over its lowest value below: from_height_mm,
                    height_mm, rise_mmhg, rise_of_B (rise / B); 0 for a non-increasing profile
    above_class_mm  [[from, to] mm, ...] the heights whose pressure is at or above the top of the class
                    at B (a pressure below the class above B is the graduation itself); [] if none, None
                    without a class at B
    None entries where the profile has fewer than two heights."""
    z = np.asarray(profile["height_mm"], float)
    p = np.asarray(profile["pressure_mmhg"], float)
    out = {"from_height_mm": float(z[0]) if z.size else None, "to_height_mm": float(z[-1]) if z.size else None,
           "max_above_B": None, "largest_rise": None, "above_class_mm": None,
           "smoothing": profile.get("smoothing", "")}
    if z.size < 2 or not pB_mmhg > 0:
        return out
    top = int(np.argmax(p[1:])) + 1
    out["max_above_B"] = {"height_mm": float(z[top]), "pressure_mmhg": float(p[top]), "ratio_to_B": float(p[top] / pB_mmhg)}
    (whole,) = _zone_rises(z, p, pB_mmhg, None)  # the profile as one zone
    out["largest_rise"] = {k: v for k, v in whole.items() if k != "zone"}
    out["zone_rises"] = _zone_rises(z, p, pB_mmhg, profile.get("zones"))
    if interval_mmhg is not None:
        high = interval_mmhg[1]
        out["class_interval_mmhg"] = [interval_mmhg[0], high]
        out["above_class_mm"] = [] if high is None else _runs(z, p >= high)
    return out


def _zone_rises(z, p, pB_mmhg, zones):
    """Per zone (zones: [(name, start_mm, end_mm)] from the ankle up; None: the profile as one), the largest
    rise of the profile within the zone over its lowest value in the zone below, or the last value below
    the zone (a step up at its boundary is the zone's): zone, from_height_mm, height_mm, rise_mmhg,
    rise_of_B, pressure_mmhg, ratio_to_B. A zone's own climb, not the one it inherits from the zones below."""
    zones = list(zones) if zones else [(None, -math.inf, math.inf)]
    owner = np.clip(np.searchsorted([start for _, start, _ in zones], z, side="right") - 1, 0, len(zones) - 1)
    out = []
    for k in np.unique(owner):
        where = np.flatnonzero(owner == k)
        first = max(int(where[0]) - 1, 0)  # the last height below the zone (or B)
        span = np.arange(first, int(where[-1]) + 1)
        rise = p[span] - np.minimum.accumulate(p[span])
        worst = int(np.argmax(rise))
        below = int(span[np.argmin(p[span][:worst + 1])])
        top = int(span[worst])
        out.append({"zone": zones[k][0], "from_height_mm": float(z[below]), "height_mm": float(z[top]),
                    "rise_mmhg": float(rise[worst]), "rise_of_B": float(rise[worst] / pB_mmhg),
                    "pressure_mmhg": float(p[top]), "ratio_to_B": float(p[top] / pB_mmhg)})
    return out


def _runs(z, mask):
    """[[first, last] height, ...] of the runs of True in mask (vectorised)."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [[float(z[a]), float(z[b])] for a, b in zip(starts, ends)]


def near(value, limit, decimals=2):
    """value in text with enough decimals (from `decimals` to decimals + 2) that it does not read as `limit`
    where it is not: 1.0241 against 1.02 is "1.024", 0.72 against 0.70 is "0.72"."""
    for digits in range(decimals, decimals + 3):
        if round(value, digits) != round(limit, digits):
            break
    return f"{value:.{digits}f}"


def _heights(low, high):
    """A height range in text to 0.1 mm: "from 201.3 to 255.0 mm", or "at 218.0 mm" for one height."""
    return f"at {low:.1f} mm" if abs(high - low) < 0.05 else f"from {low:.1f} to {high:.1f} mm"


def failed_rules(check):
    """The failed rules of a check in words, one entry per failure: the profile's rise above B, every zone's
    rise above the tolerance (one per zone), each point above its ratio, e.g. ["profile rises to 1.024 x B at
    218.0 mm (25.6 mmHg)", "calf: rises by 9.1 mmHg (0.40 x B) from 202.0 to 329.0 mm", "C 0.72 > 0.70 x B"]."""
    failed = []
    for r in check["rules"]:
        if not r.get("checked") or r["passed"]:
            continue
        if r["kind"] == "non_increasing":
            profile, tolerance = check["profile"], r["rise_tolerance_of_B"]
            top = profile["max_above_B"]
            said = top["ratio_to_B"] > 1 + tolerance
            if said:
                text = f"profile rises to {near(top['ratio_to_B'], 1 + tolerance)} x B at {top['height_mm']:.1f} mm ("
                runs = profile.get("above_class_mm") or []
                if runs:
                    low, high = profile["class_interval_mmhg"]
                    text += (f"{near(top['pressure_mmhg'], high, 1)} mmHg, above class {check['class_at_B']} "
                             f"({low:g}-{high:g} mmHg) {_heights(runs[0][0], runs[-1][1])}")
                else:
                    text += f"{top['pressure_mmhg']:.1f} mmHg"
                failed.append(text + ")")
            for rise in r.get("rises") or [r["largest_rise"]]:
                if said and abs(rise["height_mm"] - top["height_mm"]) < 1e-9:
                    continue  # the rise to the profile's top: said above
                where = f"zone {rise['zone']}: " if rise.get("zone") else "profile "
                failed.append(f"{where}rises by {rise['rise_mmhg']:.1f} mmHg ({near(rise['rise_of_B'], tolerance)} x B) "
                              f"{_heights(rise['from_height_mm'], rise['height_mm'])}")
        else:
            failed.append(f"{r['point']} {near(r['ratio'], r['max_ratio'])} > {r['max_ratio']:.2f} x B")
    return failed


def graduation_hint(check):
    """What to do when the profile does not fall (the non-increasing rule failed), or None: within a zone of
    constant P0 the pressure rises with the girth, so the knit must be graded along the widening leg, in
    zones about as long as the profile takes to rise by the tolerance."""
    rule = next((r for r in check.get("rules", []) if r.get("kind") == "non_increasing" and r.get("checked")
                 and not r["passed"]), None)
    if rule is None:
        return None
    tolerance, pB = rule["rise_tolerance_of_B"], check["B_mmhg"]
    climb = max(rule.get("rises") or [rule["largest_rise"]], key=lambda r: r["rise_mmhg"])  # the largest climb's rate
    run = climb["height_mm"] - climb["from_height_mm"]
    rate = climb["rise_mmhg"] / run if run > 0 else None
    length = (f" of about {max(tolerance * pB / rate, 1):.0f} mm here (the profile climbs {rate:.3f} mmHg per mm "
              f"{_heights(climb['from_height_mm'], climb['height_mm'])}; {100 * tolerance:g} % of B is "
              f"{tolerance * pB:.2f} mmHg)") if rate else ""
    return ("within a zone of constant P0 the pressure rises with the girth (a linear yarn of stiffness k gives "
            "p = 2 pi k (1/P0 - 1/girth)): where the leg widens the knit must be graded along it, in zones"
            f"{length} with their own P0; a handful of zones, a moved boundary or a longer transition will not "
            f"pass the course-by-course check at {100 * tolerance:g} % of B")


def verdict_text(check, hint=False):
    """One line of a check's graduation verdict, e.g. "graduation fails: profile rises to 1.26 x B at 249.0 mm
    (34.0 mmHg, above class II (22.5-32.5 mmHg) from 201.3 to 255.0 mm); C 0.76 > 0.70 x B (3 sourced
    rules: ...)"; hint: followed by graduation_hint where the profile does not fall."""
    rules = [r for r in check["rules"] if r.get("checked")]
    failed = failed_rules(check)
    unchecked = [r for r in check["rules"] if r.get("status") not in ("unsourced", "reference profile") and not r.get("checked")]
    if not rules:
        top = (check.get("profile") or {}).get("max_above_B")
        seen = f"; the profile reaches {top['ratio_to_B']:.2f} x B at {top['height_mm']:.1f} mm" if top else ""
        return "no graduation rule checked" + (f" ({unchecked[0]['note']})" if unchecked else " (none sourced)") + seen
    sourced = check["sourced_rules"]
    advice = graduation_hint(check) if hint else None
    return ("graduation " + ("fails: " + "; ".join(failed) if failed else "passes")
            + f" ({len(sourced)} sourced rule{'s' if len(sourced) != 1 else ''}: {', '.join(sourced)})"
            + (f": {advice}" if advice else ""))


def class_text(check):
    """A check's class at B in words with its margin: "class II at B (4.5 mmHg inside)", "between I and II at B
    (0.5 mmHg from class I)", "below I at B (0.5 mmHg below class I)"."""
    margin = check.get("class_margin_mmhg")
    if check["class_at_B"] is not None:
        inside = "open above" if margin == math.inf else f"{margin:.2f} mmHg inside"
        return f"class {check['class_at_B']} at B ({inside})"
    return f"{check['class_text']} at B ({-margin:.2f} mmHg from the nearest class)"


def class_intervals(published_mmhg, resolution_mmhg):
    """The half-open class intervals {name: (low, high)} mmHg (high None: open) of bands published as closed
    [low, high] to the step resolution_mmhg: [low - step/2, high + step/2). InputError where two overlap."""
    half = 0.5 * resolution_mmhg
    out = {name: (round(low - half, 9), None if high is None else round(high + half, 9))
           for name, (low, high) in published_mmhg.items()}
    bands = list(out.items())
    for (a, (_, high)), (b, (low, _)) in zip(bands, bands[1:]):
        if high is None or low < high - 1e-9:
            raise InputError(f"class table: class {a} (to {high}) overlaps class {b} (from {low}) at resolution "
                             f"{resolution_mmhg:g} mmHg")
    return out


def _load():
    text = resources.files("compfem").joinpath("data/standards.toml").read_text()
    table = tomllib.loads(text)
    out = {}
    for key, entry in table.items():
        published = {name: (float(low), None if math.isinf(high) else float(high))
                     for name, (low, high) in entry.get("classes", {}).items()}
        resolution = float(entry.get("resolution_mmhg", 0.0))
        rules = tuple(GraduationRule(tuple(r.get("points", [r.get("point", "*")])), r.get("max_ratio"), r["status"],
                                     r.get("source", r.get("note", "")), r.get("kind", "max_ratio"),
                                     r.get("rise_tolerance_of_B")) for r in entry.get("rules", []))
        unknown = {r.kind for r in rules} - set(RULE_KINDS)
        if unknown:
            raise InputError(f"standards.toml [{key}]: rule kind {sorted(unknown)[0]!r}; the kinds are {', '.join(RULE_KINDS)}")
        out[key] = Standard(key, entry["name"], class_intervals(published, resolution), entry.get("classes_source", ""),
                            rules, dict(entry.get("profile_mmhg", {})), entry.get("profile_source", ""), published,
                            resolution)
    return out


ALL_STANDARDS = _load()
#: the class standards (the Sigel reference profile has no classes)
STANDARDS = {k: s for k, s in ALL_STANDARDS.items() if s.classes_mmhg}
DEFAULT_STANDARD = "ral"  # one default for every command and function (the paper's stocking is rated on the French one)


def standard(key):
    """The Standard of a short key: fr, ral, uk (or sigel, the reference profile)."""
    if not isinstance(key, str) or key.lower() not in ALL_STANDARDS:
        raise InputError(f"standard must be one of {', '.join(ALL_STANDARDS)} "
                         f"({'; '.join(f'{k}: {s.name}' for k, s in ALL_STANDARDS.items())}), got {key!r}")
    return ALL_STANDARDS[key.lower()]


def compression_class(pressure_mmhg, standard_key=None):
    """Name of the class of `pressure_mmhg` (mmHg at B) under the standard `standard_key` (default
    DEFAULT_STANDARD), or None."""
    return standard(DEFAULT_STANDARD if standard_key is None else standard_key).compression_class(pressure_mmhg)


def compression_classes(pressure_mmhg):
    """{standard key: class name or None} under every class standard."""
    return {key: s.compression_class(pressure_mmhg) for key, s in STANDARDS.items()}


def classify_all(pressure_mmhg):
    """{standard key: Standard.classify} under every class standard: each one answer (a class, below, between, above)."""
    return {key: s.classify(pressure_mmhg) for key, s in STANDARDS.items()}


def check_all(points_mmhg, profile=None):
    """Standard.check of every standard (the classes and the Sigel profile), by key (profile: see Standard.check)."""
    return {key: s.check(points_mmhg, profile) for key, s in ALL_STANDARDS.items()}
