"""Deck checks from Python: :func:`lint`."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

from shakerdeck.api._state import api_call
from shakerdeck.api.spec import PathLike
from shakerdeck.deckcheck.finding import Finding


@api_call
def lint(
    target: PathLike,
    *,
    engine: str | None = None,
    engine_check: bool = False,
    select: Iterable[str] | None = None,
    ignore: Iterable[str] | None = None,
    variables: Mapping[str, str] | None = None,
) -> list[Finding]:
    """Every finding of a LAMMPS/LIGGGHTS deck (ours or hand-written) or of a run folder's deck.

    Parameters
    ----------
    target : str or path
        An input deck, or a run folder (its deck, checked with its manifest).
    engine : {"lammps", "liggghts"}, optional
        The deck's dialect (default: from the manifest, the file name and the commands).
    engine_check : bool
        Also let LAMMPS parse the deck (``-skiprun``) in a scratch copy.
    select, ignore : iterable of str, optional
        Rule names to run (default all) and to skip (``docs/LINT_RULES.md`` lists them); a text is split at
        commas.
    variables : mapping, optional
        Index-style variables ``{NAME: VALUE}``, as ``lmp -var NAME VALUE`` defines them.

    Returns
    -------
    list of Finding
        ``file``, ``line``, ``rule``, ``severity`` (error, warning, info), ``message``; ``str(finding)`` is
        the CLI's line. Lines with ``# shakerdeck: ignore[RULE]`` are honoured.

    Raises
    ------
    UserError
        A missing deck, an unknown rule or engine.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import shakerdeck as sd
    >>> run = sd.generate(sd.examples_dir() / "tiny.toml", pathlib.Path(tempfile.mkdtemp()) / "run")
    >>> sd.lint(run)                                  # our own deck: nothing to report
    []
    >>> sd.lint(run, select="no-such-rule")
    Traceback (most recent call last):
    ...
    shakerdeck.errors.UserError: select: unknown rule 'no-such-rule'; ...
    """
    from shakerdeck.deckcheck.runner import lint as lint_target

    select = select.split(",") if isinstance(select, str) else select
    ignore = ignore.split(",") if isinstance(ignore, str) else ignore
    return lint_target(
        Path(target), engine=engine, engine_check=engine_check, select=select, ignore=ignore, variables=variables
    )
