"""One system of unknowns and the items that load it.

A `System` owns the unknowns of its bodies (the fabric's cylindrical nodal coordinates, and a soft
leg's tissue displacements where there is one) and assembles its items into one residual, tangent and
potential. Every item has one signature, `assemble(state, out)`: it adds its energy (N mm), its nodal
forces and its tangent into the `Assembly` `out`. Contact items also implement `update(state)` (the
augmented-Lagrangian multiplier update) and `constraint_error_mm(state)`. Items are duck-typed: the `Item`
base class gives the defaults (no multipliers, no constraint, not state-only) to user items that want them.

The fabric's items may add Cartesian nodal forces (pulled back to the cylindrical unknowns with
T = dx/dq, and the force-curvature term sum_i f_i d2x_i/dq2 added to the tangent once, over the total
force) or forces directly in the unknowns (`add_generalised_force`). The fabric's own items (membrane,
connectors, bending) depend on the state alone: their part is kept for the last state evaluated, so that
a multiplier update at the same state costs only the contact.
"""

import math
from dataclasses import fields, is_dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from . import dofs
from .errors import InputError, InvalidTrial
from .model import fabric_items


class Item:
    """What loads a System: membrane, connectors, bending, contact, pressure loads, tissue, ...

    Items are duck-typed; this base class gives the defaults (no multipliers, no constraint, not
    state-only). Class attributes: ``unknowns``, the bodies whose unknowns it touches (("fabric",),
    ("tissue",) or both), and ``state_only``, True when the contribution depends on the state alone
    (no multipliers, no load parameter): the System keeps it across multiplier updates at one state.

    See Also
    --------
    ItemKind : A scene-nameable value that builds an item.
    System : What assembles the items.
    """

    unknowns = ("fabric",)
    state_only = False

    def assemble(self, state, out):
        """Add the item's energy, forces and tangent at a state into an assembly.

        Parameters
        ----------
        state : SystemState
            The unknowns (q: rho mm, theta rad, z mm) and positions x (mm) the item reads.
        out : Assembly
            Where to add energy (N mm), forces (N) and the tangent (N/mm).
        """
        raise NotImplementedError

    def update(self, state):
        """Update multipliers at a converged state (contact items); nothing by default.

        Parameters
        ----------
        state : SystemState
            The converged state.
        """

    def constraint_error_mm(self, state):
        """Return the largest violation of this item's constraint at a state.

        Parameters
        ----------
        state : SystemState
            The state.

        Returns
        -------
        float or None
            The violation (mm); None for an item without a constraint.
        """
        return None


class SystemState:
    """The unknowns of a System at one point, with what items read from them: the fabric's cylindrical
    coordinates q (n, 3), its Cartesian positions x (mm) and nodal Jacobians T = dx/dq; the tissue's
    displacements u (n_t, 3) mm and skin positions where there is a tissue."""

    def __init__(self, system, q, u=None, x=None, jacobian=None):
        self.system, self.q, self.u, self.x, self.jacobian = system, q, u, x, jacobian

    @property
    def tissue_positions_mm(self):
        return self.system.tissue.mesh.nodes_mm + self.u


class Assembly:
    """What the items add at one state: energy (N mm); on the fabric, Cartesian nodal forces (n, 3) N,
    forces in the unknowns (generalised, (n, 3)), the tangent's CSR data (None: no tangent) and the
    constant tangent parts added last; on the tissue, nodal forces and CSR data; coupling matrices over
    the joint free unknowns; and the external (contact) forces the residual is measured against."""

    def __init__(self, system, state, energy_nmm, cartesian_forces_n, generalised, data, tangent, *, reference=True):
        self.system, self.state, self.tangent, self.reference = system, state, tangent, reference
        self.energy_nmm = energy_nmm
        self.cartesian_forces_n = cartesian_forces_n
        self.generalised = list(generalised)  # (n, 3) terms added in turn to the pulled-back forces
        self.data = data
        self.constant_data = []
        self.external = [[], []]  # per body: free-vector terms of the reference force
        self.tissue_forces_n = None
        self.tissue_data = None
        self.coupling = []

    @property
    def model(self):
        return self.system.model

    def add_energy(self, energy_nmm):
        self.energy_nmm += energy_nmm

    def add_cartesian_force(self, forces_n, *, external=False):
        """Nodal Cartesian forces (n, 3) N = dPi/dx on the fabric; external: they also count in the force
        the residual is measured against (a contact's or a load's)."""
        self.cartesian_forces_n = self.cartesian_forces_n + forces_n
        if external and self.reference:
            T = self.state.jacobian
            self.external[0].append(-self.model.scatter_free(np.einsum("nij,ni->nj", T, forces_n)))

    def add_generalised_force(self, forces, *, external=False):
        """Forces (n, 3) in the fabric's cylindrical unknowns (N, N mm, N) = dPi/dq; external as above,
        with the opposite sign (a potential -p V(q) gives the load +p dV)."""
        self.generalised.append(forces)
        if external and self.reference:
            self.external[0].append(-self.model.scatter_free(forces))

    def add_cartesian_node_blocks(self, blocks):
        """Nodal Cartesian tangents (n, 3, 3) N/mm on the fabric, pulled back to the unknowns."""
        if self.data is not None:
            self.model.add_blocks(self.data, "node", blocks, q=self.state.q)

    def add_blocks(self, kind, blocks):
        """Local blocks in the fabric's unknowns (Model.add_blocks kinds: element, connector, node)."""
        if self.data is not None:
            self.model.add_blocks(self.data, kind, blocks)

    def add_tissue(self, forces_n, data):
        """The tissue body's own nodal forces (n_t, 3) N and its tangent's CSR data (None without a tangent)."""
        self.add_tissue_force(forces_n)
        if data is not None:
            self.tissue_data = data

    def add_tissue_force(self, forces_n, *, external=False):
        """Nodal forces (n_t, 3) N on the tissue (added to its own); external: counted in the reference."""
        self.tissue_forces_n = forces_n if self.tissue_forces_n is None else self.tissue_forces_n + forces_n
        if external and self.reference:
            self.external[1].append(forces_n.ravel()[self.system.tissue.free])

    def add_coupling(self, matrix):
        """A sparse matrix over the joint free unknowns (fabric's first, then the tissue's)."""
        if self.tangent:
            self.coupling.append(matrix)


class FabricPart:
    """The fabric's state-only items at one state q: positions x, energy, Cartesian forces, generalised
    forces and the tangent's CSR data (None without a tangent); the Jacobians T = dx/dq on first use."""

    def __init__(self, q, x, energy_nmm, cartesian_forces_n, generalised, data, constant_data):
        self.q, self.x = q, x
        self.energy_nmm, self.cartesian_forces_n = energy_nmm, cartesian_forces_n
        self.generalised, self.data, self.constant_data = generalised, data, constant_data

    @cached_property
    def jacobian(self):
        return dofs.jacobian(self.q)


class System:
    """One system of unknowns: the fabric's model and a tissue body, if any, with the items that load them.

    ``evaluate(state) -> (R free vector, K free CSR or None, reference force norm, total potential)``
    is the signature Newton takes; the state is the fabric's q (n, 3), or (q, u) with a tissue.

    Parameters
    ----------
    model : Model
        The fabric's model (its DOF map and CSR pattern).
    items : sequence of Item
        The items (the fabric's own and the loads).
    tissue : TissueBody, optional
        A soft leg's tissue body.
    phases : Phases, optional
        Where to time the assembly.

    Raises
    ------
    InputError
        An item that touches the tissue's unknowns without a tissue.
    """

    def __init__(self, model, items, *, tissue=None, phases=None):
        self.model, self.tissue = model, tissue
        self.items = tuple(items)
        for item in self.items:
            if tissue is None and "tissue" in getattr(item, "unknowns", ("fabric",)):
                raise InputError(f"{type(item).__name__} touches a tissue's unknowns: it needs a soft leg (SoftLeg)")
        self.fabric_items = tuple(i for i in self.items if getattr(i, "state_only", False))
        self.loads = tuple(i for i in self.items if not getattr(i, "state_only", False))
        self.phases = phases
        self.n_fabric = model.n_dofs
        self.n = model.n_dofs + (tissue.n_dofs if tissue is not None else 0)
        self._last_part = None

    @classmethod
    def of_fabric(cls, model, loads=(), *, tissue=None, phases=None):
        """Build the system of the fabric's own items (membrane, connectors, bending) and given loads.

        Parameters
        ----------
        model : Model
            The fabric's model.
        loads : sequence of Item, optional
            Load items (contact, pressure, ...).
        tissue : TissueBody, optional
            A soft leg's tissue body.
        phases : Phases, optional
            Where to time the assembly.

        Returns
        -------
        System
            The system.
        """
        return cls(model, [*fabric_items(model), *loads], tissue=tissue, phases=phases)

    def with_items(self, items, *, phases=None):
        """Return the same system with other load items (the fabric's own kept, with their cached state).

        Parameters
        ----------
        items : sequence of Item
            The new load items.
        phases : Phases, optional
            Where to time the assembly (default this system's).

        Returns
        -------
        System
            The new system.
        """
        other = System(self.model, self.fabric_items + tuple(items), tissue=self.tissue, phases=phases or self.phases)
        other._last_part = self._last_part
        return other

    # -- unknowns ------------------------------------------------------------------------------------
    def expand(self, state, du):
        """Add a step on the free unknowns to a state.

        Parameters
        ----------
        state : numpy.ndarray or tuple
            The fabric's cylindrical coordinates q (n, 3) (rho mm, theta rad, z mm), or (q, u) with a
            tissue (u its displacements (n_t, 3), mm).
        du : numpy.ndarray
            The step on the free unknowns (mm and rad; the tissue's after the fabric's).

        Returns
        -------
        numpy.ndarray or tuple
            The new state.
        """
        if self.tissue is None:
            return self.model.expand(state, du)
        q, u = state
        return self.model.expand(q, du[: self.n_fabric]), self.tissue.expand(u, du[self.n_fabric:])

    def fabric_q(self, state):
        """Return the fabric's part q of a state.

        Parameters
        ----------
        state : numpy.ndarray or tuple
            q (n, 3) (rho mm, theta rad, z mm), or (q, u) with a tissue (u in mm).

        Returns
        -------
        numpy.ndarray
            q (n, 3) (rho mm, theta rad, z mm).
        """
        return state if self.tissue is None else state[0]

    def state(self, state, tangent=False):
        """Return the SystemState items read at a state (the fabric's part evaluated or taken from the cache).

        Parameters
        ----------
        state : numpy.ndarray or tuple
            The fabric's cylindrical coordinates q (n, 3) (rho mm, theta rad, z mm), or (q, u) with a
            tissue (u its displacements (n_t, 3), mm).
        tangent : bool, optional
            Evaluate the fabric's tangent too.

        Returns
        -------
        SystemState
            q, positions x (mm) and the Jacobians dx/dq.
        """
        q = self.fabric_q(state)
        part = self.fabric_part(q, tangent)
        return SystemState(self, q, None if self.tissue is None else state[1], part.x, part.jacobian)

    def fabric_part(self, q, tangent=False):
        """Evaluate the fabric's own items at q, kept for the last q evaluated.

        Parameters
        ----------
        q : numpy.ndarray
            (n, 3) cylindrical coordinates (rho mm, theta rad, z mm).
        tangent : bool, optional
            Evaluate the tangent too.

        Returns
        -------
        FabricPart
            Positions (mm), energy (N mm), forces (N) and the tangent's CSR data (N/mm).
        """
        cached = self._last_part
        if cached is not None and (cached.data is not None or not tangent) and np.array_equal(cached.q, q):
            return cached
        m = self.model
        x = m.positions(q)
        out = Assembly(self, SystemState(self, q, x=x), 0.0, np.zeros((m.mesh.n_nodes, 3)), (),
                       m.reused_zero_data() if tangent else None, tangent)
        for item in self.fabric_items:
            item.assemble(out.state, out)
        part = FabricPart(q.copy(), x, out.energy_nmm, out.cartesian_forces_n, out.generalised,
                          out.data, out.constant_data)
        self._last_part = part
        return part

    # -- assembly ------------------------------------------------------------------------------------
    def evaluate(self, state, tangent=True):
        """Evaluate residual, tangent, reference force and potential at a state: what Newton takes.

        Parameters
        ----------
        state : numpy.ndarray or tuple
            The fabric's cylindrical coordinates q (n, 3) (rho mm, theta rad, z mm), or (q, u) with a
            tissue (u its displacements (n_t, 3), mm).
        tangent : bool, optional
            Assemble the tangent.

        Returns
        -------
        residual : numpy.ndarray
            R on the free unknowns (N, N mm for the angles); NaN where an item cannot be evaluated.
        tangent : scipy.sparse.csr_matrix or None
            K on the free unknowns (N/mm).
        reference : float
            The external (contact) force norm the residual is measured against (N).
        potential : float
            The total potential (N mm); inf where an item cannot be evaluated.
        """
        with np.errstate(over="ignore", invalid="ignore"):
            # (a diverging trial state is refused by Newton's checks)
            if self.phases is None:
                return self._evaluate(state, tangent)
            with self.phases.timing("assembly"):
                return self._evaluate(state, tangent)

    def assemble(self, state, tangent=True):
        """Assemble every item at a state.

        Parameters
        ----------
        state : numpy.ndarray or tuple
            The fabric's cylindrical coordinates q (n, 3) (rho mm, theta rad, z mm), or (q, u) with a
            tissue (u its displacements (n_t, 3), mm).
        tangent : bool, optional
            Assemble the tangent.

        Returns
        -------
        Assembly
            Energy (N mm), forces (N), tangent data (N/mm), the external forces.

        Raises
        ------
        InvalidTrial
            An item cannot be evaluated at the state (Newton's line search refuses it).
        """
        m = self.model
        q = self.fabric_q(state)
        part = self.fabric_part(q, tangent)
        current = SystemState(self, q, None if self.tissue is None else state[1], part.x, part.jacobian)
        out = Assembly(self, current, part.energy_nmm, part.cartesian_forces_n, part.generalised,
                       m.reused_copy(part.data) if tangent else None, tangent)
        out.constant_data = list(part.constant_data)
        for item in self.loads:
            item.assemble(current, out)
        return out

    def _evaluate(self, state, tangent):
        m = self.model
        try:
            out = self.assemble(state, tangent)
        except InvalidTrial:
            return np.full(self.n, np.nan), None, 1.0, np.inf
        q, f = out.state.q, out.cartesian_forces_n
        f_q = np.einsum("nij,ni->nj", out.state.jacobian, f)
        for term in out.generalised:
            f_q += term
        R = m.scatter_free(f_q)
        # each body's external force, its items' terms added in turn
        references = [float(np.linalg.norm(sum(terms[1:], terms[0]))) if terms else 0.0 for terms in out.external]
        reference = max(math.hypot(*references) if self.tissue is not None else references[0], 1e-300)
        K = None
        if tangent:
            m.add_blocks(out.data, "node", dofs.force_curvature(q, f))
            K = self._fabric_csr(out.data, out.constant_data)
        if self.tissue is None:
            return R, K, reference, out.energy_nmm
        R = np.concatenate([R, out.tissue_forces_n.ravel()[self.tissue.free]])
        if tangent:
            K = sp.block_diag([K, self.tissue.tangent_csr(out.tissue_data)], format="csr")
            for matrix in out.coupling:
                K = K + matrix
        return R, K, reference, out.energy_nmm

    def cartesian_forces(self, x):
        """Nodal Cartesian forces of every item at fabric positions, without a tangent (an explicit step's).

        The fabric's own forces first, then the load items' at x itself; forces in the unknowns are taken
        to Cartesian.

        Parameters
        ----------
        x : numpy.ndarray
            (n, 3) Cartesian fabric positions about the axis (mm).

        Returns
        -------
        forces : numpy.ndarray
            dPi/dx (n, 3) (N).
        energy : float
            The fabric items' energy (N mm).
        """
        m = self.model
        q = m.coordinates(x)
        part = self.fabric_part(q, False)
        f = part.cartesian_forces_n.copy()
        rho = np.hypot(x[:, 0], x[:, 1])
        add_generalised_as_cartesian(f, part.generalised, x, rho)
        if self.loads:
            out = Assembly(self, SystemState(self, q, x=x), 0.0, np.zeros_like(f), (), None, False, reference=False)
            for item in self.loads:
                item.assemble(out.state, out)
            f += out.cartesian_forces_n
            add_generalised_as_cartesian(f, out.generalised, x, rho)
        return f, part.energy_nmm

    def fabric_tangent_csr(self, q):
        """Return the fabric items' tangent alone at q (without the force-curvature term).

        Parameters
        ----------
        q : numpy.ndarray
            (n, 3) cylindrical coordinates (rho mm, theta rad, z mm).

        Returns
        -------
        scipy.sparse.csr_matrix
            The free tangent (N/mm).
        """
        part = self.fabric_part(q, True)
        return self._fabric_csr(self.model.reused_copy(part.data), part.constant_data)

    def _fabric_csr(self, data, constant_data):
        """The fabric's free CSR tangent from its pattern's data (taken over) and the constant parts added last."""
        m = self.model
        for constant in constant_data:
            data += constant
        return sp.csr_matrix((data, m.pattern_indices, m.pattern_indptr), shape=(m.n_dofs,) * 2)

    def residual_roundoff_n(self, state, K):
        """The round-off level below which ``|R|`` cannot be resolved at `state`.

        Machine epsilon x the norm of the fabric tangent's diagonal times each unknown's magnitude (at
        least 1). The internal forces are sums of stiffness times positions; once the external (contact)
        force vanishes (a nearly unloaded tube) a residual relative to it alone asks for less than that
        (the tissue's unknowns are left out of the estimate).

        Parameters
        ----------
        state : SystemState
            The state the residual was evaluated at (positions in mm, angles in rad).
        K : scipy.sparse.csr_matrix
            The System's tangent at that state (N/mm).

        Returns
        -------
        float
            The round-off level of the residual norm (N, N mm for the angles).
        """
        m = self.model
        q = self.fabric_q(state)
        magnitude = np.maximum(np.abs(np.asarray(q, float).ravel()[m.free]), 1.0)
        return float(np.finfo(float).eps * np.linalg.norm(np.abs(K.diagonal()[: self.n_fabric]) * magnitude))

    # -- multipliers ---------------------------------------------------------------------------------
    def constraint_error_mm(self, state):
        """Return the largest constraint violation of the items at a state.

        Parameters
        ----------
        state : numpy.ndarray or tuple
            The fabric's cylindrical coordinates q (n, 3) (rho mm, theta rad, z mm), or (q, u) with a
            tissue (u its displacements (n_t, 3), mm).

        Returns
        -------
        float
            The violation (mm); 0 without any constraint.
        """
        current = self.state(state)
        errors = [item.constraint_error_mm(current) for item in self.loads if hasattr(item, "constraint_error_mm")]
        return max([e for e in errors if e is not None], default=0.0)

    def update_multipliers(self, state):
        """Update the multipliers of every item that has them (augmented Lagrangian), at a state.

        Parameters
        ----------
        state : numpy.ndarray or tuple
            The fabric's cylindrical coordinates q (n, 3) (rho mm, theta rad, z mm), or (q, u) with a
            tissue (u its displacements (n_t, 3), mm).
        """
        current = self.state(state)
        for item in self.loads:
            if hasattr(item, "update"):
                item.update(current)


def add_generalised_as_cartesian(f, terms, x, rho):
    """f (n, 3) += T^-T g for each term g of forces in the cylindrical unknowns, at Cartesian x with radii
    rho: the radial part along (x, y) / rho, the circumferential along (-y, x) / rho^2, the axial along z."""
    for g in terms:
        f[:, :2] += (g[:, 0] / rho)[:, None] * x[:, :2]
        if np.any(g[:, 1]):
            f[:, :2] += (g[:, 1] / rho**2)[:, None] * np.column_stack([-x[:, 1], x[:, 0]])
        if np.any(g[:, 2]):
            f[:, 2] += g[:, 2]


class ItemKind:
    """A kind of item a scene can name: a frozen dataclass of the item's inputs that builds the item.

    A small value (picklable, comparable) that builds the item on the fabric's Model. Register it with
    `register_item_kind`; a scene file then names it in an [[item]] table by its class attribute
    ``kind``, with its fields as keys.

    See Also
    --------
    Item : What it builds.
    register_item_kind : Make it nameable in scene files.
    """

    kind = None

    def build(self, model):
        """Build the item on a model.

        Parameters
        ----------
        model : Model
            The fabric's model (the chosen one: whole tube or sector).

        Returns
        -------
        Item
            The item.
        """
        raise NotImplementedError

    def screw_symmetry_breakers(self):
        """Say why this item breaks the tube's screw motion.

        An item kind that does not say is modelled on the whole tube.

        Returns
        -------
        list of str
            The reasons; empty: it does not break it.
        """
        return [f"the {self.kind} item does not declare its symmetry"]

    @classmethod
    def from_table(cls, table, where="[[item]]"):
        """Build the item kind's value from a scene's [[item]] table.

        Parameters
        ----------
        table : dict
            Its fields (kind left out or ignored).
        where : str, optional
            What messages name the table as.

        Returns
        -------
        ItemKind
            The value.

        Raises
        ------
        InputError
            A key it does not take.
        """
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(table) - set(names) - {"kind"})
        if unknown:
            raise InputError(f"{where} kind = {cls.kind!r}: unknown key {unknown[0]!r} (allowed: {', '.join(names)})")
        return cls(**{k: v for k, v in table.items() if k != "kind"})

    def table(self):
        """Return the scene table of this item.

        Returns
        -------
        dict
            {"kind": ..., its fields}.
        """
        return {"kind": self.kind, **{f.name: getattr(self, f.name) for f in fields(self)}}


ITEM_KINDS = {}


def register_item_kind(cls):
    """Register an ItemKind subclass for scene files; a class decorator.

    ``cls`` is a dataclass subclass of ItemKind with a ``kind`` name. (numpydoc takes a first
    argument named cls for a class method's, so it is described here, not under Parameters.)

    Returns
    -------
    type
        cls itself.

    Raises
    ------
    InputError
        Not a dataclass ItemKind, or no kind name.
    """
    if not (isinstance(cls, type) and issubclass(cls, ItemKind) and is_dataclass(cls)):
        raise InputError(f"register_item_kind takes a dataclass subclass of compfem.ItemKind, got {cls!r}")
    if not isinstance(cls.kind, str) or not cls.kind:
        raise InputError(f"{cls.__name__}.kind must name the item for scene files (a non-empty string)")
    ITEM_KINDS[cls.kind] = cls
    return cls


def item_from_table(table, where="[[item]]"):
    """The registered ItemKind value a scene's [[item]] table describes; InputError for an unknown kind."""
    if not isinstance(table, dict):
        raise InputError(f"{where} must be a table, got {table!r}")
    if "kind" not in table:
        raise InputError(f"{where}: missing key kind (the registered item kind it names)")
    kind = table["kind"]
    if kind not in ITEM_KINDS:
        known = ", ".join(map(repr, sorted(ITEM_KINDS))) or "none registered"
        raise InputError(f"{where} kind must be a registered item kind ({known}), got {kind!r}")
    return ITEM_KINDS[kind].from_table(table, where)
