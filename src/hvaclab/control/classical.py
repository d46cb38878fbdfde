"""
Classical controllers of the study (seed section 4): On-Off with hysteresis, and PI.

The PI has a fixed or a variable set-point, a minimum speed and switch-off below the band.
Each also heats (``mode="heat"``): the same rules mirrored about the set-point, which then
follows the heating band's lower limit (the study's cooling controllers follow its upper).
"""

from __future__ import annotations

import math

from hvaclab.comfort import default_band
from hvaclab.control.base import ComfortBand, Controller, controller_mode
from hvaclab.control.changeover import UNIT_MODES
from hvaclab.errors import ConfigError
from hvaclab.ranges import check_positive, is_number

#: PI gains tuned on the default plant by SIMC with a 600 s closed-loop time constant
#: (:func:`hvaclab.design.tune_pi`: step 0.5 -> 0.7 at 35 °C, FOPDT fit over the first
#: hour: gain -3.63 K, time constant 2021 s, dead time 45 s plus half a 60 s sample).
DEFAULT_KP = 0.82
"""Proportional gain. [1/K]"""
DEFAULT_TI = 2020.0
"""Integral time. [s]"""


def check_mode(mode: object) -> str:
    """A controller's mode, ``"cool"`` or ``"heat"`` (a :class:`ConfigError` otherwise)."""
    if mode not in UNIT_MODES:
        raise ConfigError(f"mode {mode!r}: a controller cools or heats ('cool' or 'heat')")
    return str(mode)


def band_setpoint(
    setpoint: float | None, band: ComfortBand, hysteresis: float, mode: str = "cool"
) -> float:
    """
    A thermostat's set-point [°C].

    The one given, or, cooling, the band's upper limit minus the hysteresis (the unit then
    switches on at the upper limit); heating, its lower limit plus the hysteresis.
    """
    if setpoint is None:
        value = band.upper - hysteresis if mode == "cool" else band.lower + hysteresis
    else:
        value = setpoint
    if not is_number(value):
        raise ConfigError(f"setpoint {value!r} °C must be a finite number")
    if not 10.0 <= value <= 35.0:
        raise ConfigError(f"setpoint {value:g} °C is outside 10..35 °C")
    return float(value)


class OnOff(Controller):
    """
    On-Off thermostat: full speed above the hysteresis band around the set-point, off below it.

    Cooling, full speed above ``setpoint + hysteresis``, off below ``setpoint - hysteresis``,
    unchanged in between; heating, full speed below ``setpoint - hysteresis`` and off above
    ``setpoint + hysteresis``.

    Parameters
    ----------
    setpoint : float, optional
        Set-point (default: cooling, the comfort band's upper limit minus the hysteresis, 26 °C
        for the study's 24-27 °C; heating, its lower limit plus the hysteresis). [°C]
    hysteresis : float, default 1
        Half-width of the band. [K]
    sample_time : float, default 60
        Thermostat sampling period. [s]
    band : ComfortBand, optional
        The comfort band the default set-point derives from (default: the study's).
    mode : {"cool", "heat"}, default "cool"
        Whether it cools or heats.
    """

    id = "on-off"

    def __init__(
        self,
        setpoint: float | None = None,
        hysteresis: float = 1.0,
        sample_time: float = 60.0,
        band: ComfortBand | None = None,
        mode: str = "cool",
    ):
        self.action = check_mode(mode)
        self.hysteresis = check_positive("hysteresis", hysteresis)
        self.band = band or default_band()
        self.setpoint = band_setpoint(setpoint, self.band, self.hysteresis, self.action)
        self.sample_time = check_positive("sample_time", sample_time)
        self.reset()

    def reset(self, *, seed=None):
        """Switch the unit off (the thermostat's state)."""
        self._on = False

    def step(self, observation, forecast):
        """The command for the next period [-].

        1 beyond the band on the mode's side, 0 beyond it on the other, unchanged in between.
        """
        error = observation["temp_in"] - self.setpoint
        if self.action == "heat":
            error = -error
        if error > self.hysteresis:
            self._on = True
        elif error < -self.hysteresis:
            self._on = False
        return 1.0 if self._on else 0.0

    def mode(self) -> str:
        """The mode it runs the unit in (``"cool"`` or ``"heat"``)."""
        return self.action

    def info(self):
        """The set-point [°C] and whether the unit is on (1 or 0)."""
        return {"setpoint": self.setpoint, "on": float(self._on)}


class PI(Controller):
    r"""
    PI speed control with minimum speed, anti-windup, and switch-off below the band.

    While on, the command is :math:`u = K_p (e + \frac{1}{T_i}\int e\,dt)` with
    :math:`e = T_{in} - T_{sp}` (heating: :math:`e = T_{sp} - T_{in}`), clipped to
    [``command_min``, 1]; the integrator stops when the output saturates in the direction of
    the error (conditional integration). The unit switches off when the error falls below
    ``-hysteresis`` (cooling, the indoor temperature below ``setpoint - hysteresis``) and back
    on above ``hysteresis``; on restart the integrator is set so the command starts at the
    minimum (bumpless).

    Parameters
    ----------
    setpoint : float, optional
        Fixed set-point (default: cooling, the comfort band's upper limit minus the hysteresis,
        26 °C for the study's 24-27 °C; heating, its lower limit plus the hysteresis). [°C]
    hysteresis : float, default 1
        Switch-off and switch-on distance from the set-point. [K]
    kp : float
        Proportional gain. [1/K]
    ti : float
        Integral time. [s]
    sample_time : float, default 60
        [s]
    command_min : float
        The unit's smallest running command, required (:func:`hvaclab.design.build` passes
        the plant's; a PI has no model to take it from). [-]
    variable_setpoint : bool, default False
        If True the set-point is ``temp_out - offset`` clipped to the comfort band (seed
        section 4.3; heating, ``temp_out + offset``) instead of ``setpoint``.
    offset : float, default 5
        Difference between outdoor temperature and the variable set-point. [K]
    band : ComfortBand, optional
        Clipping range of the variable set-point, and the band the default fixed set-point
        derives from (default: the study's).
    mode : {"cool", "heat"}, default "cool"
        Whether it cools or heats.
    """

    id = "pi-hysteresis"

    def __init__(
        self,
        setpoint: float | None = None,
        hysteresis: float = 1.0,
        kp: float = DEFAULT_KP,
        ti: float = DEFAULT_TI,
        sample_time: float = 60.0,
        command_min: float | None = None,
        variable_setpoint: bool = False,
        offset: float = 5.0,
        band: ComfortBand | None = None,
        mode: str = "cool",
    ):
        self.action = check_mode(mode)
        self._sign = 1.0 if self.action == "cool" else -1.0
        self.hysteresis = check_positive("hysteresis", hysteresis)
        self.band = band or default_band()
        self.setpoint = band_setpoint(setpoint, self.band, self.hysteresis, self.action)
        self.kp = check_positive("kp", kp)
        self.ti = check_positive("ti", ti)
        self.sample_time = check_positive("sample_time", sample_time)
        self.variable_setpoint = bool(variable_setpoint)
        if self.variable_setpoint:
            self.id = "pi-variable-setpoint"
        if command_min is None:
            raise ConfigError(
                f"{self.id} needs the unit's smallest running command: command_min=..., which "
                "hvaclab.design.build(controller_id, plant) passes from the plant"
            )
        self.command_min = check_positive("command_min", command_min)
        self.offset = float(offset)
        self.reset()

    def reset(self, *, seed=None):
        """Forget the integrator and switch the unit off."""
        self._integral = 0.0
        self._on = False
        self._sp = self.setpoint
        self._u = 0.0

    def current_setpoint(self, observation) -> float:
        """The set-point now [°C].

        Fixed, or outdoor minus the offset (heating: plus) clipped to the band.
        """
        if not self.variable_setpoint:
            return self.setpoint
        target = observation["temp_out"] - self._sign * self.offset
        return min(max(target, self.band.lower), self.band.upper)

    def step(self, observation, forecast):
        """The command for the next period: the PI's output while on, 0 while off [-]."""
        sp = self._sp = self.current_setpoint(observation)
        error = self._sign * (observation["temp_in"] - sp)
        if self._on and error < -self.hysteresis:
            self._on = False
        elif not self._on and error > self.hysteresis:
            self._on = True
            self._integral = self.command_min - self.kp * error  # bumpless restart
        if not self._on:
            self._u = 0.0
            return 0.0
        u = self.kp * error + self._integral
        saturated_high = u >= 1.0 and error > 0.0
        saturated_low = u <= self.command_min and error < 0.0
        if not (saturated_high or saturated_low):
            self._integral += self.kp * self.sample_time / self.ti * error
        u = self.kp * error + self._integral
        self._u = float(min(max(u, self.command_min), 1.0))
        if not math.isfinite(self._u):  # pragma: no cover - guarded by the settings checks
            self._u = self.command_min
        return self._u

    def info(self):
        """The set-point [°C], whether the unit is on (1 or 0) and the integrator's value [-]."""
        return {"setpoint": self._sp, "on": float(self._on), "integral": self._integral}

    def mode(self) -> str:
        """The mode it runs the unit in (``"cool"`` or ``"heat"``)."""
        return self.action


class GradientShutdown(Controller):
    r"""
    The study's gradient rule around any controller ("free cooling").

    It forces the unit off when the outdoor temperature is falling and near the comfort band's
    upper limit.

    Each step the wrapped controller runs as usual (its state stays consistent); its command
    is replaced by 0 when :math:`T_{out}(t + T_s) - T_{out}(t) < 0` according to the forecast
    and :math:`T_{out}(t) - T_{upper} \le \delta`. Around a heating controller the rule is
    mirrored ("free heating"): off when the outdoor temperature is rising and
    :math:`T_{lower} - T_{out}(t) \le \delta`.

    Parameters
    ----------
    inner : Controller
        The wrapped controller.
    delta : float, default 1
        Distance above the band's upper limit within which the rule acts. [K]
    band : ComfortBand, optional
        Comfort band (its upper limit; heating, its lower).
    mode : {"cool", "heat"}, optional
        The wrapped controller's mode (default: the one it gives, else cooling).
    """

    def __init__(
        self,
        inner: Controller,
        delta: float = 1.0,
        band: ComfortBand | None = None,
        mode: str | None = None,
    ):
        if not isinstance(inner, Controller):
            raise ConfigError("GradientShutdown wraps a Controller")
        self.action = check_mode(mode if mode is not None else controller_mode(inner) or "cool")
        self.inner = inner
        self.delta = check_positive("delta", delta, allow_zero=True)
        self.band = band or default_band()
        self.id = f"{inner.id}-gradient"
        self.sample_time = inner.sample_time
        self.horizon = max(1, inner.horizon)
        self.reset()

    def reset(self, *, seed=None):
        """Reset the wrapped controller and clear the shutdown flag."""
        self.inner.reset(seed=seed)
        self._shutdown = False

    def step(self, observation, forecast):
        """The wrapped controller's command, or 0 while the rule shuts the unit down [-]."""
        u = self.inner.step(observation, forecast)
        if self.action == "cool":
            falling = forecast.temp_out[1] - forecast.temp_out[0] < 0.0
            near = forecast.temp_out[0] - self.band.upper <= self.delta
            self._shutdown = bool(falling and near)
        else:
            rising = forecast.temp_out[1] - forecast.temp_out[0] > 0.0
            near = self.band.lower - forecast.temp_out[0] <= self.delta
            self._shutdown = bool(rising and near)
        return 0.0 if self._shutdown else u

    def mode(self) -> str:
        """The mode it runs the unit in (the wrapped controller's)."""
        return self.action

    def info(self):
        """The wrapped controller's signals and the shutdown flag (1 or 0)."""
        return {**self.inner.info(), "shutdown": float(self._shutdown)}
