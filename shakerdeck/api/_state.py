"""What every API call shares: it leaves the process as it found it, and it obeys :func:`set_progress`.

A long-lived kernel (Jupyter) runs many calls in one process. An in-process LAMMPS run imports the ``lammps``
module, which puts the plugin's folder on ``LAMMPS_PLUGIN_PATH`` (and MPICH on ``LD_LIBRARY_PATH``); libraries
imported on the way add warnings filters. Left behind, they change later calls (``lint`` would no longer report a
deck's missing ``plugin load``). :func:`api_call` restores ``os.environ``, the warnings filters and the working
directory after each call.
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import os
import sys
import warnings
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from typing import ParamSpec, TypeVar

from shakerdeck.api._wording import pythonic
from shakerdeck.errors import WORDING, UserError

P = ParamSpec("P")
R = TypeVar("R")

_PROGRESS = {"on": True}
_DEPTH: ContextVar[int] = ContextVar("shakerdeck_api_depth", default=0)

#: the parameter that the CLI's ``-o`` is, in the order looked for in a function's signature
OUTPUT_NAMES = ("output", "outdir", "folder", "rundir")


def set_progress(enabled: bool) -> None:
    """Switch every progress bar of the API on or off for this process (``progress=`` of a call can still turn
    its own off).

    Parameters
    ----------
    enabled : bool
        False: no call shows a progress bar, whatever its ``progress`` argument.
    """
    _PROGRESS["on"] = bool(enabled)


def progress_enabled() -> bool:
    """Whether :func:`set_progress` leaves progress bars on."""
    return _PROGRESS["on"]


def quiet_notebook_bars() -> None:
    """In a Jupyter kernel without ipywidgets, ``tqdm.auto`` warns on import ("IProgress not found", a
    ``TqdmWarning``) and falls back to text bars: import it once with that warning silenced, so that the bars fall
    back quietly. ``pip install "shakerdeck[notebook]"`` (ipywidgets) gives widget bars instead."""
    if "tqdm.auto" in sys.modules or "ipykernel.zmqshell" not in sys.modules:
        return
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="IProgress not found")
        import tqdm.auto  # noqa: F401  (imported for its choice of bar, made once per process)


def _restore_environ(saved: dict[str, str]) -> None:
    for key in [k for k in os.environ if k not in saved]:
        del os.environ[key]
    for key, value in saved.items():
        if os.environ.get(key) != value:
            os.environ[key] = value


@contextlib.contextmanager
def kept_process_state() -> Iterator[None]:
    """Restore ``os.environ``, the warnings filters and the working directory on the way out."""
    saved_env = dict(os.environ)
    saved_cwd = os.getcwd()
    try:
        with warnings.catch_warnings():
            yield
    finally:
        _restore_environ(saved_env)
        with contextlib.suppress(OSError):
            if os.getcwd() != saved_cwd:
                os.chdir(saved_cwd)


@contextlib.contextmanager
def _recorded(caught: list[warnings.WarningMessage]) -> Iterator[None]:
    """The warnings issued within (as the filters let them through), appended to ``caught``."""
    with warnings.catch_warnings(record=True) as got:
        try:
            yield
        finally:
            caught.extend(got)


def _warn_again(caught: list[warnings.WarningMessage], output: str) -> None:
    """Issue the recorded warnings again, from where they came, in Python's words (:func:`pythonic`)."""
    for w in caught:
        text = str(w.message)
        spoken = pythonic(text, output)
        message: Warning | str = w.message
        if spoken != text:
            try:
                message = w.category(spoken)
            except TypeError:  # a warning class with another constructor: its own words
                message = w.message
        warnings.warn_explicit(message, w.category, w.filename, w.lineno, source=w.source)


def api_call(func: Callable[P, R]) -> Callable[P, R]:
    """Run ``func`` in :func:`kept_process_state`, its ``progress`` argument (if any) ANDed with
    :func:`progress_enabled`; a :class:`UserError` or a warning leaving the outermost call of a Python caller
    names the arguments, not the CLI's flags (:func:`shakerdeck.api._wording.pythonic`)."""
    params = inspect.signature(func).parameters
    takes_progress = "progress" in params
    output = next((n for n in OUTPUT_NAMES if n in params), "output")

    @functools.wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        if takes_progress and not progress_enabled():
            kwargs["progress"] = False
        quiet_notebook_bars()
        python = _DEPTH.get() == 0 and WORDING.get() != "cli"  # the outermost call, from Python
        token = _DEPTH.set(_DEPTH.get() + 1)
        caught: list[warnings.WarningMessage] = []
        try:
            with kept_process_state(), _recorded(caught) if python else contextlib.nullcontext():
                return func(*args, **kwargs)
        except UserError as exc:
            if python and exc.args:
                exc.args = (pythonic(str(exc.args[0]), output), *exc.args[1:])
            raise
        finally:
            _DEPTH.reset(token)
            _warn_again(caught, output)

    return wrapper
