"""Result of an equilibrium solve: pressure field, band statistics, Laplace reference, report."""

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import observables
from .units import kpa_to_mmhg

BAND_LENGTH_MM = 30.0  # the paper evaluates pressure on the central 30 mm of the 50 mm tube


def weighted_mean_std(values, weights):
    """Weighted mean and standard deviation; (0, 0) for an empty set."""
    w = np.asarray(weights, float)
    if w.size == 0 or w.sum() <= 0:
        return 0.0, 0.0
    mean = float(np.sum(w * values) / w.sum())
    return mean, float(np.sqrt(np.sum(w * (values - mean) ** 2) / w.sum()))


@dataclass
class Result:
    """Equilibrium of a fabric tube on a rigid leg (laid out on the whole tube, also for a sector solve).

    Per node (fabric.mesh.n_nodes):
      positions_mm (n, 3)          deformed positions, mm
      contact_pressure_kpa (n,)    normal contact force over the node's area on the leg, kPa (0 off the leg)
      nodal_area_mm2 (n,)          the node's tributary area on the leg, mm^2
    Per element (fabric.mesh.n_elements): element_fields, a dict of
      hoop_stretch, axial_stretch, area_stretch   stretches (1 = relaxed), element means
      thickness_mm                                 current thickness, mm
    Per connector (len(connector_nodes), one inlay-yarn segment on a cell's lower edge):
      yarn_force_n, yarn_strain    axial force (N) and engineering strain of each connector
      connector_nodes (m, 2)       the node pair of each connector
    Scalars: laplace (hoop.UniformState, the exact hoop balance), converged, extrapolated (a yarn
    strain past the curve's data, continued linearly), report (what was solved and how), history (an
    explicit slide's SlideHistory), warnings (implausible inputs or results), friction_force_n (with
    friction, the leg's (hoop, axial) tangential force per node, N; None without).

    The band statistics are over the central `BAND_LENGTH_MM` of the fabric, weighted by the current
    tributary area: the band mean is the band's total normal force over its area, nodes out of
    contact counting with zero pressure. Each inlay yarn presses as a line load, so a nodal pressure
    grows without bound as the mesh is refined; the distribution (std, min, max, percentiles, maps)
    is of the local pressure on a physical window instead: the normal force over the area of one
    unit cell of the fabric centred on each node (`local_pressure_kpa`), which converges. (The paper averages compressive CPRESS values only; where
    every band node touches, as at refine 1, the two are the same. With finer meshes the nodes between
    inlay courses may lift, and a mean over touching nodes only would then depend on the active set.)
    """

    fabric: object
    leg: object
    positions_mm: np.ndarray
    contact_pressure_kpa: np.ndarray
    nodal_area_mm2: np.ndarray
    yarn_force_n: np.ndarray
    yarn_strain: np.ndarray
    element_fields: dict
    laplace: object  # laplace.UniformState
    converged: bool
    extrapolated: bool
    report: dict = field(default_factory=dict)
    history: object = None  # SlideHistory of an explicit slide (solvers.explicit), else None
    #: with friction on a whole tube: the leg's tangential force on each node (n, 2) N, (hoop, axial)
    friction_force_n: np.ndarray | None = None
    warnings: list = field(default_factory=list)  # implausible inputs or results (compfem.plausibility)

    # -- band and contact statistics -------------------------------------------------------------
    @cached_property
    def probe_footprint(self):
        """The nodes over a probe's footprint (a boolean mask), or None on a leg without a probe."""
        footprint = getattr(self.leg, "footprint", None)
        return None if footprint is None else footprint(self.positions_mm)

    @cached_property
    def probe_cover(self):
        """The nodes over a probe's whole dome (its footprint and a lens's rim), or None without a probe."""
        covered = getattr(self.leg, "covered", None)
        return None if covered is None else covered(self.positions_mm)

    @cached_property
    def band_mask(self):
        """The central band's nodes (a probe's dome left out: the band is the fabric's own pressure)."""
        band = self.fabric.mesh.band_nodes(BAND_LENGTH_MM)
        return band if self.probe_cover is None else band & ~self.probe_cover

    @property
    def probe_reading_kpa(self):
        """What the probe on the leg reads (kPa; compfem.probe), or None without one."""
        from .probe import probe_reading_kpa

        return probe_reading_kpa(self)

    @property
    def contact(self):
        """True if any node presses on the leg."""
        return bool(np.any(self.contact_pressure_kpa > 0))

    @cached_property
    def band_weights(self):
        """Per node: 1 inside the band, 1/2 on its first and last node of each element column where the
        band ends inside the tube (the trapezoid rule along the tube: a band that ends on an inlay course
        then counts that course's line load over the area it carries, at any refinement), 0 outside."""
        if self.probe_cover is None:
            return self.weights_in_band(self.band_mask)
        weights = self.weights_in_band(self.fabric.mesh.band_nodes(BAND_LENGTH_MM))
        weights[self.probe_cover] = 0.0
        return weights

    def weights_in_band(self, band):
        """The trapezoid weights of `band_weights` for any band of nodes (a boolean mask)."""
        mesh = self.fabric.mesh
        Z = mesh.material_coordinates[1]
        column = mesh.node_columns % mesh.columns
        nodes = np.flatnonzero(band)
        order = nodes[np.lexsort((Z[nodes], column[nodes]))]
        starts = np.flatnonzero(np.diff(column[order], prepend=-1))
        ends = np.append(starts[1:] - 1, len(order) - 1)
        w = band.astype(float)
        ends = np.concatenate([order[starts], order[ends]])
        rows = mesh.node_rows[ends]
        inside = (rows > 0) & (rows < mesh.element_rows)  # the tube's own edges already have half areas
        w[ends[inside]] = 0.5
        return w

    def _stats(self, weights, *, touching_only=False, local=True):
        """(mean, std) of the local (one unit cell) or the nodal pressure, weighted by the nodal area times
        `weights` (per node; 0 leaves a node out)."""
        p = self.local_pressure if local else self.contact_pressure_kpa
        sel = (weights > 0) & (p > 0) if touching_only else weights > 0
        return weighted_mean_std(p[sel], weights[sel] * self.nodal_area_mm2[sel])

    def local_pressure_kpa(self, window_mm=None):
        """Pressure (kPa) on a window round each node: the window's normal force over its area on the
        leg. window_mm (width round the leg, height along it) in the fabric's material frame; default
        one unit cell (at refine 1 that is each node's own area, the nodal pressure)."""
        mesh = self.fabric.mesh
        width, height = window_mm or self.cell_window_mm
        around, along = mesh.window_filters(width, height)
        force = self.contact_pressure_kpa * self.nodal_area_mm2
        return along @ (around @ force) / np.maximum(along @ (around @ self.nodal_area_mm2), 1e-300)

    @property
    def cell_window_mm(self):
        """The default window of the local pressure: one unit cell where each node lies (mm, around and along)."""
        mesh = self.fabric.mesh
        return mesh.node_width_mm * mesh.refine, mesh.node_height_mm * mesh.refine

    @cached_property
    def local_pressure(self):
        """local_pressure_kpa() on the default window (one unit cell), kPa per node."""
        return self.local_pressure_kpa()

    @property
    def connector_nodes(self):
        """(n_connectors, 2) node indices of each inlay-yarn connector (the order of yarn_force_n)."""
        return self.fabric.mesh.connectors

    def band_pressure_percentile_kpa(self, percent):
        """The area-weighted percentile (0-100) of the band's local pressures (one unit cell), kPa."""
        band = self.band_mask
        p, w = self.local_pressure[band], self.nodal_area_mm2[band]
        order = np.argsort(p)
        cumulative = np.cumsum(w[order]) / w.sum()
        return float(np.interp(percent / 100.0, cumulative - 0.5 * w[order] / w.sum(), p[order]))

    @property
    def band_max_pressure_kpa(self):
        """The largest local pressure (one unit cell) in the band, kPa."""
        return float(self.local_pressure[self.band_mask].max())

    @property
    def band_min_pressure_kpa(self):
        """The smallest local pressure (one unit cell) in the band, kPa."""
        return float(self.local_pressure[self.band_mask].min())

    @cached_property
    def centred_positions_mm(self):
        """Node positions (n, 3) mm about their height's section centre (positions_mm on a straight leg):
        what angles round the leg are measured in."""
        return self.positions_mm if self.leg is None else self.leg.to_local(self.positions_mm)

    @property
    def band_max_location(self):
        """Where the band's largest local pressure is: angle round the leg (deg, from its x axis,
        counter-clockwise), height (mm) in the leg's frame, and the point (mm) in the input frame."""
        band = np.flatnonzero(self.band_mask)
        node = band[np.argmax(self.local_pressure[band])]
        x, centred = self.positions_mm[node], self.centred_positions_mm[node]
        return {"angle_deg": float(np.degrees(np.arctan2(centred[1], centred[0])) % 360.0), "height_mm": float(x[2]),
                "point_mm": self.leg.to_input_frame(x[None, :])[0].tolist(), "node": int(node)}

    @property
    def band_contact_fraction(self):
        """Fraction of the band's area in contact (pressure > 0)."""
        band = self.band_mask
        area = self.nodal_area_mm2[band]
        return float(area[self.contact_pressure_kpa[band] > 0].sum() / max(area.sum(), 1e-300))

    @property
    def mean_pressure_kpa(self):
        """The band's total normal force over its area on the leg, kPa."""
        return self._stats(self.band_weights, local=False)[0]

    @property
    def std_pressure_kpa(self):
        return self._stats(self.band_weights)[1]

    @property
    def contact_std_pressure_kpa(self):
        """Standard deviation over the whole contact area (not just the band)."""
        return self._stats(np.ones(len(self.band_mask)), touching_only=True)[1]

    @property
    def mean_pressure_mmhg(self):
        return kpa_to_mmhg(self.mean_pressure_kpa)

    @property
    def std_pressure_mmhg(self):
        return kpa_to_mmhg(self.std_pressure_kpa)

    @property
    def laplace_pressure_kpa(self):
        """The exact hoop balance (kPa) of a uniform zone; None along a stocking (see its points)."""
        return None if self.laplace is None else self.laplace.pressure_kpa

    @property
    def laplace_pressure_mmhg(self):
        return None if self.laplace is None else kpa_to_mmhg(self.laplace_pressure_kpa)

    @property
    def perimeter_mm(self):
        return self.leg.perimeter_mm

    @property
    def hoop_strain(self):
        """Mean hoop strain (engineering) of the band's elements."""
        hoop = self.element_fields["hoop_stretch"]
        z = self.fabric.mesh.material_coordinates[1][self.fabric.mesh.cells].mean(axis=0)
        band = self.fabric.mesh.band_nodes(BAND_LENGTH_MM)
        zb = self.fabric.mesh.material_coordinates[1][band]
        sel = (z >= zb.min()) & (z <= zb.max())
        return float(hoop[sel].mean() - 1.0)

    def to_pyvista(self):
        """pyvista MultiBlock with the deformed 'fabric', the 'yarns' and the 'leg' with its pressure map."""
        from .export import to_pyvista

        return to_pyvista(self)

    def export(self, directory, *, formats=("vtu",), overwrite=False):
        """Write result.json, fabric files, leg.vtp, yarns.vtp and PNG maps into `directory` (atomic)."""
        from .export import export

        return export(self, directory, formats=formats, overwrite=overwrite)

    def inputs(self):
        """Every input of this result in the scene-file layout (compfem.scene), the yarn curve's data and
        hash included, so that `compfem solve result.json` (or scene.build_scene) re-runs it."""
        from .version import __version__
        from .scene import scene_tables

        report = self.report
        requested = report.get("model", {}).get("reason") == "full model requested"  # else "auto" chose it
        return {"compfem_version": __version__,
                **scene_tables(self.fabric, self.leg, extrapolate=report.get("extrapolate"),
                               free_z=report.get("free_z", False), contact_surface=report.get("contact_surface", "midsurface"),
                               axial_stretch=report.get("axial_stretch", 1.0), model="full" if requested else "auto",
                               options=report.get("options", {}), points_mm=getattr(self, "point_heights_mm", None)),
                **({"item": report["items"]} if report.get("items") else {})}

    def yarn_past_data(self):
        """{zone name: {"max_strain", "data_end_strain", "source"}} of each zone whose inlay yarn strain went past
        its yarn curve's data (extrapolated, extrapolate='linear'); {} where none did."""
        strain = np.asarray(self.yarn_strain, float)
        if not self.extrapolated or not strain.size:
            return {}
        fabric = self.fabric
        names = [z.name for z in fabric.zones] if not fabric.zone.uniform else [fabric.zone.name]
        courses = fabric.mesh.connector_courses
        groups = (fabric.material_groups(courses) if len(courses) == len(strain)
                  else [(0, None, fabric.yarn, np.ones(len(strain), bool))])
        out = {}
        for k, _, yarn, mask in groups:
            if yarn is None or not np.any(mask):
                continue
            if yarn.past_data(strain[mask]):
                out[names[k]] = {"max_strain": float(np.max(strain[mask])), "data_end_strain": float(yarn.max_strain),
                                 "source": yarn.source}
        return out

    def summary(self, *, include=()):
        """Plain dict of the headline numbers (JSON-ready): the values of every observable that applies to
        this result's scene (compfem.observables), and of the on-request ones named in `include`."""
        return observables.summary(self, include)


@dataclass
class SoftLegResult(Result):
    """A Result on a soft leg (legs.SoftLeg), with the tissue's state: `tissue` (tissue.TissueBody),
    `tissue_displacement_mm` (nodes, 3), `rigid` (the Result on the rigid skin the solve started from)."""

    tissue: object = None
    tissue_displacement_mm: np.ndarray | None = None
    rigid: object = None

    def with_tissue(self, body, displacement_mm, rigid, tissue_report):
        self.tissue, self.tissue_displacement_mm, self.rigid = body, displacement_mm, rigid
        self.report["tissue"] = tissue_report
        self.warnings = list(self.leg.warnings()) + list(self.warnings)
        return self

    @property
    def tissue_positions_mm(self):
        return self.tissue.mesh.nodes_mm + self.tissue_displacement_mm

    @cached_property
    def skin_indentation_mm(self):
        """Inward radial displacement (mm) of each skin node, about the leg's axis (negative: outward)."""
        mesh = self.tissue.mesh
        X = mesh.nodes_mm[mesh.skin_nodes, :2]
        e_r = X / np.linalg.norm(X, axis=1)[:, None]
        return -np.einsum("ni,ni->n", self.tissue_displacement_mm[mesh.skin_nodes, :2], e_r)

    @property
    def max_indentation_mm(self):
        """Largest inward radial displacement of the skin (mm)."""
        return float(self.skin_indentation_mm.max())

    @cached_property
    def tissue_stresses_kpa(self):
        """(Cauchy stress (e, 3, 3), hydrostatic (e,), von Mises (e,)) per tissue element, kPa."""
        return self.tissue.stresses_kpa(self.tissue_displacement_mm)

    @property
    def rigid_leg_pressure_kpa(self):
        """The band mean (kPa) of the same fabric on the rigid skin."""
        return self.rigid.mean_pressure_kpa

    def stress_at_depth_kpa(self):
        """Per radial ring of elements, skin first: (depth below the skin at its middle (mm, mean over the
        section), mean hydrostatic stress, mean von Mises stress (kPa)) over the elements under the band."""
        mesh = self.tissue.mesh
        _, hydro, mises = self.tissue_stresses_kpa
        n_r = mesh.shape[2] - 1
        ring = np.arange(mesh.n_elements) % n_r
        X = mesh.nodes_mm[mesh.elements].mean(axis=1)
        under = np.ones(mesh.n_elements, bool)
        if not mesh.plane_strain:
            band = self.fabric.mesh.band_nodes(BAND_LENGTH_MM)
            z = self.positions_mm[band, 2]
            under = (X[:, 2] >= z.min()) & (X[:, 2] <= z.max())
        depth = np.mean(mesh.tissue_depth_mm) * (1.0 - (np.arange(n_r) + 0.5) / n_r)
        rows = []
        for i in range(n_r - 1, -1, -1):
            sel = (ring == i) & under
            rows.append((float(depth[i]), float(hydro[sel].mean()), float(mises[sel].mean())))
        return rows

    def summary(self, *, compare_rigid=False, include=()):
        """Result.summary; compare_rigid adds rigid_leg_pressure_kpa (the same fabric on the skin held rigid)."""
        return super().summary(include=(*include, "rigid_leg") if compare_rigid else include)
