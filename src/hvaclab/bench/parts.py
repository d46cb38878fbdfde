"""
A long run taken part by part: its KPI columns at the plant step, everything else resampled.

A year at 10 s steps is 3.15 million rows: the plant's log alone is 557 MB and the whole result
at the plant step 0.9 GB. A long benchmark needs the plant step only for its KPIs (exact
energies, discomfort, starts, the 15 min peak) and writes the rest resampled
(:func:`hvaclab.bench.season.resample`); :class:`LongRunParts` takes the run a part at a time as
the closed loop simulates it (:meth:`hvaclab.sim.ClosedLoop.run`'s ``parts``), keeps the
columns the KPIs read (:data:`KPI_COLUMNS`) and the resampled part, and lets the plant release
the part's log. The parts are whole resampling intervals, so the resampled parts put together
are the whole run resampled, value for value, and the KPI columns are the whole run's columns.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from hvaclab.bench.season import resample
from hvaclab.errors import ConfigError
from hvaclab.plant.plant import Plant
from hvaclab.plant.result import PlantResult
from hvaclab.ranges import check_resample
from hvaclab.units import SECONDS_PER_DAY

__all__ = ["KPI_COLUMNS", "LongRunParts", "open_loop_in_parts"]

#: The plant-step columns a long run's KPIs read (:func:`hvaclab.bench.kpis.kpis`, the monthly
#: table, the weekly savings, the stored heat and the end-state run-outs).
KPI_COLUMNS = (
    "command", "running", "mode", "defrost", "temp_in", "temp_op", "temp_mass", "hum_ratio_in",
    "rel_hum_in", "power_elec", "power_cool", "power_heat", "power_defrost", "cop",
)  # fmt: skip
#: A part's length: 30 days, a whole number of any controller period or resampling step that
#: divides a day. [s]
PART_SECONDS = 30 * SECONDS_PER_DAY


class LongRunParts:
    """
    Takes a long run part by part (:class:`hvaclab.sim.closed_loop.RunParts`).

    Parameters
    ----------
    dt : float
        The plant step. [s]
    resample_step : float
        The step of the kept whole series, a whole multiple of ``dt``. [s]
    part_seconds : float, optional
        A part's length (default :data:`PART_SECONDS`), rounded to whole resampling steps (the
        closed loop makes it a whole number of controller periods too). [s]

    Attributes
    ----------
    resampled : PlantResult
        After the run: the whole run's plant result resampled to ``resample_step``
        (:func:`hvaclab.bench.season.resample_result` of the whole, value for value).
    """

    def __init__(self, dt: float, resample_step: float, part_seconds: float = PART_SECONDS):
        per = round(check_resample(resample_step, dt) / dt)
        self.dt, self.resample_step = dt, resample_step
        self.steps = max(1, round(part_seconds / dt / per)) * per
        self._kept: dict[str, np.ndarray] = {}  # the KPI columns of the whole period, filled
        self._small: list[pd.DataFrame] = []
        self._grid_exits = 0
        self._stop = 0
        self._last: PlantResult | None = None
        self.resampled: PlantResult | None = None

    def take(self, plant: Plant, first: int, stop: int) -> None:
        """The plant's steps ``first <= k < stop``, just simulated."""
        part = plant.result(steps=(first, stop))
        ts = part.timeseries
        self._small.append(resample(ts, self.dt, self.resample_step))
        if not self._kept:  # the whole period's columns at once: no copy to put parts together
            self._kept = {name: np.empty(plant.n_steps, dtype=ts[name].dtype)
                          for name in KPI_COLUMNS}  # fmt: skip
        for name, values in self._kept.items():
            values[first:stop] = ts[name].to_numpy()
        self._stop = stop
        self._grid_exits += part.grid_exits
        self._last = dataclasses.replace(part, timeseries=ts.iloc[:0])  # its final state

    def result(self, plant: Plant) -> PlantResult:
        """The run's plant result at the plant step, its KPI columns only."""
        if self._last is None:
            raise ConfigError("a run in parts ended before its first part")
        last, kept, small = self._last, self._kept, self._small
        self._kept, self._small = {}, []
        n = self._stop
        index = pd.Index(np.arange(n) * self.dt, name="time")
        frame = pd.DataFrame({name: values[:n] for name, values in kept.items()}, index=index,
                             copy=False)  # fmt: skip
        whole = dataclasses.replace(last, timeseries=frame, grid_exits=self._grid_exits)
        del kept
        self.resampled = dataclasses.replace(
            whole, timeseries=pd.concat(small) if len(small) > 1 else small[0],
            dt=self.resample_step,
        )  # fmt: skip
        return whole


def open_loop_in_parts(plant: Plant, command: float, parts: LongRunParts) -> PlantResult:
    """
    The plant under one held command over its whole period, taken in parts.

    As ``plant.run(command)`` (the same steps), without holding the whole period's log.

    Parameters
    ----------
    plant : Plant
        Reset here.
    command : float
        The command held. [-]
    parts : LongRunParts
        Takes the parts.

    Returns
    -------
    PlantResult
        ``parts.result(plant)``; ``parts.resampled`` holds the whole run resampled.
    """
    plant.reset()
    while not plant.done:
        first = plant.k
        stop = min(first + parts.steps, plant.n_steps)
        plant.advance(command, (stop - first) * plant.dt)
        parts.take(plant, first, stop)
        plant.release(stop)
    return parts.result(plant)
