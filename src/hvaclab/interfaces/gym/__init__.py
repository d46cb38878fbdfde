"""
The plant as Gymnasium environments, single and vectorised.

Importing this package registers the ids (Gymnasium is an optional extra: ``pip install
hvaclab[gym]``)::

    import gymnasium as gym
    import hvaclab.interfaces.gym  # noqa: F401  (registers the ids)

    env = gym.make("hvaclab/ResidentialCooling-v0", comfort_weight=2.0)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

    envs = gym.make_vec("hvaclab/ResidentialCooling-v0", num_envs=256,
                        vectorization_mode="vector_entry_point", control_step=60.0)

``gym.make("hvaclab.interfaces.gym:hvaclab/ResidentialCooling-v0")`` imports it for you.

- ``hvaclab/ResidentialCooling-v0``: the default house and unit under a weather period (by
  default the bundled 48 h ``tirana-2023-07``), cooling, episodes from its start;
- ``hvaclab/ResidentialHeatPump-v0``: the same house and reversible unit over the synthetic
  Tirana year, heating and cooling, week-long episodes starting anywhere in the year
  (:func:`~hvaclab.interfaces.gym.vector.year_env`).

Both have a native vector environment
(:class:`~hvaclab.interfaces.gym.vector.ResidentialVectorEnv`): ``gymnasium.make_vec(id,
num_envs=N, vectorization_mode="vector_entry_point")`` advances the N plants in one compiled
call.

Action (``Box(0, 1, (1,))``): the compressor command of
:func:`~hvaclab.plant.heat_pump.command_to_speed`, held over the control step: below 0.115 the
unit is off, 0.115 to 0.23 runs at minimum speed (30 rps), 0.23 to 1 maps linearly onto 30 to
120 rps. A restart waits for the anti-short-cycle delay. Actions outside [0, 1] are clipped.

Observation (``Box``, float32): indoor air temperature [°C], outdoor temperature [°C],
sine and cosine of the local time of day, then the outdoor temperature forecast (perfect, or
with an AR(1) error of a drawn RMSE) at ``forecast_step`` intervals over the next
``forecast_hours`` [°C].

Reward: ``-(price * energy + comfort_weight * discomfort)`` over the control step, with the
electrical energy [kWh] summed exactly over the plant steps and the discomfort [K h] the
trapezoid integral of the distance of the indoor temperature outside the comfort band, the
same definitions as :func:`hvaclab.bench.kpis.kpis`. With the default weights the reward is
in euros.

Episode: ``episode_hours`` (default: the weather period, 48 h for ``tirana-2023-07``) from
the period's start or, ``start="random"``, from a start drawn on the control-step grid. It
ends with ``truncated=True`` (a time limit, not a terminal state of the house);
``terminated`` is always False.

Heating: a scenario whose unit heats (``Scenario(modes=...)``) heats with the same action
(``("heat",)``: ``Box(0, 1)``, the command in heating), or, heating and cooling
(``("heat", "cool")``), takes ``Box(-1, 1)``: a negative action heats at its magnitude, a
positive one cools, 0 stops the unit in its mode (a change of mode stops a running
compressor, as the plant's valve does). The observation then ends with the unit's mode (1
heating, 0 cooling), and the reward scores the scenario's band
(:attr:`~hvaclab.sim.scenario.Scenario.score_band`: the year's, from the heating band's lower
limit to the cooling band's upper).
"""

from __future__ import annotations

from hvaclab.errors import ConfigError

try:
    import gymnasium
except ImportError:  # pragma: no cover - exercised only without the extra
    raise ConfigError(
        "hvaclab.interfaces.gym needs gymnasium, which is not installed; "
        "install hvaclab[gym] (pip install 'hvaclab[gym]')"
    ) from None

from hvaclab.interfaces.gym.engine import DEFAULT_PRICE, TEMP_HIGH, TEMP_LOW
from hvaclab.interfaces.gym.randomization import DOMAIN_RANGES, UNIT_FIELDS, Randomization
from hvaclab.interfaces.gym.single import ResidentialCoolingEnv

__all__ = [
    "DEFAULT_PRICE",
    "DOMAIN_RANGES",
    "ENV_ID",
    "TEMP_HIGH",
    "TEMP_LOW",
    "UNIT_FIELDS",
    "YEAR_ID",
    "Randomization",
    "ResidentialCoolingEnv",
]

#: The registered id of the cooling environment.
ENV_ID = "hvaclab/ResidentialCooling-v0"
#: The registered id of the year-round environment (heating and cooling).
YEAR_ID = "hvaclab/ResidentialHeatPump-v0"

_HERE = "hvaclab.interfaces.gym"
if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point=f"{_HERE}.single:ResidentialCoolingEnv",
        vector_entry_point=f"{_HERE}.vector:ResidentialVectorEnv",
    )
if YEAR_ID not in gymnasium.registry:
    gymnasium.register(
        id=YEAR_ID,
        entry_point=f"{_HERE}.vector:year_env",
        vector_entry_point=f"{_HERE}.vector:year_vector_env",
    )
