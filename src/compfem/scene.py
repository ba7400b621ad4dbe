"""Scene files (TOML): zone, shell, yarn, leg and solver options, validated with clear errors.

    [zone]                      # a preset, optionally overridden, or all fields given
    preset = "ankle"            # "ankle" | "calf"
    initial_perimeter_mm = 148  # P0
    course_density_per_mm = 1.467
    length_mm = 50
    thickness_mm = 1.0
    helices = 2

    [shell]
    law = "hencky"              # "hencky" | "svk" | "neo-hookean"
    E_mpa = 0.02
    nu = 0.1

    [yarn]
    curve = "default"           # "default" | "none" | path to a strain,force_n CSV (relative to the scene)
    delimiter = ","             # the CSV's: "," | ";" | "tab" | "space" (with ";", tab, space: decimal commas read)
    strain_unit = "fraction"    # "fraction" | "percent" (unset: a fraction; strains reaching 5 refused as percent)
    force_unit = "N"            # "N" | "cN" | "mN" | "gf" (unset: N, or the header's force_cn, ...)
    extrapolate = "none"        # "none" | "linear"

    [leg]
    shape = "cylinder"          # "cylinder" | "ellipse" | "profile" | "surface" | "faceted" | "soft" |
                                #   a kind registered with compfem.register_leg_kind (compfem.legs.registry)
    perimeter_mm = 230          # cylinder, ellipse, faceted
    aspect_ratio = 1.3          # ellipse, profile: a / b >= 1
    heights_mm = [100, 160, 300, 370]   # profile: girths at heights along the leg
    girths_mm = [215, 203, 320, 354]
    surface = "leg.stl"         # surface: any file meshio reads, relative to the scene file, or
                                #   the name of a shipped leg: "makehuman_left_leg.ply"
    units = "mm"                # surface: the file's coordinates, "mm" | "cm" | "m"
    up_axis = "z"               # surface: the file's axis up the leg, "z" | "y" (y up: (x, y, z) -> (x, -z, y)) | "x"
    scale = 1.0                 # surface: the sections' radii times this (a larger or smaller leg, heights kept)
    harmonics = 8               # surface: Fourier terms round a section; smoothing_mm along the axis
    centreline = false          # surface: true: the sections about their own centres (a stocking from ankle to thigh)
    facet_mm = 4.5              # faceted: the facets' size
    fabric_centre_height_mm = 160   # profile, surface: where the fabric's centre sits on the leg (mm from the
                                #   floor along the leg's axis, as every height on a leg)
                                #   (the old spelling fabric_center_height_mm is read as well)

    [[zone]]                    # a graduated stocking instead of one [zone]: one table per zone, from the ankle up
    name = "ankle"
    start_height_mm = 100       # on the leg's height axis
    end_height_mm = 220
    initial_perimeter_mm = 148
    course_density_per_mm = 1.467
    yarn = { curve = "stiff.csv" }   # optional: the zone's own yarn curve ([yarn] keys) and
    shell = { law = "hencky", E_mpa = 0.03 }   # shell law ([shell] keys)

    [stocking]                  # with [[zone]]: what all zones share
    transition_courses = 4
    thickness_mm = 1.0
    helices = 2
    columns = 217               # needles round the leg (default: the largest round(P0 Cd) of the zones)

    [points]                    # with [[zone]]: measuring-point heights on the leg (mm); B and C are found on
    B = 160                     #   the leg's girth where not given
    C = 380

    [leg]                       # a soft leg (compfem.legs.soft): tissue over bone under the skin
    shape = "soft"
    section = "ellipse"         # "circle" | "ellipse" | "surface", with that rigid kind's keys
    perimeter_mm = 240
    aspect_ratio = 1.3
    bone_radius_mm = 12         # one bone at the axis; or [[leg.bone]] tables (centre_x_mm, centre_y_mm,
                                #   radius_mm), the first meshed exactly; on the shipped MakeHuman leg the
                                #   tibia and fibula are placed by default (legs.soft.makehuman_bones)
    [tissue]
    law = "neo-hookean"
    E_kpa = 20                  # the deepest tissue
    nu = 0.49                   # [0, 0.5)
    model = "auto"              # "auto" | "axisymmetric" | "plane-strain" | "3d"
    around = 64                 # elements round the section; radial = [2, 4]: per layer, skin inward
    axial_size_mm = 5           # the 3-D body's element size along the leg (under the fabric; graded beyond)
    beyond_mm = 100             # tissue past each end of the fabric, ends free (default: 2 fabric lengths;
                                #   0: the tissue spans the fabric only, its ends held axially)
    [[tissue.layer]]            # from the skin inward, above the deepest tissue
    thickness_mm = 5
    E_kpa = 10
    nu = 0.49

    [probe]                     # a pressure sensor between fabric and leg (compfem.probe); the whole tube is solved
    kind = "rigid"              # a force sensor's dome: the normal force on its face is the reading ("bladder": air)
    diameter_mm = 20
    thickness_mm = 1.0
    angle_deg = 0               # round the leg, from its x axis
    height_mm = 50              # on the leg (default: the fabric's centre)

    [[item]]                    # more items of the System: a kind registered with compfem.register_item_kind
    kind = "elastic-foundation" # (examples/09_parts_of_your_own.py registers this one) and its fields
    stiffness_kpa_per_mm = 2.0

    [solver]
    free_z = false
    refine = 1
    contact_surface = "midsurface"   # "midsurface" | "inner" (the fabric's inner face on the leg)
    friction = 0.0              # Coulomb coefficient mu between fabric and leg (0: frictionless, the default;
                                # a rigid leg only; compfem.friction); friction_slip_mm its regularisation
"""

import json
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from .errors import InputError, check_positive
from .graduation import check_point_heights, measuring_point_heights
from .knit import PAPER_ZONES, Zone
from .legs import registry as leg_registry
from .legs.base import centre_keyword
from .legs.soft import BONE_SCHEMA, SOFT_SECTIONS  # noqa: F401 (their old home, still importable)
from .legs.surface_file import SHIPPED_LEGS  # noqa: F401 (their old home, still importable)
from .probe import PROBE_KINDS, Probe
from .reduction import leg_placement_mm
from .materials import MEMBRANE_LAWS, YarnCurve, default_yarn_curve, membrane_law
from .materials.yarn import DELIMITERS, FORCE_UNITS_N, STRAIN_UNITS, check_assumptions
from .model import Fabric
from .solvers.options import SolverOptions, solver_options
from .solvers.static import CONTACT_SURFACES
from .standards import MEASURING_POINTS
from .system import item_from_table
from .stocking import Stocking, StockingZone

#: the keys of each [[tissue.layer]] table
LAYER_SCHEMA = {"thickness_mm": "number", "E_kpa": "number", "nu": "number"}

#: what each key of each section holds: "number" (int or float, not bool), "whole" (an integer),
#: "bool", "string", or a tuple of the allowed strings
SCHEMA = {
    "zone": {"preset": tuple(PAPER_ZONES), "initial_perimeter_mm": "number", "course_density_per_mm": "number",
             "length_mm": "number", "thickness_mm": "number", "helices": "whole"},
    "shell": {"law": tuple(MEMBRANE_LAWS), "E_mpa": "number", "nu": "number"},
    "yarn": {"curve": "string", "extrapolate": ("none", "linear"), "strain": "numbers", "force_n": "numbers",
             "sha256": "string", "delimiter": tuple(DELIMITERS), "strain_unit": STRAIN_UNITS,
             "force_unit": tuple(FORCE_UNITS_N), "identified_for": "table"},
    "leg": leg_registry.SCENE_KEYS,  # every registered kind's keys, kept up to date by register_leg_kind
    "tissue": {"law": ("neo-hookean",), "E_kpa": "number", "nu": "number",
               "model": ("auto", "3d", "plane-strain", "axisymmetric"),
               "around": "whole", "radial": "numbers", "axial_size_mm": "number", "beyond_mm": "number",
               "layer": LAYER_SCHEMA},
    "solver": {"free_z": "axial hold", "axial_stretch": "number", "refine": "whole", "contact_surface": CONTACT_SURFACES,
               "model": ("auto", "full"),
               **{f.name: "whole" if f.type in (int, "int") else "number" for f in fields(SolverOptions)}},
    "fabric": {"bending": "bool", "yarn_ends": ("anchored", "free")},
    "stocking": {"transition_courses": "number", "thickness_mm": "number", "helices": "whole", "columns": "whole"},
    "points": {name: "number" for name in MEASURING_POINTS},
    "probe": {"kind": PROBE_KINDS, "diameter_mm": "number", "thickness_mm": "number", "air_volume_ml": "number",
              "angle_deg": "number",
              "height_mm": "number"},
    # [[item]]: more items of the System, each a registered item kind (compfem.register_item_kind) and its fields
    "item": {"kind": "string"},
}
#: the keys of each [[zone]] table of a stocking
STOCKING_ZONE_SCHEMA = {"name": "string", "start_height_mm": "number", "end_height_mm": "number",
                        "initial_perimeter_mm": "number", "course_density_per_mm": "number", "yarn": "table",
                        "shell": "table"}
KIND_WORDS = {"axial hold": "true, false or \"interior\"", "table": "a table", "number": "a number", "whole": "a whole number", "bool": "true or false", "string": "a string",
              "numbers": "a list of numbers"}


def _describe(value):
    kinds = {bool: "a bool", str: "a string", list: "a list", dict: "a table"}
    return f"{value!r} ({next((w for t, w in kinds.items() if isinstance(value, t)), type(value).__name__)})"


def check_value(where, kind, value):
    """InputError naming `where` unless value is of the kind the schema says (ranges are checked by
    the values' own constructors)."""
    if isinstance(kind, dict):  # an array of tables, each with these keys
        if not isinstance(value, list) or not all(isinstance(t, dict) for t in value):
            raise InputError(f"{where} must be an array of tables ([[...]]), got {_describe(value)}")
        for k, table in enumerate(value):
            for key, item in table.items():
                if key not in kind:
                    raise InputError(f"{where} {k + 1}: unknown key {key!r} (allowed: {', '.join(sorted(kind))})")
                check_value(f"{where} {k + 1} {key}", kind[key], item)
        return
    if isinstance(kind, tuple):
        if not isinstance(value, str) or value not in kind:
            raise InputError(f"{where} must be one of {', '.join(map(repr, kind))}, got {_describe(value)}")
        return
    def number(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool)

    ok = {"number": number(value), "whole": isinstance(value, int) and not isinstance(value, bool),
          "bool": isinstance(value, bool), "string": isinstance(value, str),
          "numbers": isinstance(value, list) and all(number(v) for v in value), "table": isinstance(value, dict),
          "axial hold": isinstance(value, bool) or value == "interior"}[kind]
    if not ok:
        hint = " (write it without quotes)" if kind in ("number", "whole") and isinstance(value, str) else ""
        raise InputError(f"{where} must be {KIND_WORDS[kind]}{hint}, got {_describe(value)}")


@dataclass(frozen=True, eq=False)
class Scene:
    """What to build and solve: fabric, leg and how to solve it.

    A small value (no mesh, pattern or factor travels with it: pickle it to another process), equal
    to another with the same inputs. ``compfem.solve(scene)`` solves it; `tables` is its scene file
    and `read` reads one.

    Parameters
    ----------
    fabric : Fabric or Stocking
        The knitted tube.
    leg : Leg or None
        The leg (lengths in mm); None where a CLI flag gives it later.
    extrapolate : str, optional
        None (a yarn strain past the curve's data is an error) or "linear" (flagged).
    free_z : bool or str, optional
        False (axial DOFs held, as in the paper), True or "interior", as for `solve`.
    contact_surface : str, optional
        "midsurface" (default) or "inner".
    axial_stretch : float, optional
        Stretch of the knitted length the axial DOFs are held at (dimensionless, default 1).
    model : str, optional
        "auto" (default), "full" or "sector".
    options : dict, optional
        SolverOptions fields given (rtol, gap_rtol, ...).
    points_mm : dict, optional
        A stocking's measuring-point heights given, {name: height} (mm on the leg).
    items : tuple, optional
        ItemKind values: more items of the System ([[item]] tables).

    See Also
    --------
    solve : Solve a scene.
    batch : Solve many scenes.
    Plan : Scenes varied from a base scene.

    Examples
    --------
    >>> import compfem as cf
    >>> import pickle
    >>> scene = cf.Scene(cf.Fabric.paper("ankle"), cf.Cylinder(perimeter_mm=230))
    >>> scene == pickle.loads(pickle.dumps(scene))
    True
    >>> sorted(scene.tables())
    ['fabric', 'leg', 'shell', 'solver', 'yarn', 'zone']
    >>> res = cf.solve(scene.replace(leg=cf.Cylinder(perimeter_mm=240)))
    >>> print(f"{res.mean_pressure_kpa:.2f} kPa")
    2.29 kPa
    """

    fabric: Fabric
    leg: object | None
    extrapolate: str | None = None
    free_z: object = False
    contact_surface: str = "midsurface"
    axial_stretch: float = 1.0
    model: str = "auto"
    options: dict = field(default_factory=dict)  # SolverOptions fields given
    points_mm: dict = field(default_factory=dict)  # a stocking's measuring-point heights given (mm on the leg)
    items: tuple = ()  # ItemKind values: more items of the System ([[item]] tables)

    @classmethod
    def read(cls, path):
        """Read the Scene of a scene file (TOML, or a result.json).

        Parameters
        ----------
        path : str or path-like
            The scene file.

        Returns
        -------
        Scene
            The scene it gives.

        Raises
        ------
        InputError
            A file that cannot be read, or a key or value outside the scene schema (named in the message).
        """
        return build_scene(read_scene(path))

    def tables(self):
        """Return the scene as a scene file's tables, the yarn curve's data and hash included.

        Returns
        -------
        dict
            {table name: {key: value}} as a scene file (TOML) holds them; lengths in mm.
        """
        return scene_tables(self.fabric, self.leg, extrapolate=self.extrapolate, free_z=self.free_z,
                            contact_surface=self.contact_surface, axial_stretch=self.axial_stretch, model=self.model,
                            options=self.options, points_mm=self.points_mm, items=self.items)

    def solve_keywords(self):
        """Return the keywords of `compfem.solve` this scene sets.

        Returns
        -------
        dict
            free_z, axial_stretch, extrapolate, contact_surface, model, the options given, and points_mm
            and items where given.
        """
        return {"free_z": self.free_z, "axial_stretch": self.axial_stretch, "extrapolate": self.extrapolate,
                "contact_surface": self.contact_surface, "model": self.model, **self.options,
                **({"points_mm": dict(self.points_mm)} if self.points_mm else {}),
                **({"items": tuple(self.items)} if self.items else {})}

    def point_heights(self):
        """Return a stocking's measuring-point heights, known before the solve.

        Given, or B and C found on the leg's girth (a batch's columns).

        Returns
        -------
        dict
            {name: height (mm)}; {} for a single zone or without a leg.
        """
        if self.fabric.zone.uniform or self.leg is None:
            return {}
        return measuring_point_heights(self.fabric, self.leg, self.points_mm)

    def replace(self, **changes):
        """Return a copy with some fields changed.

        Parameters
        ----------
        **changes
            New values of any of the fields (fabric, leg, options, ...).

        Returns
        -------
        Scene
            The changed copy.
        """
        from dataclasses import replace

        return replace(self, **changes)

    def _key(self):
        return json.dumps(self.tables(), sort_keys=True, default=str)

    def __eq__(self, other):
        return isinstance(other, Scene) and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())


def yarn_tables(yarn):
    """A yarn curve as a [yarn] table: its name, data and hash (the shipped curve by name)."""
    if yarn is None:
        return {"curve": "none"}
    default = yarn.sha256 == default_yarn_curve().sha256
    return {"curve": "default" if default else str(yarn.source), "sha256": yarn.sha256,
            "strain": yarn.strain.tolist(), "force_n": yarn.force_n.tolist(),
            # the assumptions an identified curve holds only under travel with its data (a re-run warns on others)
            **({"identified_for": dict(yarn.identified_for)} if yarn.identified_for else {})}


def scene_tables(fabric, leg, *, extrapolate=None, free_z=False, contact_surface="midsurface", axial_stretch=1.0,
                 model="auto", options=None, points_mm=None, items=()):
    """Every input of a solve in the scene-file layout, so that build_scene(tables) builds it again."""
    zone, law, yarn = fabric.zone, fabric.shell, fabric.yarn
    yarn_inputs = yarn_tables(yarn)
    yarn_inputs["extrapolate"] = extrapolate or "none"
    if isinstance(fabric, Stocking):
        zones = [{"name": z.name, "start_height_mm": z.start_height_mm, "end_height_mm": z.end_height_mm,
                  "initial_perimeter_mm": z.initial_perimeter_mm, "course_density_per_mm": z.course_density_per_mm,
                  **({"yarn": yarn_tables(z.yarn)} if z.yarn is not None else {}),
                  **({"shell": {"law": z.shell.name, "E_mpa": z.shell.E_mpa, "nu": z.shell.nu}} if z.shell else {})}
                 for z in fabric.zones]
        knit = {"zone": zones, "stocking": {"transition_courses": zone.transition_courses, "thickness_mm": zone.thickness_mm,
                                            "helices": zone.helices, **({"columns": zone.columns} if zone.columns else {})}}
        if points_mm:
            knit["points"] = dict(points_mm)
    else:
        knit = {"zone": {"initial_perimeter_mm": zone.initial_perimeter_mm, "course_density_per_mm": zone.course_density_per_mm,
                         "length_mm": zone.length_mm, "thickness_mm": zone.thickness_mm, "helices": zone.helices}}
    tables = {
        **knit,
        "shell": {"law": law.name, "E_mpa": law.E_mpa, "nu": law.nu},
        "yarn": yarn_inputs,
        "solver": {"free_z": free_z, "axial_stretch": axial_stretch, "refine": fabric.refine,
                   "contact_surface": contact_surface, "model": model if isinstance(model, str) else "auto",
                   **asdict(solver_options(**(options or {})))},  # every option, so equal scenes compare equal
        "fabric": {"bending": fabric.bending, "yarn_ends": fabric.yarn_ends},
    }
    if leg is not None:
        tables.update(leg.scene_tables())  # [leg], and a probe's [probe] or a soft leg's [tissue]
    if items:
        tables["item"] = [item.table() for item in items]
    return tables


def build_leg(table, base_dir=".", tissue=None, **overrides):
    """A leg from a scene's [leg] table (and CLI overrides, None = unset; fabric_centre_height_mm's old
    spelling read as it), with a soft leg's [tissue] table; None without a size (legs.registry.build_leg)."""
    lg = {**centre_keyword(table), **centre_keyword({k: v for k, v in overrides.items() if v is not None})}
    return leg_registry.build_leg(lg, base_dir, tissue)


def __getattr__(name):
    """LEG_SHAPES and LEG_KEYS (the shapes a [leg] table may name, the keys each takes), read from the
    leg registry when asked, so that kinds registered later are in them."""
    if name == "LEG_SHAPES":
        return leg_registry.leg_shapes()
    if name == "LEG_KEYS":
        return {shape: leg_registry.leg_keys(shape) for shape in leg_registry.leg_shapes()}
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def read_scene(path):
    """Parse and validate a scene file into a plain nested dict: every section and key known, every value
    of the kind its key holds. A TOML file, or a compfem result.json (its "scene" holds every input)."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")
        if path.suffix.lower() == ".json":
            data = json.loads(text)
            if not isinstance(data, dict) or not isinstance(data.get("scene"), dict):
                raise InputError(f"scene file {path}: a JSON scene is a compfem result.json with a 'scene' table")
            data = {k: v for k, v in data["scene"].items() if k != "compfem_version"}
        else:
            data = tomllib.loads(text)
    except OSError as exc:
        raise InputError(f"scene file {path}: cannot be read ({exc.strerror or exc})") from None
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"scene file {path}: not valid {'JSON' if path.suffix.lower() == '.json' else 'TOML'} "
                         f"({exc})") from None
    data = validate_scene_data(data, f"scene file {path}")
    data["_dir"] = str(path.parent)
    return data


def validate_scene_data(data, where):
    """`data` (a scene file's tables) with every section and key known and every value of the kind its
    key holds; InputError naming `where` otherwise."""
    for section, value in data.items():
        if section not in SCHEMA:
            raise InputError(f"{where}: unknown section [{section}] (allowed: {', '.join(SCHEMA)})")
        if section == "zone" and isinstance(value, list):  # [[zone]]: a stocking
            for k, table in enumerate(value):
                _check_stocking_zone(f"{where}: [[zone]] {k + 1}", table)
            continue
        if section == "item":
            if not isinstance(value, list):
                raise InputError(f"{where}: item tables are [[item]] (an array of tables), got {_describe(value)}")
            for k, table in enumerate(value):
                item_from_table(table, f"{where}: [[item]] {k + 1}")  # its kind registered, its keys its own
            continue
        if not isinstance(value, dict):
            raise InputError(f"{where}: [{section}] must be a table, got {_describe(value)}")
        if section == "leg":  # the shape first: its keys are the ones a key is checked against
            shape = value.get("shape", "cylinder")
            if isinstance(shape, str) and shape not in leg_registry.leg_shapes():
                raise InputError(f"{where}: [leg] shape must be one of {', '.join(map(repr, leg_registry.leg_shapes()))}, "
                                 f"got {shape!r}")
            unknown = set(value) - set(SCHEMA[section])
            if unknown and isinstance(shape, str):
                raise InputError(f"{where}: unknown key {sorted(unknown)[0]!r} in [leg] (shape = {shape!r} takes "
                                 f"{', '.join(sorted(leg_registry.leg_keys(shape) | {'shape'}))})")
        unknown = set(value) - set(SCHEMA[section])
        if unknown:
            raise InputError(f"{where}: unknown key {sorted(unknown)[0]!r} in [{section}] "
                             f"(allowed: {', '.join(sorted(SCHEMA[section]))})")
        for key, item in value.items():
            check_value(f"{where}: [{section}] {key}", SCHEMA[section][key], item)
    return data


def _check_stocking_zone(where, table):
    if not isinstance(table, dict):
        raise InputError(f"{where} must be a table, got {_describe(table)}")
    where = f"{where} ({table['name']!r})" if isinstance(table.get("name"), str) else where
    for key in set(table) - set(STOCKING_ZONE_SCHEMA):
        raise InputError(f"{where}: unknown key {key!r} (allowed: {', '.join(sorted(STOCKING_ZONE_SCHEMA))})")
    for key in ("name", "start_height_mm", "end_height_mm", "initial_perimeter_mm", "course_density_per_mm"):
        if key not in table:
            raise InputError(f"{where}: missing {key}")
    for key, item in table.items():
        check_value(f"{where} {key}", STOCKING_ZONE_SCHEMA[key], item)
    for key, section in (("yarn", "yarn"), ("shell", "shell")):
        for sub, item in table.get(key, {}).items():
            if sub not in SCHEMA[section] or sub == "extrapolate":
                raise InputError(f"{where} {key}: unknown key {sub!r} (allowed: "
                                 f"{', '.join(sorted(set(SCHEMA[section]) - {'extrapolate'}))})")
            check_value(f"{where} {key}.{sub}", SCHEMA[section][sub], item)


#: the [yarn] keys that say how a curve file is read, and the CLI overrides that set them
READING_KEYS = ("delimiter", "strain_unit", "force_unit")


def build_yarn(y, base_dir, override=None, reading=None):
    """A yarn curve from a [yarn] table (curve, or its data and hash) and a CLI override path (or None);
    reading: CLI overrides of how the curve file is read ({delimiter, strain_unit, force_unit}, None = unset)."""
    yarn = _build_yarn(y, base_dir, override, reading)
    if override is None and "identified_for" in y and yarn is not None:
        # the table's assumptions (a result.json's, or stated in a scene) are the curve's: a solve under others warns
        yarn.identified_for = check_assumptions(y["identified_for"], "[yarn] identified_for")
    return yarn


def _build_yarn(y, base_dir, override, reading):
    curve = override or y.get("curve") or "default"
    how = {k: y[k] for k in READING_KEYS if k in y} | {k: v for k, v in (reading or {}).items() if v is not None}
    if override is None and ("strain" in y or "force_n" in y):
        if how:
            raise InputError(f"{next(iter(how))} says how a yarn curve file is read: this scene gives the curve's "
                             "data itself ([yarn] strain and force_n, a fraction and N)")
        yarn = YarnCurve(y.get("strain", []), y.get("force_n", []), source=f"scene data (was {curve})")
        if "sha256" in y and yarn.sha256 != y["sha256"]:
            raise InputError(f"[yarn] strain and force_n do not match their sha256 {y['sha256'][:12]}...: "
                             "the curve's data were edited")
        return default_yarn_curve() if yarn.sha256 == default_yarn_curve().sha256 else yarn
    if curve in ("default", "none") and how:
        flag = next(iter(how))
        raise InputError(f"{flag} ({how[flag]!r}) says how a yarn curve file is read: give the file ([yarn] curve, "
                         f"--yarn-curve CSV), not the {curve!r} curve")
    if curve == "default":
        return default_yarn_curve()
    if curve == "none":
        return None
    p = Path(curve)
    return YarnCurve.from_csv(p if p.is_absolute() or override else Path(base_dir) / p, **how)


def build_stocking(data, base_dir, shell, yarn, refine, fabric_options):
    """A Stocking from a scene's [[zone]] tables and [stocking] table."""
    zones = []
    for table in data["zone"]:
        z = dict(table)
        own_yarn = build_yarn(z.pop("yarn"), base_dir) if "yarn" in z else None
        sh = z.pop("shell", None)
        own_shell = membrane_law(sh.get("law", "hencky"), sh.get("E_mpa"), sh.get("nu")) if sh is not None else None
        zones.append(StockingZone(**z, yarn=own_yarn, shell=own_shell))
    return Stocking(zones, **dict(data.get("stocking", {})), shell=shell, yarn=yarn, refine=refine, **fabric_options)


def build_scene(data=None, **overrides):
    """Build a Scene from scene data (see `read_scene`) and flat overrides (CLI flags, None = unset)."""
    data = data or {}
    stocking = isinstance(data.get("zone"), list)
    z, sh, y, lg, so = (dict(data.get(k, {})) if not (stocking and k == "zone") else {}
                        for k in ("zone", "shell", "yarn", "leg", "solver"))
    base_dir = Path(data.get("_dir", "."))
    if not stocking and ("stocking" in data or "points" in data):
        raise InputError(f"[{'stocking' if 'stocking' in data else 'points'}] goes with a stocking's [[zone]] tables, "
                         "not with one [zone]")
    if stocking and any(overrides.get(k) is not None for k in ("zone", "P0", "course_density", "length", "helices")):
        raise InputError("a stocking's zones are its [[zone]] tables: --zone, --P0, --course-density, --length and "
                         "--helices do not apply")

    def pick(table, key, override):
        return override if override is not None else table.get(key)

    preset = pick(z, "preset", overrides.get("zone"))
    if preset is not None and preset not in PAPER_ZONES:
        raise InputError(f"zone preset must be one of {sorted(PAPER_ZONES)}, got {preset!r}")
    base = PAPER_ZONES[preset] if preset else None
    zone_fields = {
        "initial_perimeter_mm": pick(z, "initial_perimeter_mm", overrides.get("P0")),
        "course_density_per_mm": pick(z, "course_density_per_mm", overrides.get("course_density")),
        "length_mm": pick(z, "length_mm", overrides.get("length")),
        "thickness_mm": pick(z, "thickness_mm", overrides.get("thickness")),
        "helices": pick(z, "helices", overrides.get("helices")),
    }
    if base is None and not stocking and (zone_fields["initial_perimeter_mm"] is None
                                          or zone_fields["course_density_per_mm"] is None):
        given = [k for k in ("initial_perimeter_mm", "course_density_per_mm") if zone_fields[k] is not None]
        if given:
            missing, flag = (("course_density_per_mm", "--course-density PER_MM") if given == ["initial_perimeter_mm"]
                             else ("initial_perimeter_mm", "--P0 MM"))
            raise InputError(f"[zone] {missing} is missing: give it ({flag}) with {given[0]}, or a preset "
                             "(--zone ankle|calf)")
        raise InputError("zone: give a preset (--zone ankle|calf) or both P0 (--P0 MM) and course density (--course-density PER_MM)")
    kwargs = {k: v for k, v in zone_fields.items() if v is not None}
    if base is not None:
        kwargs = {
            "initial_perimeter_mm": base.initial_perimeter_mm,
            "course_density_per_mm": base.course_density_per_mm,
            "length_mm": base.length_mm,
            "thickness_mm": base.thickness_mm,
            "helices": base.helices,
            **kwargs,
        }
    # a preset keeps its name unless its knitting (P0 or Cd) is changed: a length or thickness is not a new zone
    custom = base is None or any(kwargs[k] != getattr(base, k) for k in ("initial_perimeter_mm", "course_density_per_mm"))
    zone = None if stocking else Zone(**kwargs, name="custom" if custom else preset)

    law = pick(sh, "law", overrides.get("shell_law")) or "hencky"
    E = pick(sh, "E_mpa", overrides.get("E"))
    nu = pick(sh, "nu", overrides.get("nu"))
    shell = membrane_law(law, E, nu)

    yarn = build_yarn(y, base_dir, overrides.get("yarn_curve"), {k: overrides.get(f"yarn_{k}") for k in READING_KEYS})
    extrapolate = pick(y, "extrapolate", overrides.get("extrapolate"))
    if extrapolate in (None, "none"):
        extrapolate = None
    elif extrapolate != "linear":
        raise InputError(f"yarn extrapolate must be 'none' or 'linear', got {extrapolate!r}")

    refine = pick(so, "refine", overrides.get("refine"))
    refine = 1 if refine is None else refine
    free_z = pick(so, "free_z", overrides.get("free_z"))
    free_z = free_z if free_z == "interior" else bool(free_z)
    fb = dict(data.get("fabric", {}))
    fabric_options = {"bending": fb.get("bending", True), "yarn_ends": fb.get("yarn_ends", "anchored")}
    if stocking:
        fabric = build_stocking(data, base_dir, shell, yarn, refine, fabric_options)
    else:
        fabric = Fabric(zone, shell=shell, yarn=yarn, refine=refine, **fabric_options)
    scan = {"units": overrides.get("leg_units"), "up_axis": overrides.get("up_axis")}
    shape = overrides.get("leg_shape") or lg.get("shape")
    if any(v is not None for v in scan.values()) and not (shape == "surface" or lg.get("section") == "surface"):
        raise InputError("--leg-units and --up-axis say how a leg surface file is read: they go with --leg-shape "
                         "surface (--surface FILE) or a scene's [leg] shape = 'surface'")
    leg = build_leg(lg, base_dir, perimeter_mm=overrides.get("perimeter"), shape=overrides.get("leg_shape"),
                    aspect_ratio=overrides.get("aspect_ratio"), facet_mm=overrides.get("facet_mm"),
                    surface=overrides.get("surface"), fabric_centre_height_mm=overrides.get("fabric_height"),
                    tissue=data.get("tissue"), **scan)
    contact_surface = pick(so, "contact_surface", overrides.get("contact_surface")) or "midsurface"
    model = pick(so, "model", overrides.get("model")) or "auto"
    options = {f.name: so[f.name] for f in fields(SolverOptions) if f.name in so}
    solver_options(**options)  # ranges checked here, before any work
    axial_stretch = pick(so, "axial_stretch", overrides.get("axial_stretch"))
    axial_stretch = 1.0 if axial_stretch is None else check_positive("axial_stretch", axial_stretch, upper=10.0)
    if free_z is True and axial_stretch != 1.0:
        raise InputError("axial_stretch prescribes the axial DOFs: it cannot go with free_z (drop one)")
    points = check_point_heights(dict(data.get("points", {})))
    if leg is not None:
        leg_placement_mm(fabric, leg)  # the fabric (a stocking's zones) on the leg's surface, before any work
    if stocking:
        low, high = fabric.zones[0].start_height_mm, fabric.zones[-1].end_height_mm
        for name, height in points.items():
            if not low <= height <= high:
                raise InputError(f"[points] {name} = {height:g} mm lies outside the stocking, which runs from {low:g} "
                                 f"to {high:g} mm (heights from the floor along the leg's axis)")
    if "probe" in data:
        if leg is None:
            raise InputError("[probe] needs a leg to sit on: give [leg] perimeter_mm (--perimeter)")
        leg = Probe(**dict(data["probe"])).on(leg, fabric)
    items = tuple(item_from_table(table, f"[[item]] {k + 1}") for k, table in enumerate(data.get("item", [])))
    return Scene(fabric=fabric, leg=leg, extrapolate=extrapolate, free_z=free_z, contact_surface=contact_surface,
                 axial_stretch=axial_stretch, model=model, options=options, points_mm=points, items=items)


def _toml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        if value != value:
            return "nan"
        return repr(value) if abs(value) != float("inf") else ("inf" if value > 0 else "-inf")
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string is a JSON string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if value is None:
        raise InputError("a scene value None cannot be written to TOML")
    raise InputError(f"cannot write {value!r} to a scene file")


def to_toml(tables):
    """A scene's tables (Scene.tables) as the text of a scene file that read_scene reads back."""
    lines = []
    for section, table in tables.items():
        if isinstance(table, list):
            for entry in table:
                lines += [f"[[{section}]]"] + [f"{k} = {_toml_value(v)}" for k, v in entry.items()] + [""]
        elif isinstance(table, dict):
            lines += [f"[{section}]"] + [f"{k} = {_toml_value(v)}" for k, v in table.items() if v is not None] + [""]
        else:
            lines.insert(0, f"# {section} = {table}")
    return "\n".join(lines)

