"""What a result reports: one registry of observables.

An observable is one concept a result reports (the band's pressure, the hoop-balance reference, the
yarns' strain, a probe's reading, a stocking's measuring points...). It says which scenes it applies
to (`applies(kind)`), the names it gives for a scene kind before any solve (`names`), its values
(`evaluate(result) -> {name_with_unit: value}`, JSON-ready) and its lines of CLI text. A result's
summary (Result.summary, `--json`, result.json), the CLI text of `solve` and `slide`, the rows of a
sweep and the columns of a batch all come from the observables that apply to the scene:

    @compfem.observable(names=("pressure_max_over_min",))
    def pressure_max_over_min(res):
        return {"pressure_max_over_min": res.band_max_pressure_kpa / res.band_min_pressure_kpa}

The scene's kind (SceneKind: a stocking, a soft leg, a probe on the leg, an explicit slide) is asked
here only (scene_kind). LAYOUT keeps the built-in outputs in the order they had before the registry;
an observable's outputs not in it follow the built-in ones in registry order.
"""

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .errors import InputError
from .hoop import REFERENCE_RTOL
from .probe import ProbedLeg
from .legs import SoftLeg
from .mesh import BAND_LENGTH_MM
from .standards import MEASURING_POINTS, STANDARDS, class_text, compression_classes, graduation_hint, verdict_text
from .units import kpa_to_mmhg

#: an explicit slide's run figures (solvers.explicit's report), under "explicit" in `compfem slide --json`
EXPLICIT_REPORT_KEYS = ("steps", "estimated_steps", "estimated_wall_time_s", "time_step_s", "min_time_step_s",
                        "physical_time_s", "pull_mm", "mass_scaling", "mass_scaling_source",
                        "peak_kinetic_over_strain_energy_during_pull",
                        "damping_per_s", "kinetic_over_strain_energy", "max_pull_force_n", "penetration_mm")

TABLES = ("batch", "sweep")  # the views whose values are table cells (scalars)


@dataclass(frozen=True)
class SceneKind:
    """What kind of scene a result (or a scene before its solve) is: what an Observable's applies reads.

    Parameters
    ----------
    stocking : bool, optional
        Zones along the leg (a Stocking: fabric.zone.uniform is False).
    soft : bool, optional
        A soft leg (SoftLeg): the result is a SoftLegResult.
    probe : bool, optional
        A probe on the leg.
    explicit : bool, optional
        An explicit slide's result (it carries a SlideHistory).
    points : tuple of str, optional
        A stocking's measuring points, from the ankle up (known before the solve: a batch's columns).
    """

    stocking: bool = False  # zones along the leg (a Stocking: fabric.zone.uniform is False)
    soft: bool = False  # a soft leg (legs.SoftLeg): the result is a SoftLegResult
    probe: bool = False  # a probe on the leg (probe.ProbedLeg)
    explicit: bool = False  # an explicit slide's result (it carries a SlideHistory)
    points: tuple = ()  # a stocking's measuring points, from the ankle up (known before the solve: a batch's columns)


def kind_of(fabric, leg, *, explicit=False, points=()):
    """The SceneKind of a fabric on a leg (explicit: the result of a slide; points: a stocking's measuring points)."""
    stocking = not fabric.zone.uniform
    return SceneKind(stocking=stocking, soft=isinstance(leg, SoftLeg), probe=isinstance(leg, ProbedLeg),
                     explicit=explicit, points=tuple(points) if stocking else ())


def scene_kind(item):
    """The SceneKind of a Scene or a Result (anything with .fabric and .leg; a result's history marks a slide; a
    stocking's Scene and StockingResult say their measuring points through point_heights())."""
    heights = getattr(item, "point_heights", None)
    points = tuple(heights()) if callable(heights) and not item.fabric.zone.uniform else ()
    return kind_of(item.fabric, getattr(item, "leg", None), explicit=getattr(item, "history", None) is not None,
                   points=points)


def every_scene(kind):
    """An observable's default `applies`: it reports on every scene."""
    return True


@dataclass(frozen=True)
class Observable:
    """One concept a result reports: its summary values, CLI text and table columns.

    `Result.summary`, the JSON, the CLI text, sweep rows and batch columns all come from the
    registered observables that apply (`register_observable`, or the `observable` decorator).

    Parameters
    ----------
    name : str
        The registry's key (and what ``summary(include=...)`` asks for), a Python identifier.
    evaluate : callable
        result -> {name_with_unit: value}, JSON-ready.
    names : tuple of str or callable, optional
        The names evaluate gives: a tuple, or a function of the SceneKind (known before any solve).
    applies : callable, optional
        SceneKind -> bool: the scenes it reports on (default every scene).
    text : callable, optional
        (result, summary) -> [lines] of ``compfem solve``/``slide`` text, or None for none.
    tables : dict, optional
        {"batch" | "sweep": names} its columns in those tables; None (default): all its names, in
        every table, for the scenes it applies to.
    row : callable, optional
        (result, values) -> {name: scalar} its table cells; default its values.
    on_request : bool, optional
        Only in summaries that ask for it (``summary(include=(name,))``).
    text_without_contact : bool, optional
        Its text is printed also when the fabric does not touch the leg.
    """

    name: str
    evaluate: Callable
    names: tuple | Callable = ()
    applies: Callable = every_scene
    text: Callable | None = None
    tables: dict | None = None
    row: Callable | None = None
    on_request: bool = False
    text_without_contact: bool = False

    def names_for(self, kind):
        """List the names it gives for a scene of a kind.

        Parameters
        ----------
        kind : SceneKind
            The scene's kind.

        Returns
        -------
        list of str
            The names ([] where it does not apply).
        """
        if not self.applies(kind):
            return []
        return list(self.names(kind) if callable(self.names) else self.names)

    def columns_for(self, table, kind):
        """List its columns in a table for a scene of a kind.

        A declared tuple in every scene, a declared function of the SceneKind where it applies.

        Parameters
        ----------
        table : str
            "batch" or "sweep".
        kind : SceneKind
            The scene's kind.

        Returns
        -------
        list of str
            The column names.
        """
        if self.tables is None:
            return self.names_for(kind)
        columns = self.tables.get(table, ())
        if callable(columns):
            return list(columns(kind)) if self.applies(kind) else []
        return list(columns)

    def cells(self, result, values):
        """Return its table cells (scalars) from its summary values.

        Parameters
        ----------
        result : Result
            The result.
        values : dict
            What evaluate gave for it.

        Returns
        -------
        dict
            {column: scalar}.
        """
        return dict(values) if self.row is None else self.row(result, values)


_REGISTRY = {}


def _check_observable(obs):
    if not isinstance(obs, Observable):
        raise InputError(f"register_observable takes an Observable, got {type(obs).__name__}")
    if not isinstance(obs.name, str) or not obs.name.isidentifier():
        raise InputError(f"observable name must be a Python identifier (letters, digits, _), got {obs.name!r}")
    if not callable(obs.evaluate) or not callable(obs.applies) or not (obs.text is None or callable(obs.text)):
        raise InputError(f"observable {obs.name}: evaluate and applies must be functions, text a function or None")
    if not callable(obs.names) and not all(isinstance(n, str) and n for n in obs.names):
        raise InputError(f"observable {obs.name}: names must be non-empty strings or a function of the SceneKind, "
                         f"got {obs.names!r}")
    unknown = set(obs.tables or {}) - set(TABLES)
    if unknown:
        raise InputError(f"observable {obs.name}: tables are {', '.join(TABLES)}, got {sorted(unknown)[0]!r}")


def register_observable(obs, *, replace=False):
    """Add an Observable to the registry, after the others.

    Parameters
    ----------
    obs : Observable
        The observable.
    replace : bool, optional
        Replace one of the same name.

    Returns
    -------
    Observable
        obs itself.

    Raises
    ------
    InputError
        Not an Observable, a name that is not an identifier or is taken (unless replace), a value name
        another observable gives, or unknown tables.
    """
    _check_observable(obs)
    if obs.name in _REGISTRY and not replace:
        raise InputError(f"observable {obs.name!r} is registered already (replace=True to replace it)")
    if not callable(obs.names):  # names given per kind are checked where they meet (summary)
        taken = {n: o.name for o in _REGISTRY.values() if o.name != obs.name for n in _declared_names(o)}
        clash = [n for n in obs.names if n in taken]
        if clash:
            raise InputError(f"observable {obs.name}: name {clash[0]!r} is given by observable {taken[clash[0]]!r}")
    _REGISTRY[obs.name] = obs
    return obs


#: one scene of each kind, for the names an observable gives per kind
SAMPLE_KINDS = (SceneKind(), SceneKind(stocking=True, points=("B",)), SceneKind(soft=True), SceneKind(probe=True),
                SceneKind(explicit=True))


def _declared_names(obs):
    """The names an observable declares: its tuple, or what its function gives over SAMPLE_KINDS."""
    if not callable(obs.names):
        return list(obs.names)
    return list(dict.fromkeys(n for kind in SAMPLE_KINDS for n in obs.names_for(kind)))


def observable(name=None, *, names, **fields):
    """Register the decorated function as an Observable's evaluate.

    Parameters
    ----------
    name : str, optional
        The observable's name; default the function's.
    names : tuple of str or callable
        The names evaluate gives (with units in them), as for Observable.
    **fields
        Other Observable fields (applies, text, tables, row, on_request, ...).

    Returns
    -------
    callable
        The decorator; it returns the function unchanged.

    Raises
    ------
    InputError
        As `register_observable`.

    Examples
    --------
    >>> import compfem as cf
    >>> @cf.observable(names=("band_area_mm2",))
    ... def band_area(result):
    ...     return {"band_area_mm2": float((result.nodal_area_mm2 * result.band_weights).sum())}
    >>> res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(perimeter_mm=230))
    >>> print(f"{res.summary()['band_area_mm2']:.0f} mm^2 = 230 mm x {res.summary()['band_area_mm2'] / 230:.1f} mm")
    6898 mm^2 = 230 mm x 30.0 mm
    >>> cf.unregister_observable("band_area")
    """
    def register(evaluate):
        register_observable(Observable(name or evaluate.__name__, evaluate, names, **fields))
        return evaluate

    return register


def unregister_observable(name):
    """Remove an observable from the registry.

    Parameters
    ----------
    name : str
        Its name.

    Raises
    ------
    InputError
        No observable of that name.
    """
    if name not in _REGISTRY:
        raise InputError(f"no observable {name!r}; registered: {', '.join(_REGISTRY)}")
    del _REGISTRY[name]


def registered_observables():
    """The registered Observables, in registry order."""
    return tuple(_REGISTRY.values())


def active_observables(kind, include=(), observables=None):
    """The observables a summary of this kind has: those that apply, on-request ones only when included."""
    chosen = _REGISTRY.values() if observables is None else observables
    requested = {o.name for o in chosen if o.on_request}
    unknown = [name for name in include if name not in requested]
    if unknown:
        raise InputError(f"include: {unknown[0]!r} is not an observable given on request "
                         f"(those are: {', '.join(sorted(requested))})")
    return [o for o in chosen if o.applies(kind) and (not o.on_request or o.name in include)]


# -- the views -----------------------------------------------------------------------------------

def _ordered(names, view):
    """Names in the view's LAYOUT order, the others after in their given order."""
    layout = {name: k for k, name in enumerate(LAYOUT[view])}
    return sorted(names, key=lambda name: layout.get(name, len(layout)))


def _evaluate(result, observables, kind):
    values, given_by = {}, {}
    for obs in observables:
        out = obs.evaluate(result)
        undeclared = sorted(set(out) - set(obs.names_for(kind)))
        if undeclared:  # a table lays out its columns from the declared names before any solve
            raise InputError(f"observable {obs.name!r} gave {undeclared[0]!r}, which is not among the names it "
                             f"declares for this scene ({', '.join(obs.names_for(kind)) or 'none'})")
        for name in out:
            if name in given_by:
                raise InputError(f"observables {given_by[name]!r} and {obs.name!r} both give {name!r}")
            given_by[name] = obs.name
        values[obs.name] = out
    return values


def summary(result, include=(), observables=None):
    """The result's summary: every applying observable's values, JSON-ready, in LAYOUT order."""
    kind = scene_kind(result)
    per_observable = _evaluate(result, active_observables(kind, include, observables), kind)
    merged = {name: value for values in per_observable.values() for name, value in values.items()}
    return {name: merged[name] for name in _ordered(merged, "summary")}


def table_columns(table, kinds, observables=None, own=()):
    """The columns (output names) of a table ("batch" | "sweep") over scenes of these kinds, in LAYOUT order;
    `own` the names the table adds itself (a sweep's hoop tangent...)."""
    chosen = _REGISTRY.values() if observables is None else observables
    names = []
    for obs in chosen:
        if obs.on_request:
            continue
        for kind in kinds or [SceneKind()]:
            names += [n for n in obs.columns_for(table, kind) if n not in names]
    return _ordered(names + [n for n in own if n not in names], table)


def table_row(table, result, columns, observables=None):
    """One row of a table for a result: {column: scalar} over `columns` (None where nothing gives one)."""
    kind = scene_kind(result)
    chosen = [o for o in active_observables(kind, (), observables) if o.columns_for(table, kind)]
    row = dict.fromkeys(columns)
    for obs, values in zip(chosen, _evaluate(result, chosen, kind).values()):
        cells = obs.cells(result, values)
        row.update({name: cells.get(name) for name in obs.columns_for(table, kind) if name in row})
    return row


def render_text(result, summary_values, observables=None):
    """The CLI text of a result (its summary given): each observable's lines in LAYOUT["text"] order; without
    contact only those of observables with text_without_contact."""
    kind = scene_kind(result)
    chosen = [o for o in (_REGISTRY.values() if observables is None else observables)
              if o.text is not None and o.applies(kind) and (result.contact or o.text_without_contact)]
    order = {name: k for k, name in enumerate(LAYOUT["text"])}
    lines = []
    for obs in sorted(chosen, key=lambda o: order.get(o.name, len(order))):
        lines += obs.text(result, summary_values)
    return "\n".join(lines)


# -- the built-in observables ----------------------------------------------------------------------

HEADLINE_POINT = "B"  # the standards' classes are of the pressure at the ankle, point B: a stocking's headline
#: a stocking's batch columns per measuring point P ("P.height_mm", ...) and the points() key each reads
POINT_COLUMNS = {"height_mm": "height_mm", "girth_mm": "girth_mm", "pressure_kpa": "mean_pressure_kpa",
                 "pressure_mmhg": "mean_pressure_mmhg", "ratio_to_B": "ratio_to_B"}


def headline_point(res):
    """A stocking's headline point: {"point": "B", "height_mm", "girth_mm", "pressure_kpa"} (B's band mean over
    graduation.POINT_BAND_MM), None on a stocking without B (a leg of no height range, no [points] B); None
    for a single zone (its headline is its central band)."""
    if not scene_kind(res).stocking:
        return None
    entry = res.points().get(HEADLINE_POINT)
    if entry is None or "mean_pressure_kpa" not in entry:
        return None
    return {"point": HEADLINE_POINT, "height_mm": entry["height_mm"], "girth_mm": entry["girth_mm"],
            "pressure_kpa": entry["mean_pressure_kpa"]}


def headline_pressure_kpa(res):
    """The pressure (kPa) a result is summed up by (mean_pressure_kpa, its compression classes, the batch's and
    the sweep's column, the maps' titles): a single zone's central band mean; a stocking's band mean at point B
    (None without B), never a mean over the whole stocking."""
    if scene_kind(res).stocking:
        point = headline_point(res)
        return None if point is None else point["pressure_kpa"]
    return res.mean_pressure_kpa


def headline_label(res):
    """The headline in words, for titles: "B (160 mm, girth 203 mm): 27.0 mmHg = 3.600 kPa" for a stocking,
    "ankle, leg perimeter 230 mm: band mean 2.178 kPa = 16.3 mmHg" for a single zone."""
    pressure = headline_pressure_kpa(res)
    if not scene_kind(res).stocking:
        return (f"{res.fabric.zone.name}, leg perimeter {res.perimeter_mm:g} mm: band mean "
                f"{pressure:.3f} kPa = {kpa_to_mmhg(pressure):.1f} mmHg")
    point = headline_point(res)
    if point is None:
        return f"stocking: no point {HEADLINE_POINT} on it (give [points] {HEADLINE_POINT} = height_mm)"
    return (f"{point['point']} ({point['height_mm']:.0f} mm, girth {point['girth_mm']:.0f} mm): "
            f"{kpa_to_mmhg(pressure):.1f} mmHg = {pressure:.3f} kPa")


def _headline(res):
    point = headline_point(res) or dict.fromkeys(("point", "height_mm", "girth_mm", "pressure_kpa"))
    pressure = point["pressure_kpa"]
    return {"headline_point": point["point"], "headline_height_mm": point["height_mm"],
            "headline_girth_mm": point["girth_mm"], "headline_pressure_kpa": pressure,
            "headline_pressure_mmhg": None if pressure is None else kpa_to_mmhg(pressure)}


def _headline_text(res, s):
    if s["headline_point"] is None:
        return [headline_label(res)]
    classes = s["compression_classes"] or {}
    return [f"headline {headline_label(res)}; class at {s['headline_point']}: "
            + ", ".join(f"{STANDARDS[k].name} {classes.get(k) or STANDARDS[k].classify(s['headline_pressure_mmhg'])}"
                        for k in STANDARDS)  # "below I", "between I and II" where no class
            + extrapolated_note(res)]


def extrapolated_note(res):
    """'; EXTRAPOLATED yarn (zone 'ankle' to strain 1.17, its data end at 1.09)' for a result whose yarn strain
    went past its curve's data (extrapolate='linear'), else ''."""
    past = res.yarn_past_data()
    if not past:
        return "; EXTRAPOLATED yarn" if res.extrapolated else ""
    return "; EXTRAPOLATED yarn (" + ", ".join(
        f"zone {name!r} to strain {p['max_strain']:.3g}, its data end at {p['data_end_strain']:.3g}"
        for name, p in past.items()) + ")"


def point_extrapolated_note(points):
    """'; EXTRAPOLATED yarn at B, C (*)' where a stocking's measuring points (points(): {name: {..., "extrapolated"}})
    rest on an extrapolated yarn, for a line that reads a class or a ratio off them; else ''."""
    names = [name for name, p in points.items() if p.get("extrapolated")]
    return f"; EXTRAPOLATED yarn at {', '.join(names)} (*)" if names else ""


def compression_text(found):
    """The one line that says where and how much the knit is compressed (a `compression` dict)."""
    return (f"the knit is compressed ({'axially' if found['direction'] == 'axial' else 'round the leg'}): its smallest "
            f"principal stretch is {found['smallest_principal_stretch']:.3f} at {found['height_mm']:.1f} mm on the leg "
            f"(zone {found['zone']!r}), {found['elements']} of {found['of_elements']} elements compressed between "
            f"{found['from_height_mm']:.1f} and {found['to_height_mm']:.1f} mm; a knit does not carry compression (it "
            "wrinkles), the membrane model does, so the pressure there is not a knit's (an axially free tube sliding "
            "down a taper? hold it: free_z = false)")


#: the footnote of a table whose rows marked * are points whose yarn strain went past its curve's data
EXTRAPOLATED_FOOTNOTE = ("* EXTRAPOLATED yarn: the yarn strain within this point's 10 mm band went past its curve's "
                         "data (extrapolate='linear'); its pressure rests on the curve's end slope, not on data")


def _band(res):
    """The band's mean (its total normal force over its area) and spread round the leg; a stocking's band is
    point B's (graduation.POINT_BAND_MM of fabric at B)."""
    pressure = headline_pressure_kpa(res)
    if scene_kind(res).stocking:
        entry = res.points().get(HEADLINE_POINT, {})
        return {"mean_pressure_kpa": pressure, "std_pressure_kpa": entry.get("std_pressure_kpa"),
                "mean_pressure_mmhg": None if pressure is None else kpa_to_mmhg(pressure)}
    return {"mean_pressure_kpa": pressure, "std_pressure_kpa": res.std_pressure_kpa,
            "contact_std_pressure_kpa": res.contact_std_pressure_kpa, "mean_pressure_mmhg": kpa_to_mmhg(pressure),
            "band_length_mm": res.band_length_mm, "band_edge_zone_mm": res.fabric.mesh.edge_zone_mm}


def _band_names(kind):
    if kind.stocking:
        return ("mean_pressure_kpa", "std_pressure_kpa", "mean_pressure_mmhg")
    return ("mean_pressure_kpa", "std_pressure_kpa", "contact_std_pressure_kpa", "mean_pressure_mmhg", "band_length_mm",
            "band_edge_zone_mm")


def _stocking_band(res):
    """The local pressure (one unit cell) over the whole stocking less its cut edges: named so, never a headline."""
    low, high = res.covered_mm
    return {"stocking_band_mm": [low, high], "stocking_band_mean_pressure_kpa": res.stocking_band_mean_pressure_kpa,
            "stocking_band_min_pressure_kpa": res.band_min_pressure_kpa,
            "stocking_band_max_pressure_kpa": res.band_max_pressure_kpa,
            "stocking_band_max_location": res.band_max_location,
            "stocking_band_contact_fraction": res.band_contact_fraction}


def _classes(res):
    pressure = headline_pressure_kpa(res)
    return {"compression_classes": compression_classes(kpa_to_mmhg(pressure))
            if res.contact and pressure is not None else None}


def _class_columns(kind):
    return () if kind.stocking else tuple(f"compression_class.{k}" for k in STANDARDS)


def _class_cells(res, values):
    classes = values["compression_classes"] or {}
    return {f"compression_class.{k}": classes.get(k) for k in STANDARDS}


def _zones_only(text):
    """A text of a single-zone result (a stocking prints its own block)."""
    return lambda res, s: [] if scene_kind(res).stocking else text(res, s)


def _scene_text(res, s):
    z = res.fabric.zone
    if not res.contact:
        return [f"zone {z.name}: P0 {z.initial_perimeter_mm:g} mm, leg perimeter {res.leg.perimeter_mm:g} mm",
                s["note"] or "no contact: pressure 0"]
    return [f"zone {z.name}: P0 {z.initial_perimeter_mm:g} mm, Cd {z.course_density_per_mm:g} /mm, "
            f"leg perimeter {res.leg.perimeter_mm:g} mm (hoop strain {s['hoop_strain']:.4f})"]


def _band_text(res, s):
    short = "" if s["band_length_mm"] >= BAND_LENGTH_MM else (
        f", shortened from {BAND_LENGTH_MM:g} mm to keep {s['band_edge_zone_mm']:.3g} mm clear of each cut edge"
        if res.fabric.mesh.band_clear_of_edges() else
        f", shortened from {BAND_LENGTH_MM:g} mm; too short a tube: the cut edges' {s['band_edge_zone_mm']:.3g} mm "
        "zones reach into it")
    return [f"mean interface pressure {s['mean_pressure_kpa']:.4f} kPa = {s['mean_pressure_mmhg']:.2f} mmHg "
            f"(std {s['std_pressure_kpa']:.2e} kPa over the central {s['band_length_mm']:.3g} mm band{short})"]


def _laplace_text(res, s):
    if s["laplace_pressure_kpa"] is None:
        return [s["laplace_reference_note"]]
    if s["laplace_reference_applies"] is False:
        return [f"Laplace {s['laplace_pressure_kpa']:.4f} kPa: {s['laplace_reference_note']}"]
    line = f"Laplace (exact hoop balance, same inputs) {s['laplace_pressure_kpa']:.4f} kPa"
    discrete = s.get("discrete_reference_pressure_kpa")
    if discrete is not None and abs(discrete - s["laplace_pressure_kpa"]) > REFERENCE_RTOL * max(discrete, s["laplace_pressure_kpa"]):
        # the inscribed polygon's balance differs from the circle's by more than the FE tolerance: say which holds
        line += (f"; the discretised tube's exact balance (inscribed polygon) {s['discrete_reference_pressure_kpa']:.4g} "
                 "kPa is the FE's reference this near P0")
    return [line]


def _distribution(res):
    return {"band_contact_fraction": res.band_contact_fraction,
            "band_min_pressure_kpa": res.band_min_pressure_kpa,
            "band_max_pressure_kpa": res.band_max_pressure_kpa,
            "band_p5_pressure_kpa": res.band_pressure_percentile_kpa(5),
            "band_p95_pressure_kpa": res.band_pressure_percentile_kpa(95),
            "band_max_location": res.band_max_location,
            "local_pressure_window_mm": [float(np.mean(w)) for w in res.cell_window_mm],
            "local_pressure_window_on_leg_mm": list(res.cell_window_on_leg_mm)}


def _distribution_text(res, s):
    # on a leg without rotation symmetry (or a pressure that varies round it) the spread is worth a line
    if "rotation" in res.leg.symmetry() and s["std_pressure_kpa"] <= 1e-3 * s["mean_pressure_kpa"]:
        return []
    where = s["band_max_location"]
    return [f"round the leg (one unit cell windows): min {s['band_min_pressure_kpa']:.3f}, 5th percentile "
            f"{s['band_p5_pressure_kpa']:.3f}, 95th {s['band_p95_pressure_kpa']:.3f}, max "
            f"{s['band_max_pressure_kpa']:.3f} kPa at {where['angle_deg']:.0f} deg, z {where['height_mm']:.1f} mm"]


def _classes_text(res, s):
    if scene_kind(res).probe:
        return []  # the probe's lines name the reading's class beside the band mean's
    classes = s["compression_classes"]
    return ["compression class at this pressure: " + ", ".join(  # "below I", "between I and II" where no class
        f"{STANDARDS[k].name} {classes[k] or STANDARDS[k].classify(s['mean_pressure_mmhg'])}" for k in STANDARDS)
        + extrapolated_note(res)]  # a class read off an extrapolated pressure says so on its own line


def _model(res):
    report = res.report
    return {"model": {k: report["model"][k] for k in ("kind", "reason")} if "model" in report else None,
            "note": report.get("note", "")}


def _model_text(res, s):
    return [] if scene_kind(res).explicit else [f"{res.report['model']['kind']} model: {res.report['model']['reason']}"]


def _probe(res):
    reading = res.probe_reading_kpa
    return {"probe_reading_kpa": reading, "probe_reading_mmhg": kpa_to_mmhg(reading),
            "probe_compression_classes": compression_classes(kpa_to_mmhg(reading)) if res.contact else None,
            "probe_note": "mean_pressure_kpa and the band statistics leave the probe's footprint (and a lens's rim) out; "
                          "probe_compression_classes are the classes of the reading (what a sensor user compares)"}


def _probe_text(res, s):
    probe = res.leg.probe
    lines = [f"{probe.kind} probe ({probe.diameter_mm:g} mm across at {probe.angle_deg:g} deg, {probe.height_mm:g} mm) "
             f"reads {s['probe_reading_kpa']:.4f} kPa = {s['probe_reading_mmhg']:.2f} mmHg "
             "(the band's mean above leaves it out)"]
    if s["probe_compression_classes"] is not None:  # the class line: the reading's, beside the band mean's
        def named(classes):
            return ", ".join(f"{STANDARDS[k].name} {classes[k] or 'none'}" for k in STANDARDS)

        band = kpa_to_mmhg(res.mean_pressure_kpa)
        lines.append(f"compression class at the probe's reading {s['probe_reading_mmhg']:.1f} mmHg: "
                     f"{named(s['probe_compression_classes'])}; at the band mean {band:.1f} mmHg: "
                     f"{named(compression_classes(band))}" + extrapolated_note(res))
    return lines


def _run(res):
    return {"newton_iterations": res.report.get("newton_iterations", 0),
            "wall_time_s": res.report.get("wall_time_s", 0.0), "n_dofs": res.report.get("n_dofs", 0)}


def _run_text(res, s):
    r = res.report
    extrapolated = "; yarn curve EXTRAPOLATED" if res.extrapolated else ""
    if scene_kind(res).explicit:
        return [f"explicit: {r['n_dofs']} DOFs, {r['steps']} steps of {r['time_step_s']:.3g} s "
                f"({r['physical_time_s']:.3g} s simulated, mass scaling {r['mass_scaling']:g}), "
                f"max pull force {r['max_pull_force_n']:.3g} N, {r['wall_time_s']:.1f} s" + extrapolated]
    estimate = r.get("estimate")
    estimated = "" if estimate is None else (f" (estimated {estimate['wall_time_s']:.2g} s, up to "
                                             f"{estimate['most_wall_time_s']:.2g} s, {estimate['peak_memory_gb']:.2g} GB)")
    return [f"{r['n_dofs']} DOFs, {r.get('newton_iterations', 0)} Newton iterations, "
            f"{r.get('preconditioner_setups', 0)} preconditioner set-ups, {r['wall_time_s']:.2f} s" + estimated
            + extrapolated]


#: what the estimate before a static solve (solvers/cost.py, in res.report["estimate"]) reports
ESTIMATE_KEYS = ("kind", "n_dofs", "wall_time_s", "most_wall_time_s", "peak_memory_gb", "machine", "note")


def _estimate(res):
    found = res.report.get("estimate")
    return {"estimate": None if found is None else {k: found[k] for k in ESTIMATE_KEYS if k in found}}


def _tissue(res):
    _, hydro, mises = res.tissue_stresses_kpa
    return {"max_indentation_mm": res.max_indentation_mm, "tissue_max_von_mises_kpa": float(mises.max()),
            "tissue_min_hydrostatic_kpa": float(hydro.min()),
            "tissue_model": {k: res.report["tissue"][k] for k in ("kind", "reason")}}


def _tissue_text(res, s):
    t = res.report["tissue"]
    rigid = f"; on the rigid skin {s['rigid_leg_pressure_kpa']:.4f} kPa" if "rigid_leg_pressure_kpa" in s else ""
    return [f"soft leg ({t['kind']} tissue, {t['tissue_elements']} elements): skin indented by up to "
            f"{s['max_indentation_mm']:.3f} mm; tissue von Mises up to {s['tissue_max_von_mises_kpa']:.3f} kPa, "
            f"hydrostatic down to {s['tissue_min_hydrostatic_kpa']:.3f} kPa" + rigid]


def _stocking(res):
    profile = res.profile()
    return {"zones": res.zone_table(), "points": res.points(), "classes": res.classes(),
            "profile": [{"height_mm": float(h), "mean_pressure_kpa": float(m), "std_pressure_kpa": float(s)}
                        for h, m, s in zip(profile["height_mm"], profile["mean_pressure_kpa"],
                                           profile["std_pressure_kpa"])],
            "point_band_mm": res.point_band_mm}


def _stocking_text(res, s):
    """The stocking's zones, its measuring points and its classes."""
    lines = [f"stocking: {len(s['zones'])} zones, {res.fabric.zone.cells_around} columns, "
             f"{res.fabric.zone.rows} courses ({s['n_dofs']} DOFs, {s['model']['kind']} model, "
             f"{s['wall_time_s']:.1f} s)"]
    for z in s["zones"]:
        lines.append(f"  zone {z['name']:>8s} {z['start_height_mm']:6.0f}-{z['end_height_mm']:<6.0f} mm  P0 "
                     f"{z['initial_perimeter_mm']:6.1f} mm  Cd {z['course_density_per_mm']:.3f} /mm")
    lines.append(f"  {'point':>5s} {'z mm':>6s} {'girth':>6s} {'kPa':>7s} {'mmHg':>6s} {'/B':>5s}  hoop ref kPa")
    past = res.yarn_past_data()
    for name, p in s["points"].items():
        if p.get("outside"):
            lines.append(f"  {name:>5s} {p['height_mm']:6.0f}  {p['note']}")
            continue
        mark = " *" if p.get("extrapolated") else ""
        lines.append(f"  {name:>5s} {p['height_mm']:6.0f} {p['girth_mm']:6.1f} {p['mean_pressure_kpa']:7.3f} "
                     f"{p['mean_pressure_mmhg']:6.2f} {p.get('ratio_to_B') or 0:5.2f}  {p['hoop_reference_kpa']:.3f}{mark}")
    if any(p.get("extrapolated") for p in s["points"].values()):
        lines.append("  " + EXTRAPOLATED_FOOTNOTE)
    for check in (s["classes"] or {}).values():
        reference = [r for r in check["rules"] if r["status"] == "reference profile"]
        if reference:
            lines.append(f"  {check['standard']}: ratios to B " + ", ".join(
                f"{r['point']} {r['ratio']:.2f} (Sigel {r['reference_ratio']:.2f})" for r in reference))
            continue
        lines.append(f"  {check['standard']}: {class_text(check)}; {verdict_text(check)}"
                     + point_extrapolated_note(s["points"]))
    hint = next((h for h in map(graduation_hint, (s["classes"] or {}).values()) if h), None)
    if hint:
        lines.append(f"  hint: {hint}")
    return lines


def _stocking_columns(kind):
    """A stocking's batch columns: per measuring point P of the scene P.height_mm, P.girth_mm, P.pressure_kpa,
    P.pressure_mmhg, P.ratio_to_B; per class standard class_at_B.<std> and graduation.<std> (its sourced graduation rules pass; empty where it
    has none, as NF G30-102 here)."""
    return (tuple(f"{p}.{column}" for p in kind.points for column in POINT_COLUMNS)
            + tuple(f"class_at_B.{k}" for k in STANDARDS) + tuple(f"graduation.{k}" for k in STANDARDS))


def _stocking_cells(res, values):
    cells = {}
    for name, entry in values["points"].items():
        cells.update({f"{name}.{column}": entry.get(key) for column, key in POINT_COLUMNS.items()})
    checks = values["classes"] or {}
    for k in STANDARDS:
        check = checks.get(k)
        cells[f"class_at_B.{k}"] = None if check is None else check["class_at_B"]
        cells[f"graduation.{k}"] = None if check is None else check["graduation_passed"]
    return cells


def _max(values):
    return float(values.max()) if values.size else 0.0


BUILT_IN = (
    # a stocking has no one leg perimeter: its headline point's girth is headline_girth_mm
    Observable("scene", lambda res: {"zone": "stocking"} if scene_kind(res).stocking else
               {"zone": res.fabric.zone.name, "perimeter_mm": res.perimeter_mm},
               lambda kind: ("zone",) if kind.stocking else ("zone", "perimeter_mm"), text=_zones_only(_scene_text),
               tables={"sweep": ("perimeter_mm",)}, text_without_contact=True),
    # a stocking's headline: point B, where the standards' classes are read
    Observable("headline", _headline, ("headline_point", "headline_height_mm", "headline_girth_mm",
                                       "headline_pressure_kpa", "headline_pressure_mmhg"),
               applies=lambda kind: kind.stocking, text=_headline_text, tables={}, text_without_contact=True),
    # the band's mean: its total normal force over its area (see Result); a stocking's: point B's band
    Observable("band", _band, _band_names, text=_zones_only(_band_text),
               tables={t: ("mean_pressure_kpa", "std_pressure_kpa", "mean_pressure_mmhg") for t in TABLES}),
    # the exact hoop balance of the uniform tube (Laplace's law) the band mean is checked against
    Observable("laplace", lambda res: {"laplace_pressure_kpa": res.laplace_pressure_kpa,
                                       "laplace_pressure_mmhg": res.laplace_pressure_mmhg,
                                       "laplace_reference_applies": res.report.get("reference", {}).get("applies"),
                                       "laplace_reference_note": res.report.get("reference", {}).get("note", ""),
                                       "discrete_reference_pressure_kpa":
                                           res.report.get("reference", {}).get("discrete_pressure_kpa")},
               ("laplace_pressure_kpa", "laplace_pressure_mmhg", "laplace_reference_applies", "laplace_reference_note",
                "discrete_reference_pressure_kpa"),
               text=_zones_only(_laplace_text), tables={t: ("laplace_pressure_kpa",) for t in TABLES}),
    # the hoop strain of the central band (a single zone's); the yarns' largest strain and force anywhere
    Observable("strain", lambda res: ({} if scene_kind(res).stocking else {"hoop_strain": res.hoop_strain})
               | {"max_yarn_strain": _max(res.yarn_strain), "max_yarn_force_n": _max(res.yarn_force_n)},
               lambda kind: ("max_yarn_strain", "max_yarn_force_n") if kind.stocking
               else ("hoop_strain", "max_yarn_strain", "max_yarn_force_n"),
               tables={"batch": ("max_yarn_strain",), "sweep": ("hoop_strain", "max_yarn_strain")}),
    # the local pressure (one unit cell windows) round the band
    Observable("distribution", _distribution,
               ("band_contact_fraction", "band_min_pressure_kpa", "band_max_pressure_kpa", "band_p5_pressure_kpa",
                "band_p95_pressure_kpa", "band_max_location", "local_pressure_window_mm",
                "local_pressure_window_on_leg_mm"),
               applies=lambda kind: not kind.stocking, text=_distribution_text,
               tables={"batch": ("band_min_pressure_kpa", "band_max_pressure_kpa")}),
    Observable("stocking_band", _stocking_band,
               ("stocking_band_mm", "stocking_band_mean_pressure_kpa", "stocking_band_min_pressure_kpa",
                "stocking_band_max_pressure_kpa", "stocking_band_max_location", "stocking_band_contact_fraction"),
               applies=lambda kind: kind.stocking, tables={}),
    Observable("status", lambda res: {"contact": res.contact, "converged": res.converged, "extrapolated": res.extrapolated},
               ("contact", "converged", "extrapolated"),
               tables={"batch": ("contact", "extrapolated"), "sweep": ("contact", "converged", "extrapolated")}),
    # the class of the headline pressure under each standard (a stocking's: at B)
    Observable("classes", _classes, ("compression_classes",), text=_zones_only(_classes_text),
               tables={"batch": _class_columns}, row=_class_cells),
    Observable("model", _model, ("model", "note"), text=_zones_only(_model_text), tables={"batch": ("model",)},
               row=lambda res, v: {"model": (v["model"] or {}).get("kind"), "note": v["note"]}),
    Observable("probe", _probe, ("probe_reading_kpa", "probe_reading_mmhg", "probe_compression_classes", "probe_note"),
               applies=lambda kind: kind.probe, text=_zones_only(_probe_text), tables={"batch": ("probe_reading_kpa",)}),
    # where the membrane is compressed (solvers.result.compression), where a knit would wrinkle: said in the text too
    Observable("compression", lambda res: {"compression": res.report.get("compression")}, ("compression",),
               text=lambda res, s: [f"warning: {compression_text(s['compression'])}"] if s["compression"] else [],
               tables={}),
    Observable("warnings", lambda res: {"warnings": list(res.warnings)}, ("warnings",),
               tables={t: ("warnings",) for t in TABLES},
               row=lambda res, v: {"warnings": "; ".join(v["warnings"]) or None}),
    Observable("run", _run, ("newton_iterations", "wall_time_s", "n_dofs"), text=_zones_only(_run_text),
               tables={"batch": ("newton_iterations", "n_dofs"), "sweep": ("newton_iterations", "wall_time_s")}),
    # the cost model's estimate before the solve (its time, memory and the machine it was measured on)
    Observable("estimate", _estimate, ("estimate",), applies=lambda kind: not kind.explicit, tables={}),
    Observable("tissue", _tissue, ("max_indentation_mm", "tissue_max_von_mises_kpa", "tissue_min_hydrostatic_kpa",
                                   "tissue_model"),
               applies=lambda kind: kind.soft, text=_zones_only(_tissue_text), tables={}),
    # the same fabric on the soft leg's skin held rigid: on request (it is a second solve's figure)
    Observable("rigid_leg", lambda res: {"rigid_leg_pressure_kpa": res.rigid_leg_pressure_kpa},
               ("rigid_leg_pressure_kpa",), applies=lambda kind: kind.soft, tables={}, on_request=True),
    # a stocking's measuring points, graduation and classes along the leg (graduation.StockingResult)
    Observable("stocking", _stocking, ("zones", "points", "classes", "profile", "point_band_mm"),
               applies=lambda kind: kind.stocking, text=_stocking_text, tables={"batch": _stocking_columns},
               row=_stocking_cells, text_without_contact=True),
    Observable("explicit", lambda res: {"explicit": {k: res.report[k] for k in EXPLICIT_REPORT_KEYS}}, ("explicit",),
               applies=lambda kind: kind.explicit, tables={}, on_request=True),
)

#: each view's built-in outputs in the order they had before the registry (the text's by observable)
LAYOUT = {
    "summary": ("zone", "perimeter_mm", "headline_point", "headline_height_mm", "headline_girth_mm",
                "headline_pressure_kpa", "headline_pressure_mmhg", "mean_pressure_kpa", "std_pressure_kpa", "contact_std_pressure_kpa",
                "band_length_mm", "band_edge_zone_mm",
                "laplace_pressure_kpa", "mean_pressure_mmhg", "laplace_pressure_mmhg", "laplace_reference_applies",
                "laplace_reference_note", "discrete_reference_pressure_kpa", "hoop_strain", "max_yarn_strain", "max_yarn_force_n",
                "band_contact_fraction", "band_min_pressure_kpa", "band_max_pressure_kpa", "band_p5_pressure_kpa",
                "band_p95_pressure_kpa", "band_max_location", "local_pressure_window_mm",
                "local_pressure_window_on_leg_mm", "stocking_band_mm",
                "stocking_band_mean_pressure_kpa", "stocking_band_min_pressure_kpa", "stocking_band_max_pressure_kpa",
                "stocking_band_max_location", "stocking_band_contact_fraction", "contact", "converged",
                "extrapolated", "compression_classes", "model", "note", "probe_reading_kpa", "probe_reading_mmhg",
                "probe_note", "compression", "warnings", "estimate", "newton_iterations", "wall_time_s", "n_dofs", "max_indentation_mm",
                "tissue_max_von_mises_kpa", "tissue_min_hydrostatic_kpa", "tissue_model", "rigid_leg_pressure_kpa",
                "zones", "points", "classes", "profile", "point_band_mm", "explicit"),
    "batch": ("mean_pressure_kpa", "std_pressure_kpa", "mean_pressure_mmhg",
              *(f"compression_class.{k}" for k in STANDARDS),
              *(f"{p}.{column}" for p in MEASURING_POINTS for column in POINT_COLUMNS),
              *(f"class_at_B.{k}" for k in STANDARDS), *(f"graduation.{k}" for k in STANDARDS), "laplace_pressure_kpa",
              "band_min_pressure_kpa", "band_max_pressure_kpa", "max_yarn_strain", "probe_reading_kpa", "contact",
              "extrapolated", "model", "n_dofs", "newton_iterations", "warnings"),
    # hoop_tangent_n_per_mm ... compression_class and message are the sweep's own (compfem.sweep)
    "sweep": ("perimeter_mm", "mean_pressure_kpa", "mean_pressure_mmhg", "std_pressure_kpa", "laplace_pressure_kpa",
              "contact", "converged", "extrapolated", "hoop_strain", "max_yarn_strain", "hoop_tangent_n_per_mm",
              "uniform_state_stable", "negative_eigenvalues", "compression_class", "newton_iterations", "wall_time_s",
              "message", "warnings"),
    "text": ("scene", "band", "probe", "distribution", "classes", "tissue", "laplace", "model", "run", "headline",
             "stocking", "compression"),
}

for _obs in BUILT_IN:
    register_observable(_obs)
