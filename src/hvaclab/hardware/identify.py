r"""
Identification from a unit's log, and the mismatch between the unit and the virtual plant.

``hvaclab identify --data LOG`` runs it; the mismatch is given as numbers.

- **Samples.** The log's rows are put on a 1 s grid as :func:`hvaclab.hardware.analysis.grid`
  does (temperatures and the applied command hold until the next row, a power reading covers
  the time since the previous one, gaps over :data:`~hvaclab.hardware.analysis.MAX_GAP` are
  missing) and sampled every ``sample_time`` from the first whole hour: ``speed`` is the mean
  applied command over :math:`[t_k, t_k + T_s)` (the ``command`` register, else the command
  sent), ``temp_out`` and ``temp_in`` are the readings at :math:`t_k` (interpolated across
  gaps up to half a sample), ``power_elec`` is the mean power over the sample
  (``run_excitation(power_average=True)``'s definition): the energy meter's difference over
  the sample where the log has the meter (1 Wh resolution: 6 W over 600 s), else the mean of
  the power readings (at least :data:`SAMPLE_COVERAGE` of the sample). The longest stretch of
  complete samples is kept.
- **The same pipeline.** :func:`identify_measured` is :func:`hvaclab.ident.pipeline.identify`
  on the outputs a unit measures, :data:`MEASURED` (the coil and house powers of the virtual
  plant are not on a unit's registers): the same order search, the same choice by simulation
  FIT of ``temp_in`` and ``power_elec`` on the test part, the same state space. The model
  drives ``mpc`` and ``mpc-gradient`` (``hvaclab run --model model.json``), which need
  ``temp_in`` only.
- **The virtual plant beside it.** The virtual plant (the default house and unit, on the
  weather the run named: its session's ``--weather``, ``--start``, ``--hours``) is run open
  loop with the unit's sampled commands from the unit's indoor temperature at the first sample,
  sampled the same way and identified the same way. The mismatch is then:
  the plant's own (FIT of the virtual plant's outputs against the unit's, same inputs), each
  model's FIT on its own test part and on the other's (``virtual model on unit data``: how
  well the model a controller was designed with predicts the unit), and the static gains of
  both models (the steady-state change of each output per unit of command).

FIT is :math:`100\,(1 - \lVert y - \hat y\rVert / \lVert y - \bar y\rVert)`, simulation
(infinite horizon) over the test part, initialised from the samples before it.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from hvaclab.errors import ConfigError, DataError
from hvaclab.hardware.analysis import MAX_GAP
from hvaclab.hardware.log import read_log
from hvaclab.ident import metrics
from hvaclab.ident.excitation import INPUTS
from hvaclab.ident.pipeline import IdentificationResult, identify
from hvaclab.io import write_frame_csv, write_json
from hvaclab.model import save_model
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.weather import load_weather

#: Outputs a unit measures (its registers), identified from its log.
MEASURED = ("temp_in", "power_elec")
#: Fewest complete samples an identification takes (six hours at 600 s).
MIN_SAMPLES = 36


#: A sample's power is its mean over the seconds the log covers, if they are at least this
#: share of it. [-]
SAMPLE_COVERAGE = 0.9


def _grid(readings: pd.DataFrame, bridge: float) -> pd.DataFrame:
    """The log on a 1 s grid, NaN beyond the gaps it bridges.

    ``temp_in`` and ``temp_out`` interpolated in time and the applied ``command`` held across gaps
    up to ``bridge`` seconds, ``power_elec`` back-filled (a reading covers the time since the
    previous row) up to :data:`~hvaclab.hardware.analysis.MAX_GAP`.
    """
    times = readings.index.to_numpy(dtype=int)
    full = pd.RangeIndex(int(times[0]), int(times[-1]) + 1, name="time")
    applied = readings["command"] if "command" in readings else None
    if applied is None or applied.isna().all():
        applied = readings["command_sent"]
    nan = pd.Series(np.nan, readings.index)
    temps = pd.DataFrame(
        {"temp_in": readings["temp_in"], "temp_out": readings.get("temp_out", nan)}
    ).astype(float)
    limit = max(int(bridge) - 1, 0)
    frame = temps.reindex(full).interpolate(limit=limit, limit_area="inside")
    frame["command"] = applied.astype(float).reindex(full).ffill(limit=limit)
    power = readings.get("power_elec", nan).astype(float)
    frame["power_elec"] = power.reindex(full).bfill(limit=int(MAX_GAP) - 1)
    meter = readings.get("energy_elec", nan).astype(float)
    frame["energy_elec"] = meter.reindex(full).interpolate(limit=limit, limit_area="inside")
    return frame


def _samples(frame: pd.DataFrame, sample_time: float, weather) -> pd.DataFrame:
    """Every sample of the grid from its first whole hour (NaN where incomplete)."""
    step = round(sample_time)
    if frame["temp_out"].isna().all() and weather is not None:
        seconds = np.clip(frame.index.to_numpy(dtype=float), 0.0, weather.duration)
        frame["temp_out"] = weather.sample(seconds)["temp_out"]
    first = int(math.ceil(frame.index[0] / 3600.0) * 3600)
    n = (int(frame.index[-1]) + 1 - first) // step
    if n < 1:
        raise DataError(f"the log is shorter than one sample of {sample_time:g} s after {first} s")
    rows = []
    for k in range(n):
        t0 = first + k * step
        command = frame.loc[t0 : t0 + step - 1, "command"]
        # The energy meter's difference over the sample where it reads at both ends (exact
        # whatever the rows in between), else the mean of the power readings.
        end = min(t0 + step, int(frame.index[-1]))
        meter = (frame.at[end, "energy_elec"] - frame.at[t0, "energy_elec"]) * 3600.0 / step
        if not math.isfinite(meter) or end < t0 + step:
            power = frame.loc[t0 + 1 : t0 + step, "power_elec"].dropna()
            meter = float(power.mean()) if len(power) >= SAMPLE_COVERAGE * step else np.nan
        rows.append(
            {
                "speed": float(command.mean()) if command.notna().all() else np.nan,
                "temp_out": float(frame.at[t0, "temp_out"]),
                "temp_in": float(frame.at[t0, "temp_in"]),
                "power_elec": float(meter),
            }
        )
    index = pd.Index(first + step * np.arange(n), name="time")
    return pd.DataFrame(rows, index=index)[[*INPUTS, *MEASURED]]


def _longest_complete(data: pd.DataFrame, sample_time: float) -> pd.DataFrame:
    """The longest run of consecutive complete samples (ARX needs a contiguous record)."""
    complete = data.notna().all(axis=1).to_numpy()
    best, run_start = (0, 0), None
    for i, ok in enumerate([*complete, False]):
        if ok and run_start is None:
            run_start = i
        elif not ok and run_start is not None:
            if i - run_start > best[1] - best[0]:
                best = (run_start, i)
            run_start = None
    out = data.iloc[best[0] : best[1]]
    if len(out) < MIN_SAMPLES:
        raise DataError(
            f"the log has {len(out)} consecutive complete samples of {sample_time:g} s; "
            f"identification needs at least {MIN_SAMPLES}"
        )
    return out


def identify_measured(
    data: pd.DataFrame,
    *,
    signal: str = "log",
    train_fraction: float = 0.7,
    estimator: str = "arx",
    outputs: tuple[str, ...] = MEASURED,
) -> IdentificationResult:
    """
    :func:`hvaclab.ident.pipeline.identify` on the outputs a unit measures.

    The unit's grid and defaults: na, nb 1..4, nk 0..2, the structure chosen by the
    cross-validated FIT of ``temp_in`` and ``power_elec`` with a 1-point parsimony margin.
    """
    return identify(
        data, signal=signal, train_fraction=train_fraction, estimator=estimator, outputs=outputs
    )


def model_fit(models: Mapping[str, Any], data: pd.DataFrame, n_train: int) -> dict[str, float]:
    """Simulation FIT of models (by output) on ``data``'s samples from ``n_train`` on [%].

    Each is initialised from the samples before.
    """
    u = data[list(INPUTS)].to_numpy(dtype=float)
    out = {}
    for name, model in models.items():
        y = data[name].to_numpy(dtype=float)
        n0 = n_train - model.n_lags_
        pred = model.predict(y[n0:], u[n0:], horizon=None)[model.n_lags_ :]
        out[name] = float(metrics.fit_percent(y[n_train:], pred))
    return out


def refit(result: IdentificationResult, data: pd.DataFrame) -> dict[str, Any]:
    """The structure ``result`` chose, fitted on another record's training part.

    As many samples as ``result`` trained on, at most 70 % of ``data``: models to compare
    coefficient by coefficient, whatever structure that record's own search would choose.
    """
    n_train = min(result.n_train, int(0.7 * len(data)))
    u = data[list(INPUTS)].to_numpy(dtype=float)[:n_train]
    out = {}
    for name in result.models:
        y = data[name].to_numpy(dtype=float)[:n_train]
        out[name] = result.selected.model(result.estimator).fit(y, u)
    return out


def static_gains(models: Mapping[str, Any]) -> dict[str, float]:
    """Each model's steady-state change of its output per unit of command, B(1)/A(1).

    The change is in the output's unit per unit of command (K for a temperature, W for a power).
    """
    out = {}
    for name, model in models.items():
        a = float(np.sum(model.a_poly_))
        out[name] = float(np.sum(model.b_poly_[0]) / a) if a != 0.0 else math.nan
    return out


def step_commands(frame: pd.DataFrame, start: float, n_steps: int, dt: float) -> np.ndarray:
    """The applied command of a 1 s grid averaged over each of ``n_steps`` plant steps [-].

    The grid is :func:`_grid`'s; the steps are of ``dt`` from ``start``: what the virtual plant is
    driven with.
    """
    seconds = np.arange(int(start), int(start + n_steps * dt))
    values = frame["command"].reindex(seconds).ffill().bfill().to_numpy(dtype=float)
    return values.reshape(n_steps, round(dt)).mean(axis=1)


def virtual_samples(
    unit: pd.DataFrame, weather, sample_time: float = 600.0, commands: np.ndarray | None = None
) -> pd.DataFrame:
    """
    The virtual plant under the unit's commands, sampled like the log.

    Parameters
    ----------
    unit : DataFrame
        The unit's samples (a log's longest stretch of complete samples).
    weather : Weather
        The run's profile; the log's clock is seconds from its start.
    sample_time : float, default 600
        [s]
    commands : array, optional
        One command per plant step (:func:`step_commands`); default: each sample's ``speed``
        held over it.
    """
    t0 = float(unit.index[0])
    spacing = weather.spacing
    skip = round(t0 / spacing)
    if abs(skip * spacing - t0) > 1e-6:
        raise DataError(f"the log's first sample at {t0:g} s is not on the weather's stamps")
    period = dataclasses.replace(weather, data=weather.data.iloc[skip:].copy())
    temp = float(unit["temp_in"].iloc[0])
    plant = Plant(weather=period, initial=PlantState(temp_in=temp, temp_mass=temp))
    per = round(sample_time / plant.dt)
    if commands is None:
        commands = np.repeat(unit["speed"].to_numpy(dtype=float), per)
    commands = np.clip(np.asarray(commands, dtype=float), 0.0, 1.0)
    # A mean over a step that starts or stops the compressor can fall below its smallest
    # running command: such a step runs at the smallest (or is off below half of it).
    low = plant.heat_pump.command_min
    commands = np.where(commands >= low, commands, np.where(commands >= low / 2, low, 0.0))
    n = min(commands.size, plant.n_steps)
    if n < per * MIN_SAMPLES:
        raise DataError("the run's weather does not cover the log's samples")
    ts = plant.run(commands[:n], partial=True).timeseries
    k = n // per
    rows = ts.iloc[: k * per : per]
    power = ts["power_elec"].to_numpy()[: k * per].reshape(k, per).mean(axis=1)
    speed = ts["command"].to_numpy()[: k * per].reshape(k, per).mean(axis=1)
    data = pd.DataFrame(
        {"speed": speed, "temp_out": rows["temp_out"].to_numpy(),
         "temp_in": rows["temp_in"].to_numpy(), "power_elec": power},
        index=pd.Index(unit.index[:k], name="time"),
    )  # fmt: skip
    return data[[*INPUTS, *MEASURED]]


@dataclass(frozen=True)
class LogIdentification:
    """What :func:`identify_log` finds."""

    unit: IdentificationResult
    """Identified on the log."""
    virtual: IdentificationResult | None
    """Identified on the virtual plant under the same commands (None without the run's
    weather)."""
    mismatch: dict[str, Any]
    """The numbers (module docstring): ``plant_fit_pct``, ``plant_rmse``, ``plant_bias``
    (virtual minus unit), ``fit_virtual_model_on_virtual``, ``fit_virtual_model_on_unit``,
    ``fit_unit_model_on_unit``, ``fit_unit_model_on_virtual`` (all on the unit record's test
    part), ``gain_virtual``, ``gain_unit_same_structure``, ``gain_unit``, per output."""

    def to_dict(self) -> dict[str, Any]:
        """For ``mismatch.json``."""

        def describe(result: IdentificationResult) -> dict[str, Any]:
            return {
                "structure": result.selected.label,
                "fit_test_pct": result.fit_test_pct,
                "pole_max": result.pole_max(),
                "static_gain": static_gains(result.models),
            }

        t = self.unit.data.index.to_numpy()
        return {
            "samples": len(t),
            "sample_time": self.unit.sample_time,
            "start": float(t[0]),
            "hours": len(t) * self.unit.sample_time / 3600.0,
            "unit": describe(self.unit),
            "virtual": describe(self.virtual) if self.virtual is not None else None,
            "mismatch": self.mismatch,
        }


def _session_weather(sessions: pd.DataFrame):
    """The weather the log's first session ran on (None if it does not say)."""
    for text in sessions.get("info", pd.Series(dtype=object)):
        try:
            info = json.loads(text)
        except (TypeError, ValueError):
            continue
        spec = info.get("weather") if isinstance(info, dict) else None
        if isinstance(spec, dict) and spec.get("name"):
            return load_weather(spec["name"], start=spec.get("start"), hours=spec.get("hours"))
    return None


def identify_log(
    path: str | Path,
    *,
    sample_time: float = 600.0,
    train_fraction: float = 0.7,
    estimator: str = "arx",
) -> LogIdentification:
    """
    Identify a unit from its log and compare with the virtual plant (module docstring).

    Raises
    ------
    InputFileError
        Not a log.
    DataError
        Too few complete samples.
    """
    dt = float(inspect.signature(Plant).parameters["dt"].default)  # the virtual plant's step
    if abs(sample_time / dt - round(sample_time / dt)) > 1e-9 or sample_time < dt:
        raise ConfigError(
            f"--sample-time {sample_time:g} s must be a whole multiple of the virtual plant's "
            f"step ({dt:g} s)"
        )
    log = read_log(path)
    if log["readings"].empty:
        raise DataError(f"{path}: the log has no readings")
    weather = _session_weather(log["sessions"])
    frame = _grid(log["readings"], sample_time / 2.0)
    every = _samples(frame, sample_time, weather)
    unit_data = _longest_complete(every, sample_time)
    if weather is None:
        unit = identify_measured(unit_data, train_fraction=train_fraction, estimator=estimator)
        return LogIdentification(unit, None, {})
    # The virtual plant runs the whole record from its first sample (on a weather stamp),
    # under the unit's applied commands, and is compared on the same stretch.
    per = round(sample_time / dt)
    commands = step_commands(frame, float(every.index[0]), len(every) * per, dt)
    start = every.assign(temp_in=every["temp_in"].bfill())
    virtual_all = virtual_samples(start, weather, sample_time, commands)
    virtual_data = virtual_all.reindex(unit_data.index).dropna()
    unit_data = unit_data.loc[virtual_data.index]
    if len(unit_data) < MIN_SAMPLES:
        raise DataError("the run's weather does not cover the log's samples")
    unit = identify_measured(unit_data, train_fraction=train_fraction, estimator=estimator)
    virtual = identify_measured(virtual_data, signal="virtual plant",
                                train_fraction=train_fraction, estimator=estimator)  # fmt: skip
    mismatch: dict[str, Any] = {"plant_fit_pct": {}, "plant_rmse": {}, "plant_bias": {}}
    for name in MEASURED:
        y, v = unit_data[name].to_numpy(), virtual_data[name].to_numpy()
        mismatch["plant_fit_pct"][name] = float(metrics.fit_percent(y, v))
        mismatch["plant_rmse"][name] = float(np.sqrt(np.mean((v - y) ** 2)))
        mismatch["plant_bias"][name] = float(np.mean(v - y))
    # The virtual plant's model (the one a controller is designed with) on both records: the
    # same model, so the difference is the unit's alone. The unit's own search may choose
    # another structure (the order search is sensitive to small changes of short records):
    # its model is given too, and the virtual structure refitted on the unit's data gives
    # gains to compare like for like.
    n = unit.n_train
    mismatch["fit_virtual_model_on_virtual"] = model_fit(virtual.models, virtual_data, n)
    mismatch["fit_virtual_model_on_unit"] = model_fit(virtual.models, unit_data, n)
    mismatch["fit_unit_model_on_unit"] = model_fit(unit.models, unit_data, n)
    mismatch["fit_unit_model_on_virtual"] = model_fit(unit.models, virtual_data, n)
    mismatch["gain_virtual"] = static_gains(virtual.models)
    mismatch["gain_unit_same_structure"] = static_gains(refit(virtual, unit_data))
    mismatch["gain_unit"] = static_gains(unit.models)
    return LogIdentification(unit, virtual, mismatch)


def format_identification(result: LogIdentification) -> str:
    """A short text summary (the command's output)."""
    u = result.unit
    fits = ", ".join(f"{k} {v:.1f} %" for k, v in u.fit_test_pct.items())
    lines = [
        f"unit (from the log, {len(u.data)} samples of {u.sample_time:g} s): "
        f"{u.selected.label}, test FIT {fits}"
    ]
    if result.virtual is None:
        lines.append("no virtual plant beside it: the log's session does not name its weather")
        return "\n".join(lines)
    v, m = result.virtual, result.mismatch
    fits = ", ".join(f"{k} {val:.1f} %" for k, val in v.fit_test_pct.items())
    lines.append(
        f"virtual plant (same commands, same weather): {v.selected.label}, test FIT {fits}"
    )
    lines.append(f"  {'':34s} {'temp_in':>10s} {'power_elec':>11s}")
    rows = (
        ("virtual plant vs unit, FIT %", m["plant_fit_pct"], "{:10.1f}"),
        ("virtual plant - unit, mean", m["plant_bias"], "{:10.3f}"),
        ("virtual plant - unit, RMSE", m["plant_rmse"], "{:10.3f}"),
        ("virtual model on virtual data, FIT %", m["fit_virtual_model_on_virtual"], "{:10.1f}"),
        ("virtual model on unit data, FIT %", m["fit_virtual_model_on_unit"], "{:10.1f}"),
        ("unit model on unit data, FIT %", m["fit_unit_model_on_unit"], "{:10.1f}"),
        ("unit model on virtual data, FIT %", m["fit_unit_model_on_virtual"], "{:10.1f}"),
        ("static gain, virtual model", m["gain_virtual"], "{:10.3g}"),
        ("static gain, unit (same structure)", m["gain_unit_same_structure"], "{:10.3g}"),
        ("static gain, unit model", m["gain_unit"], "{:10.3g}"),
    )
    for label, values, fmt in rows:
        cells = " ".join(
            fmt.format(values[n]).rjust(10 if n == "temp_in" else 11) for n in MEASURED
        )
        lines.append(f"  {label:34s} {cells}")
    lines.append("  (temperatures K, powers W; static gains per unit of command)")
    return "\n".join(lines)


def write_log_identification(
    path: str | Path,
    folder: Path,
    *,
    sample_time: float = 600.0,
    train_fraction: float = 0.7,
    estimator: str = "arx",
    meta: dict[str, Any] | None = None,
) -> str:
    """
    ``hvaclab identify --data LOG``: identify, then write the results to ``folder``.

    The files are ``orders.csv`` (the unit's order search), ``model.json`` (the unit's model, for
    ``hvaclab run --model``), ``samples.csv`` (the unit's and the virtual plant's samples) and
    ``mismatch.json``.

    Returns
    -------
    str
        The summary to print.
    """
    result = identify_log(
        path, sample_time=sample_time, train_fraction=train_fraction, estimator=estimator
    )
    unit = result.unit
    write_frame_csv(folder / "orders.csv", unit.table.set_index("output"))
    save_model(folder / "model.json", unit.system, arx=unit.models,
               meta={**unit.meta(), "identified_from": str(path), **(meta or {})})  # fmt: skip
    samples = unit.data.add_prefix("unit_")
    if result.virtual is not None:
        samples = samples.join(result.virtual.data.add_prefix("virtual_"))
    write_frame_csv(folder / "samples.csv", samples)
    write_json(folder / "mismatch.json", result.to_dict())
    return format_identification(result)
