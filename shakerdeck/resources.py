"""Where the Jinja templates and the example specs live.

From a source checkout these are the top-level ``templates/`` and ``examples/``; in an installed package the
build step copies them into ``shakerdeck/templates`` and ``shakerdeck/examples``.
"""

from __future__ import annotations

from pathlib import Path

from shakerdeck.errors import UserError

_PACKAGE = Path(__file__).resolve().parent
_SOURCE_ROOT = _PACKAGE.parent


def _find(name: str, marker: str) -> Path:
    # the marker keeps an unrelated top-level folder of the same name (e.g. in site-packages) from matching
    for candidate in (_SOURCE_ROOT / name, _PACKAGE / name):
        if (candidate / marker).is_file():
            return candidate
    raise UserError(f"the {name}/ folder of shakerdeck is missing; reinstall shakerdeck")


def templates_dir() -> Path:
    """Folder of the Jinja deck templates."""
    return _find("templates", "lammps_exact.in.j2")


def examples_dir() -> Path:
    """Folder of the example specs (``paper.toml``, ``tiny.toml``)."""
    return _find("examples", "paper.toml")
