"""The layer rules of issue 25, read statically (ast) from ``shakerdeck/``: the manifest is read through
``rundir.manifest.Manifest`` only, the campaigns share the campaign core instead of copies of it, and the map
logic lives in ``regime`` (below ``reproduce``: ``tests/architecture/test_imports.py: LAYERS``)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "shakerdeck"


def _module(path: Path) -> str:
    return ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(".__init__")


TREES = {_module(p): ast.parse(p.read_text(encoding="utf-8")) for p in PACKAGE.rglob("*.py")}


def _imported_names(tree: ast.AST) -> set[tuple[str, str]]:
    return {
        (node.module or "", alias.name)
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }


def _defined(tree: ast.AST) -> set[str]:
    return {node.name for node in ast.walk(tree) if isinstance(node, ast.FunctionDef | ast.ClassDef)}


def test_the_manifest_is_read_through_the_typed_manifest_only():
    raw = sorted(
        m
        for m, tree in TREES.items()
        if m != "shakerdeck.rundir.manifest"
        and ("shakerdeck.rundir.manifest", "read_manifest") in _imported_names(tree)
    )
    assert raw == [], f"read_manifest (the raw dict, for tools that edit a manifest) imported by {raw}: use Manifest"
    # nothing searches a manifest for a key anywhere in its nesting any more
    assert not [m for m, tree in TREES.items() if "_find_key" in _defined(tree)]


#: the blocks only schema 1 of the manifest has (copies of the spec and of ``derived``); from schema 2 on they
#: exist only in :class:`Manifest`'s own view of a file (``rundir/manifest.py``)
SCHEMA_1_BLOCKS = ("physics", "phases", "timestep", "dimension", "shakerdeck_version")


def _manifest_like(node: ast.AST) -> bool:
    """An expression naming a manifest (``manifest``, ``man``, ``m.raw``, ``self.manifest``, ...)."""
    text = ast.unparse(node)
    return "manifest" in text.lower() or text in ("m", "man", "m.raw", "m.view")


def test_no_module_reads_a_manifest_by_hand():
    """Nothing but ``rundir/manifest.py`` parses ``manifest.json``, and nothing picks schema-1 keys out of a
    manifest: every fact is read through one accessor of :class:`Manifest`, in either layout."""
    parsed, picked = [], []
    for module, tree in TREES.items():
        if module == "shakerdeck.rundir.manifest":
            continue
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Call)
                and ast.unparse(node.func) in ("json.loads", "json.load")
                and ("manifest" in ast.unparse(node).lower() or "MANIFEST_FILE" in ast.unparse(node))
            ):
                parsed.append(f"{module}: {ast.unparse(node)}")
            key = None
            if isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Constant):
                key, owner = node.slice.value, node.value
            elif (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "get"
                and node.args
                and isinstance(node.args[0], ast.Constant)
            ):
                key, owner = node.args[0].value, node.func.value
            if key in SCHEMA_1_BLOCKS and _manifest_like(owner):
                picked.append(f"{module}: {ast.unparse(node)}")
    assert parsed == [], parsed
    assert picked == [], picked


def test_the_benchmarks_read_manifests_through_manifest():
    """``benchmarks/`` too: a hand-parsed ``manifest.json`` broke ``bench_slab`` when the layout changed."""
    parsed = [
        f"{path.name}: {ast.unparse(node)}"
        for path in sorted((PACKAGE.parent / "benchmarks").glob("*.py"))
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.Call)
        and ast.unparse(node.func) in ("json.loads", "json.load")
        and "manifest" in ast.unparse(node).lower()
    ]
    assert parsed == [], parsed


@pytest.mark.parametrize("name", ["_normal", "_generate_missing", "sweep_of", "_adopt_new_schema"])
def test_the_folder_life_cycle_is_written_once(name):
    """The copies of the campaign core (``sweep/campaign.py``) in the campaigns are gone."""
    owners = sorted(m for m, tree in TREES.items() if name in _defined(tree))
    allowed = {"_generate_missing": ["shakerdeck.regime.folder"]}  # the map's planner step, on the core
    assert owners == allowed.get(name, [])


def test_study_and_map_open_their_folders_through_the_campaign_core():
    for module in ("shakerdeck.studies.folder", "shakerdeck.regime.folder"):
        names = {n for mod, n in _imported_names(TREES[module]) if mod == "shakerdeck.campaigns.campaign"}
        assert {"check_same", "build_folder", "generate_missing", "campaign_sweep"} <= names, module


def test_the_map_logic_lives_in_regime():
    regime = sorted(
        m
        for m, tree in TREES.items()
        if m.startswith("shakerdeck.regime")
        and any(mod.startswith("shakerdeck.reproduction") for mod, _ in _imported_names(tree))
    )
    assert regime == [], f"regime sits below reproduce but {regime} import it"
    for name in ("read_map_folder", "boundary_groups", "collapse_spread", "crossing_decided"):
        owners = sorted(m for m, tree in TREES.items() if name in _defined(tree))
        assert owners == ["shakerdeck.regime.reading"], (name, owners)


def test_one_spec_class():
    owners = sorted(
        m for m, tree in TREES.items() if "Spec" in {n.name for n in ast.walk(tree) if isinstance(n, ast.ClassDef)}
    )
    assert owners == ["shakerdeck.specification.schema"]
    assert not [
        m for m, tree in TREES.items() if "spec_toml" in _defined(tree) and m != "shakerdeck.specification.schema"
    ]


@pytest.mark.parametrize(
    "name",
    [
        "spec_file",
        "values_text",
        "param_texts",
        "_axis_text",
        "_variant_text",
        "_existing_sweep",
        "_generate_points",
        "restart_interrupted_reference_runs",
    ],
)
def test_no_python_path_goes_through_cli_text(name):
    """The API passes a Spec and typed values to the campaigns: the helpers that wrote a spec to a file for them
    to re-read, or values as CLI text for them to parse again, and the sweep's own copies of the campaign core,
    are gone (neither defined nor imported anywhere)."""
    users = sorted(
        m for m, tree in TREES.items() if name in _defined(tree) or name in {n for _, n in _imported_names(tree)}
    )
    assert users == []


def test_the_api_parses_only_a_users_own_text():
    """The API builds typed entries; it imports no parser of whole option lists (``parse_params``,
    ``parse_knobs``, ``parse_seeds``, ``parse_variants``), only the readers of one text a user gave."""
    cli_only = {"parse_param", "parse_params", "parse_knob", "parse_knobs", "parse_seeds", "parse_variants"}
    for module, tree in TREES.items():
        if module.startswith("shakerdeck.api"):
            assert not {n for _, n in _imported_names(tree)} & cli_only, module


def test_one_sweep_class():
    owners = sorted(
        m for m, tree in TREES.items() if "Sweep" in {n.name for n in ast.walk(tree) if isinstance(n, ast.ClassDef)}
    )
    assert owners == ["shakerdeck.api.sweeps"]


WRITERS = {"write_json_atomic", "write_text_atomic", "write_bytes_atomic", "write_text", "write_bytes"}


def _writes(tree: ast.AST, needles: tuple[str, ...], own_writer: str = "") -> bool:
    """Whether ``tree`` calls a file writer on a path that names one of ``needles``, or ``own_writer`` (the
    function that writes that file)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", "")
            target = (
                ast.unparse(
                    node.func.value if isinstance(node.func, ast.Attribute) and func == "write_text" else node.args[0]
                )
                if (node.args or func == "write_text")
                else ""
            )
            if (own_writer and func == own_writer) or (func in WRITERS and any(n in target for n in needles)):
                return True
    return False


def test_only_generate_writes_a_manifest_and_only_the_run_stage_a_status():
    """``manifest.json`` is written by ``generate`` (``deck.render``) once, ``status.json`` by the run stage
    (``run/``, through ``rundir.status``): no campaign patches either."""
    manifests = sorted(m for m, tree in TREES.items() if _writes(tree, ("MANIFEST_FILE", "manifest.json")))
    assert manifests == ["shakerdeck.deck.render"]
    statuses = sorted(m for m, tree in TREES.items() if _writes(tree, ("STATUS_FILE", "status.json"), "write_status"))
    assert all(m.startswith(("shakerdeck.run.", "shakerdeck.rundir.")) for m in statuses), statuses
