"""Constitutive laws: membranes for the loop structure, force-strain curves for the inlay yarn."""

from .membrane import MEMBRANE_LAWS, Hencky, MembraneLaw, NeoHookean, SaintVenantKirchhoff, membrane_law
from .yarn import YarnCurve, default_yarn_curve

__all__ = [
    "MEMBRANE_LAWS", "Hencky", "MembraneLaw", "NeoHookean", "SaintVenantKirchhoff", "membrane_law",
    "YarnCurve", "default_yarn_curve",
]
