"""The gallery's designs beyond the paper's zones (a stiffer yarn, another P0 and course density, other
laws) run through the features: solve (sector and whole tube) against the hoop balance, a sweep, the
class, identification back from their own pressures; the plausibility checks speak only of the yarn
curve's assumptions."""

import numpy as np
import pytest

import compfem as cf
from compfem import gallery

DESIGNS = gallery.designs()


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_design_solves_to_its_hoop_balance_on_both_models(name):
    fabric, perimeters = DESIGNS[name]
    for perimeter in perimeters:
        res = cf.solve(fabric, cf.Cylinder(perimeter))
        assert res.report["model"]["kind"] == "sector"
        # the one warning a design can get: the shipped curve used with another shell than it was identified with
        assert all("identified under other assumptions" in w for w in res.warnings)
        assumed = fabric.yarn.identified_for
        used = (fabric.shell.name, fabric.shell.E_mpa, fabric.shell.nu, fabric.zone.thickness_mm)
        mismatch = assumed is not None and used != tuple(assumed[k] for k in ("law", "E_mpa", "nu", "thickness_mm"))
        assert bool(res.warnings) == mismatch
        assert res.mean_pressure_kpa == pytest.approx(res.laplace_pressure_kpa, rel=1e-3)
        assert res.summary()["compression_classes"].keys() == {"fr", "ral", "uk"}
    full = cf.solve(fabric, cf.Cylinder(perimeters[0]), model="full")
    assert full.mean_pressure_kpa == pytest.approx(full.laplace_pressure_kpa, rel=1e-3)


@pytest.mark.parametrize("name", sorted(DESIGNS))
def test_design_sweep_and_identification(name):
    fabric, perimeters = DESIGNS[name]
    sweep = cf.sweep(fabric, perimeters, standard="uk", progress=False)
    pressures = [r["mean_pressure_kpa"] for r in sweep.rows]
    assert all(r["converged"] for r in sweep.rows) and np.all(np.diff(pressures) > 0)
    curve = cf.identify_yarn(fabric.zone, perimeters, [r["laplace_pressure_kpa"] for r in sweep.rows], shell=fabric.shell)
    assert np.allclose(curve.force_n[1:], fabric.yarn(curve.strain[1:]), rtol=1e-9)
