"""The public API's docstrings: numpydoc validation, units, documented constants, runnable examples.

Scope: every name in ``compfem.__all__`` and the classes the public functions return (RETURNED_CLASSES),
and the public methods and properties (no leading underscore) of those classes, including those they
inherit from compfem's own base classes (the Leg protocol's ``gap``, ``section``, ... are checked
once, where they are defined). An override without a docstring inherits its base's (as Sphinx's
autodoc shows it); it is then checked against the base's text and must take the same parameters.
A dataclass field's default is not a method. numpydoc skips a first parameter named self or cls
(register_leg_kind and register_item_kind describe their ``cls`` in the text).

Enforced numpydoc checks (``ENFORCED``), and why:

- GL06, GL07: an unknown or misordered section is a typo that Sphinx renders wrongly.
- GL08: no docstring at all.
- SS01, SS03, SS06: a one-line summary ending in a period (the API tables show it alone).
- PR01, PR02, PR03: every parameter documented, none that does not exist, in the signature's order
  (a docstring that drifted from the code is worse than none).
- PR04, PR07, PR10: each parameter has a type and a description, and ``name : type`` is spelt so that
  numpydoc parses it.
- RT01: a function that returns a value has a Returns section (properties are exempt: the summary is
  what they return).

Our own checks: every numeric parameter (a type naming float, int, number or array, not of bool)
names a unit in its description (mm, kPa, N, MPa, ...) or says "dimensionless" or "count"; the
module constants (ANKLE, CALF, PAPER_PERIMETERS_MM) have a ``#:`` doc comment (what autodoc renders
for them); the main entry points have an Examples section, and every example in the public
docstrings runs (doctest; those in SLOW_EXAMPLES with -m slow).

Not enforced, and why: SS05 (the infinitive-verb rule: many summaries here name what is returned,
"Exact uniform state of ...", which reads better for a physics quantity); ES01, SA01, EX01 for every
name (an extended summary, See Also and Examples are given where useful, not everywhere; EX01 is
checked for the entry points below); PR05, PR06, PR08, PR09, RT02-RT05, SA02-SA04 (capitalisation,
trailing periods and type spelling: style, not content); GL01-GL03, GL05 (layout of the quotes and
blank lines, which renders the same); YD01 (the one generator, the context manager `execution`, has
its Yields section).

``PENDING`` lists the methods whose docstrings are not numpydoc yet (a backlog, strict xfail: a name
that starts passing must be removed from it, so the list only shrinks). It is empty: every target
passes.
"""

import doctest
import functools
import importlib
import inspect
import re

import numpy as np
import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate", reason="numpydoc (the docs/test extra) not installed")
from numpydoc.docscrape import NumpyDocString  # noqa: E402

import compfem  # noqa: E402

ENFORCED = {"GL06", "GL07", "GL08", "SS01", "SS03", "SS06", "PR01", "PR02", "PR03", "PR04", "PR07", "PR10",
            "RT01"}

#: the entry points whose docstrings must carry an Examples section that runs
ENTRY_POINTS = ("solve", "Scene", "Fabric", "Stocking", "Cylinder", "sweep", "batch", "design", "write_deck")

#: module constants in compfem.__all__ and the module whose ``#:`` comments document them
CONSTANTS = {"ANKLE": "compfem.knit", "CALF": "compfem.knit", "PAPER_PERIMETERS_MM": "compfem.knit"}

#: the classes of what the public functions return (solve on a stocking or a soft leg, sweep, design, a size
#: check, the hoop balance, the arc-length and inflation paths, a probe on a leg): their methods are public too
RETURNED_CLASSES = ("compfem.graduation.StockingResult", "compfem.results.SoftLegResult", "compfem.sweep.SweepResult",
                    "compfem.sweep.LegArcLength", "compfem.design.Design", "compfem.sizes.SizeCheck",
                    "compfem.hoop.UniformState", "compfem.inflation.InflationPath", "compfem.probe.ProbedLeg")

PENDING = frozenset()

NUMERIC_TYPE = re.compile(r"\b(float|int|number|array|ndarray|array_like|complex)\b")
UNIT = re.compile(
    r"(?<![A-Za-z'])(mm|mm2|mm\^2|mm/s|kPa|MPa|mmHg|N|N/mm|1/mm|/mm|per mm|rad|deg|degrees|s|seconds|ml|"
    r"t/mm\^?2|courses per mm|dimensionless|count)(?![A-Za-z])")


def _numeric(type_text):
    """Whether a parameter's type is numeric (a boolean array is not)."""
    return bool(NUMERIC_TYPE.search(type_text)) and "bool" not in type_text


def _raw(attribute):
    """The function behind a method, class method, static method or property."""
    if isinstance(attribute, (staticmethod, classmethod)):
        return attribute.__func__
    if isinstance(attribute, property):
        return attribute.fget
    if isinstance(attribute, functools.cached_property):
        return attribute.func
    return attribute


def _is_routine(attribute):
    return (isinstance(attribute, (staticmethod, classmethod, property, functools.cached_property))
            or inspect.isfunction(attribute))


def _documented_in(cls, name):
    """(the class that defines `name` first in cls's MRO, the class whose definition's docstring applies)."""
    defining = documented = None
    for klass in cls.__mro__:
        if name in vars(klass) and klass.__module__.startswith("compfem") and _is_routine(vars(klass)[name]):
            defining = defining or klass
            if _raw(vars(klass)[name]).__doc__:
                documented = klass
                break
    return defining, documented


def _public_objects():
    """[(label, object)]: the names of __all__, then the classes the public functions return."""
    out = [(name, getattr(compfem, name)) for name in compfem.__all__]
    for qualified in RETURNED_CLASSES:
        module, name = qualified.rsplit(".", 1)
        out.append((name, getattr(importlib.import_module(module), name)))
    return out


def _targets():
    """[(label, qualified name to validate, override or None)] over the public objects and their classes' members."""
    out, seen = [], set()
    for name, obj in _public_objects():
        if not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        qual = f"{obj.__module__}.{obj.__qualname__}"
        if qual not in seen:
            seen.add(qual)
            out.append((name, qual, None))
        if not inspect.isclass(obj):
            continue
        data_fields = set(getattr(obj, "__dataclass_fields__", {}))  # a field's default is not a method
        names = {n for klass in obj.__mro__ if klass.__module__.startswith("compfem") for n in vars(klass)
                 if not n.startswith("_") and n not in data_fields and _is_routine(vars(klass)[n])}
        for member in sorted(names):
            defining, documented = _documented_in(obj, member)
            if defining is None:
                continue
            key = f"{defining.__module__}.{defining.__qualname__}.{member}"
            if key in seen:
                continue
            seen.add(key)
            base = documented or defining
            override = key if documented not in (None, defining) else None
            out.append((f"{defining.__qualname__}.{member}", f"{base.__module__}.{base.__qualname__}.{member}",
                        override))
    return out


TARGETS = _targets()


def _param(label):
    return pytest.param(label, marks=pytest.mark.xfail(strict=True, reason="docstring pending")) \
        if label in PENDING else label


def _load(qualified):
    return numpydoc_validate.Validator._load_obj(qualified)


def _parameter_names(function):
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):
        return None
    return [p for p in signature.parameters if p not in ("self", "cls")]


@pytest.mark.parametrize("label", [_param(t[0]) for t in TARGETS])
def test_numpydoc_validation(label):
    _, qualified, override = next(t for t in TARGETS if t[0] == label)
    errors = [f"{code} {message}" for code, message in numpydoc_validate.validate(qualified)["errors"]
              if code in ENFORCED]
    if override is not None:  # an undocumented override takes its base's docstring: same parameters
        mine, base = _raw(_load(override)), _raw(_load(qualified))
        if callable(mine) and _parameter_names(mine) != _parameter_names(base):
            errors.append(f"{override} inherits the docstring of {qualified} but takes "
                          f"{_parameter_names(mine)}, not {_parameter_names(base)}")
    assert not errors, f"{qualified}:\n  " + "\n  ".join(errors)


@pytest.mark.parametrize("label", [_param(t[0]) for t in TARGETS])
def test_numeric_parameters_name_units(label):
    _, qualified, _ = next(t for t in TARGETS if t[0] == label)
    obj = _raw(_load(qualified))
    doc = inspect.getdoc(obj) or ""
    missing = [f"{p.name} : {p.type}" for p in NumpyDocString(doc)["Parameters"]
               if _numeric(p.type) and not UNIT.search(" ".join(p.desc))]
    assert not missing, f"{qualified}: numeric parameters without a unit, 'dimensionless' or 'count': {missing}"


def test_units_check_can_fail():
    """The units rule rejects a numeric parameter whose description names no unit, and accepts one that does."""
    def bad(perimeter):
        """Do it.

        Parameters
        ----------
        perimeter : float
            The leg's girth.
        """

    def good(perimeter, cells):
        """Do it.

        Parameters
        ----------
        perimeter : float
            The leg's girth (mm).
        cells : int
            Unit cells round the tube (count).
        """

    for function, expected in ((bad, ["perimeter : float"]), (good, [])):
        found = [f"{p.name} : {p.type}" for p in NumpyDocString(inspect.getdoc(function))["Parameters"]
                 if _numeric(p.type) and not UNIT.search(" ".join(p.desc))]
        assert found == expected


def test_every_public_name_is_checked():
    """Every name in __all__ is a routine or class checked above, or a documented constant."""
    checked = {t[0] for t in TARGETS}
    for name in compfem.__all__:
        obj = getattr(compfem, name)
        assert name in checked or name in CONSTANTS, f"{name} ({type(obj).__name__}) is not checked"


@pytest.mark.parametrize("name", sorted(CONSTANTS))
def test_constants_are_documented(name):
    from sphinx.pycode import ModuleAnalyzer

    docs = ModuleAnalyzer.for_module(CONSTANTS[name]).find_attr_docs()
    text = " ".join(docs.get(("", name), [])).strip()
    assert len(text) > 20, f"{CONSTANTS[name]}.{name} has no '#:' doc comment"
    if name.endswith("_MM"):
        assert UNIT.search(text), f"{name}'s doc comment names no unit"


@pytest.mark.parametrize("name", ENTRY_POINTS)
def test_entry_points_have_examples(name):
    doc = NumpyDocString(inspect.getdoc(getattr(compfem, name)))
    assert any(line.lstrip().startswith(">>>") for line in doc["Examples"]), f"{name} has no runnable Examples"


def _doctests():
    finder = doctest.DocTestFinder(recurse=False)
    tests = []
    for label, qualified, _ in TARGETS:
        obj = _raw(_load(qualified))
        for test in finder.find(obj, label, globs={"cf": compfem, "np": np}):
            if test.examples:
                tests.append(test)
    return tests


#: examples over ~5 s, run with -m slow: the first batch in a process loads every compiled kernel (batch's
#: run_task), about 5 s here before its two solves
SLOW_EXAMPLES = {"batch"}


@pytest.mark.parametrize("test", [pytest.param(t, marks=pytest.mark.slow) if t.name in SLOW_EXAMPLES else t
                                  for t in _doctests()], ids=lambda t: t.name)
def test_docstring_examples_run(test, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # an example that writes files writes them here
    failures = []
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test, out=failures.append)
    assert runner.failures == 0, "".join(failures)
