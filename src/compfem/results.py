"""Result of an equilibrium solve: pressure field, band statistics, Laplace reference, report."""

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import observables
from .errors import InputError
from .mesh import BAND_LENGTH_MM  # the paper's band: the central 30 mm of the 50 mm tube
from .units import kpa_to_mmhg



def _window_size_mm(window_mm):
    """(width, height) mm of a window given as two positive finite numbers; InputError otherwise."""
    try:
        width, height = (float(v) for v in window_mm)
    except (TypeError, ValueError):
        raise InputError(f"window_mm must be (width, height) in mm of skin, got {window_mm!r}") from None
    for name, value in (("width", width), ("height", height)):
        if not (np.isfinite(value) and 0.0 < value <= 1e3):
            raise InputError(f"window_mm {name} must be in (0, 1000] mm of skin, got {value!r}")
    return width, height


def weighted_mean_std(values, weights):
    """Weighted mean and standard deviation; (0, 0) for an empty set."""
    w = np.asarray(weights, float)
    if w.size == 0 or w.sum() <= 0:
        return 0.0, 0.0
    mean = float(np.sum(w * values) / w.sum())
    return mean, float(np.sqrt(np.sum(w * (values - mean) ** 2) / w.sum()))


@dataclass
class Result:
    """Equilibrium of a fabric tube on a leg, laid out on the whole tube (also for a sector solve).

    What `solve`, `sweep` and `slide` return. The band statistics are over the central
    ``BAND_LENGTH_MM`` of the fabric in whole turns of the helix (on a tube too short for it,
    ``band_length_mm``: what keeps one helix rise per turn plus two courses clear of each cut edge),
    weighted by the current tributary area: the band mean is the
    band's total normal force over its area, nodes out of contact counting with zero pressure. Each
    inlay yarn presses as a line load, so a nodal pressure grows without bound as the mesh is refined;
    the distribution (std, min, max, percentiles, maps) is of the local pressure on a physical window
    instead: the normal force over the area of one unit cell of the fabric centred on each node
    (`local_pressure_kpa`), which converges. (The paper averages compressive CPRESS values only; where
    every band node touches, as at refine 1, the two are the same.)

    Parameters
    ----------
    fabric : Fabric or Stocking
        The fabric solved.
    leg : Leg
        The leg it was solved on.
    positions_mm : numpy.ndarray
        (n_nodes, 3) deformed positions (mm).
    contact_pressure_kpa : numpy.ndarray
        (n_nodes,) normal contact force over the node's area on the leg (kPa; 0 off the leg).
    nodal_area_mm2 : numpy.ndarray
        (n_nodes,) the node's tributary area on the leg (mm^2).
    yarn_force_n : numpy.ndarray
        (n_connectors,) axial force of each inlay-yarn connector (N), in the order of `connector_nodes`.
    yarn_strain : numpy.ndarray
        (n_connectors,) engineering strain of each connector (dimensionless).
    element_fields : dict
        Per element: "hoop_stretch", "axial_stretch", "area_stretch" (dimensionless, 1 = relaxed) and
        "thickness_mm" (mm), element means.
    laplace : UniformState or None
        The exact hoop balance of a uniform zone (see `uniform_state`); None along a stocking.
    converged : bool
        Whether the solve converged (a Result is only returned converged).
    extrapolated : bool
        A yarn strain went past the curve's data, continued linearly (extrapolate="linear").
    report : dict, optional
        What was solved and how: "model" (kind and reason), load steps, "estimate", "wall_time_s", ...
    history : SlideHistory, optional
        An explicit slide's history; None for a static solve.
    friction_force_n : numpy.ndarray, optional
        With friction, the leg's (hoop, axial) tangential force per node (N), shape (n_nodes, 2); None
        without friction or on a sector.
    warnings : list of str, optional
        Implausible inputs or results, naming the likely mistake (compfem.plausibility).

    See Also
    --------
    solve : What returns it.

    Examples
    --------
    >>> import compfem as cf
    >>> res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(perimeter_mm=230))
    >>> print(f"{res.mean_pressure_kpa:.2f} kPa = {res.mean_pressure_mmhg:.1f} mmHg")
    2.20 kPa = 16.5 mmHg
    >>> res.summary()["compression_classes"]
    {'fr': '2', 'ral': None, 'uk': 'I'}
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
    def band_length_mm(self):
        """Length (mm, knitted) of the central band the pressure is read on.

        BAND_LENGTH_MM, or on a tube too short for it what keeps the cut edges' zone clear
        (mesh.read_band_mm; the result warns of it).
        """
        return self.fabric.mesh.read_band_mm(BAND_LENGTH_MM)

    @cached_property
    def band_mask(self):
        """The central band's nodes (a probe's dome left out: the band is the fabric's own pressure)."""
        band = self.fabric.mesh.band_nodes(self.band_length_mm)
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
        """Per node band weights: 1 inside the band, 1/2 on a column's end nodes inside the tube, 0 outside.

        The trapezoid rule along the tube: a band that ends on an inlay course then counts that course's
        line load over the area it carries, at any refinement (dimensionless weights).
        """
        if self.probe_cover is None:
            return self.weights_in_band(self.band_mask)
        weights = self.weights_in_band(self.fabric.mesh.band_nodes(self.band_length_mm))
        weights[self.probe_cover] = 0.0
        return weights

    def weights_in_band(self, band):
        """Give the trapezoid weights of `band_weights` for any band of nodes.

        Parameters
        ----------
        band : numpy.ndarray of bool
            Mask over the nodes.

        Returns
        -------
        numpy.ndarray
            Per node: 1 inside, 1/2 on each column's end nodes inside the tube, 0 outside (dimensionless).
        """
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
        """Pressure (kPa) on a window round each node: the window's normal force over its area on the leg.

        Parameters
        ----------
        window_mm : (width, height) in mm, optional
            A sensor's footprint on the leg: mm of skin round the leg and along it, on the deformed fabric
            (a 5 mm window covers 5 / 1.55 mm of knitted fabric at hoop stretch 1.55). None: one unit cell
            of the fabric (its knitted size, `cell_window_mm`), as the band's statistics use.

        Returns
        -------
        ndarray (n_nodes,), kPa
            With a window given: its normal force over its area averaged over the window's placements within
            one unit cell of the node (the force spread over each cell, then integrated over the window). The
            inlay yarns press as lines one course apart, so a box held at one spot reads the courses it happens
            to hold (a 5 mm box 7 or 8 of the 7.3 courses on the paper ankle: 2.105 to 2.378 kPa on the uniform
            2.2010 at refine 4, -4 % to +8 %); placed anywhere within a cell, as no sensor is placed finer, it
            reads their mean: on a uniform cylinder the hoop balance for any window size and refinement.
        """
        if window_mm is None:
            return self._window_pressure_kpa(*self.fabric.mesh.window_filters(*self.cell_window_mm))
        width, height = _window_size_mm(window_mm)
        mesh = self.fabric.mesh
        hoop, axial = self.stretch_on_leg
        cell = mesh.window_filters(*self.cell_window_mm)
        window = mesh.window_filters(width / hoop, height / axial)  # the window in knitted mm at each node
        return self._window_pressure_kpa(*cell, *window)

    def _window_pressure_kpa(self, *filters):
        """The force over the area (kPa) of the nodal forces and areas passed through the filters in turn."""
        force, area = self.contact_pressure_kpa * self.nodal_area_mm2, self.nodal_area_mm2
        for f in filters:
            force, area = f @ force, f @ area
        return force / np.maximum(area, 1e-300)

    @cached_property
    def stretch_on_leg(self):
        """(hoop, axial) stretch of the fabric on the leg at each node (dimensionless).

        The deformed length on the skin per knitted length round the leg (the node's area on the leg over its
        knitted area, over the axial stretch) and along it (its elements' mean axial stretch).
        """
        mesh = self.fabric.mesh
        cells = mesh.cells.ravel()
        count = np.bincount(cells, minlength=mesh.n_nodes)
        field = self.element_fields["axial_stretch"]
        axial = np.bincount(cells, np.repeat(field[None, :], 4, axis=0).ravel(), minlength=mesh.n_nodes) / np.maximum(count, 1)
        return self.nodal_area_mm2 / (mesh.reference_nodal_area_mm2 * axial), axial

    @property
    def cell_window_on_leg_mm(self):
        """The default window (one unit cell) on the leg, (width, height) in mm.

        Its mean width round the leg and height along it over the band's nodes.
        """
        band = self.band_mask
        return tuple(float(np.mean((size * stretch)[band])) for size, stretch in zip(self.cell_window_mm, self.stretch_on_leg))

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
        """Give an area-weighted percentile of the band's local pressures (one unit cell).

        Parameters
        ----------
        percent : float
            The percentile, 0 to 100 (dimensionless).

        Returns
        -------
        float
            The pressure (kPa).
        """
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
        """Node positions (n, 3) mm about their height's section centre (positions_mm on a straight leg).

        What angles round the leg are measured in.
        """
        return self.positions_mm if self.leg is None else self.leg.to_local(self.positions_mm)

    @property
    def band_max_location(self):
        """Where the band's largest local pressure is (angle deg, height mm, point mm, node).

        Angle round the leg (deg, from its x axis, counter-clockwise), height (mm) in the leg's frame,
        the point (mm) in the input frame and the node's index.
        """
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
        """Area-weighted standard deviation of the band's local pressure (one unit cell), kPa."""
        return self._stats(self.band_weights)[1]

    @property
    def contact_std_pressure_kpa(self):
        """Standard deviation over the whole contact area (not just the band)."""
        return self._stats(np.ones(len(self.band_mask)), touching_only=True)[1]

    @property
    def mean_pressure_mmhg(self):
        """The band mean pressure, mmHg."""
        return kpa_to_mmhg(self.mean_pressure_kpa)

    @property
    def std_pressure_mmhg(self):
        """The band's standard deviation of the local pressure, mmHg."""
        return kpa_to_mmhg(self.std_pressure_kpa)

    @property
    def laplace_pressure_kpa(self):
        """The exact hoop balance (kPa) of a uniform zone; None along a stocking (see its points)."""
        return None if self.laplace is None else self.laplace.pressure_kpa

    @property
    def laplace_pressure_mmhg(self):
        """The exact hoop balance (mmHg) of a uniform zone; None along a stocking."""
        return None if self.laplace is None else kpa_to_mmhg(self.laplace_pressure_kpa)

    @property
    def perimeter_mm(self):
        """The leg's girth where the fabric's centre sits (mm)."""
        return self.leg.perimeter_mm

    @property
    def hoop_strain(self):
        """Mean hoop strain (engineering) of the band's elements."""
        hoop = self.element_fields["hoop_stretch"]
        z = self.fabric.mesh.material_coordinates[1][self.fabric.mesh.cells].mean(axis=0)
        band = self.fabric.mesh.band_nodes(self.band_length_mm)
        zb = self.fabric.mesh.material_coordinates[1][band]
        sel = (z >= zb.min()) & (z <= zb.max())
        return float(hoop[sel].mean() - 1.0)

    def to_pyvista(self):
        """Build a pyvista MultiBlock of the result, for plotting.

        Returns
        -------
        pyvista.MultiBlock
            The deformed "fabric", the "yarns" and the "leg" with its pressure map (kPa).
        """
        from .export import to_pyvista

        return to_pyvista(self)

    def export(self, directory, *, formats=("vtu",), overwrite=False):
        """Write result.json, fabric files, leg.vtp, yarns.vtp and PNG maps into a folder, all or nothing.

        result.json holds the summary and, under "scene", every input. For a stocking pressure_profile.png,
        points.csv and points.json replace the section plot; on a soft leg tissue.vtu and
        tissue_section.png are added.

        Parameters
        ----------
        directory : str or path-like
            The folder (created if missing).
        formats : tuple of str, optional
            The fabric's formats: "vtu" (default) and any meshio writes (e.g. "xdmf").
        overwrite : bool, optional
            Replace an earlier export in the folder as a whole (no stale files stay).

        Returns
        -------
        list of pathlib.Path
            The files written.

        Raises
        ------
        InputError
            An earlier export there without overwrite, or a format meshio cannot write.
        """
        from .export import export

        return export(self, directory, formats=formats, overwrite=overwrite)

    def report_html(self, path):
        """Write this result's design report: one self-contained HTML file (compfem.report).

        Parameters
        ----------
        path : str or Path
            the .html file to write (replaced atomically)

        Returns
        -------
        Path
            the file written
        """
        from .report import report_html

        return report_html(self, path)

    def inputs(self):
        """Return every input of this result in the scene-file layout, so that it can be re-run.

        The yarn curve's data and hash are included: ``compfem solve result.json`` (or
        scene.build_scene) re-runs it.

        Returns
        -------
        dict
            The scene's tables and "compfem_version".
        """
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

    @property
    def range_checked_yarn_strain(self):
        """The yarn strains the curve's data range is checked on (dimensionless).

        All of them on a single zone; a stocking leaves out its cut edges' (graduation.StockingResult).
        """
        return np.asarray(self.yarn_strain, float)

    def yarn_past_data(self):
        """List the zones whose inlay-yarn strain went past their curve's data (extrapolate="linear").

        Returns
        -------
        dict
            {zone name: {"max_strain", "data_end_strain" (dimensionless), "source"}}; {} where none did.
        """
        strain = self.range_checked_yarn_strain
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
        """Return the headline numbers as a JSON-ready dict.

        The values of every observable that applies to this result's scene (compfem.observables), and of
        the on-request ones named in `include`.

        Parameters
        ----------
        include : tuple of str, optional
            Names of on-request observables to add.

        Returns
        -------
        dict
            E.g. mean_pressure_kpa (kPa), mean_pressure_mmhg (mmHg), laplace_pressure_kpa (kPa),
            compression_classes, max_yarn_strain, model, warnings; a stocking's points and profile.
        """
        return observables.summary(self, include)


@dataclass
class SoftLegResult(Result):
    """A Result on a soft leg, with the tissue's state: what `solve` returns for a SoftLeg.

    Parameters
    ----------
    fabric : Fabric or Stocking
        The fabric solved.
    leg : Leg
        The leg it was solved on.
    positions_mm : numpy.ndarray
        (n_nodes, 3) deformed positions (mm).
    contact_pressure_kpa : numpy.ndarray
        (n_nodes,) nodal contact pressure (kPa).
    nodal_area_mm2 : numpy.ndarray
        (n_nodes,) tributary areas on the leg (mm^2).
    yarn_force_n : numpy.ndarray
        (n_connectors,) inlay-yarn forces (N).
    yarn_strain : numpy.ndarray
        (n_connectors,) inlay-yarn strains (dimensionless).
    element_fields : dict
        Per-element stretches (dimensionless) and thickness_mm (mm).
    laplace : UniformState or None
        The exact hoop balance of a uniform zone; None along a stocking.
    converged : bool
        Whether the solve converged.
    extrapolated : bool
        A yarn strain went past the curve's data.
    report : dict, optional
        What was solved and how.
    history : SlideHistory, optional
        An explicit slide's history.
    friction_force_n : numpy.ndarray, optional
        With friction, the leg's (hoop, axial) tangential force per node (N), shape (n_nodes, 2); None without.
    warnings : list of str, optional
        Implausible inputs or results.
    tissue : TissueBody, optional
        The tissue's mesh and law.
    tissue_displacement_mm : numpy.ndarray, optional
        (n_tissue_nodes, 3) tissue displacements (mm).
    rigid : Result, optional
        The Result on the rigid skin the solve started from.
    """

    tissue: object = None
    tissue_displacement_mm: np.ndarray | None = None
    rigid: object = None

    def with_tissue(self, body, displacement_mm, rigid, tissue_report):
        """Attach the tissue's state to this result (the soft solver calls it).

        Parameters
        ----------
        body : TissueBody
            The tissue's mesh and law.
        displacement_mm : numpy.ndarray
            (n_tissue_nodes, 3) tissue displacements (mm).
        rigid : Result
            The result on the rigid skin.
        tissue_report : dict
            The tissue solve's report.

        Returns
        -------
        SoftLegResult
            self, with the leg's warnings first.
        """
        self.tissue, self.tissue_displacement_mm, self.rigid = body, displacement_mm, rigid
        self.report["tissue"] = tissue_report
        self.warnings = list(self.leg.warnings()) + list(self.warnings)
        return self

    @property
    def tissue_positions_mm(self):
        """Deformed tissue node positions (n_tissue_nodes, 3) (mm)."""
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
        """Tabulate the tissue stress by depth under the band, ring by ring from the skin.

        Returns
        -------
        list of tuple
            Per radial ring of elements, skin first: (depth below the skin at its middle (mm, mean over the
            section), mean hydrostatic stress (kPa), mean von Mises stress (kPa)) over the elements under the
            band.
        """
        mesh = self.tissue.mesh
        _, hydro, mises = self.tissue_stresses_kpa
        n_r = mesh.shape[2] - 1
        ring = np.arange(mesh.n_elements) % n_r
        X = mesh.nodes_mm[mesh.elements].mean(axis=1)
        under = np.ones(mesh.n_elements, bool)
        if not mesh.plane_strain:
            band = self.fabric.mesh.band_nodes(self.band_length_mm)
            z = self.positions_mm[band, 2]
            under = (X[:, 2] >= z.min()) & (X[:, 2] <= z.max())
        depth = np.mean(mesh.tissue_depth_mm) * (1.0 - (np.arange(n_r) + 0.5) / n_r)
        rows = []
        for i in range(n_r - 1, -1, -1):
            sel = (ring == i) & under
            rows.append((float(depth[i]), float(hydro[sel].mean()), float(mises[sel].mean())))
        return rows

    def summary(self, *, compare_rigid=False, include=()):
        """Return the headline numbers as `Result.summary` does, optionally beside the rigid skin's.

        Parameters
        ----------
        compare_rigid : bool, optional
            Add rigid_leg_pressure_kpa (kPa: the same fabric on the skin held rigid).
        include : tuple of str, optional
            Names of on-request observables to add.

        Returns
        -------
        dict
            The summary, with the tissue's figures (indentation mm, stresses kPa).
        """
        return super().summary(include=(*include, "rigid_leg") if compare_rigid else include)
