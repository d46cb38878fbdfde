r"""
Model predictive control on the identified state-space model, with MATLAB's standard cost.

The controller (seed section 5, Table 3; REFERENCE section 3) minimises over the moves
:math:`z = [u(k|k) \dots u(k+p-1|k), \varepsilon]`

.. math::

    J = \sum_{i=1}^{p} \Big(\frac{w_y}{s_y}(r(k+i) - y(k+i))\Big)^2
      + \sum_{i=0}^{p-1} \Big(\frac{w_u}{s_u}(u(k+i) - u_{target})\Big)^2
      + \sum_{i=0}^{p-1} \Big(\frac{w_{\Delta u}}{s_u}(u(k+i) - u(k+i-1))\Big)^2
      + \rho_\varepsilon \varepsilon^2

subject to :math:`u_{min} \le u \le u_{max}` (hard), :math:`y_{min} - \varepsilon \le y(k+i)
\le y_{max} + \varepsilon` (soft, one slack for the horizon) and :math:`\varepsilon \ge 0`,
with the control horizon :math:`m` as MATLAB's blocking ``[1, ..., 1, p - m + 1]`` (``m = 1``:
one move held over the horizon) and a full preview of the outdoor temperature and of the
reference. The plant model is the identified :class:`~hvaclab.model.StateSpaceModel`
:math:`x^+ = A x + B u + E d`, :math:`y = C x + D u + F d`; a direct feedthrough ``D`` of the
compressor command (ARX structures with nk = 0) enters the predictions exactly.

Estimation: a steady-state Kalman filter on the model augmented with an integrating output
disturbance on the measured indoor temperature (MATLAB's default, which makes the loop
offset-free). Its measurement update uses the command applied over the last period (the
observation's ``command``), so the estimate stays right when a wrapper overrides the move.

The QP is condensed once (its Hessian and constraint matrix never change) and solved each
period by DAQP, a dual active-set solver: only the linear term and the constraint bounds are
updated. If the solver fails, the last move is held and the failure recorded.

Two implementations of :meth:`MPC.step` give the same commands and info to 1e-9
(``tests/control/test_mpc.py``, over a closed-loop replay): the reference (``MPC(...,
fast=False)``), in numpy, through :meth:`MPC.estimate`, :meth:`MPC.qp` and ``daqp.solve``; and
the default fast path, which does the same arithmetic in two small numba kernels on
preallocated arrays (the Kalman update, :func:`hvaclab.control.estimator.kalman_update`, then
the QP's state-dependent data, :func:`qp_data`) and re-solves one DAQP workspace
(``daqp.Model``, set up once, each solve started cold as ``daqp.solve`` does). A step of the
study's problem costs about a third of the reference's (``benchmarks/bench_mpc.py``); at these
sizes the time was numpy's per-call overhead, not arithmetic.

References
----------
.. [1] MathWorks, Model Predictive Control Toolbox: Optimization Problem (standard cost
   function), and Controller State Estimation.
.. [2] D. Arnström, A. Bemporad, D. Axehill, "A dual active-set solver for embedded quadratic
   programming using recursive LDL' updates", IEEE TAC 67(8) (2022) 4362-4369.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import replace

import daqp
import numpy as np

from hvaclab.control.base import Controller
from hvaclab.control.estimator import AVAILABLE as COMPILED
from hvaclab.control.estimator import OutputDisturbanceKalman, njit
from hvaclab.control.settings import MpcSettings
from hvaclab.errors import ConfigError, ModelFileError
from hvaclab.model.statespace import StateSpaceModel

#: Stand-in for an infinite bound in the QP. [-]
_INF = 1e30
_clock = _time.perf_counter

#: Layout of the fast path's parameter vector (:func:`qp_data`).
_PAR_WY, _PAR_WU, _PAR_WDU, _PAR_TARGET, _PAR_SETPOINT, _PAR_UPPER, _PAR_LOWER = range(7)


@njit(cache=True, nogil=True)
def _qp_data(
    xa, d, u_prev, sx, sd, f_from_h, par, mc, has_band, upper0, h, free, f, upper
):  # pragma: no cover - compiled; tested against MPC.qp through the closed loop
    """
    :meth:`MPC.qp`'s state-dependent data, set in place; returns ``free[0]``.

    They are the free response ``free`` (all moves at zero), the linear term ``f`` (through the
    residual scratch ``h``) and the upper bounds ``upper`` (``upper0`` with the soft band's rows).
    ``d`` holds at least p + 1 values, of which the first p + 1 are used.
    """
    p, n = sx.shape
    w = xa[n]
    for i in range(p):
        acc_x = 0.0
        for j in range(n):
            acc_x += sx[i, j] * xa[j]
        acc_d = 0.0
        for j in range(p + 1):
            acc_d += sd[i, j] * d[j]
        free[i] = acc_x + acc_d + w
    wy, wu = par[_PAR_WY], par[_PAR_WU]
    for i in range(h.size):
        h[i] = 0.0
    for i in range(p):
        h[i] = wy * (par[_PAR_SETPOINT] - free[i])
        h[p + i] = wu * par[_PAR_TARGET]
    h[2 * p] = par[_PAR_WDU] * u_prev
    for i in range(f.size):
        acc = 0.0
        for j in range(h.size):
            acc += f_from_h[i, j] * h[j]
        f[i] = acc
    for i in range(upper.size):
        upper[i] = upper0[i]
    if has_band:
        for i in range(p):
            upper[mc + 1 + i] = par[_PAR_UPPER] - free[i]
            upper[mc + 1 + p + i] = free[i] - par[_PAR_LOWER]
    return free[0]


#: The compiled QP data (typed alias of the numba dispatcher).
qp_data: Callable[..., float] = _qp_data


class DaqpWorkspace:
    """
    The DAQP workspace of an MPC's fast path, set up once and re-solved.

    It is set up from :meth:`_qp_arrays` (``H, f, A, upper, lower, sense``); the workspace does not
    pickle, so an unpickled controller sets it up again. A setup DAQP refuses leaves the controller
    on its reference path (``fast = False``), which reports DAQP's status at each step.
    """

    fast: bool

    def _qp_arrays(self) -> tuple:  # pragma: no cover - each MPC gives its own
        raise NotImplementedError

    def _setup_solver(self) -> None:
        self._solver = daqp.Model()
        flag, _ = self._solver.setup(*self._qp_arrays())
        if flag < 0:
            self.fast = False

    def __getstate__(self):
        state = self.__dict__.copy()
        state.pop("_solver", None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        if self.fast:
            self._setup_solver()


class MPC(DaqpWorkspace, Controller):
    """
    Linear MPC of the indoor temperature on an identified model (see the module notes).

    Parameters
    ----------
    model : StateSpaceModel
        Identified model with the compressor command as its only manipulated input, the
        outdoor temperature as its only disturbance and ``temp_in`` among its outputs
        (:func:`hvaclab.design.mpc_model` identifies one on a plant).
    settings : MpcSettings, optional
        Default: the study's Table 3, the smallest running command the model's. Without
        ``mv_min``, the model must record it (:attr:`~hvaclab.model.StateSpaceModel.input_min`);
        :attr:`settings` holds the one used.
    fast : bool, optional
        Step with the compiled kernels and a reused DAQP workspace or, if False, with the
        numpy reference (:meth:`estimate`, :meth:`qp`, ``daqp.solve``); by default the fast
        path where numba is installed. Both give the same commands and info to 1e-9.
    """

    id = "mpc"

    def __init__(
        self, model: StateSpaceModel, settings: MpcSettings | None = None, *,
        fast: bool | None = None,
    ):  # fmt: skip
        settings = settings or MpcSettings()
        _check_model(model, settings)
        self.settings = with_command_min(settings, "mv_min", model, "the MPC")
        if fast and not COMPILED:
            raise ConfigError("fast=True needs numba, which is not installed")
        self.model = model
        self.sample_time = self.settings.sample_time
        self.horizon = self.settings.prediction_horizon
        self._build()
        self.fast = COMPILED if fast is None else bool(fast)
        if self.fast:
            self._build_fast()
        self.reset()

    # -- construction (once) --------------------------------------------------------------

    def _build(self):
        s, m = self.settings, self.model
        p, mc = s.prediction_horizon, s.control_horizon
        row = m.output_names.index("temp_in")
        a, b, e = np.asarray(m.A), np.asarray(m.B)[:, :1], np.asarray(m.E)[:, :1]
        c, d_u, d_d = np.asarray(m.C)[row], float(m.D[row, 0]), float(m.F[row, 0])
        n = a.shape[0]
        self._a, self._b, self._e, self._c = a, b[:, 0], e[:, 0], c
        self._d_u, self._d_d = d_u, d_d
        # Predictions of the controlled output at k+1..k+p as affine functions of
        # x(k), u(k..k+p) and d(k..k+p): Y = Sx x + Su U + Sd Dv (+ the disturbance w).
        powers = [np.eye(n)]
        for _ in range(p):
            powers.append(a @ powers[-1])
        sx = np.array([c @ powers[i] for i in range(1, p + 1)])
        su = np.zeros((p, p + 1))
        sd = np.zeros((p, p + 1))
        for i in range(1, p + 1):
            for j in range(i):
                gain = c @ powers[i - 1 - j]
                su[i - 1, j] = gain @ b[:, 0]
                sd[i - 1, j] = gain @ e[:, 0]
            su[i - 1, i] += d_u
            sd[i - 1, i] += d_d
        # Blocking: u(k+i) = v[min(i, m-1)], and u(k+p) (feedthrough at the last step) holds.
        blocking = np.zeros((p + 1, mc))
        for i in range(p + 1):
            blocking[i, min(i, mc - 1)] = 1.0
        self._sx, self._sd = sx, sd
        self._suv = su @ blocking  # (p, m)
        moves = blocking[:p]  # u(k..k+p-1)
        diff = moves - np.vstack([np.zeros((1, mc)), moves[:-1]])  # u(k+i) - u(k+i-1)
        wy = s.weight_output / s.output_scale
        wu = s.weight_mv / s.mv_scale
        wdu = s.weight_mv_rate / s.mv_scale
        nz = mc + 1
        # Least-squares form J = ||G z - h||^2 with z = [v, eps].
        g = np.zeros((3 * p + 1, nz))
        g[:p, :mc] = wy * self._suv
        g[p : 2 * p, :mc] = wu * moves
        g[2 * p : 3 * p, :mc] = wdu * diff
        g[3 * p, mc] = np.sqrt(s.slack_weight)
        self._g = g
        self._weights = (wy, wu, wdu)
        self._hessian = 2.0 * g.T @ g
        self._f_from_h = -2.0 * g.T
        # Soft output bounds: +-(Suv v) - eps <= ...; none if no band.
        if s.band is not None:
            upper = np.hstack([self._suv, -np.ones((p, 1))])
            lower = np.hstack([-self._suv, -np.ones((p, 1))])
            self._a_ineq = np.vstack([upper, lower])
        else:
            self._a_ineq = np.zeros((0, nz))
        self._lower = np.concatenate(
            [np.full(mc, s.mv_min), [0.0], np.full(self._a_ineq.shape[0], -_INF)]
        )
        self._upper = np.concatenate(
            [np.full(mc, s.mv_max), [_INF], np.zeros(self._a_ineq.shape[0])]
        )
        self._sense = np.zeros(self._lower.size, dtype=np.int32)
        self._build_estimator()

    def _build_fast(self):
        """The fast path's preallocated arrays and DAQP workspace (once)."""
        s = self.settings
        p, mc = s.prediction_horizon, s.control_horizon
        band = s.band
        par = np.zeros(7)
        par[[_PAR_WY, _PAR_WU, _PAR_WDU]] = self._weights
        par[_PAR_TARGET], par[_PAR_SETPOINT] = s.mv_target, s.setpoint
        if band is not None:
            par[_PAR_UPPER], par[_PAR_LOWER] = band.upper, band.lower
        self._command = np.zeros(1)  # the applied command, as the estimator's input vector
        self._f = np.zeros(mc + 1)
        self._upper_now = self._upper.copy()
        self._qp_args = (
            np.ascontiguousarray(self._sx), np.ascontiguousarray(self._sd),
            np.ascontiguousarray(self._f_from_h), par, mc, band is not None, self._upper,
            np.zeros(3 * p + 1), np.zeros(p), self._f, self._upper_now,
        )  # fmt: skip
        self._suv0 = [float(g) for g in self._suv[0]]
        # Every solve starts cold (an all-inactive working set), as daqp.solve's.
        self._cold = np.zeros(self._lower.size, dtype=np.int32)
        self._setup_solver()

    def _qp_arrays(self) -> tuple:
        """The fast path's DAQP workspace holds no state between solves."""
        return (self._hessian, self._f, self._a_ineq, self._upper_now, self._lower,
                self._cold.copy())  # fmt: skip

    def _build_estimator(self):
        s = self.settings
        self._estimator = OutputDisturbanceKalman(
            self._a, self._b[:, None], self._e, self._c, [self._d_u], self._d_d,
            noise_state=s.noise_state, noise_disturbance=s.noise_disturbance,
            noise_measurement=s.noise_measurement,
        )  # fmt: skip

    # -- protocol -------------------------------------------------------------------------

    def reset(self, *, seed=None):
        """Reset the state, the estimator, the previous command and the last step's signals."""
        self._n = self._a.shape[0]
        self._estimator.reset()
        self._u_prev = 0.0
        self._info = {"qp_status": 0.0, "slack": 0.0, "iterations": 0.0, "predicted": 0.0,
                      "disturbance": 0.0, "solve_us": 0.0}  # fmt: skip

    def _initial_estimate(self, temp_in, u, d):
        return self._estimator.steady_state(temp_in, [u], d)

    def estimate(self, observation, d_now: float) -> np.ndarray:
        """Measurement update with the indoor temperature; returns the filtered [x; w]."""
        self._u_prev = float(observation.get("command", self._u_prev))
        return self._estimator.update(observation["temp_in"], [self._u_prev], d_now)

    def qp(self, xa: np.ndarray, d: np.ndarray, reference: np.ndarray, u_prev: float):
        """
        The condensed QP at an estimate: ``0.5 z'Hz + f'z``, ``lower <= [z; A z] <= upper``.

        Parameters
        ----------
        xa : ndarray
            Filtered [x; w].
        d : ndarray
            Outdoor temperature at k..k+p. [°C]
        reference : ndarray
            Reference at k+1..k+p. [°C]
        u_prev : float
            Command applied over the last period. [-]

        Returns
        -------
        H, f, A, lower, upper : ndarray
        """
        s = self.settings
        p = s.prediction_horizon
        n = self._n
        free = self._sx @ xa[:n] + self._sd @ d + xa[n]  # Y with all moves at zero
        wy, wu, wdu = self._weights
        h = np.zeros(3 * p + 1)
        h[:p] = wy * (reference - free)
        h[p : 2 * p] = wu * s.mv_target
        h[2 * p] = wdu * u_prev
        f = self._f_from_h @ h
        upper, lower = self._upper.copy(), self._lower
        mc = s.control_horizon
        if s.band is not None:
            upper[mc + 1 : mc + 1 + p] = s.band.upper - free
            upper[mc + 1 + p :] = free - s.band.lower
        return self._hessian, f, self._a_ineq, lower, upper

    def optimal_moves(self, xa, d, reference, u_prev):
        """
        Solve the QP at an estimate (see :meth:`qp`).

        Returns
        -------
        z : ndarray
            Optimal free moves and slack [v_1 .. v_m, eps].
        status : int
            DAQP's exit flag (>= 1: solved).
        info : dict
            DAQP's information (iterations, solve time).
        """
        hessian, f, a_ineq, lower, upper = self.qp(xa, d, reference, u_prev)
        z, _, status, info = daqp.solve(hessian, f, a_ineq, upper, lower, self._sense)
        return np.asarray(z), int(status), info

    def step(self, observation, forecast):
        """The command for the next sampling period: the QP's first move, clipped [-]."""
        if not self.fast:
            return self._step_reference(observation, forecast)
        s = self.settings
        p = self.horizon
        d = forecast.temp_out
        if type(d) is not np.ndarray or d.dtype != np.float64 or d.ndim != 1 or d.size <= p:
            d = np.asarray(d[: p + 1], dtype=float)
            if d.size < p + 1:  # a short forecast: hold its last value
                d = np.concatenate([d, np.full(p + 1 - d.size, d[-1])])
        start = _clock()
        u_prev = self._u_prev = float(observation.get("command", self._u_prev))
        command = self._command
        command[0] = u_prev
        xa = self._estimator.update_fast(observation["temp_in"], command, d[0])
        free0 = qp_data(xa, d, u_prev, *self._qp_args)
        solver = self._solver
        solver.update(f=self._f, bupper=self._upper_now, sense=self._cold)
        z, _, status, info = solver.solve()
        moves = z.tolist()
        status = int(status)
        if status >= 1:
            u = min(max(moves[0], s.mv_min), s.mv_max)
            slack = moves[-1]
        else:  # solver failure: hold the last move, record it
            u, slack = u_prev if u_prev > 0 else s.mv_min, math.nan
        elapsed = _clock() - start
        predicted = free0
        for gain, move in zip(self._suv0, moves, strict=False):
            predicted += gain * move
        self._info = {
            "qp_status": float(status),
            "slack": slack if math.isfinite(slack) else 0.0,
            "iterations": float(info.get("iterations", 0)) if isinstance(info, dict) else 0.0,
            "predicted": predicted,
            "disturbance": float(xa[self._n]),
            "solve_us": 1e6 * elapsed,
        }
        return float(u)

    def _step_reference(self, observation, forecast):
        """:meth:`step` in numpy through :meth:`estimate`, :meth:`qp` and ``daqp.solve``."""
        s = self.settings
        p = s.prediction_horizon
        d = np.asarray(forecast.temp_out[: p + 1], dtype=float)
        if d.size < p + 1:  # a short forecast: hold its last value
            d = np.concatenate([d, np.full(p + 1 - d.size, d[-1])])
        start = _time.perf_counter()
        xa = self.estimate(observation, float(d[0]))
        reference = np.full(p, s.setpoint)
        z, status, info = self.optimal_moves(xa, d, reference, self._u_prev)
        if status >= 1:
            u = float(min(max(z[0], s.mv_min), s.mv_max))
            slack = float(z[-1])
        else:  # solver failure: hold the last move, record it
            u, slack = self._u_prev if self._u_prev > 0 else s.mv_min, float("nan")
        elapsed = _time.perf_counter() - start
        n = self._n
        predicted = float(self._sx[0] @ xa[:n] + self._sd[0] @ d + xa[n] + self._suv[0] @ z[:-1])
        self._info = {
            "qp_status": float(status),
            "slack": 0.0 if not np.isfinite(slack) else slack,
            "iterations": float(info.get("iterations", 0)) if isinstance(info, dict) else 0.0,
            "predicted": predicted,
            "disturbance": float(xa[n]),
            "solve_us": 1e6 * elapsed,
        }
        return u

    def info(self):
        """The last step's signals: QP status, slack, prediction, disturbance, solve time."""
        return dict(self._info)


def _check_model(model, settings: MpcSettings) -> None:
    if not isinstance(model, StateSpaceModel):
        raise ConfigError(
            "the MPC needs a StateSpaceModel designed on its plant (hvaclab.design.mpc_model)"
        )
    if "temp_in" not in model.output_names:
        raise ModelFileError(
            f"the MPC model has no temp_in output (outputs: {model.output_names})"
        )
    if len(model.input_names) != 1 or len(model.disturbance_names) != 1:
        raise ModelFileError(
            "the MPC model must have one manipulated input (the compressor command) and one "
            f"disturbance (the outdoor temperature); it has inputs {model.input_names} and "
            f"disturbances {model.disturbance_names}"
        )
    if model.input_names[0] not in ("speed", "command"):
        raise ModelFileError(
            f"the MPC model's manipulated input is {model.input_names[0]!r}; expected 'speed'"
        )
    if model.disturbance_names[0] != "temp_out":
        raise ModelFileError(
            f"the MPC model's disturbance is {model.disturbance_names[0]!r}; expected 'temp_out'"
        )
    if abs(model.sample_time - settings.sample_time) > 1e-9:
        raise ConfigError(
            f"the model was identified at {model.sample_time:g} s but the MPC samples at "
            f"{settings.sample_time:g} s"
        )
    check_stable(model, "the MPC", settings.allow_unstable)


def with_command_min(settings, name: str, model: StateSpaceModel, who: str):
    """
    ``settings`` with its smallest running command ``name`` set.

    The one given, else the model's (the first manipulated input's
    :attr:`~StateSpaceModel.input_min`).

    Raises
    ------
    ConfigError
        If neither gives one.
    """
    if getattr(settings, name) is not None:
        return settings
    if model.input_min is None:
        alias = "" if name == "command_min" else " (make(..., command_min=...))"
        raise ConfigError(
            f"{who} needs the unit's smallest running command: its model records none "
            f"(input_min), so set {name}=...{alias}; "
            "hvaclab.design.build(controller_id, plant) passes the plant's"
        )
    return replace(settings, **{name: model.input_min[0]})


def check_stable(model: StateSpaceModel, who: str, allow_unstable: bool) -> None:
    """A ConfigError for a prediction model with a pole on or outside the unit circle."""
    if allow_unstable or model.is_stable():
        return
    raise ConfigError(
        f"{who}'s prediction model is unstable (largest pole modulus {model.pole_max():.4f} "
        ">= 1) although every output it predicts is stable; identify a stable model, or set "
        "allow_unstable = true to use it anyway"
    )
