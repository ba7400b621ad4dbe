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


# -- figures a designer puts in a report ----------------------------------------------------------------

def _viridis_distance(img):
    """Per pixel, the distance (RGB in [0, 1]) to the nearest colour of the viridis map."""
    import matplotlib
    from scipy.spatial import cKDTree

    lut = matplotlib.colormaps["viridis"](np.linspace(0.0, 1.0, 256))[:, :3]
    return cKDTree(lut).query(img.reshape(-1, 3))[0].reshape(img.shape[:2])


def test_the_unrolled_maps_colour_bar_lies_beside_the_map(tmp_path):
    """Read by pixels: the columns painted in the map's colours form two runs, the map and its colour bar,
    with less than 3 % of the picture's width between them (on a whole tube's map of an ellipse)."""
    import matplotlib.image as mpimg

    res = cf.solve(cf.Fabric(cf.Zone(60.0, 1.0, length_mm=12.0)), cf.EllipticCylinder(80.0, 1.3))
    path = tmp_path / "unrolled.png"
    ex.plot_unrolled_map(res, path)
    img = mpimg.imread(path)[..., :3]
    painted = (_viridis_distance(img) < 0.02).mean(axis=0) > 0.3  # columns mostly in the map's colours
    edges = np.flatnonzero(np.diff(painted.astype(int)))
    runs = [(a + 1, b) for a, b in zip(edges[::2], edges[1::2])]
    assert len(runs) == 2, runs  # the map, then the bar
    (map_start, map_end), (bar_start, bar_end) = runs
    width = img.shape[1]
    assert map_end - map_start > 0.5 * width and bar_end - bar_start < 0.05 * width
    assert bar_start - map_end < 0.03 * width, (map_end, bar_start, width)


def test_figures_label_the_legs_directions_only_where_its_orientation_is_known(result, monkeypatch, tmp_path):
    import dataclasses

    from matplotlib.text import Text

    from compfem.legs import MAKEHUMAN_LEFT_LEG, Orientation, orientation_of

    names = {"anterior", "posterior", "medial", "lateral"}

    def words(fig):
        return {w for t in fig.findobj(Text) if t.get_visible() for w in t.get_text().split()}

    plain = ex.section_pressure_figure(result)
    assert not names & words(plain) and not names & words(ex.unrolled_map_figure(result))
    assert ex.direction_points_mm(result) == {}
    oriented = dataclasses.replace(result, leg=result.leg.oriented(anterior_deg=90.0, medial_deg=180.0))
    assert names <= words(ex.section_pressure_figure(oriented)) and names <= words(ex.unrolled_map_figure(oriented))
    top = [t for t in ex.unrolled_map_figure(oriented).findobj(Text) if t.get_text() == "anterior"]
    assert top and all(t.get_fontsize() >= ex.MIN_FONT_PT for t in top)
    # the 3-D map: each direction's label beside the leg, on its side (angles in the leg's frame)
    points = ex.direction_points_mm(oriented)
    assert set(points) == names
    for name, deg in {"anterior": 90.0, "medial": 180.0, "posterior": 270.0, "lateral": 0.0}.items():
        assert np.degrees(np.arctan2(points[name][1], points[name][0])) % 360.0 == pytest.approx(deg, abs=1e-9)
        assert np.hypot(*points[name][:2]) > result.leg.radius_mm
    # the shipped MakeHuman leg knows its orientation from its file: the toes point to -y, +x is the body's
    # left (the left leg's lateral side)
    leg = cf.ScannedLeg.from_file(MAKEHUMAN_LEFT_LEG, fabric_centre_height_mm=160.0)
    found = orientation_of(cf.Probe(diameter_mm=20.0).on(leg, cf.Fabric(cf.Zone(148.0, 0.8, length_mm=60.0))))
    assert isinstance(found, Orientation) and found == leg.orientation
    for name, direction in {"anterior": (0, -1), "medial": (-1, 0), "posterior": (0, 1), "lateral": (1, 0)}.items():
        t = np.radians(found.directions_deg()[name])
        facing = leg.rotation[:2, :2] @ [np.cos(t), np.sin(t)]
        assert facing @ direction > 0.95, name
    assert orientation_of(cf.ScannedLeg.from_file(MAKEHUMAN_LEFT_LEG, orientation={"anterior": (0, 1, 0), "medial": (1, 0, 0)}))
    with pytest.raises(cf.InputError, match="right angle"):
        Orientation(anterior_deg=0.0, medial_deg=10.0)
    with pytest.raises(cf.InputError, match="orientation"):
        cf.FacetedLeg(230.0, 10.0).oriented(0.0, 90.0)


def test_every_figures_text_prints_at_7_pt_or_more(result, monkeypatch, tmp_path):
    """At the saved size: the matplotlib figures' texts (points), and the 3-D map's VTK text (pixels,
    counted at the PRINT_DPI the figures are saved at)."""
    from matplotlib.text import Text

    for fig in (ex.unrolled_map_figure(result), ex.section_pressure_figure(result)):
        small = [(t.get_text(), t.get_fontsize()) for t in fig.findobj(Text) if t.get_text().strip() and t.get_visible()
                 and t.get_fontsize() < 7.0]
        assert small == []
    plotters = []
    real = ex.offscreen_plotter

    def keep(**options):
        plotters.append(real(**options))
        return plotters[-1]

    monkeypatch.setattr(ex, "offscreen_plotter", keep)
    monkeypatch.setattr(type(real()), "close", lambda self: None)
    ex.render_pressure_map(result, tmp_path / "map.png")
    texts = [a for a in plotters[0].renderer.actors.values() if a.GetClassName() in ("vtkTextActor", "vtkCornerAnnotation")
             or hasattr(a, "GetTextProperty")]
    assert texts
    for actor in texts:
        prop = actor.GetTextProperty()
        assert prop.GetFontSize() * 72.0 / ex.PRINT_DPI >= 7.0, actor.GetInput() if hasattr(actor, "GetInput") else actor


def test_the_size_chart_figure_names_the_design_shows_overlapping_sizes_and_the_ratios_to_B(tmp_path):
    """sizes.png with two sizes meeting at one girth (the same leg): both stay visible (line styles and
    marker sizes differ), C/B and D/B are drawn beside B, and the title names the design."""
    from compfem.sizes import SizeChart, SizeCheck
    from compfem.standards import standard

    chart = SizeChart.from_csv("examples/scenes/paper_size_chart.csv")
    rows = [{"size": size, "girth": name, "B_girth_mm": g, "B_mmhg": 30 - 0.08 * (g - 200), "B_kpa": 4.0,
             "class": "II", "ratios_to_B": {"C": 0.7, "D": 0.5}, "labelled_class": "II", "in_class": True}
            for size, girths in {"S": (200, 210, 220), "M": (220, 230, 240), "L": (240, 250, 260)}.items()
            for name, g in zip(("min", "mid", "max"), girths)]
    check = SizeCheck(chart, standard("ral"), rows, design="stocking ankle P0 148, calf P0 196")
    fig = check.figure()
    assert "stocking ankle P0 148, calf P0 196" in fig._suptitle.get_text()
    b_axes, ratio_axes = fig.axes[:2]
    sizes = [line for line in b_axes.lines if line.get_label().startswith("size")]
    assert len(sizes) == 3
    assert len({line.get_linestyle() for line in sizes}) == 3 and len({line.get_markersize() for line in sizes}) == 3
    ratios = {line.get_label() for line in ratio_axes.lines}
    assert {"size S: C/B", "size M: D/B"} <= ratios
    check.plot(tmp_path / "sizes.png")
    assert (tmp_path / "sizes.png").stat().st_size > 10_000


def test_the_profile_figure_is_titled_with_the_headline_its_legend_covers_no_data_and_the_class_band_spans_it():
    """pressure_profile.png: the headline (B's height, girth, pressure) as its title, the legend outside the
    profile's line, the range of the class at B shaded over the whole height and labelled as such."""
    from compfem import gallery
    from compfem.graduation import profile_figure
    from compfem.observables import headline_label

    res = cf.solve(gallery.paper_stocking(), gallery.paper_size_leg(), points_mm={"B": 120.0, "C": 330.0})
    fig = profile_figure(res, standard="fr")  # B at 16.5 mmHg: French class 2 (below RAL class I)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    title = fig._suptitle.get_text() if fig._suptitle is not None else ax.get_title()
    assert title.startswith("B (") and title == headline_label(res)
    line = next(line for line in ax.lines if line.get_label() == "band mean per course row")
    drawn = ax.transData.transform(line.get_xydata())
    box = ax.get_legend().get_window_extent(renderer)
    inside = (drawn[:, 0] >= box.x0) & (drawn[:, 0] <= box.x1) & (drawn[:, 1] >= box.y0) & (drawn[:, 1] <= box.y1)
    assert not inside.any(), f"{inside.sum()} of the profile's points under the legend"
    band = next(p for p in ax.patches if "the class at B" in p.get_label())
    assert (band.get_y(), band.get_height()) == (0.0, 1.0)  # axes fraction: the whole height


def test_the_size_chart_title_gives_p0_to_one_decimal():
    from types import SimpleNamespace

    from compfem.sizes import design_name

    stocking = SimpleNamespace(zones=[SimpleNamespace(name="ankle", initial_perimeter_mm=139.61412),
                                      SimpleNamespace(name="calf", initial_perimeter_mm=192.1)])
    assert design_name(stocking) == "stocking ankle P0 139.6, calf P0 192.1"
