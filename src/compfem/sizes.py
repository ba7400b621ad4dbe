"""Size charts: does each size of a stocking design stay in its labelled class over its whole girth range?

A chart gives, per size and measuring point, the girth range the size is sold for and the point's
height on the leg. For each size the check builds the leg at the smallest, the middle and the largest
girths of its range (a LegProfile through the points, flat beyond the first and last), solves the
stocking on each (independent solves: `SizeChart.scenes` lists them as Scenes, which a batch runner
may run anywhere) and reports the pressure at B, the graduation at the other points and the class.
"""

import csv
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from . import observables, plausibility, standards
from .errors import InputError, YarnStrainOutOfRange, check_positive, check_range
from .graduation import EDGE_MARGIN_MM, covered_mm
from .legs import LegProfile
from .plausibility import PlausibilityWarning
from .scene import Scene
from .solvers.static import solve
from .standards import MEASURING_POINTS, STANDARDS, standard as standard_of
from .units import kpa_to_mmhg, mmhg_to_kpa

CHART_COLUMNS = ("size", "point", "min_girth_mm", "max_girth_mm", "height_mm")
GIRTHS = ("min", "mid", "max")
END_MARGIN_MM = 60.0  # the leg runs on flat this far beyond the chart's lowest and highest points
#: a chart's girths (mm) outside this are not a leg's: a chart in cm has girths of 15-90
GIRTH_RANGE_MM = (100.0, 2000.0)


def class_standard(key):
    """The Standard of a class standard's key (fr, ral, uk; default standards.DEFAULT_STANDARD); InputError
    for the Sigel profile, a reference profile of ratios to B with no classes."""
    std = standard_of(standards.DEFAULT_STANDARD if key is None else key)
    if not std.classes_mmhg:
        raise InputError(f"standard {std.key!r} ({std.name}) is a reference profile, not a class standard: a size "
                         f"chart is checked against the classes of {', '.join(STANDARDS)}")
    return std


def _cause(message):
    """A warning's cause: its text with the numbers left out (one cause, said once for every row it holds in)."""
    return re.sub(r"-?\d+(\.\d+)?(e[-+]?\d+)?", "#", message)


def once_per_cause(rows_warnings):
    """[(row label, [messages])] -> the messages said once per cause, each with the rows it holds in."""
    causes = {}
    for label, messages in rows_warnings:
        for message in messages:
            first, labels = causes.setdefault(_cause(message), (message, []))
            if label not in labels:
                labels.append(label)
    return [first if len(labels) == 1 else f"{first} (and so at {len(labels) - 1} more of the chart's legs: "
            f"{', '.join(labels)})" for first, labels in causes.values()]


@dataclass(frozen=True)
class SizeChart:
    """A stocking's size chart: the girth range each size is sold for at each measuring point.

    `check` solves a stocking on each size's leg at its smallest, middle and largest girths and reads
    the class at B and the graduation; `from_csv` reads a chart.

    Parameters
    ----------
    sizes : dict
        {size: {point: (min_girth_mm, max_girth_mm, height_mm)}} (girths and height in mm, every
        size with a point B, the points' heights rising from the ankle up).
    source : str, optional
        Where the chart came from, for messages.

    Raises
    ------
    InputError
        No sizes, a size without B, girths outside a leg's range (a chart in cm?), or heights not rising.

    See Also
    --------
    Stocking : What is checked.
    design : Design the widths first.
    """

    sizes: dict
    source: str = "table"

    @property
    def _where(self):
        return "size chart" if self.source == "table" else f"size chart {self.source}"

    def __post_init__(self):
        if not self.sizes:
            raise InputError("a size chart needs at least one size")
        low, high = GIRTH_RANGE_MM
        for size, points in self.sizes.items():
            if "B" not in points:
                raise InputError(f"size chart: size {size!r} has no point B (the class is read at B)")
            for point, (g_min, g_max, _) in points.items():
                if not (low <= g_min and g_max <= high):
                    unit = " (was the chart in cm? girths are mm)" if g_max < low else ""
                    raise InputError(f"{self._where}: size {size!r} point {point}: girths "
                                     f"{g_min:g}-{g_max:g} mm are not a leg's; min_girth_mm and max_girth_mm must "
                                     f"lie in {low:g}-{high:g} mm{unit}")
            heights = [points[p][2] for p in MEASURING_POINTS if p in points]
            if any(b <= a for a, b in zip(heights, heights[1:])):
                raise InputError(f"size chart: size {size!r}: the point heights must rise from B up, got {heights}")

    @classmethod
    def from_csv(cls, path):
        """Read a chart from a CSV with the columns size, point, min_girth_mm, max_girth_mm, height_mm.

        ``#`` lines are comments.

        Parameters
        ----------
        path : str or path-like
            The CSV file (girths and heights in mm).

        Returns
        -------
        SizeChart
            The chart.

        Raises
        ------
        InputError
            A file that cannot be read, a wrong header, a malformed row, an unknown point, a value outside
            its range, min above max, or a point given twice.
        """
        path = Path(path)
        try:
            lines = [line for line in path.read_text(encoding="utf-8-sig").splitlines() if line.strip()
                     and not line.lstrip().startswith("#")]
        except OSError as exc:
            raise InputError(f"size chart {path}: cannot be read ({exc.strerror or exc})") from None
        rows = list(csv.reader(lines))
        if not rows or tuple(c.strip() for c in rows[0]) != CHART_COLUMNS:
            raise InputError(f"size chart {path}: the header must be {','.join(CHART_COLUMNS)}, got "
                             f"{','.join(rows[0]) if rows else 'an empty file'}")
        sizes = {}
        for number, row in enumerate(rows[1:], start=2):
            where = f"size chart {path} line {number}"
            if len(row) != len(CHART_COLUMNS):
                raise InputError(f"{where}: {len(row)} fields, need {len(CHART_COLUMNS)} ({','.join(CHART_COLUMNS)})")
            size, point = row[0].strip(), row[1].strip()
            if point not in MEASURING_POINTS:
                raise InputError(f"{where}: point {point!r} is not a measuring point ({', '.join(MEASURING_POINTS)})")
            try:
                low, high, height = (float(v) for v in row[2:])
            except ValueError:
                raise InputError(f"{where}: min_girth_mm, max_girth_mm and height_mm must be numbers, got {row[2:]}") from None
            low = check_positive(f"{where}: min_girth_mm", low, upper=2000, unit="mm")
            high = check_positive(f"{where}: max_girth_mm", high, upper=2000, unit="mm")
            height = check_range(f"{where}: height_mm", height, 0, 3000, unit="mm")
            if low > high:
                raise InputError(f"{where}: size {size!r} point {point}: min_girth_mm {low:g} is above max_girth_mm {high:g}")
            if point in sizes.setdefault(size, {}):
                raise InputError(f"{where}: size {size!r} gives point {point} twice")
            sizes[size][point] = (low, high, height)
        return cls(sizes, source=str(path))

    def leg(self, size, girth="mid", aspect_ratio=1.0, low_mm=None, high_mm=None):
        """Build a size's leg at its smallest, middle or largest girths.

        A LegProfile through its points, running on flat to low_mm / high_mm.

        Parameters
        ----------
        size : str
            The size.
        girth : str, optional
            "min", "mid" (default) or "max".
        aspect_ratio : float, optional
            a / b of the sections (dimensionless).
        low_mm : float, optional
            Lowest height the leg runs to (mm); default END_MARGIN_MM below the points.
        high_mm : float, optional
            Highest height (mm); default END_MARGIN_MM above the points.

        Returns
        -------
        LegProfile
            The leg.

        Raises
        ------
        InputError
            An unknown size or girth.
        """
        if size not in self.sizes:
            raise InputError(f"size chart has no size {size!r}; its sizes are {', '.join(self.sizes)}")
        if girth not in GIRTHS:
            raise InputError(f"girth must be one of {GIRTHS}, got {girth!r}")
        points = [self.sizes[size][p] for p in MEASURING_POINTS if p in self.sizes[size]]
        pick = {"min": lambda lo, hi: lo, "mid": lambda lo, hi: 0.5 * (lo + hi), "max": lambda lo, hi: hi}[girth]
        heights = [h for _, _, h in points]
        girths = [pick(lo, hi) for lo, hi, _ in points]
        low = min(heights[0] - END_MARGIN_MM, low_mm if low_mm is not None else heights[0])
        high = max(heights[-1] + END_MARGIN_MM, high_mm if high_mm is not None else heights[-1])
        return LegProfile(tuple([low] + heights + [high]), tuple([girths[0]] + girths + [girths[-1]]), aspect_ratio)

    def point_heights(self, size):
        """Return a size's measuring-point heights.

        Parameters
        ----------
        size : str
            The size.

        Returns
        -------
        dict
            {point: height (mm)}, from the ankle up.
        """
        return {p: self.sizes[size][p][2] for p in MEASURING_POINTS if p in self.sizes[size]}

    def scenes(self, stocking, **scene_fields):
        """List the stocking's scenes on each size's leg at its min, mid and max girths.

        Parameters
        ----------
        stocking : Stocking
            The stocking.
        **scene_fields
            Other Scene fields for every scene (options, ...).

        Returns
        -------
        list of tuple
            [(size, girth, Scene)].
        """
        zones = stocking.zones
        return [(size, girth, Scene(stocking, self.leg(size, girth, low_mm=zones[0].start_height_mm - 5,
                                                        high_mm=zones[-1].end_height_mm + 5),
                                    points_mm=self.point_heights(size), **scene_fields))
                for size in self.sizes for girth in GIRTHS]

    def check_points_on(self, stocking, size=None):
        """Check that the chart's points lie on the stocking.

        The stocking less EDGE_MARGIN_MM at its cut edges gives the pressure; a point outside it has no class.

        Parameters
        ----------
        stocking : Stocking
            The stocking.
        size : str, optional
            One size (default every size).

        Raises
        ------
        InputError
            A point outside the stocking (are the chart's heights in mm?).
        """
        low, high = covered_mm(stocking)
        for name in self.sizes if size is None else [size]:
            for point, height in self.point_heights(name).items():
                if not low <= height <= high:
                    raise InputError(f"{self._where}: size {name!r} point {point} at {height:g} mm lies "
                                     f"outside the stocking's {low:g}-{high:g} mm (its zones less "
                                     f"{EDGE_MARGIN_MM:g} mm at each cut edge): are the chart's heights in mm?")

    def check(self, stocking, *, standard=None, labelled_class=None, results=None, **scene_fields):
        """Check a stocking against the chart: the class at B and the graduation, per size and girth.

        The solves' plausibility warnings are said once per cause (SizeCheck.warnings); a leg the yarn
        cannot reach is a row with no pressure, its size "not checked".

        Parameters
        ----------
        stocking : Stocking or dict
            One Stocking for every size, or {size: Stocking} (each size its own widths).
        standard : str, optional
            A class standard's key ("fr", "ral", "uk"; default standards.DEFAULT_STANDARD).
        labelled_class : str, optional
            The class on the label (default: the class at the middle girth of each size).
        results : list of Result, optional
            The solved Results of `scenes` in order (e.g. from a batch); solved here when not given.
        **scene_fields
            Other Scene fields for every solve.

        Returns
        -------
        SizeCheck
            One row per size and girth: B_girth_mm (mm), B_kpa (kPa), B_mmhg (mmHg), class, ratios to B,
            graduation verdicts; per size whether it holds its label; warnings.

        Raises
        ------
        InputError
            An unknown standard or labelled class, a size without its stocking, a chart point off the
            stocking, or a solve's input error (naming the size and girth).
        """
        std = class_standard(standard)
        if labelled_class is not None:
            try:
                std.class_band_mmhg(labelled_class)
            except InputError as exc:
                raise InputError(f"the labelled class: {exc}") from None
        if isinstance(stocking, dict):  # each size its own knitting widths
            missing = sorted(set(self.sizes) - set(stocking))
            if missing:
                raise InputError(f"size chart: no stocking given for size {missing[0]!r}")
            for size in self.sizes:
                self.check_points_on(stocking[size], size)
            listed = [entry for size in self.sizes for entry in SizeChart({size: self.sizes[size]}, self.source)
                      .scenes(stocking[size], **scene_fields)]
        else:
            self.check_points_on(stocking)
            listed = self.scenes(stocking, **scene_fields)
        if results is None:
            results = []
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PlausibilityWarning)  # said once per cause below
                for size, girth, scene in listed:
                    try:
                        results.append(solve(scene))
                    except YarnStrainOutOfRange as exc:  # a leg this size is sold for that the yarn cannot reach
                        results.append(exc)
                    except InputError as exc:
                        raise InputError(f"size {size} at its {girth} girths: {exc}") from None
        solved = [(f"{size} {girth}", res.warnings) for (size, girth, _), res in zip(listed, results)
                  if not isinstance(res, Exception)]
        said = once_per_cause(solved)
        beyond = [f"size {size} at its {girth} girths: no pressure: {res}" for (size, girth, _), res in zip(listed, results)
                  if isinstance(res, Exception)]
        plausibility.issue(said + beyond)
        rows = []
        for (size, girth, scene), res in zip(listed, results):
            if isinstance(res, Exception):
                rows.append({"size": size, "girth": girth, "B_girth_mm": scene.leg.girth_mm(self.sizes[size]["B"][2]),
                             "B_mmhg": None, "B_kpa": None, "class": None, "ratios_to_B": {}, "extrapolated": False,
                             "graduation_passed": None, "graduation_failed": [], "graduation_hint": None,
                             "beyond_yarn_data": str(res)})
                continue
            points, headline = res.points(), observables.headline_point(res)
            pB = kpa_to_mmhg(headline["pressure_kpa"])
            graded = (res.classes() or {}).get(std.key)  # Standard.check on the points and the profile from B
            rows.append({"size": size, "girth": girth, "B_girth_mm": headline["girth_mm"], "B_mmhg": pB,
                         "B_kpa": headline["pressure_kpa"], "class": std.compression_class(pB),
                         "ratios_to_B": {p: v.get("ratio_to_B") for p, v in points.items() if p != "B"},
                         "extrapolated": any(v.get("extrapolated", False) for v in points.values()),
                         "yarn_extrapolated_somewhere": bool(res.extrapolated),
                         "graduation_passed": None if graded is None else graded["graduation_passed"],
                         "graduation_failed": [] if graded is None else standards.failed_rules(graded),
                         "graduation_hint": None if graded is None else standards.graduation_hint(graded)})
        for size in self.sizes:
            mine = [r for r in rows if r["size"] == size]
            label = labelled_class or next((r["class"] for r in mine if r["girth"] == "mid"), None)
            for r in mine:
                r["labelled_class"] = label
                r["in_class"] = r["class"] == label and label is not None
        return SizeCheck(self, std, rows, said + beyond, design=design_name(stocking))


def design_name(stocking):
    """A short name of a design for a title: its zones' names and widths (P0 mm, one decimal), or each size's."""
    if isinstance(stocking, dict):
        return "; ".join(f"size {size}: {design_name(s)}" for size, s in stocking.items())
    return "stocking " + ", ".join(f"{z.name} P0 {z.initial_perimeter_mm:.1f}" for z in stocking.zones)


@dataclass
class SizeCheck:
    """The result of `SizeChart.check`: one row per size and girth, their table and figure.

    Parameters
    ----------
    chart : SizeChart
        The chart checked.
    standard : Standard
        The class standard read.
    rows : list of dict
        Per size and girth: size, girth, B_girth_mm (mm), B_kpa (kPa), B_mmhg (mmHg), class, in_class,
        ratios_to_B, the graduation verdicts, ...
    warnings : list of str, optional
        The solves' plausibility warnings, once per cause.
    design : str, optional
        What the title names (the scene file, or the stocking's zones).
    """

    chart: SizeChart
    standard: object
    rows: list
    warnings: list = field(default_factory=list)
    design: str = ""  # what the title names (the scene file, or the stocking's zones)

    def sizes_in_class(self):
        """Say, per size, whether it stays in its labelled class at its min, mid and max girths.

        Returns
        -------
        dict
            {size: bool}.
        """
        return {size: all(r["in_class"] for r in self.rows if r["size"] == size) for size in self.chart.sizes}

    def sizes_graduation(self):
        """Say, per size, whether the standard's graduation passes at its min, mid and max girths.

        Returns
        -------
        dict
            {size: True (passes at all three), False (fails at one) or None (no sourced rule could be checked)}.
        """
        out = {}
        for size in self.chart.sizes:
            verdicts = [r.get("graduation_passed") for r in self.rows if r["size"] == size]
            out[size] = None if all(v is None for v in verdicts) else all(v is not False for v in verdicts)
        return out

    def table(self):
        """Format the rows as the text table ``compfem sizes`` prints.

        Size, girth at B (mm), pressure at B (mmHg), class, the standard's graduation verdict (pass, FAIL,
        - where no rule is sourced), graduation ratios.

        Returns
        -------
        list of str
            The lines.
        """
        lines = [f"{'size':>6} {'girth':>5} {'cB mm':>7} {'B kPa':>7} {'B mmHg':>7} {'class':>5} {'label':>5} "
                 f"{'grad.':>5}  ratios to B"]
        for r in self.rows:
            if r.get("beyond_yarn_data"):
                lines.append(f"{r['size']:>6} {r['girth']:>5} {r['B_girth_mm']:7.1f}  no pressure: the yarn goes past "
                             "its curve's data on this leg (the warning says where; --extrapolate linear estimates it)")
                continue
            ratios = ", ".join(f"{p} {v:.2f}" for p, v in r["ratios_to_B"].items() if v is not None)
            graded = {True: "pass", False: "FAIL"}.get(r.get("graduation_passed"), "-")
            mark = " *" if r.get("extrapolated") else ""
            lines.append(f"{r['size']:>6} {r['girth']:>5} {r['B_girth_mm']:7.1f} {r['B_kpa']:7.3f} {r['B_mmhg']:7.2f} "
                         f"{r['class'] or '-':>5} {r['labelled_class'] or '-':>5} {graded:>5}  {ratios}{mark}")
        if any(r.get("extrapolated") for r in self.rows):
            lines.append("* EXTRAPOLATED yarn: on this leg the yarn strain went past its curve's data "
                         "(extrapolate='linear'); its pressures rest on the curve's end slope, not on data "
                         "(the warnings name the zones and strains)")
        return "\n".join(lines)

    def closing_lines(self):
        """Return the closing lines of the text: per size its class and graduation verdicts, then the hint.

        Per size whether it stays in its labelled class over its girth range and the standard's graduation
        verdict with the rules that failed at each girth; then, if the profile did not fall, the hint once.

        Returns
        -------
        list of str
            The lines.
        """
        lines = []
        for size, ok in self.sizes_in_class().items():
            mine = [r for r in self.rows if r["size"] == size]
            label = mine[0]["labelled_class"]
            beyond = [r["girth"] for r in mine if r.get("beyond_yarn_data")]
            if beyond:
                lines.append(f"size {size}: not checked over its girth range: at its {' and '.join(beyond)} girths the "
                             "yarn goes past its curve's data (no pressure)")
                continue
            line = f"size {size}: {'stays in' if ok else 'leaves'} its labelled class{f' {label}' if label else ''} over its girth range"
            failing = [r for r in mine if r.get("graduation_passed") is False]
            if failing:
                line += "; graduation fails " + "; ".join(f"at its {r['girth']} girths: {', '.join(r['graduation_failed'])}"
                                                          for r in failing)
            elif all(r.get("graduation_passed") is None for r in mine):
                line += f"; no {self.standard.name} graduation rule sourced"
            else:
                line += "; graduation passes at its min, mid and max girths"
            lines.append(line)
        hint = next((r["graduation_hint"] for r in self.rows if r.get("graduation_hint")), None)
        if hint:
            lines.append(f"hint: {hint}")
        return lines

    def plot(self, path, *, title=None):
        """Write sizes.png: pressure at B against the girth at B per size, and the ratios to B.

        Pressure at B (mmHg) against the girth at B (mm), one line style per size (sizes whose girths
        overlap stay visible), the labelled class band shaded; beside it each point's ratio to B (C/B,
        D/B, ...) against the same girth.

        Parameters
        ----------
        path : str or path-like
            The PNG file.
        title : str, optional
            What the title names (default self.design).
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = self.figure(title=title)
        fig.savefig(path, dpi=120)
        plt.close(fig)

    def figure(self, *, title=None):
        """Draw the matplotlib figure of `plot`.

        Parameters
        ----------
        title : str, optional
            What the title names (default self.design).

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax, ratio_ax) = plt.subplots(1, 2, figsize=(10, 4.4), layout="constrained",
                                           gridspec_kw={"width_ratios": (3, 2)})
        labels = {r["labelled_class"] for r in self.rows if r["labelled_class"]}
        for name in sorted(labels):
            low, high = self.standard.classes_mmhg[name]
            ax.axhspan(low, high if high is not None else low * 1.5, color="tab:green", alpha=0.15,
                       label=f"{self.standard.name} class {name}")
        styles = ("-", "--", ":", "-.")
        markers = ("o", "s", "^", "D", "v", "P")
        points = sorted({p for r in self.rows for p, v in r["ratios_to_B"].items() if v is not None})
        for k, size in enumerate(self.chart.sizes):
            mine = [r for r in self.rows if r["size"] == size and r["B_mmhg"] is not None]
            style = dict(color=f"C{k}", ls=styles[k % len(styles)], marker=markers[k % len(markers)], mfc="none",
                         ms=9 - 2 * (k % 3), lw=1.4)  # overlapping girths: the markers nest, the lines differ
            beyond = [r["girth"] for r in self.rows if r["size"] == size and r.get("beyond_yarn_data")]
            label = f"size {size}" + (f" ({', '.join(beyond)}: past the yarn's data, no pressure)" if beyond else "")
            ax.plot([r["B_girth_mm"] for r in mine], [r["B_mmhg"] for r in mine], label=label, **style)
            for point in points:
                ratio = [(r["B_girth_mm"], r["ratios_to_B"].get(point)) for r in mine
                         if r["ratios_to_B"].get(point) is not None]
                if ratio:
                    ratio_ax.plot(*zip(*ratio), **{**style, "marker": markers[(points.index(point) + 1) % len(markers)]},
                                  label=f"size {size}: {point}/B")
        ax.set_xlabel("girth at B (mm)")
        ax.set_ylabel("pressure at B (mmHg)")
        twin = ax.secondary_yaxis("right", functions=(mmhg_to_kpa, kpa_to_mmhg))
        twin.set_ylabel("kPa")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        ratio_ax.set_xlabel("girth at B (mm)")
        ratio_ax.set_ylabel("pressure over pressure at B")
        ratio_ax.set_title(" and ".join(f"{p}/B" for p in points) if points else "no point but B", fontsize=9)
        for rule in self.standard.rules:  # the sourced max-ratio limits of the points drawn
            if rule.kind == "max_ratio" and rule.status != "unsourced" and set(rule.points) & set(points):
                ratio_ax.axhline(rule.max_ratio, color="k", ls="--", lw=1.0,
                                 label=f"{self.standard.name}: {'/'.join(rule.points)} <= {rule.max_ratio:.2f} x B "
                                       f"(a limit for {'/'.join(rule.points)} only)")
        if points:
            ratio_ax.legend(fontsize=7)
        ratio_ax.grid(alpha=0.3)
        fig.suptitle(f"{title or self.design or 'the design'}: {self.standard.name} classes per size "
                     f"({self.chart.source})", fontsize=10)
        return fig

    def to_json(self):
        """Return the check as a JSON-ready dict (what ``compfem sizes --json`` writes).

        Returns
        -------
        dict
            standard, rows, sizes_in_class, sizes_graduation, warnings.
        """
        return {"standard": self.standard.name, "rows": self.rows, "sizes_in_class": self.sizes_in_class(),
                "sizes_graduation": self.sizes_graduation(), "warnings": list(self.warnings)}

