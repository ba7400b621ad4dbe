"""Helical periodic tube mesh in material coordinates (S around, Z along) and connector topology.

The tube is a flat strip, a scikit-fem ``MeshQuad`` in (S, Z), with its seam identified: the end of
element row j (S = P0) is joined to the start of row j + helices * refine. Each inlay row therefore
climbs `helices` courses per turn, and the element columns are parallelograms sheared by that pitch.
The reference metric is the identity in (S, Z): the relaxed tube is isometric to the strip.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import skfem

from .errors import InputError, check_whole
from .knit import Zone

MAX_REFINE = 16
BAND_LENGTH_MM = 30.0  # the paper evaluates pressure on the central 30 mm of the 50 mm tube


def check_refine(refine):
    """refine as an int: a whole number of elements per unit-cell edge in [1, MAX_REFINE]."""
    return check_whole("refine (elements per unit-cell edge)", refine, 1, MAX_REFINE)


@dataclass(frozen=True, eq=False)
class TubeMesh:
    """Discretised tube of one zone, `refine` elements per unit-cell edge."""

    zone: Zone
    refine: int = 1

    def __post_init__(self):
        check_refine(self.refine)

    # -- sizes ------------------------------------------------------------------------------------
    @property
    def columns(self):
        """Element columns around the circumference."""
        return self.zone.cells_around * self.refine

    @property
    def element_rows(self):
        return self.zone.rows * self.refine

    @property
    def element_width_mm(self):
        """Element width (mm) of a uniform zone's tube (a stocking's varies: node_width_mm)."""
        return self.zone.cell_width_mm / self.refine

    @property
    def element_height_mm(self):
        """Element height (mm) of a uniform zone's tube (a stocking's varies: node_height_mm)."""
        return self.zone.cell_height_mm / self.refine

    @property
    def seam_shift(self):
        """Element rows the seam skips: the helix pitch in element rows."""
        return self.zone.helices * self.refine

    @property
    def pitch_per_column_mm(self):
        """Rise in Z of a row per element column (mm); along a stocking, the largest."""
        return self.seam_shift * float(np.max(self.node_height_mm)) / self.columns

    @property
    def rise_per_turn_mm(self):
        """Rise in Z of a row once round the tube (mm): the helix's rise per turn, helices x the course height
        (along a stocking, the largest)."""
        return self.pitch_per_column_mm * self.columns

    @property
    def strip_columns(self):
        """Element columns in the strip that is meshed (all of them for the whole tube)."""
        return self.columns

    @property
    def _seam_rows(self):
        """Element rows between the strip's last column and the first column it joins."""
        return self.seam_shift

    # -- the strip (scikit-fem) -------------------------------------------------------------------
    @cached_property
    def _grid(self):
        """(column index, row index, fractional course) of every strip grid point, numbered a * nz + b: grid
        point (a, b) lies on element row b of column a, raised by the helix pitch a x shift / columns."""
        ns, nz = self.strip_columns + 1, self.element_rows + 1
        a, b = (g.ravel() for g in np.meshgrid(np.arange(ns), np.arange(nz), indexing="ij"))
        return a, b, (b + a * self.seam_shift / self.columns) / self.refine

    @cached_property
    def _grid_width_mm(self):
        """Relaxed element width (mm) where each strip grid point lies: P0 there / columns."""
        return self.zone.perimeter_at_course(self._grid[2]) / self.columns

    @cached_property
    def strip(self):
        """The unwrapped strip as a scikit-fem MeshQuad in material (S, Z) (mm): S = column x P0 / columns
        (the knitting width where the point lies), Z its knitted height; seam nodes duplicated."""
        ns, nz = self.strip_columns + 1, self.element_rows + 1
        a, _, course = self._grid
        p = np.vstack([a * self._grid_width_mm, self.zone.height_at_course(course)])
        idx = lambda a, b: a * nz + b  # noqa: E731  strip node number of grid point (a, b)
        a, b = np.meshgrid(np.arange(ns - 1), np.arange(nz - 1), indexing="ij")
        a, b = a.ravel(), b.ravel()
        t = np.vstack([idx(a, b), idx(a + 1, b), idx(a + 1, b + 1), idx(a, b + 1)])
        return skfem.MeshQuad(p, t)

    @cached_property
    def reference_strip(self):
        """The elements' stress-free shapes as a scikit-fem MeshQuad (what the membrane's basis is built on).
        A uniform zone's strip is flat and is its own reference. Along a stocking each element is its own
        trapezoid (corners at column offset x the width P0 / columns where they lie, at their knitted
        heights), unshared: the relaxed stocking is not a flat strip, only each of its cells is."""
        if self.zone.uniform:
            return self.strip
        a, _, course = self._grid
        t = self.strip.t
        column = a[t] - a[t[0]] - 0.5  # (4, n_el): -1/2 or +1/2
        s = column * self._grid_width_mm[t]
        z = self.zone.height_at_course(course[t])
        p = np.vstack([s.T.ravel(), z.T.ravel()])
        return skfem.MeshQuad(p, np.ascontiguousarray(np.arange(p.shape[1]).reshape(-1, 4).T))

    @cached_property
    def reference_nodal_area_mm2(self):
        """Each tube node's tributary area (mm^2) on the relaxed fabric: a quarter of each element's area."""
        ref = self.reference_strip
        x, y = ref.p[0][ref.t], ref.p[1][ref.t]  # (4, n_el) corners, counter-clockwise
        area = 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=0) - np.roll(x, -1, axis=0) * y, axis=0))
        return np.bincount(self.cells.ravel(), np.repeat(0.25 * area[None, :], 4, axis=0).ravel(), minlength=self.n_nodes)

    @cached_property
    def node_courses(self):
        """Fractional course index of each tube node (0 on the lower edge)."""
        return self._grid[2][self._identification[1]]

    @cached_property
    def node_columns(self):
        """Element-column index of each tube node's strip grid point (0 to strip_columns)."""
        return self._grid[0][self._identification[1]]

    @cached_property
    def node_width_mm(self):
        """Relaxed element width (mm) where each node lies: P0 there / columns."""
        return self._grid_width_mm[self._identification[1]]

    @cached_property
    def node_height_mm(self):
        """Relaxed element height (mm) where each node lies: the course height / refine."""
        return self.zone.course_height_at_course(self.node_courses) / self.refine

    @cached_property
    def element_courses(self):
        """Fractional course index of each element's centre."""
        a, b = np.divmod(np.arange(self.n_elements), self.element_rows)
        return (b + 0.5 + (a + 0.5) * self.seam_shift / self.columns) / self.refine

    @cached_property
    def connector_courses(self):
        """Fractional course index of each connector's midpoint."""
        i, k = np.divmod(np.arange(len(self.connectors)), self.zone.rows)
        return k + (i + 0.5) * self.seam_shift / self.columns / self.refine

    @cached_property
    def _identification(self):
        """(strip node -> tube node, tube node -> one strip node)."""
        ns, nz = self.columns + 1, self.element_rows + 1
        target = np.arange(ns * nz)
        j = np.arange(nz)
        joined = j + self.seam_shift < nz
        target[(ns - 1) * nz + j[joined]] = j[joined] + self.seam_shift  # (S=P0, j) is (S=0, j+shift)
        used = np.zeros(ns * nz, bool)
        used[target[self.strip.t.ravel()]] = True
        tube_number = np.cumsum(used) - 1
        strip_to_tube = np.where(used[target], tube_number[target], -1)
        representative = np.flatnonzero(used)
        return strip_to_tube, representative

    @property
    def strip_to_tube(self):
        return self._identification[0]

    @cached_property
    def cells(self):
        """Tube connectivity (4, n_elements) of node numbers, counter-clockwise in (S, Z)."""
        return self.strip_to_tube[self.strip.t]

    @property
    def n_nodes(self):
        return len(self._identification[1])

    @property
    def n_elements(self):
        return self.cells.shape[1]

    @property
    def node_rows(self):
        """Element-row index (0 at the strip's lower edge) of each tube node's strip grid point."""
        return self._identification[1] % (self.element_rows + 1)

    @cached_property
    def material_coordinates(self):
        """(2, n_nodes) S and Z (mm) of each tube node, S in [0, P0)."""
        return self.strip.p[:, self._identification[1]]

    def interpolation_from(self, coarse):
        """Sparse (n_nodes, coarse.n_nodes) bilinear interpolation of nodal fields from the same
        zone's whole tube meshed `coarse.refine` times per cell edge (a divisor of this refine): each
        node takes the values of the coarse element it lies in, at its position in that element."""
        if isinstance(coarse, SectorMesh) or isinstance(self, SectorMesh) or coarse.zone != self.zone \
                or self.refine % coarse.refine:
            raise ValueError("interpolation needs two whole tubes of one zone, refine a multiple of the coarse one's")
        r = self.refine // coarse.refine
        nz, nz_c = self.element_rows + 1, coarse.element_rows + 1
        a, b = np.divmod(self._identification[1], nz)  # strip grid point of each node
        ea, eb = np.minimum(a // r, coarse.strip_columns - 1), np.minimum(b // r, coarse.element_rows - 1)
        u, v = (a - r * ea) / r, (b - r * eb) / r
        corners = np.column_stack([ea * nz_c + eb, (ea + 1) * nz_c + eb, (ea + 1) * nz_c + eb + 1, ea * nz_c + eb + 1])
        weights = np.column_stack([(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v])
        P = sp.csr_matrix((weights.ravel(), (np.repeat(np.arange(self.n_nodes), 4), coarse.strip_to_tube[corners].ravel())),
                          shape=(self.n_nodes, coarse.n_nodes))
        P.eliminate_zeros()
        return P

    @property
    def polygon_radius_mm(self):
        """Circumradius (mm) of the relaxed polygonal tube where each node lies: element chords equal the
        element width (one number for a uniform zone)."""
        radius = self.node_width_mm / (2.0 * np.sin(np.pi / self.columns))
        return float(radius[0]) if self.zone.uniform else radius

    @cached_property
    def reference_positions(self):
        """(n_nodes, 3) stress-free positions (mm): the strip wrapped on the polygon radius."""
        theta = 2.0 * np.pi * self.node_columns / self.columns
        R = self.polygon_radius_mm
        return np.column_stack([R * np.cos(theta), R * np.sin(theta), self.material_coordinates[1]])

    # -- inlay yarns ------------------------------------------------------------------------------
    @cached_property
    def connectors(self):
        """(n_connectors, 2) node pairs: the lower edge of each unit cell, one truss per element edge.

        Connectors lie on the element rows j = k * refine (the lower edge of cell row k), linking
        (i, j) to (i + 1, j); across the seam this continues the helix.
        """
        nz = self.element_rows + 1
        i, k = np.meshgrid(np.arange(self.strip_columns), np.arange(self.zone.rows), indexing="ij")
        j = (k * self.refine).ravel()
        i = i.ravel()
        a = self.strip_to_tube[i * nz + j]
        b = self.strip_to_tube[(i + 1) * nz + j]
        return np.column_stack([a, b])

    @cached_property
    def yarn_end_nodes(self):
        """Nodes where an inlay helix ends (at the cut edges of the tube): one connector only."""
        count = np.bincount(self.master_node[self.connectors].ravel(), minlength=self.n_nodes)
        return np.flatnonzero(count == 1)

    @property
    def master_node(self):
        """The independent node each node is (itself here; a sector's image nodes map to their masters)."""
        return np.arange(self.n_nodes)

    @cached_property
    def connector_rest_length_mm(self):
        """Reference length of each connector (mm): the element width along the helix."""
        nz = self.element_rows + 1
        i, k = np.meshgrid(np.arange(self.strip_columns), np.arange(self.zone.rows), indexing="ij")
        g0 = (i * nz + k * self.refine).ravel()  # strip grid points of each connector's two ends
        g1 = g0 + nz
        width = self._grid_width_mm
        dS = 0.5 * (width[g0] + width[g1])  # across the seam S jumps by -P0; use the strip spacing
        Z = self.strip.p[1]
        return np.hypot(dS, Z[g1] - Z[g0])

    @cached_property
    def bending_stencils(self):
        """Node triples (n, 3) of consecutive nodes along S and along Z, and their spacings (mm, per triple:
        the element width or height at the middle node).

        Used for the bending of the loop structure: second differences of the radial position.
        """
        ns, nz = self.strip_columns + 1, self.element_rows + 1
        node = lambda i, j: self.strip_to_tube[i * nz + j]  # noqa: E731
        i, j = (a.ravel() for a in np.meshgrid(np.arange(1, ns - 1), np.arange(nz), indexing="ij"))
        along_s = [np.column_stack([node(i - 1, j), node(i, j), node(i + 1, j)])]
        j = np.arange(nz - self._seam_rows)  # triples centred on the seam
        along_s.append(np.column_stack([node(ns - 2, j), node(ns - 1, j), node(1, j + self._seam_rows)]))
        along_s = np.vstack(along_s)
        i, j = (a.ravel() for a in np.meshgrid(np.arange(ns - 1), np.arange(1, nz - 1), indexing="ij"))
        along_z = np.column_stack([node(i, j - 1), node(i, j), node(i, j + 1)])
        along_s = along_s[(along_s >= 0).all(axis=1)]
        along_z = along_z[(along_z >= 0).all(axis=1)]
        return ((along_s, self.node_width_mm[along_s[:, 1]]), (along_z, self.node_height_mm[along_z[:, 1]]))

    # -- regions ----------------------------------------------------------------------------------
    @property
    def height_mm(self):
        """Z extent of the tube (mm), including the helix rise of one turn."""
        return float(self.zone.height_at_course((self.element_rows + self.seam_shift) / self.refine))

    @property
    def edge_zone_mm(self):
        """Width (mm, knitted) of the zone along each cut edge the band keeps clear of: the helix's rise per
        turn (the cut edge runs up that much round the tube) plus two courses (the largest course height)."""
        return self.rise_per_turn_mm + 2.0 * float(np.max(self.node_height_mm)) * self.refine

    def read_band_mm(self, band_length_mm=BAND_LENGTH_MM):
        """The band the pressure is read on (mm, knitted, of helical_heights_mm): band_length_mm, or on a tube too
        short for it the rows that keep edge_zone_mm clear of both cut edges; on a tube with fewer than two
        courses clear of them, the central two courses (band_clear_of_edges says which)."""
        if not self.band_clear_of_edges():
            return min(float(band_length_mm), 2.0 * float(np.max(self.node_height_mm)) * self.refine)
        return min(float(band_length_mm), self.clear_length_mm)

    @property
    def clear_length_mm(self):
        """Knitted length (mm) of the rows clear of both cut edges' zones (edge_zone_mm), negative if they overlap."""
        Zh = self.helical_heights_mm
        return float(Zh.max() - Zh.min()) - 2.0 * self.edge_zone_mm

    def band_clear_of_edges(self):
        """Whether at least two courses of the tube lie clear of both cut edges' zones (edge_zone_mm)."""
        return self.clear_length_mm >= 2.0 * float(np.max(self.node_height_mm)) * self.refine - 1e-9

    @cached_property
    def helical_heights_mm(self):
        """Knitted height (mm) of each node's helical row at the tube's first column: its Z less the helix's
        rise from there (a row of the helix has one value all round; the cut edges are the lowest and highest)."""
        return self.zone.height_at_course(self.node_rows / self.refine)

    def band_nodes(self, band_length_mm=BAND_LENGTH_MM):
        """Boolean mask of the nodes of the central band of the given length (mm): whole turns of the helical
        rows whose height (helical_heights_mm) lies within band_length_mm / 2 of the middle. A band bounded by
        planes of Z would hold part of a turn at each end, which on a leg whose pressure varies round it (an
        ellipse) biases the mean by where the helix is cut (-1.4 % to +0.66 % for 10 to 30 mm bands of the paper
        ankle on a 1.5 ellipse at refine 1); whole turns read each angle alike (within 0.002 %)."""
        Z = self.helical_heights_mm
        mid = 0.5 * (Z.min() + Z.max())
        return np.abs(Z - mid) <= 0.5 * band_length_mm + 1e-9

    def window_filters(self, width_mm, height_mm):
        """Two sparse (n_nodes, n_nodes) box filters, round the tube (across the seam) and along it, whose
        product averages a nodal field over a width_mm x height_mm window of the material (S, Z) plane
        centred on each node: each neighbour weighs by how much of its tributary strip the window
        covers. Apply both to a nodal force and to the nodal area and divide: the pressure on the window."""
        nz = self.element_rows + 1
        rep = self._identification[1]
        i0, j0 = rep // nz, rep % nz
        n = self.n_nodes

        def box(half, along_columns):
            half = np.broadcast_to(half, (n,))  # per node, in elements
            reach = int(np.ceil(half.max() + 0.5))
            rows, cols, vals = [], [], []
            for k in range(-reach, reach + 1):  # per offset, vectorised over the nodes
                w = np.maximum(0.0, np.minimum(k + 0.5, half) - np.maximum(k - 0.5, -half))
                i, j = (i0 + k, j0.copy()) if along_columns else (i0.copy(), j0 + k)
                over, under = i > self.columns, i < 0  # once round the seam: a helix pitch up or down
                i = np.where(over, i - self.columns, np.where(under, i + self.columns, i))
                j = np.where(over, j + self.seam_shift, np.where(under, j - self.seam_shift, j))
                inside = (j >= 0) & (j < nz)
                target = np.full(n, -1)
                target[inside] = self.strip_to_tube[i[inside] * nz + j[inside]]
                keep = (target >= 0) & (w > 0)
                rows.append(np.flatnonzero(keep))
                cols.append(target[keep])
                vals.append(w[keep])
            return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))

        return box(0.5 * width_mm / self.node_width_mm, True), box(0.5 * height_mm / self.node_height_mm, False)

    def counts(self):
        """Sizes of the discretisation."""
        return {
            "cells_around": self.zone.cells_around,
            "cell_rows": self.zone.rows,
            "refine": self.refine,
            "elements": self.n_elements,
            "nodes": self.n_nodes,
            "connectors": len(self.connectors),
        }


@dataclass(frozen=True, eq=False)
class SectorMesh(TubeMesh):
    """`sector_columns` element columns of the tube, closed by a screw (cyclic) identification.

    Node (m, j) of the strip's last column is the image of node (0, j): the same radius, the angle
    advanced by 2 pi m / columns and Z raised by m x pitch_per_column_mm, which carries the helix.
    Image nodes are kept as nodes (with their own positions) and share their master's DOFs; the
    screw-invariant states of the whole tube are exactly the states of this sector.
    """

    sector_columns: int = 1

    def __post_init__(self):
        super().__post_init__()
        m = check_whole("sector_columns", self.sector_columns, 1, self.columns)
        if self.columns % m:
            raise InputError(f"sector_columns must divide the {self.columns} element columns, got {m!r}")

    @property
    def strip_columns(self):
        return self.sector_columns

    @property
    def _seam_rows(self):
        return 0

    @cached_property
    def _identification(self):
        """Every strip node is a node (images included)."""
        n = (self.sector_columns + 1) * (self.element_rows + 1)
        return np.arange(n), np.arange(n)

    @cached_property
    def master_node(self):
        nz = self.element_rows + 1
        master = np.arange(self.n_nodes)
        master[self.sector_columns * nz:] -= self.sector_columns * nz
        return master

    @property
    def screw_angle_rad(self):
        """Rotation of the sector's image column against its first column."""
        return 2.0 * np.pi * self.sector_columns / self.columns

    @property
    def screw_rise_mm(self):
        """Axial rise of the sector's image column against its first column."""
        return self.sector_columns * self.pitch_per_column_mm

    def full_tube_maps(self, tube: TubeMesh):
        """(node, element, connector): for each node / element / connector of the whole `tube`, its sector
        counterpart under the screw map (the same column of the sector, turned and raised)."""
        m, nz = self.sector_columns, self.element_rows + 1
        strip_index = tube._identification[1]  # one strip node per tube node
        a, b = strip_index // nz, strip_index % nz
        node = (a % m) * nz + b
        ea, eb = np.divmod(np.arange(tube.n_elements), nz - 1)
        ca, ck = np.divmod(np.arange(len(tube.connectors)), self.zone.rows)
        return node, (ea % m) * (nz - 1) + eb, (ca % m) * self.zone.rows + ck

    def counts(self):
        return {**super().counts(), "sector_columns": self.sector_columns, "tube_columns": self.columns}
