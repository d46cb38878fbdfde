"""
Independent jobs on all the machine's cores, by forked worker processes.

A benchmark's closed-loop runs, its figures and its files are independent of each other and
mostly Python-bound (the interpreter's lock serialises threads), so they run in forked
processes, which inherit the data (the plant, the designs, the results) instead of receiving
it pickled; only each job's result travels back. Where ``fork`` is missing (Windows, macOS'
default), with one core or one job, the jobs run here, in order, with the same results.
"""

from __future__ import annotations

import collections
import multiprocessing
import os
import pickle
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any

#: The function :func:`fork_map` hands to its workers (read there after the fork).
_FUNCTION: Callable[[Any], Any] | None = None


def _call(item: Any) -> Any:
    assert _FUNCTION is not None  # set by fork_map before the workers fork
    return _FUNCTION(item)


def workers_available() -> int:
    """Cores this process may use (its CPU affinity where the system says, else the count)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def fork_map(
    function: Callable[[Any], Any], items: Iterable[Any], workers: int | None = None
) -> list[Any]:
    """
    ``[function(item) for item in items]``, computed by forked worker processes.

    Parameters
    ----------
    function : callable
        Called once per item, in a worker; its result must pickle. It may be a closure: the
        workers inherit it.
    items : iterable
        Each must pickle (they are sent to the workers); keep them small (ids, paths).
    workers : int, optional
        Worker processes (default: :func:`workers_available`, at most one per item).

    Returns
    -------
    list
        The results in the items' order. The first item whose call raised re-raises its
        exception here, after every call has ended.
    """
    global _FUNCTION
    items = list(items)
    n = min(len(items), workers or workers_available())
    if n <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [function(item) for item in items]
    _FUNCTION = function
    try:
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(n, mp_context=context) as pool:
            futures = [pool.submit(_call, item) for item in items]
            try:
                errors = [f.exception() for f in futures]
            except BaseException:  # interrupted: the items not started are dropped
                pool.shutdown(wait=True, cancel_futures=True)
                raise
        for error in errors:
            if error is not None:
                raise error
        return [f.result() for f in futures]
    finally:
        _FUNCTION = None


def _run_pickled(job: bytes) -> Any:
    """A :class:`Background` job: ``function(*args)`` from its pickle."""
    function, args = pickle.loads(job)
    return function(*args)


class Background:
    """
    Jobs run by a forked worker process while this process goes on.

    A benchmark draws each controller's figure and writes its time series while the next controller
    runs.

    A context manager. :meth:`submit` queues a job (a module-level function and its arguments,
    pickled to the worker); the worker takes them in order, one at a time. :meth:`wait` runs
    the jobs still queued here too (unless told not to), from the back of the queue, until
    every job has ended, and raises the first error; leaving the ``with`` block drops the jobs
    not started (an interrupted run) and stops the worker. Where ``fork`` is missing, or with
    ``workers=0``, every job runs here at :meth:`wait`, in order, with the same results.

    Parameters
    ----------
    workers : int, default 1
        Worker processes (0: none, the jobs run here).
    initializer : callable, optional
        Called once in each worker as it starts (e.g. an import every job needs, done while
        this process still computes).
    """

    def __init__(self, workers: int = 1, initializer: Callable[[], Any] | None = None):
        self._pool = None
        if workers > 0 and "fork" in multiprocessing.get_all_start_methods():
            context = multiprocessing.get_context("fork")
            self._pool = ProcessPoolExecutor(workers, mp_context=context, initializer=initializer)
        self._slots = workers if self._pool is not None else 0
        self._lock = threading.Lock()
        self._broken = False
        self._queue: collections.deque[int] = collections.deque()  # jobs not yet started
        self._jobs: list[bytes | None] = []  # each job pickled when it was submitted
        self._outcomes: dict[int, Future] = {}

    def submit(self, function: Callable[..., Any], *args: Any) -> None:
        """
        Queue ``function(*args)``; a free worker starts it at once.

        The job is pickled here, now: it sees its data as they are at this call, whatever this
        process does with them afterwards (pickling them later, beside this process's work on
        them, could catch a dict in the middle of a change).
        """
        job = pickle.dumps((function, args), protocol=pickle.HIGHEST_PROTOCOL)
        with self._lock:
            self._jobs.append(job)
            self._queue.append(len(self._jobs) - 1)
        self._feed()

    def _feed(self, done: Future | None = None) -> None:
        """Hand queued jobs to free workers (also each job's done-callback).

        A pool that can no longer take jobs (its worker died) leaves the rest to this process, at
        :meth:`wait`.
        """
        started = []
        with self._lock:
            if done is not None:
                self._slots += 1
            while self._pool is not None and not self._broken and self._slots > 0 and self._queue:
                index = self._queue[0]
                job = self._jobs[index]
                assert job is not None  # queued jobs keep their data
                try:
                    future = self._pool.submit(_run_pickled, job)
                except Exception:  # BrokenProcessPool, or shut down: the job stays queued
                    self._broken = True
                    break
                self._queue.popleft()
                self._jobs[index] = None  # its data held only until it runs
                self._slots -= 1
                self._outcomes[index] = future
                started.append(future)
        for future in started:  # outside the lock: a future already done calls back at once
            future.add_done_callback(self._feed)

    def _here(self, index: int) -> Future:
        """Run a job in this process; its outcome as a finished future."""
        job = self._jobs[index]
        assert job is not None  # each job is taken once
        self._jobs[index] = None
        outcome: Future = Future()
        try:
            outcome.set_result(_run_pickled(job))
        except Exception as exc:
            outcome.set_exception(exc)
        return outcome

    def wait(self, here: bool = True) -> list[Any]:
        """
        The results of every job submitted, in order, once all have ended.

        The first job (in order) that failed raises its error here (a job whose worker died: the
        pool's ``BrokenProcessPool``; the jobs queued behind it then run here).

        Parameters
        ----------
        here : bool, default True
            Run queued jobs in this process too (from the back of the queue) while the
            workers take theirs; False leaves them to the workers (a process that already
            holds much memory keeps its peak).
        """
        while True:
            with self._lock:
                if not self._queue:
                    break
                inline = self._pool is None or self._broken
                index = None
                if inline:
                    index = self._queue.popleft()
                elif here:
                    index = self._queue.pop()
            if index is None:  # left to the workers: each handed on as one ends
                time.sleep(0.01)
                continue
            self._outcomes[index] = self._here(index)
        outcomes = [self._outcomes[i] for i in range(len(self._jobs))]
        errors = [outcome.exception() for outcome in outcomes]
        self._jobs, self._outcomes = [], {}
        for error in errors:
            if error is not None:
                raise error
        return [outcome.result() for outcome in outcomes]

    def __enter__(self) -> Background:
        return self

    def stop(self) -> None:
        """Drop the jobs not started and wait for the running ones to end.

        Also on leaving the ``with`` block. Their outcomes are dropped too, and jobs submitted
        afterwards run here, at :meth:`wait`.
        """
        with self._lock:
            self._queue.clear()
            self._jobs, self._outcomes = [], {}
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __exit__(self, *exc_info: Any) -> None:
        self.stop()
