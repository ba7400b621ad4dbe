"""Cylindrical nodal coordinates q = (rho, theta, z) as the unknowns.

Physics is evaluated in Cartesian positions x(q) = (rho cos theta, rho sin theta, z); forces and
tangents are pulled back with the nodal Jacobian T = dx/dq. Sliding around the leg axis is then
linear in the unknowns, which keeps Newton quadratic through the large circumferential motions of a
soft tube (twist from the helical yarn, yarn ends at the free edges).
"""

import numpy as np


def to_cylindrical(x):
    """(n, 3) Cartesian -> (n, 3) (rho, theta, z)."""
    return np.column_stack([np.hypot(x[:, 0], x[:, 1]), np.arctan2(x[:, 1], x[:, 0]), x[:, 2]])


def to_cartesian(q):
    """(n, 3) (rho, theta, z) -> (n, 3) Cartesian."""
    return np.column_stack([q[:, 0] * np.cos(q[:, 1]), q[:, 0] * np.sin(q[:, 1]), q[:, 2]])


def jacobian(q):
    """T = dx/dq per node, (n, 3, 3)."""
    c, s, r = np.cos(q[:, 1]), np.sin(q[:, 1]), q[:, 0]
    T = np.zeros((len(q), 3, 3))
    T[:, 0, 0], T[:, 0, 1] = c, -r * s
    T[:, 1, 0], T[:, 1, 1] = s, r * c
    T[:, 2, 2] = 1.0
    return T


def force_curvature(q, f):
    """sum_i f_i d2x_i/dq2 per node, (n, 3, 3), for Cartesian nodal forces f (n, 3)."""
    c, s, r = np.cos(q[:, 1]), np.sin(q[:, 1]), q[:, 0]
    f_t = -s * f[:, 0] + c * f[:, 1]  # circumferential component
    f_r = c * f[:, 0] + s * f[:, 1]  # radial component
    H = np.zeros((len(q), 3, 3))
    H[:, 0, 1] = H[:, 1, 0] = f_t
    H[:, 1, 1] = -r * f_r
    return H
