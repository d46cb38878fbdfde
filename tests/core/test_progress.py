"""hvaclab.progress: long steps shown on stderr in a command, silent everywhere else."""

from __future__ import annotations

import io
import logging

from hvaclab import progress


def test_outside_a_session_a_step_shows_nothing(capsys, caplog):
    caplog.set_level(logging.INFO, logger="hvaclab.progress")
    assert not progress.shown()
    with progress.task("solving something", total=3) as step:
        step.advance()
        step.update("solving something else", completed=2)
        step("a stage")
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""
    assert caplog.records == []


def test_verbose_logs_each_step_start_and_end_without_a_terminal(caplog):
    caplog.set_level(logging.INFO, logger="hvaclab.progress")
    stream = io.StringIO()  # not a terminal: no live display
    with progress.session(stream=stream):
        assert not progress.shown()
        progress.configure(verbose=True)
        assert progress.shown()
        with progress.task("building the map"):
            pass
    messages = [r.getMessage() for r in caplog.records]
    assert messages[0] == "building the map ..."
    assert messages[1].startswith("building the map: ") and messages[1].endswith(" s")
    assert stream.getvalue() == ""


def test_one_live_display_for_nested_steps_removed_with_the_outermost():
    stream = io.StringIO()
    with progress.session(live=True, stream=stream):
        session = progress._current()
        with progress.task("benchmark", total=2) as outer:
            bar = session.bar
            assert bar is not None and len(bar.tasks) == 1
            with progress.task("performance map"):
                assert session.bar is bar and len(bar.tasks) == 2
            assert len(bar.tasks) == 1  # the inner step's line is gone
            outer("identification")
            assert bar.tasks[0].completed == 1
            assert bar.tasks[0].description == "benchmark (identification done)"
        assert session.bar is None  # the display stops with the outermost step
    assert progress._current() is None


def test_a_forked_process_does_not_draw(monkeypatch):
    with progress.session(live=True, stream=io.StringIO()):
        session = progress._current()
        monkeypatch.setattr(session, "pid", session.pid + 1)  # as seen from another process
        assert progress._current() is None
        with progress.task("a design on another core") as step:
            step.advance()
        assert session.bar is None


def test_a_command_run_off_a_terminal_prints_no_progress(tmp_path, capsys):
    from hvaclab.cli import main

    assert main(["simulate", "--speed", "0.5", "--hours", "2", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""
    assert "simulate: the plant open loop" not in captured.out
