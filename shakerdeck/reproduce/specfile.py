"""Write a resolved spec back as a TOML file (the reproduction's own ``spec.toml``, which its sweeps read)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from shakerdeck.fileio import write_text_atomic
from shakerdeck.spec.schema import Spec, load_spec


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"a spec value must be finite, got {v}")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string: JSON escapes are valid TOML escapes
    raise TypeError(f"cannot write {type(v).__name__} {v!r} into a spec")


def spec_toml(spec: Spec, header: str = "") -> str:
    """TOML text of ``spec`` (every field of every section; ``header`` becomes leading comment lines)."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for section, values in spec.to_dict().items():
        lines += ["", f"[{section}]"]
        lines += [f"{key} = {_value(v)}" for key, v in values.items()]
    return "\n".join(lines).lstrip("\n") + "\n"


def write_spec(spec: Spec, path: Path, header: str = "") -> Path:
    """Write ``spec`` to ``path`` as TOML (atomically; unchanged text is not rewritten), checking it reads back."""
    text = spec_toml(spec, header)
    if not (path.is_file() and path.read_text() == text):
        write_text_atomic(path, text, durable=False)
    back = load_spec(path)
    if back.to_dict() != spec.to_dict():
        raise AssertionError(f"{path} does not read back as the spec it was written from")
    return path
