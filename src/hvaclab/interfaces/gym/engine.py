"""
The learning environments' engine: their settings, a batch of plants and its episodes.

:class:`Settings` checks an environment's arguments once and builds what its plants share (the
weather's boundary, the houses, the maps; :class:`~hvaclab.sim.batched.Boundary`).
:class:`Batch` holds ``n`` plants' states and episodes and advances them with
:func:`hvaclab.sim.batched.step_batch`; the single environment is a batch of one, the vector
environment a batch of ``num_envs``, so both compute the same numbers.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hvaclab.comfort import ComfortBand
from hvaclab.errors import CommandError, ConfigError
from hvaclab.interfaces.gym.randomization import Randomization, draw
from hvaclab.observation import Observation
from hvaclab.plant import kernel, packing
from hvaclab.plant.heat_pump import HeatPumpParams, speed_to_command
from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.ranges import is_number
from hvaclab.sim import batched
from hvaclab.sim.scenario import Scenario
from hvaclab.units import SECONDS_PER_HOUR

#: Default electricity price of the reward: a weight of the energy term, illustrative (a
#: typical European residential tariff); the BOPTEST service's tariffs are
#: :mod:`hvaclab.interfaces.boptest.scenario`'s. [€/kWh]
DEFAULT_PRICE = 0.25
#: Bounds of the temperatures in the observation (values are clipped into them). [°C]
TEMP_LOW, TEMP_HIGH = -50.0, 80.0
#: The reset options an environment takes.
RESET_OPTIONS = ("temp_in", "start")


def non_negative(name: str, value) -> float:
    """A finite non-negative number, or a :class:`ConfigError` naming the argument."""
    if not is_number(value):
        raise ConfigError(f"{name} = {value!r} must be a finite number")
    if value < 0.0:
        raise ConfigError(f"{name} = {value!r} must be non-negative")
    return float(value)


class Settings:
    """
    An environment's arguments, checked, and what its plants share.

    The arguments are :class:`~hvaclab.interfaces.gym.single.ResidentialCoolingEnv`'s.
    """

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
        episode_hours: float | None = None,
        start: str = "fixed",
        randomize=None,
        render_mode: str | None = None,
    ):
        if render_mode is not None:
            raise ConfigError(f"render_mode {render_mode!r}: this environment does not render")
        self.price = non_negative("price", price)
        self.comfort_weight = non_negative("comfort_weight", comfort_weight)
        if scenario is None:
            parts = {"weather": weather, "house": house, "heat_pump": heat_pump}
            scenario = Scenario(**{k: v for k, v in parts.items() if v is not None},
                                warmup_hours=0.0)  # fmt: skip
        elif any(v is not None for v in (weather, house, heat_pump)):
            raise ConfigError("give either a scenario or weather/house/heat_pump, not both")
        self.scenario = scenario
        self.modes = scenario.modes
        self.band = band or scenario.score_band
        if not isinstance(self.band, ComfortBand):
            raise ConfigError(f"band must be a ComfortBand, got {type(self.band).__name__}")
        if self.band.basis != "air":
            raise ConfigError(
                f"the Gym env scores comfort on the air temperature; band {self.band.label!r} "
                "is on the operative temperature"
            )
        self.randomization = Randomization.parse(randomize, temp_in=temp_in_init)
        if start not in ("fixed", "random"):
            raise ConfigError(f"start = {start!r} must be 'fixed' or 'random'")
        self.start = start
        if not kernel.AVAILABLE:
            raise ConfigError("the Gym environments need numba, which is not installed")
        houses = self.randomization.house_pool(scenario.house, seed=scenario.seed)
        self.heat_pump = scenario.heat_pump
        self.networks = []
        for j, h in enumerate(houses):  # one plant at a time: a year's costs 0.5 GB to build
            plant = Plant(h, scenario.heat_pump, scenario.plant_weather, dt=scenario.dt)
            if j == 0:
                self.boundary = batched.Boundary.from_plant(plant, heating=scenario.heats)
                self.weather = plant.weather  # the period's: warm-up (if any), the scenario's
            else:
                self.boundary.add_house(plant)
            self.networks.append((plant.house, plant.network, plant._ad, plant._bd))
            del plant
        dt = self.boundary.dt
        self.dt = dt
        control_step = non_negative("control_step", control_step)
        n = control_step / dt
        if control_step == 0.0 or abs(n - round(n)) > 1e-9:
            raise ConfigError(
                f"control_step = {control_step:g} s must be a positive multiple of the plant "
                f"step {dt:g} s"
            )
        self.control_step = float(control_step)
        self.n_plant = round(n)
        self.forecast_step = non_negative("forecast_step", forecast_step)
        hours = non_negative("forecast_hours", forecast_hours)
        if self.forecast_step == 0.0:
            raise ConfigError("forecast_step must be positive")
        self.n_forecast = math.floor(hours * SECONDS_PER_HOUR / self.forecast_step + 1e-9)
        if self.n_forecast > 1000:
            raise ConfigError(f"{self.n_forecast} forecast points; at most 1000 allowed")
        stride = self.forecast_step / dt
        if self.n_forecast and abs(stride - round(stride)) > 1e-9:
            raise ConfigError(
                f"forecast_step = {self.forecast_step:g} s must be a multiple of the plant step "
                f"{dt:g} s"
            )
        self.fc_stride = round(stride)
        self.forecast_hours = float(hours)
        total = self.boundary.n_steps
        if episode_hours is None:
            self.n_episode = total
        else:
            length = non_negative("episode_hours", episode_hours) * SECONDS_PER_HOUR
            self.n_episode = round(length / dt)
            if self.n_episode < 1:
                raise ConfigError(f"episode_hours = {episode_hours!r} is shorter than a step")
            if self.n_episode > total:
                raise ConfigError(
                    f"episode_hours = {episode_hours:g} h is longer than the weather period "
                    f"({total * dt / SECONDS_PER_HOUR:g} h)"
                )
        self.episode_hours = self.n_episode * dt / SECONDS_PER_HOUR
        # Random starts on the control-step grid from the period's start.
        self.n_starts = (total - self.n_episode) // self.n_plant + 1
        both = len(self.modes) == 2
        self.action_kind = (
            batched.ACTION_SIGNED
            if both
            else (batched.ACTION_HEAT if self.modes == ("heat",) else batched.ACTION_COOL)
        )
        self.action_low = -1.0 if both else 0.0
        size = 4 + self.n_forecast + (1 if both else 0)
        low_obs = np.full(size, TEMP_LOW)
        high_obs = np.full(size, TEMP_HIGH)
        low_obs[2:4], high_obs[2:4] = -1.0, 1.0
        if both:  # the unit's mode: 1 heating, 0 cooling
            low_obs[-1], high_obs[-1] = 0.0, 1.0
        self.obs_low, self.obs_high = low_obs, high_obs
        self.initial_mode = "heat" if self.modes == ("heat",) else "cool"
        self._unit = batched.unit_row(self.heat_pump)

    def unit_arrays(self, hp: HeatPumpParams | None, house: int) -> tuple[np.ndarray, np.ndarray]:
        """The kernel's parameters and the unit's constants of a plant (base unit if None)."""
        if hp is None:
            return self.boundary.params[house], self._unit
        h, network, ad, bd = self.networks[house]
        par = packing.loop_parameters(hp, h, network, self.dt, ad, bd)
        return par, batched.unit_row(hp)


@dataclass
class BatchState:
    """A batch's state: its plants, episodes and generators (``get_state`` / ``set_state``)."""

    arrays: dict[str, np.ndarray]
    """Copies of the batch's arrays (plant states, steps, parameters, bands, ...)."""
    rngs: list[Any]
    """Each plant's generator state (``bit_generator.state``), None for one not seeded."""
    extra: dict[str, Any]
    """What the environment adds (its autoreset flags)."""


class Batch:
    """
    ``n`` plants of one :class:`Settings`, their episodes, observations and step outputs.

    Parameters
    ----------
    settings : Settings
    n : int
        Plants. [-]
    """

    _ARRAYS = ("state", "k", "k_start", "k_end", "par", "unit", "house", "band", "weights",
               "rmse", "keys", "obs", "reward", "info")  # fmt: skip

    def __init__(self, settings: Settings, n: int):
        s = settings
        self.settings = s
        self.n = n
        self.state = np.zeros((n, kernel.N_STATE))
        self.k = np.zeros(n, dtype=np.int64)
        self.k_start = np.zeros(n, dtype=np.int64)
        self.k_end = np.zeros(n, dtype=np.int64)
        self.par = np.tile(s.boundary.params[0], (n, 1))
        self.unit = np.tile(s._unit, (n, 1))
        self.house = np.zeros(n, dtype=np.int64)
        self.band = np.tile([s.band.lower, s.band.upper], (n, 1)).astype(float)
        self.weights = np.tile([s.price, s.comfort_weight], (n, 1)).astype(float)
        self.rmse = np.zeros(n)
        self.keys = np.zeros(n, dtype=np.uint64)
        self.obs = np.zeros((n, s.obs_low.size))
        self.reward = np.zeros(n)
        self.info = np.zeros((n, batched.N_INFO))
        self.active = np.ones(n, dtype=np.bool_)
        self._log = np.zeros((len(packing.LOG_NAMES), s.n_plant))
        b = s.boundary
        self._tail = (b.forced, *b.weather, *b.maps, b.truth, self._log)

    def reset_one(self, i: int, rng: np.random.Generator, options: dict | None = None) -> None:
        """Start plant ``i``'s episode: draws from ``rng`` (see :mod:`.randomization`)."""
        s, r = self.settings, self.settings.randomization
        options = dict(options or {})
        temp = options.pop("temp_in", None)
        start = options.pop("start", None)
        if options:
            raise ConfigError(f"unknown reset option(s) {', '.join(map(repr, options))}")
        if start is not None:
            seconds = non_negative("options['start']", start)
            k0 = round(seconds / s.dt)
            if k0 + s.n_episode > s.boundary.n_steps:
                raise ConfigError(
                    f"options['start'] = {start!r} s leaves less than the episode "
                    f"({s.episode_hours:g} h) in the weather period"
                )
        elif s.start == "random" and s.n_starts > 1:
            k0 = int(rng.integers(s.n_starts)) * s.n_plant
        else:
            k0 = 0
        drawn = draw(rng, r.temp_in)
        if temp is None:
            temp = drawn
        elif not is_number(temp):
            raise ConfigError(f"options['temp_in'] = {temp!r} must be a finite number")
        shift = draw(rng, r.band_shift)
        self.rmse[i] = draw(rng, r.forecast_rmse)
        self.keys[i] = np.uint64(rng.integers(0, 2**63))
        house = int(rng.integers(r.houses)) if r.houses > 1 else 0
        hp = r.draw_unit(rng, s.heat_pump)
        self.house[i] = house
        self.par[i], self.unit[i] = s.unit_arrays(hp, house)
        self.band[i] = (s.band.lower + shift, s.band.upper + shift)
        init = PlantState(temp_in=float(temp), temp_mass=float(temp), mode=s.initial_mode)
        b = s.boundary
        self.state[i] = batched.initial_state(init, hp or s.heat_pump, k0, s.dt, b.weather[1][k0])
        self.k[i] = self.k_start[i] = k0
        self.k_end[i] = k0 + s.n_episode
        self.reward[i] = 0.0
        self.info[i] = 0.0

    def observe(self, index: np.ndarray) -> None:
        """Write the observations of plants ``index`` (after their reset)."""
        s, b = self.settings, self.settings.boundary
        batched.observe_batch(
            np.asarray(index, dtype=np.int64), s.dt, self.state, self.k, self.rmse, self.keys,
            s.n_forecast, s.fc_stride, s.forecast_step, b.tod_start, s.obs_low, s.obs_high,
            self.obs, b.weather[0], b.truth,
        )  # fmt: skip

    def actions(self, action) -> np.ndarray:
        """The commands in a batch of actions: finite, clipped to the action space."""
        try:
            values = np.asarray(action, dtype=float)
        except (TypeError, ValueError):
            raise CommandError(f"action {action!r} is not a number") from None
        if values.size != self.n:
            raise CommandError(
                f"action must hold one command per environment ({self.n}), got {values.size}"
            )
        values = values.reshape(self.n)
        if not np.all(np.isfinite(values)):
            raise CommandError(f"action {values[~np.isfinite(values)][0]} is not a finite command")
        return np.clip(values, self.settings.action_low, 1.0)

    def step(self, commands: np.ndarray) -> None:
        """Advance the active plants one control step with ``commands`` (checked)."""
        s = self.settings
        batched.step_batch(
            self.active, commands, s.action_kind, s.n_plant, s.dt, self.state, self.k, self.k_end,
            self.par, self.unit, self.house, self.band, self.weights, self.rmse, self.keys,
            s.n_forecast, s.fc_stride, s.forecast_step, s.boundary.tod_start, s.obs_low,
            s.obs_high, self.obs, self.reward, self.info, *self._tail,
        )  # fmt: skip

    def plant_state(self, i: int) -> PlantState:
        """Plant ``i``'s state as a :class:`~hvaclab.plant.state.PlantState` (its clock)."""
        st = self.state[i]
        t = float(self.k[i]) * self.settings.dt
        return PlantState(
            temp_in=float(st[kernel.STATE_TA]),
            temp_mass=float(st[kernel.STATE_TM]),
            hum_ratio_in=float(st[kernel.STATE_W]),
            speed_rps=float(st[kernel.STATE_SPEED]),
            coil=tuple(float(v) for v in st[kernel.STATE_QS : kernel.STATE_QC + 1]),  # type: ignore[arg-type]
            off_time=t - float(st[kernel.STATE_LAST_STOP]),
            starts=int(st[kernel.STATE_STARTS]),
            command=float(self.info[i, batched.I_COMMAND]),
            mode="heat" if st[kernel.STATE_MODE] == 1.0 else "cool",
            frost_mass=float(st[kernel.STATE_FROST]),
            defrost=tuple(
                float(v) for v in st[kernel.STATE_DEFROST_LEFT : kernel.STATE_DEFROST_TIME + 1]
            ),  # type: ignore[arg-type]
            defrosts=int(st[kernel.STATE_DEFROSTS]),
            migrated=float(st[kernel.STATE_MIGRATED]),
            coil_water=float(st[kernel.STATE_WATER]),
        )

    def plant_observation(self, i: int) -> Observation:
        """
        What the plant's thermostat measures now (:meth:`Plant.observe`'s observation).

        For a controller run beside an agent; ``time`` from the episode's start. The power is
        the last plant step's (the last control step's of this batch: read it after a step).
        """
        s, st = self.settings, self.state[i]
        k = int(self.k[i])
        temp_out = s.boundary.weather[0]
        if k == self.k_start[i]:
            power = float(self.unit[i, batched.U_CONTROLS])
        else:
            if self.n != 1:  # the log holds the last plant's control step only
                raise ConfigError("a plant's observation is offered by a batch of one")
            power = batched.step_power(self._log, self._last_column(i), temp_out[k - 1],
                                       self.unit[i])  # fmt: skip
        speed = float(st[kernel.STATE_SPEED])
        return Observation(
            float(k - self.k_start[i]) * s.dt,
            float(st[kernel.STATE_TA]),
            float(st[kernel.STATE_W]),
            float(temp_out[min(k, s.boundary.n_steps - 1)]),
            float(power),
            float(speed_to_command(speed, s.heat_pump)),
            speed > 0.0,
            float(self.info[i, batched.I_COMMAND]),
            "heat" if st[kernel.STATE_MODE] == 1.0 else "cool",
            st[kernel.STATE_DEFROST_NEED] > 0.0,
        )

    def _last_column(self, i: int) -> int:
        """The log column of plant ``i``'s last step (its last control step may be short)."""
        s = self.settings
        done = int(self.k[i] - self.k_start[i])
        return (done - 1) % s.n_plant if done % s.n_plant else s.n_plant - 1

    def get_state(self, rngs: list, extra: dict | None = None) -> BatchState:
        """A copy of the batch's state and of its generators' states."""
        return BatchState(
            arrays={name: getattr(self, name).copy() for name in self._ARRAYS},
            rngs=[None if g is None else copy.deepcopy(g.bit_generator.state) for g in rngs],
            extra=dict(extra or {}),
        )

    def set_state(self, saved: BatchState, rngs: list) -> None:
        """Restore :meth:`get_state`'s copy (in place; ``rngs`` get their saved states)."""
        if not isinstance(saved, BatchState):
            raise ConfigError(f"set_state needs a state from get_state(), got {type(saved)}")
        for name in self._ARRAYS:
            value = saved.arrays[name]
            if value.shape != getattr(self, name).shape:
                raise ConfigError(f"set_state: the state is of another environment ({name})")
            getattr(self, name)[...] = value
        for g, st in zip(rngs, saved.rngs, strict=True):
            if g is not None and st is not None:
                g.bit_generator.state = copy.deepcopy(st)
