"""compfem's local Sphinx extension: the pages that are read from the code and the data at build time.

At ``builder-inited`` it writes Markdown files into docs/_generated/ (git-ignored), which the pages include:

- ``class_tables.part.md``: each standard's classes at B in mmHg, from src/compfem/data/standards.toml
  (``compfem.standards``);
- ``scene_reference.part.md``: every scene-file section and key with the kind of value it takes, from
  ``compfem.scene.SCHEMA`` and the leg-kind registry (``compfem.legs.registry``), and the plan file's keys;
- ``cli_reference.part.md``: every command and flag, from the argparse parser (``compfem.cli.build_parser``);
- ``api_reference.part.rst``: an autodoc entry for every name in ``compfem.__all__``;
- ``measured/*.md``: one page per file in validation/out (its Markdown or text included, not copied).

It also gives the sphinx-gallery configuration (which examples the build runs) and a scraper that shows
the PNG files an example writes.
"""

import argparse
import inspect
import re
import shutil
import time
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent
ROOT = DOCS.parent
GENERATED = DOCS / "_generated"
VALIDATION_OUT = ROOT / "validation" / "out"

#: the examples the docs build does not run (their wall time on a 2-core machine); tests/test_examples.py
#: marks the same ones slow. Their pages show the code and say how to run it.
NOT_RUN = {
    "05_explicit_slide.py": "about a minute (the explicit slide of the paper's ankle)",
    "06_model_choice.py": "about 5 s, most of it the whole calf tube",
    "07_makehuman_leg.py": "about 90 s (two whole tubes on the scanned leg)",
    "08_soft_leg.py": "about 10 s (six soft-leg solves)",
}


# ---------------------------------------------------------------------------------------------- tables
def _cell(text):
    """Text for a Markdown table cell: pipes escaped, newlines folded."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _mmhg(value):
    return f"{value:g}"


def class_tables_md():
    """The class tables of each standard in mmHg, as Markdown.

    Returns
    -------
    str
        Per standard a line ``Name (reference):`` and a table of class, published band (mmHg) and the
        half-open interval of pressures classified into it (mmHg), read from ``compfem.standards``.
    """
    from compfem.standards import STANDARDS

    parts = []
    for std in STANDARDS.values():
        if not std.classes_mmhg:
            continue
        rows = []
        for name, (low, high) in std.classes_mmhg.items():
            plow, phigh = std.published_mmhg[name]
            if phigh is None:
                published = f"{_mmhg(plow)} and more"
                classified = f"{_mmhg(low)} and above"
            else:
                published = f"{_mmhg(plow)}-{_mmhg(phigh)}"
                classified = f"{_mmhg(low)} to {_mmhg(high)}"
            rows.append((name, published, classified))
        parts.append(f"{std.name}:\n\n" + _table(("class", "published (mmHg)", "classified as (mmHg)"), rows))
    return "\n\n".join(parts) + "\n"


def _kind_words(kind):
    from compfem.scene import KIND_WORDS

    if isinstance(kind, tuple):
        return " \\| ".join(f"`{k!r}`" for k in kind) if kind else "a registered name"
    if isinstance(kind, dict):
        return "an array of tables: " + ", ".join(f"`{k}`" for k in kind)
    return KIND_WORDS.get(kind, str(kind))


def scene_reference_md():
    """The scene and plan file reference, as Markdown, from the scene schema and the leg-kind registry.

    Returns
    -------
    str
        One table per scene-file section (key, value), the leg kinds with the keys each takes, the
        keys of a stocking's ``[[zone]]`` tables and of a plan file.
    """
    import importlib

    from compfem import scene

    batch = importlib.import_module("compfem.batch")
    from compfem.legs import registry
    from compfem.system import ITEM_KINDS

    out = ["## Sections and keys", "",
           "Every key a scene file may hold, and the kind of value it takes (`compfem.scene.SCHEMA`). Ranges are "
           "checked by the values' own constructors; an unknown section or key is an error naming the allowed ones.",
           ""]
    for section, keys in scene.SCHEMA.items():
        if section == "leg":
            continue
        title = {"item": "[[item]]"}.get(section, f"[{section}]")
        rows = []
        for key, kind in keys.items():
            if section == "tissue" and key == "layer":
                rows.append(("[[tissue.layer]]", _kind_words(kind)))
            else:
                rows.append((f"`{key}`", _kind_words(kind)))
        out += [f"### `{title}`", "", _table(("key", "value"), rows), ""]
        if section == "item":
            kinds = ", ".join(f"`{k}`" for k in sorted(ITEM_KINDS)) or "none built in"
            out += [f"An `[[item]]` names a kind registered with `compfem.register_item_kind` (registered now: "
                    f"{kinds}) and that kind's fields.", ""]
    out += ["### `[[zone]]` (a graduated stocking)", "",
            _table(("key", "value"), [(f"`{k}`", _kind_words(v)) for k, v in scene.STOCKING_ZONE_SCHEMA.items()]),
            "", "A zone's `yarn` and `shell` tables take the keys of `[yarn]` and `[shell]`.", ""]
    out += ["## Leg kinds", "",
            "`[leg] shape` is one of the kinds registered with `compfem.register_leg_kind` (the default is "
            f"`{registry.DEFAULT_SHAPE!r}`); each takes its own keys (`compfem.legs.registry`), and a key that does "
            "not go with the shape is an error listing the keys it takes.", ""]
    rows = []
    for shape, cls in registry.LEG_KINDS.items():
        doc = inspect.getdoc(cls) or ""
        summary = doc.split("\n\n")[0]
        keys = ", ".join(f"`{k}` ({_kind_words(v)})" for k, v in cls.scene_keys.items())
        rows.append((f"`{shape!r}`", f"`{cls.__module__}.{cls.__qualname__}`", keys, summary))
    out += [_table(("shape", "class", "keys", "what"), rows), ""]
    out += ["## Plan files (`compfem batch`)", "",
            "A plan is a base scene and the dotted scene keys to vary (`compfem.Plan`):", "",
            _table(("key", "value"), [
                ("`base`", "a table holding a scene file's tables, or a scene file's path relative to the plan"),
                ("`[vary]`", "dotted scene keys (`\"leg.perimeter_mm\"`, `\"zone.ankle.initial_perimeter_mm\"`) and "
                             "the list of values each takes"),
                ("`mode`", " \\| ".join(f"`{m!r}`" for m in batch.MODES) + f" (default `{batch.Plan.mode!r}`)")]),
            "", "A CSV plan has one column per dotted key and one row per scene.", ""]
    out += ["## An annotated scene file", "",
            "The docstring of `compfem.scene`, every section with its defaults:", "",
            "```toml", inspect.getdoc(scene).split("\n\n", 1)[1].rstrip(), "```", ""]
    return "\n".join(out)


def _help_text(action):
    text = action.help or ""
    if text == argparse.SUPPRESS:
        return None
    if "%" in text:
        try:
            text = text % {**vars(action), "prog": "compfem"}
        except (KeyError, TypeError, ValueError):
            pass
    return text


def _value(action):
    if action.nargs == 0:
        return ""
    if action.choices is not None and not isinstance(action.choices, dict):
        return " \\| ".join(f"`{c}`" for c in action.choices)
    metavar = action.metavar or (action.dest.upper() if action.option_strings else action.dest)
    return f"`{metavar if isinstance(metavar, str) else ' '.join(metavar)}`"


def _parser_md(parser, title, level):
    out = [f"{'#' * level} `{title}`", ""]
    description = parser.description or ""
    if description:
        out += [description, ""]
    usage = parser.format_usage().removeprefix("usage: ").strip()
    out += ["```text", usage, "```", ""]
    rows, subs = [], None
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            subs = action
            continue
        if isinstance(action, argparse._HelpAction):
            continue
        text = _help_text(action)
        if text is None:
            continue
        flags = ", ".join(f"`{s}`" for s in action.option_strings) or f"`{action.dest}`"
        default = action.default
        shown = "" if default in (None, False, argparse.SUPPRESS) or action.nargs == 0 or default == [] else f"`{default}`"
        rows.append((flags, _value(action), shown, text))
    if rows:
        out += [_table(("argument", "value", "default", "what"), rows), ""]
    if parser.epilog:
        out += [parser.epilog, ""]
    if subs is not None:
        helps = {a.dest: a.help for a in subs._choices_actions}
        for name, sub in subs.choices.items():
            if sub.description is None and helps.get(name):
                sub.description = helps[name]
            out += _parser_md(sub, f"compfem {name}", level + 1)
    return out


def cli_reference_md():
    """The command-line reference, as Markdown, from ``compfem.cli.build_parser()``.

    Returns
    -------
    str
        The usage line, every argument (value, default, help) of ``compfem`` and of each subcommand.
    """
    from compfem.cli import build_parser

    return "\n".join(_parser_md(build_parser(), "compfem", 2))


def api_reference_rst():
    """An autodoc entry (class, function, exception or data) for every name in ``compfem.__all__``.

    Returns
    -------
    str
        reStructuredText with one ``auto*`` directive per public name, in ``__all__``'s order.
    """
    import compfem

    out = []
    for name in compfem.__all__:
        obj = getattr(compfem, name)
        if inspect.isclass(obj) and issubclass(obj, BaseException):
            out += [f".. autoexception:: compfem.{name}", ""]
        elif inspect.isclass(obj):
            out += [f".. autoclass:: compfem.{name}", "   :members:", ""]
        elif callable(obj):
            out += [f".. autofunction:: compfem.{name}", ""]
        else:
            out += [f".. autodata:: compfem.{name}", "   :annotation:", ""]
    return "\n".join(out)


def measured_pages():
    """One Markdown page per output file of validation/out: ``{stem: text}``.

    Returns
    -------
    dict
        For every ``*.md`` file its text included (``{include}``), for every ``*.txt`` file the file shown
        verbatim (``{literalinclude}``); PNG files are shown on the page of the same stem, if any.
    """
    pages = {}
    for path in sorted(VALIDATION_OUT.glob("*")):
        if path.suffix not in (".md", ".txt"):
            continue
        rel = Path("..") / ".." / ".." / "validation" / "out" / path.name
        lines = [f"# `{path.name}`", "", f"`validation/out/{path.name}`, included from the file at build time.", ""]
        if path.suffix == ".md":
            lines += ["```{include} " + rel.as_posix(), ":heading-offset: 1", "```", ""]
        else:
            lines += ["```{literalinclude} " + rel.as_posix(), ":language: text", "```", ""]
        text = path.read_text()
        for png in sorted(VALIDATION_OUT.glob(f"{path.stem}*.png")):
            if png.name not in text:  # a figure the file does not show itself
                lines += [f"![{png.name}]({png.name})", ""]
        pages[path.stem] = "\n".join(lines)
    return pages


def copy_figures(folder):
    """Copy the PNG files of validation/out (its subfolders too) into `folder`, where the included pages'
    relative image paths and links find them."""
    for png in VALIDATION_OUT.rglob("*.png"):
        target = folder / png.relative_to(VALIDATION_OUT)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(png, target)


def write_generated(app=None):
    """Write the generated pages into docs/_generated/ (called at builder-inited)."""
    if GENERATED.exists():
        shutil.rmtree(GENERATED)
    (GENERATED / "measured").mkdir(parents=True)
    (GENERATED / "class_tables.part.md").write_text(class_tables_md())
    (GENERATED / "scene_reference.part.md").write_text(scene_reference_md())
    (GENERATED / "cli_reference.part.md").write_text(cli_reference_md())
    (GENERATED / "api_reference.part.rst").write_text(api_reference_rst())
    pages = measured_pages()
    for stem, text in pages.items():
        (GENERATED / "measured" / f"{stem}.md").write_text(text)
    copy_figures(GENERATED / "measured")
    toc = ["```{toctree}", ":maxdepth: 1", "", *(f"/_generated/measured/{stem}" for stem in pages), "```", ""]
    (GENERATED / "measured_toc.part.md").write_text("\n".join(toc))


# ---------------------------------------------------------------------------------------------- gallery
_STARTED_NS = {}
_SHOWN = set()


def reset_example(gallery_conf, fname, when=None):
    """sphinx-gallery's reset hook: note when an example starts (its PNG files are the ones written after)."""
    _STARTED_NS[fname] = time.time_ns()


def png_scraper(block, block_vars, gallery_conf):
    """Show the PNG files an example wrote below its folder's out/ since it started (sphinx-gallery scraper)."""
    from sphinx_gallery.scrapers import figure_rst

    src = Path(block_vars["src_file"])
    start = _STARTED_NS.get(src.name, 0)
    new = sorted(p for p in (src.parent / "out").rglob("*.png")
                 if p.stat().st_mtime_ns >= start and (p, p.stat().st_mtime_ns) not in _SHOWN)
    images = []
    for png, target in zip(new, block_vars["image_path_iterator"]):
        _SHOWN.add((png, png.stat().st_mtime_ns))
        shutil.copyfile(png, target)
        images.append(target)
    return figure_rst(images, gallery_conf["src_dir"])


def gallery_conf(root):
    """The sphinx-gallery configuration: examples/ into docs/auto_examples, the fast ones run.

    Parameters
    ----------
    root : pathlib.Path
        The repository's folder.

    Returns
    -------
    dict
        ``sphinx_gallery_conf``: every example but those in ``NOT_RUN`` is executed.
    """
    run = sorted(p.name for p in (root / "examples").glob("*.py") if p.name not in NOT_RUN)
    return {
        "examples_dirs": str(root / "examples"),
        "gallery_dirs": "auto_examples",
        "filename_pattern": "/(" + "|".join(re.escape(n) for n in run) + ")$",
        "image_scrapers": ("matplotlib", "compfem_docs.png_scraper"),
        "reset_modules": ("matplotlib", "compfem_docs.reset_example"),
        "download_all_examples": False,
        "remove_config_comments": True,
        "within_subsection_order": "FileNameSortKey",
        "show_memory": False,
        "capture_repr": (),
    }


def _note_not_run(app, docname, source):
    """On the gallery page of an example the build does not run: say so, and how to run it."""
    if not docname.startswith("auto_examples/"):
        return
    name = docname.split("/", 1)[1] + ".py"
    if name in NOT_RUN:
        note = (f"\n.. note::\n\n   This example is not run by the documentation build: it takes {NOT_RUN[name]} "
                f"on a 2-core machine. Run it as ``python examples/{name}``; ``tests/test_examples.py`` runs it "
                "under ``make test-slow``.\n\n")
        text = source[0]
        # after the page's title (the first underline of '=' signs)
        m = re.search(r"\n=+\n", text)
        source[0] = text[:m.end()] + note + text[m.end():] if m else note + text


def setup(app):
    app.connect("builder-inited", write_generated)
    app.connect("source-read", _note_not_run)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
