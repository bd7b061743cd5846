"""Errors a user can cause: one line, naming the field and the fix; and the signal that stops a command."""

import contextlib
import errno
import os
import re
from collections.abc import Iterator
from contextvars import ContextVar

#: the longest name one path component may have (bytes; Linux's NAME_MAX)
NAME_MAX = 255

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


#: "cli" while the command line runs a command: the API then leaves its messages in the CLI's words (``--force``)
WORDING: ContextVar[str] = ContextVar("shakerdeck_wording", default="python")


@contextlib.contextmanager
def cli_wording() -> Iterator[None]:
    """Within: errors keep naming the CLI's flags (``--force``); outside, the API names its arguments
    (``force=True``)."""
    token = WORDING.set("cli")
    try:
        yield
    finally:
        WORDING.reset(token)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's :class:`KeyboardInterrupt`, so that every clean-up written for Ctrl-C
    (staging folders, temporary files, the points of a local submit) runs for it too."""

    def __init__(self, signum: int = 15) -> None:
        super().__init__(f"terminated by signal {signum}")
        self.signum = signum


def _short(path: str) -> str:
    """``path`` with each component longer than :data:`NAME_MAX` bytes shortened to its start and its length."""
    parts = []
    for part in path.split(os.sep):
        size = len(os.fsencode(part))
        parts.append(f"{part[:16]}…({size} bytes)" if size > NAME_MAX else part)
    return os.sep.join(parts)


def path_error(exc: BaseException) -> UserError | None:
    """The one-line :class:`UserError` for a path the operating system cannot use, else ``None``.

    A component longer than 255 bytes (``ENAMETOOLONG``) or a symlink loop (``ELOOP``; Python 3.11's
    ``Path.resolve`` raises ``RuntimeError("Symlink loop from ...")`` for it) is the user's path, never a bug; a
    full disk (``ENOSPC``, ``EDQUOT``) or a read-only file system (``EROFS``) is the machine's.
    """
    if isinstance(exc, OSError) and exc.errno == errno.ENAMETOOLONG:
        name = _short(os.fsdecode(exc.filename)) if exc.filename is not None else "a path"
        return UserError(
            f"{name}: a file or folder name in it is longer than {NAME_MAX} bytes (or the whole path "
            "too long); choose a shorter name"
        )
    if isinstance(exc, OSError) and exc.errno == errno.ELOOP:
        name = _short(os.fsdecode(exc.filename)) if exc.filename is not None else "a path"
        return UserError(f"{name}: too many levels of symbolic links (a symlink loop); fix or remove the link")
    if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
        name = _short(os.fsdecode(exc.filename)) if exc.filename is not None else "a file"
        what = "the disk is full" if exc.errno == errno.ENOSPC else "the disk quota is used up"
        return UserError(
            f"{name}: {what} (no space left to write); free space, then rerun the same command: what "
            "was finished is kept, and a campaign resumes where it stopped",
            1,
        )
    if isinstance(exc, OSError) and exc.errno == errno.EROFS:
        name = _short(os.fsdecode(exc.filename)) if exc.filename is not None else "a file"
        return UserError(f"{name}: the file system is read-only; choose a folder on a writable one", 1)
    if isinstance(exc, RuntimeError) and str(exc).startswith("Symlink loop from "):
        name = str(exc).removeprefix("Symlink loop from ").strip("'\"")
        return UserError(f"{_short(name)}: too many levels of symbolic links (a symlink loop); fix or remove the link")
    return None


def refuse_dangling_link(path: str | os.PathLike[str], flag: str = "-o") -> None:
    """A :class:`UserError` if ``path`` is a symbolic link to nothing: an output folder is never created at the
    end of a dangling link (somewhere the user did not name)."""
    p = os.fspath(path)
    if not os.path.islink(p):
        return
    try:
        os.stat(p)
        return
    except OSError as exc:
        loop = path_error(exc)
        if loop is not None:  # a loop, not a missing target
            raise loop from None
    if not os.path.exists(p):
        raise UserError(
            f"{flag} {p} is a symbolic link to {os.readlink(p)}, which does not exist; remove the link "
            f"or choose another {flag} (a dangling link is not followed)"
        )
