"""The exact uniform state of a zone on a rigid cylinder: hoop balance and Laplace's law.

For a uniform tube of initial perimeter P0 stretched onto a cylinder of perimeter C (radius
r = C / 2 pi), the hoop stretch is lambda = C / P0, every inlay course carries the yarn force
F(lambda - 1), and the static balance of a ring is exactly Laplace's law

    p r = N,   N = Cd F(eps) / lambda_z + N_shell(lambda, lambda_z)     (N/mm)

with lambda_z = 1 when the axial direction is held, or the stretch at which the shell carries no
axial force when it is free. This module is the one source of that reference.
"""

import math
from dataclasses import dataclass

import numpy as np

from .errors import check_positive
from .units import mpa_to_kpa


@dataclass(frozen=True)
class UniformState:
    """The closed-form hoop balance of a uniform zone at one leg perimeter (what `uniform_state` returns).

    Parameters
    ----------
    perimeter_mm : float
        The leg perimeter (mm).
    radius_mm : float
        Its radius (mm).
    hoop_stretch : float
        The midsurface's hoop stretch (dimensionless).
    axial_stretch : float
        The axial stretch (dimensionless).
    yarn_strain : float
        The inlay yarn's strain (dimensionless; <= 0: slack).
    yarn_force_n : float
        The yarn force (N).
    yarn_tension_n_per_mm : float
        The yarns' hoop tension, Cd F / lambda_z (N/mm).
    shell_tension_n_per_mm : float
        The shell's hoop tension (N/mm).
    """

    perimeter_mm: float
    radius_mm: float
    hoop_stretch: float
    axial_stretch: float
    yarn_strain: float
    yarn_force_n: float
    yarn_tension_n_per_mm: float
    shell_tension_n_per_mm: float

    @property
    def hoop_tension_n_per_mm(self):
        """The total hoop tension, yarn and shell (N/mm)."""
        return self.yarn_tension_n_per_mm + self.shell_tension_n_per_mm

    @property
    def pressure_kpa(self):
        """The pressure of the hoop balance, p = N / r (kPa)."""
        return mpa_to_kpa(self.hoop_tension_n_per_mm / self.radius_mm)


def uniform_state(fabric, perimeter_mm, *, free_z=False, extrapolate=None, offset_mm=0.0, axial_stretch=1.0):
    """Solve the exact uniform hoop balance of a fabric on a cylinder (Laplace's law, no FE).

    The pressure is the hoop tension (membrane and inlay yarn) over the radius, p = N / r. The axial
    stretch is `axial_stretch` (prescribed; 1 = held, as in the paper), or with free_z the one at which
    the shell carries no axial force. The hoop strain may be <= 0 (a leg inside the relaxed tube:
    no pressure).

    Parameters
    ----------
    fabric : Fabric
        One zone.
    perimeter_mm : float
        The cylinder's perimeter (mm).
    free_z : bool, optional
        Let the axial stretch relax to zero axial force (else prescribed).
    extrapolate : str, optional
        None (a yarn strain past the curve's data is an error) or "linear".
    offset_mm : float, optional
        The fabric midsurface lies this far outside the leg (mm; t/2 when the inner face touches); the
        hoop stretch is then that of the midsurface and the pressure is per leg area.
    axial_stretch : float, optional
        The prescribed axial stretch (dimensionless).

    Returns
    -------
    UniformState
        ``perimeter_mm``, ``radius_mm`` (mm), ``hoop_stretch``, ``axial_stretch``, ``yarn_strain``
        (dimensionless), ``yarn_force_n`` (N), ``yarn_tension_n_per_mm``, ``shell_tension_n_per_mm``,
        ``hoop_tension_n_per_mm`` (N/mm) and ``pressure_kpa`` (kPa).

    Raises
    ------
    InputError
        A perimeter outside (0, 10000] mm, or YarnStrainOutOfRange past the yarn data without
        extrapolation.

    See Also
    --------
    solve : The FE equilibrium it is the reference of.

    Examples
    --------
    >>> import compfem as cf
    >>> state = cf.uniform_state(cf.Fabric.paper("ankle"), 230)
    >>> print(f"{state.pressure_kpa:.2f} kPa = {state.hoop_tension_n_per_mm:.4f} N/mm / {state.radius_mm:.2f} mm")
    2.20 kPa = 0.0806 N/mm / 36.61 mm
    """
    C = check_positive("leg perimeter_mm", perimeter_mm, upper=1e4, unit="mm")
    zone, law = fabric.zone, fabric.shell
    stretch = (C + 2 * math.pi * offset_mm) / zone.initial_perimeter_mm
    lam_z = float(axial_stretch)
    if free_z:
        from scipy.optimize import brentq  # 0.3 s to import: only where the axial stretch is free

        axial = lambda lz: law.hoop_tension(stretch, lz)[1]  # noqa: E731
        lam_z = 1.0 if abs(axial(1.0)) < 1e-15 else brentq(axial, 0.05, 20.0, xtol=1e-14)
    eps = stretch - 1.0
    if fabric.yarn is None or eps <= 0:
        F = 0.0
    else:
        F = float(fabric.yarn.force_and_stiffness(np.array([eps]), extrapolate=extrapolate)[0][0])
    N_shell = float(law.hoop_tension(stretch, lam_z)[0]) if stretch > 1 else 0.0
    return UniformState(
        perimeter_mm=C,
        radius_mm=C / (2 * math.pi),
        hoop_stretch=stretch,
        axial_stretch=lam_z,
        yarn_strain=eps,
        yarn_force_n=F,
        yarn_tension_n_per_mm=zone.course_density_per_mm * F / lam_z,
        shell_tension_n_per_mm=N_shell,
    )


#: tan^2 of the helix angle above which the hoop-aligned balance is no reference for the FE: the
#: balance neglects the yarns' helix angle, an error of the order of tan^2 (README: measured)
HELIX_REFERENCE_LIMIT = 1e-3
#: on a leg that tapers by a (deg) to its axis the hoop balance at the centre girth is said not to apply where
#: 1 - cos(a) exceeds this: validation/out/taper_sector.md measures the FE band mean below it by about a third
#: of 1 - cos(a) (0.06 % at 3.4 deg, 0.15 % at 5.5 deg, 1.2 % at 16 deg), so 3e-3 keeps it within about 0.1 %
TAPER_REFERENCE_LIMIT = 3e-3


def reference_validity(fabric, items=(), *, leg=None, band_mm=None):
    """(applies, note): whether the hoop balance vouches for this fabric's FE band mean, and why not;
    items: the scene's items besides the contact (ItemKind values), which the balance leaves out; leg and
    band_mm (the band's lowest and highest height on it, mm): on a leg that tapers along its axis the
    balance is taken at the leg's perimeter (its girth at the fabric's centre) and is then that, not exact:
    the surface's slope a (p = N cos(a) / r on a cone) and the girth's change over the band are left out;
    it is said not to apply where 1 - cos(a) exceeds TAPER_REFERENCE_LIMIT.

    The balance assumes inlay courses along the hoop; a helix of angle a to the hoop changes the yarn
    strain and its hoop share by O(tan^2 a) (and the tube twists under the inlay's torque). Loose
    yarn ends (yarn_ends='free') twist and tear the cut edges, which no uniform state describes."""
    zone = fabric.zone
    if not zone.uniform:
        return False, ("along a stocking the hoop balance is a local reference only: at each measuring point, the "
                       "zone's P0 and Cd on the leg's girth there (the taper, the transitions and the helix are left out)")
    reasons = []
    tan2 = (zone.helix_rise_mm / zone.initial_perimeter_mm) ** 2
    if fabric.yarn is not None and tan2 > HELIX_REFERENCE_LIMIT:
        reasons.append(f"the {zone.helices} inlay helices rise {zone.helix_rise_mm:.3g} mm per turn, "
                       f"{zone.helix_angle_deg:.2f} deg to the hoop: the hoop balance assumes hoop-aligned yarns and "
                       f"is off by about tan^2 = {100 * tan2:.2g} % here")
    if fabric.yarn is not None and fabric.yarn_ends == "free":
        reasons.append("yarn_ends='free': the loose helix ends twist the tube, which no uniform state describes")
    if items:
        kinds = ", ".join(sorted({item.kind for item in items}))
        reasons.append(f"the scene's items ({kinds}) load the fabric besides the contact, and the hoop balance "
                       "leaves them out")
    taper = None if leg is None or band_mm is None or "translation" in leg.symmetry() else _taper(leg, band_mm)
    if taper is not None and taper["cos_defect"] > TAPER_REFERENCE_LIMIT:
        reasons.append(f"the leg tapers {taper['slope_deg']:.2f} deg to its axis over the band (girth "
                       f"{taper['low_girth_mm']:.1f} to {taper['high_girth_mm']:.1f} mm): the hoop balance at the "
                       f"centre girth {leg.perimeter_mm:.4g} mm leaves the taper out (1 - cos = "
                       f"{100 * taper['cos_defect']:.2g} %; the FE reads about a third of that below it)")
    if reasons:
        return False, "the Laplace reference does not apply: " + "; ".join(reasons)
    if taper is not None:
        return True, (f"hoop balance (Laplace's law) at the centre girth {leg.perimeter_mm:.4g} mm, same inputs: "
                      f"approximate, not exact, on this taper (girth {taper['low_girth_mm']:.1f} to "
                      f"{taper['high_girth_mm']:.1f} mm over the band, {taper['slope_deg']:.2f} deg to the axis; the FE "
                      f"reads about {100 * taper['cos_defect'] / 3:.2g} % below it, a third of 1 - cos)")
    return True, "exact hoop balance of the uniform tube (Laplace's law), same inputs"


def _taper(leg, band_mm):
    """The taper of `leg` over heights band_mm (low, high): its girths at the two ends (mm), the slope of its
    surface to the axis (deg, from the girths' change) and 1 - cos of that slope."""
    low, high = (float(leg.girth_mm(z)) for z in band_mm)
    slope = math.atan(abs(high - low) / (2 * math.pi * max(band_mm[1] - band_mm[0], 1e-300)))
    return {"low_girth_mm": low, "high_girth_mm": high, "slope_deg": math.degrees(slope),
            "cos_defect": 1.0 - math.cos(slope)}


def discrete_hoop_tension_n_per_mm(fabric, hoop_stretch, *, extrapolate=None):
    """Hoop force per unit height (N/mm) of the discretised tube stretched uniformly (axial DOFs
    held) so that every element chord is hoop_stretch x its rest width w. The shell carries
    N_shell(lambda); each connector also rises by the helix pitch p per column, so its strain is
    hypot(c, p)/hypot(w, p) - 1 and its hoop share c/hypot(c, p)."""
    mesh = fabric.mesh
    w, pitch = mesh.element_width_mm, mesh.pitch_per_column_mm
    stretch = float(hoop_stretch)
    c = stretch * w
    N = float(fabric.shell.hoop_tension(stretch, 1.0)[0]) if stretch > 1 else 0.0
    eps = math.hypot(c, pitch) / math.hypot(w, pitch) - 1.0
    if fabric.yarn is not None and eps > 0:
        F = float(fabric.yarn.force_and_stiffness(np.array([eps]), extrapolate=extrapolate)[0][0])
        N += fabric.zone.course_density_per_mm * F * c / math.hypot(c, pitch)
    return N


def polygon_pressure_kpa(fabric, perimeter_mm, *, extrapolate=None):
    """Exact uniform state of the *discretised* tube on the leg (axial DOFs held), kPa.

    The n element columns' nodes sit on the leg as a regular n-gon (chord c = 2 r sin(pi/n)); the
    nodal balance over the flat tributary areas gives p r = N(c / w) exactly
    (`discrete_hoop_tension_n_per_mm`). It differs from the continuum `uniform_state` by
    O((pi/n)^2 + (p/w)^2), the FE's geometric error.
    """
    C = check_positive("leg perimeter_mm", perimeter_mm, upper=1e4, unit="mm")
    mesh = fabric.mesh
    r = C / (2 * math.pi)
    stretch = 2 * r * math.sin(math.pi / mesh.columns) / mesh.element_width_mm
    return mpa_to_kpa(discrete_hoop_tension_n_per_mm(fabric, stretch, extrapolate=extrapolate) / r)


#: the relative agreement the FE band mean on a uniform cylinder is held to against its exact reference (the
#: tests' tolerance); where the discretised tube's balance and the circle's differ by more, the result says so
REFERENCE_RTOL = 1e-3


def discrete_reference(fabric, perimeter_mm, circle_kpa, *, extrapolate=None):
    """(the discretised tube's exact pressure kPa, a note or None): `polygon_pressure_kpa` beside the circle's
    Laplace pressure `circle_kpa`, with a note where the two differ by more than REFERENCE_RTOL (near P0 the
    inscribed polygon's chord shortfall, (pi/n)^2 / 6 of the hoop strain, is a large part of it).

    Parameters
    ----------
    fabric : Fabric
        a uniform zone (held axially at its knitted length, midsurface contact)
    perimeter_mm : float
        the circular leg's perimeter (mm)
    circle_kpa : float
        the continuum hoop balance's pressure (kPa), `uniform_state(...).pressure_kpa`
    extrapolate : None or "linear"
        as for the solve

    Returns
    -------
    (float, str or None)
    """
    polygon = polygon_pressure_kpa(fabric, perimeter_mm, extrapolate=extrapolate)
    if abs(polygon - circle_kpa) <= REFERENCE_RTOL * max(abs(circle_kpa), abs(polygon)):
        return polygon, None
    n = fabric.mesh.columns
    differ = (f"{100 * (polygon / circle_kpa - 1):+.3g} %" if circle_kpa > 0 else "the circle's being 0")
    return polygon, (f"near P0 the discretised tube's own exact balance (its {n} element columns round the leg an "
                     f"inscribed {n}-gon, chords 2 r sin(pi/{n})) is {polygon:.4g} kPa, {differ} from the circle's "
                     f"{circle_kpa:.4g} kPa (more than {100 * REFERENCE_RTOL:g} %): the FE band mean is checked against "
                     "the polygon's value (discrete_reference_pressure_kpa)")


def hoop_tangent_n_per_mm(fabric, perimeter_mm, *, free_z=False, extrapolate=None, offset_mm=0.0, axial_stretch=1.0):
    """dN/dlambda of the exact uniform state (N/mm). Negative: under a prescribed leg the uniform
    hoop strain is unstable (it can localise round the frictionless leg), a bifurcation."""
    lam_step = 1e-4
    C = perimeter_mm
    dC = lam_step * fabric.zone.initial_perimeter_mm
    lo, hi = (uniform_state(fabric, c, free_z=free_z, extrapolate=extrapolate or "linear", offset_mm=offset_mm,
                            axial_stretch=axial_stretch)
              for c in (C - dC, C + dC))
    return (hi.hoop_tension_n_per_mm - lo.hoop_tension_n_per_mm) / (hi.hoop_stretch - lo.hoop_stretch)
