"""Leg kinds: the Leg protocol (base), the registry scene files build legs from (registry), and one module
per kind: cylinder (and the sliding lead-in), ellipse, profile (tapered), faceted, scanned (a surface
file; reading and slicing it in surface_file) and soft (tissue over bone under a rigid kind's skin)."""

from .base import GIRTH_RANGE_MM, SECTION_SAMPLES, Leg, Section
from .registry import LEG_KINDS, build_leg, leg_kind, leg_keys, leg_shapes, register_leg_kind
# one module per kind, imported (so registered) in the order scene files list the shapes
from .cylinder import Cylinder, LeadInCylinder
from .ellipse import EllipticCylinder, ellipse_polar, ellipse_semi_axes
from .profile import LegProfile
from .scanned import ScannedLeg
from .faceted import FacetedLeg
from .soft import Bone, SoftLeg, TissueLayer, makehuman_bones
from .orientation import Orientation, orientation_of
from .surface_file import MAKEHUMAN_LEFT_LEG, SHIPPED_LEGS, fit_axis, read_surface

__all__ = [
    "GIRTH_RANGE_MM", "LEG_KINDS", "MAKEHUMAN_LEFT_LEG", "SECTION_SAMPLES", "SHIPPED_LEGS", "Bone", "Cylinder",
    "EllipticCylinder", "FacetedLeg", "LeadInCylinder", "Leg", "LegProfile", "Orientation", "ScannedLeg", "Section", "SoftLeg",
    "TissueLayer", "build_leg", "ellipse_polar", "ellipse_semi_axes", "fit_axis", "leg_keys", "leg_kind", "leg_shapes",
    "makehuman_bones", "read_surface", "register_leg_kind",
]
