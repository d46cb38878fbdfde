"""
The built-in controllers, registered by id (importing this module registers them).

The registry imports it on its first question (:func:`hvaclab.control.registered`, ...). It
imports no numpy: the MPCs' modules (numpy, DAQP, numba kernels) are imported when an MPC is
built, so that ``hvaclab simulate --list`` and a benchmark's settings check stay quick.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

from hvaclab.comfort import ComfortBand, default_band
from hvaclab.control.base import Controller
from hvaclab.control.classical import (
    DEFAULT_KP,
    DEFAULT_TI,
    PI,
    GradientShutdown,
    OnOff,
    check_mode,
)
from hvaclab.control.registry import ControllerSpec, register
from hvaclab.control.settings import EconomicSettings, MpcSettings

if TYPE_CHECKING:
    from hvaclab.control.economic import EconomicModels
    from hvaclab.control.mpc import MPC
    from hvaclab.model.statespace import StateSpaceModel


def _pi_variable(
    setpoint: float | None = None,
    hysteresis: float = 1.0,
    kp: float = DEFAULT_KP,
    ti: float = DEFAULT_TI,
    sample_time: float = 60.0,
    command_min: float | None = None,
    offset: float = 5.0,
    band: ComfortBand | None = None,
    mode: str = "cool",
) -> PI:
    return PI(setpoint, hysteresis, kp, ti, sample_time, command_min, True, offset, band, mode)


def _pi_variable_gradient(
    setpoint: float | None = None,
    hysteresis: float = 1.0,
    kp: float = DEFAULT_KP,
    ti: float = DEFAULT_TI,
    sample_time: float = 60.0,
    command_min: float | None = None,
    offset: float = 5.0,
    band: ComfortBand | None = None,
    delta: float = 1.0,
    mode: str = "cool",
) -> GradientShutdown:
    inner = _pi_variable(setpoint, hysteresis, kp, ti, sample_time, command_min, offset, band,
                         mode)  # fmt: skip
    return GradientShutdown(inner, delta=delta, band=band, mode=mode)


#: Settings of the study's MPC: MpcSettings' fields, the unit's smallest command and the mode.
_MPC_SETTINGS = (*(f.name for f in dataclasses.fields(MpcSettings)), "command_min", "mode")
#: A heating MPC's default set-point lies this far above its band's lower limit, as the study's
#: cooling set-point (26 °C) lies below its band's upper limit (27 °C). [K]
MPC_HEATING_SETPOINT_INSIDE = 1.0


def _mpc(
    model: StateSpaceModel, command_min: float | None = None, mode: str = "cool",
    **settings: Any,
) -> MPC:  # fmt: skip
    from hvaclab.control.mpc import MPC  # numpy, DAQP and numba: imported when built

    if command_min is not None:
        settings.setdefault("mv_min", command_min)
    if check_mode(mode) == "heat" and "setpoint" not in settings:
        band = settings.get("band") or default_band()
        settings["setpoint"] = band.lower + MPC_HEATING_SETPOINT_INSIDE
    return MPC(model, MpcSettings(**settings))


def _mpc_gradient(
    model: StateSpaceModel, delta: float = 1.0, command_min: float | None = None,
    mode: str = "cool", **settings: Any,
) -> Controller:  # fmt: skip
    band = settings.get("band")
    inner = _mpc(model, command_min, mode, **settings)
    return GradientShutdown(inner, delta=delta, band=band, mode=mode)


def _economic(models: Any, **settings: Any) -> Controller:
    """``mpc-economic``: the cooling MPC, or the year's that heats too (from its models)."""
    # numpy, DAQP and numba: imported when built
    from hvaclab.control.economic import make_economic
    from hvaclab.control.economic_year import YearEconomicModels, make_economic_year

    if isinstance(models, YearEconomicModels):
        return make_economic_year(models, **settings)
    return make_economic(models, **settings)


def _precool(**settings: Any) -> Controller:
    from hvaclab.control.precool import PreCool  # numpy and the home's forecast: when built

    return PreCool(**settings)


def _dayahead(models: EconomicModels, **settings: Any) -> Controller:
    from hvaclab.control.dayahead import make_dayahead  # scipy's HiGHS: when built

    return make_dayahead(models, **settings)


def _stochastic(models: EconomicModels, **settings: Any) -> Controller:
    from hvaclab.control.stochastic import make_stochastic

    return make_stochastic(models, **settings)


def _stochastic_check(settings: Any) -> None:
    from hvaclab.control.stochastic import StochasticSettings

    _settings_check(StochasticSettings)(settings)


#: The settings of the controllers whose modules are imported when built: their build
#: functions' keyword parameters and settings fields (tests/control compares them).
PRECOOL_SETTINGS = (
    "setpoint", "hysteresis", "kp", "ti", "sample_time", "command_min", "band", "shift",
    "precool_hours", "lookahead_hours", "threshold", "pv_surplus", "shed_tolerance", "mode",
)  # fmt: skip
DAYAHEAD_SETTINGS = (
    "plan_hours", "replan_hours", "sample_time", "hysteresis", "kp", "ti", "margin",
    "discomfort_price", "band", "command_min", "objective", "mode",
)  # fmt: skip
STOCHASTIC_SETTINGS = (
    *(f.name for f in dataclasses.fields(EconomicSettings)),
    "scenarios", "probability", "error_rmse", "error_correlation_time",
)  # fmt: skip


def _settings_check(cls: type) -> Any:
    """A check that builds ``cls`` (a settings dataclass) from the settings it knows."""
    names = {f.name for f in dataclasses.fields(cls)}

    def check(settings: Any) -> None:
        cls(**{k: v for k, v in settings.items() if k in names})

    return check


#: The study's Table 4: mean electrical power [kW], mean indoor temperature [°C], mean cooling
#: [kW] per controller (seed section 6; its power column looks mis-scaled against its cooling
#: column, so compare ratios).
register(
    ControllerSpec(
        "on-off",
        OnOff,
        study=True,
        role="thermostat",
        study_table_4=(0.0502, 26.24, 0.9338),
        summary="On-Off thermostat with hysteresis (the study's section 4.1)",
    )
)
register(
    ControllerSpec(
        "pi-hysteresis",
        PI,
        study=True,
        role="reference",
        study_table_4=(0.0381, 26.03, 0.9117),
        summary="PI speed control, fixed set-point, switch-off below the band (4.2)",
    )
)
register(
    ControllerSpec(
        "pi-variable-setpoint",
        _pi_variable,
        study=True,
        study_table_4=(0.0732, 26.085, 1.5164),
        summary="PI with the set-point following the outdoor temperature (4.3)",
    )
)
register(
    ControllerSpec(
        "pi-variable-setpoint-gradient",
        _pi_variable_gradient,
        forecast=True,
        study=True,
        study_table_4=(0.0596, 26.67, 1.1593),
        summary="variable set-point PI with the gradient shutdown rule (4.4)",
    )
)
register(
    ControllerSpec(
        "mpc",
        _mpc,
        design="mpc_model",
        forecast=True,
        study=True,
        settings=_MPC_SETTINGS,
        validate=_settings_check(MpcSettings),
        study_table_4=(0.0305, 26.83, 1.0976),
        summary="the study's MPC on an identified ARX model (section 5)",
    )
)
register(
    ControllerSpec(
        "mpc-gradient",
        _mpc_gradient,
        design="mpc_model",
        forecast=True,
        study=True,
        settings=(*_MPC_SETTINGS, "delta"),
        validate=_settings_check(MpcSettings),
        study_table_4=(0.0270, 26.99, 0.9811),
        summary="the study's MPC with the gradient shutdown rule (5.3)",
    )
)
register(
    ControllerSpec(
        "mpc-economic",
        _economic,
        design="economic_models",
        forecast=True,
        cost=2.0,
        settings=tuple(f.name for f in dataclasses.fields(EconomicSettings)),
        validate=_settings_check(EconomicSettings),
        summary="hvaclab's energy-minimising MPC that decides on/off itself",
    )
)
register(
    ControllerSpec(
        "tou-precool",
        _precool,
        forecast=True,
        extra=True,
        settings=PRECOOL_SETTINGS,
        summary="rule-based baseline: a PI that pre-cools before expensive hours and on PV",
    )
)
register(
    ControllerSpec(
        "lp-dayahead",
        _dayahead,
        design="economic_models",
        forecast=True,
        extra=True,
        cost=1.5,
        settings=DAYAHEAD_SETTINGS,
        summary="day-ahead LP scheduler (HiGHS, EMHASS-like) whose plan a PI tracks",
    )
)
register(
    ControllerSpec(
        "mpc-stochastic",
        _stochastic,
        design="economic_models",
        forecast=True,
        extra=True,
        cost=3.0,
        settings=STOCHASTIC_SETTINGS,
        validate=_stochastic_check,
        summary="scenario-based stochastic MPC: comfort kept over sampled forecast errors",
    )
)
