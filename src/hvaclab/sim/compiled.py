"""
The closed loop of the classical controllers, compiled.

On-Off, the PI family, the gradient rule and the year-round changeover between two of them,
stepped with the plant in one numba loop.

:meth:`hvaclab.sim.closed_loop.ClosedLoop.run` uses it when the controller is one of those
(:func:`encode` recognises them; anything else, a home, an override or a forecast other than
the perfect one for the gradient rule runs the Python loop), so that a year of PI control costs
the plant's steps rather than Python's calls around them. The Python loop is the reference:
the compiled one follows its arithmetic operation by operation, and tests compare the two over
48 h and over heating and cooling periods (``tests/bench/test_compiled_loop.py``).

What the compiled loop records differs in one column: ``solve_time_us``, the time of each
controller call, is the loop's average per call (a compiled call is not timed by itself).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from hvaclab._compat import NUMBA_AVAILABLE, njit
from hvaclab.control.changeover import Changeover, ScheduleChangeover
from hvaclab.control.classical import PI, GradientShutdown, OnOff
from hvaclab.control.yearround import YearRound
from hvaclab.plant import kernel
from hvaclab.plant.heat_pump import _OFF_FRACTION_OF_MIN, _speed_per_command
from hvaclab.sim.forecast import PerfectForecast

__all__ = ["CompiledController", "encode", "run_compiled"]

# Layout of a mode controller's parameters (one row of ``par``).
_SETPOINT, _HYST, _SIGN, _KP, _TI, _TS, _CMIN, _VARIABLE, _OFFSET = range(9)
_LOWER, _UPPER, _GRADIENT, _DELTA, _G_LOWER, _G_UPPER, _KIND, _MODE = range(9, 17)
_N_PAR = 17
# Layout of its state (one row of ``state``): on, integrator, set-point now, command, shutdown.
_ON, _INTEGRAL, _SP, _U, _SHUTDOWN = range(5)
_N_STATE = 5
_ONOFF, _PI = 0.0, 1.0
# Changeover kinds.
_SINGLE, _TEMPERATURE, _SCHEDULE = 0, 1, 2
_MODE_CODE = {"cool": 0.0, "heat": 1.0}
_MODE_NAME = {0.0: "cool", 1.0: "heat"}


@dataclass
class CompiledController:
    """A classical controller as the compiled loop reads it (:func:`encode`)."""

    par: np.ndarray
    """One row of parameters per mode controller (cooling's row 0 and heating's row 1 in a
    year-round controller; one row otherwise)."""
    state: np.ndarray
    """Their states, updated in place."""
    changeover: int
    """0: one controller; 1: the indoor-temperature changeover; 2: a schedule."""
    change_par: np.ndarray
    """The changeover's middle, heating and cooling thresholds and minimum time; or the
    schedule's times and mode codes (two rows)."""
    change_state: np.ndarray
    """Mode code (-1: none yet), changes, time held, last time."""
    info: tuple[str, ...]
    """The controller's ``info()`` names, in order."""
    objects: tuple[Any, ...]
    """(year-round controller or None, the mode controllers in ``par``'s order)."""
    gradient: bool
    """Whether a gradient rule reads the forecast."""


def _mode_row(controller) -> tuple[np.ndarray, tuple[str, ...]] | None:
    """One mode controller's parameters and info names, or None if it is not compilable."""
    row = np.zeros(_N_PAR)
    names: tuple[str, ...]
    gradient = None
    if type(controller) is GradientShutdown:
        gradient, controller = controller, controller.inner
    if type(controller) is OnOff:
        row[_KIND] = _ONOFF
        names = ("setpoint", "on")
    elif type(controller) is PI:
        row[_KIND] = _PI
        row[_KP], row[_TI], row[_CMIN] = controller.kp, controller.ti, controller.command_min
        row[_VARIABLE] = 1.0 if controller.variable_setpoint else 0.0
        row[_OFFSET] = controller.offset
        names = ("setpoint", "on", "integral")
    else:
        return None
    row[_SETPOINT], row[_HYST] = controller.setpoint, controller.hysteresis
    row[_SIGN] = 1.0 if controller.action == "cool" else -1.0
    row[_TS] = controller.sample_time
    row[_LOWER], row[_UPPER] = controller.band.lower, controller.band.upper
    row[_MODE] = _MODE_CODE[controller.action]
    if gradient is not None:
        if gradient.action != controller.action:
            return None
        row[_GRADIENT], row[_DELTA] = 1.0, gradient.delta
        row[_G_LOWER], row[_G_UPPER] = gradient.band.lower, gradient.band.upper
        names = (*names, "shutdown")
    return row, names


def encode(controller) -> CompiledController | None:
    """
    The compiled loop's form of a controller, or None if it has none.

    On-Off, PI (fixed or variable set-point), either under the gradient rule, and a
    :class:`~hvaclab.control.yearround.YearRound` of those (one per mode, not tracking the
    waiting one) with an indoor-temperature or scheduled changeover.
    """
    if type(controller) is YearRound:
        if controller.track_inactive:
            return None
        modes = [m for m in ("cool", "heat") if m in controller.controllers]
        rows = [_mode_row(controller.controllers[m]) for m in modes]
        if any(r is None for r in rows) or len({r[1] for r in rows}) != 1:  # type: ignore[index]
            return None
        rule = controller.changeover
        if type(rule) is Changeover:
            kind = _TEMPERATURE
            change = np.array([[rule.middle, rule.heat_below, rule.cool_above, rule.min_time]])
        elif type(rule) is ScheduleChangeover:
            if any(m not in controller.controllers for _, m in rule.schedule):
                return None
            kind = _SCHEDULE
            change = np.array([[t for t, _ in rule.schedule],
                               [_MODE_CODE[m] for _, m in rule.schedule]])  # fmt: skip
        else:
            return None
        par = np.array([r[0] for r in rows])  # type: ignore[index]
        names = (*rows[0][1], "heating", "changeovers")  # type: ignore[index]
        objects: tuple[Any, ...] = (controller, *(controller.controllers[m] for m in modes))
    else:
        row = _mode_row(controller)
        if row is None:
            return None
        kind, change = _SINGLE, np.zeros((1, 4))
        par, names, objects = row[0][None, :], row[1], (None, controller)
    return CompiledController(
        par=np.ascontiguousarray(par, dtype=float),
        state=np.zeros((par.shape[0], _N_STATE)),
        changeover=kind,
        change_par=np.ascontiguousarray(change, dtype=float),
        change_state=np.array([-1.0, 0.0, 0.0, math.nan]),
        info=names,
        objects=objects,
        gradient=bool(np.any(par[:, _GRADIENT] == 1.0)),
    )


def usable(loop) -> CompiledController | None:
    """The compiled form of a loop's controller if the compiled loop can run it, else None."""
    plant, controller = loop.plant, loop.controller
    if not (loop.compiled and NUMBA_AVAILABLE and plant.fast):
        return None
    if loop.home is not None or controller is None:
        return None
    if abs(loop._period_steps * plant.dt - controller.sample_time) > 1e-9:
        return None  # the forecast's grid would not be the controller's
    code = encode(controller)
    if code is None:
        return None
    if code.gradient and type(loop.provider) is not PerfectForecast:
        return None
    return code


def _load_state(code: CompiledController) -> None:
    """The Python controllers' state (after their reset) into the compiled form."""
    year, *inner = code.objects
    for row, obj in enumerate(inner):
        base: Any = obj.inner if type(obj) is GradientShutdown else obj
        st = code.state[row]
        st[_ON] = 1.0 if base._on else 0.0
        if type(base) is PI:
            st[_INTEGRAL], st[_SP], st[_U] = base._integral, base._sp, base._u
        st[_SHUTDOWN] = 1.0 if type(obj) is GradientShutdown and obj._shutdown else 0.0
    if year is not None:
        rule = year.changeover
        mode = rule.mode
        code.change_state[0] = -1.0 if mode is None else _MODE_CODE[mode]
        code.change_state[1] = float(rule.changes)
        if type(rule) is Changeover:
            code.change_state[2], code.change_state[3] = rule._held, rule._last


def _store_state(code: CompiledController, last_mode: float, info: dict) -> None:
    """The compiled state back into the Python controllers (as if they had run)."""
    year, *inner = code.objects
    for row, obj in enumerate(inner):
        base: Any = obj.inner if type(obj) is GradientShutdown else obj
        st = code.state[row]
        base._on = bool(st[_ON] == 1.0)
        if type(base) is PI:
            base._integral, base._sp, base._u = float(st[_INTEGRAL]), float(st[_SP]), float(st[_U])
        if type(obj) is GradientShutdown:
            obj._shutdown = bool(st[_SHUTDOWN] == 1.0)
    if year is not None:
        rule = year.changeover
        mode = code.change_state[0]
        rule.mode = None if mode < 0 else _MODE_NAME[float(mode)]
        rule.changes = int(code.change_state[1])
        if type(rule) is Changeover:
            rule._held, rule._last = float(code.change_state[2]), float(code.change_state[3])
        year._mode = _MODE_NAME[last_mode] if last_mode >= 0 else None
        year._info = dict(info)


def run_compiled(loop, code: CompiledController, until: int | None = None) -> pd.DataFrame:
    """
    Run a closed loop to the end of its period (or to step ``until``) in the compiled loop.

    Parameters
    ----------
    loop : ClosedLoop
        Reset or advanced to a controller instant; its plant, controller and forecast.
    code : CompiledController
        From :func:`usable`.
    until : int, optional
        The plant step to stop at, a controller instant (default: the period's end); the
        controllers' state is theirs again at the end, so a further call goes on from there.

    Returns
    -------
    pandas.DataFrame
        The controller log of the calls made (``ClosedLoop``'s columns), indexed by time.
    """
    plant = loop.plant
    hp = plant.heat_pump
    if np.any(code.par[:, _MODE] == 1.0):
        plant._ensure_heating()  # the heating maps, as the first heating advance builds them
    _load_state(code)
    period = loop._period_steps
    k0 = plant.k
    end = plant.n_steps if until is None else min(int(until), plant.n_steps)
    calls = -(-(end - k0) // period)
    horizon = max(1, int(loop.controller.horizon))
    if code.gradient:
        forecast = np.ascontiguousarray(
            loop.provider._grid(loop.controller.sample_time, horizon)[0], dtype=float
        )
        f0 = round(k0 * plant.dt / loop.controller.sample_time)
    else:
        forecast, f0 = np.zeros(2), 0
    unit = np.array([hp.command_min, _OFF_FRACTION_OF_MIN * hp.command_min, hp.speed_min,
                     _speed_per_command(hp)])  # fmt: skip
    state = np.array(plant._pack_state())
    commands = np.zeros(calls)
    info = np.zeros((calls, len(code.info)))
    modes = np.zeros(calls)
    year = code.objects[0]
    last0 = _MODE_CODE[year._mode] if year is not None and year._mode is not None else -1.0
    started = _time.perf_counter()
    k = run_classical(
        k0, period, calls, plant.dt, end, last0, unit, code.par, code.state,
        code.changeover, code.change_par, code.change_state, forecast, f0, int(code.gradient),
        commands, info, modes, state, *plant._kernel_inputs, plant._log_array,
    )  # fmt: skip
    elapsed = _time.perf_counter() - started
    plant._unpack_state(state, k)
    last_mode = float(modes[-1]) if calls else -1.0
    row = dict(zip(code.info, info[-1].tolist(), strict=True)) if calls else {}
    _store_state(code, last_mode, row)
    loop._u_controller = float(commands[-1]) if calls else loop._u_controller
    loop._mode = _MODE_NAME[last_mode] if calls else loop._mode
    loop.observation = plant.observe()
    times = (k0 + period * np.arange(calls)) * plant.dt
    log = pd.DataFrame(
        {"command": commands, "solve_time_us": np.full(calls, 1e6 * elapsed / max(calls, 1))},
        index=pd.Index(times, name="time", dtype=float),
    )
    for j, name in enumerate(code.info):
        log[name] = info[:, j]
    return log


@njit(cache=True, nogil=True)
def _step_mode(row, par, st, temp_in, temp_out, fc0, fc1):  # pragma: no cover - compiled
    """One mode controller's command (On-Off or PI, then the gradient rule)."""
    p = par[row]
    s = st[row]
    sign = p[_SIGN]
    if p[_KIND] == _ONOFF:
        error = temp_in - p[_SETPOINT]
        if sign < 0.0:
            error = -error
        if error > p[_HYST]:
            s[_ON] = 1.0
        elif error < -p[_HYST]:
            s[_ON] = 0.0
        u = 1.0 if s[_ON] == 1.0 else 0.0
    else:
        if p[_VARIABLE] == 1.0:
            target = temp_out - sign * p[_OFFSET]
            sp = min(max(target, p[_LOWER]), p[_UPPER])
        else:
            sp = p[_SETPOINT]
        s[_SP] = sp
        error = sign * (temp_in - sp)
        kp, cmin = p[_KP], p[_CMIN]
        if s[_ON] == 1.0 and error < -p[_HYST]:
            s[_ON] = 0.0
        elif s[_ON] != 1.0 and error > p[_HYST]:
            s[_ON] = 1.0
            s[_INTEGRAL] = cmin - kp * error
        if s[_ON] != 1.0:
            s[_U] = 0.0
            u = 0.0
        else:
            u = kp * error + s[_INTEGRAL]
            saturated_high = u >= 1.0 and error > 0.0
            saturated_low = u <= cmin and error < 0.0
            if not (saturated_high or saturated_low):
                s[_INTEGRAL] += kp * p[_TS] / p[_TI] * error
            u = kp * error + s[_INTEGRAL]
            u = min(max(u, cmin), 1.0)
            if not math.isfinite(u):
                u = cmin
            s[_U] = u
    if p[_GRADIENT] == 1.0:
        if sign > 0.0:
            shutdown = fc1 - fc0 < 0.0 and fc0 - p[_G_UPPER] <= p[_DELTA]
        else:
            shutdown = fc1 - fc0 > 0.0 and p[_G_LOWER] - fc0 <= p[_DELTA]
        s[_SHUTDOWN] = 1.0 if shutdown else 0.0
        if shutdown:
            u = 0.0
    return u


@njit(cache=True, nogil=True)
def _reset_mode(row, par, st):  # pragma: no cover - compiled
    """A mode controller's reset (as its Python ``reset``)."""
    s = st[row]
    s[_ON] = 0.0
    s[_INTEGRAL] = 0.0
    s[_SP] = par[row][_SETPOINT]
    s[_U] = 0.0
    s[_SHUTDOWN] = 0.0


@njit(cache=True, nogil=True)
def _changeover(kind, cp, cs, t, temp_in):  # pragma: no cover - compiled
    """The mode code for the next period (Changeover.update / ScheduleChangeover.update)."""
    if kind == _TEMPERATURE:
        middle, heat_below, cool_above, min_time = cp[0, 0], cp[0, 1], cp[0, 2], cp[0, 3]
        if t > cs[3]:
            cs[2] += t - cs[3]
        cs[3] = t
        if cs[0] < 0.0:
            cs[0] = 1.0 if temp_in < middle else 0.0
            cs[2] = 0.0
            return cs[0]
        if cs[2] < min_time - 1e-9:
            return cs[0]
        wanted = cs[0]
        if temp_in < heat_below:
            wanted = 1.0
        elif temp_in > cool_above:
            wanted = 0.0
        if wanted != cs[0]:
            cs[0] = wanted
            cs[2] = 0.0
            cs[1] += 1.0
        return cs[0]
    mode = cp[1, 0]
    for j in range(cp.shape[1]):
        if cp[0, j] <= t + 1e-9:
            mode = cp[1, j]
    if cs[0] >= 0.0 and mode != cs[0]:
        cs[1] += 1.0
    cs[0] = mode
    return mode


@njit(cache=True, nogil=True)
def _run_classical(
    k0, period, calls, dt, n_steps, last0, unit, par, st, kind, cp, cs, forecast, f0, gradient,
    commands, info, modes, state,
    kpar, forced_a, forced_m, temp_out, hum_out, rel_hum_out, lower, step, shape, table,
    heat_lower, heat_step, heat_shape, heat_table, frosted_table, log,
):  # fmt: skip  # pragma: no cover - compiled; tested against the Python loop
    """The closed loop: ``calls`` controller periods from step ``k0``; returns the last step."""
    held_u = np.empty(1)
    held_target = np.empty(1)
    held_mode = np.empty(1)
    k = k0
    last = last0
    n_last = temp_out.size - 1
    for i in range(calls):
        t = k * dt
        temp_in = state[0]
        t_out = temp_out[min(k, n_steps - 1, n_last)]
        fc0 = 0.0
        fc1 = 0.0
        if gradient == 1:
            fc0 = forecast[f0 + i]
            fc1 = forecast[f0 + i + 1]
        if kind == _SINGLE:
            row = 0
            mode = par[0][_MODE]
        else:
            mode = _changeover(kind, cp, cs, t, temp_in)
            row = 0
            for r in range(par.shape[0]):
                if par[r][_MODE] == mode:
                    row = r
            if mode != last and last >= 0.0:
                _reset_mode(row, par, st)
        u = _step_mode(row, par, st, temp_in, t_out, fc0, fc1)
        s = st[row]
        info[i, 0] = s[_SP] if par[row][_KIND] == _PI else par[row][_SETPOINT]
        info[i, 1] = s[_ON]
        j = 2
        if par[row][_KIND] == _PI:
            info[i, 2] = s[_INTEGRAL]
            j = 3
        if par[row][_GRADIENT] == 1.0:
            info[i, j] = s[_SHUTDOWN]
            j += 1
        if kind != _SINGLE:
            info[i, j] = 1.0 if mode == 1.0 else 0.0
            info[i, j + 1] = cs[1]
        commands[i] = u
        modes[i] = mode
        last = mode
        if u < unit[1]:
            target = 0.0
        else:
            target = unit[2] + unit[3] * max(u - unit[0], 0.0)
        held_u[0] = u
        held_target[0] = target
        held_mode[0] = mode
        n = min(period, n_steps - k)
        k = kernel._run_steps(
            k, n, held_u, held_target, held_mode, state, kpar, forced_a, forced_m, temp_out,
            hum_out, rel_hum_out, lower, step, shape, table, heat_lower, heat_step, heat_shape,
            heat_table, frosted_table, log,
        )  # fmt: skip
    return k


#: The compiled loop (a typed alias of the numba dispatcher).
run_classical: Callable[..., int] = _run_classical
