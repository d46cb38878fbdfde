"""
The plant as a Gymnasium environment: ``hvaclab/ResidentialCooling-v0``.

Importing this module registers the id (Gymnasium is an optional extra: ``pip install
hvaclab[gym]``)::

    import gymnasium as gym
    import hvaclab.interfaces.gym  # noqa: F401  (registers the id)

    env = gym.make("hvaclab/ResidentialCooling-v0", comfort_weight=2.0)
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

``gym.make("hvaclab.interfaces.gym:hvaclab/ResidentialCooling-v0")`` imports it for you.

Action (``Box(0, 1, (1,))``): the compressor command of
:func:`~hvaclab.plant.heat_pump.command_to_speed`, held over the control step: below 0.115 the
unit is off, 0.115 to 0.23 runs at minimum speed (30 rps), 0.23 to 1 maps linearly onto 30 to
120 rps. A restart waits for the anti-short-cycle delay. Actions outside [0, 1] are clipped.

Observation (``Box``, float32): indoor air temperature [°C], outdoor temperature [°C],
sine and cosine of the local time of day, then the outdoor temperature forecast (perfect) at
``forecast_step`` intervals over the next ``forecast_hours`` [°C].

Reward: ``-(price * energy + comfort_weight * discomfort)`` over the control step, with the
electrical energy [kWh] summed exactly over the plant steps and the discomfort [K h] the
trapezoid integral of the distance of the indoor temperature outside the comfort band, the
same definitions as :func:`hvaclab.bench.kpis.kpis`. With the default weights the reward is
in euros.

Episode: the weather period (48 h for the bundled ``tirana-2023-07``). It ends with
``truncated=True`` (a time limit, not a terminal state of the house); ``terminated`` is
always False.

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

import math

import numpy as np

from hvaclab.bench.kpis import step_kpis
from hvaclab.comfort import ComfortBand
from hvaclab.errors import CommandError, ConfigError
from hvaclab.observation import Observation
from hvaclab.plant.state import PlantState
from hvaclab.ranges import is_number
from hvaclab.sim import ClosedLoop
from hvaclab.sim.scenario import Scenario
from hvaclab.units import SECONDS_PER_DAY, SECONDS_PER_HOUR

try:
    import gymnasium
    from gymnasium import spaces
except ImportError:  # pragma: no cover - exercised only without the extra
    raise ConfigError(
        "hvaclab.interfaces.gym needs gymnasium, which is not installed; "
        "install hvaclab[gym] (pip install 'hvaclab[gym]')"
    ) from None

#: The registered id.
ENV_ID = "hvaclab/ResidentialCooling-v0"
#: Default electricity price of the reward: a weight of the energy term, illustrative (a
#: typical European residential tariff); the BOPTEST service's tariffs are
#: :mod:`hvaclab.interfaces.boptest.scenario`'s. [€/kWh]
DEFAULT_PRICE = 0.25
#: Bounds of the temperatures in the observation (values are clipped into them). [°C]
TEMP_LOW, TEMP_HIGH = -50.0, 80.0


class ResidentialCoolingEnv(gymnasium.Env):
    """
    The default house and air conditioner under a weather period, one control step a call.

    Parameters
    ----------
    control_step : float, default 600
        Time the action is held; a multiple of the plant step (10 s). [s]
    forecast_hours : float, default 6
        Outdoor temperature forecast in the observation, this far ahead. [h]
    forecast_step : float, default 3600
        Spacing of the forecast points. [s]
    price : float, default 0.25
        Electricity price, the weight of the energy term. [€/kWh]
    comfort_weight : float, default 1
        Weight of the discomfort term. [€/(K h)]
    band : ComfortBand, optional
        Comfort definition (default: the study's, 24-27 °C); the reward scores it on the air
        temperature, so a band on the operative temperature is refused.
    temp_in_init : float or (float, float), default (25, 28)
        Initial indoor (air and mass) temperature, or the range it is drawn from uniformly
        with the generator seeded by ``reset(seed=...)``. ``reset(options={"temp_in": x})``
        overrides it for one episode. [°C]
    weather, house, heat_pump : optional
        As for :class:`~hvaclab.sim.scenario.Scenario` (defaults: ``tirana-2023-07``, the
        default 120 m2 house and 8 kW-class unit).
    scenario : Scenario, optional
        The scenario instead (its plant, from the start of its warm-up; its band unless
        ``band`` is given); then ``weather``, ``house`` and ``heat_pump`` must be left out.
    render_mode : None
        No rendering is offered.

    Notes
    -----
    A step simulates the plant one 10 s step at a time to integrate energy and discomfort
    exactly: about 2-3 ms for a 600 s step, under a second for a 48 h episode.
    """

    metadata = {"render_modes": []}  # noqa: RUF012 - Gymnasium declares it an instance attribute

    def __init__(
        self,
        *,
        control_step: float = 600.0,
        forecast_hours: float = 6.0,
        forecast_step: float = 3600.0,
        price: float = DEFAULT_PRICE,
        comfort_weight: float = 1.0,
        band: ComfortBand | None = None,
        temp_in_init: float | tuple[float, float] = (25.0, 28.0),
        weather=None,
        house=None,
        heat_pump=None,
        scenario: Scenario | None = None,
        render_mode: str | None = None,
    ):

        if render_mode is not None:
            raise ConfigError(f"render_mode {render_mode!r}: this environment does not render")
        self.render_mode = None
        self.price = _non_negative("price", price)
        self.comfort_weight = _non_negative("comfort_weight", comfort_weight)
        if scenario is None:
            parts = {"weather": weather, "house": house, "heat_pump": heat_pump}
            scenario = Scenario(**{k: v for k, v in parts.items() if v is not None},
                                warmup_hours=0.0)  # fmt: skip
        elif any(v is not None for v in (weather, house, heat_pump)):
            raise ConfigError("give either a scenario or weather/house/heat_pump, not both")
        self.scenario = scenario
        self.modes = scenario.modes
        self.band = band or scenario.score_band
        if self.band.basis != "air":
            raise ConfigError(
                f"the Gym env scores comfort on the air temperature; band {self.band.label!r} "
                "is on the operative temperature"
            )
        self.plant = scenario.plant()
        # The one closed loop, without a controller: the agent's action is the override.
        self.loop = ClosedLoop(self.plant)
        dt = self.plant.dt
        control_step = _non_negative("control_step", control_step)
        n = control_step / dt
        if control_step == 0.0 or abs(n - round(n)) > 1e-9:
            raise ConfigError(
                f"control_step = {control_step:g} s must be a positive multiple of the plant "
                f"step {dt:g} s"
            )
        self.control_step = float(control_step)
        self._n_plant = round(n)
        self.forecast_step = _non_negative("forecast_step", forecast_step)
        hours = _non_negative("forecast_hours", forecast_hours)
        if self.forecast_step == 0.0:
            raise ConfigError("forecast_step must be positive")
        self.n_forecast = math.floor(hours * SECONDS_PER_HOUR / self.forecast_step + 1e-9)
        if self.n_forecast > 1000:
            raise ConfigError(f"{self.n_forecast} forecast points; at most 1000 allowed")
        self.forecast_hours = float(hours)
        if isinstance(temp_in_init, int | float):
            low = high = float(temp_in_init)
        else:
            try:
                low, high = (float(v) for v in temp_in_init)
            except (TypeError, ValueError):
                raise ConfigError(
                    f"temp_in_init {temp_in_init!r} must be a number or a (low, high) pair"
                ) from None
        if not (math.isfinite(low) and math.isfinite(high) and low <= high):
            raise ConfigError(f"temp_in_init range {low}..{high} °C is not a finite low <= high")
        self.temp_in_init = (low, high)
        start = self.plant.weather.start
        self._tod_start = start.hour * SECONDS_PER_HOUR + start.minute * 60.0 + start.second
        both = len(self.modes) == 2
        size = 4 + self.n_forecast + (1 if both else 0)
        low_obs = np.full(size, TEMP_LOW, dtype=np.float32)
        high_obs = np.full(size, TEMP_HIGH, dtype=np.float32)
        low_obs[2:4], high_obs[2:4] = -1.0, 1.0
        if both:  # the unit's mode: 1 heating, 0 cooling
            low_obs[-1], high_obs[-1] = 0.0, 1.0
        self.observation_space = spaces.Box(low_obs, high_obs, dtype=np.float32)
        self.action_space = spaces.Box(-1.0 if both else 0.0, 1.0, shape=(1,), dtype=np.float32)
        self._low_obs, self._high_obs = low_obs, high_obs
        self._plant_obs: Observation | None = None

    # -- the Gymnasium protocol -----------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """
        Start an episode at the beginning of the weather period, the unit off.

        Parameters
        ----------
        seed : int, optional
            Seeds the generator that draws the initial indoor temperature.
        options : dict, optional
            ``{"temp_in": float}``: this episode's initial indoor temperature. [°C]

        Returns
        -------
        observation, info
        """
        super().reset(seed=seed)
        options = dict(options or {})
        temp = options.pop("temp_in", None)
        if options:
            raise ConfigError(f"unknown reset option(s) {', '.join(map(repr, options))}")
        if temp is None:
            low, high = self.temp_in_init
            temp = float(self.np_random.uniform(low, high)) if high > low else low
        mode = "heat" if self.modes == ("heat",) else "cool"
        state = PlantState(temp_in=float(temp), temp_mass=float(temp), mode=mode)
        self._plant_obs = self.loop.reset(seed=seed, initial=state)
        return self._observation(), self._info(0.0, 0.0, self._plant_obs["power_elec"])

    def step(self, action):
        """
        Hold the command ``action`` for ``control_step`` seconds.

        Returns
        -------
        observation, reward, terminated, truncated, info
            ``info``: ``time`` [s], ``temp_in`` [°C], ``command`` [-], ``power_elec`` (mean
            over the step) [W], ``energy_elec`` [kWh], ``discomfort`` [K h], ``cost`` [€].
        """
        if self._plant_obs is None:
            raise ConfigError("call reset() before step()")
        plant = self.plant
        if plant.done:
            raise ConfigError("the episode has ended (the weather period is over); call reset()")
        u = _command(action, low=-1.0 if len(self.modes) == 2 else 0.0)
        mode = None  # the unit's mode held (a cooling-only env, or an action of 0)
        if self.modes == ("heat",):
            mode = "heat"
        elif len(self.modes) == 2 and u != 0.0:
            mode = "heat" if u < 0.0 else "cool"
        k0 = plant.k
        self._plant_obs = self.loop.advance(self.control_step, override=abs(u),
                                            override_mode=mode)  # fmt: skip
        trace = plant.trace(k0)
        energy, discomfort = step_kpis(trace["temp_in"], trace["power_elec"], plant.dt, self.band)
        n = plant.k - k0
        reward = -(self.price * energy + self.comfort_weight * discomfort)
        mean_power = float(np.mean(trace["power_elec"])) if n else 0.0
        return (
            self._observation(),
            float(reward),
            False,
            bool(plant.done),
            self._info(energy, discomfort, mean_power),
        )

    # -- helpers --------------------------------------------------------------------------

    def _observation(self) -> np.ndarray:
        o = self._plant_obs
        if o is None:
            raise CommandError("call reset() before step()")
        t = self.plant.time
        phase = 2.0 * math.pi * ((self._tod_start + t) % SECONDS_PER_DAY) / SECONDS_PER_DAY
        values = np.empty(self._low_obs.size, dtype=np.float64)
        values[0] = o["temp_in"]
        values[1] = o["temp_out"]
        values[2] = math.sin(phase)
        values[3] = math.cos(phase)
        if self.n_forecast:
            weather = self.plant.weather
            times = t + self.forecast_step * np.arange(1, self.n_forecast + 1)
            forecast = weather.sample(np.clip(times, 0.0, weather.duration))["temp_out"]
            values[4 : 4 + self.n_forecast] = forecast
        if len(self.modes) == 2:
            values[-1] = 1.0 if o["mode"] == "heat" else 0.0
        return np.clip(values, self._low_obs, self._high_obs).astype(np.float32)

    def _info(self, energy: float, discomfort: float, power: float) -> dict:
        o = self._plant_obs
        if o is None:
            raise CommandError("call reset() before step()")
        return {
            "time": float(self.plant.time),
            "temp_in": float(o["temp_in"]),
            "command": float(o["command"]),
            "power_elec": float(power),
            "energy_elec": float(energy),
            "discomfort": float(discomfort),
            "cost": float(self.price * energy),
        }


def _non_negative(name: str, value) -> float:
    if not is_number(value):
        raise ConfigError(f"{name} = {value!r} must be a finite number")
    if value < 0.0:
        raise ConfigError(f"{name} = {value!r} must be non-negative")
    return float(value)


def _command(action, low: float = 0.0) -> float:
    """The command in an action: one finite number, clipped to [``low``, 1]."""
    try:
        values = np.asarray(action, dtype=float).ravel()
    except (TypeError, ValueError):
        raise CommandError(f"action {action!r} is not a number") from None
    if values.size != 1:
        raise CommandError(f"action must hold one command, got {values.size} values")
    u = float(values[0])
    if not math.isfinite(u):
        raise CommandError(f"action {u} is not a finite command")
    return min(max(u, low), 1.0)


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point=f"{__name__}:ResidentialCoolingEnv")
