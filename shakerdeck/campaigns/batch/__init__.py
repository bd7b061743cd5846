"""Batch submission of sweep points: a local process pool, SLURM and PBS job arrays, and each point's state.

Modules: ``scheduler`` (the interface every scheduler implements), ``local`` / ``slurm`` / ``pbs`` (one class
each, shared array logic in ``array``), ``table`` (:data:`SCHEDULERS`, the one table of them), ``records``
(``SWEEPDIR/batch/``: jobs.json, its lock, logs), ``status`` (point states, summary line), ``submit``.
"""

from shakerdeck.campaigns.batch.scheduler import Submission
from shakerdeck.campaigns.batch.status import STATES, PointStatus, summary_line, sweep_status
from shakerdeck.campaigns.batch.submit import select_points, submit
from shakerdeck.campaigns.batch.table import SCHEDULERS

__all__ = [
    "SCHEDULERS",
    "STATES",
    "PointStatus",
    "Submission",
    "select_points",
    "submit",
    "summary_line",
    "sweep_status",
]
