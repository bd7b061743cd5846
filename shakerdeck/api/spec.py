"""Specs from Python: :class:`Spec` (the one spec class, :class:`shakerdeck.spec.schema.Spec`, with
:meth:`Spec.with_overrides`, :meth:`Spec.to_toml`, :meth:`Spec.save`) and :func:`load_spec`."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from shakerdeck.errors import UserError
from shakerdeck.spec import schema
from shakerdeck.spec.schema import Spec

PathLike = str | os.PathLike[str]


def load_spec(path: PathLike) -> Spec:
    """Read and check a TOML spec file.

    Parameters
    ----------
    path : str or path
        The spec file, e.g. ``examples/paper.toml``.

    Returns
    -------
    Spec
        The resolved spec (every field filled with its default where the file does not set it).

    Raises
    ------
    UserError
        A missing file, invalid TOML, an unknown section or key, or a value out of range (one line).

    Examples
    --------
    >>> import shakerdeck as sd
    >>> spec = sd.load_spec(sd.examples_dir() / "tiny.toml")
    >>> spec.system.n_grains, spec.system.width, spec.material.gamma_n     # grains, cm, dyn·s/cm²
    (50, 20.0, 10000.0)
    """
    return schema.load_spec(path if not isinstance(path, str | os.PathLike) else Path(path))


def as_spec(spec: Spec | PathLike) -> Spec:
    """``spec`` itself, or the spec read from the file it names."""
    if isinstance(spec, Spec):
        return spec
    if isinstance(spec, str | os.PathLike):
        return load_spec(spec)
    raise UserError(f"a spec must be a Spec or the path of a TOML spec file (got {type(spec).__name__})")


@contextlib.contextmanager
def spec_file(spec: Spec | PathLike, folder: Path) -> Iterator[Path]:
    """A spec file that reads back as ``spec``, for the library functions that take a file.

    A path is given as it is, and so is the file a spec was loaded from while it still reads back the same.
    Any other spec (overridden, or built in code) is written beside ``folder`` as ``FOLDER.spec.toml`` (never
    over such a file of another spec while ``folder`` exists: its sweep or study was made from that file); a
    file written here is removed again if the block fails.
    """
    if not isinstance(spec, Spec):
        as_spec(spec)  # the type check
        yield Path(spec)
        return
    source = Path(spec.source)
    if source.is_file():
        try:
            same = schema.load_spec(source).to_dict() == spec.to_dict()
        except UserError:
            same = False
        if same:
            yield source
            return
    folder = Path(folder).resolve()
    target = folder.with_name(folder.name + ".spec.toml")
    text = spec.to_toml()
    existed = target.is_file()
    if existed and target.read_text() != text and folder.exists():
        raise UserError(f"{folder} was made from {target}, another spec: choose a new folder")
    target.parent.mkdir(parents=True, exist_ok=True)
    spec.save(target)
    try:
        yield target
    except BaseException:
        if not existed:
            target.unlink(missing_ok=True)
        raise
