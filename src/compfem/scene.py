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
    extrapolate = "none"        # "none" | "linear"

    [leg]
    perimeter_mm = 230

    [solver]
    free_z = false
    refine = 1
"""

import tomllib
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError
from .knit import PAPER_ZONES, Zone
from .legs import Cylinder
from .materials import YarnCurve, default_yarn_curve, membrane_law
from .model import Fabric

SCHEMA = {
    "zone": {"preset", "initial_perimeter_mm", "course_density_per_mm", "length_mm", "thickness_mm", "helices"},
    "shell": {"law", "E_mpa", "nu"},
    "yarn": {"curve", "extrapolate"},
    "leg": {"perimeter_mm"},
    "solver": {"free_z", "refine"},
}


@dataclass
class Scene:
    """A parsed scene: what to build and solve."""

    fabric: Fabric
    leg: Cylinder | None
    extrapolate: str | None
    free_z: bool


def read_scene(path):
    """Parse and validate a scene TOML file into a plain nested dict."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise InputError(f"scene file {path}: cannot be read ({exc.strerror or exc})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"scene file {path}: not valid TOML ({exc})") from None
    for section, value in data.items():
        if section not in SCHEMA:
            raise InputError(f"scene file {path}: unknown section [{section}] (allowed: {', '.join(SCHEMA)})")
        if not isinstance(value, dict):
            raise InputError(f"scene file {path}: [{section}] must be a table")
        unknown = set(value) - SCHEMA[section]
        if unknown:
            raise InputError(
                f"scene file {path}: unknown key {sorted(unknown)[0]!r} in [{section}] "
                f"(allowed: {', '.join(sorted(SCHEMA[section]))})"
            )
    data["_dir"] = str(path.parent)
    return data


def build_scene(data=None, **overrides):
    """Build a Scene from scene data (see `read_scene`) and flat overrides (CLI flags, None = unset)."""
    data = data or {}
    z, sh, y, lg, so = (dict(data.get(k, {})) for k in ("zone", "shell", "yarn", "leg", "solver"))
    base_dir = Path(data.get("_dir", "."))

    def pick(table, key, override):
        return override if override is not None else table.get(key)

    preset = pick(z, "preset", overrides.get("zone"))
    if preset is not None and preset not in PAPER_ZONES:
        raise InputError(f"zone preset must be one of {sorted(PAPER_ZONES)}, got {preset!r}")
    base = PAPER_ZONES[preset] if preset else None
    fields = {
        "initial_perimeter_mm": pick(z, "initial_perimeter_mm", overrides.get("P0")),
        "course_density_per_mm": pick(z, "course_density_per_mm", overrides.get("course_density")),
        "length_mm": pick(z, "length_mm", overrides.get("length")),
        "thickness_mm": pick(z, "thickness_mm", overrides.get("thickness")),
        "helices": pick(z, "helices", overrides.get("helices")),
    }
    if base is None and (fields["initial_perimeter_mm"] is None or fields["course_density_per_mm"] is None):
        raise InputError("zone: give a preset (--zone ankle|calf) or both P0 (--P0 MM) and course density (--course-density PER_MM)")
    kwargs = {k: v for k, v in fields.items() if v is not None}
    if base is not None:
        kwargs = {
            "initial_perimeter_mm": base.initial_perimeter_mm,
            "course_density_per_mm": base.course_density_per_mm,
            "length_mm": base.length_mm,
            "thickness_mm": base.thickness_mm,
            "helices": base.helices,
            **kwargs,
        }
    custom = any(v is not None for v in fields.values())
    zone = Zone(**kwargs, name=(preset if preset and not custom else "custom"))

    law = pick(sh, "law", overrides.get("shell_law")) or "hencky"
    E = pick(sh, "E_mpa", overrides.get("E"))
    nu = pick(sh, "nu", overrides.get("nu"))
    shell = membrane_law(law, E, nu)

    curve = pick(y, "curve", overrides.get("yarn_curve")) or "default"
    if curve == "default":
        yarn = default_yarn_curve()
    elif curve == "none":
        yarn = None
    else:
        p = Path(curve)
        yarn = YarnCurve.from_csv(p if p.is_absolute() or overrides.get("yarn_curve") else base_dir / p)
    extrapolate = pick(y, "extrapolate", overrides.get("extrapolate"))
    if extrapolate in (None, "none"):
        extrapolate = None
    elif extrapolate != "linear":
        raise InputError(f"yarn extrapolate must be 'none' or 'linear', got {extrapolate!r}")

    refine = pick(so, "refine", overrides.get("refine"))
    refine = 1 if refine is None else refine
    free_z = bool(pick(so, "free_z", overrides.get("free_z")) or False)
    fabric = Fabric(zone, shell=shell, yarn=yarn, refine=refine)
    perimeter = pick(lg, "perimeter_mm", overrides.get("perimeter"))
    leg = Cylinder(perimeter) if perimeter is not None else None
    return Scene(fabric=fabric, leg=leg, extrapolate=extrapolate, free_z=free_z)
