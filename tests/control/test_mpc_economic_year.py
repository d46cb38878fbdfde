"""The year's mpc-economic: it heats, cools or stays off, never heats and cools in one step, and
its shortcuts (the screened modes, the reused DAQP workspace) leave its plans unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from hvaclab.comfort import ComfortBand
from hvaclab.control.base import controller_mode
from hvaclab.control.checks import check_controller
from hvaclab.control.economic import EconomicSettings, PowerModel
from hvaclab.control.economic_year import (
    YEAR_INPUTS,
    YearEconomicModels,
    YearEconomicMPC,
    make_economic_year,
)
from hvaclab.errors import ConfigError, ModelFileError
from hvaclab.model.statespace import StateSpaceModel
from hvaclab.observation import Observation
from hvaclab.weather.forecast import Forecast

#: One-node house at 600 s: x+ = 0.95 x + 0.05 T_out + B [u_c, on_c, u_h, on_h]; at full
#: speed it holds 12 K below the outdoor temperature cooling, 18 K above heating.
A, E = 0.95, 0.05
B = (-0.55, -0.05, 0.8, 0.1)


def _models() -> YearEconomicModels:
    model = StateSpaceModel(
        A=np.array([[A]]), B=np.array([B]), E=np.array([[E]]), C=np.array([[1.0]]),
        D=np.zeros((1, 4)), F=np.zeros((1, 1)), sample_time=600.0, input_names=YEAR_INPUTS,
        disturbance_names=("temp_out",), output_names=("temp_in",), output_units=("°C",),
        input_min=(0.23, 1.0, 0.23, 1.0),
    )  # fmt: skip
    cool = PowerModel(p0=150.0, p1=1500.0, p2=300.0, p3=2.0, p4=10.0, standby=8.0)
    heat = PowerModel(p0=150.0, p1=1800.0, p2=300.0, p3=-2.0, p4=-10.0, standby=8.0)
    return YearEconomicModels(model, cool, heat)


BAND = ComfortBand(20.0, 27.0)


def _episode(mpc: YearEconomicMPC, days: float = 6.0):
    """A closed loop on the model itself: outdoors from about 6 °C up to 32 °C and back."""
    n = int(days * 144)
    p = mpc.horizon
    t = np.arange(n + p + 1)
    temp_out = 19.0 - 11.0 * np.cos(2 * np.pi * t / (n + p)) + 2.0 * np.sin(2 * np.pi * t / 144)
    x, mode, command = 21.0, "cool", 0.0
    mpc.reset()
    steps = []
    for k in range(n):
        obs = Observation(600.0 * k, x, 0.008, temp_out[k], 100.0, command, command > 0,
                          command, mode)  # fmt: skip
        fc = Forecast(600.0 * k, 600.0, temp_out[k : k + p + 1].copy(), np.zeros(p + 1))
        command = mpc.step(obs, fc)
        mode = controller_mode(mpc)
        steps.append((command, mode, {**mpc.info(), "temp_in": x}))
        on = 1.0 if command > 0 else 0.0
        inputs = (command, on, 0.0, 0.0) if mode == "cool" else (0.0, 0.0, command, on)
        x = A * x + E * temp_out[k] + float(np.dot(B, inputs))
    return steps


def test_the_year_mpc_heats_cools_or_stays_off_never_heating_and_cooling_at_once():
    mpc = make_economic_year(_models(), band=BAND)
    steps = _episode(mpc)
    modes = [m for c, m, _ in steps if c > 0]
    assert modes.count("heat") > 50 and modes.count("cool") > 50  # both, over the episode
    assert sum(c == 0.0 for c, _, _ in steps) > 50  # and off in between
    for command, mode, info in steps:
        assert info["qp_status"] >= 1
        # The first block plans one mode at most, and the command is that mode's.
        assert info["plan_heat"] == 0.0 or info["plan_cool"] == 0.0
        if command > 0:
            assert mode in ("heat", "cool")
            assert command == pytest.approx(info[f"plan_{mode}"], abs=1e-6) or command == 0.23
            assert 0.23 <= command <= 1.0
    # It keeps the house in the year's band (its model is the plant here), within 0.1 K, once
    # its estimate has settled (it starts as the steady state with an output offset).
    temps = np.array([info["temp_in"] for _, _, info in steps[72:]])
    assert temps.min() > BAND.lower - 0.1 and temps.max() < BAND.upper + 0.1


def test_leaving_out_the_modes_the_free_response_does_not_call_for_changes_no_plan():
    screened = _episode(make_economic_year(_models(), band=BAND), days=3.0)
    full = YearEconomicMPC(_models(), EconomicSettings(band=BAND, binary_blocks=2), screen=False)
    both = _episode(full, days=3.0)
    # The same commands and modes; the plans' far, relaxed blocks may differ a little (a
    # fraction of the other mode where it is not left out), not their decisions.
    for (c1, m1, i1), (c2, m2, i2) in zip(screened, both, strict=True):
        assert c1 == pytest.approx(c2, abs=1e-6)
        if c1 > 0:
            assert m1 == m2
        assert i1["energy_kwh"] == pytest.approx(i2["energy_kwh"], rel=0.01, abs=1e-9)


def test_the_reused_workspace_gives_the_plans_of_daqp_solve():
    fast = _episode(make_economic_year(_models(), band=BAND), days=2.0)
    settings = EconomicSettings(band=BAND, binary_blocks=2)
    reference = _episode(YearEconomicMPC(_models(), settings, fast=False), days=2.0)
    for (c1, m1, _), (c2, m2, _) in zip(fast, reference, strict=True):
        assert c1 == pytest.approx(c2, abs=1e-9) and (c1 == 0 or m1 == m2)


def test_the_contract_holds_and_bad_models_are_errors():
    check_controller(make_economic_year(_models(), band=BAND))
    models = _models()
    with pytest.raises(ConfigError, match="unknown mpc-economic setting"):
        make_economic_year(models, colour="red")
    wrong = StateSpaceModel(
        A=np.array([[A]]), B=np.array([B[:2]]), E=np.array([[E]]), C=np.array([[1.0]]),
        D=np.zeros((1, 2)), F=np.zeros((1, 1)), sample_time=600.0,
        input_names=("speed", "on"), disturbance_names=("temp_out",), output_names=("temp_in",),
        output_units=("°C",), input_min=(0.23, 1.0),
    )  # fmt: skip
    with pytest.raises(ModelFileError, match="speed_cool"):
        YearEconomicMPC(YearEconomicModels(wrong, models.power_cool, models.power_heat))
