"""
``tou-precool``: the rule-based baseline of price-aware control, a PI that pre-cools.

What a smart thermostat's time-of-use or SG-Ready mode does. A PI with hysteresis (the study's
``pi-hysteresis``) whose set-point drops by ``shift`` in the ``precool_hours`` before an
expensive period (a price in the upper ``1 - threshold`` of the range the forecast shows over
``lookahead_hours``) and while the PV covers more than the base load by ``pv_surplus``: the
building's mass stores the cooling bought cheap (or made by the sun) and coasts through the peak
at the normal set-point. In a demand-response window the receiver holds, it stays off unless the
room passes the band's upper limit by ``shed_tolerance`` (a shift window is pre-cooled for, as
an expensive period). The battery follows its own self-consumption rule.

Mode-agnostic in form: the shift's sign is the mode's (pre-cooling lowers the set-point,
pre-heating will raise it once the unit heats); the unit is cooling-only today.
"""

from __future__ import annotations

import math

import numpy as np

from hvaclab.comfort import default_band
from hvaclab.control.base import ComfortBand, Controller
from hvaclab.control.classical import DEFAULT_KP, DEFAULT_TI, PI, check_mode
from hvaclab.home.forecast import EVENT_SHED, EVENT_SHIFT, home_of
from hvaclab.ranges import check_number, check_positive
from hvaclab.units import SECONDS_PER_HOUR

__all__ = ["PreCool"]

#: The sign of the set-point shift in each mode: pre-cooling lowers it, pre-heating raises it.
SHIFT_SIGN = {"cool": -1.0, "heat": 1.0}


class PreCool(Controller):
    """
    A PI with hysteresis that pre-cools before expensive periods (see the module notes).

    Parameters
    ----------
    setpoint, hysteresis, kp, ti, sample_time, command_min, band
        The PI's (:class:`~hvaclab.control.classical.PI`).
    shift : float, default 1.5
        How far the set-point moves while pre-cooling (within the band). [K]
    precool_hours : float, default 3
        How long before an expensive period it pre-cools. [h]
    lookahead_hours : float, default 12
        The forecast it judges prices on. [h]
    threshold : float, default 0.5
        A price above ``low + threshold * (high - low)`` of the look-ahead is expensive. [-]
    pv_surplus : float, default 800
        PV power above the base load from which it pre-cools on the sun. [W]
    shed_tolerance : float, default 0.5
        How far above the band's upper limit it lets the room go in a demand-response
        window before it runs. [K]
    mode : {"cool", "heat"}, default "cool"
        The unit's mode: heating, it pre-heats (the set-point raised, within the band) and a
        demand-response window lets the room fall below the band's lower limit.
    """

    id = "tou-precool"
    reads_home = True

    def __init__(
        self,
        setpoint: float | None = None,
        hysteresis: float = 1.0,
        kp: float = DEFAULT_KP,
        ti: float = DEFAULT_TI,
        sample_time: float = 60.0,
        command_min: float | None = None,
        band: ComfortBand | None = None,
        shift: float = 1.5,
        precool_hours: float = 3.0,
        lookahead_hours: float = 12.0,
        threshold: float = 0.5,
        pv_surplus: float = 800.0,
        shed_tolerance: float = 0.5,
        mode: str = "cool",
    ):
        self.action = check_mode(mode)
        self.band = band or default_band()
        self.inner = PI(setpoint, hysteresis, kp, ti, sample_time, command_min, band=self.band,
                        mode=self.action)  # fmt: skip
        self.sample_time = self.inner.sample_time
        self.command_min = self.inner.command_min
        self.shift = check_number(shift, "tou-precool.shift", 0.0, 5.0)
        self.precool_hours = check_number(precool_hours, "tou-precool.precool_hours", 0.0, 24.0)
        self.lookahead_hours = check_positive("tou-precool.lookahead_hours", lookahead_hours)
        self.threshold = check_number(threshold, "tou-precool.threshold", 0.0, 1.0)
        self.pv_surplus = check_number(pv_surplus, "tou-precool.pv_surplus", 0.0)
        self.shed_tolerance = check_number(shed_tolerance, "tou-precool.shed_tolerance", 0.0)
        self.horizon = max(
            1, math.ceil(self.lookahead_hours * SECONDS_PER_HOUR / self.sample_time)
        )
        sign = SHIFT_SIGN[self.action]
        self._normal = self.inner.setpoint
        shifted = self._normal + sign * self.shift
        if self.action == "cool":  # the PI switches off at the set-point less its hysteresis
            self._precool = max(shifted, self.band.lower + self.inner.hysteresis)
        else:
            self._precool = min(shifted, self.band.upper - self.inner.hysteresis)
        self.reset()

    def reset(self, *, seed=None):
        """Reset the PI; no pre-cooling, no demand-response window."""
        self.inner.reset(seed=seed)
        self._state = 0.0

    def _wants_precool(self, home) -> bool:
        price = np.asarray(home.price_import, dtype=float)
        points = max(1, round(self.precool_hours * SECONDS_PER_HOUR / home.step))
        low, high = float(price.min()), float(price.max())
        expensive = price > low + self.threshold * (high - low) if high - low > 1e-3 * abs(
            high
        ) else np.zeros(price.size, dtype=bool)  # fmt: skip
        expensive |= home.event == EVENT_SHIFT
        if expensive[0]:
            return False  # in the expensive period itself: coast at the normal set-point
        if expensive[1 : points + 1].any():
            return True
        surplus = home.power_pv[0] - home.power_base[0]
        return bool(self.pv_surplus > 0 and surplus > self.pv_surplus)

    def step(self, observation, forecast):
        """The PI's command at the set-point the prices and PV call for (off when shedding) [-]."""
        home = home_of(forecast)
        self._state = 0.0
        self.inner.setpoint = self._normal
        if home is not None:
            if home.event[0] in (EVENT_SHED, EVENT_SHIFT):
                self._state = 2.0
            elif self._wants_precool(home):
                self._state = 1.0
                self.inner.setpoint = self._precool
        u = self.inner.step(observation, forecast)
        if self._state == 2.0 and self._sheddable(observation["temp_in"]):
            return 0.0
        return u

    def _sheddable(self, temp_in: float) -> bool:
        """Whether a demand-response window may keep the unit off at this temperature."""
        if self.action == "cool":
            return temp_in <= self.band.upper + self.shed_tolerance
        return temp_in >= self.band.lower - self.shed_tolerance

    def info(self):
        """The PI's signals and the rule's state: 0 normal, 1 pre-cooling, 2 shedding."""
        return {**self.inner.info(), "precool": self._state}
