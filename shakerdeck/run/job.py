"""What a driver gets: one run of a run directory, planned and ready to execute."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from shakerdeck.run.plan import Action, Plan
from shakerdeck.run.progress import Progress
from shakerdeck.run.settings import Settings
from shakerdeck.rundir.restarts import RestartPoint


@dataclass
class Job:
    """A planned run: the actions to execute in ``rundir`` (from ``resume`` when resuming) on ``np`` ranks."""

    rundir: Path
    plan: Plan
    settings: Settings
    actions: list[Action]
    resume: RestartPoint | None
    progress: Progress
    engine: str
    np: int


#: executes a job's actions, records restarts and progress; raises EngineError for the engine's own errors
Driver = Callable[[Job], None]
