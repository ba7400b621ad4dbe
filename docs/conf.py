"""Sphinx configuration of compfem's documentation (`make docs` builds it into out/docs).

The pages that must not drift from the code are generated at build time by docs/_ext/compfem_docs.py:
the class tables (from src/compfem/data/standards.toml), the scene and plan file reference (from the scene
schema and the leg-kind registry), the command-line reference (from the argparse parser), the API
reference's list of names (compfem.__all__) and the "Measured" pages (the files in validation/out).
"""

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(ROOT / "src"))  # a fresh clone's sources, also without an editable install
os.environ.setdefault("COMPFEM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import logging  # noqa: E402

import compfem  # noqa: E402

logging.getLogger("skfem").setLevel(logging.WARNING)  # scikit-fem logs each basis at INFO

project = "compfem"
author = "the compfem developers"
copyright = "the compfem developers, BSD-3-Clause"
release = version = compfem.__version__

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",
    "compfem_docs",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_generated/*.part.md", "_generated/*.part.rst", "auto_examples/*.ipynb", "auto_examples/*.py",
                    "auto_examples/*.zip", "auto_examples/*.json", "auto_examples/*.md5"]
myst_enable_extensions = ["colon_fence"]
myst_heading_anchors = 3


html_theme = "furo"
html_title = f"compfem {release}"
html_static_path = []

autodoc_member_order = "bysource"
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_validation_checks = set()  # the apidoc branch's test runs numpydoc's validation on compfem.__all__

from compfem_docs import gallery_conf  # noqa: E402

sphinx_gallery_conf = gallery_conf(ROOT)
