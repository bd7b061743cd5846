"""Files written whole or not at all, timestamps, and staging folders: the bottom layer every stage may use.

- :func:`write_text_atomic`, :func:`write_bytes_atomic`, :func:`write_json_atomic`: the content goes to a hidden
  temporary sibling ``.<name>.<pid>.tmp`` (``fsync``-ed when ``durable``), then ``os.replace`` puts it in place; a
  failed write leaves the old file as it was and no temporary file behind.
- :func:`replaced_atomically`: the same for a writer that wants a path of its own (``savefig``, ``to_netcdf``): the
  temporary sibling ``.<stem>.tmp<suffix>`` keeps the suffix, from which such writers take the format.
- :func:`staging_folder`: a hidden empty folder on the file system of its target, so that what is built in it
  can be renamed into place.
- :func:`now_iso`: the current UTC time as the run folders record it.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable, Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

__all__ = [
    "now_iso",
    "replaced_atomically",
    "staging_folder",
    "write_bytes_atomic",
    "write_json_atomic",
    "write_text_atomic",
]


def now_iso() -> str:
    """Current UTC time, ISO-8601 with seconds."""
    return datetime.now(UTC).isoformat(timespec="seconds")


@contextlib.contextmanager
def _replacing(path: Path, tmp: Path) -> Iterator[Path]:
    """Yield ``tmp``; ``os.replace`` it onto ``path`` when the block succeeds, remove it when the block raises."""
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def _write_atomic(path: Path, data: str | bytes, *, durable: bool) -> None:
    with (
        _replacing(path, path.with_name(f".{path.name}.{os.getpid()}.tmp")) as tmp,
        open(tmp, "wb" if isinstance(data, bytes) else "w") as fh,
    ):
        fh.write(data)
        fh.flush()
        if durable:
            os.fsync(fh.fileno())


def write_text_atomic(path: Path, text: str, *, durable: bool = True) -> None:
    """Write ``text`` to ``path`` through a temporary sibling and ``os.replace`` (``fsync`` if durable).

    A failed write (a full disk, say) leaves ``path`` as it was and no temporary file behind."""
    _write_atomic(path, text, durable=durable)


def write_bytes_atomic(path: Path, data: bytes, *, durable: bool = True) -> None:
    """:func:`write_text_atomic` for bytes."""
    _write_atomic(path, data, durable=durable)


def write_json_atomic(
    path: Path, data: dict[str, Any], *, durable: bool = True, default: Callable[[Any], Any] | None = None
) -> None:
    """Write ``data`` as JSON (indent 2, a final newline) to ``path`` atomically (:func:`write_text_atomic`).

    ``default`` converts objects JSON cannot hold (as in :func:`json.dump`)."""
    write_text_atomic(path, json.dumps(data, indent=2, sort_keys=False, default=default) + "\n", durable=durable)


def replaced_atomically(path: Path) -> contextlib.AbstractContextManager[Path]:
    """A temporary sibling ``.<stem>.tmp<suffix>`` of ``path`` to write to; it replaces ``path`` when the block
    ends without an exception, and is removed when it raises (the exception goes on; ``path`` is untouched).

    Not ``fsync``-ed: for figures and tables that a rerun writes again."""
    return _replacing(path, path.with_name(f".{path.stem}.tmp{path.suffix}"))


def staging_folder(target: Path, tag: str, *, inside: bool = False) -> Path:
    """A hidden empty folder ``.<name>.<tag>-*`` beside ``target`` (inside it if ``inside`` and it exists), in the
    nearest existing ancestor: the same file system, so finished run folders can be renamed into place."""
    anchor = target if inside else target.parent
    while not anchor.exists():
        anchor = anchor.parent
    return Path(tempfile.mkdtemp(prefix=f".{target.name}.{tag}-", dir=anchor))
