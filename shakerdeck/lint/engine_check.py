"""The ``engine`` rule: let LAMMPS (``-skiprun``) or LIGGGHTS (every ``run`` made ``run 0``) parse a deck in a
scratch copy of its folder, and report the engine's own error on the deck line that caused it."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from shakerdeck.deck.parse import Command, read_commands, split_words
from shakerdeck.errors import UserError
from shakerdeck.lint.finding import Finding
from shakerdeck.lint.rules import RULES


def staging_copy(deck: Path, dest: Path, max_bytes: int = 200_000_000) -> Path:
    """Copy what the deck reads into ``dest`` for a dry parse: the deck, every existing file a command names
    by a relative path, and the deck folder's sub-folders (empty, for output paths)."""
    src = deck.parent
    dest.mkdir(parents=True, exist_ok=True)
    for sub in src.iterdir():
        if sub.is_dir() and not sub.name.startswith("."):
            (dest / sub.name).mkdir(exist_ok=True)
    shutil.copy2(deck, dest / deck.name)
    for cmd in read_commands(deck):
        for w in cmd.words[1:]:
            p = Path(w)
            if p.is_absolute() or ".." in p.parts or "*" in w:
                continue
            f = src / p
            if f.is_file() and f.stat().st_size <= max_bytes and f.resolve() != deck:
                (dest / p).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(f, dest / p)
    return dest / deck.name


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


def _argv_env(engine: str, staged: Path) -> tuple[list[str], dict[str, str]]:
    """Command line and environment of a dry parse of ``staged`` (rewritten in place for LIGGGHTS)."""
    if engine == "liggghts":
        exe = shutil.which("liggghts")
        if exe is None:
            raise UserError("--engine-check of a LIGGGHTS deck needs the liggghts binary (`apt-get install liggghts`)")
        lines = [re.sub(r"^(\s*run\s+)\S+", r"\g<1>0", ln) for ln in staged.read_text().splitlines()]
        staged.write_text("\n".join(lines) + "\n")
        return [exe, "-echo", "screen", "-log", "none", "-in", staged.name], dict(os.environ)
    from shakerdeck.plugins.lammps_runtime import lmp_argv, lmp_env

    return [*lmp_argv(1), "-skiprun", "-nocite", "-echo", "screen", "-log", "none", "-in", staged.name], lmp_env()


def _finding(file: Path, line: int, message: str) -> Finding:
    rule = RULES["engine"]
    return Finding(file, line, rule.name, rule.severity, message)


def engine_parse(deck: str | Path, *, engine: str = "lammps", timeout: float = 120.0) -> list[Finding]:
    """The engine's own complaint about ``deck`` as ``engine`` findings (``[]`` if it parses).

    Runs in a temporary copy of the deck's folder, so nothing there is overwritten; ``timeout`` in seconds.
    """
    from shakerdeck.run.outcome import lammps_message

    deck = Path(deck).resolve()
    cmds = read_commands(deck)
    with tempfile.TemporaryDirectory(prefix="shakerdeck-lint-") as tmp:
        staged = staging_copy(deck, Path(tmp) / "deck")
        argv, env = _argv_env(engine, staged)
        try:
            proc = subprocess.run(argv, cwd=staged.parent, env=env, capture_output=True, text=True,
                                  errors="replace", timeout=timeout, stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            return [_finding(deck, 1, f"{engine} did not finish parsing within {timeout:g} s")]
    lines = ((proc.stdout or "") + "\n" + (proc.stderr or "")).splitlines()
    err_idx = next((k for k, ln in enumerate(lines) if ln.lstrip().startswith("ERROR")), None)
    if err_idx is None:
        if proc.returncode != 0:
            tail = next((ln for ln in reversed(lines) if ln.strip()), f"exit status {proc.returncode}")
            return [_finding(deck, 1, f"{engine} failed: {tail.strip()}")]
        return []
    where: Command | None = None
    for ln in lines[err_idx + 1:err_idx + 4]:
        m = re.match(r"\s*Last (?:command|input line):\s*(.*)", ln)
        if m:
            where = _line_of(cmds, m.group(1))
            break
    if where is None:
        for ln in reversed([ln for ln in lines[:err_idx] if ln.strip() and split_words(ln)]):
            where = _line_of(cmds, ln)
            if where is not None:
                break
    message = lammps_message(lines[err_idx])
    return [_finding(where.file if where else deck, where.lineno if where else 1, message)]
