"""The public API's names and signatures as text, one line each (``tests/api/api_signatures.txt`` is the contract).

Regenerate the committed list after an intended change with ``python tests/helpers/api_signatures.py``, and say why in
the commit.
"""

from __future__ import annotations

import enum
import functools
import inspect
from pathlib import Path

import shakerdeck

SIGNATURES = Path(__file__).resolve().parents[1] / "api" / "api_signatures.txt"


def _members(cls: type) -> list[str]:
    """The public methods and properties a class defines itself (inherited ones are their own class's)."""
    lines = []
    for name, value in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(value, property | functools.cached_property):
            getter = value.fget if isinstance(value, property) else value.func
            ret = inspect.signature(getter).return_annotation
            lines.append(f"  property {cls.__name__}.{name} -> {ret!r}")
        elif isinstance(value, classmethod | staticmethod):
            lines.append(f"  {type(value).__name__} {cls.__name__}.{name}{inspect.signature(value.__func__)}")
        elif inspect.isfunction(value):
            lines.append(f"  method {cls.__name__}.{name}{inspect.signature(value)}")
    return lines


def describe(name: str, obj: object) -> list[str]:
    """The lines of one public name."""
    if isinstance(obj, type) and issubclass(obj, enum.Enum):
        return [f"enum {name}: " + ", ".join(f"{m.name}={m.value!r}" for m in obj)]
    if isinstance(obj, type):
        bases = ", ".join(
            b.__qualname__ if b.__module__ == "builtins" else f"{b.__module__}.{b.__qualname__}" for b in obj.__bases__
        )
        return [f"class {name}({bases}){inspect.signature(obj)}", *_members(obj)]
    if callable(obj):
        return [f"function {name}{inspect.signature(obj)}"]
    return [f"value {name}: {type(obj).__name__}"]


def signatures() -> str:
    """Every name of ``shakerdeck.__all__`` with its signature (classes: also their public members)."""
    lines = [line for name in sorted(shakerdeck.__all__) for line in describe(name, getattr(shakerdeck, name))]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    SIGNATURES.write_text(signatures())
    print(f"wrote {SIGNATURES}")
