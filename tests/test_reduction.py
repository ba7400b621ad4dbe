"""Scene-driven reduction: the screw-periodic sector equals the whole tube, and expands back to it."""

import numpy as np
import pytest

import compfem as cf
from compfem import gallery
from compfem.cli import main
from compfem.knit import PAPER_PERIMETERS_MM
from compfem.hoop import polygon_pressure_kpa
from compfem.mesh import SectorMesh
from compfem.reduction import choose_model

SMALL = gallery.small_tube().zone


# the calf's whole tube is the larger (about 25 s): in make test-slow, which CI runs
@pytest.mark.parametrize("zone", ["ankle", pytest.param("calf", marks=pytest.mark.slow)])
def test_sector_equals_full_model_on_the_paper_cases(zone):
    fabric = cf.Fabric.paper(zone)
    full_model = cf.Model(fabric)
    for P in PAPER_PERIMETERS_MM[zone]:
        extrapolate = "linear" if P == 410.0 else None
        reduced = cf.solve(fabric, cf.Cylinder(P), extrapolate=extrapolate)
        full = cf.solve(fabric, cf.Cylinder(P), extrapolate=extrapolate, model=full_model)
        assert reduced.report["model"]["kind"] == "sector" and full.report["model"]["kind"] == "full"
        assert reduced.report["n_dofs"] < full.report["n_dofs"] / 100
        assert reduced.mean_pressure_kpa == pytest.approx(full.mean_pressure_kpa, rel=2e-3)
        # field by field on the whole tube, away from the cut edges (helix ends, seam notch)
        band = full.band_mask
        assert reduced.positions_mm.shape == full.positions_mm.shape
        # radii (the full tube also turns a little round the frictionless leg, under its anchored helix ends)
        rho = [np.hypot(*r.positions_mm[band, :2].T) for r in (reduced, full)]
        assert np.abs(rho[0] - rho[1]).max() < 1e-4 * full.leg.radius_mm
        assert np.allclose(reduced.contact_pressure_kpa[band], full.contact_pressure_kpa[band], rtol=2e-3)
        assert reduced.yarn_strain.shape == full.yarn_strain.shape
        assert reduced.hoop_strain == pytest.approx(full.hoop_strain, rel=1e-3)


@pytest.mark.parametrize("helices, rel", [(0, 1e-6), (2, (2 / 40) ** 2)])
def test_sector_is_exact_for_the_discretised_uniform_state(helices, rel):
    """Away from the tube's cut edges the band mean is the discrete tube's exact uniform state (to the
    solver tolerance for rings; for helical courses the closed form's helix geometry is good to the
    order of (rise per column / column width)^2 = (helices / columns)^2)."""
    zone = cf.Zone(40.0, 1.0, length_mm=50.0, helices=helices, name="long")
    fabric = cf.Fabric(zone, yarn=cf.YarnCurve.linear(0.05, max_strain=2.0))
    res = cf.solve(fabric, cf.Cylinder(56.0))
    assert res.report["model"]["kind"] == "sector"
    assert res.mean_pressure_kpa == pytest.approx(polygon_pressure_kpa(fabric, 56.0), rel=rel)


def test_expanded_sector_is_screw_invariant():
    fabric = cf.Fabric(SMALL)
    res = cf.solve(fabric, cf.Cylinder(56.0))
    mesh = fabric.mesh
    S, Z = mesh.material_coordinates
    q = cf.dofs.to_cylindrical(res.positions_mm)
    # the node one element column further round and one pitch higher is the same state turned
    key = {(round(s / mesh.element_width_mm), round((z - s / mesh.element_width_mm * mesh.pitch_per_column_mm)
                                                       / mesh.element_height_mm)): k for k, (s, z) in enumerate(zip(S, Z))}
    pairs = np.array([(k, key[(i + 1, j)]) for (i, j), k in key.items() if (i + 1, j) in key])
    a, b = pairs.T
    assert np.allclose(q[a, 0], q[b, 0], rtol=1e-12)
    turn = np.angle(np.exp(1j * (q[b, 1] - q[a, 1])))
    assert np.allclose(turn, 2 * np.pi / mesh.columns, atol=1e-12)
    assert np.allclose(res.contact_pressure_kpa[a], res.contact_pressure_kpa[b], rtol=1e-9)


def test_model_choice_and_its_reasons():
    fabric = cf.Fabric(SMALL)
    model, report = choose_model(fabric)
    assert model.sector and report["kind"] == "sector" and "screw-invariant" in report["reason"]
    assert report["columns"] == 1 and report["tube_columns"] == 40
    for kwargs, fragment in [({"free_z": True}, "free_z"), ({"inertia": True}, "inertia")]:
        model, report = choose_model(fabric, **kwargs)
        assert not model.sector and fragment in report["reason"]
    model, report = choose_model(cf.Fabric(SMALL, yarn_ends="free"))
    assert not model.sector and "yarn_ends" in report["reason"]
    assert choose_model(fabric, model="full")[1]["reason"] == "full model requested"
    with pytest.raises(cf.InputError, match="free_z"):
        choose_model(fabric, model="sector", free_z=True)
    with pytest.raises(cf.InputError, match="model must be one of"):
        choose_model(fabric, model="half")
    with pytest.raises(cf.InputError, match="sector_columns"):
        SectorMesh(SMALL, 1, 3)  # 3 does not divide 40 columns
    assert cf.solve(fabric, cf.Cylinder(56.0), free_z=True).report["model"]["kind"] == "full"


def test_sector_result_exports_the_whole_tube(tmp_path):
    res = cf.solve(cf.Fabric(SMALL), cf.Cylinder(56.0))
    mb = res.to_pyvista()
    assert mb["fabric"].n_points == SMALL_NODES() and mb["fabric"].n_cells == cf.Fabric(SMALL).mesh.n_elements
    assert mb["yarns"].n_cells == len(cf.Fabric(SMALL).mesh.connectors)


def SMALL_NODES():
    return cf.Fabric(SMALL).mesh.n_nodes


def test_cli_full_flag(capsys):
    args = ["solve", "--P0", "40", "--course-density", "1", "--length", "50", "--perimeter", "56", "--json"]
    import json

    assert main(args) == 0
    sector = json.loads(capsys.readouterr().out)
    assert main(args + ["--full"]) == 0
    full = json.loads(capsys.readouterr().out)
    assert sector["n_dofs"] < full["n_dofs"]
    assert sector["mean_pressure_kpa"] == pytest.approx(full["mean_pressure_kpa"], rel=2e-3)
