r"""
``mpc-economic`` over a year: one MPC that chooses heating, cooling or off.

:class:`~hvaclab.control.economic.EconomicMPC` decides when a cooling unit runs; this one
decides, each period, whether a reversible unit heats, cools or stays off. Its temperature
model has both modes' inputs, each a command and a running flag,
:math:`(u_c, \delta_c, u_h, \delta_h)`, identified on the plant's cooling and heating seasons
together (:func:`hvaclab.design.year_models.economic_year_models`: one house, two actuators),
and each mode has its own convex power model. Over the move blocks :math:`j` the plan is

.. math::

    \min \sum_i \Delta t \big(\hat P_c(u_{c}, \delta_{c}, T_{out,i})
        + \hat P_h(u_{h}, \delta_{h}, T_{out,i})\big)
      + \sum_j L_j \Delta t (\rho_1 s_j + \rho_2 s_j^2)
      + w_\Delta \sum_j \big((u_{c,j} - u_{c,j-1})^2 + (u_{h,j} - u_{h,j-1})^2\big)

subject to :math:`u_{min}\delta \le u \le \delta` for each mode and
:math:`\delta_{c,j} + \delta_{h,j} \le 1`: the unit never heats and cools in one block (one
four-way valve). The band is the year's (heating band's lower limit to the cooling band's
upper), soft as in the cooling MPC. The leading :attr:`EconomicSettings.binary_blocks` blocks
carry binary flags (DAQP's branch and bound), the rest are relaxed.

Each period a mode the free response (every command 0) does not call for is left out of the
plan (its commands held at 0): heating unless the free response falls below the band's lower
limit within the horizon, cooling unless it rises above its upper limit. Where each mode's
step response is positive (heating warms, cooling cools, as identified), a plan that heats
without a cold violation to prevent costs energy for nothing, so this leaves the optimum
unchanged; it halves the binaries in winter and summer (the branch and bound's cost) and skips
the solve where the house needs neither (:attr:`YearEconomicMPC.screen` False: always both).

The first block decides the period: heating if its heating flag is 1, cooling if its cooling
flag is, else off, in which case the unit stays in its mode with a command of 0 (a defrost
under way completes; :meth:`YearEconomicMPC.mode` keeps the last mode). The Kalman filter is fed
the inputs really applied: the observed command in the observed mode's columns.

:meth:`YearEconomicMPC.step` solves with a DAQP workspace set up once (``fast=True``, the
default) or with ``daqp.solve`` on the same arrays (``fast=False``); both give the same plan.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, fields

import daqp
import numpy as np

from hvaclab.control.base import Controller
from hvaclab.control.economic import EconomicSettings, PowerModel
from hvaclab.control.estimator import OutputDisturbanceKalman
from hvaclab.control.mpc import DaqpWorkspace, check_stable, with_command_min
from hvaclab.errors import ConfigError, ModelFileError
from hvaclab.model.statespace import StateSpaceModel
from hvaclab.units import SECONDS_PER_HOUR

__all__ = ["YEAR_INPUTS", "YearEconomicMPC", "YearEconomicModels", "make_economic_year"]

_INF = 1e30
#: DAQP constraint flag for a binary constraint.
_BINARY = 16
#: The temperature model's manipulated inputs, in order.
YEAR_INPUTS = ("speed_cool", "on_cool", "speed_heat", "on_heat")
_clock = _time.perf_counter


@dataclass(frozen=True)
class YearEconomicModels:
    """What the year's ``mpc-economic`` is built from (:mod:`hvaclab.design.year_models`)."""

    model: StateSpaceModel
    """Temperature model: inputs :data:`YEAR_INPUTS`, disturbance outdoor temperature,
    ``temp_in`` among its outputs; its ``input_min`` holds the unit's smallest command."""
    power_cool: PowerModel
    """Electrical power while cooling (convex)."""
    power_heat: PowerModel
    """Electrical power while heating (convex; defrosts included on average)."""
    fit_test_pct: float = float("nan")
    """Simulation FIT of the temperature model on the held-out experiments. [%]"""


class YearEconomicMPC(DaqpWorkspace, Controller):
    """
    Energy-minimising MPC that heats, cools or stays off (see the module notes).

    Parameters
    ----------
    models : YearEconomicModels
        The temperature model and the two power models.
    settings : EconomicSettings, optional
        As the cooling MPC's; ``band`` is the year's band.
    fast : bool, default True
        Solve with a DAQP workspace set up once; False: ``daqp.solve`` each period.
    screen : bool, default True
        Leave out of each plan a mode the free response does not call for (module notes).
    """

    id = "mpc-economic"

    def __init__(
        self, models: YearEconomicModels, settings: EconomicSettings | None = None, *,
        fast: bool = True, screen: bool = True,
    ):  # fmt: skip
        if not isinstance(models, YearEconomicModels):
            raise ConfigError("the year's mpc-economic needs YearEconomicModels")
        settings = settings or EconomicSettings()
        _check_model(models.model, settings)
        self.settings = with_command_min(settings, "command_min", models.model, "mpc-economic")
        for power in (models.power_cool, models.power_heat):
            if power.p2 < 0:
                raise ConfigError("the power models must be convex (p2 >= 0)")
        self.models = models
        self.sample_time = self.settings.sample_time
        self.horizon = self.settings.horizon
        self.fast = bool(fast)
        self.screen = bool(screen)
        self._build()
        if self.fast:
            self._setup_solver()
        self.reset()

    def _build(self) -> None:
        s, m = self.settings, self.models.model
        p, nb = s.horizon, len(s.blocks)
        row = m.output_names.index("temp_in")
        a, b = np.asarray(m.A), np.asarray(m.B)
        e, c = np.asarray(m.E)[:, 0], np.asarray(m.C)[row]
        d_u, d_d = np.asarray(m.D)[row], float(m.F[row, 0])
        n = a.shape[0]
        self._n, self._nb = n, nb
        self._estimator = OutputDisturbanceKalman(
            a, b, e, c, d_u, d_d, noise_state=s.noise_state,
            noise_disturbance=s.noise_disturbance, noise_measurement=s.noise_measurement,
        )  # fmt: skip
        block_of = np.repeat(np.arange(nb), s.blocks)
        self._block_of = block_of
        self._block_len = np.asarray(s.blocks, dtype=float)
        powers = [np.eye(n)]
        for _ in range(p):
            powers.append(a @ powers[-1])
        sx = np.array([c @ powers[i] for i in range(1, p + 1)])
        sd = np.zeros((p, p + 1))
        su = np.zeros((p, 4 * nb))  # columns: u_c, delta_c, u_h, delta_h per block
        for i in range(1, p + 1):
            for j in range(i):
                gain = c @ powers[i - 1 - j]
                for k in range(4):
                    su[i - 1, k * nb + block_of[j]] += gain @ b[:, k]
                sd[i - 1, j] = gain @ e
            last = block_of[min(i, p - 1)]
            for k in range(4):
                su[i - 1, k * nb + last] += d_u[k]
            sd[i - 1, i] += d_d
        self._sx, self._sd, self._su = sx, sd, su
        nz = 5 * nb  # z = [u_c, delta_c, u_h, delta_h, s]
        self._nz = nz
        hours = s.sample_time / SECONDS_PER_HOUR
        h = np.zeros((nz, nz))
        w = s.weight_rate
        for k, power in ((0, self.models.power_cool), (2, self.models.power_heat)):
            first = k * nb
            for j in range(nb):
                h[first + j, first + j] += 2.0 * power.p2 * self._block_len[j] * hours / 1e3
            # Rate penalty of each mode's command: (u_0 - u_prev)^2 + sum (u_j - u_{j-1})^2.
            h[first, first] += 2.0 * w
            for j in range(1, nb):
                h[first + j, first + j] += 2.0 * w
                h[first + j - 1, first + j - 1] += 2.0 * w
                h[first + j, first + j - 1] -= 2.0 * w
                h[first + j - 1, first + j] -= 2.0 * w
        for j in range(nb):
            quadratic = s.discomfort_price_quadratic * hours * self._block_len[j]
            h[4 * nb + j, 4 * nb + j] += 2.0 * quadratic
            h[nb + j, nb + j] += 1e-6  # proximal terms on the flags: strictly convex relaxations
            h[3 * nb + j, 3 * nb + j] += 1e-6
        self._hessian = h
        rows = []
        for k in (0, 2):  # u - delta <= 0 and u - cmin delta >= 0, for each mode
            for j in range(nb):
                r = np.zeros(nz)
                r[k * nb + j], r[(k + 1) * nb + j] = 1.0, -1.0
                rows.append(r)
            for j in range(nb):
                r = np.zeros(nz)
                r[k * nb + j], r[(k + 1) * nb + j] = 1.0, -s.command_min
                rows.append(r)
        for j in range(nb):  # delta_c + delta_h <= 1: one mode at a time
            r = np.zeros(nz)
            r[nb + j] = r[3 * nb + j] = 1.0
            rows.append(r)
        for sign in (-1.0, 1.0):  # Y - s <= upper - margin; Y + s >= lower + margin
            for i in range(p):
                r = np.zeros(nz)
                r[: 4 * nb] = su[i]
                r[4 * nb + block_of[i]] = sign
                rows.append(r)
        self._a_ineq = np.array(rows)
        lower_z = np.zeros(nz)
        upper_z = np.concatenate([np.ones(4 * nb), np.full(nb, _INF)])
        self._lower0 = np.concatenate(
            [lower_z, np.full(nb, -_INF), np.zeros(nb), np.full(nb, -_INF), np.zeros(nb),
             np.full(nb, -_INF), np.full(p, -_INF), np.zeros(p)]
        )  # fmt: skip
        self._upper0 = np.concatenate(
            [upper_z, np.zeros(nb), np.full(nb, _INF), np.zeros(nb), np.full(nb, _INF),
             np.ones(nb), np.zeros(p), np.full(p, _INF)]
        )  # fmt: skip
        self._band_rows = nz + 5 * nb  # the first Y row
        self._sense = np.zeros(self._lower0.size, dtype=np.int32)
        self._sense[nb : nb + s.binary_blocks] = _BINARY
        self._sense[3 * nb : 3 * nb + s.binary_blocks] = _BINARY
        self._f = np.zeros(nz)
        self._upper_now, self._lower_now = self._upper0.copy(), self._lower0.copy()

    def _qp_arrays(self) -> tuple:
        return (self._hessian, self._f, self._a_ineq, self._upper_now, self._lower_now,
                self._sense.copy())  # fmt: skip

    def reset(self, *, seed=None):
        """Reset the estimator, the previous commands, the mode and the last step's signals."""
        self._estimator.reset()
        self._u_prev = (0.0, 0.0)  # cooling, heating
        self._mode = "cool"
        self._info = {"qp_status": 0.0, "solve_us": 0.0, "nodes": 0.0, "predicted": 0.0,
                      "energy_kwh": 0.0, "discomfort_kh": 0.0, "plan_cool": 0.0,
                      "plan_heat": 0.0}  # fmt: skip

    def linear_cost(self, d: np.ndarray, u_prev: tuple[float, float]) -> np.ndarray:
        """
        The linear term of the objective for a forecast and the last commands.

        Parameters
        ----------
        d : ndarray
            Outdoor temperature at k..k+p. [°C]
        u_prev : (float, float)
            Cooling and heating commands applied over the last period. [-]
        """
        s, nb = self.settings, self._nb
        kwh_per_watt = s.sample_time / SECONDS_PER_HOUR / 1e3
        temps = np.asarray(d[: s.horizon])
        f = np.zeros(self._nz)
        for k, power in ((0, self.models.power_cool), (2, self.models.power_heat)):
            f[k * nb : (k + 1) * nb] = np.bincount(self._block_of, power.p1 + power.p4 * temps, nb)
            f[(k + 1) * nb : (k + 2) * nb] = np.bincount(
                self._block_of, power.p0 + power.p3 * temps, nb
            )
        f[: 4 * nb] *= kwh_per_watt
        f[0] -= 2.0 * s.weight_rate * u_prev[0]
        f[2 * nb] -= 2.0 * s.weight_rate * u_prev[1]
        f[4 * nb :] = s.discomfort_price * s.sample_time / SECONDS_PER_HOUR * self._block_len
        return f

    def optimal_moves(self, xa: np.ndarray, d: np.ndarray, u_prev: tuple[float, float]):
        """Solve the mixed-integer QP; returns ``(z, status, info)``.

        ``z = [u_c, delta_c, u_h, delta_h, s]`` per block.
        """
        s, p, n = self.settings, self.settings.horizon, self._n
        free = self._sx @ xa[:n] + self._sd @ d + xa[n]
        self._f[:] = self.linear_cost(d, u_prev)
        upper, lower = self._upper_now, self._lower_now
        upper[:] = self._upper0
        lower[:] = self._lower0
        first = self._band_rows
        high, low = s.band.upper - s.margin, s.band.lower + s.margin
        upper[first : first + p] = high - free
        lower[first + p : first + 2 * p] = low - free
        if self.screen:
            nb = self._nb
            if free.max() <= high:  # no cooling called for: u_c = delta_c = 0
                upper[: 2 * nb] = 0.0
            if free.min() >= low:  # no heating called for
                upper[2 * nb : 4 * nb] = 0.0
            if free.max() <= high and free.min() >= low:  # neither: off, without a solve
                z = np.zeros(self._nz)
                return z, 1, {"nodes": 0}, free
        if self.fast:
            self._solver.update(f=self._f, bupper=upper, blower=lower, sense=self._sense)
            z, _, status, info = self._solver.solve()
        else:
            z, _, status, info = daqp.solve(self._hessian, self._f, self._a_ineq, upper, lower,
                                            self._sense)  # fmt: skip
        return np.asarray(z), int(status), info, free

    def step(self, observation, forecast):
        """The command of the plan's first block [-] (0 if it plans off).

        :meth:`mode` gives the mode.
        """
        s, p, nb = self.settings, self.horizon, self._nb
        d = np.asarray(forecast.temp_out[: p + 1], dtype=float)
        if d.size < p + 1:
            d = np.concatenate([d, np.full(p + 1 - d.size, d[-1])])
        start = _clock()
        applied = float(observation.get("command", 0.0))
        heating = observation.get("mode", "cool") == "heat"
        on = 1.0 if applied > 0.0 else 0.0
        inputs = [0.0, 0.0, applied, on] if heating else [applied, on, 0.0, 0.0]
        xa = self._estimator.update(observation["temp_in"], inputs, float(d[0]))
        self._u_prev = (0.0, applied) if heating else (applied, 0.0)
        z, status, info, free = self.optimal_moves(xa, d, self._u_prev)
        command = 0.0
        if status >= 1:
            if z[3 * nb] > 0.5:
                command, self._mode = min(max(float(z[2 * nb]), s.command_min), 1.0), "heat"
            elif z[nb] > 0.5:
                command, self._mode = min(max(float(z[0]), s.command_min), 1.0), "cool"
        else:  # failure: hold the applied command in the observed mode
            command, self._mode = applied, "heat" if heating else "cool"
        elapsed = _clock() - start
        hours = s.sample_time / SECONDS_PER_HOUR
        steps = self._block_of
        mc, mh = self.models.power_cool, self.models.power_heat
        watts = (
            mc(z[steps], np.round(z[nb + steps]), d[:p]) - mc.standby
            + mh(z[2 * nb + steps], np.round(z[3 * nb + steps]), d[:p])
        )  # fmt: skip
        energy = float(np.sum(watts) * hours / 1e3)
        self._info = {
            "qp_status": float(status),
            "solve_us": 1e6 * elapsed,
            "nodes": float(info.get("nodes", 0)) if isinstance(info, dict) else 0.0,
            "predicted": float(free[0] + self._su[0] @ z[: 4 * nb]),
            "energy_kwh": energy if math.isfinite(energy) else 0.0,
            "discomfort_kh": float(z[4 * nb :] @ self._block_len * hours) if status >= 1 else 0.0,
            "plan_cool": float(z[0] * round(z[nb])) if status >= 1 else 0.0,
            "plan_heat": float(z[2 * nb] * round(z[3 * nb])) if status >= 1 else 0.0,
        }
        return command

    def mode(self) -> str:
        """The mode of the last command (kept while the plan is off): ``"heat"`` or ``"cool"``."""
        return self._mode

    def info(self):
        """The last step's signals.

        QP status, solve time, nodes, the plan's energy and discomfort, and the first block's
        cooling and heating commands.
        """
        return dict(self._info)


def _check_model(model, settings: EconomicSettings) -> None:
    if not isinstance(model, StateSpaceModel):
        raise ConfigError("the year's mpc-economic needs a StateSpaceModel")
    if "temp_in" not in model.output_names:
        raise ModelFileError("the year's mpc-economic model has no temp_in output")
    if tuple(model.input_names) != YEAR_INPUTS or len(model.disturbance_names) != 1:
        raise ModelFileError(
            f"the year's mpc-economic model needs manipulated inputs {YEAR_INPUTS} and one "
            f"disturbance; it has {model.input_names} and {model.disturbance_names}"
        )
    if abs(model.sample_time - settings.sample_time) > 1e-9:
        raise ConfigError(
            f"the model was identified at {model.sample_time:g} s but mpc-economic samples "
            f"at {settings.sample_time:g} s"
        )
    check_stable(model, "mpc-economic", settings.allow_unstable)


#: The year's MPC's binary blocks unless set: two modes' flags in four blocks are eight
#: binaries, and the branch and bound's nodes grow with them (on a fortnight of April in the
#: Tirana year, 2.6 nodes a step with two blocks against 5.5 with four, 3 % less energy at the
#: same comfort). [-]
YEAR_BINARY_BLOCKS = 2


def make_economic_year(models: YearEconomicModels, **settings) -> YearEconomicMPC:
    """The year's ``mpc-economic`` from its models and :class:`EconomicSettings` fields.

    Unless set, ``binary_blocks`` is :data:`YEAR_BINARY_BLOCKS`.
    """
    valid = sorted(f.name for f in fields(EconomicSettings))
    unknown = sorted(set(settings) - set(valid))
    if unknown:
        raise ConfigError(f"unknown mpc-economic setting(s) {unknown}; expected some of {valid}")
    settings.setdefault("binary_blocks", YEAR_BINARY_BLOCKS)
    return YearEconomicMPC(models, EconomicSettings(**settings))
