"""The Sphinx reference (``docs/reference``, issue 27) builds with warnings as errors, and its command-line and spec
pages are generated from their sources of truth: every command of the argparse table (and every option of it)
and every spec section (and every field of it) has its section; the model page is there."""

from __future__ import annotations

import argparse
import dataclasses
import html
import re
import subprocess
import sys
from pathlib import Path

import pytest

from shakerdeck.cli import build_parser
from shakerdeck.specification.schema import SECTIONS

pytestmark = pytest.mark.integration

DOCS = Path(__file__).resolve().parents[2] / "docs" / "reference"


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("html")
    doctrees = tmp_path_factory.mktemp("doctrees")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-W",
            "--keep-going",
            "-q",
            "-b",
            "html",
            "-d",
            str(doctrees),
            str(DOCS),
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    return out


def _commands(parser: argparse.ArgumentParser, ident: str) -> list[tuple[str, argparse.ArgumentParser]]:
    """``(section id, parser)`` of every command and sub-command below ``parser``."""
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out += [(f"{ident}-{name}", sub), *_commands(sub, f"{ident}-{name}")]
    return out


def _sections(page: str) -> dict[str, str]:
    """The text of each ``<section id=...>`` of a built page (up to the next section), tags stripped."""
    parts = re.split(r'<section id="([\w-]+)">', page)
    return {
        ident: html.unescape(re.sub(r"<[^>]+>", " ", body))
        for ident, body in zip(parts[1::2], parts[2::2], strict=True)
    }


def test_every_command_and_option_has_its_place_on_the_cli_page(site: Path) -> None:
    sections = _sections((site / "cli.html").read_text())
    commands = _commands(build_parser(), "cli")
    assert len(commands) >= 16
    for ident, parser in commands:
        assert ident in sections, ident
        text = " ".join(sections[ident].split())
        for action in parser._actions:
            if action.help != argparse.SUPPRESS and not isinstance(action, argparse._SubParsersAction):
                for option in action.option_strings:
                    if option not in ("-h", "--help"):
                        assert f"{option} " in text or f"{option}," in text, (ident, option)
        assert " ".join(parser.format_usage().split()) in text, ident


def test_every_spec_section_and_field_has_its_place_on_the_spec_page(site: Path) -> None:
    sections = _sections((site / "spec.html").read_text())
    for name, cls in SECTIONS.items():
        text = " ".join(sections[f"spec-{name}"].split())
        assert f"[{name}]" in text
        for f in dataclasses.fields(cls):
            assert f" {f.name} " in text, (name, f.name)
            if f.metadata.get("unit"):
                assert f"{f.name} {f.metadata['unit']} " in text, (name, f.name)


def test_the_manual_plugin_and_results_pages_hold_what_the_readme_held(site: Path) -> None:
    def text(page: str) -> str:
        return " ".join(html.unescape(re.sub(r"<[^>]+>", " ", (site / page).read_text())).split())

    guide, plugin, results = text("guide.html"), text("plugin.html"), text("results.html")
    for needle in ("shakerdeck generate examples/paper.toml", "shakerdeck submit", "3D slab"):
        assert needle in guide, needle
    assert "pair_coeff I J Y nu B gamma_s mu" in plugin and "fix shaker/integrate" in plugin
    for doc in ("FINDINGS", "CROSSCHECK", "REGIMES", "VARIANCE"):  # each included as its first heading
        first = (DOCS.parent / f"{doc}.md").read_text().splitlines()[0].lstrip("# ").strip()
        assert " ".join(first.split()) in results, doc
    assert list((site / "_images").glob("*.png"))  # their figures come along


def test_the_model_page_and_the_index_links(site: Path) -> None:
    model = " ".join(html.unescape(re.sub(r"<[^>]+>", " ", (site / "model.html").read_text())).split())
    for needle in ("Normal force (eq. 1)", "Haff & Werner", "gran/hertz/viscoelastic", "Coefficient of restitution"):
        assert needle in model, needle
    index = (site / "index.html").read_text()
    for page in ("guide.html", "cli.html", "spec.html", "model.html", "plugin.html", "results.html", "api.html"):
        assert f'href="{page}"' in index, page
    assert 'href="cli.html#cli-plugin"' in (site / "model.html").read_text()  # :ref: to a generated section
