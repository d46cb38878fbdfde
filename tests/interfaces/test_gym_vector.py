"""The compiled step of the Gym environments, their vector environment, states and episodes."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import data_equivalence  # noqa: E402
from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402

from hvaclab.bench.kpis import step_kpis  # noqa: E402
from hvaclab.comfort import ComfortBand  # noqa: E402
from hvaclab.errors import ConfigError  # noqa: E402
from hvaclab.interfaces.gym import ENV_ID, ResidentialCoolingEnv  # noqa: E402
from hvaclab.interfaces.gym.vector import ResidentialVectorEnv  # noqa: E402
from hvaclab.plant.state import PlantState  # noqa: E402
from hvaclab.sim.closed_loop import ClosedLoop  # noqa: E402
from hvaclab.sim.scenario import Scenario  # noqa: E402
from hvaclab.weather import load_weather  # noqa: E402

RANDOM = {
    "temp_in": (23.0, 29.0),
    "band_shift": (-1.0, 1.0),
    "forecast_rmse": (0.2, 1.0),
    "unit": {"tau_evap": (30.0, 120.0), "min_off_time": (120.0, 300.0)},
    "house": {"air_changes": (0.4, 1.2)},
    "houses": 3,
}


def _reference(scenario, band, control_step, temp, actions, price=0.25, weight=1.0):
    """The Gym step as it was before the compiled one: a plant, its trace and step_kpis."""
    plant = scenario.plant()
    loop = ClosedLoop(plant)
    mode0 = "heat" if scenario.modes == ("heat",) else "cool"
    obs = loop.reset(initial=PlantState(temp_in=temp, temp_mass=temp, mode=mode0))
    weather = plant.weather
    start = weather.start
    tod = start.hour * 3600.0 + start.minute * 60.0
    both = len(scenario.modes) == 2

    def observe(o):
        t = plant.time
        phase = 2.0 * math.pi * ((tod + t) % 86400.0) / 86400.0
        times = t + 3600.0 * np.arange(1, 7)
        fc = weather.sample(np.clip(times, 0.0, weather.duration))["temp_out"]
        values = [o["temp_in"], o["temp_out"], math.sin(phase), math.cos(phase), *fc]
        if both:
            values.append(1.0 if o["mode"] == "heat" else 0.0)
        return np.clip(values, -50.0, 80.0).astype(np.float32)

    out = [(observe(obs), 0.0)]
    for a in actions:
        u = min(max(float(a), -1.0 if both else 0.0), 1.0)
        mode = "heat" if scenario.modes == ("heat",) else None
        if both and u != 0.0:
            mode = "heat" if u < 0.0 else "cool"
        k0 = plant.k
        obs = loop.advance(control_step, override=abs(u), override_mode=mode)
        trace = plant.trace(k0)
        energy, discomfort = step_kpis(trace["temp_in"], trace["power_elec"], plant.dt, band)
        out.append((observe(obs), -(price * energy + weight * discomfort)))
    return out


@pytest.mark.parametrize("control_step", [60.0, 600.0])
def test_the_compiled_step_equals_the_plant_and_step_kpis(control_step):
    env = ResidentialCoolingEnv(control_step=control_step)
    obs, _ = env.reset(options={"temp_in": 27.0})
    rng = np.random.default_rng(1)
    actions = rng.choice([0.0, 0.1, 0.2, 0.5, 1.0], size=60).astype(np.float32)
    ref = _reference(env.scenario, env.band, control_step, 27.0, actions)
    np.testing.assert_array_equal(obs, ref[0][0])
    for a, (ref_obs, ref_reward) in zip(actions, ref[1:], strict=True):
        obs, reward, *_ = env.step(np.array([a]))
        np.testing.assert_allclose(obs, ref_obs, rtol=0, atol=1e-9)
        assert reward == pytest.approx(ref_reward, rel=1e-9, abs=1e-12)


def test_the_compiled_step_heats_and_cools_as_the_plant():
    # Both modes in a cold spell of the year: heating, changes of mode, defrosts.
    scenario = Scenario(load_weather("tirana-year").select("01-10", 24.0), warmup_hours=0.0,
                        modes=("heat", "cool"))  # fmt: skip
    env = ResidentialCoolingEnv(scenario=scenario, control_step=300.0)
    env.reset(options={"temp_in": 17.0})
    actions = np.array([-1.0] * 150 + [0.0] * 10 + [0.6] * 10 + [-0.4] * 30, dtype=np.float32)
    ref = _reference(scenario, env.band, 300.0, 17.0, actions)
    for a, (ref_obs, ref_reward) in zip(actions, ref[1:], strict=True):
        obs, reward, *_ = env.step(np.array([a]))
        np.testing.assert_allclose(obs, ref_obs, rtol=0, atol=1e-9)
        assert reward == pytest.approx(ref_reward, rel=1e-9, abs=1e-12)
    assert env.plant_state().defrosts >= 1  # the defrost path was exercised


def _single(**kwargs):
    return lambda: ResidentialCoolingEnv(**kwargs)


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_the_vector_env_equals_n_single_envs(mode):
    kwargs = {"control_step": 600.0, "episode_hours": 2.0, "start": "random",
              "randomize": RANDOM}  # fmt: skip
    n = 3
    vec = ResidentialVectorEnv(n, autoreset_mode=mode, **kwargs)
    ref = SyncVectorEnv([_single(**kwargs) for _ in range(n)],
                        autoreset_mode=AutoresetMode(vec.metadata["autoreset_mode"]))  # fmt: skip
    obs_v, info_v = vec.reset(seed=11)
    obs_r, info_r = ref.reset(seed=11)
    assert np.array_equal(obs_v, obs_r)
    assert np.array_equal(info_v["temp_in"], info_r["temp_in"])
    rng = np.random.default_rng(0)
    for _ in range(30):  # 12 steps an episode: autoresets
        action = rng.uniform(0.0, 1.0, size=(n, 1)).astype(np.float32)
        out_v = vec.step(action)
        out_r = ref.step(action)
        for a, b in zip(out_v[:4], out_r[:4], strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)
        for key in ("energy_elec", "discomfort", "command", "time", "power_elec"):
            np.testing.assert_allclose(out_v[4][key], out_r[4][key], rtol=1e-9, atol=1e-9)
        if mode == "same_step" and out_v[3].any():
            for i in np.flatnonzero(out_v[3]):
                assert data_equivalence(out_v[4]["final_obs"][i], out_r[4]["final_obs"][i])
    # The plants drew different houses, units, bands and starts.
    b = vec.batch
    assert len(set(b.k_start)) > 1 and len(set(b.par[:, 7])) > 1 and len(set(b.band[:, 0])) > 1


def test_make_vec_returns_the_native_vector_env_and_gymnasium_wrappers_accept_it():
    envs = gymnasium.make_vec(ENV_ID, num_envs=4, vectorization_mode="vector_entry_point",
                              control_step=60.0, episode_hours=1.0)  # fmt: skip
    assert isinstance(envs, ResidentialVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        wrapped = gymnasium.wrappers.vector.NormalizeObservation(
            gymnasium.wrappers.vector.RecordEpisodeStatistics(envs)
        )
    obs, _ = wrapped.reset(seed=0)
    assert obs.shape == (4, 10) and envs.observation_space.contains(envs.reset(seed=0)[0])
    episodes = 0
    for _ in range(130):  # 60 steps an episode
        obs, _reward, terminated, truncated, info = wrapped.step(wrapped.action_space.sample())
        assert envs.observation_space.shape == obs.shape and not terminated.any()
        episodes += int(truncated.sum())
        if "episode" in info:
            assert np.all(info["episode"]["l"][info["_episode"]] == 60)
    assert episodes == 8
    wrapped.close()


def test_get_state_and_set_state_replay_the_same_rollout():
    env = ResidentialCoolingEnv(control_step=60.0, randomize=RANDOM, start="random",
                                episode_hours=6.0)  # fmt: skip
    env.reset(seed=5)
    for _ in range(40):
        env.step(np.array([0.7]))
    saved = env.get_state()
    first = [env.step(np.array([u])) for u in np.linspace(0, 1, 50)]
    env.set_state(saved)
    again = [env.step(np.array([u])) for u in np.linspace(0, 1, 50)]
    for a, b in zip(first, again, strict=True):
        assert data_equivalence(a, b, exact=True)
    # A twin made alike continues from the saved state too, generator included.
    twin = ResidentialCoolingEnv(control_step=60.0, randomize=RANDOM, start="random",
                                 episode_hours=6.0)  # fmt: skip
    twin.reset(seed=99)
    twin.set_state(saved)
    assert data_equivalence(twin.step(np.array([0.0])), first[0], exact=True)
    env.set_state(saved)
    assert data_equivalence(env.reset()[0], twin.reset()[0], exact=True)  # same generator


def test_vector_state_round_trip_and_seeding():
    vec = ResidentialVectorEnv(8, control_step=60.0, episode_hours=1.0, randomize="default")
    obs0, _ = vec.reset(seed=3)
    again, _ = ResidentialVectorEnv(8, control_step=60.0, episode_hours=1.0,
                                    randomize="default").reset(seed=3)  # fmt: skip
    assert np.array_equal(obs0, again)
    saved = vec.get_state()
    run = [vec.step(np.full((8, 1), 0.5)) for _ in range(70)]
    vec.set_state(saved)
    for out in run:
        assert data_equivalence(vec.step(np.full((8, 1), 0.5)), out, exact=True)


def test_random_starts_cover_the_year_in_both_modes():
    weather = load_weather("tirana-year").select("01-01", 24.0 * 120)  # four months: quick
    scenario = Scenario(weather, warmup_hours=0.0, modes=("heat", "cool"))
    env = ResidentialCoolingEnv(scenario=scenario, start="random", episode_hours=24.0)
    starts = [env.reset(seed=s)[1]["start"] for s in range(40)]
    assert min(starts) < 20 * 86400 and max(starts) > 80 * 86400
    assert all(s % 600.0 == 0.0 and s + 86400.0 <= weather.duration for s in starts)
    assert env.action_space.low[0] == -1.0  # heats and cools
    _obs, info = env.reset(options={"start": 3600.0 * 30})
    assert info["start"] == 108000.0 and info["time"] == 0.0


@pytest.mark.slow
def test_the_year_round_id_heats_and_cools_over_the_year():
    env = gymnasium.make("hvaclab/ResidentialHeatPump-v0", control_step=600.0)
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    months = {env.unwrapped.reset(seed=s)[1]["start"] // (30 * 86400) for s in range(60)}
    assert len(months) >= 8  # starts spread over the year
    assert env.unwrapped.settings.n_episode == 168 * 360
    env.close()


def test_episode_lengths_from_hours_to_the_period():
    short = ResidentialCoolingEnv(control_step=600.0, episode_hours=1.0)
    short.reset(seed=0)
    steps = sum(1 for _ in iter(lambda: short.step(np.array([0.3]))[3], True)) + 1
    assert steps == 6


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: ResidentialVectorEnv(0), "num_envs"),
        (lambda: ResidentialVectorEnv(2.5), "num_envs"),
        (
            lambda: ResidentialVectorEnv(2, randomize={"band_shift": (1.0, -1.0)}),
            r"randomize\['band_shift'\] = \(1, -1\): min > max",
        ),
        (
            lambda: ResidentialCoolingEnv(randomize={"unit": {"tau_evap": (90.0, 30.0)}}),
            r"randomize\['unit'\]\['tau_evap'\].*min > max",
        ),
        (lambda: ResidentialCoolingEnv(temp_in_init=(28.0, 25.0)), "temp_in_init.*min > max"),
        (lambda: ResidentialCoolingEnv(episode_hours=49.0), "episode_hours = 49 h is longer"),
        (lambda: ResidentialVectorEnv(4, episode_hours=72.0), "episode_hours"),
        (
            lambda: ResidentialCoolingEnv(randomize={"unit": {"ua_evap": (500.0, 700.0)}}),
            "performance map",
        ),
        (lambda: ResidentialCoolingEnv(randomize={"bands": 1}), "unknown key"),
        (lambda: ResidentialCoolingEnv(forecast_step=25.0), "forecast_step"),
        (lambda: ResidentialCoolingEnv(start="middle"), "start"),
        (lambda: ResidentialVectorEnv(2, autoreset_mode="sometimes"), "autoreset_mode"),
    ],
)
def test_bad_settings_name_their_argument(make, match):
    with pytest.raises(ConfigError, match=match):
        make()


def test_bad_actions_and_resets_of_the_vector_env():
    vec = ResidentialVectorEnv(2, control_step=60.0, band=ComfortBand(23.0, 26.0))
    with pytest.raises(ConfigError, match="reset"):
        vec.step(np.zeros((2, 1)))
    vec.reset(seed=0)
    with pytest.raises(Exception, match="one command per environment"):
        vec.step(np.zeros(3))
    with pytest.raises(Exception, match="finite"):
        vec.step(np.array([0.5, np.nan]))
    with pytest.raises(ConfigError, match="options\\['start'\\]"):
        vec.reset(options={"start": 47 * 3600.0})
    with pytest.raises(ConfigError, match="seeds"):
        vec.reset(seed=[1, 2, 3])


def _policy(obs):
    # A thermostat that reads the forecast: the agent's inputs all matter.
    return np.clip(0.4 * (obs[0] - 25.5) + 0.02 * (obs[8] - 30.0) + 0.1 * obs[2], 0.0, 1.0)


def test_an_agent_runs_as_a_controller_with_the_environments_observation():
    from hvaclab.interfaces.gym.agent import AgentController
    from hvaclab.plant.plant import Plant
    from hvaclab.sim.closed_loop import run_closed_loop

    env = ResidentialCoolingEnv(control_step=600.0)
    obs, _ = env.reset(options={"temp_in": 27.0})
    commands = []
    for _ in range(200):
        action = _policy(obs)
        obs, _, _, _, info = env.step(np.array([action]))
        commands.append(info["command"])
    seen = []

    def recording(o):
        seen.append(o)
        return _policy(o)

    agent = AgentController(recording, env.settings, tod_start=0.0)
    plant = Plant(weather=env.weather, initial=PlantState(temp_in=27.0, temp_mass=27.0))
    run = run_closed_loop(agent, plant)
    log = run.controller_log["command"].to_numpy()
    np.testing.assert_allclose(log[:200], commands, rtol=0, atol=1e-9)
    env.reset(options={"temp_in": 27.0})
    np.testing.assert_array_equal(seen[0], env.reset(options={"temp_in": 27.0})[0])
    assert run.controller_log["agent_command"].iloc[3] == log[3]
