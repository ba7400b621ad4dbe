"""Explicit sliding of the fabric tube over a rigid leg: the paper's Abaqus/Explicit procedure.

The fabric (same mesh, laws and connectors as the static model) starts below a rigid leg with a
conical lead-in. Every node is given the same upward displacement (the axial DOFs are prescribed,
the cross-section ones are free) until the fabric's upper edge is 10 mm below the leg top, then the
tube settles. The cross-section motion is integrated with central differences on a lumped mass:

    v+ = ((1 - a dt / 2) v- - dt f(x) / m) / (1 + a dt / 2),    x <- x + dt v+

with mass-proportional damping a (1/s). Abaqus' bulk viscosity (0.1 in the paper) damps the
element-level ringing at the highest frequencies; what makes a donning simulation slow to settle is
the tube's lowest, breathing mode, and a mass-proportional damping set to a fraction of critical for
that mode (`damping_ratio`, from the closed-form hoop tangent) removes it in a few periods. The damping
force is proportional to velocity, so it does not bias the equilibrium reached.

The stable step is 2 / omega_max, with omega_max^2 bounded (Gershgorin) by the row sums of the
current stiffness (membrane, connectors, bending, contact penalty) over the lumped mass; it is
recomputed as the yarns stiffen. Contact is a frictionless penalty on the same gap as the static
solver (on the cylinder: rho - R); its axial part on the cone is the pull force. Once the tube has
settled, the contact forces become multipliers (an Uzawa update of the static solver's augmented
Lagrangian) until the penetration a pure penalty leaves is below `gap_rtol` x R.
"""

import math
import time
from dataclasses import dataclass

import numpy as np

from .. import dofs, plausibility
from ..contact import RigidContact, default_penalty
from ..errors import ConvergenceError, InputError, WallTimeExceeded, check_positive, check_range, check_whole
from ..execution import show_progress
from ..friction import DEFAULT_SLIP_SPEED_MM_PER_S, check_friction, friction_warnings, viscous_friction
from ..hoop import hoop_tangent_n_per_mm, reference_validity, uniform_state
from ..legs import Cylinder, LeadInCylinder
from ..model import Model, fabric_items
from ..plots import slide_plot
from ..results import BAND_LENGTH_MM
from .result import build_result
from ..system import System
from ..units import pressure_kpa

AREAL_DENSITY_T_PER_MM2 = 2.0e-10  # 200 g/m^2 (t/mm^2 in the N-mm-s system), a typical compression knit
CLEARANCE_TOP_MM = 10.0  # the fabric's upper edge stops this far below the top of the cylinder
#: a connector's strain may grow by this much between two bounds of the stable step: the bound takes
#: the yarn's stiffest slope over that range (a yarn slack at rest stiffens as the cone stretches it)
STRAIN_LOOKAHEAD = 0.1
DEFAULT_TARGET_TIME_STEP_S = 1.5e-4  # the mass scaling is chosen for this step unless given
SETTLING_PERIODS = 4  # breathing periods a tube takes to settle after the pull, for the estimate
#: above this kinetic / strain energy (once the fabric's upper edge is on the cylinder) the pull is not
#: quasi-static
QUASI_STATIC_KINETIC_RATIO = 0.1


@dataclass
class SlideHistory:
    """Time histories of an explicit slide, one entry per sample (every `sample_every` steps)."""

    time_s: np.ndarray
    pull_mm: np.ndarray
    kinetic_energy_nmm: np.ndarray
    internal_energy_nmm: np.ndarray
    band_pressure_kpa: np.ndarray
    pull_force_n: np.ndarray
    pull_end_s: float
    #: with friction (else None): the total normal contact force (N), the work the pull has done, the energy the
    #: contact penalty holds, and the energy the damping and the friction have dissipated so far (N mm)
    normal_force_n: np.ndarray | None = None
    pull_work_nmm: np.ndarray | None = None
    contact_energy_nmm: np.ndarray | None = None
    damping_dissipation_nmm: np.ndarray | None = None
    friction_dissipation_nmm: np.ndarray | None = None

    ENERGY_NAMES = ("normal_force_n", "pull_work_nmm", "contact_energy_nmm", "damping_dissipation_nmm",
                    "friction_dissipation_nmm")

    def to_json(self):
        names = ("time_s", "pull_mm", "kinetic_energy_nmm", "internal_energy_nmm", "band_pressure_kpa",
                 "pull_force_n") + tuple(n for n in self.ENERGY_NAMES if getattr(self, n) is not None)
        return {"pull_end_s": self.pull_end_s, **{n: getattr(self, n).tolist() for n in names}}

    def plot(self, path, *, static_pressure_kpa=None):
        """PNG of energies, band-mean pressure and pull position / force against time."""
        slide_plot(self, path, static_pressure_kpa=static_pressure_kpa)


def _friction_step(v, f, mass, damping, dt, viscosity, normal, vz):
    """The central-difference velocity update of the cross-section motion (n, 2) with the friction force
    -c P v_rel (P = I - n n^T, v_rel = (v, vz)) taken at the new velocity: per node
    (m (1 + a dt / 2) I + dt c P_xy) v+ = m (1 - a dt / 2) v- - dt f_xy - dt c P_xz vz, solved in closed form
    (P_xy = I - n_xy n_xy^T: Sherman-Morrison). A dissipative force taken implicitly: stable at any c."""
    alpha = mass * (1.0 + 0.5 * damping * dt)
    beta = dt * viscosity
    n_xy, n_z = normal[:, :2], normal[:, 2]
    rhs = (mass * (1.0 - 0.5 * damping * dt))[:, None] * v - dt * f[:, :2] + (beta * n_z * vz)[:, None] * n_xy
    diag = alpha + beta
    along = np.sum(n_xy * rhs, axis=1) * beta / (diag - beta * np.sum(n_xy * n_xy, axis=1))
    return (rhs + along[:, None] * n_xy) / diag[:, None]


class _SlidingTube:
    """Nodal forces of the fabric on the sliding leg (the System's items: the fabric's own and a penalty
    contact with the lead-in surface), and the stiffness bound for the time step."""

    def __init__(self, model, surface, penalty_n_per_mm):
        self.model, self.surface, self.penalty = model, surface, penalty_n_per_mm
        self.system = System.of_fabric(model)
        self.bound_system = System(model, fabric_items(model, lookahead_strain=STRAIN_LOOKAHEAD))

    def gradient(self, x, multiplier_n=0.0):
        """(dE/dx of the fabric minus the contact force (n, 3), the contact item, strain energy N*mm).

        The contact force is max(multiplier - penalty * gap, 0): a pure penalty while the multipliers are 0;
        the item's multiplier_force(x) gives it per node, where a step needs it (a sample, an update)."""
        contact = RigidContact(self.surface, multiplier_n, self.penalty)
        f, strain_energy = self.system.with_items([contact]).cartesian_forces(x)
        return f, contact, strain_energy

    def stiffness_bound(self, x):
        """Per node, an upper bound on the cross-section stiffness row sums (N/mm): Gershgorin.

        The fabric's tangent in the cylindrical unknowns (without the force-curvature term) is
        T^T K T with T = R diag(1, rho) per node, R the rotation to the local radial and hoop axes;
        scaling its hoop rows and columns by 1/rho gives R^T K R, similar to the Cartesian K, whose
        Gershgorin row sums bound its largest eigenvalue as well."""
        m = self.model
        q = dofs.to_cylindrical(x)
        K = self.bound_system.fabric_tangent_csr(q)
        node, component = np.divmod(m.free, 3)
        scale = np.where(component == 1, 1.0 / q[node, 0], 1.0)
        A = abs(K).tocoo()
        row_sums = np.bincount(A.row, A.data * scale[A.row] * scale[A.col], minlength=m.n_dofs)
        rows = np.zeros(m.mesh.n_nodes)
        np.maximum.at(rows, node, row_sums)
        return rows + self.penalty


def slide(fabric, leg, *, cone_length_mm=20.0, tip_radius_mm=None, leg_length_mm=70.0, pull_speed_mm_per_s=200.0,
          areal_density_t_per_mm2=AREAL_DENSITY_T_PER_MM2, mass_scaling=None,
          target_time_step_s=DEFAULT_TARGET_TIME_STEP_S, damping_ratio=2.0, penalty_factor=1.0, gap_rtol=1e-4,
          max_contact_updates=5, time_step_safety=0.9, kinetic_ratio=1e-6, pressure_rtol=1e-4, max_steps=200_000,
          max_wall_time_s=None, sample_every=20, extrapolate=None, progress="auto", log=None, model=None, friction=0.0,
          friction_slip_speed_mm_per_s=DEFAULT_SLIP_SPEED_MM_PER_S):
    """Slide a fabric onto a rigid cylinder over a conical lead-in, explicitly: the paper's donning procedure.

    The result is the static solver's Result (pressures from the settled penalty contact) with
    ``result.history`` (a SlideHistory) and the run's figures in ``result.report`` (the peak kinetic
    over strain energy during the pull, the mass scaling, the step count).

    Parameters
    ----------
    fabric : Fabric
        One zone.
    leg : Cylinder
        The leg (a circular cylinder, perimeter in mm).
    cone_length_mm : float, optional
        Length of the conical lead-in (mm).
    tip_radius_mm : float, optional
        The cone's tip radius (mm); default 0.8 x the fabric's own radius, and it must be inside that.
    leg_length_mm : float, optional
        Cylinder length (mm; the paper's 70), at least the fabric's length plus a clearance.
    pull_speed_mm_per_s : float, optional
        Axial speed of the fabric (mm/s; default 200, a brisk hand pull).
    areal_density_t_per_mm2 : float, optional
        Areal mass density of the fabric (t/mm^2), lumped onto the nodes.
    mass_scaling : float, optional
        Lumped mass = density x scaling x nodal area (dimensionless); raises the time step by
        sqrt(scaling) and makes the pull less quasi-static. None: chosen for target_time_step_s.
    target_time_step_s : float, optional
        With mass_scaling None, the stable step on the stretched tube (s), as Abaqus' mass scaling to a
        target increment.
    damping_ratio : float, optional
        Mass-proportional damping as a fraction of critical for the breathing mode (dimensionless).
    penalty_factor : float, optional
        Contact penalty over the static solver's default per-node penalty (dimensionless).
    gap_rtol : float, optional
        Once settled, if the penetration exceeds gap_rtol x R (dimensionless) the contact forces become
        multipliers (one Uzawa update) and the tube settles again.
    max_contact_updates : int, optional
        Most such updates (count).
    time_step_safety : float, optional
        Fraction of the stable step used (dimensionless), in (0, 1].
    kinetic_ratio : float, optional
        Stop when the kinetic energy < kinetic_ratio x strain energy (dimensionless) ...
    pressure_rtol : float, optional
        ... and the band mean varied by < pressure_rtol (dimensionless) over the last breathing period.
    max_steps : int, optional
        Give up (ConvergenceError) past this many steps (count).
    max_wall_time_s : float, optional
        Give up past this much wall time (s).
    sample_every : int, optional
        Record the history every this many steps (count).
    extrapolate : str, optional
        None or "linear", as for `solve`.
    progress : str or bool, optional
        "auto" (a tqdm bar on a terminal), True or False.
    log : callable, optional
        Told (a str) the estimated step count and wall time before stepping.
    model : Model, optional
        A prebuilt whole-tube Model of the fabric with its axial DOFs held.
    friction : float, optional
        Coulomb coefficient mu between fabric and leg (dimensionless; default 0, frictionless): a
        velocity-regularised force ``-mu t_N v_T / sqrt(|v_T|^2 + v0^2)``, implicit in the velocity update.
    friction_slip_speed_mm_per_s : float, optional
        The regularisation's slip speed v0 (mm/s).

    Returns
    -------
    Result
        The settled state, with ``history`` and the run's report.

    Raises
    ------
    InputError
        A stocking, a leg that is not a Cylinder, a Model that is a sector or frees the axial DOFs, or a
        parameter outside its range.
    ConvergenceError
        Not settled within max_steps or max_wall_time_s.

    See Also
    --------
    solve : The static equilibrium it cross-checks.
    """
    if not fabric.zone.uniform:
        raise InputError("the explicit slide takes one zone; a stocking is solved with the static solver (solve)")
    for name, value, upper in (("cone_length_mm", cone_length_mm, 1e4), ("leg_length_mm", leg_length_mm, 1e4),
                               ("pull_speed_mm_per_s", pull_speed_mm_per_s, 1e7),
                               ("areal_density_t_per_mm2", areal_density_t_per_mm2, 1.0),
                               ("penalty_factor", penalty_factor, 1e6),
                               ("kinetic_ratio", kinetic_ratio, 1.0), ("pressure_rtol", pressure_rtol, 1.0),
                               ("gap_rtol", gap_rtol, 1.0)):
        check_positive(name, value, upper=upper, unit="")
    if mass_scaling is not None:
        check_positive("mass_scaling", mass_scaling, upper=1e12)
    check_positive("target_time_step_s", target_time_step_s, upper=1.0, unit="s")
    if max_wall_time_s is not None:
        check_positive("max_wall_time_s", max_wall_time_s, upper=1e7, unit="s")
    check_range("damping_ratio", damping_ratio, 0.0, 100.0, unit="")
    mu = check_friction(friction)
    slip_speed = check_positive("friction_slip_speed_mm_per_s", friction_slip_speed_mm_per_s, upper=1e7, unit="mm/s")
    check_range("time_step_safety", time_step_safety, 0.0, 1.0, unit="", low_open=True)
    for name, value in (("max_steps", max_steps), ("max_contact_updates", max_contact_updates)):
        check_whole(name, value, 0)
    if not isinstance(leg, Cylinder):
        raise InputError(f"slide pulls the fabric onto a circular cylinder (cf.Cylinder), got {type(leg).__name__}")
    model = model or Model(fabric)
    if model.free_z:
        raise InputError("slide prescribes the axial motion (as in the paper): use a Model with free_z=False")
    if model.sector:
        raise InputError("slide integrates the whole tube: pass a whole-tube Model (sector_columns=None)")
    t_start = time.perf_counter()
    X = model.X
    rho_rest = float(np.hypot(X[:, 0], X[:, 1]).min())
    tip = 0.8 * rho_rest if tip_radius_mm is None else tip_radius_mm
    if not (math.isfinite(tip) and 0 < tip < min(rho_rest, leg.radius_mm)):
        raise InputError(f"cone tip_radius_mm must be in (0, {min(rho_rest, leg.radius_mm):.4g}) mm (inside the "
                         f"fabric's own radius and the leg's), got {tip!r}")
    surface = LeadInCylinder(leg, leg_length_mm, cone_length_mm, tip)
    height = float(X[:, 2].max() - X[:, 2].min())
    if height + CLEARANCE_TOP_MM > leg_length_mm:
        raise InputError(f"leg_length_mm must be at least the fabric length + {CLEARANCE_TOP_MM:g} mm = "
                         f"{height + CLEARANCE_TOP_MM:.4g} mm, got {leg_length_mm:g}")
    target = uniform_state(fabric, leg.perimeter_mm, extrapolate=extrapolate)
    penalty = penalty_factor * default_penalty(model, target.yarn_strain)
    tube = _SlidingTube(model, surface, penalty)

    unit_mass = areal_density_t_per_mm2 * model.reference_nodal_area  # t, before mass scaling
    on_leg = X * [leg.radius_mm / rho_rest, leg.radius_mm / rho_rest, 1.0]  # the tube stretched onto the leg
    omega_unit = math.sqrt(max(float(np.max(tube.stiffness_bound(x) / unit_mass)) for x in (X, on_leg)))
    if mass_scaling is None:
        mass_scaling = max(1.0, (target_time_step_s * omega_unit / (2.0 * time_step_safety)) ** 2)
        scaling_source = f"chosen for the target time step {target_time_step_s:g} s"
    else:
        scaling_source = "given"
    mass = mass_scaling * unit_mass
    # breathing mode of the tube at the target stretch: omega0^2 = dN/dlambda / (rho_A R0^2)
    k_hoop = max(hoop_tangent_n_per_mm(fabric, leg.perimeter_mm, extrapolate="linear"),
                 target.hoop_tension_n_per_mm / target.hoop_stretch, 1e-12)
    omega0 = math.sqrt(k_hoop / (areal_density_t_per_mm2 * mass_scaling * rho_rest**2))
    damping = 2.0 * damping_ratio * omega0  # 1/s
    period0 = 2 * math.pi / omega0

    z_rest = X[:, 2] - X[:, 2].max()  # upper edge at the cone tip
    pull_total = cone_length_mm + leg_length_mm - CLEARANCE_TOP_MM
    pull_end = pull_total / pull_speed_mm_per_s
    held = model.fixed.reshape(-1, 3)[:, 1]  # circumferentially held nodes (as in the static model)
    e_held = X[held, :2] / np.hypot(X[held, 0], X[held, 1])[:, None]
    band = model.mesh.band_nodes(fabric.mesh.read_band_mm(BAND_LENGTH_MM))

    x = np.column_stack([X[:, 0], X[:, 1], z_rest])
    v = np.zeros((len(x), 2))
    # steps between two bounds of the stable step: the cone must not stretch a yarn by more than half
    # the look-ahead in between
    strain_per_mm = (leg.radius_mm - tip) / (cone_length_mm * rho_rest)
    estimate_dt = time_step_safety * 2.0 / (omega_unit / math.sqrt(mass_scaling))
    bound_every = int(np.clip(0.5 * STRAIN_LOOKAHEAD / (estimate_dt * pull_speed_mm_per_s * strain_per_mm), 10, 500))
    t_eval = time.perf_counter()
    for _ in range(3):
        tube.gradient(x)
    t_eval = (time.perf_counter() - t_eval) / 3
    estimate_steps = int((pull_end + SETTLING_PERIODS * period0) / estimate_dt)
    estimate_wall_s = estimate_steps * 1.2 * t_eval
    if log is not None:
        log(f"slide: about {estimate_steps} steps of {estimate_dt:.3g} s ({pull_end:.3g} s of pull and about "
            f"{SETTLING_PERIODS} breathing periods of {period0:.3g} s to settle), about {estimate_wall_s:.0f} s of wall "
            f"time here; mass scaling {mass_scaling:.4g} ({scaling_source})")
    samples = []
    peak_kinetic_ratio_pull = 0.0
    multiplier = np.zeros(len(x))
    t_phys, step, dt, dt_min, pull, updates = 0.0, 0, 0.0, math.inf, 0.0, 0
    window = []  # band means over the last breathing period, after the pull
    pull_work = damping_dissipated = friction_dissipated = 0.0  # N mm, with friction
    friction_pull_force = 0.0

    from .progress import terminal_bar

    show = show_progress(progress)
    with terminal_bar(total=None, desc="slide", unit="step", disable=not show) as bar:
        while True:
            if step % bound_every == 0:
                omega_max = math.sqrt(float(np.max(tube.stiffness_bound(x) / mass)))
                dt = time_step_safety * 2.0 / omega_max
                dt_min = min(dt_min, dt)
            f, contact, strain = tube.gradient(x, multiplier)
            if mu > 0:
                t_c = contact.multiplier_force(x)
                unit_normal = surface.gap_gradient(x)
                unit_normal /= np.linalg.norm(unit_normal, axis=1)[:, None]
                vz = pull_speed_mm_per_s if pull < pull_total else 0.0
                viscosity = viscous_friction(np.column_stack([v, np.full(len(v), vz)]), unit_normal, t_c, mu, slip_speed)
            if step % sample_every == 0:
                t_c = contact.multiplier_force(x)  # the nodal contact force, N
                kinetic = 0.5 * float(np.sum(mass[:, None] * v * v))
                area = model.current_nodal_area(x)
                p_band = float(pressure_kpa(t_c[band].sum(), area[band].sum()))
                normal = surface.gap_gradient(x)
                pull_force = -float(np.sum(t_c * normal[:, 2]))
                if mu > 0:
                    contact_energy = float(np.sum(0.5 * t_c**2 / penalty)) if not np.any(multiplier) else math.nan
                    pull_force = friction_pull_force
                    samples.append((t_phys, pull, kinetic, strain, p_band, pull_force, float(t_c.sum()), pull_work,
                                    contact_energy, damping_dissipated, friction_dissipated))
                else:
                    samples.append((t_phys, pull, kinetic, strain, p_band, pull_force))
                bar.update(sample_every if step else 0)
                bar.set_postfix_str(f"pull {pull:5.1f}/{pull_total:g} mm, p {p_band:.3f} kPa")
                if not (math.isfinite(kinetic) and math.isfinite(p_band)):
                    raise ConvergenceError(f"explicit slide became unstable at step {step} (time step {dt:.3g} s)")
                if cone_length_mm <= pull < pull_total and strain > 0:  # the upper edge is on the cylinder
                    peak_kinetic_ratio_pull = max(peak_kinetic_ratio_pull, kinetic / strain)
                wall = time.perf_counter() - t_start
                if max_wall_time_s is not None and wall > max_wall_time_s:
                    raise WallTimeExceeded(
                        f"explicit slide stopped at its wall-time limit of {max_wall_time_s:g} s after {step} steps "
                        f"({t_phys:.3g} s simulated, estimate was {estimate_steps} steps and {estimate_wall_s:.0f} s): "
                        f"pull {pull:.1f} of {pull_total:g} mm, kinetic / strain energy {kinetic / max(strain, 1e-300):.2e}")
                if pull >= pull_total:
                    window.append((t_phys, p_band))
                    while len(window) > 1 and window[1][0] <= t_phys - period0:
                        window.pop(0)  # keep just over one breathing period of samples
                    spread = max(p for _, p in window) - min(p for _, p in window)
                    settled = (window[0][0] <= t_phys - period0 and kinetic <= kinetic_ratio * strain
                               and spread <= pressure_rtol * max(abs(p_band), 1e-12))
                    gap = surface.gap(x)
                    if settled and updates < max_contact_updates and -float(gap.min()) > gap_rtol * leg.radius_mm:
                        # Uzawa: the contact forces become multipliers; the penetrating nodes are put back
                        # on the surface, so the force on them is unchanged and the tube stays near rest
                        multiplier, window = t_c.copy(), []
                        inside = gap < 0
                        normal = surface.gap_gradient(x[inside])
                        rho = np.hypot(x[inside, 0], x[inside, 1])
                        cos = np.hypot(normal[:, 0], normal[:, 1])  # radial part of the normal
                        x[inside, :2] *= (1.0 - gap[inside] / (cos * rho))[:, None]
                        updates += 1
                    elif settled or (p_band == 0.0 and kinetic <= kinetic_ratio * max(strain, 1e-30)):
                        break
                if step >= max_steps:
                    change = spread / max(abs(p_band), 1e-300) if window else float("inf")
                    raise ConvergenceError(
                        f"explicit slide did not settle in {max_steps} steps ({t_phys:.3g} s simulated): pull "
                        f"{pull:.1f} of {pull_total:g} mm, kinetic / strain energy {kinetic / max(strain, 1e-300):.2e} "
                        f"(target {kinetic_ratio:g}), band-mean change over the last breathing period {change:.2e} "
                        f"(target {pressure_rtol:g})")
            if mu > 0:
                v = _friction_step(v, f, mass, damping, dt, viscosity, unit_normal, vz)
                v[held] = np.sum(v[held] * e_held, axis=1)[:, None] * e_held
                # the leg's forces on the prescribed axial motion: the pull force is what the hand adds to them
                v_rel = np.column_stack([v, np.full(len(v), vz)])
                slip = v_rel - np.sum(v_rel * unit_normal, axis=1)[:, None] * unit_normal
                contact_z = float(np.sum(t_c * surface.gap_gradient(x)[:, 2]))
                friction_pull_force = -contact_z + float(np.sum(viscosity * slip[:, 2]))
                pull_work += dt * friction_pull_force * vz
                damping_dissipated += dt * damping * float(np.sum(mass[:, None] * v * v))
                friction_dissipated += dt * float(np.sum(viscosity * np.sum(slip * slip, axis=1)))
            else:
                a = -f[:, :2] / mass[:, None]
                v = ((1.0 - 0.5 * damping * dt) * v + dt * a) / (1.0 + 0.5 * damping * dt)
                v[held] = np.sum(v[held] * e_held, axis=1)[:, None] * e_held
            x[:, :2] += dt * v
            t_phys += dt
            step += 1
            pull = min(pull_speed_mm_per_s * t_phys, pull_total)
            x[:, 2] = z_rest + pull

    columns = [np.array(c) for c in zip(*samples)]
    history = SlideHistory(*columns[:6], pull_end_s=pull_end,
                           **dict(zip(SlideHistory.ENERGY_NAMES, columns[6:])))
    x_static = np.column_stack([x[:, 0], x[:, 1], X[:, 2]])  # report in the static frame (material Z)
    contact = RigidContact(leg, multiplier, penalty)
    applies, note = reference_validity(fabric)  # a cylinder: the static solve's reference, the same inputs
    report = {
        "model": {"kind": "full", "reason": "the explicit slide integrates the whole tube"},
        "reference": {"applies": applies, "note": note},
        "method": "explicit central difference, lumped mass, penalty contact",
        "n_dofs": 2 * len(x),
        "counts": model.counts(),
        "steps": step,
        "time_step_s": dt,
        "min_time_step_s": dt_min,
        "physical_time_s": t_phys,
        "pull_mm": pull_total,
        "pull_end_s": pull_end,
        "pull_speed_mm_per_s": pull_speed_mm_per_s,
        "mass_scaling": mass_scaling,
        "mass_scaling_source": scaling_source,
        "estimated_steps": estimate_steps,
        "estimated_wall_time_s": estimate_wall_s,
        "peak_kinetic_over_strain_energy_during_pull": peak_kinetic_ratio_pull,
        "damping_per_s": damping,
        "damping_ratio": damping_ratio,
        "breathing_period_s": period0,
        "penalty_factor": penalty_factor,
        "contact_updates": updates,
        "cone": {"length_mm": cone_length_mm, "tip_radius_mm": tip, "leg_length_mm": leg_length_mm},
        "kinetic_over_strain_energy": samples[-1][2] / max(samples[-1][3], 1e-300),
        "max_pull_force_n": float(history.pull_force_n.max()),
        "penetration_mm": contact.penetration_mm(x_static),
        "wall_time_s": time.perf_counter() - t_start,
    }
    if mu > 0:
        report["friction"] = {"mu": mu, "law": "regularised Coulomb: -mu t_N v_T / sqrt(|v_T|^2 + v0^2), implicit in the "
                              "velocity", "slip_speed_mm_per_s": slip_speed, "dissipated_nmm": friction_dissipated,
                              "pull_work_nmm": pull_work}
    result = build_result(model, leg, x_static, contact, target, extrapolate, report)
    result.warnings = result.warnings + friction_warnings(mu)
    result.history = history
    if peak_kinetic_ratio_pull > QUASI_STATIC_KINETIC_RATIO:
        result.warnings.append(
            f"the pull was not quasi-static: kinetic energy reached {100 * peak_kinetic_ratio_pull:.0f} % of the strain "
            f"energy (mass scaling {mass_scaling:.4g}); a smaller mass_scaling or target_time_step_s, or a slower "
            f"pull_speed_mm_per_s, keeps it below {100 * QUASI_STATIC_KINETIC_RATIO:.0f} %")
    plausibility.issue(result.warnings)
    return result
