"""Pressure maps and files: pyvista meshes of a Result, VTK/meshio files and PNG pictures.

Rendering is off-screen (VTK's own path; pyvista's wheels need no display), so it runs on a
headless machine or CI. Meshes and files are in the leg's input frame (a scan's own coordinates), so
they overlay the input surface; the maps colour the local pressure on one unit cell windows
(Result.local_pressure), which converges with the mesh, and the files carry the nodal one as well.
"""

import json
import math
import shutil
import textwrap
import tempfile
from pathlib import Path

import numpy as np

from . import observables
from .errors import InputError
from .legs.orientation import orientation_of
from .units import kpa_to_mmhg, kpa_to_mpa, mpa_to_kpa
from .version import provenance

#: the smallest font (pt) of a figure's text at its saved size; a 3-D map's pixels count at PRINT_DPI
MIN_FONT_PT = 7.0
#: the 3-D maps (VTK pictures, sized in pixels) are sized for printing at this many pixels per inch, as the
#: matplotlib figures are saved
PRINT_DPI = 120
FOOTNOTE_PT = 8.0
#: VTK's font sizes are pixels (72 per inch): the smallest that prints at MIN_FONT_PT at PRINT_DPI
VTK_FOOTNOTE_PX = math.ceil(MIN_FONT_PT * PRINT_DPI / 72.0)


def anatomical_directions_deg(res):
    """{"anterior" | "posterior" | "medial" | "lateral": angle deg round the leg} where the leg's orientation
    is known (legs.orientation), else {}."""
    found = orientation_of(res.leg)
    return {} if found is None else found.directions_deg()


def label_directions(ax, res, *, polar=False):
    """Label the leg's anatomical directions on an axis of angle (deg) round the leg, where they are known:
    on a polar axis outside its rim, on a Cartesian one on a secondary axis at its top."""
    directions = anatomical_directions_deg(res)
    if not directions:
        return None
    ordered = sorted(directions.items(), key=lambda item: item[1])
    if polar:  # the angular grid at the four directions, named (and their angles)
        ax.set_thetagrids([deg for _, deg in ordered], [f"{name}\n{deg:.0f}°" for name, deg in ordered], fontsize=8,
                          color="C3")
        return None
    top = ax.secondary_xaxis("top")
    top.set_xticks([deg for _, deg in ordered], [name for name, _ in ordered], fontsize=8, color="C3")
    return top


def fabric_grid(res):
    """Deformed fabric as a pyvista UnstructuredGrid of quads, with point and cell data."""
    import pyvista as pv

    cells = res.fabric.mesh.cells.T  # (n_el, 4)
    grid = pv.UnstructuredGrid({pv.CellType.QUAD: cells}, res.leg.to_input_frame(res.positions_mm))
    grid.point_data["contact_pressure_kpa"] = res.contact_pressure_kpa
    grid.point_data["contact_pressure_mmhg"] = kpa_to_mmhg(res.contact_pressure_kpa)
    grid.point_data["local_pressure_kpa"] = res.local_pressure
    for name, values in res.element_fields.items():  # hoop_stretch, axial_stretch, area_stretch, thickness_mm
        grid.cell_data[name] = values
    grid.cell_data["yarn_force_n"] = _cell_yarn_force(res)
    return grid


def _cell_yarn_force(res):
    """Force (N) of the connector on each element's lower edge; 0 where the edge carries no yarn."""
    mesh = res.fabric.mesh
    out = np.zeros(mesh.n_elements)
    if res.yarn_force_n.size == 0:
        return out
    # strip cells are numbered a * element_rows + b (column a, element row b); connectors i * rows + k
    a, b = np.divmod(np.arange(mesh.n_elements), mesh.element_rows)
    on_yarn = b % mesh.refine == 0
    out[on_yarn] = res.yarn_force_n[a[on_yarn] * mesh.zone.rows + b[on_yarn] // mesh.refine]
    return out


def yarn_lines(res):
    """Inlay connectors as a pyvista PolyData of lines with yarn_force_n and yarn_strain per line."""
    import pyvista as pv

    pairs = res.fabric.mesh.connectors
    lines = np.column_stack([np.full(len(pairs), 2), pairs]).ravel()
    poly = pv.PolyData(res.leg.to_input_frame(res.positions_mm), lines=lines)
    poly.cell_data["yarn_force_n"] = res.yarn_force_n if res.yarn_force_n.size else np.zeros(len(pairs))
    poly.cell_data["yarn_strain"] = res.yarn_strain if res.yarn_strain.size else np.zeros(len(pairs))
    return poly


def leg_surface(res, *, points_around=360, margin_mm=5.0):
    """The leg's surface (Leg.surface_mesh: triangles, in the leg's input frame, a centreline followed)
    over the fabric's height and margin_mm beyond, with the local contact pressure (kPa, mmHg) mapped onto
    it: each leg point takes the pressure of the nearest fabric node (like CPRESS on the master surface)."""
    import pyvista as pv
    from scipy.spatial import cKDTree

    x = res.positions_mm
    z = np.linspace(x[:, 2].min() - margin_mm, x[:, 2].max() + margin_mm,
                    max(2, int(round((np.ptp(x[:, 2]) + 2 * margin_mm) / np.min(res.fabric.mesh.node_height_mm))) + 1))
    on_leg, triangles = res.leg.surface_mesh(z, points_around=points_around, frame="leg")
    dist, idx = cKDTree(x).query(on_leg)
    surf = pv.PolyData.from_regular_faces(res.leg.to_input_frame(on_leg), triangles)
    p = np.where(dist <= 2 * np.max(res.fabric.mesh.node_width_mm), res.local_pressure[idx], 0.0)
    surf.point_data["contact_pressure_kpa"] = p
    surf.point_data["contact_pressure_mmhg"] = kpa_to_mmhg(p)
    return surf


def to_pyvista(res):
    """MultiBlock with blocks 'fabric', 'yarns' and 'leg' (and 'tissue' on a soft leg)."""
    import pyvista as pv

    blocks = {"fabric": fabric_grid(res), "yarns": yarn_lines(res), "leg": leg_surface(res)}
    if getattr(res, "tissue", None) is not None:
        blocks["tissue"] = tissue_grid(res)
    return pv.MultiBlock(blocks)


#: VTK's order of a hexahedron's nodes, as positions in the tissue mesh's (skfem's) order
VTK_HEXAHEDRON = [0, 2, 4, 1, 3, 6, 7, 5]


def tissue_grid(res):
    """A soft leg's deformed tissue as a pyvista UnstructuredGrid (hexahedra, or the plane-strain section's
    quads, or the axisymmetric r-z section's quads in the plane y = 0), in the leg's input frame: point data displacement_mm, cell data hydrostatic_kpa (mean normal
    stress, negative in compression), von_mises_kpa and layer (0 at the skin)."""
    import pyvista as pv

    mesh = res.tissue.mesh
    flat = mesh.plane_strain or getattr(mesh, "axisymmetric", False)
    cells = {pv.CellType.QUAD: mesh.elements} if flat else {pv.CellType.HEXAHEDRON: mesh.elements[:, VTK_HEXAHEDRON]}
    grid = pv.UnstructuredGrid(cells, res.leg.to_input_frame(res.tissue_positions_mm))
    grid.point_data["displacement_mm"] = res.tissue_displacement_mm
    _, hydrostatic, von_mises = res.tissue_stresses_kpa
    grid.cell_data["hydrostatic_kpa"] = hydrostatic
    grid.cell_data["von_mises_kpa"] = von_mises
    grid.cell_data["layer"] = mesh.element_layer
    return grid


def render_tissue_section(res, path, *, window_size=(900, 800)):
    """Off-screen view along the leg of the tissue's von Mises stress (kPa) on the cross-section at the
    band's middle (the plane-strain section itself), with the undeformed skin's outline; of an axisymmetric
    tissue, its r-z section seen from the side."""
    grid = tissue_grid(res)
    mesh = res.tissue.mesh
    if getattr(mesh, "axisymmetric", False):
        skin = res.leg.to_input_frame(mesh.nodes_mm[mesh.skin_nodes])
        return _render_tissue(grid, skin, "tissue, r-z section (axisymmetric)", "xz", res, path, window_size)
    middle = float(np.median(res.tissue_positions_mm[:, 2]))
    section = grid if mesh.plane_strain else grid.slice(normal=(0.0, 0.0, 1.0), origin=(0.0, 0.0, middle))
    rings = mesh.skin_rings  # the undeformed skin's row nearest the section (a scanned leg's changes along it)
    ring = rings[np.argmin(np.abs(mesh.nodes_mm[rings, 2].mean(axis=1) - middle))]
    skin = mesh.nodes_mm[np.append(ring, ring[0])]
    skin = res.leg.to_input_frame(skin * [1.0, 1.0, 0.0] + [0.0, 0.0, middle])
    return _render_tissue(section, skin, f"tissue at z = {middle:.0f} mm", "xy", res, path, window_size)


def _render_tissue(grid, skin, what, view, res, path, window_size):
    """Screenshot `grid`'s von Mises stress (kPa) with the undeformed skin `skin` (points, mm) in black,
    titled `what` and the largest indentation, seen along `view` ("xy" or "xz")."""
    import pyvista as pv

    plotter = offscreen_plotter(window_size=window_size)
    plotter.add_mesh(grid, scalars="von_mises_kpa", cmap="viridis", lighting=False,
                     scalar_bar_args={"title": "von Mises (kPa)", "vertical": True, "position_x": 0.84,
                                      "position_y": 0.15, "fmt": "%.2f"})
    plotter.add_mesh(pv.lines_from_points(skin), color="black", line_width=2)
    plotter.add_text(f"{what}: skin indented by up to {res.max_indentation_mm:.3f} mm "
                     "(black: the skin undeformed)", position="upper_left", font_size=VTK_FOOTNOTE_PX)
    getattr(plotter, f"view_{view}")()
    with pv.vtk_verbosity("off"):
        plotter.screenshot(str(path))
    plotter.close()


BELOW_SCALE_COLOUR = "lightgrey"  # below the band's scale: mostly no contact (0 kPa) off the fabric's edges
ABOVE_SCALE_COLOUR = "red"
CLIPPED_NOTE = "grey below the scale (0 kPa: no fabric or no contact), red above it"


def offscreen_plotter(**options):
    """A pyvista off-screen plotter, with VTK's logger silenced (it warns in colour about the missing X
    server on a machine without a display, then renders all the same)."""
    import pyvista as pv

    with pv.vtk_verbosity("off"):
        return pv.Plotter(off_screen=True, **options)


def band_colour_range(res):
    """(low, high) kPa of the colour scale of a map: the central band's pressures with a margin, so that
    cut-edge artefacts do not set it (a uniform band gets +-10 % round its mean), and the fraction of
    the tube's nodal area whose pressure is outside (clipped)."""
    p = res.local_pressure[res.band_mask]
    low, high = (float(v) for v in np.percentile(p, (1, 99))) if p.size else (0.0, 0.0)
    pad = max(0.05 * (high - low), 0.1 * abs(observables.headline_pressure_kpa(res) or 0.0), 1e-6)
    low, high = max(0.0, low - pad), high + pad
    outside = (res.local_pressure < low) | (res.local_pressure > high)
    return (low, high), float(res.nodal_area_mm2[outside].sum() / max(res.nodal_area_mm2.sum(), 1e-300))


def map_title(res):
    """A figure's title: the result's headline (observables.headline_label), e.g. a single zone's "ankle, leg
    perimeter 230 mm: band mean 2.178 kPa = 16.3 mmHg", a stocking's "B (160 mm, girth 203 mm): 27.0 mmHg = 3.600 kPa"."""
    label = observables.headline_label(res)
    return f"stocking, {label}" if observables.scene_kind(res).stocking else label


def add_pressure_leg(plotter, res, *, clim_kpa=None, scalar_bar=True, bar_title="contact pressure (kPa)"):
    """Add the leg surface coloured by contact pressure (kPa) to a pyvista plotter, isometric view. The
    surface is unlit, so that a colour is its value on the colour bar wherever it is seen; pressures
    outside clim_kpa (default: band_colour_range) take the end colours."""
    clim_kpa = clim_kpa or band_colour_range(res)[0]
    bar = {"title": bar_title, "vertical": True, "position_x": 0.84, "position_y": 0.15,
           "width": 0.06, "height": 0.7, "title_font_size": 16, "label_font_size": 14, "fmt": "%.2f"}
    plotter.add_mesh(leg_surface(res), scalars="contact_pressure_kpa", cmap="viridis", clim=clim_kpa, lighting=False,
                     below_color=BELOW_SCALE_COLOUR, above_color=ABOVE_SCALE_COLOUR,
                     show_scalar_bar=scalar_bar, scalar_bar_args=bar if scalar_bar else None)
    plotter.view_isometric()


def direction_points_mm(res, *, lift=1.12):
    """{direction name: point (3,) mm in the input frame} a little off the leg's surface (lift x its radius)
    at the band's middle height, where the leg's orientation is known (else {})."""
    directions = anatomical_directions_deg(res)
    if not directions:
        return {}
    x = res.centred_positions_mm
    band = x[res.band_mask, 2]
    z = 0.5 * (band.min() + band.max()) if band.size else float(np.median(x[:, 2]))
    points = {}
    for name, deg in directions.items():
        theta = math.radians(deg)
        r = lift * float(res.leg.section_radius(theta, z))
        point = np.array([r * math.cos(theta), r * math.sin(theta), z])
        found = res.leg.centreline(np.array([z]))
        if found is not None:
            point[:2] += found[0][0]
        points[name] = res.leg.to_input_frame(point[None, :])[0]
    return points


def add_direction_labels(plotter, res):
    """Label anterior, posterior, medial and lateral beside the leg of a 3-D map, where they are known."""
    points = direction_points_mm(res)
    if points:
        plotter.add_point_labels(np.array(list(points.values())), list(points), font_size=VTK_FOOTNOTE_PX + 2,
                                 text_color="firebrick", point_color="firebrick", point_size=8, shape=None,
                                 always_visible=True, name="directions")


def render_pressure_map(res, path, *, window_size=(1000, 800), clim_kpa=None):
    """Off-screen 3-D view of the leg coloured by contact pressure (kPa), with a colour bar and a title
    that says the band mean and what the colour scale clips."""
    import pyvista as pv

    (low, high), clipped = band_colour_range(res)
    clim_kpa = clim_kpa or (low, high)
    plotter = offscreen_plotter(window_size=window_size)
    add_pressure_leg(plotter, res, clim_kpa=clim_kpa)
    add_direction_labels(plotter, res)
    plotter.add_text(map_title(res), position="upper_left", font_size=VTK_FOOTNOTE_PX + 2)
    # wrapped to the picture's width (a character is about 0.6 of the font's size wide)
    width = max(40, int(window_size[0] / (0.62 * VTK_FOOTNOTE_PX)))
    plotter.add_text(textwrap.fill(f"colour scale {clim_kpa[0]:.2f}-{clim_kpa[1]:.2f} kPa from the central band; "
                                   f"{100 * clipped:.1f} % of the fabric's area (cut edges) lies outside it: "
                                   f"{CLIPPED_NOTE}", width), position="lower_left", font_size=VTK_FOOTNOTE_PX)
    with pv.vtk_verbosity("off"):
        plotter.screenshot(str(path))
    plotter.close()


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_unrolled_map(res, path, *, clim_kpa=None):
    """Matplotlib map of the contact pressure (kPa) against angle (deg) and height (mm), drawn as a field
    over the fabric's elements (Gouraud-shaded triangles), the central band marked (unrolled_map_figure)."""
    fig = unrolled_map_figure(res, clim_kpa=clim_kpa)
    fig.savefig(path, dpi=PRINT_DPI)
    _pyplot().close(fig)


def unrolled_map_figure(res, *, clim_kpa=None):
    """The unrolled map's matplotlib figure: the map, its colour bar beside it, the anatomical directions on
    top where the leg's orientation is known, the footnote below."""
    import matplotlib
    import matplotlib.tri as mtri

    plt = _pyplot()

    x = res.centred_positions_mm
    angle = np.degrees(np.arctan2(x[:, 1], x[:, 0])) % 360.0
    cells = res.fabric.mesh.cells.T
    # an element across the 0/360 degree line: its low angles are drawn at +360 (and the copy at -360)
    corner = angle[cells]
    wrap = (corner.max(axis=1) - corner.min(axis=1)) > 180.0
    corner = np.where(wrap[:, None] & (corner < 180.0), corner + 360.0, corner)
    pts_angle = np.concatenate([corner.ravel(), corner.ravel() - 360.0])
    pts_z = np.tile(x[cells, 2].ravel(), 2)
    pts_p = np.tile(res.local_pressure[cells].ravel(), 2)
    quads = np.arange(2 * cells.size).reshape(-1, 4)
    triangles = np.vstack([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    (low, high), clipped = band_colour_range(res)
    clim_kpa = clim_kpa or (low, high)
    fig, ax = plt.subplots(figsize=(10, 4.6), layout="constrained")
    cmap = matplotlib.colormaps["viridis"].with_extremes(under=BELOW_SCALE_COLOUR, over=ABOVE_SCALE_COLOUR)
    field = ax.tripcolor(mtri.Triangulation(pts_angle, pts_z, triangles), pts_p, shading="gouraud", cmap=cmap,
                         vmin=clim_kpa[0], vmax=clim_kpa[1])
    band_z = x[res.band_mask, 2]
    for z in (band_z.min(), band_z.max()):
        ax.axhline(z, color="w", lw=0.8, ls="--")
    ax.set_xlim(0, 360)
    ax.set_xticks(range(0, 361, 45))
    ax.set_xlabel("angle round the leg (deg)")
    ax.set_ylabel("height (mm)")
    ax.set_title(map_title(res), fontsize=10)
    label_directions(ax, res)
    bar = fig.colorbar(field, ax=ax, extend="both", pad=0.01, fraction=0.05)
    bar.set_label("local contact pressure, one unit cell (kPa)")
    # the footnote is the figure's (in its layout), so that the colour bar stays beside the map
    fig.supxlabel(f"dashed: the central band; colour scale from the band, {100 * clipped:.1f} % of the area "
                  f"(cut edges) outside it: {CLIPPED_NOTE}", x=0.01, ha="left", fontsize=FOOTNOTE_PT)
    return fig


def section_pressure(res):
    """The band's middle course round the leg (a stocking's: the course at its headline point B): (angle deg,
    arc length mm from angle 0, local pressure kPa, N kappa kPa) sorted by angle; N kappa is the uniform hoop
    tension of the leg's girth times the section's curvature there (0 where the section is concave and the
    fabric bridges). Along a stocking the course at B is the one within half its element height of B, and the
    tension is the local hoop balance's there (StockingResult.hoop_reference_kpa) times B's girth over 2 pi."""
    x = res.centred_positions_mm
    band = np.flatnonzero(res.band_mask)
    point = observables.headline_point(res)
    mesh = res.fabric.mesh
    z_mid = 0.5 * (x[band, 2].min() + x[band, 2].max()) if point is None else point["height_mm"]
    half = 0.5 * (mesh.element_height_mm if res.fabric.zone.uniform else mesh.node_height_mm[band])
    row = band[np.abs(x[band, 2] - z_mid) <= half + 1e-9]
    theta = np.arctan2(x[row, 1], x[row, 0]) % (2 * np.pi)
    order = np.argsort(theta)
    row, theta = row[order], theta[order]
    kappa = res.leg.curvature_per_mm(theta, x[row, 2])
    if res.laplace is not None:
        tension = res.laplace.hoop_tension_n_per_mm
    elif point is not None and hasattr(res, "hoop_reference_kpa"):  # a stocking: its local hoop balance at B
        tension = kpa_to_mpa(float(res.hoop_reference_kpa(z_mid)[0])) * point["girth_mm"] / (2 * np.pi)
    else:
        tension = np.nan  # a soft leg: no rigid reference
    n_kappa = mpa_to_kpa(tension) * np.maximum(kappa, 0.0)  # N/mm x 1/mm, in kPa
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(x[row, :2], axis=0), axis=1))])
    return np.degrees(theta), arc, res.local_pressure[row], n_kappa


def plot_section_pressure(res, path):
    """The pressure round the section at the band's middle (polar, over the section's outline) and against
    the angle with N kappa overlaid, the local form of Laplace's law on a convex section
    (section_pressure_figure)."""
    fig = section_pressure_figure(res)
    fig.savefig(path, dpi=PRINT_DPI)
    _pyplot().close(fig)


def section_pressure_figure(res):
    """The section plot's matplotlib figure; the anatomical directions labelled where the leg's orientation
    is known."""
    plt = _pyplot()
    angle, arc, p, n_kappa = section_pressure(res)
    fig = plt.figure(figsize=(11, 4.4), layout="constrained")
    polar = fig.add_subplot(1, 2, 1, projection="polar")
    theta = np.radians(angle)
    polar.plot(np.append(theta, theta[0]), np.append(p, p[0]), color="C0", label="FE, one unit cell")
    reference = "N kappa" + (" without the scene's items" if res.report.get("items") else "")
    polar.plot(np.append(theta, theta[0]), np.append(n_kappa, n_kappa[0]), color="k", ls="--", lw=0.9,
               label=reference)
    polar.set_title("pressure round the leg (kPa)", fontsize=10, pad=12)
    polar.tick_params(labelsize=8)
    label_directions(polar, res, polar=True)
    polar.legend(fontsize=8, loc="lower left", bbox_to_anchor=(-0.15, -0.15))
    ax = fig.add_subplot(1, 2, 2)
    ax.plot(angle, p, color="C0", label="FE, local pressure on one unit cell")
    ax.plot(angle, n_kappa, color="k", ls="--", lw=0.9, label=f"{reference} (uniform hoop tension x curvature)")
    headline, point = observables.headline_pressure_kpa(res), observables.headline_point(res)
    if headline is not None:
        where = "band mean" if point is None else f"band mean at {point['point']}"
        ax.axhline(headline, color="C1", lw=0.8, label=f"{where} {headline:.3f} kPa")
    ax.set_xlim(0, 360)
    ax.set_xticks(range(0, 361, 45))
    ax.set_xlabel("angle round the leg (deg, from the leg frame's x axis)")
    ax.set_ylabel("contact pressure (kPa)")
    secondary = ax.secondary_yaxis("right", functions=(kpa_to_mmhg, lambda v: v / kpa_to_mmhg(1.0)))
    secondary.set_ylabel("mmHg")
    ax.legend(fontsize=8)
    ax.set_title(map_title(res), fontsize=10)
    label_directions(ax, res)
    return fig


EXPORT_NAMES = ("result.json", "fabric.*", "leg.vtp", "yarns.vtp", "pressure_map.png", "pressure_unrolled.png",
                "pressure_section.png", "pressure_profile.png", "points.csv", "points.json", "tissue.vtu",
                "tissue_section.png")


def earlier_export(directory):
    """The files of an earlier export in `directory` (sorted), if any."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    return sorted({p for pattern in EXPORT_NAMES for p in directory.glob(pattern) if p.is_file()})


def check_export_folder(directory, *, overwrite=False):
    """InputError if `directory` holds an earlier export and `overwrite` is off."""
    found = earlier_export(directory)
    if found and not overwrite:
        names = ", ".join(p.name for p in found[:4]) + (", ..." if len(found) > 4 else "")
        raise InputError(f"export folder {directory} holds an earlier export ({names}); pass --overwrite "
                         "(overwrite=True) to replace it as a whole, or choose another folder")


def export(res, directory, *, formats=("vtu",), overwrite=False):
    """Write result.json (the summary and, under "scene", every input), fabric.<fmt> (vtu default; others
    through meshio), leg.vtp, yarns.vtp, pressure_map.png, pressure_unrolled.png and pressure_section.png
    into `directory`; for a stocking also pressure_profile.png, points.csv and points.json (its section: the course at B);
    on a soft leg tissue.vtu and tissue_section.png besides.
    All files are written in a temporary folder first and moved in only when every one succeeded; an
    earlier export there is refused, or with overwrite=True replaced as a whole (no stale files stay)."""
    import meshio

    check_export_folder(directory, overwrite=overwrite)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=directory, prefix=".export-"))
    try:
        (tmp / "result.json").write_text(json.dumps({**res.summary(), "scene": res.inputs(), "provenance": res.report.get("provenance") or provenance()}, indent=2))
        grid = fabric_grid(res)
        for fmt in formats:
            if fmt == "vtu":
                grid.save(tmp / "fabric.vtu")
            else:
                mesh = meshio.Mesh(
                    grid.points, [("quad", res.fabric.mesh.cells.T)],
                    point_data={k: np.asarray(v) for k, v in grid.point_data.items()},
                    cell_data={k: [np.asarray(v)] for k, v in grid.cell_data.items()},
                )
                try:
                    meshio.write(tmp / f"fabric.{fmt}", mesh)  # XDMF: light XML + heavy data in fabric.h5
                except Exception as exc:  # meshio's own errors: unknown format, cell type, ...
                    raise InputError(f"fabric format {fmt!r} cannot be written through meshio ({exc})") from None
        leg_surface(res).save(tmp / "leg.vtp")
        yarn_lines(res).save(tmp / "yarns.vtp")
        render_pressure_map(res, tmp / "pressure_map.png")
        plot_unrolled_map(res, tmp / "pressure_unrolled.png")
        if hasattr(res, "write_export_files"):  # a stocking: its profile along the leg and the measuring points
            res.write_export_files(tmp)
        if observables.headline_pressure_kpa(res) is not None or not observables.scene_kind(res).stocking:
            plot_section_pressure(res, tmp / "pressure_section.png")  # a stocking's: the course at B
        if getattr(res, "tissue", None) is not None:  # a soft leg: its tissue and the stress on a cross-section
            tissue_grid(res).save(tmp / "tissue.vtu")
            render_tissue_section(res, tmp / "tissue_section.png")
        for stale in earlier_export(directory):
            stale.unlink()
        written = []
        for f in sorted(tmp.iterdir()):
            target = directory / f.name
            f.replace(target)
            written.append(target)
        return written
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
