"""A run folder's manifest for tests that check its values: read through :class:`Manifest` and given in schema
1's shape (``physics``, ``phases``, ``timestep``, ``drive``, ... whatever layout the file has), so a test reads
every fact by one path. Tests of the file's own layout read the file (``tests/rundir/test_manifest.py``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from shakerdeck.rundir.manifest import Manifest


def manifest_view(rundir: str | Path) -> dict[str, Any]:
    """``rundir``'s manifest as a schema-1 dict (:meth:`Manifest.as_layout1`)."""
    return Manifest.read(rundir, missing="a run folder").as_layout1()
