r"""
Logs analysed with the benchmark's KPIs (``hvaclab analyze LOG``).

- **Per controller period.** The log's rows are split into periods of one controller; each is
  put on a regular 1 s grid (a power reading covers the time since the previous row, as a
  meter's mean; a temperature holds until the next row; gaps longer than :data:`MAX_GAP` are
  left out and reported as lost coverage) and scored by :func:`hvaclab.bench.kpis.kpis`, the
  benchmark's own function. What a unit does not measure (cooling power, operative
  temperature) is NaN in the KPIs it feeds.
- **Weather-normalised A/B (field data).** Each day with at least 90 % coverage run by one
  controller (at least 95 % of its time, under 5 % in fail-safe) gives its electrical energy
  :math:`E_d` [kWh] and cooling degree-hours :math:`CDH_d = \int \max(T_{out} - T_b, 0)\,dt`
  [K h]. For each controller an ordinary least-squares fit :math:`E_d = a + b\, CDH_d` gives
  95 % confidence intervals of its coefficients (Student's t) and the fit's coefficient of
  variation of the RMSE, as ASHRAE Guideline 14-2014 defines it:
  :math:`CV(RMSE) = 100\,\sqrt{\sum (E_d - \hat E_d)^2 / (n - p)} / \bar E` with
  :math:`p = 2` parameters (the guideline asks for at most 15 % on monthly and 30 % on hourly
  data). Both fits are evaluated at the mean :math:`CDH` of all days (the experiment's
  "normal" weather); the saving of the other controller against the reference (the
  registry's ``reference`` role when it is one of the two) is
  :math:`S = 1 - \hat E_B / \hat E_A`, its standard error by the delta method from the two
  predictions' standard errors, its interval with :math:`n_A + n_B - 4` degrees of freedom.

References
----------
ASHRAE Guideline 14-2014, Measurement of Energy, Demand, and Water Savings, sections 4.3 and
annex B (CV(RMSE), NMBE, the fractional savings uncertainty).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hvaclab.bench.kpis import kpis
from hvaclab.comfort import ComfortBand, default_band
from hvaclab.control import reference_id
from hvaclab.errors import ConfigError, DataError
from hvaclab.hardware.log import read_log
from hvaclab.units import JOULES_PER_KWH, SECONDS_PER_HOUR

#: Longest gap between rows that is filled (longer ones are left out of the KPIs). [s]
MAX_GAP = 60.0
#: Seconds in a day.
DAY = 86400.0
#: A day counts for the A/B fit with at least this coverage, this share of one controller and
#: at most this share in fail-safe. [-]
DAY_COVERAGE, DAY_SHARE, DAY_FAILSAFE = 0.9, 0.95, 0.05
#: Confidence level of the intervals. [-]
CONFIDENCE = 0.95


@dataclass(frozen=True)
class LogAnalysis:
    """What :func:`analyze_log` finds in a log."""

    periods: pd.DataFrame
    """One row per controller period: ``controller``, ``start`` and ``end`` [s], ``hours``,
    ``coverage`` [-], ``failsafe_hours``, ``alarms``, ``energy_meter`` [kWh] (the unit's meter,
    NaN without one), then the benchmark's KPIs (:class:`~hvaclab.bench.kpis.Kpis`)."""
    days: pd.DataFrame
    """One row per day: ``day``, ``controller``, ``energy_elec`` [kWh], ``cdh`` [K h],
    ``coverage``, ``share``, ``failsafe`` [-], ``used`` (in the A/B fit)."""
    fits: dict[str, dict[str, float]] = field(default_factory=dict)
    """Per controller: ``n``, ``intercept`` and ``slope`` with their 95 % intervals
    (``*_low``, ``*_high``), ``r2``, ``cv_rmse`` [%], ``nmbe`` [%]."""
    comparison: dict[str, Any] | None = None
    """The normalised A/B result (None with fewer than two controllers of three days each)."""
    base_temp: float = 18.0
    """Base of the degree-hours. [°C]"""
    base_search: dict[str, list[float]] | None = None
    """With ``base_temp="auto"``: the bases tried (``base``) and the pooled residual sum of
    squares of the fits at each (``sse``, kWh²)."""

    def to_dict(self) -> dict[str, Any]:
        """For ``analysis.json``."""
        return {
            "periods": self.periods.to_dict(orient="records"),
            "fits": self.fits,
            "comparison": self.comparison,
            "base_temp": self.base_temp,
            "base_search": self.base_search,
        }


def _intervals(times: np.ndarray) -> np.ndarray:
    """Time each row covers (since the previous row, capped at :data:`MAX_GAP`) [s]."""
    dt = np.diff(times, prepend=times[0] - 1.0) if times.size else times
    return np.where(dt <= MAX_GAP, dt, 0.0)


def grid(readings: pd.DataFrame) -> pd.DataFrame:
    """
    One period's readings on a regular 1 s grid, in the plant time series' columns.

    Parameters
    ----------
    readings : DataFrame
        Rows of the log (index ``time`` [s], whole seconds).

    Returns
    -------
    DataFrame
        ``power_elec`` [W], ``power_cool`` (NaN), ``temp_in``, ``temp_op`` (NaN) [°C],
        ``rel_hum_in`` [%], ``running``, ``command``; seconds in gaps longer than
        :data:`MAX_GAP` are dropped.
    """
    times = readings.index.to_numpy(dtype=float)
    full = pd.RangeIndex(int(times[0]), int(times[-1]) + 1, name="time")
    limit = int(MAX_GAP) - 1
    command = readings["command"] if "command" in readings else readings["command_sent"]
    held = (
        pd.DataFrame(
            {
                "temp_in": readings["temp_in"],
                "rel_hum_in": readings.get("rel_hum_in", pd.Series(np.nan, readings.index)),
                "running": readings.get("running", pd.Series(np.nan, readings.index)),
                "command": command,
            }
        )
        .astype(float)
        .reindex(full)
    )
    held = held.ffill(limit=limit)
    power = readings.get("power_elec", pd.Series(np.nan, readings.index)).astype(float)
    power = power.reindex(full)
    # A meter's reading covers the time since the previous one: fill backwards. The first row
    # of the period covers the second before it, which is not in the grid.
    frame = held.assign(power_elec=power.bfill(limit=limit), power_cool=np.nan, temp_op=np.nan)
    frame["running"] = frame["running"].fillna(0.0) >= 0.5
    return frame.dropna(subset=["temp_in", "power_elec"])


def _periods(readings: pd.DataFrame) -> list[pd.DataFrame]:
    named = readings[readings["controller"].notna()]
    if named.empty:
        return []
    block = (named["controller"] != named["controller"].shift()).cumsum()
    return [part for _, part in named.groupby(block, sort=True)]


def period_table(log: dict[str, pd.DataFrame], band: ComfortBand) -> pd.DataFrame:
    """The KPIs of each controller period of a log (:class:`LogAnalysis`'s ``periods``)."""
    rows = []
    readings, calls, events = log["readings"], log["calls"], log["events"]
    for part in _periods(readings):
        t0, t1 = float(part.index[0]), float(part.index[-1])
        cid = str(part["controller"].iloc[0])
        frame = grid(part)
        if len(frame) < 2:
            continue
        in_calls = calls[(calls.index >= t0) & (calls.index <= t1)]
        k = kpis(frame, 1.0, band, controller_log=in_calls if len(in_calls) else None)
        covered = _intervals(part.index.to_numpy(dtype=float))
        failsafe = float(covered[(part["mode"] == "failsafe").to_numpy()].sum())
        meter = part["energy_elec"].dropna() if "energy_elec" in part else pd.Series(dtype=float)
        alarms = events[(events["kind"] == "alarm") & (events["time"] >= t0)
                        & (events["time"] <= t1)]  # fmt: skip
        rows.append(
            {
                "controller": cid,
                "start": t0,
                "end": t1 + 1.0,
                "hours": (t1 + 1.0 - t0) / SECONDS_PER_HOUR,
                "coverage": len(frame) / (t1 + 1.0 - t0),
                "failsafe_hours": failsafe / SECONDS_PER_HOUR,
                "alarms": len(alarms),
                "energy_meter": (meter.iloc[-1] - meter.iloc[0]) / 1000.0 if len(meter) > 1
                else math.nan,
                **k.to_dict(),
            }
        )  # fmt: skip
    return pd.DataFrame(rows)


def day_table(readings: pd.DataFrame, base_temp: float = 18.0) -> pd.DataFrame:
    """Daily energy and cooling degree-hours of a log (:class:`LogAnalysis`'s ``days``)."""
    if readings.empty:
        return pd.DataFrame(columns=["day", "controller", "energy_elec", "cdh", "coverage",
                                     "share", "failsafe", "used"])  # fmt: skip
    times = readings.index.to_numpy(dtype=float)
    covered = _intervals(times)
    power = readings["power_elec"].to_numpy(dtype=float)
    temp_out = readings["temp_out"].to_numpy(dtype=float)
    frame = pd.DataFrame(
        {
            "day": np.floor(times / DAY).astype(int),
            "covered": covered,
            "energy": np.where(np.isfinite(power), power, 0.0) * covered / JOULES_PER_KWH,
            "cdh": np.clip(np.nan_to_num(temp_out - base_temp), 0.0, None)
            * covered
            / SECONDS_PER_HOUR,
            "controller": readings["controller"].fillna("").to_numpy(),
            "failsafe": (readings["mode"] == "failsafe").to_numpy() * covered,
        }
    )
    rows = []
    for day, part in frame.groupby("day"):
        shares = part.groupby("controller")["covered"].sum()
        top = str(shares.idxmax())
        total = float(part["covered"].sum())
        coverage = total / DAY
        share = float(shares.max()) / total if total > 0 else 0.0
        failsafe = float(part["failsafe"].sum()) / total if total > 0 else 1.0
        # Energy scaled to the whole day when a few rows are missing.
        energy = float(part["energy"].sum()) / coverage if coverage > 0 else math.nan
        rows.append(
            {
                "day": int(day), "controller": top, "energy_elec": energy,
                "cdh": float(part["cdh"].sum()) / coverage if coverage > 0 else math.nan,
                "coverage": coverage, "share": share, "failsafe": failsafe,
                "used": bool(top and coverage >= DAY_COVERAGE and share >= DAY_SHARE
                             and failsafe <= DAY_FAILSAFE),
            }
        )  # fmt: skip
    return pd.DataFrame(rows)


def daily_cdh(readings: pd.DataFrame, base_temp: float) -> np.ndarray:
    """Each day's cooling degree-hours at a base, scaled to the whole day [K h].

    Scaled as :func:`day_table` does (its ``cdh`` column, in its order).
    """
    times = readings.index.to_numpy(dtype=float)
    covered = _intervals(times)
    temp_out = readings["temp_out"].to_numpy(dtype=float)
    day = np.floor(times / DAY).astype(int)
    _, index = np.unique(day, return_inverse=True)
    cdh = np.bincount(index, np.clip(np.nan_to_num(temp_out - base_temp), 0.0, None) * covered)
    coverage = np.bincount(index, covered) / DAY
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(coverage > 0, cdh / SECONDS_PER_HOUR / coverage, np.nan)


#: Bases tried by ``base_temp="auto"`` (a variable-base degree-day search). [°C]
BASE_GRID = tuple(float(b) for b in np.arange(10.0, 30.01, 0.5))


def best_base(readings: pd.DataFrame, days: pd.DataFrame) -> tuple[float, dict[str, list[float]]]:
    """
    The base of the degree-hours at which the controllers' daily fits leave the least residual.

    The least squared residual in total: the variable-base degree-day method, one base for all
    controllers, the building's balance point as the data show it.

    Returns
    -------
    base, search : float, dict
        The base [°C]; the bases tried and the pooled SSE at each (NaN where a fit fails).
    """
    sse = []
    for base in BASE_GRID:
        trial = days.assign(cdh=daily_cdh(readings, base))
        try:
            fits, _ = compare(trial)
        except DataError:
            fits = {}
        total = sum(f["s"] ** 2 * (f["n"] - 2) for f in fits.values())
        sse.append(total if len(fits) >= 2 else math.nan)
    values = np.array(sse)
    if np.all(np.isnan(values)):
        raise DataError("no base gives a fit of daily energy for two controllers")
    return BASE_GRID[int(np.nanargmin(values))], {"base": list(BASE_GRID), "sse": sse}


def fit_daily(cdh: np.ndarray, energy: np.ndarray) -> dict[str, float]:
    """
    Ordinary least squares of daily energy on cooling degree-hours.

    The statistics are ASHRAE Guideline 14's.

    Parameters
    ----------
    cdh : array
        Cooling degree-hours of each day. [K h]
    energy : array
        Electrical energy of each day. [kWh]

    Returns
    -------
    dict
        ``n``, ``intercept`` [kWh/day], ``slope`` [kWh/(K h)] and their 95 % intervals,
        ``r2``, ``cv_rmse`` and ``nmbe`` [%], ``s`` (the residual standard error [kWh]),
        ``x_mean``, ``sxx`` (for predictions).
    """
    from scipy import stats

    x, y = np.asarray(cdh, dtype=float), np.asarray(energy, dtype=float)
    n, p = x.size, 2
    if n < p + 1:
        raise DataError(f"a fit of daily energy needs at least {p + 1} days, got {n}")
    x_mean = float(x.mean())
    sxx = float(np.sum((x - x_mean) ** 2))
    if sxx <= 0.0:
        raise DataError("the days' cooling degree-hours do not vary: no slope can be fitted")
    slope = float(np.sum((x - x_mean) * (y - y.mean())) / sxx)
    intercept = float(y.mean() - slope * x_mean)
    resid = y - (intercept + slope * x)
    sse = float(np.sum(resid**2))
    s = math.sqrt(sse / (n - p))
    t = float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - p))
    se_slope = s / math.sqrt(sxx)
    se_intercept = s * math.sqrt(1.0 / n + x_mean**2 / sxx)
    sst = float(np.sum((y - y.mean()) ** 2))
    return {
        "n": n,
        "intercept": intercept,
        "intercept_low": intercept - t * se_intercept,
        "intercept_high": intercept + t * se_intercept,
        "slope": slope,
        "slope_low": slope - t * se_slope,
        "slope_high": slope + t * se_slope,
        "r2": 1.0 - sse / sst if sst > 0 else math.nan,
        "cv_rmse": 100.0 * s / float(y.mean()),
        "nmbe": 100.0 * float(resid.sum()) / ((n - p) * float(y.mean())),
        "s": s,
        "x_mean": x_mean,
        "sxx": sxx,
    }


def _predict(fit: dict[str, float], x0: float) -> tuple[float, float]:
    """A fit's mean daily energy at ``x0`` and its standard error."""
    value = fit["intercept"] + fit["slope"] * x0
    se = fit["s"] * math.sqrt(1.0 / fit["n"] + (x0 - fit["x_mean"]) ** 2 / fit["sxx"])
    return value, se


def compare(days: pd.DataFrame) -> tuple[dict[str, dict[str, float]], dict[str, Any] | None]:
    """The per-controller fits of the used days and the normalised saving (module docstring)."""
    from scipy import stats

    used = days[days["used"]] if len(days) else days
    fits = {}
    for cid, part in used.groupby("controller"):
        if len(part) >= 3 and part["cdh"].nunique() > 1:
            fits[str(cid)] = fit_daily(part["cdh"].to_numpy(), part["energy_elec"].to_numpy())
    if len(fits) < 2:
        return fits, None
    ids = sorted(fits)
    ref = reference_id()
    a = ref if ref in fits else ids[0]
    b = next(c for c in ids if c != a)
    x0 = float(used[used["controller"].isin([a, b])]["cdh"].mean())
    ea, sa = _predict(fits[a], x0)
    eb, sb = _predict(fits[b], x0)
    saving = 1.0 - eb / ea
    se = (eb / ea) * math.sqrt((sb / eb) ** 2 + (sa / ea) ** 2)
    dof = fits[a]["n"] + fits[b]["n"] - 4
    t = float(stats.t.ppf(0.5 + CONFIDENCE / 2, dof))
    se_diff = math.sqrt(sa**2 + sb**2)
    comparison = {
        "reference": a,
        "other": b,
        "cdh_normal": x0,
        "energy_reference": ea,
        "energy_other": eb,
        "saving_kwh_per_day": ea - eb,
        "saving_kwh_per_day_low": ea - eb - t * se_diff,
        "saving_kwh_per_day_high": ea - eb + t * se_diff,
        "saving_pct": 100.0 * saving,
        "saving_pct_low": 100.0 * (saving - t * se),
        "saving_pct_high": 100.0 * (saving + t * se),
        "confidence": CONFIDENCE,
        "days_reference": int(fits[a]["n"]),
        "days_other": int(fits[b]["n"]),
    }
    return fits, comparison


def analyze_log(
    path: str | Path, *, band: ComfortBand | None = None, base_temp: float | str = 18.0
) -> LogAnalysis:
    """
    KPIs per controller period and the weather-normalised comparison of a log.

    Parameters
    ----------
    path : path-like
        The SQLite log of ``hvaclab run``.
    band : ComfortBand, optional
        Comfort definition (default: the study's).
    base_temp : float or "auto", default 18
        Base of the cooling degree-hours [°C]; ``"auto"``: the base of :func:`best_base`
        (the intervals then do not carry the uncertainty of that choice).

    Raises
    ------
    InputFileError
        The file is missing or not a log.
    DataError
        The log has no readings.
    """
    log = read_log(path)
    if log["readings"].empty:
        raise DataError(f"{path}: the log has no readings")
    band = band or default_band()
    periods = period_table(log, band)
    search = None
    if base_temp == "auto":
        days = day_table(log["readings"], 18.0)
        base_temp, search = best_base(log["readings"], days)
        days = days.assign(cdh=daily_cdh(log["readings"], base_temp))
    elif isinstance(base_temp, str):
        raise ConfigError(f"--base {base_temp!r}: a temperature in °C or auto")
    else:
        days = day_table(log["readings"], base_temp)
    fits, comparison = compare(days)
    return LogAnalysis(periods, days, fits, comparison, float(base_temp), search)


def format_analysis(result: LogAnalysis) -> str:
    """A short text summary (the command's output)."""
    lines = ["controller periods:"]
    header = (f"  {'controller':30s} {'hours':>7s} {'cover':>6s} {'energy kWh':>10s} "
              f"{'discomfort K h':>14s} {'starts':>6s} {'fail-safe h':>11s} "
              f"{'alarms':>6s}")  # fmt: skip
    lines.append(header)
    for row in result.periods.to_dict(orient="records"):
        lines.append(
            f"  {row['controller']:30s} {row['hours']:7.2f} {row['coverage']:6.1%} "
            f"{row['energy_elec']:10.3f} {row['discomfort']:14.3f} "
            f"{row['compressor_starts']:6d} {row['failsafe_hours']:11.2f} {row['alarms']:6d}"
        )
    for cid, fit in result.fits.items():
        lines.append(
            f"fit {cid}: E = {fit['intercept']:.2f} + {fit['slope']:.4f} CDH kWh/day "
            f"(n = {fit['n']}, R2 = {fit['r2']:.2f}, CV(RMSE) = {fit['cv_rmse']:.1f} %)"
        )
    c = result.comparison
    if c is not None:
        lines.append(
            f"normalised at {c['cdh_normal']:.0f} K h/day (base {result.base_temp:g} °C"
            f"{', the best fit' if result.base_search else ''}): "
            f"{c['other']} saves {c['saving_pct']:.1f} % "
            f"[{c['saving_pct_low']:.1f}, {c['saving_pct_high']:.1f}] against {c['reference']} "
            f"({c['saving_kwh_per_day']:.2f} kWh/day, {c['confidence']:.0%} interval)"
        )
    else:
        lines.append("no A/B comparison: it needs two controllers with three full days each")
    return "\n".join(lines)
