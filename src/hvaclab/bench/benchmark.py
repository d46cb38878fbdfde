"""
The benchmark: identify the control models on the plant, run every controller on the same
weather, and compute their KPIs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from hvaclab.bench.config import BenchmarkConfig
from hvaclab.bench.kpis import kpis
from hvaclab.errors import ConfigError

#: The study's six controllers, then hvaclab's own.
STUDY_CONTROLLERS = (
    "on-off",
    "pi-hysteresis",
    "pi-variable-setpoint",
    "pi-variable-setpoint-gradient",
    "mpc",
    "mpc-gradient",
)
DEFAULT_CONTROLLERS = (*STUDY_CONTROLLERS, "mpc-economic")
#: Shortest benchmark period: the identification runs need several command levels. [h]
MIN_HOURS = 6.0
#: The study's Table 4: mean electrical power [kW], mean indoor temperature [°C], mean
#: cooling [kW] per controller (seed section 6; its power column looks mis-scaled against its
#: cooling column, so compare ratios).
STUDY_TABLE_4 = {
    "on-off": (0.0502, 26.24, 0.9338),
    "pi-hysteresis": (0.0381, 26.03, 0.9117),
    "pi-variable-setpoint": (0.0732, 26.085, 1.5164),
    "pi-variable-setpoint-gradient": (0.0596, 26.67, 1.1593),
    "mpc": (0.0305, 26.83, 1.0976),
    "mpc-gradient": (0.0270, 26.99, 0.9811),
}


@dataclass(frozen=True)
class BenchmarkResult:
    """Everything the benchmark computed."""

    runs: dict
    """:class:`~hvaclab.sim.ClosedLoopResult` per controller id."""
    kpis: dict
    """KPIs per controller id (see :data:`hvaclab.bench.kpis.KPI_UNITS`)."""
    identification: object
    """The study's identification (:class:`~hvaclab.ident.pipeline.IdentificationResult`)."""
    config: BenchmarkConfig
    """Plant and controller settings."""
    weather: object
    """The weather period."""
    forecast: str
    """Forecast spelling."""
    seed: int
    """Seed of the noisy forecast."""
    extras: dict = field(default_factory=dict)
    """Identification figures of the MPC models (FIT of the economic model, ...)."""


def parse_controllers(spec: str | None) -> tuple[str, ...]:
    """``"on-off,mpc"`` -> ids, checked against the registry (default: all seven)."""
    from hvaclab.control import registered

    if spec is None or spec.strip() == "":
        return DEFAULT_CONTROLLERS
    ids = tuple(s.strip() for s in spec.split(",") if s.strip())
    unknown = [i for i in ids if i not in registered()]
    if unknown:
        raise ConfigError(
            f"unknown controller(s) {', '.join(unknown)}; expected ids from "
            f"{', '.join(registered())}"
        )
    if len(set(ids)) != len(ids):
        raise ConfigError(f"controller list {spec!r} names an id twice")
    return ids


def make_controller(cid: str, config: BenchmarkConfig, models: dict):
    """
    A controller for a benchmark or sweep case: its settings from the config, the comfort
    band where it uses one, and the models identified on the case's plant for the MPCs
    (``models["mpc"]``: StateSpaceModel; ``models["economic"]``: (model, power model)).
    """
    from hvaclab.control import make

    settings = dict(config.controllers.get(cid, {}))
    command_min = config.heat_pump.command_min  # the unit's, for every controller that modulates
    if cid in ("mpc", "mpc-gradient"):
        settings.setdefault("band", config.band)
        settings.setdefault("model", models["mpc"])
        settings.setdefault("mv_min", command_min)
    elif cid == "mpc-economic":
        settings.setdefault("band", config.band)
        settings.setdefault("models", models["economic"])
        settings.setdefault("command_min", command_min)
    elif cid in ("pi-variable-setpoint", "pi-variable-setpoint-gradient"):
        settings.setdefault("band", config.band)
    if cid.startswith("pi-"):
        settings.setdefault("command_min", command_min)
    return make(cid, **settings)


def run_benchmark(
    weather=None,
    config: BenchmarkConfig | None = None,
    controllers=DEFAULT_CONTROLLERS,
    forecast: str = "perfect",
    seed: int = 0,
    dt: float = 10.0,
    progress: Callable[[str], None] | None = None,
) -> BenchmarkResult:
    """
    Identify, then run each controller on the same plant and weather.

    Parameters
    ----------
    weather : Weather, optional
        Default: the bundled ``tirana-2023-07``.
    config : BenchmarkConfig, optional
        House, unit, comfort band and controller settings.
    controllers : sequence of str
        Controller ids.
    forecast : str
        ``perfect``, ``persistence`` or ``noisy:RMSE`` (seeded with ``seed``).
    seed : int
    dt : float
        Plant step. [s]
    progress : callable, optional
        Called with a short label after each stage.

    Returns
    -------
    BenchmarkResult
    """
    from hvaclab.control.economic import economic_models
    from hvaclab.ident.pipeline import identify
    from hvaclab.plant.plant import Plant
    from hvaclab.sim import forecast_provider, run_closed_loop
    from hvaclab.weather import tirana_2023_07

    config = config or BenchmarkConfig()
    weather = weather if weather is not None else tirana_2023_07()
    if weather.duration < MIN_HOURS * 3600.0 - 1e-6:
        raise ConfigError(
            f"a benchmark needs at least {MIN_HOURS:g} h of weather (the models are identified "
            f"on the period); got {weather.duration / 3600.0:g} h"
        )
    tick = progress or (lambda label: None)
    provider = forecast_provider(forecast, weather, seed=seed)
    plant = Plant(config.house, config.heat_pump, weather, dt=dt)
    # The study's identification (its Table 2 and figures), then the models the MPCs use:
    # PRBS data for the study's MPC, multi-level data with off periods for mpc-economic.
    study = identify(signal="step", plant=plant)
    tick("identification (study)")
    models = {}
    if {"mpc", "mpc-gradient"} & set(controllers):
        models["mpc"] = identify(signal="prbs", plant=plant).system
        tick("identification (mpc)")
    extras = {}
    if "mpc-economic" in controllers:
        model, power, fit = economic_models(plant)
        models["economic"] = (model, power)
        extras["economic_fit_test_pct"] = fit
        tick("identification (mpc-economic)")
    runs, table = {}, {}
    for cid in controllers:
        controller = make_controller(cid, config, models)
        run = run_closed_loop(controller, plant, provider, seed=seed)
        runs[cid] = run
        table[cid] = kpis(run.plant.timeseries, plant.dt, config.band, run.controller_log)
        tick(cid)
    return BenchmarkResult(
        runs=runs, kpis=table, identification=study, config=config, weather=weather,
        forecast=forecast, seed=seed, extras=extras,
    )  # fmt: skip
