"""Exports: meshio reads back the result's fields; the PNG maps are real pictures; no partial output."""

import json

import meshio
import numpy as np
import pytest

import compfem as cf
from compfem import export as ex
from compfem.cli import main


@pytest.fixture(scope="module")
def result():
    return cf.solve(cf.Fabric(cf.Zone(60.0, 1.0, length_mm=12.0)), cf.Cylinder(80.0))


def test_round_trip_vtu_vtk_and_xdmf(result, tmp_path):
    files = {p.name for p in result.export(tmp_path, formats=("vtu", "vtk", "xdmf"))}
    assert {"result.json", "fabric.vtu", "fabric.vtk", "fabric.xdmf", "fabric.h5", "leg.vtp", "yarns.vtp",
            "pressure_map.png", "pressure_unrolled.png"} <= files
    for name in ("fabric.vtu", "fabric.vtk", "fabric.xdmf"):
        m = meshio.read(tmp_path / name)
        assert np.allclose(m.points, result.positions_mm)
        assert np.array_equal(m.cells[0].data, result.fabric.mesh.cells.T)
        assert np.allclose(m.point_data["contact_pressure_kpa"], result.contact_pressure_kpa)
        assert np.allclose(m.cell_data["thickness_mm"][0], result.element_fields["thickness_mm"])
        assert np.allclose(m.cell_data["hoop_stretch"][0], result.element_fields["hoop_stretch"])
        assert np.allclose(m.cell_data["area_stretch"][0], result.element_fields["area_stretch"])
    import pyvista as pv

    yarns = pv.read(tmp_path / "yarns.vtp")
    assert np.allclose(yarns.cell_data["yarn_force_n"], result.yarn_force_n)
    assert json.loads((tmp_path / "result.json").read_text())["mean_pressure_kpa"] == pytest.approx(result.mean_pressure_kpa)


def test_fabric_cells_carry_their_connector_force(result):
    grid = ex.fabric_grid(result)
    mesh = result.fabric.mesh
    cells = mesh.cells.T
    pairs = {tuple(p): f for p, f in zip(mesh.connectors, result.yarn_force_n)}
    for c, f in zip(cells[:50], grid.cell_data["yarn_force_n"][:50]):
        assert f == pairs[(c[0], c[1])]  # the lower edge of each cell is its connector


def test_pyvista_blocks(result):
    mb = result.to_pyvista()
    assert set(mb.keys()) == {"fabric", "yarns", "leg"}
    assert mb["fabric"].n_cells == result.fabric.mesh.n_elements
    leg = mb["leg"]["contact_pressure_kpa"]
    assert leg.max() == pytest.approx(result.contact_pressure_kpa.max())


def test_png_is_a_real_picture(result, tmp_path):
    import matplotlib.image as mpimg

    path = tmp_path / "map.png"
    ex.render_pressure_map(result, path, window_size=(400, 300))
    img = mpimg.imread(path)
    assert img.shape[:2] == (300, 400)
    colours = np.unique((img[..., :3] * 255).astype(int).reshape(-1, 3), axis=0)
    assert len(colours) > 50  # a map with a colour scale, not a blank frame


def test_rendered_colours_follow_the_pressure_at_known_points(result):
    """A pressure that rises with the angle round the leg: at three points facing the camera the pixel's
    colour, read back through the colour map, is the pressure there (within the nearest-node mapping)."""
    import dataclasses

    import matplotlib
    import pyvista as pv

    x = result.positions_mm
    angle = np.degrees(np.arctan2(x[:, 1], x[:, 0])) % 360.0
    ramp = dataclasses.replace(result, contact_pressure_kpa=angle / 180.0)  # 0 .. 2 kPa
    plotter = pv.Plotter(off_screen=True, window_size=(400, 300))
    ex.add_pressure_leg(plotter, ramp, clim_kpa=(0.0, 2.0), scalar_bar=False)
    img = plotter.screenshot(return_img=True)[..., :3].astype(float) / 255.0
    lut = matplotlib.colormaps["viridis"](np.linspace(0.0, 1.0, 256))[:, :3]
    radius, z_mid = result.leg.radius_mm, 0.5 * (x[:, 2].min() + x[:, 2].max())
    read = []
    for deg in (20.0, 45.0, 70.0):  # the isometric view looks at the 45 degree side
        t = np.radians(deg)
        plotter.renderer.SetWorldPoint(radius * np.cos(t), radius * np.sin(t), z_mid, 1.0)
        plotter.renderer.WorldToDisplay()
        px, py, _ = plotter.renderer.GetDisplayPoint()
        colour = img[img.shape[0] - 1 - int(round(py)), int(round(px))]
        k = np.argmin(np.linalg.norm(lut - colour, axis=1))
        assert np.linalg.norm(lut[k] - colour) < 0.03  # an unlit colour of the map itself
        read.append(2.0 * k / 255)
    plotter.close()
    assert read[0] < read[1] < read[2]
    spacing = 360.0 / result.fabric.mesh.columns / 180.0  # one element column of the ramp, kPa
    assert np.allclose(read, np.array([20.0, 45.0, 70.0]) / 180.0, atol=spacing + 2.0 / 255)


def test_failed_export_leaves_nothing(result, tmp_path, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("renderer failed")

    monkeypatch.setattr(ex, "render_pressure_map", boom)
    with pytest.raises(RuntimeError):
        result.export(tmp_path / "out")
    assert list((tmp_path / "out").iterdir()) == []


def test_cli_export(tmp_path, capsys):
    out = tmp_path / "exp"
    assert main(["solve", "--P0", "60", "--course-density", "1", "--length", "12", "--perimeter", "80",
                 "--export", str(out)]) == 0
    assert (out / "fabric.vtu").exists() and (out / "pressure_map.png").exists()
    assert main(["solve", "--P0", "60", "--course-density", "1", "--length", "12", "--perimeter", "80",
                 "--export", str(tmp_path / "bad"), "--format", "nosuchformat"]) == 2
    assert "--export" in capsys.readouterr().err
    assert list((tmp_path / "bad").iterdir()) == []


def test_paper_figures_are_written(result, tmp_path):
    """write_figures on six small stand-in results (the real six need a minute of solves)."""
    from compfem.paper import paper_row, write_figures

    rows = [paper_row(zone, k, result) for zone in ("ankle", "calf") for k in range(3)]
    write_figures(rows, [result] * 6, tmp_path)
    import matplotlib.image as mpimg

    for name in ("fig8_pressure_maps.png", "fig9_10_validation.png"):
        img = mpimg.imread(tmp_path / name)
        assert img.shape[0] > 300 and len(np.unique((img[..., :3] * 255).astype(int).reshape(-1, 3), axis=0)) > 50
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig8_pressure_maps.png", "fig9_10_validation.png"]


def test_the_colour_scale_comes_from_the_band_not_the_cut_edges():
    res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0))
    (low, high), clipped = ex.band_colour_range(res)
    band = res.contact_pressure_kpa[res.band_mask]
    assert low <= band.min() and high >= band.max() and high < res.contact_pressure_kpa.max()
    assert high - low == pytest.approx(0.2 * res.mean_pressure_kpa, rel=0.05)  # a uniform band: +-10 % of its mean
    assert 0.0 < clipped < 0.05  # the cut edges


def test_offscreen_rendering_keeps_the_terminal_clean(result, tmp_path, capfd):
    ex.render_pressure_map(result, tmp_path / "map.png", window_size=(300, 200))
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == ""


def test_the_unrolled_map_is_a_field_without_gaps(result, tmp_path):
    """Inside the fabric's extent the unrolled map is painted everywhere: no white striping between rows
    (the white dashed band lines are the only white there)."""
    import matplotlib.image as mpimg

    path = tmp_path / "unrolled.png"
    ex.plot_unrolled_map(result, path)
    img = mpimg.imread(path)[..., :3]
    h, w = img.shape[:2]
    inner = img[int(0.3 * h):int(0.6 * h), int(0.15 * w):int(0.7 * w)]
    white = np.all(inner > 0.97, axis=-1)
    assert white.mean() < 0.02
