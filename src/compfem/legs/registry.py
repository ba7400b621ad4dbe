"""The leg kinds a scene file's [leg] table can name, and how such a table builds its leg.

Each kind (a Leg subclass) declares its `shape` name, its `scene_keys` ({key: value kind, as
scene.SCHEMA uses them}) and `from_table(table, base_dir)`; `register_leg_kind` adds it. The scene's
shapes, the [leg] schema, the keys each shape takes and the CLI's --leg-shape choices are all read
from here, so a kind defined in a user's own file is one class and one decorator:

    @compfem.register_leg_kind
    @dataclass(frozen=True)
    class Superellipse(compfem.Leg):
        shape = "superellipse"
        scene_keys = {"a_mm": "number", "b_mm": "number", "exponent": "number"}
        ...
"""

from .base import CENTER_ALIAS, CENTRE, Leg, centre_keyword
from ..errors import InputError

#: shape name -> the Leg subclass it builds, in the order registered
LEG_KINDS = {}
#: every [leg] key of every kind and the kind of value it holds (scene.SCHEMA["leg"] is this dict itself)
SCENE_KEYS = {"shape": ()}
DEFAULT_SHAPE = "cylinder"


def register_leg_kind(cls):
    """Register a leg kind so that scene files, scenes and the CLI's --leg-shape can name it.

    A class decorator (or a call): the Leg subclass is added under its ``shape``, its ``scene_keys``
    join the [leg] schema.

    ``cls`` is a Leg subclass with a ``shape`` name, ``scene_keys``, a ``perimeter_mm`` (field or
    property, mm) and a class method ``from_table(table, base_dir)``. (numpydoc takes a first argument
    named cls for a class method's, so it is described here, not under Parameters.)

    Returns
    -------
    type
        cls itself.

    Raises
    ------
    ValueError
        cls is not such a Leg, its shape is another class's, or a key's value kind differs from the same
        key's in another kind (a programming error, not a user's input).

    See Also
    --------
    Leg : The protocol a kind implements.
    """
    if not (isinstance(cls, type) and issubclass(cls, Leg)):
        raise ValueError(f"register_leg_kind takes a Leg subclass, got {cls!r}")
    shape = cls.shape
    if not isinstance(shape, str) or not shape:
        raise ValueError(f"{cls.__name__}.shape must be the [leg] shape name (a non-empty string), got {shape!r}")
    if cls.from_table.__func__ is Leg.from_table.__func__:
        raise ValueError(f"{cls.__name__} needs a class method from_table(table, base_dir) to be built from scene files")
    if not hasattr(cls, "perimeter_mm") and "perimeter_mm" not in getattr(cls, "__dataclass_fields__", {}):
        raise ValueError(f"{cls.__name__} needs perimeter_mm (a field or property: the girth where the fabric sits, mm)")
    known = LEG_KINDS.get(shape)
    if known is not None and (known.__module__, known.__qualname__) != (cls.__module__, cls.__qualname__):
        raise ValueError(f"leg shape {shape!r} is {known.__module__}.{known.__qualname__}'s already")
    for key, kind in cls.scene_keys.items():
        if key in SCENE_KEYS and key != "shape" and SCENE_KEYS[key] != kind:
            raise ValueError(f"{cls.__name__}: [leg] {key} holds {SCENE_KEYS[key]!r} in another kind, not {kind!r}")
        if key == "shape":
            raise ValueError(f"{cls.__name__}: 'shape' is not a scene key of its own")
    LEG_KINDS[shape] = cls
    SCENE_KEYS.update(cls.scene_keys)
    if CENTRE in SCENE_KEYS:
        SCENE_KEYS[CENTER_ALIAS] = SCENE_KEYS[CENTRE]  # the old spelling, still read
    SCENE_KEYS["shape"] = leg_shapes()
    return cls


def leg_shapes():
    """The shape names a [leg] table may give, in the order registered."""
    return tuple(LEG_KINDS)


def leg_keys(shape):
    """The [leg] keys (besides shape) the kind `shape` takes."""
    return set(leg_kind(shape).scene_keys)


def leg_kind(shape):
    """The Leg subclass registered under `shape`; InputError naming the shapes otherwise."""
    if shape not in LEG_KINDS:
        raise InputError(f"[leg] shape must be one of {', '.join(map(repr, LEG_KINDS))}, got {shape!r}")
    return LEG_KINDS[shape]


def build_leg(table, base_dir=".", tissue=None):
    """The leg of a scene file's [leg] table (shape default "cylinder"; paths relative to base_dir) with a
    soft leg's [tissue] table; None if the table gives no size."""
    lg = centre_keyword(table)
    cls = leg_kind(lg.pop("shape", None) or DEFAULT_SHAPE)
    if not cls.takes_tissue and tissue is not None:
        raise InputError("[tissue] goes with a soft leg: [leg] shape = 'soft'")
    cls.check_table(lg)
    return cls.from_table(lg, base_dir, tissue or {}) if cls.takes_tissue else cls.from_table(lg, base_dir)
