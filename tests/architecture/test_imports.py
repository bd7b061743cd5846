"""The package's imports run one way: stage subpackages form a DAG, with the rules of docs/ARCHITECTURE.md.

Imports are read statically (``ast``), lazy imports inside functions included, so a circle hidden behind a
function-level import is found too.
"""

from __future__ import annotations

import ast
import graphlib
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "shakerdeck"

# which stage may import which (transitively closed by the DAG check below); top-level modules count as stages
LAYERS = ["errors", "resources", "lockfile", "model", "plugins", "spec", "deck", "rundir", "reference", "run", "lint",
          "analysis", "movie", "sweep", "validate", "reproduce", "study", "crosscheck", "regime", "commands",
          "cli", "__main__"]


def _stage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "shakerdeck"


def _module_name(path: Path) -> str:
    return ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(".__init__")


MODULES = {_module_name(p) for p in PACKAGE.rglob("*.py")}


def _within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def _imports() -> dict[str, set[tuple[str, str]]]:
    """module -> {(imported module, kind)}; kind is 'shakerdeck' or 'external'."""
    found: dict[str, set[tuple[str, str]]] = defaultdict(set)
    for path in PACKAGE.rglob("*.py"):
        module = _module_name(path)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                if node.module == "shakerdeck":
                    for alias in node.names:
                        target = "shakerdeck" if alias.name.startswith("__") else f"shakerdeck.{alias.name}"
                        found[module].add((target, "shakerdeck"))
                elif node.module.startswith("shakerdeck"):
                    for alias in node.names:  # `from pkg import submodule` imports the submodule
                        sub = f"{node.module}.{alias.name}"
                        found[module].add((sub if sub in MODULES else node.module, "shakerdeck"))
                else:
                    found[module].add((node.module, "external"))
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    kind = "shakerdeck" if alias.name.startswith("shakerdeck") else "external"
                    found[module].add((alias.name, kind))
    return found


IMPORTS = _imports()


def _stage_graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = defaultdict(set)
    for module, targets in IMPORTS.items():
        src = _stage(module)
        for target, kind in targets:
            if kind == "shakerdeck":
                dst = _stage(target)
                if dst not in (src, "shakerdeck"):
                    graph[src].add(dst)
    return graph


def test_every_stage_is_known():
    stages = {_stage(m) for m in IMPORTS} - {"shakerdeck"}
    assert stages <= set(LAYERS), f"add {sorted(stages - set(LAYERS))} to LAYERS and docs/ARCHITECTURE.md"


def test_stages_form_a_dag():
    order = list(graphlib.TopologicalSorter(_stage_graph()).static_order())  # raises CycleError on a circle
    assert order


@pytest.mark.parametrize(("src", "dst"), [(s, d) for s, ds in sorted(_stage_graph().items()) for d in sorted(ds)])
def test_imports_point_down_the_layers(src, dst):
    assert LAYERS.index(dst) < LAYERS.index(src), f"{src} must not import {dst} (see docs/ARCHITECTURE.md)"


def test_no_module_level_cycles():
    graph = {m: {t for t, k in ts if k == "shakerdeck" and t in IMPORTS} for m, ts in IMPORTS.items()}
    list(graphlib.TopologicalSorter(graph).static_order())


def test_named_rules():
    for module, targets in IMPORTS.items():
        stage = _stage(module)
        names = {t for t, _ in targets}
        if stage not in ("commands", "cli", "__main__"):
            assert not any(_within(n, "shakerdeck.commands") for n in names), f"{module} imports commands/"
        if stage == "analysis":
            assert not any(_within(n, "shakerdeck.run") for n in names), f"{module} imports run/"
        if stage == "reference":
            assert not any(_within(n, "lammps") or _within(n, "shakerdeck.run") for n in names), \
                f"{module} imports LAMMPS"


def test_the_rules_can_fail():
    """The checker sees a planted violation (so a green run means something)."""
    graph = _stage_graph()
    graph["errors"].add("cli")  # cli imports errors: a circle
    with pytest.raises(graphlib.CycleError):
        list(graphlib.TopologicalSorter(graph).static_order())
