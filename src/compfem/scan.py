"""The scanned leg's old module name: compfem.legs.scanned (the leg) and compfem.legs.surface_file (reading it)."""

from .legs.scanned import RAYS, ScannedLeg
from .legs.surface_file import MAKEHUMAN_LEFT_LEG, fit_axis, read_surface

__all__ = ["MAKEHUMAN_LEFT_LEG", "RAYS", "ScannedLeg", "fit_axis", "read_surface"]
