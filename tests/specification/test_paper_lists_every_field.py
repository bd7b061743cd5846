"""``examples/paper.toml`` lists every field of the spec schema (issue 27): each field is a key of its section,
or — the 3D-only fields, which a 2D spec refuses — a commented ``# name = value`` line inside that section."""

from __future__ import annotations

import dataclasses
import re
import tomllib
from pathlib import Path

from shakerdeck.specification.schema import load_spec

PAPER = Path(__file__).resolve().parents[2] / "examples" / "paper.toml"


def _sections(text: str) -> dict[str, str]:
    """The text of each ``[section]`` of a TOML file."""
    parts = re.split(r"^\[(\w+)\]\s*$", text, flags=re.MULTILINE)
    return {parts[i]: parts[i + 1] for i in range(1, len(parts) - 1, 2)}


def test_every_schema_field_is_in_the_paper_spec():
    text = PAPER.read_text()
    data, sections, spec = tomllib.loads(text), _sections(text), load_spec(PAPER)
    missing = []
    for section in ("system", "material", "walls", "drive", "run"):
        for f in dataclasses.fields(getattr(spec, section)):
            if f.name in data.get(section, {}):
                continue
            commented = re.search(rf"^# {f.name} = ", sections.get(section, ""), flags=re.MULTILINE)
            if not (commented and "3D only" in str(f.metadata.get("help", f.metadata))):
                missing.append(f"{section}.{f.name}")
    assert not missing, f"examples/paper.toml lacks {missing}"
