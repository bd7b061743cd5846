"""The ``engine`` rule: let LAMMPS (``-skiprun``) or LIGGGHTS (every ``run`` made ``run 0``) parse a deck in a
scratch copy of its folder, and report the engine's own error on the deck line that caused it.

A style the installed build lacks (e.g. ``compute continuum/chunk`` in a wheel built without its package, a
LIGGGHTS contact model, primitive wall or mesh module of another version) is a limitation of that build, not a
mistake in the deck: it is reported as ``info``. LIGGGHTS runs with unbuffered output (``stdbuf``), so that its
``ERROR`` line survives the ``MPI_Abort`` of an error on one rank.
"""

from __future__ import annotations

import difflib
import functools
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from shakerdeck.deck.parse import Command, split_words
from shakerdeck.deckcheck.finding import Finding, Severity
from shakerdeck.deckcheck.rules import RULES
from shakerdeck.errors import UserError

# engine messages about a style the binary does not have (LAMMPS: "Unrecognized fix style 'x'", "... is part of
# the X package which is not enabled"; LIGGGHTS: "Invalid fix style: "x"", "Invalid atom_style command")
UNKNOWN_STYLE = re.compile(
    r"(?:Unrecognized|Unknown|Invalid|unknown) (\w+?)(?: |_)style(?: command)?"
    r"(?::? ['\"]?([\w/.-]+)['\"]?)?"
)
# LIGGGHTS wordings that name no style: (pattern, kind, how to find the name in the command)
LIGGGHTS_UNKNOWN = (
    (re.compile(r"Invalid model specified"), "model", "models"),
    (re.compile(r"unknown primitive wall style"), "primitive wall", "primitive"),
    (re.compile(r"unknown keyword in style definition: (\S+)"), "mesh module", "message"),
)
# the keywords of `pair_style gran` / `fix wall/gran` that name a contact model, and the `-h` section of each
MODEL_KEYWORDS = {
    "model": "normal",
    "tangential": "tangential",
    "cohesion": "cohesion",
    "rolling_friction": "rolling",
    "surface": "surface",
}
# LIGGGHTS 3.8's primitive walls (fix wall/gran ... primitive type N STYLE; `-h` does not list them)
PRIMITIVE_WALLS = ("xplane", "yplane", "zplane", "xcylinder", "ycylinder", "zcylinder")
# where a command names its style: the word after the command (pair_style, atom_style...) or after ID GROUP
STYLE_WORD = {
    "pair_style": 1,
    "atom_style": 1,
    "bond_style": 1,
    "angle_style": 1,
    "run_style": 1,
    "region": 2,
    "fix": 3,
    "compute": 3,
    "dump": 3,
}
NOT_ENABLED = re.compile(r"is part of the \w+ package which is not enabled")
STYLE_SECTION = re.compile(r"^\* (\w+) (?:styles|models for pair gran)", re.IGNORECASE)


@functools.cache
def installed_styles(binary: str) -> dict[str, frozenset[str]]:
    """The styles ``binary -h`` lists, per kind (``fix``, ``compute``, ``pair``...), ``{}`` if it cannot tell."""
    env = dict(os.environ)
    if Path(binary).name == "lmp":
        from shakerdeck.plugins.lammps_runtime import lmp_env

        env = lmp_env()
    try:
        out = subprocess.run(
            [binary, "-h"],
            capture_output=True,
            text=True,
            errors="replace",
            timeout=60,
            stdin=subprocess.DEVNULL,
            env=env,
        ).stdout
    except (OSError, subprocess.TimeoutExpired):
        return {}
    styles: dict[str, set[str]] = {}
    kind = None
    for line in out.splitlines():
        m = STYLE_SECTION.match(line)
        if m:
            kind = m.group(1).lower()
            styles[kind] = set()
        elif line.startswith("*") or (kind and not line.strip() and styles[kind]):
            kind = None if line.startswith("*") else kind
        elif kind:
            styles[kind].update(w for w in line.split() if not w.startswith("("))
    return {k: frozenset(v) for k, v in styles.items()}


Verdict = tuple[str | None, str | None]  # (why the build lacks it, else None; "did you mean" of a near miss)


def _lacks(kind: str, name: str, known: frozenset[str] | tuple[str, ...] | None) -> Verdict:
    """Why ``name`` is missing from the build, or (a known name is close: a typo of it) which name was meant."""
    close = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.8) if known else []
    if close:
        return None, f"did you mean {kind} {close[0]}?"
    return f"this build has no {kind} {name} (one of another version or of an optional package)", None


def _liggghts_verdict(message: str, binary: str, where: Command | None) -> Verdict | None:
    """:func:`classify` for LIGGGHTS's wordings that do not name the style (:data:`LIGGGHTS_UNKNOWN`); ``None``
    for another message."""
    for pattern, kind, find in LIGGGHTS_UNKNOWN:
        m = pattern.search(message)
        if m is None:
            continue
        words = where.words if where is not None else ()
        if find == "message":
            return _lacks(kind, m.group(1), None)
        if find == "primitive":
            k = next((i for i, w in enumerate(words) if w == "primitive"), None)
            name = words[k + 3] if k is not None and len(words) > k + 3 else None
            return _lacks(kind, name, PRIMITIVE_WALLS) if name else (None, None)
        styles = installed_styles(binary)
        named = [(MODEL_KEYWORDS[w], words[i + 1]) for i, w in enumerate(words[:-1]) if w in MODEL_KEYWORDS]
        verdicts = [_lacks(f"{k} model", n, styles.get(k)) for k, n in named if n not in styles.get(k, ())]
        hints = [h for _, h in verdicts if h]
        if not verdicts or hints:
            return None, "; ".join(hints) or None
        return "; ".join(w for w, _ in verdicts if w), None
    return None


def classify(message: str, binary: str, where: Command | None = None) -> Verdict:
    """Whether ``message`` is about a style this build lacks (the first item says why) or a near miss of an
    installed one (the second: which was meant); ``(None, None)`` for any other engine error.

    A style LAMMPS names as part of a package not enabled is a build limitation; so is an unknown or invalid
    style (LIGGGHTS: a contact model, a primitive wall, a mesh module) with no installed name of that kind close
    to it; a typo such as ``gravityy`` has one (``gravity``).
    """
    if NOT_ENABLED.search(message):
        return "its package is not enabled in this build", None
    found = _liggghts_verdict(message, binary, where)
    if found is not None:
        return found
    m = UNKNOWN_STYLE.search(message)
    if m is None:
        return None, None
    kind, name = m.group(1).lower(), m.group(2)
    if name is None and where is not None:
        k = STYLE_WORD.get(where.name)
        name = where.words[k] if k is not None and len(where.words) > k else None
    if not name:
        return None, None
    return _lacks(f"{kind} style", name, installed_styles(binary).get(kind))


def staging_copy(
    deck: Path,
    dest: Path,
    *,
    variables: dict[str, str] | None = None,
    max_bytes: int = 200_000_000,
    shown: Path | None = None,
) -> tuple[Path, list[Finding], dict[str, tuple[Path, int]], dict[str, str]]:
    """Write the neutralised copy of ``deck`` into ``dest`` (:mod:`shakerdeck.deckcheck.sandbox`): the deck, the deck
    files it includes or jumps to, every existing file a command names by a relative path, the deck folder's
    sub-folders (empty, for output paths); returns the staged deck, one ``info`` finding per change (files
    inside the deck's folder named relative to ``shown``, the deck as the user gave it) and the original file and
    line of each rewritten line (by its text, spaces collapsed), and the outside path each scratch file stands
    for."""
    from shakerdeck.deckcheck.sandbox import Stager
    from shakerdeck.plugins import plugin_built, plugin_path

    plugin = plugin_path() if plugin_built() else None
    stager = Stager(deck, dest, variables=variables, plugin=plugin, max_bytes=max_bytes)
    staged = stager.stage()  # under dest, as deep as the deck's `..` paths climb
    base = (shown or deck).parent

    def named(file: Path) -> Path:
        try:
            return base / file.relative_to(deck.parent)
        except ValueError:
            return file

    notes = [_finding(named(c.file), c.line, c.message, Severity.INFO) for c in stager.changes]
    return staged, notes, {text: (named(f), line) for text, (f, line) in stager.rewritten.items()}, stager.names


def _line_of(cmds: list[Command], text: str) -> Command | None:
    """The last command whose text is ``text`` (else the last whose first two words start it)."""
    want = " ".join(text.split())
    for c in reversed(cmds):
        if c.text and " ".join(c.text.split()) == want:
            return c
    for c in reversed(cmds):
        if c.text and want.startswith(" ".join(c.text.split()[:2])):
            return c
    return None


def _var_args(variables: dict[str, str] | None) -> list[str]:
    return [a for name, value in (variables or {}).items() for a in ("-var", name, value)]


def engine_binary(engine: str) -> str:
    """The binary a dry parse with ``engine`` runs (``liggghts`` on the PATH; LAMMPS: the project's ``lmp``)."""
    if engine == "liggghts":
        exe = shutil.which("liggghts")
        if exe is None:
            raise UserError("--engine-check of a LIGGGHTS deck needs the liggghts binary (`apt-get install liggghts`)")
        return exe
    from shakerdeck.plugins.lammps_runtime import lmp_argv

    return lmp_argv(1)[-1]


def engine_choice(engine: str, why: str) -> str:
    """One line saying which binary ``--engine-check`` runs and why (``why``: how the engine was chosen)."""
    name = "LIGGGHTS" if engine == "liggghts" else "LAMMPS"
    return f"engine check: ran {engine_binary(engine)} ({name}, {why})"


def _argv_env(engine: str, staged: Path, variables: dict[str, str] | None = None) -> tuple[list[str], dict[str, str]]:
    """Command line and environment of a dry parse of ``staged`` (rewritten in place for LIGGGHTS)."""
    if engine == "liggghts":
        exe = engine_binary(engine)
        # Latin-1 maps every byte to one character and back: the deck's own bytes stay as they are
        lines = [re.sub(r"^(\s*run\s+)\S+", r"\g<1>0", ln) for ln in staged.read_text(encoding="latin-1").splitlines()]
        staged.write_text("\n".join(lines) + "\n", encoding="latin-1")
        unbuffered = [stdbuf, "-o0", "-e0"] if (stdbuf := shutil.which("stdbuf")) else []
        return [*unbuffered, exe, "-echo", "screen", "-log", "none", *_var_args(variables), "-in", staged.name], dict(
            os.environ
        )
    from shakerdeck.plugins.lammps_runtime import lmp_argv, lmp_env

    return [
        *lmp_argv(1),
        "-skiprun",
        "-nocite",
        "-echo",
        "screen",
        "-log",
        "none",
        *_var_args(variables),
        "-in",
        staged.name,
    ], lmp_env()


def _silent_failure(
    engine: str, status: int, out: list[str], cmds: list[Command], moved: dict[str, tuple[Path, int]], deck: Path
) -> Finding:
    """The finding of an engine that stopped without an ``ERROR`` line: on the last command it echoed, never on
    an MPI launcher's message."""
    for ln in reversed([ln for ln in out if ln.strip() and split_words(ln)]):
        at = moved.get(" ".join(ln.split()))
        where = Command(*at, ln, ()) if at else _line_of(cmds, ln)
        if where is not None:
            return _finding(
                where.file,
                where.lineno,
                f"{engine} stopped (exit status {status}) without an error message after this line",
            )
    return _finding(
        deck, 1, f"{engine} stopped (exit status {status}) without an error message before its first command"
    )


def _finding(file: Path, line: int, message: str, severity: Severity | None = None) -> Finding:
    rule = RULES["engine"]
    return Finding(file, line, rule.name, severity or rule.severity, message)


def engine_parse(
    deck: str | Path,
    *,
    engine: str = "lammps",
    timeout: float = 120.0,
    variables: dict[str, str] | None = None,
    commands: list[Command] | None = None,
    engine_given: bool = True,
) -> list[Finding]:
    """The engine's own complaint about ``deck`` as ``engine`` findings (``[]`` if it parses).

    Runs in a temporary copy of the deck's folder, so nothing there is overwritten; ``timeout`` in seconds;
    ``variables`` go to the engine as ``-var NAME VALUE``; ``commands``: the deck's commands with includes
    inlined (read here if not given). A style the build lacks gives an ``info`` finding (a build limitation).
    """
    from shakerdeck.run.outcome import lammps_message

    shown = Path(deck)
    deck = shown.resolve()
    if commands is None:
        from shakerdeck.deckcheck.facts import gather

        commands = gather(deck, engine=engine, env={}, variables=variables).commands
    cmds = [c for c in commands if c.words]
    with tempfile.TemporaryDirectory(prefix="shakerdeck-lint-") as tmp:
        staged, notes, moved, names = staging_copy(deck, Path(tmp), variables=variables, shown=shown)
        argv, env = _argv_env(engine, staged, variables)
        try:
            proc = subprocess.run(
                argv,
                cwd=staged.parent,
                env=env,
                capture_output=True,
                text=True,
                errors="replace",
                timeout=timeout,
                stdin=subprocess.DEVNULL,
            )
        except subprocess.TimeoutExpired:
            return [*notes, _finding(deck, 1, f"{engine} did not finish parsing within {timeout:g} s")]
    out = (proc.stdout or "").splitlines()
    lines = [*out, "", *(proc.stderr or "").splitlines()]
    err_idx = next((k for k, ln in enumerate(lines) if ln.lstrip().startswith("ERROR")), None)
    if err_idx is None:
        if proc.returncode != 0:
            return [*notes, _silent_failure(engine, proc.returncode, out, cmds, moved, deck)]
        return notes
    where: Command | None = None
    for ln in lines[err_idx + 1 : err_idx + 4]:
        m = re.match(r"\s*Last (?:command|input line):\s*(.*)", ln)
        if m:
            at = moved.get(" ".join(m.group(1).split()))  # a line the scratch copy rewrote
            where = Command(*at, m.group(1), ()) if at else _line_of(cmds, m.group(1))
            break
    if where is None:
        for ln in reversed([ln for ln in lines[:err_idx] if ln.strip() and split_words(ln)]):
            at = moved.get(" ".join(ln.split()))
            where = Command(*at, ln, ()) if at else _line_of(cmds, ln)
            if where is not None:
                break
    message = lammps_message(lines[err_idx])
    for scratch, outside in sorted(names.items(), key=lambda kv: -len(kv[0])):  # name what the deck names
        message = message.replace(scratch, outside)
    file, line = (where.file, where.lineno) if where else (deck, 1)
    binary = engine_binary(engine) if engine == "liggghts" else argv[0]
    limit, meant = classify(message, binary, where)
    if meant is not None:
        message += f" ({meant})"
    if limit is not None:
        return [
            *notes,
            _finding(
                file,
                line,
                f"{message} - {limit}: a limitation of the installed {engine} build "
                f"({binary}), not a mistake in the deck; the engine check stopped at this line",
                Severity.INFO,
            ),
        ]
    if not engine_given and engine == "liggghts":
        message += " (the deck was taken for LIGGGHTS from its commands; give --engine lammps if it is not)"
    return [*notes, _finding(file, line, message)]
