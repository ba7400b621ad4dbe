"""Which way a leg faces: the anatomical directions round it, where they are known.

A leg's angles round its axis are measured in its own frame (from its x axis, counter-clockwise seen from
above). An `Orientation` says which of those angles faces the front (anterior: the shin) and which faces
the other leg (medial); posterior and lateral are opposite them. Figures label the four directions only on
a leg whose orientation is known: a leg built with one (`leg.oriented(...)`, or `ScannedLeg.from_file(...,
orientation=...)`), or the shipped MakeHuman leg, whose file says it (data/legs/README.md: +x is the body's
left side, the toes point to -y; it is a left leg, so the medial side is -x).
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, check_range

#: the directions (input frame) of the shipped legs, by file name: (anterior, medial)
SHIPPED_DIRECTIONS = {"makehuman_left_leg.ply": ((0.0, -1.0, 0.0), (-1.0, 0.0, 0.0))}
#: the anterior and medial directions are about a right angle apart (projected on a tilted leg's section)
RIGHT_ANGLE_TOLERANCE_DEG = 45.0


@dataclass(frozen=True)
class Orientation:
    """The anterior and medial directions of a leg as angles (deg) round its axis in its own frame (from its
    x axis, counter-clockwise); posterior and lateral are opposite them (180 deg on)."""

    anterior_deg: float
    medial_deg: float

    def __post_init__(self):
        for name in ("anterior_deg", "medial_deg"):
            value = check_range(f"orientation {name}", getattr(self, name), -360.0, 360.0, unit="deg")
            object.__setattr__(self, name, float(value) % 360.0)
        apart = abs((self.medial_deg - self.anterior_deg + 180.0) % 360.0 - 180.0)
        if abs(apart - 90.0) > RIGHT_ANGLE_TOLERANCE_DEG:
            raise InputError(f"orientation: the medial side ({self.medial_deg:g} deg) must lie about a right angle "
                             f"from the anterior ({self.anterior_deg:g} deg) round the leg, within "
                             f"{RIGHT_ANGLE_TOLERANCE_DEG:g} deg; they are {apart:.0f} deg apart")

    def directions_deg(self):
        """{"anterior": deg, "medial": deg, "posterior": deg, "lateral": deg} in [0, 360)."""
        a, m = self.anterior_deg, self.medial_deg
        return {"anterior": a, "medial": m, "posterior": (a + 180.0) % 360.0, "lateral": (m + 180.0) % 360.0}

    @classmethod
    def from_directions(cls, rotation, anterior, medial):
        """The orientation of a leg whose frame is `rotation` (x_input = origin + rotation @ x_leg) from its
        anterior and medial directions in the input frame (3-vectors), projected across its axis."""
        angles = []
        for name, direction in (("anterior", anterior), ("medial", medial)):
            try:
                local = np.asarray(rotation, float).T @ np.asarray(direction, float).reshape(3)
            except (TypeError, ValueError):
                raise InputError(f"orientation {name} must be a direction, a 3-vector, got {direction!r}") from None
            if not np.all(np.isfinite(local)) or math.hypot(local[0], local[1]) < 1e-6 * max(np.linalg.norm(local), 1e-300):
                raise InputError(f"orientation {name} {direction!r} must be a finite direction across the leg's axis")
            angles.append(math.degrees(math.atan2(local[1], local[0])))
        return cls(*angles)


def shipped_orientation(leg):
    """The orientation of a leg read from a shipped surface whose directions are known, else None."""
    source = getattr(leg, "source", "")
    directions = SHIPPED_DIRECTIONS.get(Path(source).name) if source else None
    if directions is None or getattr(leg, "rotation", None) is None:
        return None
    return Orientation.from_directions(leg.rotation, *directions)


def orientation_of(leg):
    """The Orientation of `leg` (under a probe: the leg's), or None where it is not known."""
    if leg is None:
        return None
    for candidate in (leg, getattr(leg, "underlying", None), getattr(leg, "surface", None)):
        found = getattr(candidate, "orientation", None)
        if isinstance(found, Orientation):
            return found
    return None
