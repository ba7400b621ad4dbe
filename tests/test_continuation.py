"""Arc-length continuation: a pressurised tube past its limit point, against the exact uniform state."""

import math

import numpy as np
import pytest
import scipy.sparse as sp

import compfem as cf
from compfem.inflation import _Inflation, inflate
from compfem.loads import TubePressure
from compfem.model import Model
from compfem.solvers.arclength import factor_with_inertia
from compfem.system import System

# ring courses, axial DOFs held: the inflated shell-only tube stays exactly uniform
RINGS = cf.Zone(60.0, 1.0, length_mm=12.0, helices=0)


@pytest.fixture(scope="module")
def shell_tube():
    return cf.Fabric(RINGS, yarn=None)


def test_inertia_from_the_symmetric_lu_counts_negative_eigenvalues(rng):
    A = rng.standard_normal((40, 40))
    A = A + A.T + np.diag(np.linspace(-6, 30, 40))
    _, neg = factor_with_inertia(sp.csr_matrix(A))
    assert neg == int(np.sum(np.linalg.eigvalsh(A) < 0))


def test_pressure_potential_gradient_hessian_and_volume(rng):
    model = Model(cf.Fabric(cf.Zone(60.0, 1.0, length_mm=12.0)), pin_translation=True)
    load = TubePressure(model)
    q = model.Q.copy()
    q[:, 0] *= 1.2  # yarns taut: away from the slack kink at zero strain
    q = model.expand(q, 0.02 * rng.standard_normal(model.n_dofs))
    V, dV, H = load.volume(q)
    # the exact volume of the rest polygon prism: n/2 R^2 sin(2 pi/n) x height covered by the edges
    mesh = model.mesh
    R0 = float(np.hypot(*model.X[:, :2].T).mean())
    height = mesh.element_rows * mesh.element_height_mm
    assert load.volume_mm3(model.Q) == pytest.approx(0.5 * mesh.columns * R0**2 * math.sin(2 * math.pi / mesh.columns) * height, rel=1e-12)
    v = rng.standard_normal(model.n_dofs)
    h = 1e-6
    Vp, dVp, _ = load.volume(model.expand(q, h * v))
    Vm, dVm, _ = load.volume(model.expand(q, -h * v))
    g = model.scatter_free(dV)
    assert (Vp - Vm) / (2 * h) == pytest.approx(g @ v, rel=1e-7)
    problem = System.of_fabric(model, [load.at(1e-3)])
    R, K, _, E = problem.evaluate(q)
    Rp, _, _, Ep = problem.evaluate(model.expand(q, h * v))
    Rm, _, _, Em = problem.evaluate(model.expand(q, -h * v))
    assert np.linalg.norm((Rp - Rm) / (2 * h) - K @ v) < 1e-6 * np.linalg.norm(K @ v)
    assert (Ep - Em) / (2 * h) == pytest.approx(R @ v, rel=1e-6)


def test_arclength_passes_the_limit_point_at_sqrt_e_and_stops_at_the_bifurcation_at_e(shell_tube):
    path = inflate(shell_tube, max_stretch=4.0, progress=False)
    # every point on the exact uniform path p rho cos(pi/n) = N(lambda), both branches
    assert path.max_error_kpa < 1e-7 * path.load_kpa.max()
    assert path.hoop_stretch.max() > math.e
    limit, bifurcation = path.events[0], path.events[1]
    stretch = {e["step"]: path.hoop_stretch[e["step"]] for e in path.events}
    assert limit["kind"] == "limit point" and path.hoop_stretch[limit["step"] - 1] < math.sqrt(math.e) < stretch[limit["step"]]
    infl = _Inflation(shell_tube)
    p_max = infl.exact_kpa(math.sqrt(math.e))
    assert limit["load"] == pytest.approx(p_max, rel=5e-3)
    assert limit["negative_eigenvalues"] == 1  # the descending branch under load control is unstable
    # past lambda = e the hoop force itself falls: the tube can localise round the circumference
    assert bifurcation["kind"] == "bifurcation" and bifurcation["negative_eigenvalues"] > 1
    assert path.hoop_stretch[bifurcation["step"] - 1] < math.e < stretch[bifurcation["step"]] + 1e-9
    assert path.stopped.startswith("bifurcation")


def test_load_control_stops_at_the_limit_point_with_a_clear_message(shell_tube):
    infl = _Inflation(shell_tube)
    p_max = infl.exact_kpa(math.sqrt(math.e))
    with pytest.raises(cf.ConvergenceError, match="limit point") as info:
        inflate(shell_tube, method="natural", max_load_kpa=1.2 * p_max, load_steps=24, progress=False)
    reached = float(str(info.value).split("p = ")[1].split()[0])
    assert 0.99 * p_max < reached <= p_max * (1 + 1e-5)  # the message rounds to 6 digits
