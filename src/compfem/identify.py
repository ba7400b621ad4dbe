"""Identify an inlay-yarn force-strain curve from pressures measured (or computed) on uniform cylinders.

On a uniform zone pulled onto a rigid cylinder with frictionless contact the equilibrium is exactly the
hoop balance (hoop.uniform_state): p r = N = Cd F(eps) / lambda_z + N_shell(lambda, lambda_z), so each
pressure p at a leg perimeter C fixes the yarn force F at that perimeter's strain, once the shell law,
the axial condition and the contact surface are fixed. Those assumptions are recorded with the curve
(YarnCurve.identified_for) and a solve that makes others is warned (plausibility.yarn_warnings).
"""

import math
from pathlib import Path

import numpy as np

from .errors import InputError, check_positive
from .hoop import uniform_state
from .materials.yarn import YarnCurve, identification_assumptions
from .model import Fabric
from .units import kpa_to_mpa, mmhg_to_kpa

PRESSURE_COLUMNS = {"pressure_kpa": 1.0, "pressure_mmhg": None}


def identify_yarn(zone, perimeters_mm, pressures_kpa, *, shell=None, free_z=False, axial_stretch=1.0,
                  contact_surface="midsurface", source="measured pressures"):
    """Identify the yarn curve that makes a zone's hoop balance give measured pressures.

    Each pressure p at a leg perimeter C fixes the yarn force F at that perimeter's strain through
    p r = Cd F / lambda_z + N_shell (see the module doc); the curve's ``identified_for`` records the
    shell law, axial condition and contact surface assumed, and a solve under others is warned.

    Parameters
    ----------
    zone : Zone
        The zone (P0 mm, Cd courses per mm, thickness mm).
    perimeters_mm : sequence of float
        Leg perimeters (mm), each above the zone's P0.
    pressures_kpa : sequence of float
        The pressures there (kPa), one per perimeter, rising with it.
    shell : MembraneLaw, optional
        The shell law (default the paper's Hencky).
    free_z : bool, optional
        The axial stretch relaxed to zero axial force (else held).
    axial_stretch : float, optional
        The prescribed axial stretch (dimensionless).
    contact_surface : str, optional
        "midsurface" or "inner".
    source : str, optional
        The curve's source, for provenance.

    Returns
    -------
    YarnCurve
        The curve, its ``identified_for`` set.

    Raises
    ------
    InputError
        Unequal or empty lists, a perimeter not above P0, a pressure below the shell's alone, or
        pressures that do not rise with the perimeter.

    Examples
    --------
    >>> import compfem as cf
    >>> yarn = cf.identify_yarn(cf.ANKLE, cf.PAPER_PERIMETERS_MM["ankle"], (2.08, 2.16, 2.29))
    >>> print(f"{cf.uniform_state(cf.Fabric(cf.ANKLE, yarn=yarn), 230).pressure_kpa:.2f} kPa")
    2.16 kPa
    """
    perimeters = np.array([check_positive("leg perimeter_mm", C, upper=1e4, unit="mm") for C in perimeters_mm])
    pressures = np.array([check_positive("pressure_kpa", p, upper=1e3, unit="kPa") for p in pressures_kpa])
    if len(perimeters) != len(pressures) or len(perimeters) < 1:
        raise InputError("identify_yarn: give as many pressures as perimeters (at least one)")
    fabric = Fabric(zone, **({} if shell is None else {"shell": shell}), yarn=None)
    offset = 0.5 * zone.thickness_mm if contact_surface == "inner" else 0.0
    if contact_surface not in ("midsurface", "inner"):
        raise InputError(f"contact_surface must be 'midsurface' or 'inner', got {contact_surface!r}")
    order = np.argsort(perimeters)
    strains, forces = [], []
    for C, p in zip(perimeters[order], pressures[order]):
        shell_only = uniform_state(fabric, C, free_z=free_z, axial_stretch=axial_stretch, offset_mm=offset)  # no yarn
        if shell_only.yarn_strain <= 0:
            raise InputError(f"leg perimeter {C:g} mm is not above the zone's P0 {zone.initial_perimeter_mm:g} mm "
                             "(with the contact offset): the yarn is not stretched there")
        N = kpa_to_mpa(p) * shell_only.radius_mm
        force = (N - shell_only.shell_tension_n_per_mm) * shell_only.axial_stretch / zone.course_density_per_mm
        if force < 0:
            raise InputError(f"pressure {p:g} kPa at {C:g} mm is below what the shell alone gives "
                             f"({shell_only.pressure_kpa:.4g} kPa): no yarn force fits; check the shell constants")
        strains.append(shell_only.yarn_strain)
        forces.append(force)
    if np.any(np.diff(forces) < 0):
        k = int(np.flatnonzero(np.diff(forces) < 0)[0])
        raise InputError(f"the identified yarn force falls from {forces[k]:.4g} N at strain {strains[k]:.4g} to "
                         f"{forces[k + 1]:.4g} N at {strains[k + 1]:.4g}: the pressures do not rise with the perimeter "
                         "as a uniform tube's must")
    law = fabric.shell
    curve = YarnCurve(strains, forces, source=source)
    curve.identified_for = identification_assumptions(law, free_z=free_z, axial_stretch=axial_stretch,
                                                      contact_surface=contact_surface)
    return curve


def read_pressures(path):
    """(perimeters mm, pressures kPa) from a CSV with a header `perimeter_mm,pressure_kpa` (or
    `pressure_mmhg`); `#` lines are comments."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except OSError as exc:
        raise InputError(f"pressure file {path}: cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise InputError(f"pressure file {path}: not a text file") from None
    lines = [(n, line.strip()) for n, line in enumerate(text.splitlines(), 1) if line.strip() and not line.startswith("#")]
    if not lines:
        raise InputError(f"pressure file {path}: no data")
    header = [c.strip().lower() for c in lines[0][1].split(",")]
    if len(header) != 2 or header[0] != "perimeter_mm" or header[1] not in PRESSURE_COLUMNS:
        raise InputError(f"{path}, line {lines[0][0]}: the header must be 'perimeter_mm,pressure_kpa' or "
                         f"'perimeter_mm,pressure_mmhg', got {lines[0][1]!r}")
    rows = []
    for n, line in lines[1:]:
        try:
            C, p = (float(c) for c in line.split(","))
        except ValueError:
            raise InputError(f"{path}, line {n}: expected two numbers 'perimeter_mm,{header[1]}', got {line!r}") from None
        if not (math.isfinite(C) and math.isfinite(p)):
            raise InputError(f"{path}, line {n}: numbers must be finite, got {line!r}")
        rows.append((C, p if header[1] == "pressure_kpa" else mmhg_to_kpa(p)))
    if not rows:
        raise InputError(f"pressure file {path}: no data rows")
    perimeters, pressures = zip(*rows)
    return list(perimeters), list(pressures)
