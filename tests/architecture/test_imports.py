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
LAYERS = [
    "errors",
    "resources",
    "fileio",
    "lockfile",
    "model",
    "plugins",
    "specification",
    "deck",
    "rundir",
    "reference",
    "run",
    "deckcheck",
    "analysis",
    "animation",
    "campaigns",
    "validation",
    "studies",
    "comparison",
    "regime",
    "reproduction",
    "api",
    "commands",
    "cli",
    "__main__",
]
ROOT = "shakerdeck"  # the package itself: __version__ for every stage, and the API's names, imported lazily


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
        if module == ROOT:
            continue  # its imports are the named rule test_the_package_reexports_only_the_api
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
    graph = {m: {t for t, k in ts if k == "shakerdeck" and t in IMPORTS} for m, ts in IMPORTS.items() if m != ROOT}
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
            assert not any(_within(n, "lammps") or _within(n, "shakerdeck.run") for n in names), (
                f"{module} imports LAMMPS"
            )


def _runtime_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    """Import statements run when the module is imported: none under ``if TYPE_CHECKING:`` or in a def/class."""
    lazy = (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)
    found = []
    for node in tree.body:
        if isinstance(node, lazy) or (
            isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"
        ):
            continue
        found += [n for n in ast.walk(node) if isinstance(n, ast.Import | ast.ImportFrom)]
    return found


def test_the_package_reexports_only_the_api():
    """``shakerdeck/__init__.py`` names only ``shakerdeck.api`` (for type checkers, and lazily at first use), so
    ``import shakerdeck`` loads no stage and every stage may take ``__version__`` from it."""
    assert {t for t, k in IMPORTS[ROOT] if k == "shakerdeck"} <= {"shakerdeck.api"}
    tree = ast.parse((PACKAGE / "__init__.py").read_text(encoding="utf-8"))
    at_import = [n.module if isinstance(n, ast.ImportFrom) else n.names[0].name for n in _runtime_imports(tree)]
    assert not [m for m in at_import if m and m.startswith("shakerdeck")], at_import


def test_the_api_is_above_the_stages():
    """The API wraps the stages and the commands call it: it sits right below ``commands``."""
    assert LAYERS.index("api") == LAYERS.index("commands") - 1
    assert all(LAYERS.index(stage) < LAYERS.index("api") for stage in _stage_graph()["api"])


def test_the_rules_can_fail():
    """The checker sees a planted violation (so a green run means something)."""
    graph = _stage_graph()
    graph["errors"].add("cli")  # cli imports errors: a circle
    with pytest.raises(graphlib.CycleError):
        list(graphlib.TopologicalSorter(graph).static_order())


# commands that are thin callers of the API, and the stage functions the API wraps for them (one code path)
THIN_COMMANDS = {
    "shakerdeck.commands.generate": {"shakerdeck.deck.render.generate", "shakerdeck.specification.schema.load_spec"},
    "shakerdeck.commands.run": {"shakerdeck.run.engine.run_rundir"},
    "shakerdeck.commands.analyze": {
        "shakerdeck.analysis.pipeline.analyze_rundir",
        "shakerdeck.analysis.pipeline.analyze_dumps",
        "shakerdeck.campaigns.summary.analyze_sweep",
    },
    "shakerdeck.commands.lint": {"shakerdeck.deckcheck.lint", "shakerdeck.deckcheck.runner.lint"},
    "shakerdeck.commands.reproduce": {
        "shakerdeck.reproduction.orchestrate.reproduce",
        "shakerdeck.reproduction.record.read_record",
    },
}


def _imported_names(module: str) -> set[str]:
    path = PACKAGE.parent / (module.replace(".", "/") + ".py")
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
    return names


@pytest.mark.parametrize("module", sorted(THIN_COMMANDS))
def test_thin_commands_go_through_the_api(module):
    names = _imported_names(module)
    assert any(_within(n, "shakerdeck.api") for n in names), f"{module} does not call shakerdeck.api"
    assert not names & THIN_COMMANDS[module], f"{module} bypasses the API: {sorted(names & THIN_COMMANDS[module])}"
