"""
Provenance of a run: what produced a ``summary.json``, ``kpis.json`` or report.

It is recorded beside the results, so that a file read months later says how to reproduce it.

Every record holds the hvaclab version, the command line, the weather (source, period, step),
the house and unit (their parameters, preset name where one was used, and hashes), the comfort
definition, each controller's effective settings, the models (their orders and the plant they
were designed on), the seeds, and two times: ``wall_time_s`` (the command from start to its
files written) and ``compute_time_s`` (the designs and runs alone).
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import platform
from typing import Any

import numpy as np

from hvaclab import __version__
from hvaclab.comfort import ComfortBand
from hvaclab.control import spec
from hvaclab.control.economic import EconomicModels
from hvaclab.control.economic_year import YearEconomicModels
from hvaclab.io import settings_hash
from hvaclab.model import StateSpaceModel
from hvaclab.units import SECONDS_PER_HOUR


def _plain(value: Any) -> Any:
    """A setting's value as JSON can hold it."""
    if isinstance(value, ComfortBand):
        return value.to_dict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {k: _plain(v) for k, v in dataclasses.asdict(value).items()}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return repr(value)


def controller_settings(controller_id: str, controller: Any) -> dict[str, Any]:
    """
    The effective settings of a built controller: every setting its spec names.

    The names are the spec's :attr:`~hvaclab.control.ControllerSpec.settings`; the values are read
    from the controller (its settings dataclass, its attributes, or those of the controller it
    wraps), defaults and the run's context (comfort band, smallest command) included.

    Returns
    -------
    dict
        Setting name to value (a band as its ``to_dict()``); settings the controller does not
        expose are left out.
    """
    layers: list[Any] = []
    current = controller
    while current is not None and len(layers) < 4:
        layers.append(current)
        current = getattr(current, "inner", None)
    out: dict[str, Any] = {}
    for name in spec(controller_id).settings:
        for layer in layers:
            settings = getattr(layer, "settings", None)
            if dataclasses.is_dataclass(settings) and hasattr(settings, name):
                out[name] = _plain(getattr(settings, name))
                break
            if name in vars(layer):
                out[name] = _plain(vars(layer)[name])
                break
    return out


def model_order(result: Any) -> dict[str, Any]:
    """Order and signals of a design's result (a state-space model, the economic models)."""
    if isinstance(result, StateSpaceModel):
        return {
            "states": int(result.A.shape[0]),
            "inputs": list(result.input_names),
            "disturbances": list(result.disturbance_names),
            "outputs": list(result.output_names),
            "sample_time_s": float(result.sample_time),
        }
    if isinstance(result, EconomicModels):
        return {
            "temperature_model": model_order(result.model),
            "power_model": type(result.power).__name__,
            "fit_test_pct": float(result.fit_test_pct),
        }
    if isinstance(result, YearEconomicModels):
        return {
            "temperature_model": model_order(result.model),
            "power_models": {"cool": type(result.power_cool).__name__,
                             "heat": type(result.power_heat).__name__},
            "fit_test_pct": float(result.fit_test_pct),
        }  # fmt: skip
    if isinstance(result, dict):  # one result per mode
        return {str(mode): model_order(part) for mode, part in result.items()}
    return {"type": type(result).__name__}


def weather_record(weather, source: str | None = None, dt: float | None = None) -> dict:
    """Where the weather came from and which period was run."""
    end = weather.start + datetime.timedelta(seconds=float(weather.duration))
    out = {
        "name": weather.name,
        "source": weather.source,
        "given_as": source,
        "start": weather.start.isoformat(),
        "end": end.isoformat(),
        "hours": weather.duration / SECONDS_PER_HOUR,
    }
    if dt is not None:
        out["plant_step_s"] = dt
    return out


def params_record(params, preset: str | None = None) -> dict:
    """A parameter dataclass (house, unit): its values, preset name and hash."""
    values = dataclasses.asdict(params)
    return {"preset": preset, "hash": settings_hash(values), "params": _plain(values)}


def provenance(
    *,
    command_line: str | None,
    weather,
    weather_source: str | None,
    dt: float,
    house,
    heat_pump,
    band: ComfortBand,
    controllers: dict[str, dict[str, Any]] | None = None,
    models: dict[str, dict[str, Any]] | None = None,
    seeds: dict[str, int] | None = None,
    wall_time_s: float | None = None,
    compute_time_s: float | None = None,
    house_preset: str | None = None,
    heat_pump_preset: str | None = None,
    warmup: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """
    The provenance record of one run (``summary.json``'s and ``kpis.json``'s ``provenance``).

    Parameters
    ----------
    command_line : str or None
        The command as typed (``hvaclab benchmark --out r``); None from Python.
    weather : Weather
        The period run (the test window, without the warm-up).
    weather_source : str or None
        How the weather was named (``--weather``).
    dt : float
        Plant step. [s]
    house, heat_pump : HouseParams, HeatPumpParams
    band : ComfortBand
        The comfort definition of the KPIs.
    controllers : dict, optional
        Effective settings per controller id (:func:`controller_settings`).
    models : dict, optional
        Each design's record (its order, the plant it was designed on).
    seeds : dict, optional
        Named seeds (``forecast``, ``controller``, ``excitation``).
    wall_time_s : float, optional
        The command from start to its files written. [s]
    compute_time_s : float, optional
        The designs and runs alone (no imports, files or figures). [s]
    house_preset, heat_pump_preset : str, optional
        Preset names, where one was used.
    warmup : dict, optional
        The warm-up run before the period (hours, where its weather came from).

    Returns
    -------
    dict
    """

    def seconds(value):
        return None if value is None or not math.isfinite(value) else float(value)

    return {
        "hvaclab_version": __version__,
        "python": platform.python_version(),
        "command_line": command_line,
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "weather": weather_record(weather, weather_source, dt),
        "warmup": warmup,
        "house": params_record(house, house_preset),
        "heat_pump": params_record(heat_pump, heat_pump_preset),
        "comfort": band.to_dict(),
        "controllers": controllers or {},
        "models": models or {},
        "seeds": seeds or {},
        "wall_time_s": seconds(wall_time_s),
        "compute_time_s": seconds(compute_time_s),
    }
