"""compfem: interface pressure of knitted compression stockings from a hybrid mesoscale FE model."""

from .errors import ConvergenceError, InputError, YarnStrainOutOfRange
from .knit import ANKLE, CALF, PAPER_PERIMETERS_MM, Zone
from .laplace import uniform_state
from .legs import Cylinder
from .materials import Hencky, NeoHookean, SaintVenantKirchhoff, YarnCurve, membrane_law
from .model import Fabric, Model
from .results import Result
from .solvers.static import solve

__version__ = "0.1.0"

__all__ = [
    "ANKLE", "CALF", "PAPER_PERIMETERS_MM", "ConvergenceError", "Cylinder", "Fabric", "Hencky",
    "InputError", "Model", "NeoHookean", "Result", "SaintVenantKirchhoff", "YarnCurve",
    "YarnStrainOutOfRange", "Zone", "membrane_law", "solve", "uniform_state",
]
