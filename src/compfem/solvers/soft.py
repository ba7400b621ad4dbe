"""The fabric on a soft leg: one system over the fabric's and the tissue's unknowns, one Newton.

The fabric is first converged on the rigid skin (the leg's `surface`, EquilibriumPath.advance). The
tissue is then softened along a homotopy in its stiffness, from STIFF_START times its moduli to its
own in adaptive steps of log(scale), each converged by Newton inside augmented-Lagrangian multiplier
updates of the skin contact (the rigid solve's multipliers to begin with). The joint tangent is
symmetric (every term comes from one potential); it is factorised by SuperLU and the factors kept as
the preconditioner of PCG across Newton iterations (BlockSolver with one block).
"""

import math
import time
from dataclasses import fields

import numpy as np

from ..contact import contact_penalties, contact_smoothing_n
from ..errors import ConvergenceError, InputError
from ..legs import Cylinder
from ..legs.soft import BEYOND_BAND_LENGTHS
from ..loadpath import TissueStiffness
from ..model import fabric_items
from ..results import BAND_LENGTH_MM, Result, SoftLegResult
from ..skin_contact import ContactPattern, SkinContact, SkinContactItem, SkinSurface
from ..system import System
from ..hoop import uniform_state
from ..tissue import AxisymmetricTissueBody, AxisymmetricTissueMesh, TissueBody, TissueItem, TissueMesh, axial_heights_mm
from ..units import mpa_from_kpa
from . import progress
from .continuation import StepControl, converge, follow
from .linear import BlockSolver, one_blas_thread
from .result import build_result

#: the largest tissue stiffness scale the homotopy starts from, and the indentation (mm) it aims at there:
#: the rigid leg's state is then close to equilibrium (the indentation scales with 1 / stiffness)
STIFF_START = 100.0
START_INDENTATION_MM = 0.01
#: the first step of the homotopy parameter s (scale = start^(1 - s)) after the stiff start: all the way, from
#: the stiff start's state (halved if that fails, as where the fabric presses the tissue in by millimetres). No
#: predictor: one linear in the compliance 1 / scale landed the soft tissue where the joint tangent was
#: indefinite, and Newton crawled there (CHANGELOG, 2026-12-15)
FIRST_STEP = 1.0
#: the coupled solve's Newton tolerance floor |R| <= SOFT_RTOL |f_contact| (the rigid legs' is 1e-8): on the
#: smooth skin Newton usually reaches 1e-8 in one more iteration, but the band mean moves by less than 1e-6
#: below SOFT_RTOL, and each iteration of the coupled system costs several of the fabric's alone
SOFT_RTOL = 1e-6
#: a stiffness step whose Newton crawls (this many iterations in a row each cutting |R| by less than 10 %: the
#: step-limited directions of a tangent near a soft mode, far from the equilibrium) is cut at once rather than
#: after max_newton iterations; a converging Newton on the soft leg has been seen to pause for up to 4
MAX_STALLED = 6


def build_tissue(leg, fabric, model):
    """(TissueBody, report dict) of `leg`'s tissue under `fabric` placed as `model` places it."""
    kind, why = leg.tissue_model(fabric)
    low = model.height_offset_mm
    high = low + fabric.mesh.height_mm
    leg.check_fits(np.linspace(low, high, 9))  # the bones and layers fit the skin wherever the tissue is
    bone = leg.bones[0]
    grid = leg.grid
    common = (leg.ray_length_mm, bone.centre_mm, bone.radius_mm, leg.layer_depths_mm(), grid)
    below = above = 0.0
    reach_why = ""
    if kind != "plane-strain":
        below, above, reach_why = leg.tissue_reach_mm(low, high)
    confined = below == 0.0 and above == 0.0
    # the band a section carries: the fabric's area over its girth (its helical cut edges stagger by a
    # pitch, so its nodes span more height than it covers at any one angle)
    area = model.reference_nodal_area.sum() * (model.mesh.columns / model.mesh.sector_columns if model.sector else 1)
    band_mm = float(area / fabric.zone.initial_perimeter_mm)
    if kind == "axisymmetric":
        # the r-z section costs little: elements along the band as fine as through the depth
        depth = leg.surface.equivalent_radius_mm - bone.radius_mm
        size = min(grid.axial_size_mm, depth / sum(grid.radial))
        # loaded over the band it covers, centred on the fabric; the tissue reaches as far past the fabric's span
        centre = 0.5 * (low + high)
        margin = 0.0 if confined else 0.5 * (high - low - band_mm)  # confined: the section is the band
        mesh = AxisymmetricTissueMesh(bone.radius_mm, leg.surface.equivalent_radius_mm, leg.layer_depths_mm(),
                                      grid.radial, axial_heights_mm(centre - 0.5 * band_mm, centre + 0.5 * band_mm, size,
                                                                    below + margin, above + margin))
        mesh.load_span_mm = (centre - 0.5 * band_mm, centre + 0.5 * band_mm)
        body = AxisymmetricTissueBody(mesh, leg.layer_laws(), held_ends=confined)
    elif kind == "plane-strain":
        mesh = TissueMesh(*common, plane=(0.5 * (low + high), band_mm))
    else:
        mesh = TissueMesh(*common, heights_mm=axial_heights_mm(low, high, grid.axial_size_mm, below, above))
    held = []
    for k, other in enumerate(leg.bones[1:], start=2):
        inside = np.flatnonzero(np.hypot(*(mesh.nodes_mm[:, :2] - other.centre_mm).T) <= other.radius_mm)
        if not len(inside):
            raise InputError(f"bone {k} (radius {other.radius_mm:g} mm) holds no node of the tissue mesh: refine the "
                             f"tissue grid (around, radial) or enlarge the bone")
        held.append(inside)
    if kind != "axisymmetric":
        body = TissueBody(mesh, leg.layer_laws(), np.concatenate(held) if held else (), held_ends=confined)
    report = {"kind": kind, "reason": why, **mesh.counts(), "dofs": body.n_dofs,
              "law": "neo-Hookean, Q1/P0 mean dilatation (u-p-theta condensed)",
              "bones": len(leg.bones), "held_bone_nodes": int(sum(len(h) for h in held))}
    if kind != "3d":
        report["band_mm"] = band_mm
    if mesh.plane_strain:
        report["beyond_band"] = "none: plane strain (F_zz = 1) holds the tissue from flowing along the leg"
    else:
        report["tissue_span_mm"] = [low - below, high + above]
        report["beyond_band_mm"] = [below, above]
        asked = (f"{leg.tissue_beyond_mm:g} mm past each end, as asked" if leg.tissue_beyond_mm is not None else
                 f"the default {BEYOND_BAND_LENGTHS:g} fabric lengths ({BEYOND_BAND_LENGTHS * (high - low):.4g} mm) past "
                 f"each end")
        report["reach"] = f"{below:.4g} mm below, {above:.4g} mm above the fabric: {asked}" + (
            f", cut short ({reach_why})" if reach_why else "")
        report["ends"] = ("held axially (the tissue spans the fabric only)" if confined else
                          "traction-free") + (f" ({reach_why})" if reach_why else "")
    return body, report


def soft_system(model, body, contact, scale=1.0, pattern=None, phases=None, items=()):
    """The System of the fabric `model` on the tissue `body` (a TissueBody, its moduli times `scale`) through
    the skin contact `contact` (a SkinContact), with more fabric items `items` (a scene's); pattern: the
    contact's ContactPattern, kept across steps."""
    pattern = pattern or ContactPattern(model.n_dofs + body.n_dofs)
    return System(model, [*fabric_items(model), *items, TissueItem(body, scale), SkinContactItem(contact, pattern)],
                  tissue=body, phases=phases)


def solve_soft(path, leg):
    """The fabric of `path` on the soft leg `leg`: a SoftLegResult (see the module doc)."""
    with one_blas_thread():
        return _solve_soft(path, leg)


def _solve_soft(path, leg):
    t_start = time.perf_counter()
    m, opt = path.model, path.options
    body, tissue_report = build_tissue(leg, path.fabric, m)
    if tissue_report["kind"] == "axisymmetric":
        return _solve_axisymmetric(path, leg, body, tissue_report, t_start)
    if m.sector:
        raise InputError("a soft leg that is not axisymmetric needs the whole tube (model='full' or 'auto'), not a sector")
    # the fabric on the skin held rigid (a sector seeds its whole tube where the surface allows): the soft
    # solve starts at its equilibrium for an infinitely stiff tissue (the tissue's smooth skin is within
    # O(h^4) of that surface)
    rigid = path.advance(leg.surface)
    u = np.zeros((body.mesh.n_nodes, 3))
    if not rigid.contact:
        result = build_result(m, leg, rigid.positions_mm, None, None, path.extrapolate, dict(rigid.report),
                              normal_force_n=np.zeros(len(m.X)), area_mm2=rigid.nodal_area_mm2, result_type=SoftLegResult)
        return result.with_tissue(body, u, rigid, {**tissue_report, "steps": 0})
    _, q, multipliers = path.state
    strain_hint = path.reference(rigid.leg, path.extrapolate)[1]
    contact = SkinContact(SkinSurface(body.mesh.skin_rings, body.mesh.plane_strain), multipliers.copy(),
                          contact_penalties(m, opt, strain_hint), path.offset, contact_smoothing_n(opt, multipliers))
    n_fabric = m.n_dofs
    # indentation estimate: the rigid pressure over the softest tissue's modulus, times the tissue's depth
    softest_mpa = min(law.E_mpa for law in leg.layer_laws())
    estimate_mm = mpa_from_kpa(rigid.mean_pressure_kpa) / softest_mpa * float(np.mean(body.mesh.tissue_depth_mm))
    start = float(np.clip(estimate_mm / START_INDENTATION_MM, 1.0, STIFF_START))
    # one block: the contact penalty couples the fabric's radial and circumferential unknowns to the
    # tissue's strongly (split into the fabric's blocks and the tissue's, PCG needs tens of iterations)
    linear = BlockSolver([np.arange(n_fabric + body.n_dofs)], jacobi_dominance=None)
    linear.phases = path.linear.phases
    phases0, wall0, cpu0 = linear.phases.snapshot(), time.perf_counter(), time.process_time()
    radius = rigid.leg.equivalent_radius_mm

    def step_limit(state, du):
        return path.step_limit(state[0], du[:n_fabric])

    pattern = ContactPattern(n_fabric + body.n_dofs)
    stiffness = TissueStiffness(start)
    newton_its = al_updates = 0
    history, state, reason = [], (q, u), ""

    def solve_at(s_try):
        nonlocal state, reason, newton_its, al_updates
        multipliers_before = contact.multiplier_n.copy()
        system = soft_system(m, body, contact, stiffness.at(s_try), pattern, linear.phases, path.scene_items)
        found = converge(system, state, linear=linear, rtol=max(opt.rtol, SOFT_RTOL), gap_rtol=opt.gap_rtol,
                         radius_mm=radius, max_newton=opt.max_newton, max_updates=opt.max_al_updates,
                         step_limit=step_limit, max_stalled=MAX_STALLED, constraint="skin contact")
        newton_its, al_updates = newton_its + found.newton_iterations, al_updates + found.multiplier_updates
        history.extend(found.residual_histories)
        reason = found.reason
        if found.converged:
            state = found.state
        else:
            linear.forget()
            contact.multiplier_n = multipliers_before
        return found.converged, found.newton_iterations

    def give_up(s_try, cuts):
        raise ConvergenceError(
            f"soft-leg solve did not converge at tissue stiffness {stiffness.at(s_try):.3g} x its own (E "
            f"{leg.tissue.E_kpa:g} kPa) after {cuts - 1} step cuts: {reason}")

    control = StepControl(FIRST_STEP, max_step=math.inf, max_cuts=opt.max_load_cuts, grow_after_cut=False,
                          cut_taken_step=True)
    progress.stage(f"{n_fabric + body.n_dofs} DOFs with the tissue, its stiffness from {start:.3g} x its own")
    steps, cuts = follow(solve_at, control, first=0.0 if start > 1.0 else 1.0, give_up=give_up)
    q, u = state
    x = m.positions(q)
    y = body.mesh.nodes_mm + u
    g = contact.gaps_mm(x, y)
    t = contact.normal_force_n(x, y)
    rho = np.hypot(x[:, 0], x[:, 1])
    area = m.current_nodal_area(x) * np.maximum(rho - g - path.offset, 0.0) / rho  # onto the deformed skin
    report = dict(rigid.report)
    report.update(
        reference={"applies": False, "note": "on a soft leg the hoop balance p = N / r holds on the deformed skin, "
                                             "whose radius is part of the solution"},
        n_dofs=n_fabric + body.n_dofs, fabric_dofs=n_fabric,
        wall_time_s=time.perf_counter() - t_start,
        penetration_mm=contact.penetration_mm(x, y), gap_error_mm=contact.gap_error_mm(x, y),
        gap_tolerance_mm=opt.gap_rtol * radius,
    )
    report["tissue"] = {**tissue_report, "homotopy": stiffness.describe(), "rtol": max(opt.rtol, SOFT_RTOL),
                        "steps": steps, "step_cuts": cuts, "newton_iterations": newton_its, "al_updates": al_updates,
                        "preconditioner_setups": linear.preconditioner_setups, "krylov_iterations": linear.krylov_iterations,
                        "full_factorisations": linear.full_factorisations, "residual_history": history,
                        "rigid_newton_iterations": rigid.report.get("newton_iterations", 0)}
    report["newton_iterations"] = rigid.report.get("newton_iterations", 0) + newton_its
    report["phases"] = linear.phases.report_since(phases0, time.perf_counter() - wall0, time.process_time() - cpu0)
    result = build_result(m, leg, x, None, None, path.extrapolate, report, normal_force_n=t, area_mm2=area,
                          result_type=SoftLegResult)
    return result.with_tissue(body, u, rigid, report["tissue"])


#: the axisymmetric fixed point is converged when the skin radius changes by less than this fraction of it
AXISYMMETRIC_RTOL = 1e-9
AXISYMMETRIC_ITERATIONS = 30


def _solve_axisymmetric(path, leg, body, tissue_report, t_start):
    """The axisymmetric soft leg: the fabric (its sector, along `path`) on a rigid cylinder of the pressed
    skin's radius r', the tissue's r-z section under the fabric's total normal force spread evenly over the
    band it covers (its area over its girth, a radial line load), r' the skin's mean radius under the fabric, and the fixed point
    r' = R(F(r')) found by secant steps; a SoftLegResult. r' is the skin's mean radius under the central band
    (where the pressure is read); the fabric's ends, over less indented skin, are taken at it too."""
    mesh = body.mesh
    r0 = leg.surface.equivalent_radius_mm
    skin = mesh.skin_nodes
    low, high = mesh.load_span_mm
    centre, half_band = 0.5 * (low + high), 0.5 * min(BAND_LENGTH_MM, high - low)
    # the fabric's radius: the skin's mean under the band the pressure is read on (its centre presses the
    # tissue in further than its ends)
    weights = mesh.skin_weights_mm(centre - half_band, centre + half_band)
    if not weights.any():
        weights = mesh.skin_weights_mm(low, high)
    rigid = path.advance(leg.surface)
    state = {"u": np.zeros((mesh.n_nodes, 3))}

    def pressed_radius(res, radius_mm):
        """The skin's mean radius (mm) under the band of the fabric of `res` (its normal force on the tissue)."""
        force_n = mpa_from_kpa(float(np.sum(res.contact_pressure_kpa * res.nodal_area_mm2)))  # kPa mm^2 -> N
        state["u"] = body.under_band_load(force_n / (high - low), low, high, state["u"])
        return r0 + float(weights @ state["u"][skin, 0] / weights.sum())

    iterates, res, radius = [], rigid, r0
    for iteration in range(AXISYMMETRIC_ITERATIONS):
        if iteration:
            res = path.advance(Cylinder(2 * math.pi * radius))
        if not res.contact:
            break
        miss = pressed_radius(res, radius) - radius
        iterates.append((radius, miss))
        if abs(miss) <= AXISYMMETRIC_RTOL * r0:
            break
        if len(iterates) >= 2:  # secant on F(r) = R(p(r)) - r
            (ra, fa), (rb, fb) = iterates[-2:]
            radius = rb - fb * (rb - ra) / (fb - fa)
        else:
            radius += miss
    else:
        raise ConvergenceError(f"axisymmetric soft leg: the skin radius did not settle in {AXISYMMETRIC_ITERATIONS} "
                               f"iterations (last change {iterates[-1][1]:.3g} mm)")
    result = SoftLegResult(**{f.name: getattr(res, f.name) for f in fields(Result)})
    result.leg = leg
    result.report = dict(res.report)
    result.report["wall_time_s"] = time.perf_counter() - t_start
    result.report["n_dofs"] = res.report["n_dofs"] + body.n_dofs
    # what one radius for the fabric leaves out: the skin's radius varies under the band, and with it the
    # local hoop balance N(r) / r
    under = np.abs(mesh.nodes_mm[skin, 2] - centre) <= half_band + 1e-9
    r_band = r0 + state["u"][skin[under], 0]
    hoop = [uniform_state(path.fabric, 2 * math.pi * r).pressure_kpa for r in (r_band.min(), r_band.max())]
    tissue_report = {**tissue_report, "iterations": len(iterates), "steps": len(iterates), "newton_iterations": 0,
                     "skin_radius_mm": radius,
                     "band_skin_radius_mm": [float(r_band.min()), float(r_band.max())],
                     "band_local_hoop_balance_kpa": [float(min(hoop)), float(max(hoop))],
                     "fixed_point": [{"skin_radius_mm": r, "change_mm": f} for r, f in iterates],
                     "note": ("laplace is the hoop balance on the pressed skin's mean radius under the band; the skin's "
                              "radius under the band spans band_skin_radius_mm, over which the hoop balance N(r) / r "
                              "alone spans band_local_hoop_balance_kpa (the fabric is solved at one radius)")}
    return result.with_tissue(body, state["u"], rigid, tissue_report)
