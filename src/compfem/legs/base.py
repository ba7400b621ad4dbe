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
    """The surface rho = r(theta, z) and its derivatives at given angles (rad) and heights (mm), mm."""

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
    """A rigid leg's surface, in mm, in its own frame (z along its axis); the protocol every leg kind
    implements. A kind must give:

    section(theta, z)   the Section r(theta, z) and its derivatives (mm) at angles (rad) and heights (mm)
    perimeter_mm        (a field or property) the girth (mm) where the fabric's centre sits (a tape's:
                        the convex hull's)
    with_radius(r)      the same shape scaled about its axis to the equivalent radius r (mm): the static
                        solver's load path
    symmetry()          the motions that map the leg onto itself: "rotation" about its axis, "translation"
                        along it (the scene analysis keeps a screw-periodic sector only with both)
    family()            what stays when the leg is scaled (a sweep continues along one family)
    inputs()            the leg as a scene file's [leg] table (with its "shape")
    and, to be built from scene files (registry.register_leg_kind): the class attributes `shape` (the
    [leg] shape name) and `scene_keys` ({key: value kind as scene.SCHEMA says, "number", "numbers",
    "whole", "bool", "string", ...}) and the class method from_table(table, base_dir).

    Derived here from `section` (a kind may override them with closed forms):
    gap(x, offset_mm)   signed radial gap (mm) of points (n, 3), negative inside; the contact constraint g >= 0
    gap_gradient(x)     its gradient (n, 3), normal to the surface, pointing out of the leg (not of unit
                        length off a circle: the contact force t grad g is frictionless, the normal force t |grad g|)
    gap_hessian(x)      its second derivative (n, 3, 3) 1/mm, for the contact tangent
    section_radius(theta, z), curvature_per_mm(theta, z), girth_mm(z), wrap(...), screw_mismatch_mm(...)
    equivalent_radius_mm = perimeter / 2 pi; with_perimeter(p)
    surface_mesh(heights_mm)  (points (n, 3) mm, triangles (m, 3)) of the surface in the input frame

    With defaults a kind overrides where it differs:
    height_range_mm     (low, high) heights (mm) the surface is defined over (None: unbounded)
    fabric_centre_height_mm  where the fabric's centre sits on the leg (mm; 0 on a prismatic leg)
    centreline(z)       None for a leg about a straight axis; for a leg that follows its bend (a scanned
                        leg from ankle to thigh), the centre of each section and its first and second
                        derivatives along z, ((n, 2) mm, (n, 2), (n, 2) 1/mm): r(theta, z) is then about it
    to_local(x)         points (n, 3) relative to their height's section centre (x itself if straight)
    to_input_frame(x)   points of the leg's own frame in the frame it was given in (the identity here)
    underlying          the leg without what breaks its symmetry locally (a probe's): its equilibrium
                        seeds this leg's whole tube (self for a leg without one)
    scene_tables()      the scene file's tables that give this leg ({"leg": inputs()} here)
    screw_symmetry_breaker(rise_mm, low_mm, high_mm)  why the leg breaks the tube's screw motion, or None
    procedure           how the fabric's equilibrium on it is found: "rigid" (the contact alone), "soft"
                        (the tissue coupled, solvers.soft) or "bladder" (a gas law closes the probe's pressure)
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
        """The old spelling of fabric_centre_height_mm (read-only)."""
        return self.fabric_centre_height_mm

    @abstractmethod
    def section(self, theta, z):
        """Section (r and its first and second derivatives in theta and z, mm) at angles theta (rad) and
        heights z (mm), arrays of one shape."""

    @abstractmethod
    def with_radius(self, radius_mm):
        """The same shape scaled about its axis to the equivalent radius radius_mm (perimeter / 2 pi, mm)."""

    @abstractmethod
    def symmetry(self):
        """frozenset of the motions mapping the leg onto itself: "rotation" (about its axis), "translation"
        (along it)."""

    @abstractmethod
    def family(self):
        """A hashable value the same for every scaled copy of this leg (with_radius)."""

    @abstractmethod
    def inputs(self):
        """The leg as a scene file's [leg] table: {"shape": ..., its scene keys}."""

    @classmethod
    def from_table(cls, table, base_dir="."):
        """The leg of a scene file's [leg] table (its keys, without shape; paths relative to base_dir), or
        None if the table does not give its size (a CLI flag may give it)."""
        raise NotImplementedError(f"{cls.__name__} is not built from scene files")

    @classmethod
    def check_table(cls, table):
        """InputError unless every key of the [leg] table (without shape) is one this kind takes."""
        extra = sorted(set(table) - set(cls.scene_keys))
        if extra:
            hint = " (it needs shape = 'ellipse', --leg-shape ellipse)" if extra == ["aspect_ratio"] else ""
            raise InputError(f"[leg] {extra[0]} = {table[extra[0]]!r} does not go with shape = {cls.shape!r}{hint}; "
                             f"that shape takes {', '.join(sorted(cls.scene_keys))}")

    def scene_tables(self):
        """The scene file's tables that give this leg: {"leg": inputs()}."""
        return {"leg": self.inputs()}

    @property
    def underlying(self):
        return self

    @property
    def equivalent_radius_mm(self):
        return self.perimeter_mm / (2.0 * math.pi)

    def scaled(self, factor):
        """The same shape scaled about its axis by `factor` (self at 1)."""
        return self if factor == 1.0 else self.with_radius(self.equivalent_radius_mm * factor)

    def with_perimeter(self, perimeter_mm):
        """The same shape scaled about its axis to the given perimeter (mm) where the fabric sits."""
        return self.with_radius(perimeter_mm / (2.0 * math.pi))

    def section_radius(self, theta, z=0.0):
        """Distance of the surface from the axis (mm) at angles theta (rad) and heights z (mm)."""
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        return self.section(theta, z).r

    def centreline(self, z):
        """None: the sections are about the z axis (see the class doc)."""
        return None

    def to_local(self, x):
        """Points (n, 3) relative to their height's section centre (mm): x itself about a straight axis."""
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
        """Signed radial gap (mm) of points (n, 3) outside the surface offset by offset_mm; < 0 penetrates."""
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
        """grad g (n, 3) = e_rho - r_theta / rho e_theta - r_z e_z, normal to the surface rho = r(theta, z)
        (about the centreline c(z): the axial part less grad_xy g . c')."""
        local, found = self._local(x)
        rho, e_r, e_t, s = self._frames(local)
        g = e_r - (s.r_t / rho)[:, None] * e_t
        g[:, 2] = -s.r_z
        if found is not None:
            g[:, 2] -= np.einsum("nk,nk->n", g[:, :2], found[1])
        return g

    def gap_hessian(self, x):
        """Second derivative of g = rho - r(theta, z) (n, 3, 3), with grad theta = e_theta / rho:
        (1/rho - r_tt/rho^2) e_t e_t + r_t/rho^2 (e_r e_t + e_t e_r) - r_tz/rho (e_t e_z + e_z e_t) - r_zz e_z e_z.
        About a centreline c(z), g(x) = G(x_xy - c(z), z): H = J^T H_G J - (grad_xy G . c'') e_z e_z with
        J = d(x_xy - c, z)/dx."""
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
        """Curvature of the section (1/mm) at polar angles theta (rad), heights z (mm; default the fabric's
        centre): (r^2 + 2 r'^2 - r r'') / (r^2 + r'^2)^1.5, negative where the section is concave."""
        z = self.fabric_centre_height_mm if z is None else z
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        s = self.section(theta, z)
        return (s.r**2 + 2 * s.r_t**2 - s.r * s.r_tt) / (s.r**2 + s.r_t**2) ** 1.5

    def section_points(self, z, samples=SECTION_SAMPLES):
        """(samples, 2) points (mm) of the section at height z (mm), counter-clockwise from theta = 0."""
        theta = np.linspace(0.0, 2 * np.pi, samples, endpoint=False)
        r = self.section_radius(theta, np.full_like(theta, z))
        return np.column_stack([r * np.cos(theta), r * np.sin(theta)])

    def girth_mm(self, z):
        """A tape's girth (mm) at height z (mm): the perimeter of the section's convex hull (the fabric
        bridges a concave part of the section)."""
        from scipy.spatial import ConvexHull  # here, not at import: `import compfem` stays fast

        p = self.section_points(z)
        hull = p[ConvexHull(p).vertices]
        return float(np.sum(np.linalg.norm(hull - np.roll(hull, 1, axis=0), axis=1)))

    def to_input_frame(self, x):
        """Points (n, 3) of the leg's frame in the frame the leg was given in (the identity here)."""
        return np.asarray(x, float)

    def check_covers(self, low_mm, high_mm):
        """InputError unless the surface is defined over the heights [low, high] (mm)."""
        if self.height_range_mm is None:
            return
        lo, hi = self.height_range_mm
        if low_mm < lo - 1e-9 or high_mm > hi + 1e-9:
            raise InputError(
                f"the fabric, centred at {self.fabric_centre_height_mm:.4g} mm, spans {low_mm:.4g} to {high_mm:.4g} mm "
                f"up the leg, outside the leg's surface, {lo:.4g} to {hi:.4g} mm (heights from the floor along the "
                f"leg's axis): move its centre ({CENTRE}, --fabric-height) or shorten the fabric")

    def oriented(self, anterior_deg, medial_deg):
        """This leg with its anterior and medial directions known: angles (deg) round its axis in its own frame
        (legs.orientation); figures then label anterior, posterior, medial and lateral."""
        if "orientation" not in {f.name for f in fields(self)}:
            raise InputError(f"a {type(self).__name__} takes no orientation")
        return replace(self, orientation=Orientation(anterior_deg, medial_deg))

    def at_height(self, fabric_centre_height_mm):
        """The same leg with the fabric's centre at the given height (mm); perimeter_mm is the girth there."""
        if self.height_range_mm is None:
            return self
        lo, hi = self.height_range_mm
        z = check_range(CENTRE, fabric_centre_height_mm, lo, hi,
                        unit="mm (the leg's surface, in heights from the floor along its axis)")
        return replace(self, fabric_centre_height_mm=z)

    def wrap(self, theta0, theta, z, *, samples=SECTION_SAMPLES, levels=33):
        """Where a tube wrapped tight round the leg puts its points: the polar angles (rad) and radii (mm)
        of the points of the section's convex hull whose arc length from the angle theta0, as a fraction
        of the hull's perimeter, is (theta - theta0) / 2 pi. The uniform hoop stretch of frictionless
        contact on a prism (exact where the section is convex; across a concave part the tube bridges
        straight). A leg that varies along its height is wrapped at `levels` heights and interpolated."""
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
        """Largest change of the surface radius (mm) over one screw rise along the heights [low, high]:
        what a screw-periodic sector leaves out on this leg (0 on a prismatic leg)."""
        if "translation" in self.symmetry():
            return 0.0
        z = np.linspace(low_mm, high_mm - rise_mm, samples)
        theta = np.zeros_like(z)
        return float(np.max(np.abs(self.section_radius(theta, z + rise_mm) - self.section_radius(theta, z))))

    def screw_symmetry_breaker(self, rise_mm, low_mm, high_mm):
        """Why the leg is not invariant under the tube's screw motion over the fabric's heights [low, high] (mm),
        or None: from symmetry(), a taper within SCREW_TAPER_TOLERANCE over rise_mm (the helix's rise per
        turn, mm) kept."""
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
        """Default heights (mm) of surface_mesh's rows: the height range every SURFACE_STEP_MM, or
        UNBOUNDED_SPAN_MM about the fabric's centre on an unbounded leg."""
        if self.height_range_mm is None:
            low = self.fabric_centre_height_mm - 0.5 * UNBOUNDED_SPAN_MM
            high = low + UNBOUNDED_SPAN_MM
        else:
            low, high = self.height_range_mm
        return np.linspace(low, high, max(2, int(round((high - low) / SURFACE_STEP_MM)) + 1))

    def surface_mesh(self, heights_mm=None, *, points_around=360, frame="input"):
        """(points (n, 3) mm, triangles (m, 3) int) of the surface over rows at heights_mm (along the axis,
        mm; default surface_heights_mm), points_around + 1 points round each (the first repeated at 2 pi:
        the seam is a grid line), centreline offsets included; in the frame the leg was given in
        (frame="leg": its own, z along the axis). Points go round each row in turn, from the lowest."""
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
