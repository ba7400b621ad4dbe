"""A scanned leg: any surface meshio reads (in mm, cm or m, with z, y or x up), made smooth enough for contact.

The surface is sliced across its axis every `level_spacing_mm`; each slice is sampled along rays from
the axis (a slice a ray crosses other than once is not star-shaped about the axis, a ray that misses is
not closed round it). Each sampled section is cut to its first `harmonics` Fourier terms in theta, and
the terms are smoothed along the axis (a Gaussian of `smoothing_mm`) and interpolated by cubic splines,
so the surface r(theta, z) has continuous curvature however coarse the input facets are. The largest
radial deviation of that surface from the sampled input is reported (deviation_mm).
"""

import hashlib
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import InputError, check_positive, check_range, check_whole
from .base import GIRTH_RANGE_MM, Leg, Section, accepts_center_spelling
from .orientation import Orientation, shipped_orientation
from .registry import register_leg_kind
from .surface_file import (LENGTH_UNITS_MM, SHIPPED_LEGS, UP_AXES, axis_frame, axis_on_floor, fit_axis, frame_hint,
                           is_closed, outline_centroid, ray_radii, read_surface, slice_at, smooth_centres,
                           to_millimetres_z_up)

RAYS = 256  # rays per slice


def scan_orientation(leg, given):
    """A scanned leg's Orientation: `given` (an Orientation, or {"anterior", "medial"} input-frame directions),
    or a shipped leg's own (legs.orientation), or None."""
    if given is None or isinstance(given, Orientation):
        return given or shipped_orientation(leg)
    if not isinstance(given, dict) or set(given) != {"anterior", "medial"}:
        raise InputError(f"orientation must be an Orientation or {{'anterior': direction, 'medial': direction}} "
                         f"(3-vectors in the surface's frame), got {given!r}")
    return Orientation.from_directions(leg.rotation, given["anterior"], given["medial"])


@register_leg_kind
@accepts_center_spelling
@dataclass(frozen=True, eq=False)
class ScannedLeg(Leg):
    """A leg surface from a scan or body model, as r(theta, z) about its axis in the leg's own frame (z
    along the axis); see the module doc. Build it with `ScannedLeg.from_file`.

    Fields::

        levels_mm      heights (mm) of the sampled sections along the axis
        coefficients   (levels, 2 harmonics + 1) Fourier coefficients of r(theta) at each level, smoothed
        origin_mm, rotation  the leg frame in the input's: x_input = origin + rotation @ x_leg (the input frame is
                       the file's converted to mm with z up, see units and up_axis)
        valid_mm       (low, high) heights where every section is closed and star-shaped about the axis
        centres_mm     (levels, 2) the sections' centres (smoothed centroids) when the leg follows its
                       centreline, else None (the sections are about the straight axis)
        deviation_mm   largest radial deviation of the smooth surface from the sampled input over valid_mm
        level_deviation_mm  that deviation section by section (see deviation_near_mm)
        scale          the sections' radii times this about the axis, heights kept (1: the file's leg; the load path
                       and sweeps scale the leg so; a scene's [leg] scale gives a larger or smaller leg of the same
                       shape): not a unit conversion, that is units
        units, up_axis the file's length unit ("mm", "cm", "m") and the axis of it that points up the leg
                       ("z", "y", "x"), as read

    Heights (levels_mm, valid_mm, fabric_centre_height_mm) are from the floor (the file's up coordinate 0)
    along the fitted axis.
    """

    shape = "surface"
    scene_keys = {"surface": "string", "harmonics": "whole", "smoothing_mm": "number", "fabric_centre_height_mm": "number",
                  "scale": "number", "centreline": "bool", "units": tuple(LENGTH_UNITS_MM), "up_axis": tuple(UP_AXES)}

    levels_mm: np.ndarray
    coefficients: np.ndarray
    origin_mm: np.ndarray
    rotation: np.ndarray
    valid_mm: tuple
    deviation_mm: float
    source: str = ""
    fabric_centre_height_mm: float = 0.0
    scale: float = 1.0
    harmonics: int = 8
    smoothing_mm: float = 5.0
    problems: tuple = ()  # (height mm, why) of the sections that are not usable
    level_deviation_mm: np.ndarray | None = None
    centres_mm: np.ndarray | None = None
    units: str = "mm"
    up_axis: str = "z"
    orientation: object = None  # legs.orientation.Orientation, or None: not known (a shipped leg's is)

    @classmethod
    def from_file(cls, path, axis=None, *, fabric_centre_height_mm=None, harmonics=8, smoothing_mm=5.0,
                  level_spacing_mm=2.0, axis_window_mm=150.0, centreline=False, fabric_center_height_mm=None,
                  units="mm", up_axis="z", orientation=None):
        """Read a surface (STL, PLY, OBJ, VTK/VTP, ...) and smooth it; see the class doc.

        Arguments::

            units     the file's length unit: "mm" (default), "cm" or "m" (converted to mm)
            up_axis   the file's axis that points up the leg: "z" (default), "y" (as glTF, OBJ and MakeHuman
                      write it: (x, y, z) -> (x, -z, y)) or "x" ((x, y, z) -> (y, z, x)); heights are then
                      from the floor (that axis's 0) along the fitted axis

            axis  None (fitted: the line through the slice centroids, within axis_window_mm of the fabric's
                  height if given) or (point, direction) in the input frame
            fabric_centre_height_mm  where the fabric's centre sits, as a height from the floor along the axis
                  (mm; the leg frame's z is 0 where the axis crosses the floor, the input's z = 0); default: the
                  middle of the valid range
            harmonics      Fourier terms kept round each section (more: closer to the input, less smooth; on the
                           shipped body-model cage 8 keeps the band mean of 12 to 0.1 % without its facets'
                           curvature, validation/out/makehuman_leg.md)
            smoothing_mm   Gaussian width along the axis (0: none)
            centreline     False: the sections about the straight axis (fitted near the fabric), enough for a
                           fabric of a few hundred millimetres; True: about their own centres, smoothed along
                           the leg (the axis fitted to the whole leg): a leg bends, and a whole stocking from
                           ankle to thigh follows it (the section centres of the shipped leg move 90 mm)
            fabric_center_height_mm  the old spelling of fabric_centre_height_mm
            orientation    None (known for a shipped leg, else not), an Orientation (angles in the leg's frame) or
                           {"anterior": (x, y, z), "medial": (x, y, z)}: directions in the input frame
        """
        if fabric_center_height_mm is not None:
            if fabric_centre_height_mm is not None:
                raise InputError("ScannedLeg.from_file: give fabric_centre_height_mm or its old spelling "
                                 "fabric_center_height_mm, not both")
            fabric_centre_height_mm = fabric_center_height_mm
        if fabric_centre_height_mm is not None:
            fabric_centre_height_mm = check_range("fabric_centre_height_mm", fabric_centre_height_mm, -5000.0, 5000.0,
                                                  unit="mm from the floor along the leg's axis")
        harmonics = check_whole("harmonics", harmonics, 1, RAYS // 4)
        smoothing_mm = 0.0 if smoothing_mm == 0 else check_positive("smoothing_mm", smoothing_mm, upper=100.0, unit="mm")
        level_spacing_mm = check_positive("level_spacing_mm", level_spacing_mm, upper=50.0, unit="mm")
        points, triangles = read_surface(path)
        points = to_millimetres_z_up(points, units, up_axis)
        extent = float(np.ptp(points, axis=0).max())
        if not 20.0 <= extent <= 5000.0:
            raise InputError(f"leg surface {path}: it is {extent:.3g} mm across read in {units}, not a leg (20 to "
                             f"5000 mm){frame_hint(points) or ': give its units, [leg] units or --leg-units'}")
        if axis is None:
            try:
                origin, direction = fit_axis(points, triangles, window_mm=axis_window_mm,
                                             near_height_mm=None if centreline else fabric_centre_height_mm)
            except InputError as exc:  # say which file
                raise InputError(str(exc).replace("leg surface:", f"leg surface {path}:", 1)) from None
        else:
            try:
                origin, direction = (np.asarray(v, float).reshape(3) for v in axis)
            except (TypeError, ValueError):
                raise InputError(f"axis must be (point, direction), two 3-vectors in mm, got {axis!r}") from None
            if not (np.all(np.isfinite(origin)) and np.all(np.isfinite(direction))) or np.linalg.norm(direction) == 0:
                raise InputError(f"axis must be a finite point and a non-zero direction, got {axis!r}")
            direction = direction / np.linalg.norm(direction) * (1 if direction[2] >= 0 else -1)
        origin, rotation = axis_on_floor(origin, direction), axis_frame(direction)
        local = (points - origin) @ rotation
        levels = np.arange(local[:, 2].min() + level_spacing_mm / 2, local[:, 2].max(), level_spacing_mm)
        angles = np.linspace(0.0, 2 * np.pi, RAYS, endpoint=False)
        radii, problems = np.full((len(levels), RAYS), np.nan), []
        slices = [slice_at(local, triangles, level) for level in levels]
        centres = None
        if centreline:
            centres = np.array([outline_centroid(seg) if len(seg) >= 3 and is_closed(seg) else (np.nan, np.nan) for seg in slices])
            centres = smooth_centres(centres, smoothing_mm / level_spacing_mm)
        for k, (level, seg) in enumerate(zip(levels, slices)):  # per slice, vectorised over its segments and rays
            if len(seg) < 3 or (centres is not None and not np.all(np.isfinite(centres[k]))):
                problems.append((float(level), "the surface does not go round the axis there"))
                continue
            if centres is not None:
                seg = seg - centres[k]
            r, count = ray_radii(seg, angles)
            where = "its centre" if centreline else "the axis"
            if np.any(count == 0):
                problems.append((float(level), f"the section is not closed round {where}"))
            elif np.any(count > 1):
                problems.append((float(level), f"the section is not star-shaped about {where} (a ray from it "
                                               "crosses it more than once)"))
            else:
                radii[k] = r
        good = np.all(np.isfinite(radii), axis=1)
        if good.sum() < 4:
            raise InputError(f"leg surface {path}: fewer than four sections are closed and star-shaped about the "
                             f"axis ({problems[0][1] if problems else 'none found'}){frame_hint(points)}")
        # the longest run of usable sections
        runs = np.split(np.flatnonzero(good), np.flatnonzero(np.diff(np.flatnonzero(good)) > 1) + 1)
        run = max(runs, key=len)
        levels, radii = levels[run], radii[run]
        centres = None if centres is None else centres[run]
        spectrum = np.fft.rfft(radii, axis=1) / RAYS
        coefficients = np.column_stack([spectrum[:, 0].real]
                                       + [c for k in range(1, harmonics + 1)
                                          for c in (2 * spectrum[:, k].real, -2 * spectrum[:, k].imag)])
        if smoothing_mm > 0:
            from scipy.ndimage import gaussian_filter1d  # here, not at import: `import compfem` stays fast

            coefficients = gaussian_filter1d(coefficients, smoothing_mm / level_spacing_mm, axis=0, mode="nearest")
        valid = (float(levels[0]), float(levels[-1]))
        centre = 0.5 * sum(valid) if fabric_centre_height_mm is None else fabric_centre_height_mm
        leg = cls(levels_mm=levels, coefficients=coefficients, origin_mm=origin, rotation=rotation, valid_mm=valid,
                  deviation_mm=0.0, source=str(path), harmonics=harmonics, smoothing_mm=smoothing_mm,
                  problems=tuple(problems), fabric_centre_height_mm=valid[0], centres_mm=centres, units=units,
                  up_axis=up_axis)
        smooth = leg.section_radius(angles[None, :], levels[:, None])
        per_level = np.max(np.abs(smooth - radii), axis=1)
        leg = replace(leg, deviation_mm=float(per_level.max()), level_deviation_mm=per_level)
        return replace(leg.at_height(centre), orientation=scan_orientation(leg, orientation))

    @classmethod
    def from_table(cls, table, base_dir="."):
        """The scanned leg of a [leg] table: surface a file relative to base_dir, or a shipped leg's name."""
        if "surface" not in table:
            raise InputError("[leg] shape = 'surface' needs surface = a file meshio reads (relative to the scene file)")
        path = Path(table["surface"])
        path = path if path.is_absolute() else Path(base_dir) / path
        if not path.exists() and (SHIPPED_LEGS / table["surface"]).is_file():
            path = SHIPPED_LEGS / table["surface"]  # a leg shipped with compfem, by its file name
        scale = check_positive("[leg] scale (the sections' radii times this, heights kept; a file's units are [leg] "
                               "units)", table.get("scale", 1.0), upper=5.0)
        leg = cls.from_file(path, fabric_centre_height_mm=table.get("fabric_centre_height_mm"),
                            **{k: table[k] for k in ("harmonics", "smoothing_mm", "centreline", "units", "up_axis")
                               if k in table})
        return leg.scaled(scale)

    # -- the smooth surface --------------------------------------------------------------------------
    @property
    def height_range_mm(self):
        return self.valid_mm

    @cached_property
    def _splines(self):
        from scipy.interpolate import CubicSpline  # here, not at import: `import compfem` stays fast

        f = CubicSpline(self.levels_mm, self.coefficients, axis=0)
        return f, f.derivative(), f.derivative(2)

    @cached_property
    def _centre_splines(self):
        from scipy.interpolate import CubicSpline  # here, not at import: `import compfem` stays fast

        f = CubicSpline(self.levels_mm, self.centres_mm, axis=0)
        return f, f.derivative(), f.derivative(2)

    def centreline(self, z):
        """The sections' centres (n, 2) mm and their first and second derivatives along z at heights z (mm,
        held constant beyond the valid range), or None when the sections are about the straight axis."""
        if self.centres_mm is None:
            return None
        z = np.asarray(z, float)
        inside = ((z >= self.valid_mm[0]) & (z <= self.valid_mm[1]))[:, None]
        z = np.clip(z, *self.valid_mm)
        c, dc, d2c = (f(z) for f in self._centre_splines)
        return c, np.where(inside, dc, 0.0), np.where(inside, d2c, 0.0)

    def section(self, theta, z):
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        shape = theta.shape
        theta, z = theta.ravel(), np.clip(z.ravel(), *self.valid_mm)
        c, dc, d2c = (f(z) * self.scale for f in self._splines)  # (n, 2K + 1)
        k = np.arange(1, self.harmonics + 1)
        cos, sin = np.cos(np.outer(theta, k)), np.sin(np.outer(theta, k))
        a, b = slice(1, None, 2), slice(2, None, 2)

        def series(coef, order):  # d^order/dtheta^order of sum a_k cos k theta + b_k sin k theta
            if order == 0:
                return coef[:, 0] + np.sum(coef[:, a] * cos + coef[:, b] * sin, axis=1)
            if order == 1:
                return np.sum(k * (coef[:, b] * cos - coef[:, a] * sin), axis=1)
            return -np.sum(k * k * (coef[:, a] * cos + coef[:, b] * sin), axis=1)

        out = Section(series(c, 0), series(c, 1), series(c, 2), series(dc, 0), series(d2c, 0), series(dc, 1))
        return Section(*(v.reshape(shape) for v in out))

    @property
    def perimeter_mm(self):
        return self.girth_mm(self.fabric_centre_height_mm)

    def with_radius(self, radius_mm):
        return replace(self, scale=self.scale * radius_mm / self.equivalent_radius_mm)

    def at_height(self, fabric_centre_height_mm):
        leg = super().at_height(fabric_centre_height_mm)
        girth = leg.girth_mm(leg.fabric_centre_height_mm)
        lo, hi = GIRTH_RANGE_MM
        if not lo <= girth <= hi:
            unit = next((u for u, mm in (("cm", 10.0), ("m", 1000.0)) if lo <= girth * mm <= hi), None)
            fix = (f": is the file in {unit}, not {self.units}? [leg] units = \"{unit}\", --leg-units {unit}"
                   if unit and self.units == "mm" else ": are the file's units and up axis right? [leg] units, up_axis")
            raise InputError(f"leg surface {self.source}: girth {girth:.4g} mm at the fabric's height "
                             f"{leg.fabric_centre_height_mm:g} mm (from the floor along the leg's axis) is outside "
                             f"[{lo:g}, {hi:g}] mm{fix}")
        return leg

    def deviation_near_mm(self, low_mm, high_mm):
        """Largest radial deviation (mm) of the smooth surface from the input over the heights [low, high]."""
        near = (self.levels_mm >= low_mm - 1e-9) & (self.levels_mm <= high_mm + 1e-9)
        return float(self.level_deviation_mm[near].max()) if near.any() else self.deviation_mm

    def to_input_frame(self, x):
        return self.origin_mm + np.asarray(x, float) @ self.rotation.T

    def symmetry(self):
        return frozenset()

    @cached_property
    def _key(self):
        """What identifies this leg (for equality and hashing)."""
        h = hashlib.sha256()
        for a in (self.levels_mm, self.coefficients, self.origin_mm, self.rotation,
                  np.zeros(0) if self.centres_mm is None else self.centres_mm):
            h.update(np.ascontiguousarray(a, float).tobytes())
        return h.hexdigest(), self.fabric_centre_height_mm, self.scale

    def __eq__(self, other):
        return isinstance(other, ScannedLeg) and self._key == other._key

    def __hash__(self):
        return hash(self._key)

    def __getstate__(self):  # ship the coefficients, not the splines
        state = dict(self.__dict__)
        for cached in ("_splines", "_centre_splines", "_key"):
            state.pop(cached, None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    def family(self):
        return ("surface", self._key[0], self.fabric_centre_height_mm)

    def inputs(self):
        """The leg as a scene file's [leg] table."""
        return {"shape": "surface", "surface": self.source, "fabric_centre_height_mm": self.fabric_centre_height_mm,
                "harmonics": self.harmonics, "smoothing_mm": self.smoothing_mm, "scale": self.scale,
                **({"centreline": True} if self.centres_mm is not None else {}),
                **({"units": self.units} if self.units != "mm" else {}),
                **({"up_axis": self.up_axis} if self.up_axis != "z" else {})}

    def _centreline_report(self, low_mm, high_mm):
        if self.centres_mm is None:
            return {"centreline": "the sections are about the straight axis"}
        near = np.ones(len(self.levels_mm), bool) if low_mm is None else (
            (self.levels_mm >= low_mm - 1e-9) & (self.levels_mm <= high_mm + 1e-9))
        travel = np.ptp(self.centres_mm[near], axis=0) if near.any() else np.zeros(2)
        return {"centreline": "the sections are about their own centres (the leg's bend followed)",
                "centreline_travel_mm": float(np.hypot(*travel))}

    def report(self, low_mm=None, high_mm=None):
        """What was made of the input surface (for the result's report); with the fabric's heights
        [low, high] (mm), the largest deviation there."""
        near = {} if low_mm is None else {"deviation_over_fabric_mm": self.deviation_near_mm(low_mm, high_mm)}
        return {"source": self.source, **near, "axis_point_mm": self.origin_mm.tolist(),
                "axis_direction": self.rotation[:, 2].tolist(), "valid_height_mm": list(self.valid_mm),
                "harmonics": self.harmonics, "smoothing_mm": self.smoothing_mm,
                "largest_deviation_mm": self.deviation_mm, **self._centreline_report(low_mm, high_mm),
                "note": "deviations are radial, of the smoothed surface from the input's sections across the axis",
                "sections_left_out": [f"z = {z:.1f} mm: {why}" for z, why in self.problems][:20]}
