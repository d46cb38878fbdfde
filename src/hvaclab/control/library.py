"""The built-in controllers, registered by id (importing this module registers them)."""

from __future__ import annotations

from hvaclab.control.base import register
from hvaclab.control.classical import PI, GradientShutdown, OnOff


def _pi_variable(**settings):
    return PI(variable_setpoint=True, **settings)


def _pi_variable_gradient(delta: float = 1.0, **settings):
    band = settings.get("band")
    return GradientShutdown(PI(variable_setpoint=True, **settings), delta=delta, band=band)


register("on-off", OnOff)
register("pi-hysteresis", PI)
register("pi-variable-setpoint", _pi_variable)
register("pi-variable-setpoint-gradient", _pi_variable_gradient)


def _mpc(**settings):
    from hvaclab.control.mpc import make_mpc

    return make_mpc(**settings)


def _mpc_gradient(delta: float = 1.0, **settings):
    from hvaclab.control.mpc import make_mpc

    return GradientShutdown(make_mpc(**settings), delta=delta, band=settings.get("band"))


register("mpc", _mpc)
register("mpc-gradient", _mpc_gradient)


def _mpc_economic(**settings):
    from hvaclab.control.economic import make_economic

    return make_economic(**settings)


register("mpc-economic", _mpc_economic)
