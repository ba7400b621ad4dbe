"""The documentation's generated pages are read from the code (docs/_ext/compfem_docs.py): the CLI reference
holds every command and flag of the parser, the scene reference every key of the schema and every leg kind
registered (one registered in a test included), the API page every name of compfem.__all__, the Measured
pages every output file; and (slow: make docs runs it in CI) the Sphinx build passes with warnings as
errors, runs the fast examples and says which it did not run."""

import argparse
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import compfem as cf
from compfem.cli import build_parser
from compfem.legs import registry
from compfem.scene import SCHEMA, STOCKING_ZONE_SCHEMA

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import compfem_docs  # noqa: E402


def _subparsers(parser):
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def test_the_cli_reference_has_every_command_and_flag():
    text = compfem_docs.cli_reference_md()
    parser = build_parser()
    for name, sub in _subparsers(parser).items():
        section = text.split(f"`compfem {name}`", 1)[1].split("\n### `compfem ", 1)[0]
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
                continue
            for flag in action.option_strings or [action.dest]:
                assert f"`{flag}`" in section, (name, flag)
            if action.choices and not isinstance(action.choices, dict):
                assert all(f"`{c}`" in section for c in action.choices), (name, action.dest)
    assert "`--import`" in text and "`--version`" in text


def test_the_scene_reference_has_every_key_and_leg_kind():
    text = compfem_docs.scene_reference_md()
    for section, keys in SCHEMA.items():
        if section == "leg":
            continue
        part = text.split(f"### `[{section}]`" if section != "item" else "### `[[item]]`", 1)[1].split("\n### ", 1)[0]
        for key in keys:
            assert (f"`{key}`" in part) or (key == "layer" and "[[tissue.layer]]" in part), (section, key)
    for key in STOCKING_ZONE_SCHEMA:
        assert f"`{key}`" in text.split("### `[[zone]]`", 1)[1]
    kinds = text.split("## Leg kinds", 1)[1].split("## Plan files", 1)[0]
    for shape, cls in registry.LEG_KINDS.items():
        row = next(line for line in kinds.splitlines() if line.startswith(f"| `{shape!r}`"))
        assert all(f"`{k}`" in row for k in cls.scene_keys), shape


def test_a_leg_kind_registered_later_appears_in_the_reference():
    @dataclass(frozen=True)
    class DocsTestPrism(cf.Cylinder):
        """A test kind: a cylinder under another name."""

        shape = "docs-test-prism"
        scene_keys = {"perimeter_mm": "number", "docs_test_width_mm": "number"}

        @classmethod
        def from_table(cls, table, base_dir="."):
            return cls(table["perimeter_mm"])

    before = dict(registry.LEG_KINDS), dict(registry.SCENE_KEYS)
    try:
        registry.register_leg_kind(DocsTestPrism)
        text = compfem_docs.scene_reference_md()
        row = next(line for line in text.splitlines() if line.startswith("| `'docs-test-prism'`"))
        assert "`docs_test_width_mm` (a number)" in row and "A test kind" in row
        assert "`docs-test-prism`" in compfem_docs.cli_reference_md()  # a --leg-shape choice
    finally:
        registry.LEG_KINDS.clear(), registry.LEG_KINDS.update(before[0])
        registry.SCENE_KEYS.clear(), registry.SCENE_KEYS.update(before[1])


def test_the_api_reference_has_every_public_name():
    text = compfem_docs.api_reference_rst()
    for name in cf.__all__:
        assert f":: compfem.{name}\n" in text, name


def test_the_measured_pages_include_every_output_file():
    pages = compfem_docs.measured_pages()
    out = ROOT / "validation" / "out"
    expected = {p.stem for p in out.glob("*") if p.suffix in (".md", ".txt")}
    assert set(pages) == expected
    for stem, text in pages.items():
        assert "include}" in text and f"validation/out/{stem}." in text  # included, not copied


def test_the_gallery_runs_the_fast_examples_only():
    conf = compfem_docs.gallery_conf(ROOT)
    import re

    run = {p.name for p in (ROOT / "examples").glob("*.py") if re.search(conf["filename_pattern"], str(p))}
    assert run and run.isdisjoint(compfem_docs.NOT_RUN)
    assert run | set(compfem_docs.NOT_RUN) == {p.name for p in (ROOT / "examples").glob("*.py")}
    from test_examples import SLOW  # the examples the tests mark slow are the ones the build does not run

    assert set(compfem_docs.NOT_RUN) == SLOW


@pytest.mark.slow
def test_the_documentation_builds_with_warnings_as_errors(tmp_path):
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", str(ROOT / "docs"),
                           str(tmp_path)], capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    assert (tmp_path / "index.html").is_file()
    designers = (tmp_path / "for-designers.html").read_text()
    assert "RAL-GZ 387/1" in designers and "22.5 to 32.5" in designers  # the generated class tables
    assert "--perimeters" in (tmp_path / "cli.html").read_text()
    ankle = (tmp_path / "auto_examples" / "01_ankle_pressure.html").read_text()
    assert "sphx-glr-script-out" in ankle and "kPa" in ankle  # run: its printed numbers are on the page
    slide = (tmp_path / "auto_examples" / "05_explicit_slide.html").read_text()
    assert "not run by the documentation build" in slide and "sphx-glr-script-out" not in slide
    sweep = (tmp_path / "auto_examples" / "03_perimeter_sweep.html").read_text()
    assert "sphx_glr_03_perimeter_sweep_001.png" in sweep  # the figure it writes is shown
