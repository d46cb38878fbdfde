"""
One case: a scenario and one controller, run and scored.

:func:`run_case` is the one place where a controller's run becomes KPIs: it builds the
controller for the scenario's plant (:func:`hvaclab.design.build`), runs the warm-up and the
period in one closed loop, leaves the warm-up out, and scores the period with
:func:`hvaclab.bench.kpis.kpis`, with the heat the house stored over it (the end-state
correction's input). The benchmark runs it once per controller, a sweep once per case,
``hvaclab simulate --controller`` once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from hvaclab.bench.kpis import Kpis, kpis, stored_heat_change
from hvaclab.bench.provenance import controller_settings
from hvaclab.control.base import Controller
from hvaclab.design import Design, build
from hvaclab.errors import ConfigError
from hvaclab.home.meter import HomeKpis, home_kpis
from hvaclab.plant.plant import Plant
from hvaclab.sim import ClosedLoopResult, run_closed_loop
from hvaclab.sim.closed_loop import RunParts
from hvaclab.sim.forecast import ForecastProvider
from hvaclab.sim.home import HomeRuntime
from hvaclab.sim.scenario import Scenario

__all__ = ["CaseResult", "run_case"]


@dataclass(frozen=True, eq=False)
class CaseResult:
    """One controller's run of a scenario, and what it scored."""

    scenario: Scenario
    """The scenario run."""
    controller: str
    """Controller id."""
    run: ClosedLoopResult
    """The whole run, warm-up included (:meth:`test_run` leaves it out)."""
    kpis: Kpis
    """The KPIs of the period (the warm-up left out), with the heat stored over it."""
    heat_stored_change: float
    """Heat the house stored over the period (its end state against its start). [kWh th]"""
    design: Design | None = None
    """The design the controller was built from (None: model-free, or built by the caller)."""
    settings: dict[str, Any] = field(default_factory=dict)
    """The controller's effective settings (:func:`~hvaclab.bench.provenance.
    controller_settings`)."""
    home_kpis: HomeKpis | None = None
    """The home's KPIs of the period (:func:`~hvaclab.home.meter.home_kpis`), when the scenario
    has a home."""

    @property
    def test_run(self) -> ClosedLoopResult:
        """The run over the period, times counted from its start."""
        return self.run.since(self.scenario.warmup_seconds)

    def to_pandas(self) -> pd.DataFrame:
        """The period's time series.

        The plant's at its step, with the controller's signals held over their periods; columns
        from the glossary, index [s] from the period's start.
        """
        return self.test_run.timeseries

    def plot(self, ax=None):
        """The period's run figure; returns the Figure.

        Indoor temperature and band, command and power, as in the benchmark's run figure.
        """
        from hvaclab.report.figures import plot_plant_run

        return plot_plant_run(self.test_run.plant, band=self.scenario.score_band,
                              title=self.controller, ax=ax)  # fmt: skip


def run_case(
    scenario: Scenario,
    controller: str | Controller,
    *,
    settings: dict[str, Any] | None = None,
    plant: Plant | None = None,
    design: Design | None = None,
    provider: ForecastProvider | None = None,
    parts: RunParts | None = None,
) -> CaseResult:
    """
    Run a controller on a scenario and score the period.

    Parameters
    ----------
    scenario : Scenario
        Weather, house, unit, band, step, warm-up, forecast and seed.
    controller : str or Controller
        A registered id (built here for the scenario's plant by
        :func:`hvaclab.design.build`, its design made once per plant) or a controller
        already built.
    settings : dict, optional
        The controller's own settings (with an id only).
    plant : Plant, optional
        The scenario's plant, already built (a benchmark runs every controller on one); by
        default :meth:`Scenario.plant`. The run resets it.
    design : Design, optional
        A design to build from instead of designing on the plant (a model file).
    provider : ForecastProvider, optional
        The forecast (default :meth:`Scenario.provider`); the run resets it with the seed.
    parts : RunParts, optional
        Take the plant's series part by part as it runs (a long run:
        :class:`~hvaclab.bench.parts.LongRunParts`); the case's run then holds what they keep.

    Returns
    -------
    CaseResult
    """
    plant = plant if plant is not None else scenario.plant()
    used = design
    home = scenario.home
    if isinstance(controller, str):
        cid = controller
        objective = home.objective if home is not None else None
        built, used = build(cid, plant, settings, design=design, objective=objective,
                            **scenario.build_context())  # fmt: skip
    else:
        if settings:
            raise ConfigError("run_case: settings go with a controller id, not a controller")
        built, cid = controller, controller.id
    own = controller_settings(cid, built) if isinstance(controller, str) else {}  # before
    forecast = provider if provider is not None else scenario.provider()
    runtime = HomeRuntime(home, plant) if home is not None else None
    run = run_closed_loop(built, plant, forecast, seed=scenario.seed, home=runtime, parts=parts)
    test = run.since(scenario.warmup_seconds)
    ts = test.plant.timeseries
    change = stored_heat_change(
        ts.iloc[0], run.plant.final, plant.network, scenario.house.moisture_capacity
    )
    score = kpis(ts, plant.dt, scenario.score_band, test.controller_log,
                 heat_stored_change=change)  # fmt: skip
    scored = score_home(scenario, test, plant.dt) if home is not None else None
    return CaseResult(scenario, cid, run, score, change, used, own, scored)


def score_home(scenario: Scenario, test: ClosedLoopResult, dt: float) -> HomeKpis:
    """
    The home's KPIs of a run's test window.

    Parameters
    ----------
    scenario : Scenario
        With a home.
    test : ClosedLoopResult
        The run over the period (:meth:`CaseResult.test_run`), with its home series.
    dt : float
        Plant step. [s]
    """
    home = scenario.home
    if home is None or test.home is None:
        raise ConfigError("score_home needs a scenario and a run with a home")
    frame = test.home.assign(power_elec=test.plant.timeseries["power_elec"].to_numpy())
    battery = home.battery
    usable = battery.energy_max - battery.energy_min if battery is not None else None
    return home_kpis(frame, dt, scenario.weather.start, home.tariff, usable)
