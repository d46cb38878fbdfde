"""Shared test fixtures."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from hvaclab.control.base import Controller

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


class _Lockstep(Controller):
    """Steps a fast controller and its reference on the same observations and forecasts,
    recording ``(u_fast, fast.info(), u_ref, reference.info())`` at each call; the loop
    applies the reference's command."""

    def __init__(self, fast, reference):
        self.fast, self.reference = fast, reference
        self.id, self.sample_time, self.horizon = fast.id, fast.sample_time, fast.horizon
        self.steps: list[tuple[float, dict, float, dict]] = []

    def reset(self, *, seed=None):
        self.fast.reset(seed=seed)
        self.reference.reset(seed=seed)
        self.steps.clear()

    def step(self, observation, forecast):
        u_ref = self.reference.step(observation, forecast)
        u_fast = self.fast.step(observation, forecast)
        self.steps.append((u_fast, self.fast.info(), u_ref, self.reference.info()))
        return u_ref

    def info(self):
        return self.reference.info()


@pytest.fixture
def lockstep():
    """``lockstep(fast, reference)``: a controller stepping both (an MPC's fast path and
    its numpy reference) on the same inputs."""
    return _Lockstep
