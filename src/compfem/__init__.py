"""compfem: interface pressure of knitted compression stockings from a hybrid mesoscale FE model."""

from .execution import execution
from .errors import ConvergenceError, InputError, WallTimeExceeded, YarnStrainOutOfRange
from .knit import ANKLE, CALF, PAPER_PERIMETERS_MM, Zone
from .hoop import uniform_state
from .identify import identify_yarn
from .legs import (Bone, Cylinder, EllipticCylinder, FacetedLeg, Leg, LegProfile, ScannedLeg, Section, SoftLeg, TissueLayer,
                   register_leg_kind)
from . import scan, soft_leg  # the old module names of the scanned and soft legs
from .materials import Hencky, NeoHookean, SaintVenantKirchhoff, YarnCurve, membrane_law
from .model import Fabric, Model
from .inflation import inflate
from .results import Result
from .observables import Observable, SceneKind, observable, register_observable, unregister_observable
from .solvers.options import SolverOptions
from .solvers.explicit import slide
from .solvers.static import EquilibriumPath, solve
from .sweep import arclength_sweep, sweep
from .stocking import Stocking, StockingZone
from .sizes import SizeChart
from .probe import Probe
from .materials.tissue import NeoHookeanTissue
from .tissue import TissueGrid
from .scene import Scene
from .system import Item, ItemKind, System, register_item_kind
from .batch import Plan, batch  # the function (compfem.batch the module stays importable)
from .design import design  # the function (compfem.design the module stays importable: from compfem.design import ...)

from .deck import read_deck_result, write_deck
from .version import __version__

__all__ = [
    "ANKLE", "CALF", "PAPER_PERIMETERS_MM", "ConvergenceError", "Cylinder", "EllipticCylinder", "EquilibriumPath",
    "FacetedLeg", "Fabric", "Plan", "Probe", "Scene", "SoftLeg", "Bone", "TissueLayer", "TissueGrid", "NeoHookeanTissue", "SizeChart", "Stocking", "StockingZone", "design", "Hencky", "LegProfile", "ScannedLeg",
    "InputError", "Leg", "Model", "NeoHookean", "Result", "SaintVenantKirchhoff", "SolverOptions", "YarnCurve",
    "Section", "WallTimeExceeded", "YarnStrainOutOfRange", "Zone", "arclength_sweep", "batch", "execution", "identify_yarn", "inflate", "membrane_law",
    "register_leg_kind", "slide", "solve", "sweep", "write_deck", "read_deck_result",
    "uniform_state", "Item", "ItemKind", "System", "register_item_kind",
    "Observable", "SceneKind", "observable", "register_observable", "unregister_observable",
]
