"""Errors a user can cause: one line, naming the field and the fix."""

import re

# C0 controls, DEL, C1 controls and the Unicode line/paragraph separators (some readers split lines on them)
CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")
_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _escape(m: re.Match[str]) -> str:
    ch = m.group(0)
    if ch in _NAMED:
        return _NAMED[ch]
    return f"\\x{ord(ch):02x}" if ord(ch) < 0x100 else f"\\u{ord(ch):04x}"


def escape_controls(text: str) -> str:
    """``text`` with every control character written as an escape (``\\n``, ``\\x1b``, ``\\u2028``): it stays on
    one line, whatever a file name it quotes holds."""
    return CONTROL.sub(_escape, text)


class UserError(Exception):
    """A problem with the user's input; the CLI prints it on one line and exits with ``exit_code`` (control
    characters in the message, from a hostile file or folder name, are escaped)."""

    def __init__(self, message: str, exit_code: int = 2) -> None:
        super().__init__(escape_controls(str(message)))
        self.exit_code = exit_code
