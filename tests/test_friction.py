"""Regularised Coulomb friction: the law's derivatives (stick and slip), the frictional residual's tangent by
finite differences, the bound at convergence, the explicit pull (force mu N, energy balance, dissipation >= 0),
mu = 0 as frictionless, inputs."""

import warnings

import numpy as np
import pytest

import compfem as cf
from compfem import gallery
from compfem.contact import RigidContact
from compfem.errors import InputError
from compfem.friction import RigidFriction, coulomb_force, slip_law, viscous_friction
from compfem.model import Model
from compfem.plausibility import PlausibilityWarning
from compfem.solvers.explicit import slide
from compfem.system import System

SMALL = gallery.small_tube().zone
S0 = 0.01  # mm


def _slips():
    rng = np.random.default_rng(3)
    direction = rng.normal(size=(20, 2))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    size = np.r_[rng.uniform(0.1, 0.9, 10), rng.uniform(1.2, 5.0, 10)] * S0  # 10 sticking, 10 slipping
    return direction * size[:, None], rng.uniform(0.01, 0.1, 20)


def test_slip_law_derivatives_in_stick_and_slip():
    g, b = _slips()
    energy, force, K, stick = slip_law(g, b, S0)
    assert stick.sum() == 10
    h = 1e-7 * S0
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        ep, fp, _, _ = slip_law(g + e, b, S0)
        em, fm, _, _ = slip_law(g - e, b, S0)
        np.testing.assert_allclose(force[:, j], (ep - em) / (2 * h), rtol=1e-6, atol=1e-12)
        np.testing.assert_allclose(K[:, :, j], (fp - fm) / (2 * h), rtol=1e-6, atol=1e-7 * np.abs(K).max())
    size = np.linalg.norm(force, axis=1)
    np.testing.assert_allclose(size[~stick], b[~stick], rtol=1e-14)  # slip: |force| = the bound
    np.testing.assert_allclose(size[stick], b[stick] * np.linalg.norm(g[stick], axis=1) / S0, rtol=1e-14)
    assert np.all(size <= b * (1 + 1e-14))


def test_coulomb_tangent_couples_slip_to_the_normal_force():
    """The full Coulomb law (bound mu t_N): d force / d t_N by finite differences, in stick and slip."""
    g, t_n = _slips()
    mu, h = 0.4, 1e-7
    force, _, d_normal = coulomb_force(g, t_n, mu, S0)
    fp = coulomb_force(g, t_n + h, mu, S0)[0]
    fm = coulomb_force(g, t_n - h, mu, S0)[0]
    np.testing.assert_allclose(d_normal, (fp - fm) / (2 * h), rtol=1e-6, atol=1e-10)
    assert np.all(np.abs(d_normal) > 0)  # the non-symmetric coupling (a force on the slip from the gap)


def _frictional_system(shift_mm):
    """The small tube pressed on a cylinder, with friction anchored shift_mm (hoop, axial) away from each node."""
    fabric = cf.Fabric(SMALL)
    model = Model(fabric, sector_columns=None)
    res = cf.solve(fabric, cf.Cylinder(56.0), model=model)
    q = model.coordinates(res.positions_mm)
    leg = cf.Cylinder(56.0)
    contact = RigidContact(leg, res.contact_pressure_kpa * 1e-3 * res.nodal_area_mm2 + 1e-3,
                           np.full(len(q), 5.0))
    base = System.of_fabric(model)
    rng = np.random.default_rng(1)
    shift = shift_mm * rng.uniform(0.5, 1.0, (len(q), 2))
    friction = RigidFriction(contact, 0.4, S0, q[:, 1] - shift[:, 0] / q[:, 0], q[:, 2] - shift[:, 1], q[:, 0].copy())
    return model, q, base.with_items([contact]), base.with_items([contact, friction]), friction


@pytest.mark.parametrize("shift_mm, regime", [(0.3 * S0, "stick"), (5.0 * S0, "slip")])
def test_frictional_residual_tangent_by_finite_differences(shift_mm, regime):
    model, q, frictionless, frictional, friction = _frictional_system(shift_mm)
    counts = friction.state_counts(q)
    assert counts[regime] == len(q) and counts["stick" if regime == "slip" else "slip"] == 0
    R0, K0 = frictionless.evaluate(q)[:2]
    R1, K1 = frictional.evaluate(q)[:2]
    K = (K1 - K0).toarray()  # the friction's part of the tangent
    assert np.abs(R1 - R0).max() > 0
    h = 1e-7
    rng = np.random.default_rng(2)
    for j in rng.choice(model.n_dofs, 12, replace=False):
        du = np.zeros(model.n_dofs)
        du[j] = h
        qp, qm = model.expand(q, du), model.expand(q, -du)
        fd = ((frictional.evaluate(qp, tangent=False)[0] - frictionless.evaluate(qp, tangent=False)[0])
              - (frictional.evaluate(qm, tangent=False)[0] - frictionless.evaluate(qm, tangent=False)[0])) / (2 * h)
        np.testing.assert_allclose(K[:, j], fd, rtol=1e-5, atol=1e-6 * np.abs(K).max())


def test_return_mapping_moves_slipping_anchors_to_the_slip_distance():
    model, q, _, _, friction = _frictional_system(5.0 * S0)
    returned = friction.returned(q)
    g = returned.slip_mm_at(q)
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), S0, rtol=1e-12)  # every node slipped: |g| = s0 after
    # its direction kept: the force on the returned anchors is the one the slip gave
    np.testing.assert_allclose(returned.forces_n(q), friction.forces_n(q), rtol=1e-10, atol=1e-15)
    _, q_stick, _, _, sticking = _frictional_system(0.3 * S0)
    np.testing.assert_allclose(sticking.returned(q_stick).slip_mm_at(q_stick), sticking.slip_mm_at(q_stick), atol=1e-15)


def test_zero_friction_is_frictionless_exactly():
    model, q, frictionless, _, friction = _frictional_system(5.0 * S0)
    friction.mu = 0.0
    friction.update(None)
    with_zero = System.of_fabric(model).with_items([frictionless.loads[0], friction])
    R0, K0, ref0, Pi0 = frictionless.evaluate(q)
    R1, K1, ref1, Pi1 = with_zero.evaluate(q)
    assert np.array_equal(R0, R1) and (K0 != K1).nnz == 0 and ref0 == ref1 and Pi0 == Pi1
    fabric, leg = cf.Fabric(SMALL), cf.Cylinder(56.0)
    a, b = cf.solve(fabric, leg), cf.solve(fabric, leg, friction=0.0)
    assert np.array_equal(a.positions_mm, b.positions_mm)
    assert np.array_equal(a.contact_pressure_kpa, b.contact_pressure_kpa)
    assert "friction" not in b.report and b.friction_force_n is None


def test_static_friction_obeys_coulomb_at_convergence():
    """The whole small tube grown onto a cylinder with friction (its inlay's torque turns it, against the
    friction): the converged friction on every node is within Coulomb's cone on its converged normal force
    (the multiplier updates close the bound), and the slipping nodes are on it."""
    fabric, leg = cf.Fabric(SMALL), cf.Cylinder(56.0)
    res = cf.solve(fabric, leg, friction=0.5, model="full")
    f = res.report["friction"]
    assert f["mu"] == 0.5 and f["stick"] + f["slip"] > 0
    normal = res.contact_pressure_kpa * 1e-3 * res.nodal_area_mm2
    traction = np.linalg.norm(res.friction_force_n, axis=1)
    assert np.all(traction <= 0.5 * normal * (1 + 1e-3) + 1e-12)
    if f["slip"]:
        assert np.isclose(traction, 0.5 * normal, rtol=1e-3).sum() >= f["slip"]
    assert res.report["steps"] >= 10  # the path is resolved in steps of at most a tenth of the growth


@pytest.fixture(scope="module")
def frictional_slide():
    fabric = cf.Fabric(SMALL)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlausibilityWarning)
        return slide(fabric, cf.Cylinder(56.0), progress=False, leg_length_mm=26.0, cone_length_mm=8.0, friction=0.4)


def test_slide_pull_force_is_mu_times_the_normal_force(frictional_slide):
    """Once the whole band is on the cylinder the axial force to slide it is mu x its total normal force, less
    the regularisation's 1 - (v0 / v)^2 / 2 (v0 = 1 mm/s against 200 mm/s) and the hoop slip."""
    h = frictional_slide.history
    on = (h.pull_mm > 8.0 + frictional_slide.fabric.mesh.height_mm + 0.5) & (h.pull_mm < h.pull_mm.max() - 0.1)
    assert on.sum() >= 5
    ratio = h.pull_force_n[on] / (0.4 * h.normal_force_n[on])
    assert np.all(ratio <= 1.0) and np.all(ratio > 1.0 - 1e-3)


def test_slide_energy_balance_and_dissipation(frictional_slide):
    h = frictional_slide.history
    assert np.all(np.diff(h.friction_dissipation_nmm) >= 0) and h.friction_dissipation_nmm[-1] > 0
    end = int(np.flatnonzero(h.pull_mm >= h.pull_mm.max())[0])  # the pull's end (before any Uzawa update)
    for k in range(end // 2, end + 1):
        stored = h.internal_energy_nmm[k] + h.contact_energy_nmm[k] + h.kinetic_energy_nmm[k]
        spent = h.damping_dissipation_nmm[k] + h.friction_dissipation_nmm[k]
        assert stored + spent == pytest.approx(h.pull_work_nmm[k], rel=1e-2)
    r = frictional_slide.report["friction"]
    assert r["mu"] == 0.4 and r["dissipated_nmm"] > 0.5 * r["pull_work_nmm"]


def test_friction_inputs():
    fabric, leg = cf.Fabric(SMALL), cf.Cylinder(56.0)
    for bad in (-0.1, float("nan"), "0.3"):
        with pytest.raises(InputError, match="friction"):
            cf.solve(fabric, leg, friction=bad)
        with pytest.raises(InputError, match="friction"):
            slide(fabric, leg, friction=bad, progress=False)
    with pytest.warns(PlausibilityWarning, match="friction = 2"):
        res = cf.solve(fabric, leg, friction=2.0)
    assert any("friction = 2" in w for w in res.warnings)
    scene = cf.scene.build_scene({"zone": {"preset": "ankle"}, "leg": {"perimeter_mm": 230}, "solver": {"friction": 0.3}})
    assert scene.options["friction"] == 0.3
    with pytest.raises(InputError, match="friction"):
        cf.scene.build_scene({"zone": {"preset": "ankle"}, "leg": {"perimeter_mm": 230}, "solver": {"friction": -1}})


def test_cli_friction_out_of_range_is_one_line_exit_2(tmp_path, capsys):
    from compfem.cli import main

    scene = tmp_path / "scene.toml"
    scene.write_text('[zone]\npreset = "ankle"\n[leg]\nperimeter_mm = 230\n[solver]\nfriction = -0.2\n')
    assert main(["solve", str(scene), "--export", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert "friction" in err and ">= 0" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()
