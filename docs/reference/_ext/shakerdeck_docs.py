"""Sphinx directives that generate the reference pages from their one source of truth, never from a copy:

``.. shakerdeck-cli::``
    one section per ``shakerdeck`` command (and per sub-command of one), from the argparse parser of
    :func:`shakerdeck.cli.build_parser`: its summary, usage, description and every option with its help,
    default and choices;
``.. shakerdeck-spec::``
    one section per spec section (``[system]``, ``[material]``, ...) of :data:`shakerdeck.specification.schema.SECTIONS`:
    a table of its fields with unit, default, allowed values and meaning, from the dataclass fields' metadata.

Section ids are ``cli-<command>`` (``cli-<command>-<sub>``) and ``spec-<section>``; text goes into docutils
nodes as it is (no reStructuredText parsing of help strings).
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx.application import Sphinx

USAGE_WIDTH = 100


def _section(ident: str, title: str, document: nodes.document) -> nodes.section:
    """A section with id and label ``ident`` (``:ref:`ident``` links to it)."""
    sec = nodes.section(ids=[ident], names=[ident])
    sec += nodes.title(text=title)
    document.note_explicit_target(sec)
    return sec


def _subparsers(parser: argparse.ArgumentParser) -> tuple[dict[str, argparse.ArgumentParser], dict[str, str]]:
    """The sub-parsers of ``parser`` by name, and their one-line help."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            return dict(action.choices), helps
    return {}, {}


def _option_text(action: argparse.Action) -> str:
    """Help of one option with its default and choices."""
    parts = [action.help or ""]
    if action.choices and not isinstance(action, argparse._SubParsersAction):
        parts.append("choices: " + ", ".join(str(c) for c in action.choices))
    if action.default not in (None, False, argparse.SUPPRESS, []) and action.nargs != 0:
        parts.append(f"default: {action.default}")
    return "; ".join(p for p in parts if p)


def _options(parser: argparse.ArgumentParser) -> nodes.definition_list:
    out = nodes.definition_list()
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)) or action.help == argparse.SUPPRESS:
            continue
        if action.option_strings:
            metavar = action.metavar or (action.dest.upper() if action.nargs != 0 else "")
            term = ", ".join(f"{o} {metavar}".strip() for o in action.option_strings)
        else:
            term = str(action.metavar or action.dest)
        item = nodes.definition_list_item()
        item += nodes.term("", "", nodes.literal(text=term))
        item += nodes.definition("", nodes.paragraph(text=_option_text(action)))
        out += item
    return out


def _command(name: str, summary: str, parser: argparse.ArgumentParser, ident: str,
             document: nodes.document) -> nodes.section:
    sec = _section(ident, name, document)
    if summary:
        sec += nodes.paragraph(text=summary)
    usage = argparse.HelpFormatter(parser.prog, width=USAGE_WIDTH)   # not the terminal's width: same page anywhere
    usage.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    block = nodes.literal_block(text=usage.format_help().strip())
    block["language"] = "text"
    sec += block
    if parser.description:
        sec += nodes.paragraph(text=" ".join(parser.description.split()))
    sec += _options(parser)
    subs, helps = _subparsers(parser)
    for sub, p in subs.items():
        sec += _command(f"{name} {sub}", helps.get(sub, ""), p, f"{ident}-{sub}", document)
    return sec


class CliReference(Directive):
    """``.. shakerdeck-cli::``: every command of the argparse table."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        from shakerdeck.cli import build_parser

        parser = build_parser()
        subs, helps = _subparsers(parser)
        doc = self.state.document
        return [_command(f"shakerdeck {name}", helps.get(name, ""), p, f"cli-{name}", doc) for name, p in subs.items()]


def _default(f: dataclasses.Field[Any]) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
    else:
        return "(required)"
    return "(3D only)" if value is None else repr(value) if isinstance(value, str) else str(value).lower() \
        if isinstance(value, bool) else str(value)


def _allowed(meta: dict[str, Any]) -> str:
    words = [*(meta.get("choices") or ())]
    if meta.get("auto"):
        words.append(meta["auto"])
    return ", ".join(repr(w) for w in words)


class SpecReference(Directive):
    """``.. shakerdeck-spec::``: a table per spec section, from the schema's field metadata."""

    has_content = False
    COLUMNS = ("field", "unit", "default", "allowed words", "meaning")

    def run(self) -> list[nodes.Node]:
        from shakerdeck.specification.schema import SECTIONS

        out: list[nodes.Node] = []
        for name, cls in SECTIONS.items():
            sec = _section(f"spec-{name}", f"[{name}]", self.state.document)
            sec += nodes.paragraph(text=(cls.__doc__ or "").strip())
            table = nodes.table()
            group = nodes.tgroup(cols=len(self.COLUMNS))
            table += group
            for width in (18, 10, 12, 14, 46):
                group += nodes.colspec(colwidth=width)
            head = nodes.thead()
            head += self._row(self.COLUMNS)
            group += head
            body = nodes.tbody()
            for f in dataclasses.fields(cls):
                meta = dict(f.metadata)
                body += self._row((f.name, meta.get("unit") or "–", _default(f), _allowed(meta), meta.get("doc", "")))
            group += body
            sec += table
            out.append(sec)
        return out

    @staticmethod
    def _row(cells: tuple[str, ...]) -> nodes.row:
        row = nodes.row()
        for text in cells:
            entry = nodes.entry()
            entry += nodes.paragraph(text=text)
            row += entry
        return row


def setup(app: Sphinx) -> dict[str, Any]:
    """Register the two directives."""
    app.add_directive("shakerdeck-cli", CliReference)
    app.add_directive("shakerdeck-spec", SpecReference)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
