"""
Progress of the steps that take a while, shown on stderr while a command runs.

Any code may announce a step that can take more than a couple of seconds (building a
performance map, an identification, a benchmark's designs and runs)::

    from hvaclab import progress

    with progress.task("Solving the performance map (R410A, 101.3 kPa)", total=n) as step:
        for point in grid:
            ...
            step.advance()

Outside a command this costs nothing and prints nothing (a Python session, a test, a Dask
worker). The ``hvaclab`` command line opens a :func:`session`: then each step is a line of a
live display on stderr (what it is doing, a bar when its total is known, the time it has taken)
when stderr is a terminal, and with ``--verbose`` also a log line when it starts and when it
ends, which is all that is shown when stderr is not a terminal (a pipe, a file, CI). The display
is removed when the outermost step ends, so tables printed after it are left alone. A forked
process (a figure worker, a design on another core) shows nothing: only the process that opened
the session draws.

rich is imported by the first step shown, not by this module.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any

#: Where the steps' start and end are logged (``--verbose``).
log = logging.getLogger("hvaclab.progress")


class Step:
    """
    A step being shown: advance its bar or change what it says.

    The object :func:`task` yields; outside a session (or in another process) every method does
    nothing.
    """

    def __init__(self, session: _Session | None = None, task_id: Any = None,
                 description: str = ""):  # fmt: skip
        self._session, self._task, self._description = session, task_id, description

    def advance(self, amount: float = 1.0) -> None:
        """Count ``amount`` more of the step's total done."""
        if self._session is not None:
            self._session.update(self._task, advance=amount)

    def update(self, description: str | None = None, *, completed: float | None = None,
               total: float | None = None) -> None:  # fmt: skip
        """Say what the step is doing now, how much of it is done, or its total."""
        if self._session is None:
            return
        fields: dict[str, Any] = {}
        if description is not None:
            self._description = description
            fields["description"] = description
        if completed is not None:
            fields["completed"] = completed
        if total is not None:
            fields["total"] = total
        if fields:
            self._session.update(self._task, **fields)

    def __call__(self, label: str) -> None:
        """One unit of the total done, ``label`` (a ``progress=`` callback's argument)."""
        self.advance()
        self.update(f"{self._description} ({label} done)")


class _Session:
    """The live display of one command: one rich Progress, started with its first step."""

    def __init__(self, live: bool, verbose: bool, stream):
        self.live, self.verbose, self.stream = live, verbose, stream
        self.pid = os.getpid()
        self.lock = threading.RLock()
        self.bar: Any = None
        self.open = 0

    def start(self, description: str, total: float | None) -> Any:
        with self.lock:
            if not self.live:
                return None
            if self.bar is None:
                self.bar = _new_bar(self.stream)
                self.bar.start()
            self.open += 1
            return self.bar.add_task(description, total=total)

    def update(self, task_id: Any, **fields: Any) -> None:
        with self.lock:
            if self.bar is not None and task_id is not None:
                self.bar.update(task_id, **fields)

    def end(self, task_id: Any) -> None:
        with self.lock:
            if self.bar is None or task_id is None:
                return
            self.bar.remove_task(task_id)
            self.open -= 1
            if self.open == 0:  # the outermost step ended: the display goes
                self.bar.stop()
                self.bar = None


def _new_bar(stream):
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        Progress,
        SpinnerColumn,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
    )

    console = Console(file=stream, stderr=stream is None)
    return Progress(
        SpinnerColumn(),
        TextColumn("{task.description}"),
        BarColumn(bar_width=30),
        TaskProgressColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )


_SESSION: _Session | None = None


def _current() -> _Session | None:
    session = _SESSION
    if session is None or session.pid != os.getpid():
        return None
    return session


@contextlib.contextmanager
def session(*, verbose: bool = False, live: bool | None = None, stream=None) -> Iterator[None]:
    """
    Show the steps started inside on stderr (the command line opens one per command).

    Parameters
    ----------
    verbose : bool, default False
        Also log each step's start and end (logger ``hvaclab.progress``); :func:`configure`
        changes it inside the session.
    live : bool, optional
        Draw the live display; default: when ``stream`` is a terminal.
    stream : file, optional
        Where to draw (default: ``sys.stderr`` at the time of each step).
    """
    global _SESSION
    if live is None:
        target = stream if stream is not None else sys.stderr
        live = bool(getattr(target, "isatty", lambda: False)())
    saved = _SESSION
    _SESSION = _Session(live, verbose, stream)
    try:
        yield
    finally:
        current = _SESSION
        _SESSION = saved
        if current is not None and current.bar is not None:
            current.bar.stop()


def configure(*, verbose: bool) -> None:
    """Log each step's start and end in the open session (``hvaclab --verbose``)."""
    session = _current()
    if session is not None:
        session.verbose = verbose


def shown() -> bool:
    """Whether a step started now would be shown (a session is open in this process)."""
    session = _current()
    return session is not None and (session.live or session.verbose)


@contextlib.contextmanager
def task(description: str, total: float | None = None) -> Iterator[Step]:
    """
    A step that may take a while, shown while it runs.

    Parameters
    ----------
    description : str
        What it is doing, e.g. ``"Solving the performance map (R410A, 101.3 kPa)"``.
    total : float, optional
        How much there is to do (a bar: :meth:`Step.advance` counts it); None: a spinner.

    Yields
    ------
    Step
        Advance it, or change what it says; it does nothing outside a session.
    """
    session = _current()
    if session is None:
        yield Step()
        return
    if session.verbose:
        log.info("%s ...", description)
    t0 = time.perf_counter()
    task_id = session.start(description, total)
    try:
        yield Step(session, task_id, description)
    finally:
        session.end(task_id)
        if session.verbose:
            log.info("%s: %.1f s", description, time.perf_counter() - t0)
