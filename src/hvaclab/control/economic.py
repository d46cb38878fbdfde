r"""
``mpc-economic``: hvaclab's own MPC, which minimises electrical energy.

The comfort band is a soft constraint, and the controller decides itself when the unit is off.

The study's MPC keeps the compressor between 0.23 and 1 and needs an ad-hoc rule (the gradient
shutdown) to switch it off. Here the command is semi-continuous,
:math:`u \in \{0\} \cup [0.23, 1]`, written with one binary :math:`\delta` per free move,
:math:`0.23\,\delta \le u \le \delta`, and the mixed-integer QP is solved by DAQP's
branch and bound. The cost over the horizon is

.. math::

    J = \sum_i \Delta t\, \hat P(u_i, \delta_i, T_{out,i})
      + \sum_j L_j \Delta t \big(\rho_1 s_j + \rho_2 s_j^2\big)
      + w_{\Delta}\sum_j (u_j - u_{j-1})^2,

with :math:`\hat P = \delta (p_0 + p_3 T_{out}) + (p_1 + p_4 T_{out}) u + p_2 u^2` a convex
model of the electrical power identified from data (:math:`p_2 \ge 0`), and :math:`s_j \ge 0`
the largest violation of the comfort band by the predicted indoor temperature over move block
:math:`j` of :math:`L_j` steps (a soft constraint, priced in kWh per K h; exact for the
one-step blocks at the start of the plan).

The temperature model has the study's form (one MISO model with the ARX structure, converted to
state space) but the running flag :math:`\delta` as an input beside the command: a compressor
at minimum speed cools far more than a linear model through 0.23 and 0 would say, and the flag
carries that step. It is estimated by output error (:mod:`hvaclab.ident.oe`) on four
experiments of multi-level random commands held 1 to 8 h with off periods, so that its slow
mode (the building mass) holds over the 12 h horizon; the power model is fitted to
interval-mean powers.

As :class:`~hvaclab.control.mpc.MPC`, :meth:`EconomicMPC.step` has a numpy reference
(``EconomicMPC(..., fast=False)``) and a default fast path: the Kalman update, the QP's
state-dependent data (:func:`qp_data`) and the plan's bookkeeping (:func:`plan_totals`) in
numba kernels, and one DAQP workspace (``daqp.Model``) set up once and updated with the linear
term and bounds each period: the 39-variable MIQP's set-up is done once instead of in every
``daqp.solve``, and a step takes about a third of the reference's (``benchmarks/bench_mpc.py``).
The reused workspace takes another iteration path through the branch and bound (the same
nodes); ``tests/control/test_mpc_economic.py`` checks over a closed loop that both give the same
commands, QP status, nodes, prediction and discomfort to 1e-9 and the same plan energy to 1e-8
relative (its far, relaxed blocks show the other path; 7e-10 measured).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

import daqp
import numpy as np

from hvaclab.control.base import Controller
from hvaclab.control.economic_home import HomePlan
from hvaclab.control.estimator import AVAILABLE as COMPILED
from hvaclab.control.estimator import OutputDisturbanceKalman, njit
from hvaclab.control.mpc import DaqpWorkspace, check_stable, with_command_min
from hvaclab.control.settings import EconomicSettings
from hvaclab.errors import ConfigError, ModelFileError
from hvaclab.home.forecast import HomeForecast, home_of
from hvaclab.model.statespace import StateSpaceModel
from hvaclab.units import SECONDS_PER_HOUR

_INF = 1e30
#: DAQP constraint flag for a binary constraint (one of its bounds must hold).
_BINARY = 16
_clock = _time.perf_counter

#: Layout of the fast path's parameter vector (:func:`qp_data`, :func:`plan_totals`).
(_PAR_KWH_PER_W, _PAR_P0, _PAR_P1, _PAR_P2, _PAR_P3, _PAR_P4, _PAR_STANDBY, _PAR_RATE,
 _PAR_UPPER, _PAR_LOWER) = range(10)  # fmt: skip


@njit(cache=True, nogil=True)
def _qp_data(
    xa, d, u_prev, sx, sd, block_of, par, upper0, lower0, off, free, f, upper, lower
):  # pragma: no cover - compiled; tested against EconomicMPC.optimal_moves in closed loop
    """
    The state-dependent data of :meth:`EconomicMPC.optimal_moves`, set in place.

    They are the free response ``free``, the energy and rate part of the linear term ``f`` (its
    discomfort part, constant, is left as set), and the band rows of ``upper`` and ``lower`` (from
    ``off``; the rest copied from ``upper0``, ``lower0``). ``d`` holds at least p + 1 values.
    """
    p, n = sx.shape
    w = xa[n]
    for i in range(p):
        acc_x = 0.0
        for j in range(n):
            acc_x += sx[i, j] * xa[j]
        acc_d = 0.0
        for j in range(min(i + 2, p + 1)):  # sd is zero beyond the step's feedthrough
            acc_d += sd[i, j] * d[j]
        free[i] = acc_x + acc_d + w
    nb = f.size // 3
    for j in range(2 * nb):
        f[j] = 0.0
    p0, p1, p3, p4 = par[_PAR_P0], par[_PAR_P1], par[_PAR_P3], par[_PAR_P4]
    for i in range(p):
        blk = block_of[i]
        f[blk] += p1 + p4 * d[i]
        f[nb + blk] += p0 + p3 * d[i]
    for j in range(2 * nb):
        f[j] *= par[_PAR_KWH_PER_W]
    f[0] -= 2.0 * par[_PAR_RATE] * u_prev
    for i in range(upper.size):
        upper[i] = upper0[i]
        lower[i] = lower0[i]
    for i in range(p):
        upper[off + i] = par[_PAR_UPPER] - free[i]
        lower[off + p + i] = par[_PAR_LOWER] - free[i]


@njit(cache=True, nogil=True)
def _plan_totals(
    z, d, su0, block_of, block_len, par
):  # pragma: no cover - compiled; tested against EconomicMPC.step's reference in closed loop
    """
    The response, energy and slack of a plan z = [u, delta, s].

    Its first prediction's response to the moves (su0 @ u, delta), the sum of the power model's
    watts over the steps (delta rounded) and the blocks' slacks weighted by their lengths.
    """
    nb = block_len.size
    response = 0.0
    for j in range(2 * nb):
        response += su0[j] * z[j]
    p0, p1, p2, p3, p4 = par[_PAR_P0], par[_PAR_P1], par[_PAR_P2], par[_PAR_P3], par[_PAR_P4]
    watts = 0.0
    for i in range(block_of.size):
        blk = block_of[i]
        u, on, t = z[blk], np.rint(z[nb + blk]), d[i]
        watts += on * (p0 + p3 * t) + (p1 + p4 * t) * u + p2 * u**2 + par[_PAR_STANDBY]
    slack = 0.0
    for j in range(nb):
        slack += z[2 * nb + j] * block_len[j]
    return response, watts, slack


#: The compiled QP data and plan totals (typed aliases of the numba dispatchers).
qp_data: Callable[..., None] = _qp_data
plan_totals: Callable[..., Any] = _plan_totals


@dataclass(frozen=True)
class PowerModel:
    """
    Convex electrical power model, P = on (p0 + p3 T) + (p1 + p4 T) u + p2 u^2 + standby.

    For a known outdoor temperature T it is convex in (u, on): the optimiser sees that a unit
    of command costs more on a hot afternoon (higher lift) than at night.
    """

    p0: float
    """[W]"""
    p1: float
    """[W]"""
    p2: float
    """[W], non-negative (convex)."""
    p3: float
    """[W/K]"""
    p4: float = 0.0
    """[W/K]"""
    standby: float = 0.0
    """Power drawn while off (does not depend on the decision). [W]"""

    def __call__(self, u, on, temp_out):
        """Power [W] at commands ``u``, running flags ``on`` and outdoor temperatures [°C]."""
        u, on, t = (np.asarray(v, dtype=float) for v in (u, on, temp_out))
        return (
            on * (self.p0 + self.p3 * t) + (self.p1 + self.p4 * t) * u + self.p2 * u**2
            + self.standby
        )  # fmt: skip

    @classmethod
    def fit(cls, speed, temp_out, power_elec) -> PowerModel:
        """
        Least squares on running samples, with the curvature constrained non-negative.

        Parameters
        ----------
        speed, temp_out, power_elec : array
            Commands [-], outdoor temperatures [°C] and electrical powers [W]; samples with
            the unit off give the standby power.
        """
        speed, temp_out, power = (
            np.asarray(v, dtype=float) for v in (speed, temp_out, power_elec)
        )
        on = speed > 0
        standby = float(np.median(power[~on])) if np.any(~on) else 0.0
        u, t = speed[on], temp_out[on]
        x = np.column_stack([np.ones(u.size), u, u**2, t, u * t])
        coef = np.linalg.lstsq(x, power[on] - standby, rcond=None)[0]
        if coef[2] < 0:  # refit without curvature (the convex fit's boundary)
            coef = np.linalg.lstsq(x[:, [0, 1, 3, 4]], power[on] - standby, rcond=None)[0]
            coef = np.insert(coef, 2, 0.0)
        p0, p1, p2, p3, p4 = (float(c) for c in coef)
        return cls(p0=p0, p1=p1, p2=p2, p3=p3, p4=p4, standby=standby)


class EconomicMPC(DaqpWorkspace, Controller):
    """
    Energy-minimising MPC with on/off decided by the optimiser (see the module notes).

    Parameters
    ----------
    model : StateSpaceModel
        Temperature model with manipulated inputs (command, running flag) and the outdoor
        temperature as disturbance; ``temp_in`` among its outputs.
    power : PowerModel
        Convex electrical power model.
    settings : EconomicSettings, optional
        Without ``command_min``, the model must record it (the command's
        :attr:`~hvaclab.model.StateSpaceModel.input_min`); :attr:`settings` holds the one used.
    fast : bool, optional
        Step with the compiled kernels and a reused DAQP workspace or, if False, with the
        numpy reference (:meth:`optimal_moves`, ``daqp.solve``); by default the fast path where
        numba is installed (see the module notes).
    """

    id = "mpc-economic"
    #: It reads the home's signals when the run has a home (:mod:`hvaclab.sim.home`).
    reads_home = True

    def __init__(
        self, model, power: PowerModel, settings: EconomicSettings | None = None, *,
        fast: bool | None = None,
    ):  # fmt: skip
        settings = settings or EconomicSettings()
        _check_model(model, settings)
        self.settings = with_command_min(settings, "command_min", model, "mpc-economic")
        if power.p2 < 0:
            raise ConfigError("the power model must be convex (p2 >= 0)")
        if fast and not COMPILED:
            raise ConfigError("fast=True needs numba, which is not installed")
        self.model, self.power = model, power
        self.sample_time = self.settings.sample_time
        self.horizon = self.settings.horizon
        self._build()
        self.fast = COMPILED if fast is None else bool(fast)
        if self.fast:
            self._build_fast()
        self._zero_offsets = (np.zeros(self.horizon), np.zeros(self.horizon))
        self._home_plan = HomePlan(self)
        self.reset()

    def _build(self):
        s, m = self.settings, self.model
        p = s.horizon
        nb = len(s.blocks)
        row = m.output_names.index("temp_in")
        a = np.asarray(m.A)
        b = np.asarray(m.B)  # columns: command, running flag
        e = np.asarray(m.E)[:, 0]
        c = np.asarray(m.C)[row]
        d_u = np.asarray(m.D)[row]
        d_d = float(m.F[row, 0])
        n = a.shape[0]
        self._n = n
        self._estimator = OutputDisturbanceKalman(
            a, b, e, c, d_u, d_d, noise_state=s.noise_state,
            noise_disturbance=s.noise_disturbance, noise_measurement=s.noise_measurement,
        )  # fmt: skip
        # Step of each block.
        block_of = np.repeat(np.arange(nb), s.blocks)  # length p
        self._block_of = block_of
        self._block_len = np.asarray(s.blocks, dtype=float)
        powers = [np.eye(n)]
        for _ in range(p):
            powers.append(a @ powers[-1])
        # Y(k+i), i = 1..p = sx x + sd d + su [u; delta] (u, delta per block) + w
        sx = np.array([c @ powers[i] for i in range(1, p + 1)])
        sd = np.zeros((p, p + 1))
        su = np.zeros((p, 2 * nb))
        for i in range(1, p + 1):
            for j in range(i):
                gain = c @ powers[i - 1 - j]
                blk = block_of[j]
                su[i - 1, blk] += gain @ b[:, 0]
                su[i - 1, nb + blk] += gain @ b[:, 1]
                sd[i - 1, j] = gain @ e
            last = block_of[min(i, p - 1)]
            su[i - 1, last] += d_u[0]
            su[i - 1, nb + last] += d_u[1]
            sd[i - 1, i] += d_d
        self._sx, self._sd, self._su = sx, sd, su
        # Decision z = [u (nb), delta (nb), s (nb)]: one slack per block, the largest violation
        # over the block's steps (exact for the one-step blocks near the start; an upper bound
        # further out, where plans are re-made anyway). A slack per step made every QP carry
        # one active bound per step: 15x slower for a 72-step horizon.
        nz = 3 * nb
        self._nz = nz
        hours = s.sample_time / SECONDS_PER_HOUR
        h = np.zeros((nz, nz))
        # Energy: kWh = P [W] * hours / 1000 per step; quadratic part p2 u^2.
        for j in range(nb):
            h[j, j] += 2.0 * self.power.p2 * self._block_len[j] * hours / 1e3
        # Rate penalty: (u_0 - u_prev)^2 + sum_j (u_j - u_{j-1})^2, times weight_rate.
        w = s.weight_rate
        h[0, 0] += 2.0 * w
        for j in range(1, nb):
            h[j, j] += 2.0 * w
            h[j - 1, j - 1] += 2.0 * w
            h[j, j - 1] -= 2.0 * w
            h[j - 1, j] -= 2.0 * w
        # Discomfort, priced per K h: block j's violation lasts its length times `hours`.
        for j in range(nb):
            h[2 * nb + j, 2 * nb + j] += (
                2.0 * s.discomfort_price_quadratic * hours * self._block_len[j]
            )
        # A small proximal term on delta keeps the relaxations strictly convex.
        for j in range(nb):
            h[nb + j, nb + j] += 1e-6
        self._hessian = h
        # Constraints: simple bounds on z, then
        #   u_j - delta_j <= 0, u_j - cmin delta_j >= 0,
        #   Y_i - s_b(i) <= upper - margin, Y_i + s_b(i) >= lower + margin.
        rows = []
        for j in range(nb):
            r = np.zeros(nz)
            r[j], r[nb + j] = 1.0, -1.0
            rows.append(r)
        for j in range(nb):
            r = np.zeros(nz)
            r[j], r[nb + j] = 1.0, -s.command_min
            rows.append(r)
        for i in range(p):
            r = np.zeros(nz)
            r[: 2 * nb] = su[i]
            r[2 * nb + block_of[i]] = -1.0
            rows.append(r)
        for i in range(p):
            r = np.zeros(nz)
            r[: 2 * nb] = su[i]
            r[2 * nb + block_of[i]] = 1.0
            rows.append(r)
        self._a_ineq = np.array(rows)
        lower_z = np.zeros(3 * nb)
        upper_z = np.concatenate([np.ones(2 * nb), np.full(nb, _INF)])
        self._lower0 = np.concatenate(
            [lower_z, np.full(nb, -_INF), np.zeros(nb), np.full(p, -_INF), np.zeros(p)]
        )
        self._upper0 = np.concatenate(
            [upper_z, np.zeros(nb), np.full(nb, _INF), np.zeros(p), np.full(p, _INF)]
        )
        self._sense = np.zeros(self._lower0.size, dtype=np.int32)
        self._sense[nb : nb + s.binary_blocks] = _BINARY  # delta_j in {0, 1}

    def _build_fast(self):
        """The fast path's preallocated arrays and DAQP workspace (once)."""
        s, power = self.settings, self.power
        p, nb = s.horizon, len(s.blocks)
        par = np.zeros(10)
        par[_PAR_KWH_PER_W] = s.sample_time / SECONDS_PER_HOUR / 1e3
        par[[_PAR_P0, _PAR_P1, _PAR_P2, _PAR_P3, _PAR_P4, _PAR_STANDBY]] = (
            power.p0, power.p1, power.p2, power.p3, power.p4, power.standby,
        )  # fmt: skip
        par[_PAR_RATE] = s.weight_rate
        par[_PAR_UPPER] = s.band.upper - s.margin
        par[_PAR_LOWER] = s.band.lower + s.margin
        self._inputs = np.zeros(2)  # the applied command and running flag
        self._f = self.linear_cost(np.zeros(p + 1), 0.0)  # its discomfort part is constant
        self._upper_now, self._lower_now = self._upper0.copy(), self._lower0.copy()
        self._free = np.zeros(p)  # the free response of the last step
        block_of = np.ascontiguousarray(self._block_of, dtype=np.int64)
        block_len = np.ascontiguousarray(self._block_len)
        self._qp_args = (
            np.ascontiguousarray(self._sx), np.ascontiguousarray(self._sd), block_of, par,
            self._upper0, self._lower0, self._nz + 2 * nb, self._free, self._f,
            self._upper_now, self._lower_now,
        )  # fmt: skip
        self._plan_args = (np.ascontiguousarray(self._su[0]), block_of, block_len, par)
        self._setup_solver()

    def _qp_arrays(self) -> tuple:
        """The fast path's DAQP workspace: each solve starts from the sense flags."""
        return (self._hessian, self._f, self._a_ineq, self._upper_now, self._lower_now,
                self._sense.copy())  # fmt: skip

    def reset(self, *, seed=None):
        """Reset the estimator, the previous command and the last step's signals."""
        self._estimator.reset()
        self._u_prev = 0.0
        self._battery: float | None = None
        self._info = {"qp_status": 0.0, "solve_us": 0.0, "nodes": 0.0, "predicted": 0.0,
                      "energy_kwh": 0.0, "discomfort_kh": 0.0}  # fmt: skip

    def linear_cost(self, d, u_prev) -> np.ndarray:
        """
        The linear term f of the objective ``0.5 z'Hz + f'z`` for a forecast and last command.

        Parameters
        ----------
        d : ndarray
            Outdoor temperature at k..k+p. [°C]
        u_prev : float
            Command applied over the last period. [-]
        """
        s, power = self.settings, self.power
        nb = len(s.blocks)
        kwh_per_watt = s.sample_time / SECONDS_PER_HOUR / 1e3  # one step at 1 W, in kWh
        temps = np.asarray(d[: s.horizon])  # the outdoor temperature over each step
        f = np.zeros(self._nz)
        # Energy [kWh]: (p1 + p4 T) u and on (p0 + p3 T), summed over each block's steps.
        f[:nb] = np.bincount(self._block_of, power.p1 + power.p4 * temps, nb) * kwh_per_watt
        f[nb : 2 * nb] = np.bincount(self._block_of, power.p0 + power.p3 * temps, nb)
        f[nb : 2 * nb] *= kwh_per_watt
        f[0] -= 2.0 * s.weight_rate * u_prev
        f[2 * nb :] = s.discomfort_price * s.sample_time / SECONDS_PER_HOUR * self._block_len
        return f

    def band_offsets(self, d) -> tuple[np.ndarray, np.ndarray]:
        """
        What the band's rows are tightened by, above and below, at each predicted step [K].

        Zero: the plan trusts the forecast (a stochastic MPC plans against sampled errors).
        """
        return self._zero_offsets

    def bounds(self, xa, d) -> tuple[np.ndarray, np.ndarray]:
        """The QP's upper and lower bounds (simple bounds, then rows) for a state and forecast."""
        s = self.settings
        p = s.horizon
        n = self._n
        free = self._sx @ xa[:n] + self._sd @ d + xa[n]
        above, below = self.band_offsets(d)
        upper, lower = self._upper0.copy(), self._lower0.copy()
        off = self._nz + 2 * len(s.blocks)  # past the simple bounds and the on/off rows
        upper[off : off + p] = s.band.upper - s.margin - free - above
        lower[off + p : off + 2 * p] = s.band.lower + s.margin - free - below
        return upper, lower

    def plans_home(self, home: HomeForecast | None) -> bool:
        """Whether it plans on the home (:mod:`~hvaclab.control.economic_home`) this step.

        With the home's signals, when its objective weighs the bill or the CO2, or when a
        demand-response window lies ahead; otherwise it minimises the unit's energy.
        """
        return home is not None and (not self.settings.objective.energy_only or home.has_events)

    def optimal_moves(self, xa, d, u_prev, home: HomeForecast | None = None):
        """
        Solve the mixed-integer QP; returns ``(z, status, info)`` (z = [u, delta, s, ...]).

        With the home's signals (:meth:`plans_home`), the home-extended QP
        (:class:`~hvaclab.control.economic_home.HomePlan`), whose first battery move
        :meth:`battery_setpoint` returns.
        """
        if home is not None and self.plans_home(home):
            return self._home_plan.solve(xa, d, u_prev, home)
        upper, lower = self.bounds(xa, d)
        f = self.linear_cost(d, u_prev)
        z, _, status, info = daqp.solve(self._hessian, f, self._a_ineq, upper, lower, self._sense)
        return np.asarray(z), int(status), info

    def battery_setpoint(self) -> float | None:
        """The battery power of the last plan's first move [W], None when it did not plan it."""
        return self._battery

    def step(self, observation, forecast):
        """The command for the next period: the plan's first move (0 if it plans off) [-]."""
        home = home_of(forecast)
        if not self.fast or self.plans_home(home):
            return self._step_reference(observation, forecast, home)
        s = self.settings
        p = self.horizon
        d = forecast.temp_out
        if type(d) is not np.ndarray or d.dtype != np.float64 or d.ndim != 1 or d.size <= p:
            d = np.asarray(d[: p + 1], dtype=float)
            if d.size < p + 1:
                d = np.concatenate([d, np.full(p + 1 - d.size, d[-1])])
        start = _clock()
        u_applied = float(observation.get("command", self._u_prev))
        inputs = self._inputs
        inputs[0], inputs[1] = u_applied, 1.0 if u_applied > 0.0 else 0.0
        xa = self._estimator.update_fast(observation["temp_in"], inputs, d[0])
        self._u_prev = u_applied
        qp_data(xa, d, u_applied, *self._qp_args)
        solver = self._solver
        # The sense flags passed each time: a cold start, the binaries as set up.
        solver.update(f=self._f, bupper=self._upper_now, blower=self._lower_now, sense=self._sense)
        z, _, status, info = solver.solve()
        status = int(status)
        nb = len(s.blocks)
        if status >= 1:
            u = min(max(float(z[0]), s.command_min), 1.0) if z[nb] > 0.5 else 0.0
        else:  # failure: hold the last move
            u = u_applied
        elapsed = _clock() - start
        response, watts, slack = plan_totals(z, d, *self._plan_args)
        free0 = self._free[0]
        hours = s.sample_time / SECONDS_PER_HOUR
        energy = watts * hours / 1e3
        self._info = {
            "qp_status": float(status),
            "solve_us": 1e6 * elapsed,
            "nodes": float(info.get("nodes", 0)) if isinstance(info, dict) else 0.0,
            "predicted": float(free0 + response),
            "energy_kwh": energy if math.isfinite(energy) else 0.0,
            "discomfort_kh": slack * hours if status >= 1 else 0.0,
        }
        return u

    def _step_reference(self, observation, forecast, home: HomeForecast | None = None):
        """:meth:`step` in numpy through :meth:`optimal_moves` and ``daqp.solve``."""
        s = self.settings
        p = s.horizon
        d = np.asarray(forecast.temp_out[: p + 1], dtype=float)
        if d.size < p + 1:
            d = np.concatenate([d, np.full(p + 1 - d.size, d[-1])])
        start = _time.perf_counter()
        u_applied = float(observation.get("command", self._u_prev))
        on_applied = 1.0 if u_applied > 0.0 else 0.0
        xa = self._estimator.update(observation["temp_in"], [u_applied, on_applied], float(d[0]))
        self._u_prev = u_applied
        planned = self.plans_home(home)
        z, status, info = self.optimal_moves(xa, d, u_applied, home if planned else None)
        self._battery = (
            self._home_plan.battery_power
            if planned and home is not None and home.battery is not None
            else None
        )
        nb = len(s.blocks)
        if status >= 1:
            on = z[nb] > 0.5
            u = float(min(max(z[0], s.command_min), 1.0)) if on else 0.0
        else:  # failure: hold the last move
            u = u_applied
        elapsed = _time.perf_counter() - start
        n = self._n
        predicted = float(
            self._sx[0] @ xa[:n] + self._sd[0] @ d + xa[n] + self._su[0] @ z[: 2 * nb]
        )
        hours = s.sample_time / SECONDS_PER_HOUR
        steps = self._block_of
        watts = self.power(z[steps], np.round(z[nb + steps]), d[:p])
        energy = float(np.sum(watts) * hours / 1e3)
        self._info = {
            "qp_status": float(status),
            "solve_us": 1e6 * elapsed,
            "nodes": float(info.get("nodes", 0)) if isinstance(info, dict) else 0.0,
            "predicted": predicted,
            "energy_kwh": energy if np.isfinite(energy) else 0.0,
            # An upper bound of the plan's discomfort: each block's largest violation times
            # its length (exact over the one-step blocks).
            "discomfort_kh": (
                float(z[2 * nb : 3 * nb] @ self._block_len * hours) if status >= 1 else 0.0
            ),
        }
        return u

    def info(self):
        """The last step's signals: QP status, solve time, nodes, plan's energy, discomfort."""
        return dict(self._info)


def _check_model(model, settings: EconomicSettings) -> None:
    if not isinstance(model, StateSpaceModel):
        raise ConfigError(
            "mpc-economic needs a StateSpaceModel designed on its plant "
            "(hvaclab.design.economic_models)"
        )
    if "temp_in" not in model.output_names:
        raise ModelFileError("the mpc-economic model has no temp_in output")
    if len(model.input_names) != 2 or len(model.disturbance_names) != 1:
        raise ModelFileError(
            "the mpc-economic model needs manipulated inputs (command, running flag) and one "
            f"disturbance; it has {model.input_names} and {model.disturbance_names}"
        )
    if abs(model.sample_time - settings.sample_time) > 1e-9:
        raise ConfigError(
            f"the model was identified at {model.sample_time:g} s but mpc-economic samples "
            f"at {settings.sample_time:g} s"
        )
    check_stable(model, "mpc-economic", settings.allow_unstable)


@dataclass(frozen=True)
class EconomicModels:
    """What ``mpc-economic`` is built from (:func:`hvaclab.design.economic_models`)."""

    model: StateSpaceModel
    """Temperature model: inputs (command, running flag), disturbance outdoor temperature;
    its ``input_min`` (the unit's smallest running command, and 1) is the controller's
    smallest command unless its settings give one."""
    power: PowerModel
    """Convex electrical power model."""
    fit_test_pct: float = float("nan")
    """Simulation FIT of the temperature model on a held-out experiment. [%]"""


def make_economic(models: EconomicModels, **settings) -> EconomicMPC:
    """
    ``mpc-economic`` from its models and settings.

    The models are :func:`hvaclab.design.economic_models`'s, the settings fields of
    :class:`EconomicSettings`.
    """
    valid = sorted(f.name for f in fields(EconomicSettings))
    unknown = sorted(set(settings) - set(valid))
    if unknown:
        raise ConfigError(f"unknown mpc-economic setting(s) {unknown}; expected some of {valid}")
    if not isinstance(models, EconomicModels):
        raise ConfigError(
            "mpc-economic needs the EconomicModels designed on its plant "
            "(hvaclab.design.economic_models)"
        )
    return EconomicMPC(models.model, models.power, EconomicSettings(**settings))
