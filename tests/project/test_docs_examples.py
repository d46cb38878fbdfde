"""Every Python block of docs/*.md runs as written (the blocks of one page in order, sharing
one namespace, as a reader would paste them). A block preceded by an HTML comment
``<!-- test: skip (why) -->`` is left out, its reason given; the test lists them."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[2] / "docs"
BLOCK = re.compile(
    r"(<!-- test: skip \((?P<why>[^\n]*)\) -->\n)?```python\n(?P<code>.+?)\n```", re.S
)


def _pages() -> list[Path]:
    return sorted(p for p in DOCS.glob("*.md") if "```python" in p.read_text(encoding="utf-8"))


def blocks(path: Path) -> list[tuple[str, str | None]]:
    """(code, reason to skip or None) of each Python block of a page."""
    text = path.read_text(encoding="utf-8")
    return [(m["code"], m["why"]) for m in BLOCK.finditer(text)]


#: Pages whose examples run for longer than ~10 s (a BOPTEST test over a period).
SLOW_PAGES = {"interfaces.md"}


@pytest.mark.parametrize(
    "page",
    [pytest.param(p, marks=pytest.mark.slow) if p.name in SLOW_PAGES else p for p in _pages()],
    ids=lambda p: p.name,
)
def test_the_pages_python_runs(page, monkeypatch, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": f"docs.{page.stem}"}
    ran = 0
    for code, why in blocks(page):
        if why is not None:
            continue
        exec(compile(code, str(page), "exec"), namespace)
        ran += 1
    if not ran:
        pytest.skip(f"{page.name}: every Python block is an outline or needs a server")


def test_skips_say_why():
    skipped = [(p.name, why) for p in _pages() for _, why in blocks(p) if why is not None]
    assert all(why.strip() for _, why in skipped), skipped
    # The pages whose examples need something a test cannot give them in seconds.
    # (learning.md: a PPO training of 100,000 steps; tests/interfaces/test_gym_sb3.py trains.)
    allowed = {"interfaces.md", "sweeps.md", "custom-controller.md", "learning.md"}
    assert {name for name, _ in skipped} <= allowed
