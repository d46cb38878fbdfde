"""
Key performance indicators of a closed-loop run, as pure functions of its time series.

Definitions follow BOPTEST (REFERENCE section 7) where it has one: integrals by the trapezoid
rule from the start of the run (no warm-up), discomfort in K h outside the comfort band,
peak demand as the highest 15-minute average. The study's own figures (mean electrical power,
mean indoor temperature, mean cooling) are included so its Table 4 can be compared.

A run whose unit heats is split by the unit's mode at each step (the time series' ``mode``):
heat delivered and cooling delivered, the electricity of each mode's steps (standby and the
crankcase heater count to the mode the valve is in), the seasonal COP of each, the heat that
defrosts put into the outdoor coil, and the changes of mode. Too warm and too cold are the
degree-hours above and below the band (``discomfort_hot``, ``discomfort_cold``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
import pandas as pd

from hvaclab.comfort import ComfortBand, default_band
from hvaclab.units import JOULES_PER_KWH, SECONDS_PER_HOUR, WATTS_PER_KW

#: Window of the peak-demand KPI (BOPTEST: 15-minute bins from the start). [s]
PEAK_WINDOW = 900.0
NAN = float("nan")


def _kpi(unit: str, doc: str, **default: Any) -> Any:
    return field(metadata={"unit": unit, "doc": doc}, **default)


@dataclass(frozen=True)
class Kpis:
    """The indicators of one closed-loop run (:func:`kpis`); units in each field's metadata."""

    energy_elec: float = _kpi("kWh", "electrical energy")
    energy_cool: float = _kpi("kWh", "cooling delivered, sensible + latent, in cooling mode")
    power_elec_mean: float = _kpi("kW", "mean electrical power")
    power_cool_mean: float = _kpi("kW", "mean cooling power")
    temp_in_mean: float = _kpi("°C", "mean indoor air temperature")
    temp_op_mean: float = _kpi("°C", "mean operative temperature (ISO 13790 eq. C.12)")
    discomfort: float = _kpi("K h", "degree-hours outside the comfort band, on its basis")
    discomfort_hot: float = _kpi("K h", "degree-hours above the band")
    discomfort_cold: float = _kpi("K h", "degree-hours below the band")
    violation_max: float = _kpi("K", "largest distance outside the band")
    time_in_band: float = _kpi("%", "share of samples inside the band")
    hours_rh_above_60: float = _kpi("h", "time with indoor relative humidity above 60 %")
    hours_rh_above_70: float = _kpi("h", "time with indoor relative humidity above 70 %")
    power_elec_peak_15min: float = _kpi("kW", "highest 15-minute mean electrical power")
    compressor_starts: int = _kpi("-", "off-to-on transitions")
    speed_travel: float = _kpi("-", "sum of absolute command changes")
    cop_mean: float = _kpi("-", "(energy_cool + energy_heat) / energy_elec")
    cop_p10: float = _kpi("-", "10th percentile of the COP while running")
    cop_p90: float = _kpi("-", "90th percentile of the COP while running")
    heat_stored_change: float = _kpi(
        "kWh", "heat stored in the house over the period, end minus start (thermal; NaN unknown)"
    )
    solve_time_us_p50: float = _kpi("us", "median wall time of a controller call")
    solve_time_us_p99: float = _kpi("us", "99th percentile of the controller call time")
    energy_heat: float = _kpi("kWh", "heat delivered in heating mode (defrosts' cold counted)",
                              default=0.0)  # fmt: skip
    energy_elec_cool: float = _kpi("kWh", "electrical energy of the steps in cooling mode",
                                   default=0.0)  # fmt: skip
    energy_elec_heat: float = _kpi("kWh", "electrical energy of the steps in heating mode",
                                   default=0.0)  # fmt: skip
    cop_cool: float = _kpi("-", "energy_cool / energy_elec_cool (seasonal COP cooling)",
                           default=float("nan"))  # fmt: skip
    cop_heat: float = _kpi("-", "energy_heat / energy_elec_heat (seasonal COP heating)",
                           default=float("nan"))  # fmt: skip
    energy_defrost: float = _kpi("kWh", "heat the defrosts put into the outdoor coil",
                                 default=0.0)  # fmt: skip
    defrosts: int = _kpi("-", "defrosts started", default=0)
    changeovers: int = _kpi("-", "changes of the unit's mode (heating, cooling)", default=0)

    def to_pandas(self) -> pd.Series:
        """The KPIs as a Series (index: the KPI names; ``attrs["units"]``: their units)."""
        series = pd.Series(self.to_dict(), name="kpi")
        series.attrs["units"] = dict(KPI_UNITS)
        return series

    def to_dict(self) -> dict[str, float]:
        """The KPIs as a plain dict (for JSON, CSV and the results store)."""
        out: dict[str, float] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            out[f.name] = value if isinstance(value, int) else float(value)
        return out


#: Unit of each KPI (the glossary's conventions: kWh, kW, °C, K h, %).
KPI_UNITS: dict[str, str] = {f.name: f.metadata["unit"] for f in fields(Kpis)}
#: KPIs that measure the computer, not the controller (left out of reproducibility checks).
TIMING_KPIS = ("solve_time_us_p50", "solve_time_us_p99")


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
    Highest mean electrical demand over consecutive ``window``-second bins from the start.

    This is BOPTEST's ``pele_tot`` before its division by the floor area.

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
    return float(np.max(sums[counts > 0] / counts[counts > 0]) / WATTS_PER_KW)


def compressor_starts(running) -> int:
    """Number of off-to-on transitions (a unit running at the first sample counts once)."""
    r = np.asarray(running).astype(bool)
    return int(r[0]) + int(np.sum(~r[:-1] & r[1:])) if r.size else 0


def energy(power, dt: float) -> float:
    """
    The energy of step-average powers: an exact sum.

    Parameters
    ----------
    power : array
        Power averaged over each step. [W]
    dt : float
        Step. [s]

    Returns
    -------
    float
        [kWh]
    """
    return float(np.sum(np.asarray(power, dtype=float)) * dt / JOULES_PER_KWH)


def kpis(
    timeseries: pd.DataFrame,
    dt: float,
    band: ComfortBand | None = None,
    controller_log: pd.DataFrame | None = None,
    *,
    heat_stored_change: float = float("nan"),
) -> Kpis:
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
        Comfort definition (default: the study's, 24-27 °C on air temperature); the
        discomfort, violation and time-in-band KPIs use the temperature of its basis (air
        ``temp_in`` or operative ``temp_op``).
    controller_log : DataFrame, optional
        The controller's log (``solve_time_us`` per call) for the solve-time KPIs.
    heat_stored_change : float, optional
        Heat stored in the house over the period, end minus start (:func:`stored_heat`),
        for the end-state correction. [kWh thermal]

    Returns
    -------
    Kpis
        Every indicator (solve times NaN without a log).

    Notes
    -----
    Powers are step averages, so energies are exact sums; temperatures are samples, so their
    integrals use the trapezoid rule, as BOPTEST does.
    """
    band = band or default_band()
    ts = timeseries
    p = ts["power_elec"].to_numpy()
    q = ts["power_cool"].to_numpy()
    temp = ts["temp_in"].to_numpy()
    scored = ts[band.column].to_numpy()  # air or operative temperature, as the band says
    e_elec = energy(p, dt)
    modes = mode_split(ts, dt)
    e_cool = modes.pop("energy_cool")
    hot, cold = discomfort(scored, band, dt)
    outside = np.maximum(scored - band.upper, band.lower - scored)
    rel_hum = ts["rel_hum_in"].to_numpy()
    cop_low, cop_high = cop_range(ts) if "cop" in ts else (float("nan"), float("nan"))
    command = ts["command"].to_numpy()
    p50 = p99 = float("nan")
    if controller_log is not None and "solve_time_us" in controller_log:
        times = controller_log["solve_time_us"].to_numpy()
        p50, p99 = float(np.percentile(times, 50)), float(np.percentile(times, 99))
    return Kpis(
        energy_elec=e_elec,
        energy_cool=e_cool,
        power_elec_mean=float(p.mean() / WATTS_PER_KW),
        power_cool_mean=float(q.mean() / WATTS_PER_KW),
        temp_in_mean=float(temp.mean()),
        temp_op_mean=float(ts["temp_op"].to_numpy().mean()),
        discomfort=hot + cold,
        discomfort_hot=hot,
        discomfort_cold=cold,
        violation_max=float(max(outside.max(), 0.0)),
        time_in_band=float(100.0 * np.mean(outside <= 0.0)),
        hours_rh_above_60=float(np.count_nonzero(rel_hum > 60.0) * dt / SECONDS_PER_HOUR),
        hours_rh_above_70=float(np.count_nonzero(rel_hum > 70.0) * dt / SECONDS_PER_HOUR),
        power_elec_peak_15min=peak_demand(p, dt),
        compressor_starts=compressor_starts(ts["running"].to_numpy()),
        speed_travel=float(np.abs(np.diff(command)).sum()),
        cop_mean=(e_cool + modes["energy_heat"]) / e_elec if e_elec > 0 else float("nan"),
        cop_p10=cop_low,
        cop_p90=cop_high,
        heat_stored_change=float(heat_stored_change),
        solve_time_us_p50=p50,
        solve_time_us_p99=p99,
        **modes,
    )


def mode_split(timeseries: pd.DataFrame, dt: float) -> dict[str, Any]:
    """
    The KPIs of each mode: energies, seasonal COPs, defrosts and changeovers.

    Parameters
    ----------
    timeseries : DataFrame
        Plant time series (``mode`` 0 cooling, 1 heating; without it, all cooling).
    dt : float
        Plant step. [s]

    Returns
    -------
    dict
        ``energy_cool``, ``energy_heat``, ``energy_elec_cool``, ``energy_elec_heat`` [kWh],
        ``cop_cool``, ``cop_heat`` [-] (NaN where the mode delivered nothing),
        ``energy_defrost`` [kWh], ``defrosts`` and ``changeovers`` [-]. The two modes'
        electricity adds up to the run's (the same step sums, partitioned).
    """
    p = timeseries["power_elec"].to_numpy()
    q = timeseries["power_cool"].to_numpy()
    if "mode" not in timeseries:  # a series of a cooling-only run
        e_elec, e_cool = energy(p, dt), energy(q, dt)
        return {"energy_cool": e_cool, "energy_heat": 0.0, "energy_elec_cool": e_elec,
                "energy_elec_heat": 0.0, "cop_cool": e_cool / e_elec if e_elec > 0 else NAN,
                "cop_heat": NAN, "energy_defrost": 0.0, "defrosts": 0,
                "changeovers": 0}  # fmt: skip
    heating = timeseries["mode"].to_numpy() == 1
    cooling = ~heating
    e_cool = energy(q[cooling], dt) if heating.any() else energy(q, dt)
    e_heat = energy(timeseries["power_heat"].to_numpy()[heating], dt) if heating.any() else 0.0
    e_elec_heat = energy(p[heating], dt) if heating.any() else 0.0
    e_elec_cool = energy(p[cooling], dt) if heating.any() else energy(p, dt)
    defrost = timeseries["defrost"].to_numpy() if "defrost" in timeseries else None
    return {
        "energy_cool": e_cool,
        "energy_heat": e_heat,
        "energy_elec_cool": e_elec_cool,
        "energy_elec_heat": e_elec_heat,
        # A mode that delivered nothing has no COP (its valve position drew standby only).
        "cop_cool": e_cool / e_elec_cool if e_elec_cool > 0 and e_cool > 0 else NAN,
        "cop_heat": e_heat / e_elec_heat if e_elec_heat > 0 and e_heat > 0 else NAN,
        "energy_defrost": (
            energy(timeseries["power_defrost"].to_numpy(), dt)
            if "power_defrost" in timeseries
            else 0.0
        ),
        "defrosts": compressor_starts(defrost) if defrost is not None else 0,
        "changeovers": int(np.count_nonzero(heating[1:] != heating[:-1])),
    }


#: Compressor starts per day above which a run is flagged as short cycling: 48 a day is a
#: start every 30 min on average. Manufacturers' limits (typically 3 to 6 starts an hour,
#: with a minimum off time of 3 to 5 min) bound the worst hour; a day's average above two an
#: hour means the unit cycles on its thermostat all day, which wears the compressor and costs
#: the start-up losses the plant does not model. [1/day]
STARTS_PER_DAY_MAX = 48.0


def short_cycling(starts: int, hours: float, controller: str = "the controller") -> str | None:
    """
    A one-line warning when a run starts the compressor too often, else None.

    Too often is more than :data:`STARTS_PER_DAY_MAX` times per day on average.

    Parameters
    ----------
    starts : int
        Compressor starts over the run (``compressor_starts``). [-]
    hours : float
        Length of the run. [h]
    controller : str
        Who started it (for the message).
    """
    if hours <= 0.0:
        return None
    per_day = starts * 24.0 / hours
    if per_day <= STARTS_PER_DAY_MAX:
        return None
    return (
        f"{controller} started the compressor {starts} times in {hours:g} h ({per_day:.0f} a "
        f"day, more than {STARTS_PER_DAY_MAX:g}): short cycling"
    )


def step_kpis(temp_in, power_elec, dt: float, band: ComfortBand) -> tuple[float, float]:
    """
    Energy and discomfort of a short stretch (a control step of an agent).

    The rules are those of :func:`kpis`.

    Parameters
    ----------
    temp_in : array
        Indoor air temperature at the start of each plant step and at the end (one more value
        than ``power_elec``). [°C]
    power_elec : array
        Electrical power averaged over each plant step. [W]
    dt : float
        Plant step. [s]
    band : ComfortBand

    Returns
    -------
    energy, discomfort : float
        [kWh], [K h]
    """
    hot, cold = discomfort(temp_in, band, dt)
    return energy(power_elec, dt), hot + cold


def boptest_kpis(
    timeseries: pd.DataFrame,
    dt: float,
    band: ComfortBand,
    *,
    floor_area: float,
    price: float,
    emission_factor: float,
) -> dict[str, float | None]:
    """
    BOPTEST's core KPIs of a stretch of a run (REFERENCE section 7).

    Parameters
    ----------
    timeseries : DataFrame
        The plant time series from the KPIs' start (index: step start [s]).
    dt : float
        Plant step. [s]
    band : ComfortBand
        Bounds of the thermal discomfort.
    floor_area : float
        [m2]
    price : float
        Constant electricity price. [EUR/kWh]
    emission_factor : float
        Grid emission factor. [kgCO2/kWh]

    Returns
    -------
    dict
        ``tdis_tot`` [K h] (trapezoid integral outside the band), ``idis_tot`` 0 [ppm h] (no
        CO2 model), ``ener_tot`` [kWh/m2] (exact integral of the step-average powers),
        ``cost_tot`` [EUR/m2], ``emis_tot`` [kgCO2/m2], ``pele_tot`` [kW/m2] (highest mean
        over 15-minute bins from time 0), ``pgas_tot`` and ``pdih_tot`` None (no gas, no
        district heating), as BOPTEST reports them.
    """
    hot, cold = discomfort(timeseries[band.column].to_numpy(), band, dt)
    power = timeseries["power_elec"].to_numpy()
    e = energy(power, dt)
    peak = peak_demand(power, dt, PEAK_WINDOW, timeseries.index.to_numpy())
    return {
        "tdis_tot": hot + cold,
        "idis_tot": 0.0,
        "ener_tot": e / floor_area,
        "cost_tot": e * price / floor_area,
        "emis_tot": e * emission_factor / floor_area,
        "pele_tot": peak / floor_area,
        "pgas_tot": None,
        "pdih_tot": None,
    }


#: Units of the end-state columns a benchmark adds to each controller's KPIs.
END_STATE_UNITS: dict[str, str] = {
    "heat_stored_end": "kWh (thermal)",
    "energy_end_correction": "kWh",
    "energy_elec_corrected": "kWh",
    "energy_correction_uncertainty": "kWh",
}
#: Latent heat of vaporisation of water near room temperature (ASHRAE Handbook, about
#: 2.45 MJ/kg at 20 °C), for the heat stored in the indoor air's moisture. [J/kg]
LATENT_HEAT = 2.45e6


def stored_heat(state: dict, network, moisture_capacity: float) -> float:
    """
    Heat held by the house in a state, relative to 0 °C and dry air [J].

    Only differences mean anything. It counts the air and mass nodes, and the latent heat of the
    indoor air's moisture; the coils' stored energy (tens of Wh) is left out.

    Parameters
    ----------
    state : dict or row
        ``temp_in``, ``temp_mass`` [°C] and ``hum_ratio_in`` [kg/kg] (a PlantResult's
        ``final``, or a time-series row).
    network : HouseNetwork
        Its capacitances ``cap_air``, ``cap_mass`` [J/K] and ``air_mass`` [kg].
    moisture_capacity : float
        The house's moisture buffer as a multiple of the air's. [-]
    """
    sensible = network.cap_air * state["temp_in"] + network.cap_mass * state["temp_mass"]
    moisture = network.air_mass * moisture_capacity * state["hum_ratio_in"]
    return float(sensible + LATENT_HEAT * moisture)


def cop_range(timeseries: pd.DataFrame) -> tuple[float, float]:
    """The 10th and 90th percentiles of a run's COP while running (NaN if it never ran) [-]."""
    cop = timeseries["cop"].to_numpy(dtype=float)
    cop = cop[np.isfinite(cop) & (cop > 0)]
    if cop.size == 0:
        return float("nan"), float("nan")
    low, high = np.percentile(cop, [10.0, 90.0])
    return float(low), float(high)


def stored_heat_change(start: dict, final: dict, network, moisture_capacity: float) -> float:
    """Heat stored in the house from ``start`` to ``final`` (:func:`stored_heat`) [kWh]."""
    change = stored_heat(final, network, moisture_capacity) - stored_heat(
        start, network, moisture_capacity
    )
    return change / JOULES_PER_KWH
