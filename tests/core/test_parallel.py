"""hvaclab.parallel: forked jobs give the results and errors of the jobs run in order."""

from __future__ import annotations

import os

import pytest

from hvaclab.parallel import Background, fork_map


def _square(x):
    return x * x


def _pid_and_square(x):
    return os.getpid(), x * x


def _fail_on_three(x):
    if x == 3:
        raise ValueError("three")
    return x


def test_fork_map_keeps_the_order():
    assert fork_map(_square, range(7), workers=2) == [x * x for x in range(7)]


@pytest.mark.parametrize("workers", [0, 1, 2])
def test_background_returns_every_result_in_order(workers):
    with Background(workers) as pool:
        for x in range(9):
            pool.submit(_pid_and_square, x)
        out = pool.wait()
    assert [square for _, square in out] == [x * x for x in range(9)]
    pids = {pid for pid, _ in out}
    if workers == 0:
        assert pids == {os.getpid()}  # inline: every job here, in order
    else:
        assert pids - {os.getpid()}  # the worker ran some; this process may have helped


def test_background_can_leave_every_job_to_its_worker():
    with Background(1) as pool:
        for x in range(6):
            pool.submit(_pid_and_square, x)
        out = pool.wait(here=False)
    assert [square for _, square in out] == [x * x for x in range(6)]
    assert os.getpid() not in {pid for pid, _ in out}


@pytest.mark.parametrize("workers", [0, 1])
def test_background_raises_the_first_error_after_all_jobs(workers, tmp_path):
    with Background(workers) as pool:
        for x in range(6):
            pool.submit(_fail_on_three, x)
        with pytest.raises(ValueError, match="three"):
            pool.wait()
        pool.submit(_square, 4)  # the pool goes on after a failed wait
        assert pool.wait() == [16]


def _sleep_then_write(path):
    import time
    from pathlib import Path

    time.sleep(0.3)
    Path(path).write_text("done")


def test_stop_waits_for_the_running_job_and_drops_the_queued(tmp_path):
    """What write_benchmark relies on before it removes its staging folder: once stop()
    returns, no job is writing any more."""
    pool = Background(1)
    pool.submit(_sleep_then_write, tmp_path / "first")
    for i in range(5):
        pool.submit(_sleep_then_write, tmp_path / f"queued-{i}")
    pool.stop()
    assert (tmp_path / "first").read_text() == "done"
    ran = list(tmp_path.glob("queued-*"))
    assert all(path.read_text() == "done" for path in ran)  # none left half written
    assert len(ran) < 5  # the queue was dropped, not run to its end
    pool.stop()  # idempotent


def _kill_own_process(_):
    import signal

    os.kill(os.getpid(), signal.SIGKILL)


@pytest.mark.parametrize("here", [True, False])
def test_a_worker_that_dies_is_an_error_not_a_hang(here, tmp_path):
    """A worker killed under a job (out of memory, say) fails that job with the pool's
    BrokenProcessPool; the jobs queued behind it run here, and wait() returns (in a thread,
    so that a regression fails the test instead of hanging the suite)."""
    import threading
    from concurrent.futures.process import BrokenProcessPool

    outcome = {}
    with Background(1) as pool:
        pool.submit(_square, 2)
        pool.submit(_kill_own_process, None)
        for i in range(4):
            pool.submit(_sleep_then_write, tmp_path / f"after-{i}")

        def wait():
            try:
                outcome["result"] = pool.wait(here=here)
            except BaseException as exc:  # the outcome under test
                outcome["error"] = exc

        waiter = threading.Thread(target=wait, daemon=True)
        waiter.start()
        waiter.join(60.0)
        assert not waiter.is_alive(), "wait() hung after its worker died"
    assert isinstance(outcome.get("error"), BrokenProcessPool)
    # Every job queued behind the dead worker was still run (here), none lost.
    assert sorted(p.name for p in tmp_path.glob("after-*")) == [f"after-{i}" for i in range(4)]
