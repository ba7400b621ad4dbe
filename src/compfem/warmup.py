"""Load numba's compiled kernels before anything is timed: a batch worker's first row, a benchmark.

It solves a whole tube (above the solvers in the layers, where kernels.py cannot reach), so it lives
beside the drivers rather than in kernels.py.
"""

import time
import warnings

from .gallery import small_tube
from .legs import Cylinder
from .plausibility import PlausibilityWarning
from .solvers import progress
from .solvers.static import solve


def load_kernels():
    """Solve a small whole tube once, so that numba's compiled kernels are loaded (or compiled on the
    first run after installing) before anything is timed; its plausibility warnings (a 40 mm tube is
    no leg) are not shown, nor its estimate line or progress bar (it is none of the user's solves). Returns
    the wall time (s)."""
    t = time.perf_counter()
    with warnings.catch_warnings(), progress.silenced():
        warnings.simplefilter("ignore", PlausibilityWarning)
        solve(small_tube(), Cylinder(56.0), model="full")
    return time.perf_counter() - t
