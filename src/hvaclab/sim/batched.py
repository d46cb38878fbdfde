"""
Many plants advanced one control step in one compiled call: the learning environments' step.

Each plant holds its command over the control step and advances through the kernel's per-plant
time loop (:func:`hvaclab.plant.kernel._run_steps`, the plant's own arithmetic), then the
step's reward terms and the next observation are computed in the same compiled loop:

- the electrical power of each plant step as :meth:`~hvaclab.plant.plant.Plant.trace` computes
  it (compressor, fans with the indoor fan's delay and the defrost's still outdoor fan, standby,
  crankcase heater), the energy its exact sum and the discomfort the trapezoid integral of the
  distance outside the band, as :func:`hvaclab.bench.kpis.step_kpis` (tests compare them);
- the observation: indoor and outdoor temperature, the time of day, the outdoor temperature
  forecast read from the weather sampled once on the plant-step grid (what
  :meth:`~hvaclab.weather.Weather.sample` returns at those times), plus an optional AR(1)
  error (:class:`~hvaclab.sim.forecast.NoisyForecast`'s model) whose normal draws come from a
  counter-based generator keyed by the episode, so that a run is reproducible from its seed
  and the i-th plant of a batch equals one plant alone.

The kernel indexes its boundary and its log by step; every plant is advanced from index 0 on
views of its boundary from its own step on, with a log of one control step, its last stop time
shifted onto that clock and back (times are whole multiples of the plant step, so the shift is
exact).

One Gymnasium environment is a batch of one (:mod:`hvaclab.interfaces.gym`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hvaclab._compat import njit
from hvaclab.errors import ConfigError
from hvaclab.plant import kernel
from hvaclab.plant.heat_pump import _OFF_FRACTION_OF_MIN, HeatPumpParams, _speed_per_command
from hvaclab.plant.plant import Plant, mode_code
from hvaclab.plant.state import PlantState
from hvaclab.units import JOULES_PER_KWH, SECONDS_PER_DAY, SECONDS_PER_HOUR
from hvaclab.weather.forecast import ERROR_CORRELATION_TIME

__all__ = ["N_UNIT", "Boundary", "initial_state", "step_batch", "unit_row"]

# Layout of a plant's unit constants outside the kernel's parameters (one row of ``unit``).
(
    U_CMIN,
    U_OFF,
    U_SPEED_MIN,
    U_SPEED_PER_COMMAND,
    U_SPEED_MAX,
    U_FLOW_MIN,
    U_FAN_IN,
    U_FAN_OUT,
    U_CONTROLS,
    U_CRANKCASE,
    U_CRANKCASE_ON,
) = range(11)
N_UNIT = 11

# Columns of the per-plant step outputs (``info``): energy [kWh], discomfort [K h], mean
# electrical power [W], the command applied [-].
I_ENERGY, I_DISCOMFORT, I_POWER, I_COMMAND = range(4)
N_INFO = 4

# Action conventions: one signed command heats (< 0) or cools (> 0), else the command in the
# unit's one mode.
ACTION_COOL, ACTION_HEAT, ACTION_SIGNED = 0, 1, 2


def unit_row(hp: HeatPumpParams) -> np.ndarray:
    """The unit's command conversion and electrical constants (``U_*`` layout)."""
    row = np.empty(N_UNIT)
    row[U_CMIN] = hp.command_min
    row[U_OFF] = _OFF_FRACTION_OF_MIN * hp.command_min  # as command_to_speed's threshold
    row[U_SPEED_MIN] = hp.speed_min
    row[U_SPEED_PER_COMMAND] = _speed_per_command(hp)
    row[U_SPEED_MAX] = hp.speed_max
    row[U_FLOW_MIN] = hp.airflow_min_fraction
    row[U_FAN_IN] = hp.power_fan_in
    row[U_FAN_OUT] = hp.power_fan_out
    row[U_CONTROLS] = hp.power_controls
    row[U_CRANKCASE] = hp.power_crankcase
    row[U_CRANKCASE_ON] = hp.temp_crankcase_on
    return row


def initial_state(
    init: PlantState, hp: HeatPumpParams, k0: int, dt: float, hum_out: float
) -> np.ndarray:
    """
    The kernel's state vector of a plant started in ``init`` at step ``k0``.

    As :meth:`Plant.reset <hvaclab.plant.plant.Plant.reset>` then its packed state, on a clock
    whose step ``k0`` is the start.

    Parameters
    ----------
    init : PlantState
        The initial state.
    hp : HeatPumpParams
        The unit (the migrated charge after a time off, the mode it accepts).
    k0 : int
        Start step on the boundary's clock. [-]
    dt : float
        Plant step. [s]
    hum_out : float
        Outdoor humidity ratio of the first step, the indoor one unless ``init`` gives it.
        [kg/kg]
    """
    hum = init.hum_ratio_in if init.hum_ratio_in is not None else hum_out
    speed = float(init.speed_rps)
    if init.migrated is not None:
        migrated = float(init.migrated)
    elif speed > 0.0:
        migrated = 0.0
    else:
        migrated = -hp.migration_loss * math.expm1(-init.off_time / hp.tau_migration)
    return np.array(
        [
            float(init.temp_in),
            float(init.temp_mass),
            float(hum),
            speed,
            *(float(v) for v in init.coil),
            k0 * dt - float(init.off_time),
            float(init.starts),
            mode_code(init.mode, hp),
            float(init.frost_mass),
            *(float(v) for v in init.defrost),
            float(init.defrosts),
            migrated,
            float(init.coil_water),
        ]
    )


@dataclass
class Boundary:
    """
    What the plants of a batch share: one weather period, its houses, one unit's maps.

    Built from one plant per house (:meth:`from_plant`, :meth:`add_house`); the plants of a
    batch differ in their house (an index into ``forced``), their unit's constants outside the
    maps and their state.
    """

    dt: float
    """Plant step. [s]"""
    n_steps: int
    """Plant steps of the weather period. [-]"""
    forced: np.ndarray
    """Per house, the house update's part the unit does not change: ``(houses, 2, n_steps)``."""
    weather: tuple[np.ndarray, np.ndarray, np.ndarray]
    """Outdoor temperature [°C], humidity ratio [kg/kg] and relative humidity [-] at each step's
    midpoint."""
    maps: tuple[Any, ...]
    """The kernel's map inputs: the cooling grid and table, the heating grid and its two
    tables."""
    truth: np.ndarray
    """Outdoor temperature at each step's start, ``min(k dt, duration)``, ``k = 0..n_steps``,
    and at the period's end (the forecast's truth). [°C]"""
    tod_start: float
    """Local time of day at the period's start. [s]"""
    params: list[np.ndarray]
    """Per house, the kernel's parameter vector with the plants' unit (the base unit)."""

    @classmethod
    def from_plant(cls, plant: Plant, *, heating: bool) -> Boundary:
        """
        The boundary of a plant's weather period, its house the first of the batch.

        Parameters
        ----------
        plant : Plant
            The weather, the step, the unit and a house (:meth:`add_house` adds others).
        heating : bool
            Build the heating maps (a batch whose plants may heat).
        """
        if heating:
            plant._ensure_heating()
        inputs = plant._kernel_inputs  # (par, forced_a, forced_m, out, hum, rel, *maps)
        weather = plant.weather
        n = plant.n_steps
        times = np.minimum(np.arange(n + 1) * plant.dt, weather.duration)
        truth = np.append(
            weather.sample(times)["temp_out"],
            weather.sample(np.array([weather.duration]))["temp_out"],
        )
        start = weather.start
        return cls(
            dt=plant.dt,
            n_steps=n,
            forced=np.ascontiguousarray(np.stack(inputs[1:3])[None], dtype=float),
            weather=(inputs[3], inputs[4], inputs[5]),
            maps=tuple(inputs[6:]),
            truth=np.ascontiguousarray(truth, dtype=float),
            tod_start=start.hour * SECONDS_PER_HOUR + start.minute * 60.0 + start.second,
            params=[np.array(inputs[0])],
        )

    def add_house(self, plant: Plant) -> None:
        """Another house under the same weather, step and unit (its plant)."""
        if plant.n_steps != self.n_steps or plant.dt != self.dt:
            raise ConfigError("a batch's houses share one weather period and plant step")
        forced = np.stack(plant._kernel_inputs[1:3])[None]
        self.forced = np.ascontiguousarray(np.concatenate([self.forced, forced]), dtype=float)
        self.params.append(np.array(plant._kernel_inputs[0]))


@njit(cache=True, nogil=True)
def _mix(x):  # pragma: no cover - compiled
    """SplitMix64's finaliser: a well-mixed 64-bit hash of ``x``."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


@njit(cache=True, nogil=True)
def _normal(key, k, j):  # pragma: no cover - compiled
    """A standard normal draw for (episode key, step, lead): Box-Muller on two hashes."""
    golden = np.uint64(0x9E3779B97F4A7C15)
    a = _mix(key + np.uint64(k) * golden + np.uint64(j))
    b = _mix(a + golden)
    u1 = (float(a >> np.uint64(11)) + 1.0) * (1.0 / 9007199254740992.0)  # (0, 1]
    u2 = float(b >> np.uint64(11)) * (1.0 / 9007199254740992.0)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True, nogil=True)
def _step_power(log, j, temp_out, unit):  # pragma: no cover - compiled
    """Electrical power averaged over logged step ``j``, as :meth:`Plant.trace` computes it."""
    speed = log[1, j]
    fan_in_log = log[17, j]
    if speed > 0.0:
        smin = unit[U_SPEED_MIN]
        x = min(max((max(speed, smin) - smin) / (unit[U_SPEED_MAX] - smin), 0.0), 1.0)
        frac = unit[U_FLOW_MIN] + (1.0 - unit[U_FLOW_MIN]) * x
        out = frac * log[10, j]
        fans = unit[U_FAN_IN] * frac**3.0 + unit[U_FAN_OUT] * out**3.0
    else:
        fans = fan_in_log  # the indoor fan's delay after a stop
    if log[13, j] == 1.0:  # a defrost: the outdoor fan stands still
        fans = fan_in_log
    crankcase = unit[U_CRANKCASE] if speed <= 0.0 and temp_out < unit[U_CRANKCASE_ON] else 0.0
    return log[9, j] + fans + unit[U_CONTROLS] + crankcase


@njit(cache=True, nogil=True)
def _step_batch(
    active, actions, action_kind, n_plant, dt, state, k, k_end, par, unit, house, band, weights,
    rmse, keys, n_fc, fc_stride, fc_step, tod_start, obs_low, obs_high, obs, reward, info,
    forced, temp_out, hum_out, rel_hum_out, lower, step, shape, table, heat_lower, heat_step,
    heat_shape, heat_table, frosted_table, truth, log,
):  # fmt: skip  # pragma: no cover - compiled; tested against the plant and step_kpis
    """Advance every plant one control step; write its observation, reward and step outputs."""
    held_u = np.empty(1)
    held_target = np.empty(1)
    held_mode = np.empty(1)
    phi = math.exp(-fc_step / ERROR_CORRELATION_TIME)
    innovation = math.sqrt(1.0 - phi * phi)
    values = np.empty(obs.shape[1])
    for i in range(actions.shape[0]):
        if not active[i]:
            continue
        st = state[i]
        un = unit[i]
        u = actions[i]
        mode = st[kernel.STATE_MODE]
        if action_kind == ACTION_HEAT:
            mode = 1.0
        elif action_kind == ACTION_SIGNED:
            if u < 0.0:
                mode = 1.0
            elif u > 0.0:
                mode = 0.0
            u = abs(u)
        target = 0.0
        if u >= un[U_OFF]:
            target = un[U_SPEED_MIN] + un[U_SPEED_PER_COMMAND] * max(u - un[U_CMIN], 0.0)
        held_u[0] = u
        held_target[0] = target
        held_mode[0] = mode
        k0 = k[i]
        n = min(n_plant, k_end[i] - k0)
        shift = k0 * dt
        st[kernel.STATE_LAST_STOP] -= shift
        h = house[i]
        kernel._run_steps(
            0, n, held_u, held_target, held_mode, st, par[i], forced[h, 0, k0:], forced[h, 1, k0:],
            temp_out[k0:], hum_out[k0:], rel_hum_out[k0:], lower, step, shape, table, heat_lower,
            heat_step, heat_shape, heat_table, frosted_table, log,
        )  # fmt: skip
        st[kernel.STATE_LAST_STOP] += shift
        k1 = k0 + n
        k[i] = k1
        # The reward's terms: exact energy, trapezoid discomfort (step_kpis' definitions).
        lo, hi = band[i, 0], band[i, 1]
        total = 0.0
        hot = 0.0
        cold = 0.0
        prev_hot = max(log[2, 0] - hi, 0.0)
        prev_cold = max(lo - log[2, 0], 0.0)
        for j in range(n):
            total += _step_power(log, j, temp_out[k0 + j], un)
            temp = log[2, j + 1] if j + 1 < n else st[kernel.STATE_TA]
            now_hot = max(temp - hi, 0.0)
            now_cold = max(lo - temp, 0.0)
            hot += dt * (now_hot + prev_hot) / 2.0
            cold += dt * (now_cold + prev_cold) / 2.0
            prev_hot, prev_cold = now_hot, now_cold
        energy = total * dt / JOULES_PER_KWH
        discomfort = hot / SECONDS_PER_HOUR + cold / SECONDS_PER_HOUR
        reward[i] = -(weights[i, 0] * energy + weights[i, 1] * discomfort)
        info[i, I_ENERGY] = energy
        info[i, I_DISCOMFORT] = discomfort
        info[i, I_POWER] = total / n if n > 0 else 0.0
        info[i, I_COMMAND] = u
        _observe(st, k1, dt, rmse[i], keys[i], n_fc, fc_stride, phi, innovation, tod_start,
                 obs_low, obs_high, obs[i], temp_out, truth, values)  # fmt: skip


@njit(cache=True, nogil=True)
def _observe(
    st, k1, dt, sigma, key, n_fc, fc_stride, phi, innovation, tod_start, obs_low, obs_high, out,
    temp_out, truth, values,
):  # fmt: skip  # pragma: no cover - compiled
    """One plant's observation at step ``k1`` into ``out`` (``values``: scratch)."""
    n_steps = temp_out.shape[0]
    n_truth = truth.shape[0] - 1  # the last value: the weather at the period's end
    values[0] = st[kernel.STATE_TA]
    values[1] = temp_out[min(k1, n_steps - 1)]
    phase = 2.0 * math.pi * ((tod_start + k1 * dt) % SECONDS_PER_DAY) / SECONDS_PER_DAY
    values[2] = math.sin(phase)
    values[3] = math.cos(phase)
    error = 0.0
    for j in range(n_fc):
        idx = k1 + (j + 1) * fc_stride
        value = truth[idx] if idx < n_truth else truth[n_truth]
        if sigma > 0.0:
            error = phi * error + sigma * innovation * _normal(key, k1, j)
            value += error
        values[4 + j] = value
    if out.shape[0] > 4 + n_fc:  # the unit's mode: 1 heating, 0 cooling
        values[4 + n_fc] = 1.0 if st[kernel.STATE_MODE] == 1.0 else 0.0
    for j in range(out.shape[0]):
        out[j] = min(max(values[j], obs_low[j]), obs_high[j])


@njit(cache=True, nogil=True)
def _observe_batch(
    index, dt, state, k, rmse, keys, n_fc, fc_stride, fc_step, tod_start, obs_low, obs_high, obs,
    temp_out, truth,
):  # fmt: skip  # pragma: no cover - compiled
    """The observations of the plants ``index`` (after a reset), as :func:`_step_batch`'s."""
    phi = math.exp(-fc_step / ERROR_CORRELATION_TIME)
    innovation = math.sqrt(1.0 - phi * phi)
    values = np.empty(obs.shape[1])
    for i in index:
        _observe(state[i], k[i], dt, rmse[i], keys[i], n_fc, fc_stride, phi, innovation,
                 tod_start, obs_low, obs_high, obs[i], temp_out, truth, values)  # fmt: skip


#: The compiled functions, typed for callers (numba's dispatchers carry no signature).
step_batch: Callable[..., None] = _step_batch
observe_batch: Callable[..., None] = _observe_batch
step_power: Callable[..., float] = _step_power
