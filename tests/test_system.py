"""The System of items, the load paths and the one step controller: public behaviour."""

import math

import numpy as np
import pytest

import compfem as cf
from compfem.contact import RigidContact
from compfem.loadpath import InternalPressure, LegScaling, TissueStiffness
from compfem.loads import TubePressure
from compfem.solvers.continuation import StepControl, follow
from compfem.contact import default_penalty
from compfem.system import System
from conftest import EXAMPLES, user_file

SMALL = cf.Zone(40.0, 1.0, length_mm=12.0, name="small")


def pressed_state(model, leg, rng):
    q = model.Q.copy()
    q[:, 0] *= leg.radius_mm / q[:, 0].min()
    return model.expand(q, 0.02 * rng.standard_normal(model.n_dofs))


def test_items_add_up_to_the_system(rng):
    """The residual and potential of fabric + contact + pressure are the sums of each item's alone."""
    model = cf.Model(cf.Fabric(SMALL), pin_translation=True)
    leg = cf.Cylinder(56.0)
    q = pressed_state(model, leg, rng)
    lam = np.full(len(model.X), 0.01)
    contact = RigidContact(leg, lam, default_penalty(model, 0.4), 0.0, 1e-3)
    pressure = TubePressure(model, 2e-4)
    R_all, K_all, _, E_all = System.of_fabric(model, [contact, pressure]).evaluate(q)
    R_f, K_f, _, E_f = System.of_fabric(model).evaluate(q)
    R_c, K_c, _, E_c = System.of_fabric(model, [contact]).evaluate(q)
    R_p, K_p, _, E_p = System.of_fabric(model, [pressure]).evaluate(q)
    assert np.allclose(R_all, R_c + R_p - R_f, rtol=0, atol=1e-12 * np.abs(R_all).max())
    assert E_all == pytest.approx(E_c + E_p - E_f, rel=1e-12)
    assert abs(K_all - (K_c + K_p - K_f)).max() <= 1e-12 * abs(K_all).max()


def test_the_reference_force_is_the_contacts_and_loads(rng):
    """Newton measures |R| against the external forces: the contact's pulled-back force, with a pressure's."""
    model = cf.Model(cf.Fabric(SMALL))
    leg = cf.Cylinder(56.0)
    q = pressed_state(model, leg, rng)
    contact = RigidContact(leg, np.full(len(model.X), 0.02), default_penalty(model, 0.4))
    _, _, reference, _ = System.of_fabric(model, [contact]).evaluate(q)
    x = model.positions(q)
    forces = contact.potential(x, tangent=False)[1]
    T = cf.System.of_fabric(model).state(q).jacobian
    expected = np.linalg.norm(model.scatter_free(np.einsum("nij,ni->nj", T, forces)))
    assert reference == pytest.approx(expected, rel=1e-14)
    assert System.of_fabric(model).evaluate(q)[2] == 1e-300  # no external force: the floor


def test_an_item_that_cannot_be_evaluated_refuses_the_state(rng):
    class Folds(cf.Item):
        def assemble(self, state, out):
            from compfem.errors import InvalidTrial

            raise InvalidTrial("folded")

    model = cf.Model(cf.Fabric(SMALL))
    R, K, scale, energy = System.of_fabric(model, [Folds()]).evaluate(model.Q)
    assert np.isnan(R).all() and K is None and energy == math.inf


def test_an_item_on_a_tissue_needs_a_soft_leg():
    from compfem.tissue import TissueItem

    with pytest.raises(cf.InputError, match="soft leg"):
        System.of_fabric(cf.Model(cf.Fabric(SMALL)), [TissueItem(body=None)])


def test_the_explicit_forces_are_minus_the_static_residual_on_the_free_unknowns(rng):
    """System.cartesian_forces (what the explicit slide steps) pulled back is the static residual."""
    model = cf.Model(cf.Fabric(SMALL), free_z=True)
    leg = cf.Cylinder(56.0)
    q = pressed_state(model, leg, rng)
    contact = RigidContact(leg, np.zeros(len(model.X)), default_penalty(model, 0.4))
    system = System.of_fabric(model, [contact])
    R = system.evaluate(q, tangent=False)[0]
    f, _ = system.cartesian_forces(model.positions(q))
    T = system.state(q).jacobian
    assert np.allclose(model.scatter_free(np.einsum("nij,ni->nj", T, f)), R, rtol=0, atol=1e-9 * np.abs(R).max())


def test_load_paths_say_what_the_items_see():
    path = LegScaling(cf.Cylinder(200.0), 30.0, 40.0)
    assert path.at(0.5).radius_mm == pytest.approx(35.0) and path.radius_mm(1.0) == 40.0
    assert "perimeter" in path.describe()
    assert TissueStiffness(100.0).at(0.0) == 100.0 and TissueStiffness(100.0).at(1.0) == 1.0
    assert InternalPressure(2.0).at(0.25) == 0.5


class Scripted:
    """solve(s) that fails where told, recording the s it was asked for."""

    def __init__(self, fails=(), iterations=3):
        self.fails, self.iterations, self.asked = list(fails), iterations, []

    def __call__(self, s):
        self.asked.append(round(s, 12))
        if self.fails and self.fails[0] == round(s, 12):
            self.fails.pop(0)
            return False, 30
        return True, self.iterations


def give_up(s, cuts):
    raise cf.ConvergenceError(f"gave up at {s:g} after {cuts} cuts")


def test_the_step_controller_doubles_easy_steps_and_halves_failed_ones():
    solve = Scripted()
    steps, cuts = follow(solve, StepControl(0.25, max_step=0.5), give_up=give_up)
    assert solve.asked == [0.25, 0.75, 1.0] and (steps, cuts) == (3, 0)  # doubled, capped at max_step

    solve = Scripted(fails=[0.75])
    steps, cuts = follow(solve, StepControl(0.25, max_step=0.5), give_up=give_up)
    assert solve.asked == [0.25, 0.75, 0.5, 1.0] and cuts == 1 and steps == 3


def test_the_step_controller_cuts_the_step_taken_and_stops_growing_after_a_cut():
    solve = Scripted(fails=[1.0])
    steps, cuts = follow(solve, StepControl(1.0, max_step=math.inf, grow_after_cut=False, cut_taken_step=True),
                         first=0.0, give_up=give_up)
    assert solve.asked == [0.0, 1.0, 0.5, 1.0] and (steps, cuts) == (3, 1)


def test_the_step_controller_gives_up_and_starts_over():
    with pytest.raises(cf.ConvergenceError, match="after 3 cuts"):
        follow(Scripted(fails=[1.0, 0.5, 0.25]), StepControl(1.0, max_cuts=2), give_up=give_up)
    with pytest.raises(cf.ConvergenceError, match="gave up at 0"):  # a first solve that must converge
        follow(Scripted(fails=[0.0]), StepControl(1.0), first=0.0, give_up=give_up)
    restarts = []
    solve = Scripted(fails=[1.0])
    steps, cuts = follow(solve, StepControl(1.0), give_up=give_up,
                         on_failure=lambda s: restarts.append(s) or len(restarts) == 1)
    assert restarts == [1.0] and cuts == 0 and solve.asked == [1.0, 1.0]
    solve = Scripted()
    follow(solve, StepControl(0.1, easy_iterations=-1), give_up=give_up, stop=lambda s: s >= 0.3)
    assert solve.asked == [0.1, 0.2, 0.3]


def test_a_scene_item_travels_with_the_result_and_reruns(tmp_path):
    """An [[item]] of a scene is in the result's scene tables: result.json re-runs with it."""
    example = user_file("09_parts_of_your_own.py")  # defines and registers the elastic-foundation kind
    fabric, leg = cf.Fabric(cf.Zone(60.0, 1.0, length_mm=20.0, name="small")), cf.Cylinder(70.0)
    res = cf.solve(fabric, leg, items=[example.ElasticFoundation(0.2)])
    tables = res.inputs()
    assert tables["item"] == [{"kind": "elastic-foundation", "stiffness_kpa_per_mm": 0.2}]
    res.export(tmp_path / "out")
    again = cf.solve(cf.Scene.read(tmp_path / "out" / "result.json"))
    assert again.mean_pressure_kpa == pytest.approx(res.mean_pressure_kpa, rel=1e-12)
    assert again.mean_pressure_kpa > cf.solve(fabric, leg).mean_pressure_kpa  # the springs add pressure


def test_items_in_a_sweep_and_the_reference_that_leaves_them_out(tmp_path):
    """A sweep takes the scene's items; the hoop balance no longer vouches for the band mean, and says why."""
    example = user_file("09_parts_of_your_own.py")
    fabric = cf.Fabric(cf.Zone(60.0, 1.0, length_mm=20.0, name="small"))
    swept = cf.sweep(fabric, [70.0, 75.0], items=[example.ElasticFoundation(0.2)], progress=False)
    bare = cf.sweep(fabric, [70.0, 75.0], progress=False)
    assert all(a["mean_pressure_kpa"] > b["mean_pressure_kpa"] for a, b in zip(swept.rows, bare.rows))
    res = cf.solve(fabric, cf.Cylinder(70.0), items=[example.ElasticFoundation(0.2)])
    summary = res.summary()
    assert summary["laplace_reference_applies"] is False and "elastic-foundation" in summary["laplace_reference_note"]
    with pytest.raises(cf.InputError, match="items must be a list"):
        cf.solve(fabric, cf.Cylinder(70.0), items=example.ElasticFoundation(0.2))


def test_the_command_line_imports_the_users_own_parts(tmp_path, capsys):
    """compfem --import FILE.py registers a user's leg and item kinds before the scene is read."""
    from compfem.cli import main

    scene = tmp_path / "sprung.toml"
    scene.write_text('[zone]\npreset = "ankle"\n[leg]\nperimeter_mm = 230\n'
                     '[[item]]\nkind = "elastic-foundation"\nstiffness_kpa_per_mm = 0.1\n')
    assert main(["--import", str(EXAMPLES / "09_parts_of_your_own.py"), "solve", str(scene), "--json"]) == 0
    assert '"laplace_reference_applies": false' in capsys.readouterr().out
    assert main(["--import", str(tmp_path / "nowhere.py"), "solve", str(scene)]) == 2
    assert "no such file" in capsys.readouterr().err
    (tmp_path / "broken.py").write_text("raise RuntimeError('my bug')\n")
    assert main(["--import", str(tmp_path / "broken.py"), "solve", str(scene)]) == 2
    assert "RuntimeError: my bug" in capsys.readouterr().err
