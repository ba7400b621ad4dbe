"""External loads other than contact: a uniform internal pressure on the fabric tube.

With the axial DOFs held, the work of a pressure p (MPa) on the lateral surface is p times the
enclosed volume, and the volume is the sum over the fabric's circumferential edges (a, b) of the
sector area between the axis and the edge, 1/2 rho_a rho_b sin(theta_b - theta_a), times the edge's
tributary height. Written in cylindrical DOFs this potential is exact, translation invariant and
has a symmetric Hessian, so a pressure load fits Newton and arc-length like the internal forces.
"""

import copy

import numpy as np


class TubePressure:
    """A uniform internal pressure `pressure_mpa` on the tube, an item of the System: the potential -p V(q)
    with the enclosed volume V(q) (mm^3), per element, its gradient and Hessian."""

    def __init__(self, model, pressure_mpa=0.0):
        self.model, self.pressure_mpa = model, float(pressure_mpa)
        cells = model.cells  # (n_el, 4): lower edge 0 -> 1, upper edge 3 -> 2
        self.height_mm = model.mesh.element_height_mm
        self._edges = ((0, 1), (3, 2))
        self.cells = cells

    def at(self, pressure_mpa):
        """This load at another pressure (MPa) (the volume's data shared)."""
        other = copy.copy(self)
        other.pressure_mpa = float(pressure_mpa)
        return other

    def assemble(self, state, out):
        """The System item: energy -p V, the load +p dV/dq (counted in the reference force), tangent -p H."""
        p = self.pressure_mpa
        V, dV, H = self.volume(state.q, tangent=out.tangent)
        out.add_generalised_force(-p * dV, external=True)
        out.add_energy(-p * V)
        if out.tangent:
            out.add_blocks("element", -p * H)


    def volume_mm3(self, q):
        return float(self.volume(q, tangent=False)[0])

    def volume(self, q, *, tangent=True):
        """(V mm^3, dV/dq per node (n, 3), element Hessians (n_el, 12, 12) or None)."""
        n = len(q)
        grad = np.zeros((n, 3))
        H = np.zeros((len(self.cells), 12, 12)) if tangent else None
        V = 0.0
        w = 0.5 * self.height_mm  # each element lends half its height to each of its two edges
        for a_local, b_local in self._edges:
            a, b = self.cells[:, a_local], self.cells[:, b_local]
            ra, ta, rb, tb = q[a, 0], q[a, 1], q[b, 0], q[b, 1]
            s, c = np.sin(tb - ta), np.cos(tb - ta)
            V += w * float(np.sum(0.5 * ra * rb * s))
            np.add.at(grad[:, 0], a, w * 0.5 * rb * s)
            np.add.at(grad[:, 0], b, w * 0.5 * ra * s)
            np.add.at(grad[:, 1], a, -w * 0.5 * ra * rb * c)
            np.add.at(grad[:, 1], b, w * 0.5 * ra * rb * c)
            if tangent:
                ra_, ta_, rb_, tb_ = 3 * a_local, 3 * a_local + 1, 3 * b_local, 3 * b_local + 1
                entries = {
                    (ra_, rb_): 0.5 * s,
                    (ra_, ta_): -0.5 * rb * c, (ra_, tb_): 0.5 * rb * c,
                    (rb_, ta_): -0.5 * ra * c, (rb_, tb_): 0.5 * ra * c,
                    (ta_, ta_): -0.5 * ra * rb * s, (tb_, tb_): -0.5 * ra * rb * s,
                    (ta_, tb_): 0.5 * ra * rb * s,
                }
                for (i, j), v in entries.items():
                    H[:, i, j] += w * v
                    if i != j:
                        H[:, j, i] += w * v
        return V, grad, H
