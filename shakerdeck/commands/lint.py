"""``shakerdeck lint DECK|RUNDIR [--engine lammps|liggghts] [--engine-check] [-var NAME VALUE]...
[--select/--ignore RULE,...] [--strict] [--format text|json]`` and ``shakerdeck lint --list-rules``."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from shakerdeck.api import lint
from shakerdeck.deckcheck import fails
from shakerdeck.deckcheck.engine_check import engine_choice
from shakerdeck.deckcheck.finding import Finding, Severity
from shakerdeck.deckcheck.ruledoc import rules_json, rules_text
from shakerdeck.deckcheck.runner import engine_explained
from shakerdeck.errors import UserError, escape_controls


def _names(text: str) -> list[str]:
    return [n for n in text.split(",") if n.strip()]


def register(subparsers: Any) -> None:
    """Add the ``lint`` sub-command."""
    p = subparsers.add_parser(
        "lint",
        help="static checks of a LAMMPS/LIGGGHTS deck or run directory",
        description="Report every finding of a deck at once (file:line: severity: message [rule]); exit 1 if "
        "an error is found (with --strict also for a warning). Silence a rule on one deck line with "
        "`# shakerdeck: ignore[RULE]`.",
    )
    p.add_argument("target", metavar="DECK|RUNDIR", nargs="?", help="an input deck or a run directory")
    p.add_argument(
        "--engine",
        choices=("lammps", "liggghts"),
        default=None,
        help="deck dialect (default: from the manifest, the file name and the commands)",
    )
    p.add_argument(
        "--engine-check",
        action="store_true",
        help="also let the engine parse the deck in a throw-away scratch copy: LAMMPS with -skiprun "
        "(every command but run/minimize executes), LIGGGHTS with every run made run 0. The copy "
        "never runs code or writes outside it: shell, python, plugin load (but shakerdeck's), and "
        "if/run-every carrying them are commented out; absolute, ~ and .. paths become files in "
        "the scratch folder; a command whose variables could expand to a path or a command is "
        "commented out (run becomes run 0). Each change is an info finding",
    )
    p.add_argument(
        "-var",
        "--var",
        nargs=2,
        action="append",
        default=None,
        metavar=("NAME", "VALUE"),
        help="define an index-style variable, as `lmp -var NAME VALUE` does (repeatable)",
    )
    p.add_argument("--select", type=_names, default=None, metavar="RULE,...", help="run only these rules")
    p.add_argument("--ignore", type=_names, default=None, metavar="RULE,...", help="skip these rules")
    p.add_argument("--strict", action="store_true", help="warnings fail too (exit 1)")
    p.add_argument(
        "--format",
        choices=("text", "json"),
        default="text",
        help="text (default) or json: a list of {file, line, rule, severity, message}",
    )
    p.add_argument("--list-rules", action="store_true", help="print the rules with their severities and exit")
    p.set_defaults(func=run)


def _summary(findings: list[Finding], target: str) -> str:
    counts = [(sum(f.severity == sev for f in findings), str(sev)) for sev in Severity]
    parts = [f"{n} {name}{'s' if n != 1 and name != 'info' else ''}" for n, name in counts if n]
    return f"{', '.join(parts)} in {target}"


def run(args: argparse.Namespace) -> int:
    """Print the findings (or the rules); 1 if an error (``--strict``: or a warning) was found, else 0."""
    if args.list_rules:
        print(json.dumps(rules_json(), indent=2) if args.format == "json" else rules_text().rstrip("\n"))
        return 0
    if args.target is None:
        raise UserError("lint needs a DECK or RUNDIR (or --list-rules)")
    variables = dict(args.var or [])
    if args.engine_check:
        engine, why = engine_explained(args.target, args.engine)
        print(engine_choice(engine, why), file=sys.stderr)
    findings = lint(
        args.target,
        engine=args.engine,
        engine_check=args.engine_check,
        select=args.select,
        ignore=args.ignore,
        variables=variables,
    )
    if args.format == "json":
        print(json.dumps([f.as_json() for f in findings], indent=2))
    else:
        for f in findings:
            print(f)
        print(escape_controls(_summary(findings, args.target) if findings else f"{args.target}: no problems found"))
    return 1 if fails(findings, strict=args.strict) else 0
