"""The Scene value (small, picklable, comparable; solve(scene)), every leg shape from a scene file and
the command line with its bad inputs, the caller's threads and numpy's huge-page advice (the CLI's, not
the import's), and the local pressure on a physical window converging where the nodal one does not."""

import json
import os
import pickle
import subprocess
import sys

import meshio
import numpy as np
import pytest

import compfem as cf
from compfem import gallery
from compfem.cli import main
from compfem.execution import current
from compfem.export import section_pressure
from compfem.hoop import uniform_state
from compfem.kernels import threads
from compfem.scene import Scene, build_scene, read_scene

ZONE = "[zone]\ninitial_perimeter_mm = 60\ncourse_density_per_mm = 1.0\nlength_mm = 12\nhelices = 0\n"


def scene_file(tmp_path, leg_table):
    path = tmp_path / "scene.toml"
    path.write_text(ZONE + "[leg]\n" + leg_table)
    return path


def test_a_scene_is_a_small_value_that_solve_takes():
    fabric = cf.Fabric.paper("ankle")
    fabric.mesh  # built, and still not shipped
    scene = Scene(fabric, cf.EllipticCylinder(230.0, 1.2), options={"rtol": 1e-7})
    shipped = pickle.dumps(scene)
    assert len(shipped) < 4000 and pickle.loads(shipped) == scene and hash(pickle.loads(shipped)) == hash(scene)
    assert scene != scene.replace(leg=cf.EllipticCylinder(231.0, 1.2)) and scene != scene.replace(options={})
    small = Scene(gallery.ring_tube(), cf.Cylinder(80.0))
    assert cf.solve(small).mean_pressure_kpa == pytest.approx(cf.solve(small.fabric, small.leg).mean_pressure_kpa, rel=1e-12)
    assert cf.solve(small, rtol=1e-6).report["rtol"] == 1e-6  # keywords override the scene's


@pytest.mark.parametrize("table, kind", [
    ('shape = "cylinder"\nperimeter_mm = 80\n', cf.Cylinder),
    ('shape = "ellipse"\nperimeter_mm = 80\naspect_ratio = 1.2\n', cf.EllipticCylinder),
    ('shape = "faceted"\nperimeter_mm = 80\nfacet_mm = 4\n', cf.FacetedLeg),
    ('shape = "profile"\nheights_mm = [0, 30, 60]\ngirths_mm = [76, 80, 86]\nfabric_centre_height_mm = 30\n', cf.LegProfile),
])
def test_every_analytic_leg_shape_from_a_scene_file_and_back_from_its_result(table, kind, tmp_path, capsys):
    scene = build_scene(read_scene(scene_file(tmp_path, table)))
    assert isinstance(scene.leg, kind)
    assert main(["solve", str(tmp_path / "scene.toml"), "--export", str(tmp_path / "out")]) == 0
    capsys.readouterr()
    again = build_scene(read_scene(tmp_path / "out" / "result.json"))
    assert again == scene and again.leg == scene.leg


def test_a_scanned_leg_from_a_scene_file_and_the_export_overlays_the_input(tmp_path, capsys):
    tilt = np.radians(6.0)
    rotation = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    gallery.write_leg_surface(tmp_path / "leg.stl", lambda t, z: 13.0 + 0.02 * z + 0 * t, (0, 80),
                              transform=(rotation, [50.0, 20.0, 0.0]))
    path = scene_file(tmp_path, 'shape = "surface"\nsurface = "leg.stl"\nfabric_centre_height_mm = 40\n')
    assert main(["solve", str(path), "--export", str(tmp_path / "out"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["contact"] and summary["model"]["kind"] == "full"
    points = meshio.read(tmp_path / "out" / "fabric.vtu").points
    local = (points - [50.0, 20.0, 0.0]) @ rotation  # back into the cylinder's own frame
    radius, z = np.hypot(local[:, 0], local[:, 1]), local[:, 2]
    assert np.median(np.abs(radius - (13.0 + 0.02 * z))) < 0.05  # the fabric lies on the input surface
    assert (tmp_path / "out" / "pressure_section.png").stat().st_size > 10_000


@pytest.mark.parametrize("table, words", [
    ('shape = "faceted"\nperimeter_mm = 80\nfacet_mm = 0\n', "facet_mm"),
    ('shape = "faceted"\nperimeter_mm = 80\n', "needs facet_mm"),
    ('shape = "cylinder"\nperimeter_mm = 80\naspect_ratio = 1.2\n', "aspect_ratio"),
    ('shape = "surface"\nsurface = "nowhere.stl"\n', "no such file"),
    ('shape = "profile"\nheights_mm = [0, 30, 20]\ngirths_mm = [76, 80, 86]\n', "heights_mm must increase"),
    ('shape = "profile"\nheights_mm = [0, 30]\ngirths_mm = [76, 80, 86]\n', "one girth per height"),
    ('shape = "profile"\nheights_mm = [0, 30]\ngirths_mm = [76, 0]\n', "girths_mm must be > 0"),
    ('shape = "profile"\nheights_mm = [0, 8]\ngirths_mm = [76, 80]\n', "outside the leg's surface"),
    ('shape = "profile"\nheights_mm = [0, 60]\ngirths_mm = [76, 80]\nfabric_centre_height_mm = 90\n', "fabric_centre_height_mm"),
    ('shape = "sphere"\nperimeter_mm = 80\n', "shape must be one of"),
])
def test_bad_legs_in_a_scene_are_one_line_exit_2_and_nothing_written(table, words, tmp_path, capsys):
    path = scene_file(tmp_path, table)
    assert main(["solve", str(path), "--export", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_the_kernels_threads_are_the_callers():
    everything = threads()
    with cf.execution(threads=1, progress=False):
        assert threads() == 1 and current().progress is False
        res = cf.solve(gallery.ring_tube(), cf.Cylinder(80.0))
    assert threads() == everything and res.converged
    with cf.execution(threads=10_000):
        assert threads() == everything  # never more than numba has
    with pytest.raises(cf.InputError, match="threads"):
        cf.execution(threads=0).__enter__()


def test_compfem_threads_from_the_environment(monkeypatch):
    monkeypatch.setenv("COMPFEM_THREADS", "1")
    assert threads() == 1
    monkeypatch.setenv("COMPFEM_THREADS", "two")
    with pytest.raises(cf.InputError, match="COMPFEM_THREADS"):
        threads()


@pytest.mark.slow  # about 10 s: in make test-slow (CI runs both)
def test_the_local_pressure_converges_with_refinement_where_the_nodal_one_does_not():
    """Ring courses on a 1.3 ellipse at refine 1 and 2, the band clear of the cut edges: the nodal peak
    doubles (each inlay row is a line load) while the local pressure on one unit cell stays on N kappa."""
    leg = cf.EllipticCylinder(120.0, 1.3)  # 90 columns: the chords of the flat sides stay below 1 %
    peaks, locals_ = [], []
    for refine in (1, 2):
        fabric = cf.Fabric(cf.Zone(90.0, 1.0, length_mm=40.0, helices=0), refine=refine)
        res = cf.solve(fabric, leg)
        angle, _, p, n_kappa = section_pressure(res)
        assert np.allclose(p, n_kappa, rtol=0.03)
        peaks.append(float(res.contact_pressure_kpa[res.band_mask].max()))
        locals_.append((res.band_min_pressure_kpa, res.band_max_pressure_kpa, res.std_pressure_kpa))
        assert res.mean_pressure_kpa == pytest.approx(uniform_state(fabric, 120.0).pressure_kpa, rel=5e-3)
    assert peaks[1] > 1.5 * peaks[0]
    assert np.allclose(locals_[1], locals_[0], rtol=0.01)


def test_numpys_huge_page_advice_is_turned_off_only_where_the_kernel_would_stall(tmp_path, monkeypatch):
    from compfem.execution import avoid_huge_page_stalls

    multiarray = np._core.multiarray
    before = multiarray._get_madvise_hugepage()
    defrag = tmp_path / "defrag"
    monkeypatch.delenv("NUMPY_MADVISE_HUGEPAGE", raising=False)
    try:
        for selected, stalls in (("madvise", True), ("always", True), ("defer+madvise", True), ("defer", False),
                                 ("never", False)):
            multiarray._set_madvise_hugepage(True)
            defrag.write_text(" ".join(f"[{m}]" if m == selected else m
                                       for m in ("always", "defer", "defer+madvise", "madvise", "never")) + "\n")
            assert avoid_huge_page_stalls(defrag) is stalls
            assert multiarray._get_madvise_hugepage() is not stalls
        multiarray._set_madvise_hugepage(True)
        assert avoid_huge_page_stalls(tmp_path / "no such file") is False and multiarray._get_madvise_hugepage()
        monkeypatch.setenv("NUMPY_MADVISE_HUGEPAGE", "1")  # the user's own choice wins
        defrag.write_text("always defer defer+madvise [madvise] never\n")
        assert avoid_huge_page_stalls(defrag) is False and multiarray._get_madvise_hugepage()
    finally:
        multiarray._set_madvise_hugepage(before)


def test_import_compfem_leaves_numpys_huge_page_advice_alone():
    code = ("from numpy._core import multiarray as m; before = m._get_madvise_hugepage()\n"
            "import compfem; print(before, m._get_madvise_hugepage())")
    env = {k: v for k, v in os.environ.items() if k != "NUMPY_MADVISE_HUGEPAGE"}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    before, after = run.stdout.split()
    assert after == before


def test_the_cli_and_execution_turn_the_huge_page_advice_off_where_the_kernel_would_stall(tmp_path, monkeypatch):
    import compfem.cli

    execution_module = sys.modules["compfem.execution"]  # compfem.execution is the function
    multiarray = np._core.multiarray
    before = multiarray._get_madvise_hugepage()
    defrag = tmp_path / "defrag"
    monkeypatch.setattr(execution_module, "THP_DEFRAG", defrag)
    monkeypatch.delenv("NUMPY_MADVISE_HUGEPAGE", raising=False)
    seen = []
    monkeypatch.setattr(compfem.cli, "_run", lambda command, args: seen.append(multiarray._get_madvise_hugepage()))
    try:
        for mode, inside in (("madvise", False), ("never", True)):
            defrag.write_text(f"always [{mode}]\n")
            multiarray._set_madvise_hugepage(True)
            assert main(["paper", "--quiet"]) == 0
            assert seen.pop() is inside and multiarray._get_madvise_hugepage()  # as it was on leaving
            with cf.execution(avoid_huge_page_stalls=True):
                with cf.execution(avoid_huge_page_stalls=True):  # nested (or a second worker thread)
                    assert multiarray._get_madvise_hugepage() is inside
                assert multiarray._get_madvise_hugepage() is inside  # until the last one ends
            assert multiarray._get_madvise_hugepage()
            with cf.execution(threads=1):  # the default leaves numpy alone
                assert multiarray._get_madvise_hugepage()
        with pytest.raises(cf.InputError, match="avoid_huge_page_stalls"):
            cf.execution(avoid_huge_page_stalls="yes").__enter__()
    finally:
        multiarray._set_madvise_hugepage(before)
