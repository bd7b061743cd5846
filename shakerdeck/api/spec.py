"""Specs from Python: :class:`Spec` (the one spec class, :class:`shakerdeck.specification.schema.Spec`, with
:meth:`Spec.with_overrides`, :meth:`Spec.to_toml`, :meth:`Spec.save`) and :func:`load_spec`."""

from __future__ import annotations

import os
from pathlib import Path

from shakerdeck.errors import UserError
from shakerdeck.specification import schema
from shakerdeck.specification.schema import Spec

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


def spec_and_path(spec: Spec | PathLike) -> tuple[Spec, str | None]:
    """The spec of ``spec`` and the file that holds it, which a campaign's records name.

    A path is read and named as given (as the CLI names it); a spec loaded from a file that still reads back as
    it names that file; any other spec (overridden, or built in code) has no file (``None``): the campaign folder
    then keeps it as its own ``spec.toml``.
    """
    if not isinstance(spec, Spec):
        return as_spec(spec), os.fspath(spec)
    source = Path(spec.source)
    if source.is_file():
        try:
            if schema.load_spec(source).to_dict() == spec.to_dict():
                return spec, spec.source
        except UserError:
            pass
    return spec, None
