"""Paths as a committed report names them: relative to the report's folder, never the absolute paths of the
machine that wrote it (so a report moved, copied or committed still reads the same)."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any


def shown(path: str | os.PathLike[str], base: str | os.PathLike[str]) -> str:
    """``path`` relative to the folder ``base`` (``"."`` for ``base`` itself; ``../…`` outside it)."""
    p, b = Path(os.path.abspath(path)), Path(os.path.abspath(base))
    return Path(os.path.relpath(p, b)).as_posix()


def relative_text(value: Any, base: str | os.PathLike[str]) -> Any:
    """``value`` (a string, or lists and dicts of them) with every absolute mention of the folder ``base``, or
    of a path below it, made relative to it: ``BASE/fig2/p0000`` → ``fig2/p0000``, ``BASE`` → ``.``."""
    bases = sorted({os.path.abspath(base), str(Path(base).resolve())}, key=len, reverse=True)
    pattern = re.compile("|".join(rf"{re.escape(b)}(?:/|(?![\w.+-]))" for b in bases))

    def fix(text: str) -> str:
        return pattern.sub(lambda m: "" if m.group(0).endswith("/") else ".", text)

    if isinstance(value, str):
        return fix(value)
    if isinstance(value, list | tuple):
        return type(value)(relative_text(v, base) for v in value)
    if isinstance(value, dict):
        return {k: relative_text(v, base) for k, v in value.items()}
    return value
