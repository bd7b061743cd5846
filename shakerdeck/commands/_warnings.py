"""Library warnings (a run not yet done, a point left out) shown as one line each, never as a traceback."""

from __future__ import annotations

import contextlib
import sys
import warnings
from collections.abc import Iterator


def _show(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"shakerdeck: warning: {message}", file=sys.stderr)


@contextlib.contextmanager
def one_line_warnings() -> Iterator[None]:
    """Within the block every UserWarning is printed once as ``shakerdeck: warning: ...`` on stderr."""
    with warnings.catch_warnings():
        warnings.simplefilter("always", UserWarning)
        warnings.showwarning = _show
        yield
