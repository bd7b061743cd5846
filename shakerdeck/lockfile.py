"""The lock a run holds on its folder: an ``flock`` on ``RUNDIR/.run.lock``, which the kernel drops when the
process dies (even after ``kill -9``). ``run`` takes it; ``generate --force`` takes it to swap a run folder, and
refuses to replace one that a live run holds. Re-exported by :mod:`shakerdeck.rundir.status`."""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from shakerdeck.errors import UserError

LOCK_FILE = ".run.lock"


@contextlib.contextmanager
def run_lock(rundir: str | Path) -> Iterator[None]:
    """Hold an exclusive ``flock`` on ``RUNDIR/.run.lock`` (released by the kernel even after ``kill -9``).

    Raises
    ------
    UserError
        If another process is running this directory (exit 2), or the folder cannot be written (exit 1).
    """
    path = Path(rundir) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise UserError(
            f"cannot write {path} ({exc.strerror}): a run writes its lock, status, restarts and dumps "
            f"in {rundir}; make it writable, then run it again (status.json unchanged)",
            exit_code=1,
        ) from exc
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "another process"
            raise UserError(f"{rundir} is being run right now (pid {holder}); wait for it or stop it") from None
        with contextlib.suppress(OSError):  # the pid is for the message above only (a full disk may refuse it)
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    finally:
        os.close(fd)


def is_locked(rundir: str | Path) -> bool:
    """Whether some process holds the run lock of ``rundir`` now."""
    path = Path(rundir) / LOCK_FILE
    if not path.exists():
        return False
    fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    finally:
        os.close(fd)
