"""Controllers: protocol, classical laws, the gradient rule, tuning, and closed-loop behaviour."""

from __future__ import annotations

import numpy as np
import pytest

from hvaclab.control import (
    PI,
    ComfortBand,
    Controller,
    GradientShutdown,
    OnOff,
    check_controller,
    make,
    registered,
    spec,
)
from hvaclab.control.base import command_min_of, is_feasible_command
from hvaclab.control.classical import DEFAULT_KP, DEFAULT_TI
from hvaclab.design import build, fit_fopdt, simc_pi, tune_pi
from hvaclab.errors import ConfigError
from hvaclab.sim import (
    Forecast,
    ForecastSpec,
    NoisyForecast,
    PerfectForecast,
    PersistenceForecast,
    run_closed_loop,
)
from hvaclab.weather import tirana_2023_07

STUDY_IDS = (
    "on-off",
    "pi-hysteresis",
    "pi-variable-setpoint",
    "pi-variable-setpoint-gradient",
)
#: The default unit's smallest running command, passed where a test builds a PI by hand.
COMMAND_MIN = 0.23


def _obs(temp_in, temp_out=30.0, time=0.0):
    return {"time": time, "temp_in": temp_in, "temp_out": temp_out, "hum_ratio_in": 0.01,
            "power_elec": 0.0, "speed": 0.0, "running": False}  # fmt: skip


def _fc(temps, step=60.0):
    temps = np.asarray(temps, dtype=float)
    return Forecast(time=0.0, step=step, temp_out=temps, ghi=np.zeros_like(temps))


def test_study_controllers_are_registered():
    assert set(STUDY_IDS) <= set(registered())


@pytest.fixture(scope="module")
def plant(default_plant):
    """The default plant (its designs are cached once per process by design.build)."""
    return default_plant


@pytest.mark.parametrize("controller_id", registered())
def test_every_registered_controller_passes_the_contract_checker(controller_id, plant):
    controller, _ = build(controller_id, plant)
    assert command_min_of(controller) in (None, plant.heat_pump.command_min), controller_id
    check_controller(controller)


@pytest.mark.parametrize(
    "controller_id", ["pi-hysteresis", "pi-variable-setpoint", "pi-variable-setpoint-gradient"]
)
def test_a_pi_without_the_units_smallest_command_is_a_one_line_config_error(controller_id):
    # A PI has no model to take it from, and no default unit to fall back on.
    with pytest.raises(ConfigError, match=r"smallest running command: command_min=") as err:
        make(controller_id)
    assert "hvaclab.design.build(controller_id, plant)" in str(err.value)
    assert "\n" not in str(err.value)
    with pytest.raises(ConfigError, match="command_min"):
        PI(setpoint=26.0)
    assert command_min_of(make(controller_id, command_min=0.3)) == 0.3  # wrapped or not


def test_on_off_needs_no_smallest_command():
    controller = make("on-off")
    assert command_min_of(controller) is None
    check_controller(controller)


def test_the_feasible_command_needs_its_smallest_command():
    assert is_feasible_command(0.0, 0.3) and is_feasible_command(0.3, 0.3)
    assert not is_feasible_command(0.25, 0.3) and is_feasible_command(0.25, 0.23)
    assert not is_feasible_command(1, 0.23)  # a Python float only
    with pytest.raises(TypeError):
        is_feasible_command(0.5)  # type: ignore[call-arg]


@pytest.mark.parametrize(
    "controller_id", [cid for cid in registered() if spec(cid).design is not None]
)
def test_model_based_controllers_without_a_design_are_config_errors(controller_id):
    # No silent fallback to a model identified on the default plant.
    name = spec(controller_id).design
    with pytest.raises(ConfigError, match=rf"hvaclab\.design\.{name}"):
        make(controller_id)


def test_model_free_controllers_refuse_a_design():
    with pytest.raises(ConfigError, match="model-free"):
        make("pi-hysteresis", design=object())


def test_checker_catches_a_broken_controller():
    class Bad(Controller):
        id = "bad"

        def step(self, observation, forecast):
            return 0.1  # infeasible: between off and minimum speed

    with pytest.raises(AssertionError, match=r"0\.23"):
        check_controller(Bad(), command_min=0.23)
    check_controller(Bad())  # it declares no smallest command: 0.1 lies in [0, 1]

    class BadWithItsMinimum(Bad):
        command_min = 0.3  # the checker takes the controller's own (command_min_of)

    with pytest.raises(AssertionError, match=r"\[0\.3, 1\]"):
        check_controller(BadWithItsMinimum())

    class Drifting(Controller):
        id = "drifting"
        calls = 0

        def step(self, observation, forecast):
            Drifting.calls += 1  # state that reset() does not clear
            return 1.0 if Drifting.calls % 7 == 0 else 0.0

    with pytest.raises(AssertionError, match="deterministic"):
        check_controller(Drifting())


def test_on_off_hysteresis_logic():
    c = OnOff(setpoint=26.0, hysteresis=1.0)
    seq = [26.5, 27.2, 26.5, 25.5, 24.9, 25.5, 26.9, 27.1]
    out = [c.step(_obs(t), _fc([30, 30])) for t in seq]
    assert out == [0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0]


def test_pi_clips_to_minimum_speed_and_switches_off_below_the_band():
    c = PI(setpoint=26.0, hysteresis=1.0, command_min=COMMAND_MIN)
    assert c.step(_obs(26.5), _fc([30, 30])) == 0.0  # off until above the band
    u = c.step(_obs(27.2), _fc([30, 30]))
    # Bumpless start at minimum speed, plus one sample of integral action:
    # 0.23 + kp * dt / ti * error.
    assert u == pytest.approx(0.23 + DEFAULT_KP * 60.0 / DEFAULT_TI * 1.2, rel=1e-9)
    assert 0.23 <= c.step(_obs(26.2), _fc([30, 30])) <= 1.0
    assert c.step(_obs(24.9), _fc([30, 30])) == 0.0  # below setpoint - hysteresis


def test_pi_anti_windup_stops_the_integrator_at_saturation():
    c = PI(setpoint=26.0, hysteresis=1.0, kp=0.8, ti=600.0, command_min=COMMAND_MIN)
    c.step(_obs(27.5), _fc([30, 30]))
    for _ in range(200):  # a long time far above the set-point: saturated at 1
        assert c.step(_obs(29.0), _fc([30, 30])) == 1.0
    frozen = c.info()["integral"]
    # Without anti-windup the integral would have grown by kp*dt/ti*3 K each step (200 x 0.24).
    assert frozen < 1.0
    # Back near the set-point the command leaves saturation within a few samples.
    commands = [c.step(_obs(26.0), _fc([30, 30])) for _ in range(5)]
    assert commands[-1] < 1.0


def test_variable_setpoint_follows_outdoor_minus_offset_clipped_to_the_band():
    c = PI(variable_setpoint=True, offset=5.0, band=ComfortBand(24.0, 27.0), command_min=0.23)
    assert c.current_setpoint(_obs(26, temp_out=30.5)) == pytest.approx(25.5)
    assert c.current_setpoint(_obs(26, temp_out=40.0)) == 27.0
    assert c.current_setpoint(_obs(26, temp_out=25.0)) == 24.0
    assert c.id == "pi-variable-setpoint"


def test_gradient_rule_forces_off_only_when_falling_and_near_the_upper_limit():
    class AlwaysOn(Controller):
        id = "always-on"

        def step(self, observation, forecast):
            return 1.0

    g = GradientShutdown(AlwaysOn(), delta=1.0, band=ComfortBand(24.0, 27.0))
    assert g.step(_obs(26), _fc([27.8, 27.5])) == 0.0  # falling, 0.8 K above the limit
    assert g.info()["shutdown"] == 1.0
    assert g.step(_obs(26), _fc([27.8, 28.1])) == 1.0  # rising
    assert g.step(_obs(26), _fc([30.0, 29.0])) == 1.0  # falling but 3 K above
    assert g.step(_obs(26), _fc([28.0, 27.9])) == 0.0  # exactly delta above: acts
    assert g.id == "always-on-gradient"


@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: OnOff(hysteresis=-1.0), "hysteresis"),
        (lambda: OnOff(setpoint=50.0), "setpoint"),
        (lambda: PI(kp=-0.5, command_min=COMMAND_MIN), "kp"),
        (lambda: PI(ti=0.0, command_min=COMMAND_MIN), "ti"),
        (lambda: PI(sample_time=float("nan"), command_min=COMMAND_MIN), "sample_time"),
        (lambda: PI(command_min=-0.1), "command_min"),
        (lambda: ComfortBand(27.0, 24.0), "comfort band"),
        (lambda: GradientShutdown(OnOff(), delta=-1.0), "delta"),
        (lambda: make("no-such-controller"), "unknown controller"),
    ],
)
def test_bad_settings_are_clear_config_errors(factory, match):
    with pytest.raises(ConfigError, match=match):
        factory()


# --- forecasts -------------------------------------------------------------------------------


def test_forecast_providers():
    weather = tirana_2023_07()
    truth = PerfectForecast(weather)(3600.0, 600.0, 6)
    np.testing.assert_allclose(
        truth.temp_out, weather.sample(3600.0 + 600.0 * np.arange(7))["temp_out"], rtol=0, atol=0
    )
    held = PersistenceForecast(weather)(3600.0, 600.0, 6)
    assert np.all(held.temp_out == truth.temp_out[0])
    # Past the end of the period the truth is held at its last value (no crash).
    late = PerfectForecast(weather)(weather.duration - 600.0, 600.0, 6)
    assert late.temp_out[-1] == pytest.approx(weather.sample(weather.duration)["temp_out"])


def test_noisy_forecast_rmse_grows_with_lead_time_and_is_seeded():
    weather = tirana_2023_07()
    provider = NoisyForecast(weather, rmse=1.0, seed=3)
    errors = np.array(
        [provider(0.0, 600.0, 72).temp_out - PerfectForecast(weather)(0.0, 600.0, 72).temp_out
         for _ in range(400)]
    )  # fmt: skip
    rmse = np.sqrt((errors**2).mean(axis=0))
    assert rmse[0] == 0.0  # now is known
    # AR(1) with a 3 h correlation time: RMSE sigma*sqrt(1 - phi^(2k)); 400 draws give about
    # 4 % sampling error on an RMSE, hence 12 %.
    phi = np.exp(-600.0 / (3 * 3600.0))
    expected = np.sqrt(1 - phi ** (2 * np.arange(73)))
    np.testing.assert_allclose(rmse[6:], expected[6:], rtol=0.12)
    a = NoisyForecast(weather, 0.5, seed=1)(0.0, 600.0, 10).temp_out
    b = NoisyForecast(weather, 0.5, seed=1)(0.0, 600.0, 10).temp_out
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ConfigError):
        ForecastSpec.parse("noisy:-1")
    with pytest.raises(ConfigError, match="unknown forecast"):
        ForecastSpec.parse("oracle")


# --- tuning ----------------------------------------------------------------------------------


def test_fopdt_fit_recovers_a_known_process():
    t = np.arange(0.0, 3600.0, 10.0)
    response = -3.0 * 0.2 * (1 - np.exp(-np.clip(t - 90.0, 0, None) / 1500.0))
    gain, tau, theta = fit_fopdt(t, response, 0.2)
    assert gain == pytest.approx(-3.0, rel=1e-4)
    assert tau == pytest.approx(1500.0, rel=1e-4)
    assert theta == pytest.approx(90.0, abs=0.5)
    kp, ti = simc_pi(gain, tau, theta, tau_c=600.0)
    assert kp == pytest.approx(1500.0 / (3.0 * 690.0))
    assert ti == pytest.approx(1500.0)


def test_default_pi_gains_are_what_the_documented_tuning_gives_on_the_default_plant():
    # If the plant changes enough to detune the PI, this fails: re-run tune_pi and update
    # DEFAULT_KP / DEFAULT_TI. 5 %: the constants are rounded to two or three figures.
    tuned = tune_pi()
    assert tuned.kp == pytest.approx(DEFAULT_KP, rel=0.05)
    assert tuned.ti == pytest.approx(DEFAULT_TI, rel=0.05)


# --- closed loop on the default plant (48 h, perfect forecast) --------------------------------


@pytest.fixture(scope="module")
def runs(plant):
    return {cid: run_closed_loop(build(cid, plant)[0], plant) for cid in STUDY_IDS}


def test_every_controller_keeps_the_mean_indoor_temperature_in_the_band(runs):
    band = ComfortBand()
    for cid, run in runs.items():
        mean = run.plant.timeseries["temp_in"].mean()
        assert band.lower <= mean <= band.upper, cid


def test_on_off_stays_within_its_hysteresis_band_plus_half_a_kelvin(runs):
    temp = runs["on-off"].plant.timeseries["temp_in"]
    # After the start-up transient (the run starts at 26 °C, inside the band).
    assert temp.min() >= 25.0 - 0.5 and temp.max() <= 27.0 + 0.5


def test_pi_uses_less_energy_and_fewer_starts_than_on_off(runs):
    on_off, pi = runs["on-off"].plant.summary(), runs["pi-hysteresis"].plant.summary()
    assert pi["energy_elec"] < on_off["energy_elec"]
    assert pi["compressor_starts"] < on_off["compressor_starts"]


def test_gradient_rule_saves_energy_against_the_same_pi(runs):
    plain = runs["pi-variable-setpoint"].plant.summary()["energy_elec"]
    gradient = runs["pi-variable-setpoint-gradient"].plant.summary()["energy_elec"]
    assert gradient < plain
    log = runs["pi-variable-setpoint-gradient"].controller_log
    assert log["shutdown"].sum() > 0


def test_closed_loop_log_and_timeseries(runs):
    run = runs["pi-hysteresis"]
    log = run.controller_log
    assert len(log) == 48 * 60  # one call a minute
    assert set(log.columns) >= {"command", "solve_time_us", "setpoint"}
    ts = run.timeseries
    # The plant held each command for the whole minute (zero-order hold).
    held = ts["command"].to_numpy().reshape(-1, 6)
    assert np.all(held == held[:, :1])
    np.testing.assert_array_equal(held[:, 0], log["command"].to_numpy())
    summary = run.summary()
    assert summary["solve_time_us_p99"] >= summary["solve_time_us_p50"] > 0


def test_noisy_forecast_errors_are_the_ar1_recursion_written_out():
    """The vectorised errors equal e_k = phi e_(k-1) + w_k computed step by step from the same
    draws, bit for bit, and a horizon of 0 draws nothing (the next issue is unchanged)."""
    weather = tirana_2023_07()
    step, horizon, rmse = 900.0, 48, 0.7
    provider = NoisyForecast(weather, rmse, seed=5)
    truth = PerfectForecast(weather)
    rng = np.random.default_rng(5)
    phi = np.exp(-step / (3 * 3600.0))
    for issue in range(6):
        t = issue * step
        if issue == 2:  # a controller that looks at now only
            now = provider(t, step, 0)
            np.testing.assert_array_equal(now.temp_out, truth(t, step, 0).temp_out)
            continue
        shocks = rng.standard_normal(horizon) * rmse * np.sqrt(1.0 - phi * phi)
        error = [0.0]
        for k in range(1, horizon + 1):
            error.append(phi * error[-1] + shocks[k - 1])
        expected = truth(t, step, horizon).temp_out + np.array(error)
        np.testing.assert_array_equal(provider(t, step, horizon).temp_out, expected)
