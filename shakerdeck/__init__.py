"""shakerdeck: LAMMPS/LIGGGHTS simulations of horizontally shaken granular material (cgs units).

From Python::

    import shakerdeck as sd
    spec = sd.load_spec("examples/paper.toml").with_overrides(gamma_n=2000)
    run = sd.generate(spec, "runs/g2000", seed=1)
    run.run(np=1)
    result = run.analyze(phases=8)

The names of ``__all__`` are the public API (:mod:`shakerdeck.api`); they are imported on first use, so that
``import shakerdeck`` (and the CLI's start) stays cheap.

No subpackage shares its name with an API function (``shakerdeck.campaigns`` holds the sweeps and the campaign
core, ``shakerdeck.studies``, ``shakerdeck.comparison`` the cross-check, ``shakerdeck.deckcheck`` the lint,
``shakerdeck.animation`` the movie, ``shakerdeck.reproduction``, ``shakerdeck.validation``; the spec schema is
``shakerdeck.specification``), so ``import shakerdeck.campaigns.plan as plan`` and ``sd.sweep(...)`` both mean
what they say.
"""

from __future__ import annotations

import importlib
from importlib import metadata as _metadata
from typing import TYPE_CHECKING, Any


def _version() -> str:
    """The installed distribution's version: ``pyproject.toml``'s ``[project] version`` is its one source. A source
    tree that was never installed reads it from the ``pyproject.toml`` beside the package, if there is one."""
    try:
        return _metadata.version("shakerdeck")
    except _metadata.PackageNotFoundError:
        import tomllib
        from pathlib import Path

        pyproject = Path(__file__).resolve().parent.parent / "pyproject.toml"
        try:
            return str(tomllib.loads(pyproject.read_text())["project"]["version"])
        except (OSError, KeyError, tomllib.TOMLDecodeError):
            return "0+unknown"


__version__ = _version()

__all__ = [
    "Analysis",
    "Finding",
    "PointStatus",
    "RunError",
    "RunFolder",
    "RunOutcome",
    "RunStatus",
    "Severity",
    "Spec",
    "Submission",
    "Sweep",
    "SweepAnalysis",
    "UserError",
    "analyze",
    "analyze_dumps",
    "crosscheck",
    "examples_dir",
    "generate",
    "lint",
    "load_spec",
    "map",
    "movie",
    "open_run",
    "open_sweep",
    "plugin_path",
    "reproduce",
    "restitution",
    "set_progress",
    "study",
    "sweep",
    "validate",
]

if TYPE_CHECKING:
    from shakerdeck.api import (
        Analysis,
        Finding,
        PointStatus,
        RunError,
        RunFolder,
        RunOutcome,
        RunStatus,
        Severity,
        Spec,
        Submission,
        Sweep,
        SweepAnalysis,
        UserError,
        analyze,
        analyze_dumps,
        crosscheck,
        examples_dir,
        generate,
        lint,
        load_spec,
        map,
        movie,
        open_run,
        open_sweep,
        plugin_path,
        reproduce,
        restitution,
        set_progress,
        study,
        sweep,
        validate,
    )


def __getattr__(name: str) -> Any:
    if name in __all__:
        value = getattr(importlib.import_module("shakerdeck.api"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'shakerdeck' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
