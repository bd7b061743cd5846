"""Sphinx configuration of the reference (``make docs`` → ``docs/_build/html``); offline, no extensions beyond
Sphinx's own autodoc (the docstrings) and napoleon (their numpy style), MyST (the Markdown manual pages), and the
local ``_ext/shakerdeck_docs`` (the CLI and spec pages, generated from the argparse table and the spec schema)."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))  # document this checkout's shakerdeck, installed or not
sys.path.insert(0, str(Path(__file__).resolve().parent / "_ext"))  # the CLI and spec pages' generators

import shakerdeck  # noqa: E402

project = "shakerdeck"
release = version = shakerdeck.__version__
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "myst_parser", "shakerdeck_docs"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}   # the manual pages are Markdown (moved from README)
# the results pages include docs/*.md as the campaigns write them; their links to data files of the repository
# (csv, toml, folders) are no Sphinx documents: they stay plain text (the manual pages link with {doc} roles)
suppress_warnings = ["myst.xref_missing"]
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
exclude_patterns = ["_build"]
smartquotes = False   # `--force` stays two hyphens in the command reference
html_theme = "alabaster"
html_title = f"shakerdeck {release}"
html_static_path: list[str] = []
