"""The import layers of pyproject.toml hold, and the contract bites: a copy of the package with one
import from the bottom layer up to the CLI is reported (lint-imports, from the test extra)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import compfem

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = Path(compfem.__file__).resolve().parent


def lint_imports(src_dir, tmp_path):
    """lint-imports with the repository's contracts on the package found in src_dir: (exit code, output)."""
    exe = shutil.which("lint-imports") or shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.skip("lint-imports is not installed (pip install 'compfem[test]')")
    env = {**os.environ, "PYTHONPATH": str(src_dir)}
    run = subprocess.run([exe, "--no-logo", "--no-cache", str(ROOT / "pyproject.toml")], cwd=tmp_path, env=env,
                         capture_output=True, text=True)
    return run.returncode, run.stdout + run.stderr


def package_copy(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(PACKAGE, src / "compfem", ignore=shutil.ignore_patterns("__pycache__", "data"))
    return src


def test_the_layers_hold_and_an_import_from_units_up_to_the_cli_is_reported(tmp_path):
    src = package_copy(tmp_path)
    code, out = lint_imports(src, tmp_path)
    assert code == 0, out
    with open(src / "compfem" / "units.py", "a") as f:
        f.write("\n\ndef _forbidden():\n    from . import cli  # the bottom layer reaching the top\n")
    code, out = lint_imports(src, tmp_path)
    assert code != 0
    assert "compfem.units is not allowed to import compfem.cli" in out
    assert "Contracts: 0 kept, 2 broken." in out  # the cycle contract sees it too (cli imports units)


def test_a_new_module_outside_the_layers_is_reported(tmp_path):
    src = package_copy(tmp_path)
    (src / "compfem" / "unplaced.py").write_text('"""A module nobody put in a layer."""\n')
    code, out = lint_imports(src, tmp_path)
    assert code != 0 and "unplaced" in out, out
