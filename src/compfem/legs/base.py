"""The Leg protocol: what every leg kind gives the contact, the solvers, the scene files and the export.

A leg is star-shaped about its axis (z in the leg's own frame) or about its centreline: its surface is
rho = r(theta, z), the section of `section` (mm, with its derivatives), and the contact's gap is the
radial level set g = rho - r - offset. The base class derives the gap, its gradient and Hessian, the
girth, the wrap and the surface mesh from `section`; a kind implements the abstract methods and says
how a scene file's [leg] table builds it (`shape`, `scene_keys`, `from_table`, see `registry`).
"""

import functools
import math
from abc import ABC, abstractmethod
from dataclasses import fields, replace
from typing import ClassVar, NamedTuple

import numpy as np

from ..errors import InputError, check_range
from .orientation import Orientation

#: a section's girth outside this range (mm) is not a leg in millimetres
GIRTH_RANGE_MM = (50.0, 1500.0)
SECTION_SAMPLES = 2048  # points round a section for its perimeter and arc-length map
#: a screw-periodic sector is kept on a leg that tapers along its axis while the surface radius changes by
#: at most this fraction over the helix's rise per turn (the sector's column stands for a whole turn's);
#: validation/taper_sector.py measures the sector against the whole tube: its row-by-row error is about 0.07
#: x this change (5.6e-4 at 8.3e-3), so 1e-2 keeps it under 1e-3
SCREW_TAPER_TOLERANCE = 1e-2
#: the spelling of the fabric's height key that scene files and keywords still accept
CENTER_ALIAS = "fabric_center_height_mm"
CENTRE = "fabric_centre_height_mm"
SURFACE_STEP_MM = 2.0  # spacing of the surface mesh's rows along the axis by default (mm)
UNBOUNDED_SPAN_MM = 100.0  # the surface mesh's default span about the fabric's centre on an unbounded leg (mm)


class Section(NamedTuple):
    """The surface rho = r(theta, z) of a leg and its derivatives, at given angles and heights.

    Every field is an array of the angles' shape: the radius r (mm) and its derivatives in theta (rad)
    and z (mm): r_t (mm/rad), r_tt (mm/rad^2), r_z (dimensionless), r_zz (1/mm), r_tz (1/rad).

    Parameters
    ----------
    r : numpy.ndarray
        Distance of the surface from the axis (mm).
    r_t : numpy.ndarray
        dr/dtheta (mm per rad).
    r_tt : numpy.ndarray
        d2r/dtheta2 (mm per rad^2).
    r_z : numpy.ndarray
        dr/dz (dimensionless).
    r_zz : numpy.ndarray
        d2r/dz2 (1/mm).
    r_tz : numpy.ndarray
        d2r/dtheta dz (per rad, dimensionless in length).
    """

    r: np.ndarray
    r_t: np.ndarray
    r_tt: np.ndarray
    r_z: np.ndarray
    r_zz: np.ndarray
    r_tz: np.ndarray


def prism_section(r, r_t, r_tt):
    """The Section of a prism (no change along z) from r and its theta derivatives (mm)."""
    zero = np.zeros_like(r)
    return Section(r, r_t, r_tt, zero, zero, zero)


def finite_numbers(name, values):
    """values as a 1-D float array; InputError naming `name` unless they are a list of finite numbers."""
    try:
        out = np.asarray(values, float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a list of numbers, got {values!r}") from None
    if isinstance(values, (str, bytes)) or not np.all(np.isfinite(out)):
        raise InputError(f"{name} must be a list of finite numbers, got {values!r}")
    return out


def centre_keyword(table, where="[leg]"):
    """A copy of the table (or keywords) with the old spelling fabric_center_height_mm renamed to
    fabric_centre_height_mm; InputError if both are given."""
    if CENTER_ALIAS not in table:
        return dict(table)
    if CENTRE in table:
        raise InputError(f"{where} give {CENTRE} or its old spelling {CENTER_ALIAS}, not both")
    out = {k: v for k, v in table.items() if k != CENTER_ALIAS}
    out[CENTRE] = table[CENTER_ALIAS]
    return out


def accepts_center_spelling(cls):
    """Class decorator: the constructor also takes fabric_center_height_mm= for fabric_centre_height_mm=."""
    init = cls.__init__

    @functools.wraps(init)
    def __init__(self, *args, **kwargs):
        init(self, *args, **centre_keyword(kwargs, type(self).__name__))

    cls.__init__ = __init__
    return cls


class Leg(ABC):
    """A rigid leg's surface in its own frame (mm, z along its axis): the protocol every leg kind implements.

    A kind gives `section` (r(theta, z) and its derivatives), ``perimeter_mm`` (a field or property:
    the tape girth where the fabric's centre sits), `with_radius`, `symmetry`, `family` and `inputs`;
    to be built from scene files (`register_leg_kind`) the class attributes ``shape`` (the [leg] shape
    name) and ``scene_keys`` ({key: value kind as the scene schema says}) and the class method
    `from_table`. The base class derives the contact's gap, its gradient and Hessian, the girth, the
    wrap and the surface mesh from `section`; a kind may override them with closed forms.

    See Also
    --------
    Cylinder, EllipticCylinder, FacetedLeg, LegProfile, ScannedLeg, SoftLeg : The shipped kinds.
    register_leg_kind : Make a kind of one's own nameable in scene files.

    Notes
    -----
    With defaults a kind overrides where it differs::

        height_range_mm     (low, high) heights (mm) the surface is defined over (None: unbounded)
        fabric_centre_height_mm  where the fabric's centre sits on the leg (mm; 0 on a prismatic leg)
        centreline(z)       None for a leg about a straight axis; else the centre of each section and
                            its first and second derivatives along z
        to_local(x)         points relative to their height's section centre (x itself if straight)
        to_input_frame(x)   points of the leg's own frame in the frame it was given in (the identity)
        underlying          the leg without what breaks its symmetry locally (a probe's)
        scene_tables()      the scene file's tables that give this leg ({"leg": inputs()} here)
        screw_symmetry_breaker(rise_mm, low_mm, high_mm)  why the leg breaks the screw motion, or None
        procedure           "rigid" (the contact alone), "soft" (the tissue coupled) or "bladder"
    """

    #: the [leg] shape name a scene file gives this kind by, and the [leg] keys it takes (besides shape)
    shape: ClassVar[str | None] = None
    scene_keys: ClassVar[dict] = {}
    #: whether the kind reads a scene's [tissue] table (a soft leg)
    takes_tissue: ClassVar[bool] = False
    procedure: ClassVar[str] = "rigid"

    fabric_centre_height_mm = 0.0
    height_range_mm = None

    @property
    def fabric_center_height_mm(self):
        """The old spelling of fabric_centre_height_mm (mm, read-only)."""
        return self.fabric_centre_height_mm

    @abstractmethod
    def section(self, theta, z):
        """Evaluate the surface r(theta, z) and its derivatives.

        Parameters
        ----------
        theta : numpy.ndarray
            Polar angles (rad) about the leg's axis, from its x axis.
        z : numpy.ndarray
            Heights along the axis (mm), the shape of theta.

        Returns
        -------
        Section
            r (mm) and its first and second derivatives in theta and z.
        """

    @abstractmethod
    def with_radius(self, radius_mm):
        """Return the same shape scaled about its axis to an equivalent radius.

        Parameters
        ----------
        radius_mm : float
            The equivalent radius perimeter / 2 pi (mm) of the scaled leg.

        Returns
        -------
        Leg
            The scaled leg (the static solver's load path).
        """

    @abstractmethod
    def symmetry(self):
        """List the motions that map the leg onto itself.

        Returns
        -------
        frozenset of str
            "rotation" (about its axis) and/or "translation" (along it); the scene analysis keeps a
            screw-periodic sector only with both.
        """

    @abstractmethod
    def family(self):
        """Return what stays when the leg is scaled.

        Returns
        -------
        object
            A hashable value, the same for every scaled copy of this leg (`with_radius`); a sweep continues
            along one family.
        """

    @abstractmethod
    def inputs(self):
        """Return the leg as a scene file's [leg] table.

        Returns
        -------
        dict
            {"shape": ..., its scene keys}, lengths in mm.
        """

    @classmethod
    def from_table(cls, table, base_dir="."):
        """Build the leg of a scene file's [leg] table.

        Parameters
        ----------
        table : dict
            The table's keys (without shape), lengths in mm.
        base_dir : str or path-like, optional
            The folder relative paths in the table are read from.

        Returns
        -------
        Leg or None
            The leg, or None if the table does not give its size (a CLI flag may give it).

        Raises
        ------
        InputError
            A key the kind does not take, or a value outside its range.
        """
        raise NotImplementedError(f"{cls.__name__} is not built from scene files")

    @classmethod
    def check_table(cls, table):
        """Check that every key of a [leg] table is one this kind takes.

        Parameters
        ----------
        table : dict
            The [leg] table without its shape.

        Raises
        ------
        InputError
            A key this kind does not take (the message lists those it takes).
        """
        extra = sorted(set(table) - set(cls.scene_keys))
        if extra:
            hint = " (it needs shape = 'ellipse', --leg-shape ellipse)" if extra == ["aspect_ratio"] else ""
            raise InputError(f"[leg] {extra[0]} = {table[extra[0]]!r} does not go with shape = {cls.shape!r}{hint}; "
                             f"that shape takes {', '.join(sorted(cls.scene_keys))}")

    def scene_tables(self):
        """Return the scene file's tables that give this leg.

        Returns
        -------
        dict
            {"leg": inputs()} here; a soft leg adds its [tissue] table.
        """
        return {"leg": self.inputs()}

    @property
    def underlying(self):
        """The leg without what breaks its symmetry locally (a probe's); self for a leg without one."""
        return self

    @property
    def equivalent_radius_mm(self):
        """The equivalent radius perimeter_mm / 2 pi (mm)."""
        return self.perimeter_mm / (2.0 * math.pi)

    def scaled(self, factor):
        """Return the same shape scaled about its axis by a factor.

        Parameters
        ----------
        factor : float
            Scale of the radii (dimensionless; 1 returns self).

        Returns
        -------
        Leg
            The scaled leg.
        """
        return self if factor == 1.0 else self.with_radius(self.equivalent_radius_mm * factor)

    def with_perimeter(self, perimeter_mm):
        """Return the same shape scaled about its axis to the given perimeter where the fabric sits.

        Parameters
        ----------
        perimeter_mm : float
            The scaled leg's girth at the fabric's centre (mm).

        Returns
        -------
        Leg
            The scaled leg.
        """
        return self.with_radius(perimeter_mm / (2.0 * math.pi))

    def section_radius(self, theta, z=0.0):
        """Distance of the surface from the axis at given angles and heights.

        Parameters
        ----------
        theta : array_like of float
            Polar angles (rad).
        z : array_like of float, optional
            Heights along the axis (mm), broadcast with theta (default 0).

        Returns
        -------
        numpy.ndarray
            The radius r(theta, z) (mm).
        """
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        return self.section(theta, z).r

    def centreline(self, z):
        """Return the centreline the sections are about, or None for a straight axis.

        Parameters
        ----------
        z : numpy.ndarray
            Heights along the axis (mm).

        Returns
        -------
        tuple or None
            None here (the sections are about the z axis); a leg that follows its bend gives the section
            centres (n, 2) mm and their first (dimensionless) and second (1/mm) derivatives along z.
        """
        return None

    def to_local(self, x):
        """Return points relative to their height's section centre.

        Parameters
        ----------
        x : numpy.ndarray
            Points (n, 3) in the leg's frame (mm).

        Returns
        -------
        numpy.ndarray
            The points (n, 3) less their section centre (mm): x itself about a straight axis.
        """
        return self._local(x)[0]

    def _local(self, x):
        """(to_local(x), the centreline at x's heights or None), the centreline evaluated once."""
        found = self.centreline(x[:, 2])
        if found is None:
            return x, None
        local = np.array(x, float)
        local[:, :2] -= found[0]
        return local, found

    def gap(self, x, offset_mm=0.0):
        """Signed radial gap of points outside the surface; the contact constraint is g >= 0.

        Parameters
        ----------
        x : numpy.ndarray
            Points (n, 3) in the leg's frame (mm).
        offset_mm : float, optional
            The surface is offset outward by this much (mm; t/2 for the fabric's inner face).

        Returns
        -------
        numpy.ndarray
            The gap g = rho - r(theta, z) - offset (n,) (mm); negative inside the leg.
        """
        x = self.to_local(x)
        r = self.section(np.arctan2(x[:, 1], x[:, 0]), x[:, 2]).r
        return np.hypot(x[:, 0], x[:, 1]) - r - offset_mm

    def _frames(self, x):
        rho = np.hypot(x[:, 0], x[:, 1])
        e_r = np.zeros_like(x)
        e_r[:, 0], e_r[:, 1] = x[:, 0] / rho, x[:, 1] / rho
        e_t = np.zeros_like(x)
        e_t[:, 0], e_t[:, 1] = -e_r[:, 1], e_r[:, 0]
        return rho, e_r, e_t, self.section(np.arctan2(x[:, 1], x[:, 0]), x[:, 2])

    def gap_gradient(self, x):
        """Gradient of the gap, normal to the surface, pointing out of the leg.

        grad g = e_rho - r_theta / rho e_theta - r_z e_z (about a centreline c(z): the axial part less
        grad_xy g . c'). It is not of unit length off a circle: the contact force t grad g is frictionless,
        the normal force ``t |grad g|``.

        Parameters
        ----------
        x : numpy.ndarray
            Points (n, 3) in the leg's frame (mm).

        Returns
        -------
        numpy.ndarray
            grad g (n, 3) (dimensionless).
        """
        local, found = self._local(x)
        rho, e_r, e_t, s = self._frames(local)
        g = e_r - (s.r_t / rho)[:, None] * e_t
        g[:, 2] = -s.r_z
        if found is not None:
            g[:, 2] -= np.einsum("nk,nk->n", g[:, :2], found[1])
        return g

    def gap_hessian(self, x):
        """Second derivative of the gap g = rho - r(theta, z), for the contact tangent.

        With grad theta = e_theta / rho: (1/rho - r_tt/rho^2) e_t e_t + r_t/rho^2 (e_r e_t + e_t e_r)
        - r_tz/rho (e_t e_z + e_z e_t) - r_zz e_z e_z. About a centreline c(z), g(x) = G(x_xy - c(z), z):
        H = J^T H_G J - (grad_xy G . c'') e_z e_z with J = d(x_xy - c, z)/dx.

        Parameters
        ----------
        x : numpy.ndarray
            Points (n, 3) in the leg's frame (mm).

        Returns
        -------
        numpy.ndarray
            The Hessian (n, 3, 3) (1/mm).
        """
        local, found = self._local(x)
        rho, e_r, e_t, s = self._frames(local)
        tt = e_t[:, :, None] * e_t[:, None, :]
        rt = e_r[:, :, None] * e_t[:, None, :]
        H = (1.0 / rho - s.r_tt / rho**2)[:, None, None] * tt + (s.r_t / rho**2)[:, None, None] * (rt + rt.transpose(0, 2, 1))
        tz = -(s.r_tz / rho)[:, None] * e_t  # the e_t e_z + e_z e_t part
        H[:, :, 2] += tz
        H[:, 2, :] += tz
        H[:, 2, 2] -= s.r_zz
        if found is None:
            return H
        _, slope, bend = found
        J = np.broadcast_to(np.eye(3), H.shape).copy()
        J[:, :2, 2] = -slope
        grad_xy = e_r[:, :2] - (s.r_t / rho)[:, None] * e_t[:, :2]
        H = np.einsum("nji,njk,nkl->nil", J, H, J)
        H[:, 2, 2] -= np.einsum("nk,nk->n", grad_xy, bend)
        return H

    def curvature_per_mm(self, theta, z=None):
        """Curvature of the section, negative where it is concave.

        (r^2 + 2 r'^2 - r r'') / (r^2 + r'^2)^1.5.

        Parameters
        ----------
        theta : array_like of float
            Polar angles (rad).
        z : array_like of float, optional
            Heights (mm); default the fabric's centre.

        Returns
        -------
        numpy.ndarray
            The curvature (1/mm).
        """
        z = self.fabric_centre_height_mm if z is None else z
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        s = self.section(theta, z)
        return (s.r**2 + 2 * s.r_t**2 - s.r * s.r_tt) / (s.r**2 + s.r_t**2) ** 1.5

    def section_points(self, z, samples=SECTION_SAMPLES):
        """Sample the section at one height, counter-clockwise from theta = 0.

        Parameters
        ----------
        z : float
            Height along the axis (mm).
        samples : int, optional
            Points round the section (count).

        Returns
        -------
        numpy.ndarray
            (samples, 2) points (mm).
        """
        theta = np.linspace(0.0, 2 * np.pi, samples, endpoint=False)
        r = self.section_radius(theta, np.full_like(theta, z))
        return np.column_stack([r * np.cos(theta), r * np.sin(theta)])

    def girth_mm(self, z):
        """A tape's girth at a height: the perimeter of the section's convex hull.

        The fabric bridges a concave part of the section, as a tape does.

        Parameters
        ----------
        z : float
            Height along the axis (mm).

        Returns
        -------
        float
            The girth (mm).
        """
        from scipy.spatial import ConvexHull  # here, not at import: `import compfem` stays fast

        p = self.section_points(z)
        hull = p[ConvexHull(p).vertices]
        return float(np.sum(np.linalg.norm(hull - np.roll(hull, 1, axis=0), axis=1)))

    def to_input_frame(self, x):
        """Map points of the leg's frame to the frame the leg was given in (the identity here).

        Parameters
        ----------
        x : numpy.ndarray
            Points (n, 3) in the leg's frame (mm).

        Returns
        -------
        numpy.ndarray
            The points (n, 3) in the input frame (mm).
        """
        return np.asarray(x, float)

    def check_covers(self, low_mm, high_mm):
        """Check that the surface is defined over a span of heights.

        Parameters
        ----------
        low_mm : float
            Lowest height the fabric reaches (mm, along the axis).
        high_mm : float
            Highest height (mm).

        Raises
        ------
        InputError
            The span leaves the leg's surface (the message says how to move the fabric).
        """
        if self.height_range_mm is None:
            return
        lo, hi = self.height_range_mm
        if low_mm < lo - 1e-9 or high_mm > hi + 1e-9:
            raise InputError(
                f"the fabric, centred at {self.fabric_centre_height_mm:.4g} mm, spans {low_mm:.4g} to {high_mm:.4g} mm "
                f"up the leg, outside the leg's surface, {lo:.4g} to {hi:.4g} mm (heights from the floor along the "
                f"leg's axis): move its centre ({CENTRE}, --fabric-height) or shorten the fabric")

    def oriented(self, anterior_deg, medial_deg):
        """Return this leg with its anterior and medial directions known.

        Figures then label anterior, posterior, medial and lateral (`compfem.legs.orientation`).

        Parameters
        ----------
        anterior_deg : float
            Angle of the anterior direction round the axis in the leg's frame (deg).
        medial_deg : float
            Angle of the medial direction (deg).

        Returns
        -------
        Leg
            The oriented leg.

        Raises
        ------
        InputError
            A kind that takes no orientation.
        """
        if "orientation" not in {f.name for f in fields(self)}:
            raise InputError(f"a {type(self).__name__} takes no orientation")
        return replace(self, orientation=Orientation(anterior_deg, medial_deg))

    def at_height(self, fabric_centre_height_mm):
        """Return the same leg with the fabric's centre at the given height.

        Parameters
        ----------
        fabric_centre_height_mm : float
            Height of the fabric's centre along the axis (mm); ``perimeter_mm`` is then the girth there.

        Returns
        -------
        Leg
            The leg (itself on a prismatic leg).

        Raises
        ------
        InputError
            A height outside the leg's surface.
        """
        if self.height_range_mm is None:
            return self
        lo, hi = self.height_range_mm
        z = check_range(CENTRE, fabric_centre_height_mm, lo, hi,
                        unit="mm (the leg's surface, in heights from the floor along its axis)")
        return replace(self, fabric_centre_height_mm=z)

    def wrap(self, theta0, theta, z, *, samples=SECTION_SAMPLES, levels=33):
        """Place points of a tube wrapped tight round the leg.

        The polar angles and radii of the points of the section's convex hull whose arc length from the
        angle theta0, as a fraction of the hull's perimeter, is (theta - theta0) / 2 pi: the uniform hoop
        stretch of frictionless contact on a prism (exact where the section is convex; across a concave
        part the tube bridges straight). A leg that varies along its height is wrapped at `levels`
        heights and interpolated.

        Parameters
        ----------
        theta0 : float
            The angle the arc length is measured from (rad).
        theta : array_like of float
            The tube's material angles (rad).
        z : array_like of float
            Their heights (mm).
        samples : int, optional
            Points round each section (count).
        levels : int, optional
            Heights wrapped on a leg that varies along its height (count).

        Returns
        -------
        angles : numpy.ndarray
            Polar angles of the wrapped points (rad).
        radii : numpy.ndarray
            Their distances from the axis (mm).
        """
        from scipy.spatial import ConvexHull  # here, not at import: `import compfem` stays fast

        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        fraction = ((theta - theta0) % (2.0 * np.pi)) / (2.0 * np.pi)

        def wrapped_at(level):
            grid = theta0 + np.linspace(0.0, 2.0 * np.pi, samples, endpoint=False)
            r = self.section_radius(grid, np.full_like(grid, level))
            p = np.column_stack([r * np.cos(grid), r * np.sin(grid)])
            hull = p[np.sort(ConvexHull(p).vertices)]  # counter-clockwise from theta0, as the grid
            # start on the ray at theta0 (where the tube's node 0 is held): cut the hull's closing edge there
            a, b, d = hull[-1], hull[0], np.array([np.cos(theta0), np.sin(theta0)])
            t = (a[0] * d[1] - a[1] * d[0]) / ((a[0] - b[0]) * d[1] - (a[1] - b[1]) * d[0])
            first = a + t * (b - a)
            closed = np.vstack([first, hull, first])
            arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
            s = fraction * arc[-1]
            x, y = np.interp(s, arc, closed[:, 0]), np.interp(s, arc, closed[:, 1])
            return np.arctan2(y, x), np.hypot(x, y)

        if "translation" in self.symmetry() or z.size == 0 or np.ptp(z) == 0:
            a, r = wrapped_at(float(z.flat[0]) if z.size else 0.0)
            return theta + np.angle(np.exp(1j * (a - theta))), r
        heights = np.linspace(z.min(), z.max(), levels)
        below = np.clip(np.searchsorted(heights, z, side="right") - 1, 0, levels - 2)
        w = (z - heights[below]) / (heights[1] - heights[0])
        angle, radius = np.zeros_like(theta), np.zeros_like(theta)
        for k in range(levels):  # per level, not per node; angles blended on the unit circle
            a, r = wrapped_at(heights[k])
            weight = np.where(below == k, 1 - w, 0.0) + np.where(below == k - 1, w, 0.0)
            angle += weight * np.angle(np.exp(1j * (a - theta)))
            radius += weight * r
        return theta + angle, radius

    def screw_mismatch_mm(self, rise_mm, low_mm, high_mm, samples=64):
        """Largest change of the surface radius over one screw rise along a span of heights.

        What a screw-periodic sector leaves out on this leg (0 on a prismatic leg).

        Parameters
        ----------
        rise_mm : float
            The screw rise (mm).
        low_mm : float
            Lowest height (mm).
        high_mm : float
            Highest height (mm).
        samples : int, optional
            Heights sampled (count).

        Returns
        -------
        float
            The mismatch (mm).
        """
        if "translation" in self.symmetry():
            return 0.0
        z = np.linspace(low_mm, high_mm - rise_mm, samples)
        theta = np.zeros_like(z)
        return float(np.max(np.abs(self.section_radius(theta, z + rise_mm) - self.section_radius(theta, z))))

    def screw_symmetry_breaker(self, rise_mm, low_mm, high_mm):
        """Say why the leg is not invariant under the tube's screw motion, or None.

        From `symmetry`; a taper within SCREW_TAPER_TOLERANCE of the radius over one turn's rise is kept.

        Parameters
        ----------
        rise_mm : float
            The helix's rise per turn (mm).
        low_mm : float
            Lowest height of the fabric (mm).
        high_mm : float
            Highest height (mm).

        Returns
        -------
        str or None
            The reason, or None if a sector is exact enough on this leg.
        """
        invariant = self.symmetry()
        if {"rotation", "translation"} <= invariant:
            return None
        if "rotation" in invariant:
            mismatch = self.screw_mismatch_mm(rise_mm, low_mm, high_mm) / self.equivalent_radius_mm
            if mismatch <= SCREW_TAPER_TOLERANCE:
                return None
            return (f"the leg ({type(self).__name__}) tapers: its radius changes by {mismatch:.2g} of itself over the "
                    f"helix's rise per turn ({rise_mm:.3g} mm), more than the {SCREW_TAPER_TOLERANCE:g} a sector is "
                    "kept for")
        return (f"the leg ({type(self).__name__}) is not invariant under the tube's screw motion (it is "
                f"{' and '.join(sorted(invariant)) or 'neither'} invariant; a sector needs rotation about "
                "its axis and translation along it)")

    def surface_heights_mm(self):
        """Default heights of `surface_mesh`'s rows.

        The height range every SURFACE_STEP_MM, or UNBOUNDED_SPAN_MM about the fabric's centre on an
        unbounded leg.

        Returns
        -------
        numpy.ndarray
            Heights (mm).
        """
        if self.height_range_mm is None:
            low = self.fabric_centre_height_mm - 0.5 * UNBOUNDED_SPAN_MM
            high = low + UNBOUNDED_SPAN_MM
        else:
            low, high = self.height_range_mm
        return np.linspace(low, high, max(2, int(round((high - low) / SURFACE_STEP_MM)) + 1))

    def surface_mesh(self, heights_mm=None, *, points_around=360, frame="input"):
        """Triangulate the surface over rows of heights.

        Each row has points_around + 1 points (the first repeated at 2 pi: the seam is a grid line),
        centreline offsets included; points go round each row in turn, from the lowest.

        Parameters
        ----------
        heights_mm : array_like of float, optional
            Row heights along the axis (mm); default `surface_heights_mm`.
        points_around : int, optional
            Points round each row (count).
        frame : str, optional
            "input" (the frame the leg was given in) or "leg" (its own, z along the axis).

        Returns
        -------
        points : numpy.ndarray
            (n, 3) points (mm).
        triangles : numpy.ndarray
            (m, 3) vertex indices, normals outward.

        Raises
        ------
        InputError
            An unknown frame.
        """
        if frame not in ("input", "leg"):
            raise InputError(f"surface_mesh frame must be 'input' or 'leg', got {frame!r}")
        z = self.surface_heights_mm() if heights_mm is None else np.asarray(heights_mm, float).ravel()
        theta = np.linspace(0.0, 2 * np.pi, points_around + 1)
        T, Z = np.meshgrid(theta, z, indexing="xy")  # (heights, angles)
        R = self.section_radius(T, Z)
        points = np.column_stack([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel(), Z.ravel()])
        found = self.centreline(points[:, 2])
        if found is not None:
            points[:, :2] += found[0]
        around = points_around + 1
        corner = (np.arange(len(z) - 1)[:, None] * around + np.arange(points_around)[None, :]).ravel()
        a, b, c, d = corner, corner + around, corner + around + 1, corner + 1  # a quad: a -> b up, a -> d round
        triangles = np.concatenate([np.column_stack([a, d, c]), np.column_stack([a, c, b])])  # normals outward
        return (self.to_input_frame(points) if frame == "input" else points), triangles
