"""Shared test fixtures."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

_HERE = Path(__file__).resolve().parent


def _find_shared_weather() -> Path | None:
    """The project's shared real EPW files, which are not copied into the repository."""
    env = os.environ.get("HVACLAB_SHARED_WEATHER")
    if env:
        return Path(env)
    for parent in [_HERE, *_HERE.parents]:
        candidate = parent / "shared" / "data" / "weather"
        if candidate.is_dir():
            return candidate
        candidate = parent.parent / "shared" / "data" / "weather"
        if candidate.is_dir():
            return candidate
    return None


@pytest.fixture(scope="session")
def shared_weather_dir() -> Path:
    """Folder of the real EPW files (Chicago, Long Beach, Tokyo, Mannheim)."""
    found = _find_shared_weather()
    if found is None or not found.is_dir():
        pytest.skip("shared EPW files not found; set HVACLAB_SHARED_WEATHER to their folder")
    return found
