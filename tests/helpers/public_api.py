"""The public API's names for tests that walk it: every name of ``sd.__all__`` and every public method and
property of the public classes (a property as its getter, a classmethod or staticmethod as its function)."""

from __future__ import annotations

import functools

import shakerdeck as sd


def public_members(*, with_init: bool = False) -> list[tuple[str, object]]:
    """``(name, object)`` of every public name and of its classes' public members (``__init__`` too when
    ``with_init``)."""
    found: list[tuple[str, object]] = []
    for name in sd.__all__:
        obj = getattr(sd, name)
        found.append((name, obj))
        if isinstance(obj, type):
            for member, value in vars(obj).items():
                if member.startswith("_") and not (with_init and member == "__init__"):
                    continue
                if isinstance(value, property):
                    value = value.fget
                elif isinstance(value, functools.cached_property):
                    value = value.func
                elif isinstance(value, classmethod | staticmethod):
                    value = value.__func__
                if callable(value):
                    found.append((f"{name}.{member}", value))
    return found
