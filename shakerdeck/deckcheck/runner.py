"""Lint a deck or run directory: gather the facts, run the selected rules, drop what inline comments silence.

A deck line silences findings on itself with ``# shakerdeck: ignore[rule]`` or ``# shakerdeck: ignore[r1,r2]``
(on any physical line of a ``&``-continued command).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from shakerdeck.deck.parse import Command, read_commands, strip_comment
from shakerdeck.deckcheck.engine_check import engine_parse
from shakerdeck.deckcheck.facts import DeckFacts, engine_reason, flat_commands, gather
from shakerdeck.deckcheck.finding import Finding, Severity
from shakerdeck.deckcheck.rules import RULES
from shakerdeck.errors import UserError
from shakerdeck.rundir.manifest import Manifest

IGNORE_COMMENT = re.compile(r"shakerdeck:\s*ignore\[([^\]]*)\]")
LIST_HINT = "`shakerdeck lint --list-rules` lists them"


def resolve_target(target: str | Path) -> tuple[Path, Manifest]:
    """The deck of ``target`` (a deck file or a run directory) and the run directory's manifest (empty if none,
    or if the manifest beside a deck file names another deck)."""
    target = Path(target)
    if target.is_dir():
        manifest = Manifest.read(target)
        name = manifest.deck_file
        for cand in ([name] if name else []) + ["in.lammps", "in.liggghts"]:
            if cand and (target / cand).is_file():
                return target / cand, manifest
        raise UserError(f"{target} holds no deck (in.lammps or in.liggghts); give a deck file or a run directory")
    if target.exists() and not target.is_file():
        raise UserError(
            f"{target} is not a regular file (a device, FIFO or socket); give a LAMMPS deck or a run directory"
        )
    if not target.is_file():
        raise UserError(f"{target} does not exist; give a LAMMPS deck or a run directory")
    try:
        beside = Manifest.read(target.parent)
    except UserError:  # an unreadable manifest beside a deck file: lint the deck alone
        beside = Manifest(present=False)
    return target, beside if beside.deck_file == target.name else Manifest(present=False)


def selected_rules(select: Iterable[str] | None = None, ignore: Iterable[str] | None = None) -> set[str]:
    """Names of the rules to run: ``select`` (default all) minus ``ignore``.

    Raises
    ------
    UserError
        For a name that is no rule.
    """
    chosen = set(RULES) if select is None else set(_known(select, "--select"))
    return chosen - set(_known(ignore or (), "--ignore"))


def _known(names: Iterable[str], where: str) -> list[str]:
    out = [n.strip() for n in names if n.strip()]
    for n in out:
        if n not in RULES:
            raise UserError(f"{where}: unknown rule {n!r}; {LIST_HINT}")
    return out


def inline_ignores(cmds: list[Command]) -> dict[tuple[Path, int], set[str]]:
    """Rules silenced per (file, first line of a command) by ``# shakerdeck: ignore[...]`` comments.

    Raises
    ------
    UserError
        For a comment naming an unknown rule.
    """
    starts: dict[Path, list[int]] = {}
    for c in cmds:
        starts.setdefault(c.file, []).append(c.lineno)
    out: dict[tuple[Path, int], set[str]] = {}
    for file, lines in starts.items():
        try:
            text = file.read_text(errors="replace").splitlines()
        except OSError:
            continue
        begin = sorted(set(lines))
        for k, first in enumerate(begin):
            last = begin[k + 1] - 1 if k + 1 < len(begin) else len(text)
            for n in range(first, last + 1):
                raw = text[n - 1] if n <= len(text) else ""
                for m in IGNORE_COMMENT.finditer(raw[len(strip_comment(raw)) :]):
                    names = _known(m.group(1).split(","), f"{file}:{n}: `# shakerdeck: ignore[...]`")
                    out.setdefault((file, first), set()).update(names)
    return out


def run_rules(facts: DeckFacts, names: set[str]) -> list[Finding]:
    """Findings of the rules ``names`` on ``facts``, in rule-table order."""
    out: list[Finding] = []
    for rule in RULES.values():
        if rule.check is None or rule.name not in names:
            continue
        for hit in rule.check(facts):
            stmt, message = hit[0], hit[1]
            severity = hit[2] if len(hit) > 2 else rule.severity
            file, line = (stmt.cmd.file, stmt.cmd.lineno) if stmt else (facts.deck, 1)
            out.append(Finding(file, line, rule.name, severity, message))
    return out


def _kept(findings: list[Finding], cmds: list[Command], names: set[str]) -> list[Finding]:
    """Findings of selected rules not silenced inline, ordered by file (as the deck includes them) and line."""
    silenced = {(file.resolve(), line): rules for (file, line), rules in inline_ignores(cmds).items()}
    rank: dict[Path, int] = {}
    for c in cmds:
        rank.setdefault(c.file.resolve(), len(rank))
    kept = [f for f in findings if f.rule in names and f.rule not in silenced.get((f.file.resolve(), f.line), ())]
    return sorted(kept, key=lambda f: (rank.get(f.file.resolve(), 0), f.line))


def lint_deck(
    deck: str | Path,
    *,
    engine: str | None = None,
    manifest: Mapping[str, Any] | None = None,
    env: Mapping[str, str] | None = None,
    select: Iterable[str] | None = None,
    ignore: Iterable[str] | None = None,
    engine_check: bool = False,
    timeout: float = 120.0,
    variables: Mapping[str, str] | None = None,
) -> list[Finding]:
    """Every finding of ``deck``.

    Parameters
    ----------
    deck
        LAMMPS or LIGGGHTS input file.
    engine
        ``lammps`` or ``liggghts``; guessed from the manifest, the file name and the commands if not given.
    manifest
        The run directory's manifest (names our dump and its columns).
    env
        Environment consulted for ``LAMMPS_PLUGIN_PATH`` (default ``os.environ``).
    select, ignore
        Rule names to run (default all) and to skip.
    engine_check, timeout
        Also let the engine parse the deck (rule ``engine``), for at most ``timeout`` seconds.
    variables
        ``-var NAME VALUE`` pairs, as given to the engine on its command line.
    """
    if engine not in (None, "lammps", "liggghts"):
        raise UserError(f"--engine must be lammps or liggghts (got {engine!r})")
    names = selected_rules(select, ignore)
    deck = Path(deck)
    facts = gather(
        deck,
        engine=engine,
        manifest=manifest,
        env=env,
        cmds=read_commands(deck, follow_includes=False),
        variables=variables,
    )
    findings = run_rules(facts, names)
    if engine_check and "engine" in names:
        findings += engine_parse(
            deck,
            engine=facts.engine,
            timeout=timeout,
            variables=None if variables is None else dict(variables),
            commands=facts.commands,
            engine_given=engine is not None or manifest_engine(manifest) is not None,
        )
    return _kept(findings, facts.commands, names)


def manifest_engine(manifest: Mapping[str, Any] | None) -> str | None:
    """The engine a run directory's manifest names, else ``None``."""
    value = (manifest or {}).get("engine")
    return str(value) if value in ("lammps", "liggghts") else None


def lint(
    target: str | Path,
    *,
    engine: str | None = None,
    engine_check: bool = False,
    env: Mapping[str, str] | None = None,
    timeout: float = 120.0,
    select: Iterable[str] | None = None,
    ignore: Iterable[str] | None = None,
    variables: Mapping[str, str] | None = None,
) -> list[Finding]:
    """Lint a deck file or run directory (its deck, with its manifest); arguments as :func:`lint_deck`."""
    deck, manifest = resolve_target(target)
    return lint_deck(
        deck,
        engine=engine,
        manifest=manifest,
        env=env,
        select=select,
        ignore=ignore,
        engine_check=engine_check,
        timeout=timeout,
        variables=variables,
    )


def engine_explained(target: str | Path, engine: str | None = None) -> tuple[str, str]:
    """``(engine, why)`` for ``target``: ``--engine`` if given, else as :func:`shakerdeck.deckcheck.facts.gather`
    guesses it."""
    if engine is not None:
        return engine, "chosen with --engine"
    deck, manifest = resolve_target(target)
    return engine_reason(deck, flat_commands(deck, read_commands(deck, follow_includes=False)), manifest)


def fails(findings: Iterable[Finding], *, strict: bool = False) -> bool:
    """Whether ``findings`` make lint fail: any error, or with ``strict`` any warning too."""
    bad = {Severity.ERROR, Severity.WARNING} if strict else {Severity.ERROR}
    return any(f.severity in bad for f in findings)
