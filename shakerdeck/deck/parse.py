"""Read a LAMMPS/LIGGGHTS input deck into logical commands (shared by :mod:`lint` and :mod:`engine`).

Handles ``&`` continuations, ``#`` comments outside quotes, ``include`` files, the shakerdeck comment markers
(``# shakerdeck:system-begin`` / ``-end``, ``# shakerdeck:phase NAME``) and, roughly, ``variable`` substitution
(``$x``, ``${name}``, ``$(expr)``, ``v_name`` in equal-style expressions) for the checks that need numbers.
"""

from __future__ import annotations

import ast
import math
import operator
import re
import shlex
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from shakerdeck.errors import UserError

MARKER_PREFIX = "shakerdeck:"


@dataclass(frozen=True)
class Command:
    """One logical input line.

    Attributes
    ----------
    file, lineno
        Where it starts (1-based line of the first physical line).
    text
        The joined line without its comment (what LAMMPS executes), variables *not* substituted.
    words
        ``text`` split into words (quotes removed); empty for comment-only lines.
    marker
        For a marker comment, what follows ``shakerdeck:`` (``"system-begin"``, ``"phase settle"``); else ``None``.
    """

    file: Path
    lineno: int
    text: str
    words: tuple[str, ...]
    marker: str | None = None

    @property
    def name(self) -> str:
        """The command word, ``""`` for blank/comment lines."""
        return self.words[0] if self.words else ""

    @property
    def where(self) -> str:
        """``file:line`` for messages."""
        return f"{self.file}:{self.lineno}"


def strip_comment(line: str) -> str:
    """``line`` without a ``#`` comment that lies outside single/double quotes."""
    quote: str | None = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            return line[:i]
    return line


def closing_paren(text: str, start: int) -> int:
    """The index of the ``)`` that closes the ``(`` at ``text[start]`` (``len(text)`` if it is never closed),
    as in a deck's immediate variable ``$(...)``."""
    depth, j = 0, start
    while j < len(text):
        depth += {"(": 1, ")": -1}.get(text[j], 0)
        if depth == 0:
            return j
        j += 1
    return j


def split_words(text: str) -> tuple[str, ...]:
    """Split like LAMMPS: whitespace separated, quoted words kept together (quotes removed)."""
    try:
        return tuple(shlex.split(text, posix=True))
    except ValueError:
        return tuple(text.split())


def read_commands(
    path: str | Path, *, follow_includes: bool = True, _depth: int = 0, _root: Path | None = None
) -> list[Command]:
    """Logical commands of the deck at ``path``.

    ``include FILE`` (paths relative to the top deck's folder, LAMMPS's working directory) is replaced by the
    commands of FILE; the ``include`` line itself stays as an empty command so that nothing runs twice.

    Raises
    ------
    UserError
        If the deck (or an included file) cannot be read.
    """
    path = Path(path)
    if _depth > 20:
        raise UserError(f"{path}: include nesting deeper than 20 levels; check for an include loop")
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError as exc:
        raise UserError(f"cannot read deck {path}: {exc.strerror}; give an existing LAMMPS input file") from exc
    out: list[Command] = []
    i = 0
    while i < len(lines):
        start = i
        raw = lines[i]
        # continuation: the last printable character of the line is '&'
        while raw.rstrip().endswith("&") and i + 1 < len(lines):
            i += 1
            raw = raw.rstrip()[:-1] + " " + lines[i]
        if raw.rstrip().endswith("&"):
            raw = raw.rstrip()[:-1]
        i += 1
        stripped = raw.strip()
        marker = None
        if stripped.startswith("#"):
            body = stripped.lstrip("#").strip()
            if body.startswith(MARKER_PREFIX):
                marker = " ".join(body[len(MARKER_PREFIX) :].split())
        text = strip_comment(raw).strip()
        words = split_words(text) if text else ()
        cmd = Command(path, start + 1, text, words, marker)
        if follow_includes and cmd.name == "include" and len(words) >= 2 and "$" not in words[1]:
            inc = Path(words[1])
            root = _root or path.parent
            inc = inc if inc.is_absolute() else root / inc
            out.append(Command(path, start + 1, "", ()))
            out.extend(read_commands(inc, follow_includes=True, _depth=_depth + 1, _root=root))
            continue
        out.append(cmd)
    return out


# ------------------------------------------------------------------------------------------------------------
# rough variable handling

_BINOPS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
    ast.Mod: operator.mod,
}
_FUNCS: dict[str, Callable[..., float]] = {
    "sqrt": math.sqrt,
    "exp": math.exp,
    "ln": math.log,
    "log": math.log10,
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "asin": math.asin,
    "acos": math.acos,
    "atan": math.atan,
    "abs": abs,
    "floor": math.floor,
    "ceil": math.ceil,
    "round": round,
    "atan2": math.atan2,
}
_CONSTS = {"PI": math.pi, "E": math.e}


def _eval_node(node: ast.AST) -> float:
    if isinstance(node, ast.Expression):
        return _eval_node(node.body)
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
        return float(node.value)
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        return float(_BINOPS[type(node.op)](_eval_node(node.left), _eval_node(node.right)))
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        v = _eval_node(node.operand)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.Name) and node.id in _CONSTS:
        return _CONSTS[node.id]
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCS and not node.keywords:
        return float(_FUNCS[node.func.id](*[_eval_node(a) for a in node.args]))
    raise ValueError("unsupported expression")


@dataclass
class Variables:
    """A rough model of LAMMPS variables: enough to turn ``run ${n}`` or ``timestep ${dt}`` into numbers."""

    values: dict[str, str] = field(default_factory=dict)
    styles: dict[str, str] = field(default_factory=dict)

    def define(self, words: tuple[str, ...]) -> None:
        """Record a ``variable NAME STYLE ARGS`` command (``delete`` removes it)."""
        if len(words) < 3:
            return
        name, style = words[1], words[2]
        args = words[3:]
        if style == "delete":
            self.values.pop(name, None)
            self.styles.pop(name, None)
            return
        if style in ("index", "loop", "world", "universe", "uloop") and name in self.values:
            return  # LAMMPS ignores re-definitions of these styles
        if style in ("equal", "string", "format", "getenv", "internal", "python", "timer", "file"):
            value = " ".join(args)
        elif style == "loop":
            if not args:
                return
            value = "1" if len(args) == 1 or not args[1].lstrip("-").isdigit() else args[0]
        elif args:
            value = args[0]
        else:
            return
        self.values[name] = value
        self.styles[name] = style

    def number(self, name: str, _depth: int = 0) -> float | None:
        """Numeric value of variable ``name`` or ``None`` if unknown or not numeric."""
        if name not in self.values or _depth > 20:
            return None
        return self.evaluate(self.values[name], _depth + 1)

    def evaluate(self, expr: str, _depth: int = 0) -> float | None:
        """Evaluate an equal-style expression (numbers, + - * / ^, functions, ``v_name``); ``None`` if unsure."""
        expr = expr.strip()
        if not expr:
            return None
        try:
            return float(expr)
        except ValueError:
            pass
        sub = self.substitute(expr, _depth + 1)
        if sub is None:
            return None

        def repl(m: re.Match[str]) -> str:
            v = self.number(m.group(1), _depth + 1)
            if v is None:
                raise ValueError(m.group(1))
            return repr(v)

        try:
            sub = re.sub(r"\bv_(\w+)", repl, sub)
            tree = ast.parse(sub.replace("^", "**"), mode="eval")
            return _eval_node(tree)
        except (ValueError, SyntaxError, ZeroDivisionError, OverflowError, TypeError):
            return None

    def substitute(self, text: str, _depth: int = 0) -> str | None:
        """Replace ``$x``, ``${name}`` and ``$(expr)`` in ``text``; ``None`` if something is unknown."""
        if "$" not in text:
            return text
        out: list[str] = []
        i = 0
        while i < len(text):
            ch = text[i]
            if ch != "$" or i + 1 >= len(text):
                out.append(ch)
                i += 1
                continue
            nxt = text[i + 1]
            if nxt == "{":
                j = text.find("}", i + 2)
                if j < 0:
                    return None
                name = text[i + 2 : j]
                if name not in self.values:
                    return None
                style = self.styles.get(name, "")
                if style == "equal":
                    v = self.number(name, _depth + 1)
                    if v is None:
                        return None
                    out.append(_fmt(v))
                else:
                    out.append(self.values[name])
                i = j + 1
            elif nxt == "(":
                depth, j = 0, i + 1
                while j < len(text):
                    if text[j] == "(":
                        depth += 1
                    elif text[j] == ")":
                        depth -= 1
                        if depth == 0:
                            break
                    j += 1
                inner = text[i + 2 : j]
                fmt = None
                if ":" in inner:
                    inner, fmt = inner.rsplit(":", 1)
                v = self.evaluate(inner, _depth + 1)
                if v is None:
                    return None
                out.append(format(v, fmt) if fmt else _fmt(v))
                i = j + 1
            else:
                name = nxt
                if name not in self.values:
                    return None
                out.append(self.values[name] if self.styles.get(name) != "equal" else _fmt(self.number(name) or 0.0))
                i += 2
        return "".join(out)


def _fmt(v: float) -> str:
    """LAMMPS-like formatting of a number substituted into a command."""
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else repr(float(v))


def resolved_words(cmd: Command, variables: Variables) -> tuple[str, ...] | None:
    """``cmd.words`` with variables substituted (``None`` if a variable is unknown)."""
    if "$" not in cmd.text:
        return cmd.words
    sub = variables.substitute(cmd.text)
    return split_words(sub) if sub is not None else None


def to_float(word: str, variables: Variables | None = None) -> float | None:
    """``word`` as a float (a ``v_name`` reference resolved through ``variables``), else ``None``."""
    try:
        return float(word)
    except ValueError:
        if variables is not None and word.startswith("v_"):
            return variables.number(word[2:])
        return None
