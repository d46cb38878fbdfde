"""Static checks that CI enforces: lint, format, types, layers and spelling (pyproject.toml)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# What ruff checks: the package, its tests and benchmarks, the guides' example code, and the
# documentation site's configuration and gallery scripts (which run when the site builds).
RUFF_PATHS = ("src", "tests", "benchmarks", "docs/examples", "docs/conf.py", "docs/gallery")
# What codespell reads: the code and the prose (its skips and the words of this field it would
# take for typos are in pyproject.toml's [tool.codespell]).
CODESPELL_PATHS = ("src", "tests", "benchmarks", "docs", "README.md", "CHANGELOG.md")


def _run(*command: str) -> subprocess.CompletedProcess:
    exe = shutil.which(command[0], path=str(Path(sys.executable).parent)) or shutil.which(
        command[0]
    )
    if exe is None:
        pytest.fail(f"{command[0]} is not installed (it is in the [test] extra)")
    return subprocess.run(
        [exe, *command[1:]], cwd=ROOT, capture_output=True, text=True, timeout=600
    )


def _check(result: subprocess.CompletedProcess) -> None:
    assert result.returncode == 0, (result.stdout + result.stderr)[-4000:]


def test_ruff_finds_nothing():
    _check(_run("ruff", "check", *RUFF_PATHS))


def test_ruff_format_changes_nothing():
    _check(_run("ruff", "format", "--check", *RUFF_PATHS))


@pytest.mark.slow
def test_mypy_finds_no_error_in_the_package():
    _check(_run("mypy"))


def test_the_import_layers_hold():
    # The contract in pyproject.toml: cli > interfaces > report > bench > sim | design >
    # control | ident | sizing > plant > model | weather > core.
    _check(_run("lint-imports"))


def test_codespell_finds_no_typo():
    _check(_run("codespell", *CODESPELL_PATHS))


def test_no_test_prints_into_pytests_progress():
    # Output a test prints goes to its captured output (shown with -rP or on failure); a
    # table printed with capture disabled lands in the middle of pytest's progress line.
    disabled = ("capsys" + ".disabled(", "capfd" + ".disabled(", "capture" + "manager")
    found = [
        f"{path.relative_to(ROOT)}:{number}"
        for path in sorted((ROOT / "tests").rglob("*.py"))
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
        if any(word in line for word in disabled)
    ]
    assert not found, found
