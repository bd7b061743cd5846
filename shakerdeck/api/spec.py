"""Specs from Python: :class:`Spec` (the validated spec, with :meth:`Spec.with_overrides`) and :func:`load_spec`."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from shakerdeck.errors import UserError
from shakerdeck.spec import schema

PathLike = str | os.PathLike[str]


class Spec(schema.Spec):
    """A validated, fully resolved spec of a shaken box (cgs units).

    Sections ``system``, ``material``, ``walls``, ``drive`` and ``run`` hold every field with its unit, default
    and check (see :mod:`shakerdeck.spec.schema` and ``examples/paper.toml``); ``source`` names where the spec
    came from. A spec is immutable: :meth:`with_overrides` returns a new one. Every function of the API that
    takes a spec also takes the path of a TOML spec file.
    """

    __hash__ = schema.Spec.__hash__

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, schema.Spec):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    @classmethod
    def of(cls, spec: schema.Spec) -> Spec:
        """The same spec as this class (a spec of :mod:`shakerdeck.spec.schema` gains the methods below)."""
        if isinstance(spec, cls):
            return spec
        return cls(spec.system, spec.material, spec.walls, spec.drive, spec.run, source=spec.source)

    def with_overrides(self, overrides: Mapping[str, Any] | None = None, /, **fields: Any) -> Spec:
        """A new spec with some fields replaced, everything checked again.

        Parameters
        ----------
        overrides : mapping, optional
            ``{field: value}``; a field is a unique leaf name (``"gamma_n"``) or a dotted path
            (``"drive.amplitude"``). Values in the field's unit (cgs).
        **fields
            More leaf names and values, e.g. ``gamma_n=2000`` (dyn·s/cm²), ``average_cycles=20``.

        Returns
        -------
        Spec
            The new spec; its ``source`` says it was overridden.

        Raises
        ------
        UserError
            An unknown or ambiguous field, or a value its check refuses (one line naming it).

        Examples
        --------
        >>> import shakerdeck as sd
        >>> spec = sd.load_spec(sd.examples_dir() / "tiny.toml")
        >>> spec.with_overrides(gamma_n=2000, average_cycles=20).material.gamma_n
        2000.0
        >>> spec.with_overrides(gama_n=2000)
        Traceback (most recent call last):
        ...
        shakerdeck.errors.UserError: unknown spec field 'gama_n' in override (did you mean gamma_n?)
        """
        changes = {**(overrides or {}), **fields}
        return Spec.of(schema.with_overrides(self, changes))

    def to_toml(self) -> str:
        """The spec as TOML text (every field of every section), which :func:`load_spec` reads back."""
        from shakerdeck.reproduce.specfile import spec_toml

        return spec_toml(self)

    def save(self, path: PathLike) -> Path:
        """Write the spec to ``path`` as TOML (atomically, checked to read back the same); returns the path."""
        from shakerdeck.reproduce.specfile import write_spec

        return write_spec(self, Path(path))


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
    return Spec.of(schema.load_spec(path if not isinstance(path, str | os.PathLike) else Path(path)))


def as_spec(spec: schema.Spec | PathLike) -> Spec:
    """``spec`` itself, or the spec read from the file it names."""
    if isinstance(spec, schema.Spec):
        return Spec.of(spec)
    if isinstance(spec, str | os.PathLike):
        return load_spec(spec)
    raise UserError(f"a spec must be a Spec or the path of a TOML spec file (got {type(spec).__name__})")


@contextlib.contextmanager
def spec_file(spec: schema.Spec | PathLike, folder: Path) -> Iterator[Path]:
    """A spec file that reads back as ``spec``, for the library functions that take a file.

    A path is given as it is, and so is the file a spec was loaded from while it still reads back the same.
    Any other spec (overridden, or built in code) is written beside ``folder`` as ``FOLDER.spec.toml`` (never
    over such a file of another spec while ``folder`` exists: its sweep or study was made from that file); a
    file written here is removed again if the block fails.
    """
    if not isinstance(spec, schema.Spec):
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
    text = Spec.of(spec).to_toml()
    existed = target.is_file()
    if existed and target.read_text() != text and folder.exists():
        raise UserError(f"{folder} was made from {target}, another spec: choose a new folder")
    target.parent.mkdir(parents=True, exist_ok=True)
    Spec.of(spec).save(target)
    try:
        yield target
    except BaseException:
        if not existed:
            target.unlink(missing_ok=True)
        raise
