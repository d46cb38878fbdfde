"""Shared test fixtures, and how the suite is spread over pytest-xdist's workers.

The tests are laid out by package (``tests/plant/`` tests ``hvaclab.plant``, ...;
``tests/project/`` the README, the docs' examples, the static checks and the architecture).
Expensive set-ups that several modules share are session fixtures here (one per worker
process): the default and the short plant, the designs on the default plant (through
:func:`hvaclab.design.cached_design`, so ``design.build`` in the same worker reuses them) and
the default benchmark's runs.
"""

from __future__ import annotations

import os

# One BLAS thread per process, as the commands set for themselves (hvaclab.cli.common): the
# workers are one per core already, and BLAS threads spinning for a core that another worker
# holds slowed the identifications down. Set before numpy is first imported.
for _name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
# No design store by default (hvaclab.design.store): a command run by a test designs afresh,
# so that no test reads the designs another test (or an earlier run) kept. The store's own
# tests give it a folder.
os.environ["HVACLAB_DESIGN_STORE"] = "0"

from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

from hvaclab.control.base import Controller  # noqa: E402

_HERE = Path(__file__).resolve().parent


# --- spreading the suite over the workers ----------------------------------------------------


def _module_scoped(item: pytest.Item) -> list[str]:
    """Names of the module- (or class-) scoped fixtures a test uses."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return []
    return [
        name
        for name, defs in info.name2fixturedefs.items()
        if defs and defs[-1].scope in ("module", "class")
    ]


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """
    Group and order the tests for ``--dist loadgroup`` (pyproject.toml's ``addopts``).

    - The tests of a module that use one of its module-scoped fixtures (a benchmark run, a
      server, an identification) form one ``xdist_group``, so the fixture is made once on one
      worker instead of on each; the module's other tests go to whichever worker is free.
      (Tests of several modules that read one costly session fixture carry an explicit
      ``xdist_group`` of their own: ``default_benchmark``, ``validate_run``.)
    - The ``slow`` tests, and the groups that hold one, are handed out first (a stable sort:
      each keeps its place otherwise), so that no long test starts last while the other
      worker idles.
    """
    for item in items:
        if item.get_closest_marker("xdist_group") is None and _module_scoped(item):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::", 1)[0]))

    def group(item: pytest.Item) -> str | None:
        mark = item.get_closest_marker("xdist_group")
        if mark is None:
            return None
        return str(mark.args[0] if mark.args else mark.kwargs.get("name", "default"))

    slow_groups = {group(i) for i in items if i.get_closest_marker("slow")} - {None}

    def late(item: pytest.Item) -> bool:
        return not (item.get_closest_marker("slow") or group(item) in slow_groups)

    items.sort(key=late)


# --- shared set-ups ----------------------------------------------------------------------------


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


@pytest.fixture(scope="session")
def default_plant():
    """The default plant (the bundled 48 h profile, the default house and unit, 10 s)."""
    from hvaclab.plant.plant import Plant

    return Plant()


@pytest.fixture(scope="session")
def short_plant():
    """The default house and unit on the bundled profile's first 12 h."""
    from hvaclab.plant.plant import Plant
    from hvaclab.weather import tirana_2023_07

    return Plant(weather=tirana_2023_07().select(hours=12.0))


@pytest.fixture(scope="session")
def default_mpc_model(default_plant):
    """``design.mpc_model`` of the default plant, from the worker's design cache."""
    from hvaclab.design import cached_design

    return cached_design("mpc_model", default_plant).result


@pytest.fixture(scope="session")
def default_economic_models(default_plant):
    """``design.economic_models`` of the default plant, from the worker's design cache."""
    from hvaclab.design import cached_design

    return cached_design("economic_models", default_plant).result


@pytest.fixture(scope="session")
def default_benchmark():
    """``run_benchmark`` of the default scenario (the bundled 48 h after a 24 h warm-up) for
    the thermostat, the reference and the MPC: several modules check its runs."""
    from hvaclab import Scenario
    from hvaclab.bench.benchmark import run_benchmark
    from hvaclab.control import reference_id, role_id

    return run_benchmark(Scenario(), (role_id("thermostat"), reference_id(), "mpc"))
