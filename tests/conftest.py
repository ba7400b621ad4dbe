import contextlib
import importlib.util
import io
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def user_file(name):
    """An example script loaded as a user's module, once per process (examples/09 defines and registers its
    own leg kind and item kind at import; its solves run only as a script)."""
    stem = Path(name).stem
    if stem not in sys.modules:
        spec = importlib.util.spec_from_file_location(stem, EXAMPLES / name)
        module = importlib.util.module_from_spec(spec)
        sys.modules[stem] = module
        spec.loader.exec_module(module)
    return sys.modules[stem]


def run_cli(*args):
    """compfem's main() in this process (the import is paid once): a namespace of returncode, stdout and
    stderr; argparse's exits give their status."""
    from compfem.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:
            code = exc.code
    return SimpleNamespace(returncode=code, stdout=out.getvalue(), stderr=err.getvalue())


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def check_gap_derivatives():
    """Assert a leg's gap gradient and Hessian at points x (n, 3) against central differences of step h
    (mm) of its gap and gradient, within (rtol, atol) for each."""

    def check(leg, x, h, gradient_tol, hessian_tol):
        G, H = leg.gap_gradient(x), leg.gap_hessian(x)
        for i in range(3):
            step = np.zeros_like(x)
            step[:, i] = h
            assert np.allclose((leg.gap(x + step) - leg.gap(x - step)) / (2 * h), G[:, i],
                               rtol=gradient_tol[0], atol=gradient_tol[1])
            assert np.allclose((leg.gap_gradient(x + step) - leg.gap_gradient(x - step)) / (2 * h), H[:, :, i],
                               rtol=hessian_tol[0], atol=hessian_tol[1])
        return G, H

    return check
