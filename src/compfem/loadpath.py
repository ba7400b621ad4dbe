"""Load paths: homotopies in one scalar s in [0, 1] that lead a System from a state it has to the one asked.

A LoadPath gives at(s), what the items see at s (a leg, a tissue stiffness scale, a pressure), and
describe(), its line in the report. solvers.continuation.follow steps s with one step controller;
the predictor of a step is the path's caller's (the equilibrium path's secant and radial predictors
for a growing leg, the last state for the others).
"""

import math
from dataclasses import dataclass


class LoadPath:
    """A homotopy in s in [0, 1]: at(0) is where the System is converged, at(1) where it is going."""

    def at(self, s):
        """What the items see at s."""
        raise NotImplementedError

    def describe(self):
        """One line for the report."""
        raise NotImplementedError


@dataclass(frozen=True)
class LegScaling(LoadPath):
    """The leg grown about its axis from the equivalent radius radius_start_mm to radius_final_mm (mm)."""

    leg: object
    radius_start_mm: float
    radius_final_mm: float

    def radius_mm(self, s):
        """The leg's equivalent radius (mm) at s."""
        return self.radius_start_mm + s * (self.radius_final_mm - self.radius_start_mm)

    def at(self, s):
        return self.leg.with_radius(self.radius_mm(s))

    def describe(self):
        return (f"leg grown about its axis from perimeter {2 * math.pi * self.radius_start_mm:.4g} mm to "
                f"{2 * math.pi * self.radius_final_mm:.4g} mm")


@dataclass(frozen=True)
class TissueStiffness(LoadPath):
    """The tissue's moduli scaled by start_scale^(1 - s): from start_scale times its own (s = 0) to its own."""

    start_scale: float

    def at(self, s):
        return self.start_scale ** (1.0 - s)

    def describe(self):
        return f"tissue stiffness from {self.start_scale:.3g} x to 1 x its own"


@dataclass(frozen=True)
class InternalPressure(LoadPath):
    """An internal pressure (kPa) raised linearly from start_kpa to final_kpa."""

    final_kpa: float
    start_kpa: float = 0.0

    def at(self, s):
        return self.start_kpa + s * (self.final_kpa - self.start_kpa)

    def describe(self):
        return f"internal pressure from {self.start_kpa:g} to {self.final_kpa:g} kPa"
