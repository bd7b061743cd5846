"""The public API is a contract: every name of ``shakerdeck.__all__`` imports, and its signature is the committed
one (``tests/api/api_signatures.txt``; after an intended change regenerate it with
``python tests/helpers/api_signatures.py``)."""

from __future__ import annotations

import difflib
import subprocess
import sys
import tomllib
from pathlib import Path

from helpers.api_signatures import SIGNATURES, describe, signatures

import shakerdeck
import shakerdeck.api

REPO = Path(__file__).resolve().parents[2]


def test_signatures_are_the_committed_ones():
    now, committed = signatures(), SIGNATURES.read_text()
    diff = "".join(difflib.unified_diff(committed.splitlines(True), now.splitlines(True), "committed", "now"))
    assert now == committed, (
        "the public API changed; if intended, run `python tests/helpers/api_signatures.py` "
        f"and say why in the commit:\n{diff}"
    )


def test_every_public_name_imports_from_the_package():
    assert shakerdeck.__all__ == shakerdeck.api.__all__
    assert len(set(shakerdeck.__all__)) == len(shakerdeck.__all__)
    namespace: dict[str, object] = {}
    exec("from shakerdeck import *", namespace)
    assert sorted(k for k in namespace if k != "__builtins__") == sorted(shakerdeck.__all__)
    for name in shakerdeck.__all__:
        assert namespace[name] is getattr(shakerdeck.api, name)


def test_the_check_sees_a_changed_signature():
    """A keyword-only argument turned positional, or a changed default, changes the line (a green run means
    something)."""

    def generate(spec, rundir, seed=None, engine="lammps", model="exact", force=False):  # positional now
        """A stand-in."""

    committed = [ln for ln in SIGNATURES.read_text().splitlines() if ln.startswith("function generate(")]
    assert len(committed) == 1
    assert describe("generate", generate) != committed
    assert describe("generate", shakerdeck.generate) == committed


def test_no_subpackage_is_named_like_an_api_name():
    """Every subpackage and top-level module has a name of its own: importing all of them (``import
    shakerdeck.campaigns.plan as plan`` binds ``shakerdeck.campaigns``) leaves every API name what it was."""
    package = REPO / "shakerdeck"
    modules = sorted(
        {p.parent.name for p in package.glob("*/__init__.py")}
        | {p.stem for p in package.glob("*.py")} - {"__init__", "__main__"}
    )
    assert not set(modules) & set(shakerdeck.__all__)
    code = (
        "import importlib, shakerdeck as sd; before = {n: getattr(sd, n) for n in sd.__all__}; "
        f"[importlib.import_module('shakerdeck.' + m) for m in {modules!r}]; "
        "import shakerdeck.campaigns.plan as plan, shakerdeck.deckcheck.runner; "
        "print(sorted(n for n in sd.__all__ if getattr(sd, n) is not before[n]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    assert out.stdout.strip() == "[]"
    for name in ("lint", "reproduce", "study", "sweep", "crosscheck", "movie", "validate"):
        assert callable(getattr(shakerdeck, name)) and getattr(shakerdeck, name) is getattr(shakerdeck.api, name)


def test_import_shakerdeck_stays_cheap():
    """``import shakerdeck`` (every CLI start) loads no stage: the API is imported on first use."""
    code = "import sys, shakerdeck; print(sorted(m for m in sys.modules if m.startswith('shakerdeck')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    assert out.stdout.strip() == "['shakerdeck']"


def test_the_package_is_typed():
    assert (Path(shakerdeck.__file__).parent / "py.typed").is_file()
    data = tomllib.loads((REPO / "pyproject.toml").read_text())
    assert "py.typed" in data["tool"]["setuptools"]["package-data"]["shakerdeck"]


def test_the_reference_documents_every_public_name():
    """``docs/reference/api.rst`` (built by ``make docs``) has an entry for each name of ``__all__``."""
    text = (REPO / "docs" / "reference" / "api.rst").read_text()
    documented = {line.split("::", 1)[1].strip() for line in text.splitlines() if line.startswith(".. auto")}
    assert documented == set(shakerdeck.__all__)
