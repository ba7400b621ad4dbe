"""Equilibrium solvers: linear algebra, Newton, static contact continuation."""
