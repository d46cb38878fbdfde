r"""
PI tuning on a plant: a step test, a first-order-plus-dead-time fit, and the SIMC rules.

The default PI gains (:data:`hvaclab.control.classical.DEFAULT_KP`, ``DEFAULT_TI``) come from
:func:`tune_pi` on the default plant; the test suite re-runs it so that a change to the plant
that would detune the PI shows up. :func:`tune_pi` returns :class:`PIGains`; the controller is
built in a second call (``build("pi-hysteresis", plant, gains.settings())``, which also passes
the unit's smallest running command), as python-control's ``lqr`` returns gains that
``create_statefbk_iosystem`` then uses.

Procedure:

1. hold the command at ``u0`` for ``settle_hours`` under constant weather (35 °C, no sun) so the
   house settles, then step it by ``du`` and record the indoor air temperature for
   ``fit_hours``;
2. fit, over the first hour (the air node's dynamics, which a 10-minute loop sees),
   :math:`\Delta T(t) = K\,\Delta u\,(1 - e^{-(t-\theta)/\tau})` for :math:`t > \theta`
   (least squares on :math:`K, \tau, \theta`) to the response, minus the slow drift of the
   building mass extrapolated from before the step;
3. SIMC (Skogestad 2003): :math:`K_p = \tau / (|K| (\tau_c + \theta))`,
   :math:`T_i = \min(\tau, 4 (\tau_c + \theta))`, with the closed-loop time constant
   :math:`\tau_c` a design choice (600 s: smooth speed changes, a quarter of the air node's
   time constant).

References
----------
.. [1] S. Skogestad, "Simple analytic rules for model reduction and PID controller tuning",
   Journal of Process Control 13 (2003) 291-309.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from hvaclab.plant.plant import Plant
from hvaclab.plant.state import PlantState
from hvaclab.units import SECONDS_PER_HOUR
from hvaclab.weather import Weather

#: Closed-loop time constant of the default tuning. [s]
DEFAULT_TAU_C = 600.0


def constant_weather(temp_out: float = 35.0, hours: float = 72.0, hum_ratio: float = 0.0105):
    """A weather period with constant temperature and humidity and no sun (for step tests)."""
    index = pd.date_range("2023-07-15", periods=int(hours) + 1, freq="h", tz="Europe/Tirane")
    frame = pd.DataFrame(
        {
            "temp_out": temp_out,
            "hum_ratio_out": hum_ratio,
            "ghi": 0.0,
            "dni": 0.0,
            "dhi": 0.0,
            "pressure": 100_000.0,
        },
        index=index.rename("time"),
    )
    return Weather(frame, f"constant-{temp_out:g}C", 41.33, 19.82, 110.0, "synthetic: constant")


def step_response(
    u0: float = 0.5,
    du: float = 0.2,
    *,
    temp_out: float = 35.0,
    settle_hours: float = 48.0,
    fit_hours: float = 1.0,
    dt: float = 10.0,
    house=None,
    heat_pump=None,
):
    """
    Indoor air temperature response to a step of the compressor command.

    Returns
    -------
    t : ndarray
        Time since the step. [s]
    response : ndarray
        Change of the indoor air temperature, drift of the settling house removed. [K]
    """
    hours = settle_hours + fit_hours
    plant = Plant(
        house,
        heat_pump,
        constant_weather(temp_out, hours + 1.0),
        dt=dt,
        initial=PlantState(26.0, 26.0, 0.0105),
    )
    n = plant.n_steps
    k0 = round(settle_hours * SECONDS_PER_HOUR / dt)
    k1 = round(hours * SECONDS_PER_HOUR / dt)
    commands = np.full(n, u0)
    commands[k0:] = u0 + du
    temp = plant.run(commands).timeseries["temp_in"].to_numpy()
    t = np.arange(k1 - k0) * dt
    # The mass is still drifting slowly: extrapolate the last hour's slope before the step.
    window = int(SECONDS_PER_HOUR / dt)
    drift = (temp[k0] - temp[k0 - window]) / (window * dt)
    return t, temp[k0:k1] - temp[k0] - drift * t


def fit_fopdt(t, response, du):
    """
    Least-squares first-order-plus-dead-time fit of a step response.

    Returns
    -------
    gain : float
        Static gain. [K per unit command]
    tau : float
        Time constant. [s]
    dead_time : float
        Apparent dead time. [s]
    """

    def model(p):
        gain, tau, theta = p
        shifted = np.clip(t - theta, 0.0, None)
        return gain * du * (1.0 - np.exp(-shifted / tau)) - response

    guess = (response[-1] / du, t[-1] / 4.0, 60.0)
    fit = least_squares(model, guess, bounds=([-np.inf, 1.0, 0.0], [np.inf, 1e5, 3600.0]))
    gain, tau, theta = fit.x
    return float(gain), float(tau), float(theta)


def simc_pi(gain: float, tau: float, dead_time: float, tau_c: float = DEFAULT_TAU_C):
    """
    SIMC PI gains for a first-order-plus-dead-time process.

    Returns
    -------
    kp : float
        Proportional gain (for the error temp_in - setpoint of a cooling loop). [1/K]
    ti : float
        Integral time. [s]
    """
    kp = tau / (abs(gain) * (tau_c + dead_time))
    ti = min(tau, 4.0 * (tau_c + dead_time))
    return float(kp), float(ti)


@dataclass(frozen=True)
class PIGains:
    """The result of :func:`tune_pi`: the fitted process and the SIMC gains."""

    kp: float
    """Proportional gain (error temp_in - setpoint of a cooling loop). [1/K]"""
    ti: float
    """Integral time. [s]"""
    gain: float
    """Static gain of the fitted first-order-plus-dead-time process. [K per unit command]"""
    tau: float
    """Its time constant. [s]"""
    dead_time: float
    """Its apparent dead time (before the sampling's half period). [s]"""
    sample_time: float = 60.0
    """The PI's sampling period the gains were tuned for (it adds half a period of dead
    time). [s]"""

    def settings(self) -> dict[str, float]:
        """The gains as controller settings, with the period they were tuned for.

        For example ``build("pi-hysteresis", plant, gains.settings())``.
        """
        return {"kp": self.kp, "ti": self.ti, "sample_time": self.sample_time}


def tune_pi(
    plant: Plant | None = None,
    *,
    tau_c: float = DEFAULT_TAU_C,
    sample_time: float = 60.0,
    **step_kwargs,
) -> PIGains:
    """
    The whole procedure on a plant's house and unit: step test, FOPDT fit, SIMC.

    The step test runs the plant's house and unit under constant weather (35 °C, no sun; see
    :func:`step_response`) at the plant's step, not the plant's weather period. The
    controller's sampling adds half a period of effective dead time (zero-order hold).

    Parameters
    ----------
    plant : Plant, optional
        Whose house, unit and step to test (default: the default plant's).
    tau_c : float, default 600
        Closed-loop time constant. [s]
    sample_time : float, default 60
        The PI's sampling period. [s]
    **step_kwargs
        For :func:`step_response` (``u0``, ``du``, ``temp_out``, ``settle_hours``, ...).

    Returns
    -------
    PIGains
    """
    if plant is not None:
        step_kwargs.setdefault("house", plant.house)
        step_kwargs.setdefault("heat_pump", plant.heat_pump)
        step_kwargs.setdefault("dt", plant.dt)
    du = step_kwargs.get("du", 0.2)
    t, response = step_response(**step_kwargs)
    gain, tau, theta = fit_fopdt(t, response, du)
    kp, ti = simc_pi(gain, tau, theta + 0.5 * sample_time, tau_c)
    return PIGains(kp=kp, ti=ti, gain=gain, tau=tau, dead_time=theta, sample_time=sample_time)
