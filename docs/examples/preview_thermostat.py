"""
An example of a controller of your own: a thermostat that looks one period ahead with the model
the design stage identified on the plant (docs/custom-controller.md).

One module, one registry entry. The controller never sees the plant: it gets the measurements,
the forecast and, at construction, the model.
"""

from __future__ import annotations

import numpy as np

from hvaclab.control import Controller, ControllerSpec, register
from hvaclab.errors import ConfigError
from hvaclab.model import StateSpaceModel
from hvaclab.ranges import check_positive


class PreviewThermostat(Controller):
    """
    On at ``command`` when the model predicts the indoor temperature one period ahead above
    ``setpoint + hysteresis`` with the unit off; off when it predicts it below
    ``setpoint - hysteresis`` with the unit on.

    Parameters
    ----------
    model : StateSpaceModel
        Inputs (command), disturbances (outdoor temperature), ``temp_in`` among its outputs.
    setpoint : float, default 26
        [°C]
    hysteresis : float, default 0.5
        [K]
    command : float, default 0.6
        The command while on. [-]
    command_min : float, optional
        The unit's smallest running command (the run passes it; default: the model's, the
        range it was identified over). [-]
    """

    id = "preview-thermostat"

    def __init__(
        self,
        model: StateSpaceModel,
        setpoint: float = 26.0,
        hysteresis: float = 0.5,
        command: float = 0.6,
        command_min: float | None = None,
    ):
        self.model = model
        self.sample_time = model.sample_time
        self.horizon = 1
        self.setpoint = float(setpoint)
        self.hysteresis = check_positive("hysteresis", hysteresis)
        if command_min is None:  # the model's: the range it was identified over
            if model.input_min is None:
                raise ConfigError(
                    "preview-thermostat needs the unit's smallest running command: "
                    "command_min=..., which hvaclab.design.build(controller_id, plant) passes "
                    "from the plant"
                )
            command_min = model.input_min[0]
        self.command_min = check_positive("command_min", command_min)
        self.command = min(max(float(command), self.command_min), 1.0)
        self._row = model.output_names.index("temp_in")
        self.reset()

    def reset(self, *, seed=None):
        self._on = False
        self._x = np.zeros(self.model.n_states)
        self._predicted = 0.0

    def step(self, observation, forecast):
        m, row = self.model, self._row
        u_now = self.command if self._on else 0.0
        d_now = [forecast.temp_out[0]]
        # Anchor the model's output at the measurement (an output-offset estimate), then look
        # one period ahead with the unit as it is now.
        x_next, y_now = m.step(self._x, [u_now], d_now)
        offset = observation["temp_in"] - y_now[row]
        _, y_next = m.step(x_next, [u_now], [forecast.temp_out[1]])
        self._predicted = float(y_next[row] + offset)
        if self._predicted > self.setpoint + self.hysteresis:
            self._on = True
        elif self._predicted < self.setpoint - self.hysteresis:
            self._on = False
        self._x = x_next
        return self.command if self._on else 0.0

    def info(self):
        return {"predicted": self._predicted, "on": float(self._on)}


#: The registry entry: built from the model `hvaclab.design.mpc_model` identifies on the plant.
SPEC = ControllerSpec(
    "preview-thermostat",
    PreviewThermostat,
    design="mpc_model",
    forecast=True,
    summary="thermostat that acts on the model's one-period-ahead prediction",
)


def register_example() -> None:
    """Register the example (``hvaclab.control.make("preview-thermostat", design=model)``)."""
    register(SPEC)
