"""
Key performance indicators of a closed-loop run, as pure functions of its time series.

Definitions follow BOPTEST (REFERENCE section 7) where it has one: integrals by the trapezoid
rule from the start of the run (no warm-up), discomfort in K h outside the comfort band,
peak demand as the highest 15-minute average. The study's own figures (mean electrical power,
mean indoor temperature, mean cooling) are included so its Table 4 can be compared.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hvaclab.control.base import ComfortBand

#: Unit of each KPI (the glossary's conventions: kWh, kW, °C, K h, %).
KPI_UNITS = {
    "energy_elec": "kWh",
    "energy_cool": "kWh",
    "power_elec_mean": "kW",
    "power_cool_mean": "kW",
    "temp_in_mean": "°C",
    "discomfort": "K h",
    "discomfort_hot": "K h",
    "discomfort_cold": "K h",
    "violation_max": "K",
    "time_in_band": "%",
    "power_elec_peak_15min": "kW",
    "compressor_starts": "-",
    "speed_travel": "-",
    "cop_mean": "-",
    "solve_time_us_p50": "us",
    "solve_time_us_p99": "us",
}
#: KPIs that measure the computer, not the controller (left out of reproducibility checks).
TIMING_KPIS = ("solve_time_us_p50", "solve_time_us_p99")
SECONDS_PER_HOUR = 3600.0
JOULES_PER_KWH = 3.6e6
PEAK_WINDOW = 900.0


def _trapezoid(values: np.ndarray, dt: float) -> float:
    return float(np.trapezoid(values, dx=dt)) if values.size > 1 else 0.0


def discomfort(temp_in, band: ComfortBand, dt: float) -> tuple[float, float]:
    """
    Degree-hours above and below the comfort band (trapezoid rule).

    Parameters
    ----------
    temp_in : array
        Indoor temperature, regularly sampled. [°C]
    band : ComfortBand
        Comfort limits.
    dt : float
        Sample spacing. [s]

    Returns
    -------
    hot, cold : float
        [K h]
    """
    t = np.asarray(temp_in, dtype=float)
    hot = _trapezoid(np.clip(t - band.upper, 0.0, None), dt) / SECONDS_PER_HOUR
    cold = _trapezoid(np.clip(band.lower - t, 0.0, None), dt) / SECONDS_PER_HOUR
    return hot, cold


def peak_demand(power_elec, dt: float, window: float = PEAK_WINDOW, times=None) -> float:
    """
    Highest mean electrical demand over consecutive ``window``-second bins from the start
    (BOPTEST's ``pele_tot`` before its division by the floor area).

    Parameters
    ----------
    power_elec : array
        Electrical power, one value per step. [W]
    dt : float
        Step. [s]
    window : float, default 900
        Bin length. [s]
    times : array, optional
        Step start times [s] (default ``k * dt``); bins are counted from the first.

    Returns
    -------
    float
        [kW]
    """
    p = np.asarray(power_elec, dtype=float)
    if p.size == 0:
        return 0.0
    t = np.arange(p.size) * dt if times is None else np.asarray(times, dtype=float)
    bins = np.floor((t - t[0]) / window + 1e-9).astype(int)
    sums = np.bincount(bins, weights=p)
    counts = np.bincount(bins)
    return float(np.max(sums[counts > 0] / counts[counts > 0]) / 1e3)


def compressor_starts(running) -> int:
    """Number of off-to-on transitions (a unit running at the first sample counts once)."""
    r = np.asarray(running).astype(bool)
    return int(r[0]) + int(np.sum(~r[:-1] & r[1:])) if r.size else 0


def kpis(
    timeseries: pd.DataFrame,
    dt: float,
    band: ComfortBand | None = None,
    controller_log: pd.DataFrame | None = None,
) -> dict[str, float]:
    """
    All KPIs of one run.

    Parameters
    ----------
    timeseries : DataFrame
        The plant time series (glossary columns, one row per plant step: states at the step
        start, powers averaged over the step).
    dt : float
        Plant step. [s]
    band : ComfortBand, optional
        Comfort band (default 24-27 °C).
    controller_log : DataFrame, optional
        The controller's log (``solve_time_us`` per call) for the solve-time KPIs.

    Returns
    -------
    dict
        One value per key of :data:`KPI_UNITS` (solve times NaN without a log).

    Notes
    -----
    Powers are step averages, so energies are exact sums; temperatures are samples, so their
    integrals use the trapezoid rule, as BOPTEST does.
    """
    band = band or ComfortBand()
    ts = timeseries
    p = ts["power_elec"].to_numpy()
    q = ts["power_cool"].to_numpy()
    temp = ts["temp_in"].to_numpy()
    e_elec = float(p.sum() * dt / JOULES_PER_KWH)
    e_cool = float(q.sum() * dt / JOULES_PER_KWH)
    hot, cold = discomfort(temp, band, dt)
    outside = np.maximum(temp - band.upper, band.lower - temp)
    command = ts["command"].to_numpy()
    out = {
        "energy_elec": e_elec,
        "energy_cool": e_cool,
        "power_elec_mean": float(p.mean() / 1e3),
        "power_cool_mean": float(q.mean() / 1e3),
        "temp_in_mean": float(temp.mean()),
        "discomfort": hot + cold,
        "discomfort_hot": hot,
        "discomfort_cold": cold,
        "violation_max": float(max(outside.max(), 0.0)),
        "time_in_band": float(100.0 * np.mean(outside <= 0.0)),
        "power_elec_peak_15min": peak_demand(p, dt),
        "compressor_starts": float(compressor_starts(ts["running"].to_numpy())),
        "speed_travel": float(np.abs(np.diff(command)).sum()),
        "cop_mean": e_cool / e_elec if e_elec > 0 else float("nan"),
        "solve_time_us_p50": float("nan"),
        "solve_time_us_p99": float("nan"),
    }
    if controller_log is not None and "solve_time_us" in controller_log:
        times = controller_log["solve_time_us"].to_numpy()
        out["solve_time_us_p50"] = float(np.percentile(times, 50))
        out["solve_time_us_p99"] = float(np.percentile(times, 99))
    return out
