"""`shakerdeck lint` on the command line: exit codes by severity, --strict, --select/--ignore, inline ignores,
--format json, --list-rules, and docs/LINT_RULES.md rendered from the rule table."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers.lint_decks import GOOD_LAMMPS, line_of, make_deckdir, planted, write_deck

from shakerdeck.cli import main
from shakerdeck.deckcheck import RULES, Finding, Severity, fails, lint, lint_deck
from shakerdeck.deckcheck.ruledoc import rules_markdown
from shakerdeck.errors import UserError

DOCS = Path(__file__).resolve().parents[2] / "docs" / "LINT_RULES.md"
NO_COMM = ("comm_modify     vel yes\n", "")  # error: comm-vel
NO_E2D = ("fix             e2d all enforce2d\n", "")  # warning: enforce2d
DUMP_ATOM = ("custom 100 dumps/dump.avg.txt id type x y z vx vy vz radius", "atom 100 dumps/dump.atom")  # info


@pytest.fixture
def deckdir(tmp_path: Path) -> Path:
    return make_deckdir(tmp_path)


def deck_with(deckdir: Path, *edits: tuple[str, str]) -> Path:
    text = GOOD_LAMMPS
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    return write_deck(deckdir, text)


def lint_cli(*argv: str, monkeypatch: pytest.MonkeyPatch) -> int:
    monkeypatch.delenv("LAMMPS_PLUGIN_PATH", raising=False)
    return main(["lint", *argv])


def test_exit_status_follows_severity(
    deckdir: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    path = str(deckdir / "in.lammps")
    deck_with(deckdir)
    assert lint_cli(path, monkeypatch=monkeypatch) == 0
    assert "no problems found" in capsys.readouterr().out
    deck_with(deckdir, DUMP_ATOM)  # info never fails
    assert lint_cli(path, monkeypatch=monkeypatch) == 0
    assert lint_cli(path, "--strict", monkeypatch=monkeypatch) == 0
    deck_with(deckdir, NO_E2D)  # a warning fails only with --strict
    assert lint_cli(path, monkeypatch=monkeypatch) == 0
    assert lint_cli(path, "--strict", monkeypatch=monkeypatch) == 1
    deck_with(deckdir, NO_COMM)  # an error always fails
    assert lint_cli(path, monkeypatch=monkeypatch) == 1
    capsys.readouterr()
    deck_with(deckdir, NO_COMM, NO_E2D, DUMP_ATOM)
    assert lint_cli(path, monkeypatch=monkeypatch) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[-1] == f"1 error, 1 warning, 1 info in {path}"
    text = (deckdir / "in.lammps").read_text()
    assert f"{path}:{line_of(text, 'pair_style')}: error: " in out[1] and out[1].endswith("[comm-vel]")


def test_fails() -> None:
    path = Path("in.lammps")

    def one(sev: Severity) -> list[Finding]:
        return [Finding(path, 1, "x", sev, "m")]

    assert [fails(one(s)) for s in Severity] == [True, False, False]
    assert [fails(one(s), strict=True) for s in Severity] == [True, True, False]
    assert not fails([], strict=True)


def test_select_and_ignore(deckdir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = deck_with(deckdir, NO_COMM, NO_E2D, DUMP_ATOM)
    rules = lambda **kw: [p.rule for p in lint_deck(path, env={}, **kw)]  # noqa: E731
    assert sorted(rules()) == ["comm-vel", "dump-atom", "enforce2d"]
    assert rules(select=["comm-vel"]) == ["comm-vel"]
    assert sorted(rules(ignore=["comm-vel"])) == ["dump-atom", "enforce2d"]
    assert rules(select=["comm-vel", "enforce2d"], ignore=["enforce2d"]) == ["comm-vel"]
    assert lint_cli(str(path), "--ignore", "comm-vel", monkeypatch=monkeypatch) == 0
    assert lint_cli(str(path), "--select", "enforce2d,dump-atom", "--strict", monkeypatch=monkeypatch) == 1
    assert lint_cli(str(path), "--select", "dump-atom", "--strict", monkeypatch=monkeypatch) == 0


def test_unknown_rule_name_is_a_one_line_error(
    deckdir: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    path = deck_with(deckdir)
    with pytest.raises(UserError, match="unknown rule 'comm_vel'"):
        lint_deck(path, env={}, ignore=["comm_vel"])
    assert lint_cli(str(path), "--select", "comm-vel,nope", monkeypatch=monkeypatch) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--select: unknown rule 'nope'" in err[0] and "--list-rules" in err[0]


def test_inline_ignore(deckdir: Path) -> None:
    problems, text = planted(deckdir, "comm_modify     vel yes\n", "")
    assert [p.rule for p in problems] == ["comm-vel"]
    pair = "pair_style      gran/hertz/viscoelastic wall walls"
    # on the finding's line: silenced; naming another rule, or on another line: not
    assert planted(deckdir, pair, pair + "  # shakerdeck: ignore[comm-vel]", base=text)[0] == []
    assert planted(deckdir, pair, pair + "  # shakerdeck: ignore[skin, comm-vel]", base=text)[0] == []
    assert [p.rule for p in planted(deckdir, pair, pair + " # shakerdeck: ignore[skin]", base=text)[0]] == ["comm-vel"]
    assert [
        p.rule
        for p in planted(
            deckdir, "neighbor        0.3 bin", "neighbor        0.3 bin # shakerdeck: ignore[comm-vel]", base=text
        )[0]
    ] == ["comm-vel"]
    # a continued command: a comment on its last physical line counts for the command (reported on its first)
    lattice = GOOD_LAMMPS.replace("timestep ", "lattice         sq 1.0\ntimestep ", 1)
    continued = "&\n                INF INF"
    problems, text = planted(deckdir, "INF INF &\n                units box", continued, base=lattice)
    assert [(p.rule, p.line) for p in problems] == [("units-box", line_of(text, "region"))]
    problems, _ = planted(
        deckdir, "INF INF &\n                units box", continued + "  # shakerdeck: ignore[units-box]", base=lattice
    )
    assert problems == []


def test_inline_ignore_of_unknown_rule_names_file_and_line(deckdir: Path) -> None:
    with pytest.raises(UserError, match=r"in.lammps:3: .*unknown rule 'comm_vel'"):
        planted(deckdir, "units           cgs", "units           cgs # shakerdeck: ignore[comm_vel]")


def test_json_output(deckdir: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    path = deck_with(deckdir, NO_COMM, NO_E2D, DUMP_ATOM)
    assert lint_cli(str(path), "--format", "json", monkeypatch=monkeypatch) == 1
    got = json.loads(capsys.readouterr().out)
    expect = [
        {"file": str(p.file), "line": p.line, "rule": p.rule, "severity": str(p.severity), "message": p.message}
        for p in lint_deck(path, env={})
    ]
    assert got == expect and len(got) == 3
    assert {o["severity"] for o in got} == {"error", "warning", "info"}
    deck_with(deckdir)
    assert lint_cli(str(path), "--format", "json", monkeypatch=monkeypatch) == 0
    assert json.loads(capsys.readouterr().out) == []


def test_list_rules(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    assert lint_cli("--list-rules", monkeypatch=monkeypatch) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[:2] for ln in lines] == [[r.name, str(r.severity)] for r in RULES.values()]
    assert lint_cli("--list-rules", "--format", "json", monkeypatch=monkeypatch) == 0
    assert [o["name"] for o in json.loads(capsys.readouterr().out)] == list(RULES)
    assert lint_cli(monkeypatch=monkeypatch) == 2  # no target and no --list-rules


def test_docs_page_is_rendered_from_the_table() -> None:
    text = rules_markdown()
    assert all(f"| `{name}` | {rule.severity} |" in text for name, rule in RULES.items())
    assert DOCS.read_text() == text, "regenerate: python -m shakerdeck.deckcheck.ruledoc > docs/LINT_RULES.md"


def test_run_directory_target_and_bad_target(deckdir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    write_deck(deckdir, GOOD_LAMMPS)
    assert lint(deckdir, env={}) == []
    manifest = {"files": {"deck": "in.lammps"}, "dump": {"file": "dumps/other.txt"}}
    (deckdir / "manifest.json").write_text(json.dumps(manifest))
    # the run directory's manifest names a dump the deck does not write
    assert [(p.rule, p.line) for p in lint(deckdir, env={})] == [("dump-columns", 1)]
    assert [p.rule for p in lint(deckdir / "in.lammps", env={})] == ["dump-columns"]
    assert lint_cli(str(tmp_path / "nope"), monkeypatch=monkeypatch) == 2
