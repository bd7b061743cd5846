"""``to_dataframe()`` for what the API hands back: a run's pattern as one row, and the campaigns' tables (a
study's ``study.csv``, a map's ``map.csv``, a cross-check's ``study.csv`` of its points, a reproduction's claims).
Units as in the files: cm, s, cm/s, dyn·s/cm²."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd


def flatten(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """The scalar entries of a nested mapping, their keys joined by ``_`` (``wall_band_uy.both.mean`` →
    ``wall_band_uy_both_mean``); lists and ``None`` left out."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, name + "_"))
        elif isinstance(value, str | int | float | bool):
            out[name] = value
    return out


def pattern_frame(pattern: Mapping[str, Any], index: str) -> pd.DataFrame:
    """``pattern.json`` as a one-row DataFrame (its scalars, flattened; see :func:`flatten`), indexed by ``index``
    (the run folder)."""
    import pandas as pd

    return pd.DataFrame([flatten(pattern)], index=pd.Index([index], name="run"))


def _csv_frame(path: Path | None, what: str) -> pd.DataFrame:
    import pandas as pd

    from shakerdeck.errors import UserError

    if path is None or not Path(path).is_file():
        raise UserError(f"this {what} wrote no table (nothing finished yet?); rerun it to write one")
    return pd.read_csv(path)


def outcome_frame(outcome: Any) -> pd.DataFrame:
    """The table of a campaign's outcome: one row per point (``paths["csv"]``), or for a reproduction its claims
    (``verdicts.json``: name, verdict, reading, rule, sources)."""
    import pandas as pd

    paths = getattr(outcome, "paths", None) or {}
    if "csv" in paths:
        return _csv_frame(paths["csv"], type(outcome).__name__)
    root = getattr(outcome, "root", None) or getattr(outcome, "outdir", None)
    verdicts = Path(root) / "verdicts.json" if root is not None else None
    if verdicts is not None and verdicts.is_file():
        return pd.DataFrame(json.loads(verdicts.read_text()).get("claims", []))
    return _csv_frame(None, type(outcome).__name__)


def _to_dataframe(self: Any) -> pd.DataFrame:
    """This campaign's table as a DataFrame (one row per point; a reproduction: one row per claim)."""
    return outcome_frame(self)


def furnish(classes: Iterable[type]) -> None:
    """Give each outcome class a ``to_dataframe()`` (its own, if it has one, is kept)."""
    for cls in classes:
        if "to_dataframe" not in vars(cls):
            cls.to_dataframe = _to_dataframe  # type: ignore[attr-defined]
