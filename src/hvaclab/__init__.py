"""
hvaclab: a virtual lab for residential HVAC control.

Model a house and its variable-speed unit, simulate them fast and honestly, identify control
models, design On-Off, PI and model predictive controllers, and benchmark them on the same
weather::

    import hvaclab

    scenario = hvaclab.Scenario(weather=hvaclab.load_weather("tirana-2023-07"))
    result = hvaclab.run_benchmark(scenario)        # identification, every controller, KPIs
    print(result.kpi_frame()[["energy_elec", "discomfort"]])
    print(result.recommend())                       # "mpc-economic"

The public names (and ``__version__``) are looked up on first use, so ``import hvaclab`` (and
``hvaclab --help``) stays quick.
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module that defines it.
_PUBLIC = {
    "BenchmarkResult": "hvaclab.bench.benchmark",
    "CaseResult": "hvaclab.bench.case",
    "ClosedLoop": "hvaclab.sim.closed_loop",
    "ComfortBand": "hvaclab.comfort",
    "Controller": "hvaclab.control.base",
    "Design": "hvaclab.design.records",
    "ForecastSpec": "hvaclab.sim.forecast",
    "HeatPumpParams": "hvaclab.plant.heat_pump",
    "HouseParams": "hvaclab.plant.house",
    "Kpis": "hvaclab.bench.kpis",
    "Observation": "hvaclab.observation",
    "Plant": "hvaclab.plant.plant",
    "Scenario": "hvaclab.sim.scenario",
    "Weather": "hvaclab.weather.core",
    "build": "hvaclab.design.builder",
    "comfort_definition": "hvaclab.comfort",
    "load_weather": "hvaclab.weather",
    "make": "hvaclab.control.registry",
    "registered": "hvaclab.control.registry",
    "run_benchmark": "hvaclab.bench.benchmark",
    "run_case": "hvaclab.bench.case",
    "run_closed_loop": "hvaclab.sim.closed_loop",
}

__all__ = ["__version__", *sorted(_PUBLIC)]


def _version() -> str:
    """The installed distribution's version (importlib.metadata: read on first use)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("hvaclab")
    except PackageNotFoundError:  # running from a source tree without an install
        return "0.0.0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":  # looked up on first use: importlib.metadata costs ~0.1 s
        globals()[name] = value = _version()
        return value
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'hvaclab' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once imported, a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
