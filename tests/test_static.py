"""Static equilibrium on a rigid cylinder: exact hoop balance, the paper's cases, edge cases."""

import numpy as np
import pytest

import compfem as cf
from compfem.observables import render_text
from compfem.paper import PAPER_FE_KPA, run_paper_cases


@pytest.mark.parametrize(
    "zone, perimeters",
    [("ankle", (175.0, 240.0)), ("calf", (250.0, 400.0))],
)
def test_hoop_balance_linear_yarn_and_hencky_shell(zone, perimeters):
    """Linear yarn F = k eps plus the Hencky shell: p r = Cd k eps + K ln(lam)/lam, exactly."""
    fabric = cf.Fabric.paper(zone, yarn=cf.YarnCurve.linear(0.08, max_strain=2.0))
    model = cf.Model(fabric)
    for C in perimeters:
        res = cf.solve(fabric, cf.Cylinder(C), model=model)
        lam = C / fabric.zone.initial_perimeter_mm
        r = C / (2 * np.pi)
        K = fabric.shell.plane_stress_modulus
        closed_form_kpa = 1e3 * (fabric.zone.course_density_per_mm * 0.08 * (lam - 1) + K * np.log(lam) / lam) / r
        assert res.converged and res.contact
        assert res.mean_pressure_kpa == pytest.approx(closed_form_kpa, rel=5e-3)
        assert res.laplace_pressure_kpa == pytest.approx(closed_form_kpa, rel=1e-12)


@pytest.mark.parametrize("zone, perimeters", [("ankle", (200.0, 260.0)), ("calf", (250.0, 300.0))])
def test_hoop_balance_shell_alone_nu_03(zone, perimeters):
    """Shell alone: p r = K ln(lam) / lam, K = t E / (1 - nu^2)."""
    fabric = cf.Fabric.paper(zone, shell=cf.Hencky(0.02, 0.3), yarn=None)
    model = cf.Model(fabric)
    for C in perimeters:
        res = cf.solve(fabric, cf.Cylinder(C), model=model)
        lam = C / fabric.zone.initial_perimeter_mm
        closed_form_kpa = 1e3 * fabric.shell.plane_stress_modulus * np.log(lam) / lam / (C / (2 * np.pi))
        assert res.mean_pressure_kpa == pytest.approx(closed_form_kpa, rel=5e-3)


@pytest.fixture(scope="module")
def paper_rows():
    return run_paper_cases()


def test_paper_calibration_points_within_one_percent(paper_rows):
    for row in paper_rows:
        if row["role"] == "calibration":
            assert abs(row["diff_vs_paper_fe_pct"]) < 1.0, row


def test_paper_held_out_points_within_five_percent(paper_rows):
    held_out = [r for r in paper_rows if r["role"] == "held-out"]
    assert len(held_out) == 2
    for row in held_out:
        assert abs(row["diff_vs_paper_fe_pct"]) < 5.0, row


def test_paper_gradient_ankle_above_calf_and_rising(paper_rows):
    p = {(r["zone"], r["level"]): r["ours_kpa"] for r in paper_rows}
    for level in ("minimal", "average", "maximal"):
        assert p["ankle", level] > p["calf", level]
    for zone in PAPER_FE_KPA:
        assert p[zone, "minimal"] < p[zone, "average"] < p[zone, "maximal"]


def test_leg_inside_relaxed_tube_has_no_contact():
    res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(140.0))
    assert not res.contact
    assert res.mean_pressure_kpa == 0.0 and res.report["preconditioner_setups"] == 0


def test_beyond_yarn_data_is_an_error_and_extrapolation_is_flagged():
    fabric = cf.Fabric.paper("ankle")
    with pytest.raises(cf.YarnStrainOutOfRange, match="data range"):
        cf.solve(fabric, cf.Cylinder(320.0))
    res = cf.solve(fabric, cf.Cylinder(320.0), extrapolate="linear")
    assert res.extrapolated and res.summary()["extrapolated"] is True
    assert res.yarn_strain.max() > fabric.yarn.max_strain
    # the extended curve is the last data point continued with the end slope, and the balance uses it
    assert res.mean_pressure_kpa == pytest.approx(res.laplace_pressure_kpa, rel=1e-3)
    inside = cf.solve(fabric, cf.Cylinder(230.0))
    assert not inside.extrapolated and inside.summary()["extrapolated"] is False


def test_non_convergence_raises_instead_of_returning():
    with pytest.raises(cf.ConvergenceError, match="did not converge"):
        cf.solve(cf.Fabric.paper("calf"), cf.Cylinder(370.0), max_newton=1, max_load_cuts=0)


def test_free_axial_direction_matches_uniaxial_hoop_balance():
    """With the axial DOFs free the tube shortens (lambda_z from the shell's own axial balance)."""
    fabric = cf.Fabric.paper("ankle")
    res = cf.solve(fabric, cf.Cylinder(230.0), free_z=True)
    ref = cf.uniform_state(fabric, 230.0, free_z=True)
    assert ref.axial_stretch < 1.0
    assert res.mean_pressure_kpa == pytest.approx(ref.pressure_kpa, rel=5e-3)
    assert np.mean(res.element_fields["axial_stretch"]) == pytest.approx(ref.axial_stretch, rel=5e-3)
    assert "axial translation" in res.report["constraints"]


def test_block_solver_with_amg_blocks_solves_the_tangent(monkeypatch):
    """Blocks above direct_limit get a smoothed-aggregation V-cycle instead of SuperLU, a diagonally
    dominant block its diagonal; PCG still reaches the asked residual on a contact tangent."""
    import scipy.sparse.linalg as spla

    from compfem.contact import RigidContact
    from compfem.solvers.linear import BlockSolver
    from compfem.solvers.options import SolverOptions
    from compfem.contact import default_penalty
    from compfem.system import System

    fabric = cf.Fabric(cf.Zone(40.0, 1.0, length_mm=20.0, name="small"))
    model = cf.Model(fabric)
    leg = cf.Cylinder(56.0)
    q = model.Q.copy()
    q[:, 0] *= leg.radius_mm / q[:, 0].min()
    lam = 1e-3 * cf.uniform_state(fabric, 56.0).pressure_kpa * model.reference_nodal_area
    penalty = SolverOptions().penalty_factor * default_penalty(model, 0.4)  # as the solver sets it
    R, K, _, _ = System.of_fabric(model, [RigidContact(leg, lam, penalty)]).evaluate(q)
    exact = spla.spsolve(K.tocsc(), R)
    from compfem.solvers import linear

    monkeypatch.setattr(linear, "RADIAL_DIRECT_LIMIT", 100)  # a radial block this large is not factorised
    for options, kinds in (({"direct_limit": 100, "jacobi_dominance": None}, ["amg", "amg"]),
                           ({"jacobi_dominance": None}, ["amg", "superlu"]),
                           ({}, ["jacobi", "superlu"])):  # the penalty-dominated radial block: its diagonal
        solver = BlockSolver.for_model(model, max_krylov=200, **options)
        x = solver.solve(K, R, rtol=1e-10)
        assert solver.block_solvers == kinds
        assert solver.full_factorisations == 0 and solver.krylov_iterations > 0
        assert np.linalg.norm(K @ x - R) <= 1e-9 * np.linalg.norm(R)
        assert np.allclose(x, exact, rtol=1e-6, atol=1e-9 * np.abs(x).max())


def test_refined_whole_tube_is_seeded_by_its_sector_or_else_by_the_coarser_tube(monkeypatch):
    """On a cylinder refine 2 starts from its own sector and lands on the sector's equilibrium; on an
    ellipse (no sector) it starts from the refine-1 tube (grid sequencing) and lands where it lands
    from rest."""
    fabric = cf.Fabric(cf.Zone(40.0, 1.0, length_mm=12.0, name="small"), refine=2)
    leg = cf.Cylinder(50.0)
    full = cf.solve(fabric, leg, model="full")
    assert full.report["seed"] == "sector"
    sector = cf.solve(fabric, leg)
    assert sector.report["model"]["kind"] == "sector"
    assert full.mean_pressure_kpa == pytest.approx(sector.mean_pressure_kpa, rel=2e-3)
    ellipse = cf.EllipticCylinder(50.0, 1.2)
    sequenced = cf.solve(fabric, ellipse)
    assert sequenced.converged and sequenced.report["seed"] == "whole tube at refine 1 (rest)"
    from compfem.solvers.static import EquilibriumPath

    monkeypatch.setattr(EquilibriumPath, "_seed", lambda self, leg: None)
    from_rest = cf.solve(fabric, ellipse)
    assert from_rest.report["seed"] == "rest"
    assert sequenced.mean_pressure_kpa == pytest.approx(from_rest.mean_pressure_kpa, rel=1e-6)


@pytest.mark.parametrize("axial_stretch", [0.9, 1.15])
@pytest.mark.parametrize("model", ["auto", "full"])
def test_prescribed_axial_stretch_gives_its_biaxial_hoop_balance(axial_stretch, model):
    """The tube held at a stretch lambda_z of its knitted length: p r = Cd F / lambda_z + N_shell(lambda, lambda_z),
    on the sector and on the whole tube."""
    fabric = cf.Fabric(cf.Zone(60.0, 1.0, length_mm=40.0, helices=0), yarn=cf.YarnCurve.linear(0.05, max_strain=2.0))
    res = cf.solve(fabric, cf.Cylinder(80.0), axial_stretch=axial_stretch, model=model)
    ref = cf.uniform_state(fabric, 80.0, axial_stretch=axial_stretch)
    assert ref.axial_stretch == axial_stretch and ref.pressure_kpa != cf.uniform_state(fabric, 80.0).pressure_kpa
    assert res.laplace_pressure_kpa == pytest.approx(ref.pressure_kpa, rel=1e-12)
    assert res.mean_pressure_kpa == pytest.approx(ref.pressure_kpa, rel=2e-3)
    assert np.mean(res.element_fields["axial_stretch"]) == pytest.approx(axial_stretch, rel=1e-9)
    with pytest.raises(cf.InputError, match="free_z"):
        cf.solve(fabric, cf.Cylinder(80.0), axial_stretch=axial_stretch, free_z=True)


def test_the_threaded_csr_product_is_scipys_at_every_thread_count_and_the_phases_add_up(rng):
    """The compiled CSR product (large tangents, the caller's threads) equals scipy's to round-off (a row's
    sum reordered into vectorised partial sums: within k eps sum_j |a_ij x_j| for k entries in the row) and
    is the same bit for bit at every thread count (a row is summed by one thread); a solve's phases are
    non-negative and add up to no more than its wall time."""
    import scipy.sparse as sp

    from compfem import kernels

    A = sp.random(3000, 3000, density=0.01, random_state=1, format="csr") + sp.eye(3000, format="csr")
    x = rng.standard_normal(3000)
    reference = A @ x
    round_off = np.diff(A.indptr) * np.finfo(float).eps * (abs(A) @ np.abs(x))
    for threads in (1, 2):
        out = np.empty(3000)
        kernels.csr_matvec(A.indptr, A.indices, A.data, x, out, threads)
        assert np.all(np.abs(out - reference) <= round_off)
        if threads == 1:
            one_thread = out.copy()
        else:
            assert np.array_equal(out, one_thread)
    res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0), model="full")
    phases = res.report["phases"]
    assert set(phases) == {"assembly", "preconditioner_setup", "preconditioner_apply", "matvec", "krylov_other", "other"}
    assert all(p["wall_s"] >= -1e-3 for p in phases.values()) and phases["assembly"]["wall_s"] > 0
    assert sum(p["wall_s"] for p in phases.values()) <= res.report["wall_time_s"]


def test_newton_gives_up_when_it_stalls_and_converges_otherwise():
    """On Pi = |x|^2 / 2 with each step capped at 2 % of the way, |R| falls 2 % an iteration: with max_stalled
    Newton gives up after that many iterations and says why; uncapped it converges in one."""
    import scipy.sparse as sp

    from compfem.solvers.linear import BlockSolver
    from compfem.solvers.newton import newton

    def evaluate(x, tangent=True):
        return x.copy(), sp.identity(len(x), format="csr") if tangent else None, 1.0, 0.5 * float(x @ x)

    x0 = np.ones(4)
    linear = BlockSolver([np.arange(4)], jacobi_dominance=None)
    x, info = newton(evaluate, lambda x, du: x + du, x0, tolerance=1e-10, linear=linear,
                     step_limit=lambda x, du: 0.02, max_stalled=6)
    assert not info.converged and "stalled" in info.reason and info.iterations == 6
    assert np.allclose(x, 0.98**6)
    _, info = newton(evaluate, lambda x, du: x + du, x0, tolerance=1e-10, linear=linear, max_stalled=6)
    assert info.converged and info.iterations == 1


def test_csr_pattern_cross_pairs_couple_only_across():
    """cross=(a, b) couples each a_e row to each b_e column and back, not a_e to a_e nor b_e to b_e; held (-1)
    entries are skipped; the result is the pattern of the dense blocks' sum."""
    import scipy.sparse as sp

    from compfem import kernels

    square = np.array([[0, 1], [2, -1]])
    a, b = np.array([[0], [3]]), np.array([[4, 5], [5, -1]])
    indptr, indices = kernels.csr_pattern(6, [square], cross=[(a, b)])
    got = sp.csr_matrix((np.ones(len(indices)), indices, indptr), shape=(6, 6)).toarray() > 0
    want = np.zeros((6, 6), bool)
    for block in square:
        free = block[block >= 0]
        want[np.ix_(free, free)] = True
    for ra, rb in zip(a, b):
        ra, rb = ra[ra >= 0], rb[rb >= 0]
        want[np.ix_(ra, rb)] = want[np.ix_(rb, ra)] = True
    assert np.array_equal(got, want)


@pytest.mark.parametrize("perimeter_mm", [148.01, 148.02])
def test_near_p0_solves_and_is_checked_against_the_inscribed_polygon(perimeter_mm):
    """A nearly unloaded tube (the ankle's P0 is 148 mm) converges (the residual at its round-off level), and
    its band mean is the discretised tube's exact balance (polygon_pressure_kpa), which the result names as its
    reference where it differs from the circle's by more than the FE tolerance (here by 26-52 %)."""
    from compfem.hoop import REFERENCE_RTOL, polygon_pressure_kpa

    fabric = cf.Fabric.paper("ankle")
    res = cf.solve(fabric, cf.Cylinder(perimeter_mm))
    polygon = polygon_pressure_kpa(fabric, perimeter_mm)
    assert res.converged and res.contact
    assert res.mean_pressure_kpa == pytest.approx(polygon, rel=REFERENCE_RTOL)
    assert abs(res.laplace_pressure_kpa / polygon - 1) > 0.25  # the circle's balance is no reference here
    s = res.summary()
    assert s["discrete_reference_pressure_kpa"] == pytest.approx(polygon, rel=1e-12)
    assert s["laplace_reference_applies"] is True and "inscribed 217-gon" in s["laplace_reference_note"]
    assert "inscribed polygon" in render_text(res, s)


def test_far_from_p0_the_circle_is_the_reference_and_nothing_is_said():
    from compfem.hoop import polygon_pressure_kpa

    fabric = cf.Fabric.paper("ankle")
    res = cf.solve(fabric, cf.Cylinder(230.0))
    s = res.summary()
    assert s["discrete_reference_pressure_kpa"] == pytest.approx(polygon_pressure_kpa(fabric, 230.0), rel=1e-12)
    assert "inscribed" not in s["laplace_reference_note"]
    assert res.mean_pressure_kpa == pytest.approx(res.laplace_pressure_kpa, rel=1e-3)


def test_far_past_the_yarn_data_is_warned_and_no_class_is_printed_without_saying_so(capsys):
    """C = 400 mm on the ankle stretches the yarn to 1.70, 1.56 x its data's end (1.092): the warning names both
    strains (stderr and JSON) and the line that prints the classes says EXTRAPOLATED."""
    from compfem.cli import main

    assert main(["solve", "--zone", "ankle", "--perimeter", "400", "--extrapolate", "linear", "--json"]) == 0
    out, err = capsys.readouterr()
    s = __import__("json").loads(out)
    assert s["extrapolated"] and s["max_yarn_strain"] > 1.1 * cf.Fabric.paper("ankle").yarn.max_strain
    assert any("EXTRAPOLATED" in w and "1.703" in w and "1.092" in w for w in s["warnings"])
    assert "EXTRAPOLATED" in err
    assert main(["solve", "--zone", "ankle", "--perimeter", "400", "--extrapolate", "linear"]) == 0
    lines = capsys.readouterr().out.splitlines()
    class_lines = [line for line in lines if "class" in line]
    assert class_lines and all("EXTRAPOLATED yarn (zone 'ankle' to strain 1.7, its data end at 1.09)" in line
                               for line in class_lines)
