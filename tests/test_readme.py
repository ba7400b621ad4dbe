"""Every command and Python block in the README and in the documentation's pages runs as shown (the ones
marked <!-- slow --> with -m slow), so the documentation cannot rot; and every figure of the README's
Measured table is the figure in the output file its row names (issue 31, item 6).

docs/for-designers.md is run by tests/test_designer_day.py, which checks its numbers; the pages generated at
build time (docs/_generated/) are read from the code and are not run here."""

import re
import shlex
import shutil
from pathlib import Path

import pytest

from compfem.cli import main

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
EXAMPLE_SCENES = ROOT / "examples" / "scenes"
BLOCK = re.compile(r"(<!-- slow -->\n)?```(\w+)\n(.*?)```", re.S)
#: the documentation's pages whose blocks run here (docs/for-designers.md has its own test)
PAGES = sorted(p.name for p in (ROOT / "docs").glob("*.md") if p.name != "for-designers.md")


def page_blocks(text):
    """[(slow, language, body)] of a Markdown text's fenced blocks."""
    return [(bool(slow), language, body) for slow, language, body in BLOCK.findall(text)]


def blocks(language, slow, text=README):
    return [body for is_slow, lang, body in page_blocks(text) if lang == language and is_slow == slow]


def commands(slow, text=README):
    return [line[2:] for body in blocks("console", slow, text) for line in body.splitlines() if line.startswith("$ ")]


ALL_DOCS = "\n".join((ROOT / "docs" / name).read_text() for name in PAGES)


def test_the_readme_and_the_pages_show_commands_and_code():
    assert len(commands(False)) >= 3 and blocks("python", False)
    assert len(commands(False, ALL_DOCS)) >= 5 and commands(True, ALL_DOCS) and blocks("python", False, ALL_DOCS)
    assert blocks("toml", False, ALL_DOCS)
    assert len(README.splitlines()) <= 200  # a front page (issue 34)


def run_commands(cmds, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    tomls = blocks("toml", False, ALL_DOCS)
    scene, plan = (next(b for b in tomls if ("[vary]" in b) == is_plan and "[[zone]]" not in b) for is_plan in (False, True))
    (tmp_path / "scene.toml").write_text(scene)  # `compfem solve scene.toml` reads the pages' scene
    (tmp_path / "plan.toml").write_text(plan)  # and `compfem batch plan.toml` their plan
    (tmp_path / "pressures.csv").write_text("perimeter_mm,pressure_mmhg\n220,15.6\n240,17.18\n")
    shutil.copytree(EXAMPLE_SCENES, tmp_path / "examples" / "scenes", dirs_exist_ok=True)  # the pages' example scenes
    for cmd in cmds:
        argv = shlex.split(cmd)
        assert argv[0] == "compfem"
        assert main(argv[1:]) == 0, (cmd, capsys.readouterr().err)
        out = capsys.readouterr().out
        assert "kpa" in out.lower() or "Table 3" in out or "force N" in out, cmd


def run_python(codes, tmp_path, monkeypatch, where="README.md"):
    monkeypatch.chdir(tmp_path)
    shutil.copytree(EXAMPLE_SCENES, tmp_path / "examples" / "scenes", dirs_exist_ok=True)
    namespace = {}
    for code in codes:
        exec(compile(code, where, "exec"), namespace)
    return namespace


def test_readme_commands(tmp_path, monkeypatch, capsys):
    run_commands(commands(False), tmp_path, monkeypatch, capsys)
    assert (tmp_path / "ankle.csv").is_file() and (tmp_path / "tables" / "paper_tables.txt").is_file()


def test_readme_python(tmp_path, monkeypatch):
    ns = run_python(blocks("python", False), tmp_path, monkeypatch)
    assert ns["res"].summary()["converged"] and ns["res"].mean_pressure_kpa == pytest.approx(2.2009, abs=2e-4)


@pytest.mark.parametrize("page", PAGES)
def test_page_commands(page, tmp_path, monkeypatch, capsys):
    text = (ROOT / "docs" / page).read_text()
    run_commands(commands(False, text), tmp_path, monkeypatch, capsys)
    if page == "command-line.md":
        assert (tmp_path / "ankle.csv").is_file() and (tmp_path / "calf_370" / "fabric.xdmf").is_file()
        assert (tmp_path / "tables" / "paper_tables.txt").is_file() and (tmp_path / "my_yarn.csv").is_file()


@pytest.mark.parametrize("page", PAGES)
def test_page_python(page, tmp_path, monkeypatch):
    text = (ROOT / "docs" / page).read_text()
    ns = run_python(blocks("python", False, text), tmp_path, monkeypatch, where=f"docs/{page}")
    if page == "user-guide.md":
        assert ns["summary"]["converged"] and (tmp_path / "ankle_sweep.png").is_file()
        assert {"fabric", "yarns", "leg"} == set(ns["blocks"].keys())
    if page == "getting-started.md":
        assert ns["res"].mean_pressure_kpa == pytest.approx(ns["res"].laplace_pressure_kpa, rel=1e-3)


@pytest.mark.slow
def test_slow_commands_and_python_of_the_pages(tmp_path, monkeypatch, capsys):
    text = README + "\n" + ALL_DOCS
    run_commands(commands(True, text), tmp_path, monkeypatch, capsys)
    for page in PAGES:
        codes = blocks("python", True, (ROOT / "docs" / page).read_text())
        if codes:
            run_python(["import compfem as cf\n", *codes], tmp_path, monkeypatch, where=f"docs/{page}")
    assert (tmp_path / "slide.png").is_file()


# ------------------------------------------------------------------------------- the Measured table
NUMBER = re.compile(r"(?<![\w.^])[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?(?![\w.])|(?<=\^)\d+(?:\.\d+)?", re.I)
#: a goal, not a measurement: "target 4", "targets 90 s and 4 GiB", "bound 0.2 %" (up to the next : ; , or ")")
GOAL = re.compile(r"\b(?:targets?|bound)\b[^:;,)]*", re.I)


def measured_rows(text=README):
    """[(what, script, output path, result)] of the README's Measured table."""
    table = text.split("<!-- measured-table -->", 1)[1].split("<!-- /measured-table -->", 1)[0]
    rows = []
    for line in table.strip().splitlines()[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        assert len(cells) == 4, line
        what, script, output, result = cells
        rows.append((what, script.strip("`"), output.strip("`"), result))
    return rows


def figures(result):
    """The measured figures of a result cell: every number but the goals' and those inside `code`."""
    text = GOAL.sub(" ", re.sub(r"`[^`]*`", " ", result))
    return NUMBER.findall(text)


def _decimals(token):
    mantissa = token.lower().split("e")[0]
    return len(mantissa.split(".")[1]) if "." in mantissa else 0


def matches(figure, found):
    """Whether the file's number `found` (as printed) is the README's `figure` at the figure's precision:
    the same value once rounded to the figure's digits, printed with at least as many."""
    d = _decimals(figure)
    if _decimals(found) < d:
        return False
    a, b = abs(float(figure)), abs(float(found))
    if "e" in figure.lower():
        return f"{a:.{d}e}" == f"{b:.{d}e}"
    return abs(round(b, d) - a) < 0.5 * 10.0 ** -(d + 3)


def stale_figures(result, output_text):
    """The figures of a result cell that the output file does not hold."""
    found = NUMBER.findall(output_text)
    return [f for f in figures(result) if not any(matches(f, x) for x in found)]


def test_the_measured_table_names_a_script_and_an_output_file_in_every_row():
    rows = measured_rows()
    assert len(rows) >= 20
    for what, script, output, result in rows:
        assert (ROOT / output).is_file(), (what, output)
        path = next((w for w in script.split() if w.endswith(".py")), None)
        assert path is None or (ROOT / path).is_file(), (what, script)
        assert figures(result), what


@pytest.mark.parametrize("row", measured_rows(), ids=lambda r: r[0])
def test_every_figure_of_the_measured_table_is_in_its_output_file(row):
    what, _, output, result = row
    text = (ROOT / output).read_text()
    assert not stale_figures(result, text), (what, output, stale_figures(result, text))
    lines = text.splitlines()  # the file's "machine: ..." label, else the first line that names a machine
    machine = next((line for line in lines if line.lower().lstrip("# ").startswith("machine")),
                   next((line for line in lines if "machine" in line.lower()), ""))
    assert machine, f"{output} does not name its machine"
    if "AMD EPYC" in result:  # the table's default is the Intel Xeon; a row on another machine says so
        assert "AMD EPYC" in machine, (what, machine)
    elif "Intel" not in machine:
        assert "AMD EPYC" not in machine, f"{what}: {output} was measured on {machine}; the row must say so"


def test_a_stale_row_fails():
    """The refinement row as it stood before validation/speed_accuracy.py was rerun (band std 0 / 2.0 /
    3.4 kPa) does not match the file it names: the check can fail."""
    text = (ROOT / "validation/out/speed_accuracy.md").read_text()
    old = "band mean converged to 1e-4 at refine 1; the local distribution is not (band std 0 / 2.0 / 3.4 kPa at refine 1 / 2 / 4, ankle)"
    assert {"2.0", "3.4"} <= set(stale_figures(old, text))
    assert stale_figures("ankle sector band mean 2.20101 kPa at refine 2", text) == ["2.20101"]
    assert stale_figures("ankle sector band mean 2.20090 kPa at refine 2", text) == []
