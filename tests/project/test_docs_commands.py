"""Every shell and TOML block of the README and docs/*.md (and docs/examples' shell scripts and
TOML files) is one a user can run as written.

The Python blocks run (tests/project/test_docs_examples.py, test_readme.py). A shell block's
``hvaclab`` commands are parsed by the command line itself, without running them (the options
exist, their values convert: a renamed option or a dropped value breaks the test); a TOML
block is read by the loader its first table names (a benchmark config, a campaign, a schedule,
a faults file, a chamber map), so a key the docs show and the code refuses breaks it too.
"""

from __future__ import annotations

import re
import shlex
import string
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"```(?P<lang>sh|toml)\n(?P<code>.+?)\n```", re.S)


def _blocks(lang: str) -> list[tuple[str, int, str]]:
    """(page, line, code) of each block of ``lang``."""
    out = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        for m in BLOCK.finditer(text):
            if m["lang"] == lang:
                out.append((page.name, text[: m.start()].count("\n") + 1, m["code"]))
    return out


def _commands(code: str) -> list[list[str]]:
    """The ``hvaclab`` command lines of a shell block, as argument lists.

    Comments, line continuations, pipes and redirections are removed, ``&&`` / ``&`` split
    commands, the script's variables take their defaults, an optional part written
    ``[--hours 48]`` counts as given, and ``a|b`` alternatives as their first.
    """
    text = re.sub(r"\\\n\s*", " ", code)
    # The script's own variables (``HOURS=1344``, ``PORT=${PORT:-5020}``: their defaults).
    values = {}
    for name, value in re.findall(r"^(\w+)=(\S+)", text, re.M):
        default = re.fullmatch(r"\$\{\w+:-(.*)\}", value)
        values[name] = default[1] if default else ("." if value.startswith("$(") else value)
    text = string.Template(text).safe_substitute(values)
    found = []
    for line in text.splitlines():
        line = line.split(" #", 1)[0].strip()
        for part in re.split(r"&&|&(?!\S)|\s\|\s", line):  # and, background, a pipe
            if not part.strip().startswith("hvaclab "):  # another program, a comment
                continue
            words = shlex.split(part.replace("[", " ").replace("]", " "))
            if ">" in words:  # a redirection is the shell's
                words = words[: words.index(">")]
            found.append([w.split("|", 1)[0] for w in words[1:]])
    return found


EXAMPLES = ROOT / "docs" / "examples"
SHELL = [
    (f"{page}:{line}", args) for page, line, code in _blocks("sh") for args in _commands(code)
]
SHELL += [(f"examples/{path.name}", args) for path in sorted(EXAMPLES.glob("*.sh"))
          for args in _commands(path.read_text(encoding="utf-8"))]  # fmt: skip


def test_the_docs_show_hvaclab_commands():
    # The scan finds them (an empty list would pass the parametrized test vacuously).
    assert len(SHELL) > 30
    commands = {"benchmark", "simulate", "identify", "validate", "sweep", "serve", "emulate",
                "run", "analyze"}  # fmt: skip
    assert {args[0] for _, args in SHELL} >= commands


@pytest.mark.parametrize(("where", "args"), SHELL, ids=[w for w, _ in SHELL])
def test_each_documented_command_parses(where, args):
    import typer

    from hvaclab.cli import app

    group = typer.main.get_command(app)
    name, *rest = args
    command = group.get_command(None, name)
    assert command is not None, f"{where}: no command {name!r}"
    try:
        command.make_context(name, list(rest), resilient_parsing=False)
    except Exception as exc:  # click's usage errors; an eager --list or --help exits
        if type(exc).__name__ != "Exit":
            pytest.fail(f"{where}: hvaclab {shlex.join(args)}: {exc}")


def _load(data: dict, path: Path):
    """Read a TOML block with the loader its first table names."""
    from hvaclab.bench.campaign import parse_campaign
    from hvaclab.bench.config import SECTIONS, load_config
    from hvaclab.hardware.chamber import parse_chamber_map
    from hvaclab.hardware.faults import parse_faults
    from hvaclab.hardware.runtime import load_schedule
    from hvaclab.home.tariff import parse_tariff

    first = next(iter(data))
    if first in SECTIONS:
        return load_config(path)
    if "currency" in data or "periods" in data:  # a tariff file (docs/home.md)
        return parse_tariff(str(path))
    if first == "campaign":
        return parse_campaign(data, where=str(path), base=path.parent)
    if first in ("block", "repeat"):
        return load_schedule(path)
    if first in ("noise", "quantisation", "delay", "power_meter"):
        return parse_faults(data, source=str(path))
    if first == "chamber":
        return parse_chamber_map(data, source=str(path))
    if first == "project":  # a package's pyproject.toml: only TOML
        return data
    pytest.fail(f"no loader for a TOML block starting with [{first}]")


TOML = [(f"{page}:{line}", code) for page, line, code in _blocks("toml")]
TOML += [(f"examples/{path.name}", path.read_text(encoding="utf-8"))
         for path in sorted(EXAMPLES.glob("*.toml"))]  # fmt: skip


@pytest.mark.parametrize(("where", "code"), TOML, ids=[w for w, _ in TOML])
def test_each_documented_toml_block_loads(where, code, tmp_path):
    path = tmp_path / "block.toml"
    path.write_text(code, encoding="utf-8")
    data = tomllib.loads(code)
    assert data, where
    assert _load(data, path) is not None
