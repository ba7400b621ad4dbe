"""Pressure maps and files: pyvista meshes of a Result, VTK/meshio files and PNG pictures.

Rendering is off-screen (VTK's own path; pyvista's wheels need no display), so it runs on a
headless machine or CI.
"""

import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .errors import InputError
from .units import kpa_to_mmhg


def fabric_grid(res):
    """Deformed fabric as a pyvista UnstructuredGrid of quads, with point and cell data."""
    import pyvista as pv

    cells = res.fabric.mesh.cells.T  # (n_el, 4)
    grid = pv.UnstructuredGrid({pv.CellType.QUAD: cells}, res.positions_mm)
    grid.point_data["contact_pressure_kpa"] = res.contact_pressure_kpa
    grid.point_data["contact_pressure_mmhg"] = kpa_to_mmhg(res.contact_pressure_kpa)
    grid.cell_data["hoop_strain"] = res.element_fields["hoop_stretch"] - 1.0
    grid.cell_data["thickness_mm"] = res.element_fields["thickness_mm"]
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
    poly = pv.PolyData(res.positions_mm, lines=lines)
    poly.cell_data["yarn_force_n"] = res.yarn_force_n if res.yarn_force_n.size else np.zeros(len(pairs))
    poly.cell_data["yarn_strain"] = res.yarn_strain if res.yarn_strain.size else np.zeros(len(pairs))
    return poly


def leg_surface(res, *, points_around=360, margin_mm=5.0):
    """The rigid leg's surface over the fabric's height, with the contact pressure mapped onto it
    (each leg point takes the pressure of the nearest fabric node, like CPRESS on the master)."""
    import pyvista as pv
    from scipy.spatial import cKDTree

    x = res.positions_mm
    R = res.leg.radius_mm
    z = np.linspace(x[:, 2].min() - margin_mm, x[:, 2].max() + margin_mm,
                    max(2, int(round((np.ptp(x[:, 2]) + 2 * margin_mm) / res.fabric.mesh.element_height_mm)) + 1))
    theta = np.linspace(0.0, 2 * np.pi, points_around + 1)
    T, Z = np.meshgrid(theta, z, indexing="xy")
    surf = pv.StructuredGrid(R * np.cos(T), R * np.sin(T), Z)
    pts = surf.points
    tree = cKDTree(x)
    dist, idx = tree.query(pts)
    p = np.where(dist <= 2 * res.fabric.mesh.element_width_mm, res.contact_pressure_kpa[idx], 0.0)
    surf.point_data["contact_pressure_kpa"] = p
    surf.point_data["contact_pressure_mmhg"] = kpa_to_mmhg(p)
    return surf.extract_surface(algorithm="dataset_surface")


def to_pyvista(res):
    """MultiBlock with blocks 'fabric', 'yarns' and 'leg'."""
    import pyvista as pv

    return pv.MultiBlock({"fabric": fabric_grid(res), "yarns": yarn_lines(res), "leg": leg_surface(res)})


def add_pressure_leg(plotter, res, *, clim_kpa=None, scalar_bar=True):
    """Add the leg surface coloured by contact pressure (kPa) to a pyvista plotter, isometric view. The
    surface is unlit, so that a colour is its value on the colour bar wherever it is seen."""
    plotter.add_mesh(leg_surface(res), scalars="contact_pressure_kpa", cmap="viridis", clim=clim_kpa, lighting=False,
                     show_scalar_bar=scalar_bar,
                     scalar_bar_args={"title": "contact pressure (kPa)"} if scalar_bar else None)
    plotter.view_isometric()


def render_pressure_map(res, path, *, window_size=(1000, 800), clim_kpa=None):
    """Off-screen 3-D view of the leg coloured by contact pressure (kPa), with a colour bar."""
    import pyvista as pv

    plotter = pv.Plotter(off_screen=True, window_size=window_size)
    add_pressure_leg(plotter, res, clim_kpa=clim_kpa)
    plotter.screenshot(str(path))
    plotter.close()


def plot_unrolled_map(res, path, *, clim_kpa=None):
    """Matplotlib map of the nodal contact pressure against angle (deg) and height (mm)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = res.positions_mm
    angle = np.degrees(np.arctan2(x[:, 1], x[:, 0])) % 360.0
    fig, ax = plt.subplots(figsize=(9, 4))
    sc = ax.scatter(angle, x[:, 2], c=res.contact_pressure_kpa, s=4, cmap="viridis",
                    vmin=None if clim_kpa is None else clim_kpa[0], vmax=None if clim_kpa is None else clim_kpa[1])
    ax.set_xlabel("angle (deg)")
    ax.set_ylabel("height (mm)")
    ax.set_xlim(0, 360)
    ax.set_title(f"{res.fabric.zone.name}, leg perimeter {res.perimeter_mm:g} mm: "
                 f"band mean {res.mean_pressure_kpa:.3f} kPa")
    fig.colorbar(sc, ax=ax, label="contact pressure (kPa)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


EXPORT_NAMES = ("result.json", "fabric.*", "leg.vtp", "yarns.vtp", "pressure_map.png", "pressure_unrolled.png")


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
    through meshio), leg.vtp, yarns.vtp, pressure_map.png and pressure_unrolled.png into `directory`.
    All files are written in a temporary folder first and moved in only when every one succeeded; an
    earlier export there is refused, or with overwrite=True replaced as a whole (no stale files stay)."""
    import meshio

    check_export_folder(directory, overwrite=overwrite)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=directory, prefix=".export-"))
    try:
        (tmp / "result.json").write_text(json.dumps({**res.summary(), "scene": res.inputs()}, indent=2))
        grid = fabric_grid(res)
        for fmt in formats:
            if fmt == "vtu":
                grid.save(tmp / "fabric.vtu")
            else:
                mesh = meshio.Mesh(
                    res.positions_mm, [("quad", res.fabric.mesh.cells.T)],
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
