"""Where the Jinja templates and the example specs live.

From a source checkout these are the top-level ``templates/`` and ``examples/``; in an installed package the
build step copies them into ``shakerdeck/templates`` and ``shakerdeck/examples``.
"""

from __future__ import annotations

from pathlib import Path

from shakerdeck.errors import UserError

_PACKAGE = Path(__file__).resolve().parent
_SOURCE_ROOT = _PACKAGE.parent


def _find(name: str) -> Path:
    for candidate in (_SOURCE_ROOT / name, _PACKAGE / name):
        if candidate.is_dir() and any(candidate.iterdir()):
            return candidate
    raise UserError(f"the {name}/ folder of shakerdeck is missing; reinstall shakerdeck")


def templates_dir() -> Path:
    """Folder of the Jinja deck templates."""
    return _find("templates")


def examples_dir() -> Path:
    """Folder of the example specs (``paper.toml``, ``tiny.toml``)."""
    return _find("examples")
