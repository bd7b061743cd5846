"""The package's annotations hold (it ships ``py.typed``): ``mypy`` with the configuration of ``pyproject.toml``
passes on ``shakerdeck/``, and the same configuration does find a type error, so the check is not vacuous."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
CONFIG = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["mypy"]

pytestmark = pytest.mark.integration  # mypy takes seconds (its cache: .mypy_cache/)


def _mypy(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(REPO / "pyproject.toml"), *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
        timeout=600,
    )


def test_mypy_passes_on_the_package() -> None:
    r = _mypy()  # the files of [tool.mypy]: the package
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Success: no issues found" in r.stdout


def test_the_configuration_finds_a_type_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text(
        "from shakerdeck.specification.schema import load_spec\n\n\ndef f() -> int:\n    return load_spec(3)\n"
    )
    r = _mypy(str(bad))
    assert r.returncode == 1, r.stdout + r.stderr
    assert "[arg-type]" in r.stdout and "[return-value]" in r.stdout, r.stdout


def test_no_package_module_is_exempt() -> None:
    """Only third-party modules without annotations or stubs skip checking; nothing of the package does."""
    assert CONFIG["files"] == ["shakerdeck"]
    assert not CONFIG.get("ignore_errors") and not CONFIG.get("ignore_missing_imports")
    for override in CONFIG.get("overrides", []):
        modules = override["module"] if isinstance(override["module"], list) else [override["module"]]
        assert not any(m.split(".")[0] == "shakerdeck" for m in modules), override
        assert set(override) <= {"module", "ignore_missing_imports"}, override
