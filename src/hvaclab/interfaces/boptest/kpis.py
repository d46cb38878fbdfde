"""
``GET /kpi`` of one ``residential_cooling`` test: BOPTEST's core KPIs from ``start_time``.

They are accumulated over the test's plant windows.

The indicators are :mod:`hvaclab.bench.kpis`' definitions: each window's degree-hours are
:func:`~hvaclab.bench.kpis.discomfort` (the trapezoid continued from the step before the
window), its energy :func:`~hvaclab.bench.kpis.energy`, its peak bins
:data:`~hvaclab.bench.kpis.PEAK_WINDOW` long from ``start_time``. A passed window leaves its
sums (degree-hours, energy, energy per hour of the price table, power sums and counts per
peak bin), so a test over a year keeps no 10 s log; the sums give
:func:`~hvaclab.bench.kpis.boptest_kpis` of the one plant's series to rounding (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hvaclab.bench.kpis import PEAK_WINDOW, discomfort, energy
from hvaclab.comfort import ComfortBand
from hvaclab.interfaces.boptest.data import TestCaseData
from hvaclab.interfaces.boptest.scenario import EMISSION_FACTOR
from hvaclab.interfaces.boptest.window import Window
from hvaclab.units import JOULES_PER_KWH, WATTS_PER_KW

#: KPI names of ``GET /kpi`` with their units (BOPTEST's core KPIs).
KPI_UNITS = {
    "tdis_tot": "K h",
    "idis_tot": "ppm h",
    "ener_tot": "kWh/m2",
    "cost_tot": "EUR/m2",
    "emis_tot": "kgCO2/m2",
    "pele_tot": "kW/m2",
    "pgas_tot": "kW/m2",
    "pdih_tot": "kW/m2",
    "time_rat": "-",
}


@dataclass
class KpiPart:
    """What the KPIs need from one window's steps after ``start_time``."""

    hot: float
    cold: float
    """Degree-hours above and below the band, the trapezoid from the step before. [K h]"""
    energy: float
    """[kWh]"""
    first_hour: int
    hourly: np.ndarray
    """Energy in each hour of the price table from ``first_hour``. [J]"""
    first_bin: int
    bin_sums: np.ndarray
    bin_counts: np.ndarray
    """Sums of the step powers [W] and step counts in the peak bins from ``first_bin``."""
    last: float
    """The band's temperature at the window's last step. [°C]"""


class KpiAccumulator:
    """
    The KPI sums of one test from ``start_time``.

    Parameters
    ----------
    data : TestCaseData
        The test case (its plant step, price table and floor area).
    band : ComfortBand
        The comfort bounds of ``tdis_tot``, on the band's temperature.
    t0 : float
        Start of the test's first window (the warm-up's start). [s]
    k_start : int
        The plant step of ``start_time``, counted from ``t0``. [-]
    """

    def __init__(self, data: TestCaseData, band: ComfortBand, t0: float, k_start: int):
        self.data, self.band = data, band
        self.t0, self.k_start = t0, k_start
        self.parts: list[KpiPart] = []
        """The sums of passed windows."""
        self._ratio_sum, self._ratio_count = 0.0, 0

    def control_gap(self, seconds: float, step: float) -> None:
        """
        Count a gap between advances for ``time_rat``.

        Parameters
        ----------
        seconds : float
            Wall time from the end of one advance to the start of the next (the controller's
            computation and the exchange). [s]
        step : float
            The control step. [s]
        """
        self._ratio_sum += seconds / max(step, 1e-9)
        self._ratio_count += 1

    def part(self, w: Window) -> KpiPart | None:
        """The KPI sums of window ``w``'s steps from ``start_time`` on (None if none)."""
        dt = self.data.dt
        first = max(self.k_start - w.base, 0)
        k = w.plant.k
        if k <= first:
            return None
        if self.band.column == "temp_in":  # the two series alone, without the time series
            trace = w.plant.trace(first)
            temp, power = trace["temp_in"][:-1], trace["power_elec"]
        else:
            ts = w.timeseries()
            temp = ts[self.band.column].to_numpy()[first:k]
            power = ts["power_elec"].to_numpy()[first:k]
        steps = w.base + np.arange(first, k)
        if w.base + first > self.k_start and self.parts:  # the trapezoid from before
            temp_trapezoid = np.concatenate([[self.parts[-1].last], temp])
        else:
            temp_trapezoid = temp
        hot, cold = discomfort(temp_trapezoid, self.band, dt)
        hours = self.data.price_hours(self.t0 + (steps + 0.5) * dt)
        bins = np.floor((steps - self.k_start) * dt / PEAK_WINDOW + 1e-9).astype(int)
        return KpiPart(
            hot=hot,
            cold=cold,
            energy=energy(power, dt),
            first_hour=int(hours[0]),
            hourly=np.bincount(hours - hours[0], weights=power * dt),
            first_bin=int(bins[0]),
            bin_sums=np.bincount(bins - bins[0], weights=power),
            bin_counts=np.bincount(bins - bins[0]),
            last=float(temp[-1]),
        )

    def keep(self, w: Window) -> None:
        """Keep the sums of window ``w``, which the test is leaving."""
        part = self.part(w)
        if part is not None:
            self.parts.append(part)

    def totals(self, w: Window, price: str) -> dict[str, float | None]:
        """
        BOPTEST's core KPIs (:data:`KPI_UNITS`) over the passed windows and the current one.

        The current window is ``w``.

        Parameters
        ----------
        w : Window
            The current window.
        price : str
            The ``electricity_price`` scenario the whole test is priced at.

        Returns
        -------
        dict
            See Notes.

        Notes
        -----
        ``tdis_tot``: trapezoid integral of the distance outside [LowerSetp, UpperSetp] [K h]
        (hvaclab's :func:`~hvaclab.bench.kpis.discomfort`); ``ener_tot``: electrical energy
        over the floor area [kWh/m2], the exact integral of the step-average powers;
        ``cost_tot``: the energy of each plant step at the scenario's price then [EUR/m2];
        ``emis_tot``: ``ener_tot`` times :data:`~.scenario.EMISSION_FACTOR`; ``pele_tot``:
        highest mean power over 15-minute bins from ``start_time`` [kW/m2]; ``time_rat``: mean
        wall time between advances over the control step (None before the second advance);
        ``idis_tot`` is 0 (no CO2 model); ``pgas_tot``, ``pdih_tot`` are None (no gas, no
        district heating), as BOPTEST reports them. Passed windows count through their sums
        (each window's trapezoid starts from the step before it), as over one plant.
        """
        out: dict[str, float | None] = dict.fromkeys(KPI_UNITS, 0.0)
        out["pgas_tot"] = out["pdih_tot"] = None
        count = self._ratio_count
        out["time_rat"] = self._ratio_sum / count if count else None
        parts = list(self.parts)
        live = self.part(w)
        if live is not None:
            parts.append(live)
        if not parts:
            return out
        area = self.data.area
        e = sum(p.energy for p in parts)
        table = self.data.price_table(price)
        cost = sum(
            float(np.dot(p.hourly, table[p.first_hour : p.first_hour + p.hourly.size]))
            for p in parts
        )
        n_bins = max(p.first_bin + p.bin_sums.size for p in parts)
        sums, counts = np.zeros(n_bins), np.zeros(n_bins)
        for p in parts:
            sums[p.first_bin : p.first_bin + p.bin_sums.size] += p.bin_sums
            counts[p.first_bin : p.first_bin + p.bin_counts.size] += p.bin_counts
        filled = counts > 0
        peak = float(np.max(sums[filled] / counts[filled])) / WATTS_PER_KW
        out.update(
            {
                "tdis_tot": sum(p.hot + p.cold for p in parts),
                "idis_tot": 0.0,
                "ener_tot": e / area,
                "cost_tot": cost / JOULES_PER_KWH / area,
                "emis_tot": e * EMISSION_FACTOR / area,
                "pele_tot": peak / area,
            }
        )
        return out
