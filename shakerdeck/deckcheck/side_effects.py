"""What a deck command does beyond simulating: runs code, or writes files (one table for the ``side-effects``
rule and for the engine check's scratch copy, :mod:`shakerdeck.deckcheck.sandbox`).

A command *runs code* if it starts a system command (``shell``), runs Python (``python``, ``python`` styles of
fix, pair and variable), loads compiled code other than shakerdeck's plugin (``plugin load``) or talks to another
program (``mdi``, ``fix ipi``). It *writes* the files named at the positions :func:`written_words` gives.
"""

from __future__ import annotations

import posixpath
from pathlib import Path, PurePosixPath

from shakerdeck.plugins import PLUGIN_FILE

# commands that run code, by name: why
CODE_COMMANDS = {
    "shell": "runs a system command",
    "python": "runs Python code",
    "mdi": "connects to another program (MDI)",
    "message": "connects to another program (MESSAGE)",
    "server": "serves another program (MESSAGE)",
    "kim": "loads a KIM model (compiled code)",
    "kim_init": "loads a KIM model (compiled code)",
}
# styles that run code, by (command, style): why
CODE_STYLES = {
    ("fix", "python/invoke"): "runs Python code",
    ("fix", "python/move"): "runs Python code",
    ("fix", "ipi"): "connects to another program (i-PI socket)",
    ("fix", "mdi/qm"): "connects to another program (MDI)",
    ("fix", "mdi/qmmm"): "connects to another program (MDI)",
    ("fix", "mdi/aimd"): "connects to another program (MDI)",
    ("fix", "client/md"): "connects to another program (MESSAGE)",
    ("fix", "plumed"): "runs PLUMED, whose own input can load code and write files anywhere",
    ("fix", "colvars"): "runs the Colvars module, whose own input can write files anywhere",
    ("pair_style", "python"): "runs Python code",
    ("variable", "python"): "runs Python code",
}
# where a command names its style (fix ID GROUP STYLE, pair_style STYLE, variable NAME STYLE)
STYLE_AT = {"fix": 3, "pair_style": 1, "variable": 2}
# commands whose every argument may be a file they write (the style words of dump/write_dump are no paths)
WRITE_COMMANDS = ("log", "write_data", "write_restart", "write_dump", "write_coeff", "dump", "restart")
# keywords followed by a file the command writes (print, fix print, fix ave/*, ...)
WRITE_KEYWORDS = ("file", "append", "screen_file", "out")
# commands that read another input file as commands
INPUT_COMMANDS = ("include", "jump")


def carried_commands(words: tuple[str, ...] | list[str]) -> list[str]:
    """The commands that ``if`` (after ``then``/``else``, and ``elif COND``), ``run N every M`` and ``partition``
    carry as arguments and execute themselves."""
    if not words:
        return []
    if words[0] == "if":
        out: list[str] = []
        k = 2
        while k < len(words):
            w = words[k]
            if w == "elif":
                k += 2
                continue
            if w not in ("then", "else"):
                out.append(w)
            k += 1
        return out
    if words[0] == "run" and "every" in words:
        k = words.index("every") + 2
        return [w for w in words[k:] if w != "NULL"]
    if words[0] == "partition" and len(words) > 3:  # partition yes|no N COMMAND...
        return [" ".join(words[3:])]
    return []


def deck_path(word: str, base: Path) -> Path | None:
    """``word`` as a path the engine would open from ``base`` (``~`` expanded), ``None`` if no such path can be
    formed (an unknown user, a NUL byte)."""
    try:
        p = Path(word).expanduser()
    except (RuntimeError, ValueError):
        return None
    return p if p.is_absolute() else base / p


def is_file(path: Path | None) -> bool:
    """Whether ``path`` is a regular file; ``False`` for what cannot be asked (a name too long, a symlink loop)."""
    try:
        return path is not None and path.is_file()
    except (OSError, ValueError):
        return False


def is_outside(word: str, folder: Path | None = None) -> bool:
    """Whether ``word``, taken as a path, leaves the deck's folder: absolute, ``~``, or with a ``..`` part (given
    the deck's ``folder``: a ``..`` path that comes back into it, ``../DEM/x`` from ``DEM``, stays inside)."""
    if word.startswith(("/", "~")):
        return True
    if ".." not in PurePosixPath(word).parts:
        return False
    if folder is None:
        return True
    inside = PurePosixPath(posixpath.normpath(PurePosixPath(folder.as_posix()) / word))
    return not inside.is_relative_to(PurePosixPath(folder.as_posix()))


def runs_code(words: tuple[str, ...] | list[str]) -> str | None:
    """Why the command ``words`` runs code (see the module docstring), ``None`` if it does not."""
    if not words:
        return None
    name = words[0]
    if name in CODE_COMMANDS:
        return CODE_COMMANDS[name]
    at = STYLE_AT.get(name)
    if at is not None and len(words) > at:
        why = CODE_STYLES.get((name, words[at]))
        if why:
            return why
    return None


def foreign_plugin(words: tuple[str, ...] | list[str]) -> str | None:
    """The file of a ``plugin load`` of compiled code not named like shakerdeck's plugin, else ``None``."""
    if len(words) > 2 and words[0] == "plugin" and words[1] == "load" and PurePosixPath(words[2]).name != PLUGIN_FILE:
        return words[2]
    return None


def written_words(words: tuple[str, ...] | list[str]) -> list[int]:
    """Positions in ``words`` of the files the command writes (its output files)."""
    if not words:
        return []
    name = words[0]
    if name == "log":
        return [1] if len(words) > 1 else []
    if name in ("write_data", "write_restart", "write_coeff"):
        return [1] if len(words) > 1 else []
    if name == "write_dump":  # write_dump GROUP STYLE FILE ...
        return [3] if len(words) > 3 else []
    if name == "dump":  # dump ID GROUP STYLE N FILE ...
        return [5] if len(words) > 5 else []
    if name == "restart":  # restart N FILE [FILE2]
        return [k for k in (2, 3) if len(words) > k and words[k] not in ("fileper", "nfile")]
    if name in ("print", "fix"):  # print ... file|append F, fix print|ave/* ... file F, fix balance ... out F
        return [k + 1 for k, w in enumerate(words[:-1]) if k > 0 and w in WRITE_KEYWORDS]
    if name == "info":  # info ... out append|overwrite FILE
        return [k + 1 for k, w in enumerate(words[:-1]) if k > 0 and w in ("append", "overwrite")]
    if name == "balance":  # balance ... out FILE
        return [k + 1 for k, w in enumerate(words[:-1]) if k > 0 and w == "out"]
    return []


def outside_writes(words: tuple[str, ...] | list[str], folder: Path | None = None) -> list[str]:
    """The files the command writes outside the deck's ``folder`` (:func:`is_outside`)."""
    return [words[k] for k in written_words(words) if is_outside(words[k], folder)]
