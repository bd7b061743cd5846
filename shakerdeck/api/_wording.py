"""The API's messages in Python's words: a :class:`UserError` from the stages names the CLI's flags (``--force``,
``--phases 7``, `` `shakerdeck run RUNDIR --resume` ``); a Python caller gets the arguments it can pass
(``force=True``, ``phases=7``, ``sd.open_run(RUNDIR).run(resume=True)``).

The stages keep one wording (the CLI's) and the CLI prints it unchanged; :func:`pythonic` rewrites a message once, at
the API boundary (``api._state.api_call``), when the outermost call came from Python, not from the CLI
(``shakerdeck.errors.cli_wording``).
"""

from __future__ import annotations

import re

#: flags that take no value: their Python spelling
SWITCHES = {
    "force": "force=True",
    "resume": "resume=True",
    "report-only": "report_only=True",
    "then-analyze": "then_analyze=True",
    "resubmit-failed": "resubmit_failed=True",
    "dry-run": "dry_run=True",
    "engine-check": "engine_check=True",
    "limit-damping": "limit_damping=True",
    "quick": "mode='quick'",
    "full": "mode='full'",
    "no-progress": "progress=False",
}

#: flags whose Python argument has another name
RENAMED = {
    "time": "time_limit",
    "param": "params",
    "variant": "variants",
    "map": "maps",
    "gamma-n": "gamma_n",
    "case": "cases",
    "var": "variables",
}

#: the CLI's flags that no API function takes (what they do is the CLI's: its output, its exit status)
CLI_ONLY = {"format", "help", "json", "list-rules", "strict", "collapse"}

#: flags whose value is KEY=VALUES (a mapping in Python), one list entry (a list), or a list given as a text
MAPPINGS = {"at", "vary", "param"}
LISTS = {"variant", "map"}
SPLIT_LISTS = {"select", "ignore", "highlight", "seeds", "grain-types", "case"}

#: lowercase words that are a flag's value (not the message's next word)
CHOICES = {
    "lammps",
    "liggghts",
    "reference",
    "exact",
    "stock",
    "period",
    "half-period",
    "local",
    "slurm",
    "pbs",
    "speed",
    "ux",
    "uy",
    "type",
    "sphere",
    "disc",
    "frequency",
    "amplitude",
    "gamma",
    "drive_velocity",
    "json",
    "text",
}

_PLACEHOLDER = re.compile(r"[A-Z][A-Z_]*(?::[A-Z][A-Z_]*)?")
_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")
_NUMBERS = re.compile(r"[-+\d.eE]+(,[-+\d.eE]+)+")
_TRAIL = ":,;)."
_FLAG = re.compile(r"(?<![\w`-])(--[a-z][a-z-]*|-o)(?![\w-])(?: (\S+))?")
_COMMAND = re.compile(
    r"(`?)shakerdeck (run|generate|analyze|status|plugin|reproduce)\b"
    r"((?: +(?:-[-\w]+|[^\s`]+))*)(`?)"
)


def _is_value(flag: str, token: str) -> bool:
    if token.startswith("-") and not _NUMBER.fullmatch(token):
        return False
    if flag in ("-o", "map"):
        return token[:1] in "/.~'\"" or bool(_PLACEHOLDER.fullmatch(token)) or "/" in token
    return (
        token in CHOICES
        or token[:1] in "'\"/."
        or "=" in token
        or bool(_NUMBER.fullmatch(token))
        or bool(_PLACEHOLDER.fullmatch(token))
        or bool(re.fullmatch(r"[\d.]*:[\d.]*", token))
        or bool(_NUMBERS.fullmatch(token))
    )


def _literal(text: str) -> str:
    """A value as Python source: a number, an upper-case placeholder (``N``, ``RUNDIR``) or a quoted text."""
    if _NUMBER.fullmatch(text) or _PLACEHOLDER.fullmatch(text) or text[:1] in "'\"":
        return text
    return repr(text)


def _value(flag: str, text: str) -> str:
    if flag in MAPPINGS and "=" in text:
        key, _, values = text.partition("=")
        return f"{{{key!r}: {_literal(values)}}}"
    if flag in LISTS:
        return f"[{_literal(text)}]"
    if flag in SPLIT_LISTS and "," in text:
        return "[" + ", ".join(_literal(t) for t in text.split(",") if t) + "]"
    return _literal(text)


def _name(flag: str, output: str) -> str:
    return output if flag == "-o" else RENAMED.get(flag, flag.replace("-", "_"))


def _flag_text(flag: str, value: str | None, output: str) -> tuple[str, bool]:
    """The Python spelling of ``flag`` (without dashes) and whether it took ``value``."""
    if flag in SWITCHES:
        return SWITCHES[flag], False
    if value is not None and _is_value(flag, value):
        return f"{_name(flag, output)}={_value(flag, value)}", True
    return f"{_name(flag, output)}=", False


def _flags(text: str, output: str) -> str:
    def repl(m: re.Match[str]) -> str:
        flag, value = m.group(1).removeprefix("--") if m.group(1) != "-o" else "-o", m.group(2)
        if flag in CLI_ONLY:
            return m.group(1) + ("" if value is None else " " + _flags(value, output))
        trail = ""
        if value is not None:
            stripped = value.rstrip(_TRAIL)
            trail, value = value[len(stripped) :], stripped
        if flag == "-o" and not (value and _is_value("-o", value)):
            return output + (
                ""
                if m.group(2) is None or (m.group(2) == "folder" and output == "folder")
                else " " + _flags(m.group(2), output)
            )
        if value is None and m.string[m.end() : m.end() + 1] == ":":
            return _name(flag, output)  # "--select: unknown rule" -> "select: unknown rule"
        spelled, took = _flag_text(flag, value or None, output)
        if took:
            return spelled + trail
        return spelled + ("" if m.group(2) is None else " " + _flags(m.group(2), output))  # it may be a flag

    return _FLAG.sub(repl, text)


def _command(m: re.Match[str]) -> str:
    """`` shakerdeck run R --resume `` as the API call that does the same."""
    tick, cmd, rest = m.group(1), m.group(2), m.group(3)
    tokens = rest.split()
    trail = ""
    if tokens and not tick:
        stripped = tokens[-1].rstrip(_TRAIL)
        trail, tokens[-1] = tokens[-1][len(stripped) :], stripped
    positional: list[str] = []
    keywords: list[str] = []
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        if tok.startswith("-"):
            flag = tok.removeprefix("--") if tok != "-o" else "-o"
            nxt = tokens[i + 1] if i + 1 < len(tokens) else None
            if flag == "-o" and nxt is not None:
                if cmd in ("generate", "reproduce"):
                    positional.append(_literal(nxt))
                else:
                    keywords.append(f"outdir={_literal(nxt)}")
                i += 2
                continue
            spelled, took = _flag_text(flag, nxt, "outdir")
            keywords.append(spelled)
            i += 2 if took else 1
            continue
        if not (_PLACEHOLDER.fullmatch(tok) or "/" in tok or "." in tok or "{" in tok):
            break  # the sentence goes on: not part of the command
        positional.append(_literal(tok))
        i += 1
    left = " ".join(tokens[i:])
    if tick and left:
        return m.group(0)  # not a command line the API spells: left as the shell's
    args = ", ".join([*positional, *keywords])
    if cmd == "run":
        call = f"sd.open_run({positional[0] if positional else 'RUNDIR'}).run({', '.join(keywords)})"
    elif cmd == "status":
        call = f"sd.open_run({positional[0] if positional else 'RUNDIR'}).status"
    elif cmd == "plugin":
        call = "sd.plugin_path()"
    else:
        call = f"sd.{cmd}({args})"
    return f"{tick}{call}" + (" " + left if left else "") + trail + m.group(4)


def pythonic(message: str, output: str = "folder") -> str:
    """``message`` with the CLI's flags and command lines spelled as the API's arguments and calls.

    ``output`` is the Python name of ``-o`` for the function that raised (``rundir``, ``outdir``, ``output``).

    Examples
    --------
    >>> pythonic("run R is already done; use --force to run it again from the start")
    'run R is already done; use force=True to run it again from the start'
    >>> pythonic("--phases 7 needs snapshots_per_cycle >= 7")
    'phases=7 needs snapshots_per_cycle >= 7'
    >>> pythonic("continue with `shakerdeck run /tmp/r --resume`")
    "continue with `sd.open_run('/tmp/r').run(resume=True)`"
    """
    parts = re.split(r"(`[^`]*`)", message)
    out = []
    for part in parts:
        if part.startswith("`") and part.endswith("`") and len(part) > 1:
            translated = _COMMAND.sub(_command, part)
            out.append(translated if translated != part else part)  # another command: left as the shell's
        else:
            out.append(_flags(_COMMAND.sub(_command, part), output))
    return "".join(out)
