"""The one rule for strings a user controls that reach a deck: control characters never pass.

LAMMPS reads its input line by line, so a newline (or carriage return) in a string rendered into a deck starts a
new command: a spec file named ``y\\nshell touch PWNED\\n#.toml`` would put ``shell touch PWNED`` into the deck's
comment header as a command. :func:`deck_text` escapes such characters where a name must be kept readable (a
comment); :func:`deck_word` refuses them where a string is a command argument (with a one-line
:class:`UserError` naming the field), and quotes a word that LAMMPS would otherwise split, comment out or
substitute. Job scripts use ``shlex.quote`` (the ``shq`` filter of ``sweep/batch/array.py``) instead.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from shakerdeck.errors import CONTROL, UserError, escape_controls

# characters that make LAMMPS split a word, start a comment, substitute a variable, continue a line or quote
_NEEDS_QUOTES = re.compile(r"[\s#$&'\"]")


def has_control(text: str) -> bool:
    """Whether ``text`` holds a control character (newline, carriage return, tab, escape, ...)."""
    return CONTROL.search(text) is not None


def deck_text(value: Any) -> str:
    """``value`` as text that stays on its line of a deck: control characters escaped (``\\n``, ``\\x1b``),
    and backslashes doubled so that the escape is unambiguous (``a\\nb`` names the file ``a<newline>b``)."""
    text = str(value)
    if not has_control(text) and "\\" not in text:
        return text
    return escape_controls(text.replace("\\", "\\\\"))


def deck_word(value: Any, field: str) -> str:
    """``value`` as one argument of a deck command: refused if it holds a control character (``field`` names
    it in the one-line error), quoted if LAMMPS would split, comment out or substitute it.

    Raises
    ------
    UserError
        For a control character, or a value holding both kinds of quotes and triple quotes.
    """
    text = str(value)
    if has_control(text):
        raise UserError(
            f"{field} {deck_text(text)!r} holds a control character (newline, carriage return, "
            "tab, ...), which would break the deck's lines: rename or move it"
        )
    if not _NEEDS_QUOTES.search(text):
        return text
    for quote in ('"', "'", '"""'):
        if quote not in text and not text.endswith(quote[0]):
            return f"{quote}{text}{quote}"
    raise UserError(f"{field} {text!r} holds both kinds of quotes, which no deck argument can carry: rename or move it")


def escaped_strings(data: Any) -> Any:
    """``data`` (nested dicts, lists, scalars: a spec's ``to_dict()``) with every string passed through
    :func:`deck_text`, so that no string value rendered into a deck template can carry a control character."""
    if isinstance(data, str):
        return deck_text(data)
    if isinstance(data, Mapping):
        return {k: escaped_strings(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return type(data)(escaped_strings(v) for v in data)
    return data
