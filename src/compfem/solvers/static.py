"""Static equilibrium of the fabric tube on a rigid leg: continuation in leg radius, Newton,
augmented-Lagrangian contact."""

import math
import time

import numpy as np

from .. import dofs
from ..contact import ContactState
from ..errors import ConvergenceError, InputError, check_positive
from ..laplace import uniform_state
from ..model import Model
from ..results import Result
from .linear import BlockSolver
from .newton import newton

CONTACT_SURFACES = ("midsurface", "inner")


class StaticProblem:
    """Residual and tangent of fabric + contact on the free cylindrical DOFs, for a contact state."""

    def __init__(self, model: Model, contact: ContactState):
        self.model = model
        self.contact = contact
        self._nodes = np.arange(model.mesh.n_nodes)[:, None]

    def evaluate(self, q):
        """(R free vector, K free CSR, contact-force norm, total potential) at cylindrical q (n, 3)."""
        m = self.model
        x = dofs.to_cartesian(q)
        T = dofs.jacobian(q)
        e_int, f_int, K_el, K_con = m.internal(x)
        e_c, f_c, K_c = self.contact.assemble(x)
        f = f_int + f_c
        e_b, f_b = m.bending_energy(q)
        f_q = np.einsum("nij,ni->nj", T, f)
        f_q[:, 0] += f_b
        R = m.scatter_free(f_q)
        K_node = dofs.pull_back_blocks(K_c, self._nodes, T) + dofs.force_curvature(q, f)
        K_el = dofs.pull_back_blocks(K_el, m.cells, T)
        if K_con is not None:
            K_con = dofs.pull_back_blocks(K_con, m.connectors, T)
        K = m.csr(K_el, K_con, K_node)
        f_c_q = m.scatter_free(np.einsum("nij,ni->nj", T, f_c))
        scale = float(np.linalg.norm(f_c_q))
        return R, K, max(scale, 1e-300), e_int + e_c + e_b


def default_penalty(model: Model, strain_hint):
    """Per-node penalty (N/mm): penalty per area ~ membrane + yarn stiffness / element size^2."""
    fabric = model.fabric
    k_yarn = 0.0
    if fabric.yarn is not None:
        eps = np.clip(np.array([max(strain_hint, 1e-3)]), 0, fabric.yarn.max_strain)
        F, dF = fabric.yarn.force_and_stiffness(eps)
        k_yarn = max(float(dF[0]), float(F[0] / eps[0]))
    k_eff = fabric.shell.plane_stress_modulus + fabric.zone.course_density_per_mm * k_yarn
    size = min(model.mesh.element_width_mm, model.mesh.element_height_mm)
    return k_eff * model.reference_nodal_area / size**2


def solve(
    fabric,
    leg,
    *,
    free_z=False,
    extrapolate=None,
    contact_surface="midsurface",
    rtol=1e-8,
    gap_rtol=1e-6,
    penalty_factor=10.0,
    smoothing=1e-3,
    max_newton=30,
    max_al_updates=40,
    max_load_cuts=12,
    initial_step=1.0,
    max_step=0.5,
    step_cap=2.0,
    model=None,
):
    """Equilibrium of `fabric` pulled onto the rigid `leg` (static, frictionless).

    The leg radius is raised from the fabric's own radius to its final value in adaptive load
    steps (radial predictor); each step runs Newton with line search inside augmented-Lagrangian
    multiplier updates until |R| <= rtol |f_contact| and the penetration <= gap_rtol * radius.
    Raises ConvergenceError rather than returning an unconverged state.

    free_z           free the axial DOFs (default: held, as in the paper)
    extrapolate      None (a yarn strain past the curve's data is an error) or "linear" (flagged)
    contact_surface  "midsurface" (default) or "inner" (the fabric's inner face, t/2 inside)
    penalty_factor   contact penalty over (membrane + yarn stiffness) x area / h^2, per node
    smoothing        half-width of the rounded contact ramp, relative to penalty_factor x median force
    initial_step     first load step as a fraction of the radius increase (halved on failure)
    step_cap         largest nodal move in one Newton step, in elements
    model            a prebuilt Model of the same fabric, to skip the set-up
    """
    t_start = time.perf_counter()
    if contact_surface not in CONTACT_SURFACES:
        raise InputError(f"contact_surface must be one of {CONTACT_SURFACES}, got {contact_surface!r}")
    check_positive("rtol", rtol, upper=1e-2)
    check_positive("gap_rtol", gap_rtol, upper=1e-2)
    check_positive("penalty_factor", penalty_factor, upper=1e12)
    offset = 0.5 * fabric.zone.thickness_mm if contact_surface == "inner" else 0.0
    target = uniform_state(fabric, leg.perimeter_mm, free_z=free_z, extrapolate=extrapolate, offset_mm=offset)
    model = model or Model(fabric, free_z=free_z)
    report = {
        "model": "full",
        "n_dofs": model.n_dofs,
        "counts": model.counts(),
        "free_z": bool(free_z),
        "contact_surface": contact_surface,
        "constraints": (
            "rigid rotation about the leg axis removed by pinning node 0's circumferential DOF"
            + ("; rigid axial translation removed by pinning node 0's axial DOF" if free_z
               else "; axial DOFs of all nodes held (as in the paper)")
            + (f"; the {len(model.mesh.yarn_end_nodes)} inlay-yarn end nodes held circumferentially (yarn_ends='anchored')"
               if fabric.yarn is not None and fabric.yarn_ends == "anchored" else "")
        ),
    }
    X = model.X
    rest_gap = leg.gap(X, offset)
    if rest_gap.min() >= 0.0:
        # The leg fits inside the relaxed tube: no contact, no stress, nothing to factorise.
        report.update(steps=0, newton_iterations=0, al_updates=0, factorisations=0,
                      wall_time_s=time.perf_counter() - t_start, note="leg inside relaxed tube: no contact")
        contact = ContactState(leg, np.zeros(len(X)), np.ones(len(X)), offset)
        return _result(model, leg, X, contact, target, extrapolate, report)

    R_final = leg.radius_mm
    rho_rest = float(np.hypot(X[:, 0], X[:, 1]).min()) - offset  # leg radius that just touches
    penalty = penalty_factor * default_penalty(model, target.yarn_strain)
    linear = BlockSolver([np.flatnonzero(model.free % 3 == c) for c in range(3)])
    size = min(model.mesh.element_width_mm, model.mesh.element_height_mm)

    def step_limit(q, du):
        """Cap the largest nodal move of one Newton step at `step_cap` elements."""
        d = model.expand(np.zeros_like(q), du)
        move = np.sqrt(d[:, 0] ** 2 + (q[:, 0] * d[:, 1]) ** 2 + d[:, 2] ** 2).max()
        return min(1.0, step_cap * size / max(move, 1e-300))

    q, s, ds = model.Q.copy(), 0.0, initial_step
    q_prev, s_prev, lam_prev = None, None, None
    R_current = rho_rest
    lam = np.zeros(len(X))
    steps = newton_its = al_updates = cuts = 0
    history = []
    while s < 1.0:
        s_try = min(1.0, s + ds)
        R_try = rho_rest + s_try * (R_final - rho_rest)
        leg_try = leg.with_radius(R_try)
        # radial predictor: scale the cross-section; multipliers from the uniform hoop balance
        if q_prev is None:
            # radial predictor; multipliers from the uniform hoop balance
            q_try = q.copy()
            q_try[:, 0] *= (R_try + offset) / (R_current + offset)
            p_pred = uniform_state(fabric, leg_try.perimeter_mm, free_z=free_z, extrapolate="linear",
                                   offset_mm=offset).pressure_kpa
            area = model.current_nodal_area(dofs.to_cartesian(q_try))
            lam_try = 1e-3 * p_pred * area * R_try / (R_try + offset)
        else:
            # secant predictor along the converged path, for positions and multipliers
            w = (s_try - s) / (s - s_prev)
            q_try = q + w * (q - q_prev)
            lam_try = np.maximum(lam + w * (lam - lam_prev), 0.0)
        contact = ContactState(leg_try, lam_try, penalty, offset, smoothing * penalty_factor * float(np.median(lam_try)))
        problem = StaticProblem(model, contact)
        ok, reason = False, ""
        for al in range(max_al_updates + 1):
            q_try, info = newton(problem.evaluate, model.expand, q_try, tolerance=rtol, linear=linear,
                                 max_iterations=max_newton, step_limit=step_limit)
            newton_its += info.iterations
            history.append(info.residual_history)
            if not info.converged:
                reason = info.reason
                break
            x_try = dofs.to_cartesian(q_try)
            if contact.penetration_mm(x_try) <= gap_rtol * R_try:
                ok = True
                break
            if al == max_al_updates:
                reason = f"penetration above {gap_rtol:g} R after {max_al_updates} multiplier updates"
                break
            contact.update_multipliers(x_try)
            al_updates += 1
        if ok:
            q_prev, s_prev, lam_prev = q, s, lam
            q, s, R_current, lam = q_try, s_try, R_try, contact.multiplier_n
            steps += 1
            ds = min(max_step, 2 * ds) if info.iterations <= 6 else ds
        else:
            cuts += 1
            linear.forget()
            if cuts > max_load_cuts:
                raise ConvergenceError(
                    f"static solve did not converge at leg perimeter {2 * math.pi * R_try:.4g} mm "
                    f"after {cuts - 1} load-step cuts: {reason}"
                )
            ds *= 0.5
    contact = ContactState(leg, lam, penalty, offset, contact.smoothing_n)
    x = dofs.to_cartesian(q)
    report.update(
        steps=steps,
        load_cuts=cuts,
        newton_iterations=newton_its,
        al_updates=al_updates,
        factorisations=linear.factorisations,
        full_factorisations=linear.full_factorisations,
        krylov_iterations=linear.krylov_iterations,
        residual_history=history,
        penetration_mm=contact.penetration_mm(x),
        gap_tolerance_mm=gap_rtol * R_final,
        rtol=rtol,
        penalty_factor=penalty_factor,
        wall_time_s=time.perf_counter() - t_start,
    )
    return _result(model, leg, x, contact, target, extrapolate, report)


def _result(model, leg, x, contact, target, extrapolate, report):
    """Build the Result, checking the yarn strains against the curve's data range."""
    fabric = model.fabric
    if fabric.yarn is not None:
        strain = model.connector_state(x)[0]
        extrapolated = fabric.yarn.check_strain(strain, extrapolate)
        force = model.connector_forces(x)
    else:
        strain = force = np.zeros(0)
        extrapolated = False
    t = contact.normal_force(x)
    area = model.current_nodal_area(x)
    _, rho = leg.normal(x)
    area_on_leg = area * leg.radius_mm / np.maximum(rho, 1e-300)
    pressure_kpa = 1e3 * t / area_on_leg
    return Result(
        fabric=fabric,
        leg=leg,
        positions_mm=x,
        contact_pressure_kpa=pressure_kpa,
        nodal_area_mm2=area_on_leg,
        yarn_force_n=force,
        yarn_strain=strain,
        element_fields=model.membrane_fields(x),
        laplace=target,
        converged=True,
        extrapolated=bool(extrapolated),
        report=report,
    )
