"""Shared by the sizing tests: one ``hvaclab validate`` run."""

from __future__ import annotations

import contextlib
import io

import pytest

from hvaclab.cli import main


@pytest.fixture(scope="session")
def validate_run(tmp_path_factory):
    """``hvaclab validate --out DIR``: its folder and what it printed (the ASHPC table, the
    reference's and the SEER). The tests that read it are one ``xdist_group``, so it runs
    once."""
    out = tmp_path_factory.mktemp("validate")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        status = main(["validate", "--out", str(out)])
    assert status == 0
    return out, printed.getvalue()
