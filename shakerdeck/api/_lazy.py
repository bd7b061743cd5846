"""A module imported on first attribute access, so that the API's annotations resolve (``typing.get_type_hints``)
without importing xarray, pandas or the validation suite when the API is imported."""

from __future__ import annotations

import importlib
import types
from typing import Any


class LazyModule(types.ModuleType):
    """Stands for the module ``name`` until an attribute is asked for, then hands over the real one's."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.__dict__["_target"] = name

    def __getattr__(self, attr: str) -> Any:
        module = importlib.import_module(self.__dict__["_target"])
        try:
            return getattr(module, attr)
        except AttributeError:  # a submodule not imported yet (``matplotlib.axes``)
            return importlib.import_module(f"{module.__name__}.{attr}")

    def __repr__(self) -> str:
        return f"<lazy module {self.__dict__['_target']!r}>"
