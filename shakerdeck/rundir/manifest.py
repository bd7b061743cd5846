"""Reading a run directory's ``manifest.json`` (written once, by ``generate``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError

MANIFEST_FILE = "manifest.json"


def read_manifest(rundir: str | Path, *, missing: str | None = None) -> dict[str, Any]:
    """The manifest of ``rundir``.

    Parameters
    ----------
    missing
        What to tell the user when there is no manifest; ``None`` returns ``{}`` instead (for decks that may
        stand alone).

    Raises
    ------
    UserError
        The manifest is missing (and ``missing`` is given) or is not valid JSON.
    """
    path = Path(rundir) / MANIFEST_FILE
    if not path.is_file():
        if missing is None:
            return {}
        raise UserError(f"{path} not found: {missing}")
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise UserError(f"{path} is not a readable JSON manifest ({exc}); regenerate the run directory") from exc
    if not isinstance(data, dict):
        raise UserError(f"{path} is not a JSON object; regenerate the run directory")
    return data
