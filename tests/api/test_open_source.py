"""The open-source basics (issue 27): the licence pyproject names, a citation of the software and of the paper it
reproduces, a changelog."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_the_license_file_is_the_gpl_2_that_pyproject_names():
    assert tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["license"] == "GPL-2.0-only"
    text = (REPO / "LICENSE").read_text()
    assert text.lstrip().startswith("GNU GENERAL PUBLIC LICENSE") and "Version 2, June 1991" in text
    assert "TERMS AND CONDITIONS FOR COPYING, DISTRIBUTION AND MODIFICATION" in text and "NO WARRANTY" in text


def test_the_citation_names_the_software_and_the_paper():
    text = (REPO / "CITATION.cff").read_text()
    assert re.search(r"^cff-version: 1\.2\.0$", text, re.MULTILINE)
    assert re.search(r"^type: software$", text, re.MULTILINE)
    version = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
    assert re.search(rf"^version: {re.escape(version)}$", text, re.MULTILINE)
    assert re.search(r"^license: GPL-2\.0-only$", text, re.MULTILINE)
    paper = text.split("preferred-citation:", 1)[1]
    assert 'title: "Convection in horizontally shaken granular material"' in paper
    assert 'family-names: "Salueña"' in paper and 'family-names: "Pöschel"' in paper


def test_the_changelog_has_an_unreleased_section():
    text = (REPO / "CHANGELOG.md").read_text()
    assert text.startswith("# Changelog") and "\n## Unreleased\n" in text
