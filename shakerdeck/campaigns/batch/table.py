"""The schedulers, by ``--scheduler`` name: the one table the batch layer looks a scheduler up in."""

from __future__ import annotations

from shakerdeck.campaigns.batch.local import Local
from shakerdeck.campaigns.batch.pbs import Pbs
from shakerdeck.campaigns.batch.scheduler import Scheduler
from shakerdeck.campaigns.batch.slurm import Slurm
from shakerdeck.errors import UserError

SCHEDULERS: dict[str, Scheduler] = {s.name: s for s in (Local(), Slurm(), Pbs())}


def scheduler(name: str) -> Scheduler:
    """The scheduler called ``name`` (a :class:`~shakerdeck.errors.UserError` naming the choices if none)."""
    try:
        return SCHEDULERS[name]
    except KeyError:
        raise UserError(f"--scheduler {name!r} is unknown: choose one of {', '.join(SCHEDULERS)}") from None
