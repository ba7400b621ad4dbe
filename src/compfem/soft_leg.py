"""The soft leg's old module name: compfem.legs.soft."""

from .legs.soft import (BONE_SCHEMA, MIN_TISSUE_MM, SOFT_SECTIONS, TISSUE_MODELS, Bone, SoftLeg, TissueLayer, default_grid,
                        makehuman_bones)

__all__ = ["BONE_SCHEMA", "MIN_TISSUE_MM", "SOFT_SECTIONS", "TISSUE_MODELS", "Bone", "SoftLeg", "TissueLayer",
           "default_grid", "makehuman_bones"]
