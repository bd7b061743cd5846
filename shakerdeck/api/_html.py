"""Notebook display: a short HTML table for the API's objects (Jupyter calls ``_repr_html_``).

Every text that reaches the table (paths, spec and point names, notes) comes from the user and is escaped with
:func:`html.escape`. The API's own classes define ``_repr_html_`` with :func:`table`; the stages' outcome dataclasses
(``RunOutcome``, ``StudyOutcome``, ``MapOutcome``, ...) get :func:`dataclass_html` from :func:`dress`, so that the
stages need not know about HTML.
"""

from __future__ import annotations

import dataclasses
import html
import math
import os
from collections.abc import Iterable, Mapping
from typing import Any

#: longest text of one cell (characters) before it is cut with an ellipsis
MAX_CELL = 160
#: items of a list or mapping shown in one cell
MAX_ITEMS = 4


def _cut(text: str) -> str:
    return text if len(text) <= MAX_CELL else text[: MAX_CELL - 1] + "…"


def short(value: Any) -> str:
    """``value`` as the plain text of one cell: numbers to 4 significant digits, paths as paths, long lists and
    mappings as their first items and their count."""
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return f"{value:.4g}" if math.isfinite(value) else str(value)
    if isinstance(value, str | os.PathLike):
        return _cut(os.fspath(value))
    if isinstance(value, Mapping):
        items = [f"{k}: {short(v)}" for k, v in list(value.items())[:MAX_ITEMS]]
        more = f", … ({len(value)} in all)" if len(value) > MAX_ITEMS else ""
        return _cut(", ".join(items) + more) if items else "{}"
    if isinstance(value, list | tuple | set | frozenset):
        seq = list(value)
        if seq and all(dataclasses.is_dataclass(v) for v in seq):
            return f"{len(seq)} × {type(seq[0]).__name__}"
        items = [short(v) for v in seq[:MAX_ITEMS]]
        more = f", … ({len(seq)} in all)" if len(seq) > MAX_ITEMS else ""
        return _cut(", ".join(items) + more) if items else "none"
    if dataclasses.is_dataclass(value):
        return _cut(f"{type(value).__name__}")
    return _cut(str(value))


def table(title: str, rows: Iterable[tuple[str, Any]]) -> str:
    """An HTML table of ``(name, value)`` rows under ``title``; names and values escaped."""
    body = "".join(
        f'<tr><th style="text-align:left">{html.escape(str(name))}</th>'
        f'<td style="text-align:left">{html.escape(short(value))}</td></tr>'
        for name, value in rows
    )
    return (
        f'<table class="shakerdeck"><caption style="text-align:left"><b>{html.escape(title)}</b></caption>'
        f"{body}</table>"
    )


def dataclass_html(obj: Any) -> str:
    """The table of a dataclass: one row per field that is not None (a method: ``cls._repr_html_ =
    dataclass_html``)."""
    rows = [
        (f.name, getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.repr and getattr(obj, f.name) is not None
    ]
    return table(type(obj).__name__, rows)


def dress(classes: Iterable[type]) -> None:
    """Give each dataclass of ``classes`` a ``_repr_html_`` (its own, if it has one, is kept)."""
    for cls in classes:
        if "_repr_html_" not in vars(cls):
            cls._repr_html_ = dataclass_html  # type: ignore[attr-defined]
