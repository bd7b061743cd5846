"""Report paths: relative to the report's folder, whatever the text around them."""

from __future__ import annotations

from shakerdeck.campaigns.paths import relative_text, shown


def test_relative_text_rewrites_the_folder_and_what_lies_below_it(tmp_path):
    base = tmp_path / "repro"
    text = (
        f"see {base}/fig2/p0000, {base}/seeds/analysis/seed-1/transitions.json; -o {base} --report-only; "
        f"({base}) and {base}2/p0000 and {tmp_path}/other"
    )
    out = relative_text(text, base)
    assert out == (
        f"see fig2/p0000, seeds/analysis/seed-1/transitions.json; -o . --report-only; (.) and "
        f"{base}2/p0000 and {tmp_path}/other"
    )
    nested = relative_text({"sources": [f"{base}/fig3/p0001", 3], "x": (f"{base}",)}, base)
    assert nested == {"sources": ["fig3/p0001", 3], "x": (".",)}


def test_shown_is_relative_inside_and_outside(tmp_path):
    base = tmp_path / "a" / "repro"
    assert shown(base / "fig2" / "p0000", base) == "fig2/p0000"
    assert shown(base, base) == "."
    assert shown(tmp_path / "spec.toml", base) == "../../spec.toml"
