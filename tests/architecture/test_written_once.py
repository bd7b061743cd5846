"""Rules and laws of issue 25 written once in the package, read statically (ast) from ``shakerdeck/``: the atomic
writes and staging folders go through ``fileio``, the Python force law is the reference engine's kernels, the
transition rule along γ_n is ``sweep.transition.first_change``, and the dead code named by the issue is gone."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "shakerdeck"


def _module(path: Path) -> str:
    return ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(".__init__")


TREES = {_module(p): ast.parse(p.read_text(encoding="utf-8")) for p in PACKAGE.rglob("*.py")}


def _defined(tree: ast.AST) -> set[str]:
    return {node.name for node in ast.walk(tree) if isinstance(node, ast.FunctionDef | ast.ClassDef)}


def _calls(tree: ast.AST, owner: str, attr: str) -> int:
    """How many calls ``owner.attr(...)`` the module makes."""
    return sum(
        isinstance(n, ast.Call)
        and isinstance(n.func, ast.Attribute)
        and n.func.attr == attr
        and isinstance(n.func.value, ast.Name)
        and n.func.value.id == owner
        for n in ast.walk(tree)
    )


def _owners(name: str) -> list[str]:
    return sorted(m for m, tree in TREES.items() if name in _defined(tree))


def test_atomic_writes_and_staging_folders_go_through_fileio() -> None:
    replacing = sorted(m for m, tree in TREES.items() if _calls(tree, "os", "replace"))
    # the reference engine's dump is the one exception: a resumable `.part` that a checkpoint continues
    assert replacing == ["shakerdeck.fileio", "shakerdeck.reference.rundir"], replacing
    temporary = sorted(m for m, tree in TREES.items() if _calls(tree, "tempfile", "mkdtemp"))
    assert temporary == ["shakerdeck.fileio"], temporary


def test_the_python_force_law_is_the_reference_kernels() -> None:
    for name in (
        "normal_force",
        "shear_force",
        "sliding_velocity",
        "contact_torques",
        "pair_force",
        "shear_is_coulomb",
    ):
        assert _owners(name) == [], (name, _owners(name))
    for name in ("pair_contact", "wall_contact", "_law"):
        assert _owners(name) == ["shakerdeck.reference.contact"], (name, _owners(name))


def test_the_transition_rule_is_written_once() -> None:
    assert _owners("first_change") == ["shakerdeck.campaigns.transition"]
    for user in ("shakerdeck.campaigns.summary", "shakerdeck.reproduction.transitions"):
        imports = {(n.module, a.name) for n in ast.walk(TREES[user]) if isinstance(n, ast.ImportFrom) for a in n.names}
        assert ("shakerdeck.campaigns.transition", "first_change") in imports, user


def test_the_dead_code_of_the_issue_is_gone() -> None:
    for name in ("sweep_of", "potential_energy", "format_expected"):
        assert _owners(name) == [], (name, _owners(name))
