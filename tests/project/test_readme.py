"""The README's set-up commands are the ones CI runs."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Set up and run", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```sh\n(.+?)\n```", section)


def test_readme_gives_exactly_two_setup_commands():
    commands = _readme_commands()
    assert len(commands) == 2
    assert "pip install ." in commands[0] and "hvaclab " in commands[0]
    assert 'pip install ".[test]"' in commands[1] and commands[1].endswith("pytest")


def test_ci_runs_the_readme_test_command_verbatim():
    ci_lines = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert _readme_commands()[1] in ci_lines


def _python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.+?)\n```", path.read_text(encoding="utf-8"), re.S)


def test_readme_python_examples_run(monkeypatch, tmp_path):
    """Every Python block of the README runs as written (the five-line main job first)."""
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    blocks = _python_blocks(ROOT / "README.md")
    main_job = blocks[0]
    code = [line for line in main_job.splitlines() if line.strip()]
    assert len(code) == 5, "the README's main job is five lines of Python"
    for block in blocks:
        namespace: dict = {}
        exec(compile(block, "README.md", "exec"), namespace)
        if "result" in namespace and hasattr(namespace["result"], "recommend"):
            assert namespace["result"].recommend() == "mpc-economic"
