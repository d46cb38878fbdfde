"""
A controller of each mode and a changeover: one controller that heats and cools.

:class:`YearRound` holds one controller per mode (each built for its season's band and, for a
model-based one, on its mode's model) and a changeover (:mod:`hvaclab.control.changeover`).
Each period the changeover picks the mode, the mode's controller gives the command, and
:meth:`YearRound.mode` tells the closed loop the mode to run the unit in. A model-based
controller of the other mode is stepped too (``track_inactive``), with an observation of its own
actuator stopped (``command`` 0, ``running`` False): its Kalman filter follows the house while it
waits, and the other mode's heat is, to it, a disturbance. A model-free one (On-Off, a PI) is
left alone while it waits and starts afresh (reset) when its mode comes: its state is a switch
and an integrator, both off by then, and stepping it would cost the year's run a quarter of its
controller time for nothing.
"""

from __future__ import annotations

from collections.abc import Mapping

from hvaclab.control.base import Controller, command_min_of
from hvaclab.control.changeover import UNIT_MODES, Changeover, ScheduleChangeover
from hvaclab.errors import ConfigError
from hvaclab.observation import Observation

__all__ = ["YearRound"]


class YearRound(Controller):
    """
    One controller per mode and a changeover between them.

    Parameters
    ----------
    controllers : mapping of str to Controller
        The controller of each mode (``"heat"``, ``"cool"``, or both), sharing an id and a
        sampling period.
    changeover : Changeover or ScheduleChangeover
        Chooses the mode each period (with one controller, usually a schedule of its mode).
    track_inactive : bool, default True
        Step the waiting mode's controller too (an estimator to keep up); False: reset it when
        its mode comes instead.
    """

    def __init__(
        self,
        controllers: Mapping[str, Controller],
        changeover: Changeover | ScheduleChangeover,
        *,
        track_inactive: bool = True,
    ):
        if not controllers or not set(controllers) <= set(UNIT_MODES):
            raise ConfigError(f"YearRound needs controllers for some of {UNIT_MODES}")
        for inner in controllers.values():
            if not isinstance(inner, Controller):
                raise ConfigError("YearRound's controllers must follow the Controller protocol")
        ids = {c.id for c in controllers.values()}
        periods = {float(c.sample_time) for c in controllers.values()}
        if len(periods) != 1:
            raise ConfigError(f"YearRound's controllers sample at different periods {periods}")
        if not isinstance(changeover, Changeover | ScheduleChangeover):
            raise ConfigError("YearRound needs a Changeover or a ScheduleChangeover")
        self.controllers = dict(controllers)
        self.changeover = changeover
        self.track_inactive = bool(track_inactive)
        self.id = ids.pop() if len(ids) == 1 else "+".join(sorted(ids))
        self.sample_time = periods.pop()
        #: The cooling controller, else the heating one (what provenance and the smallest
        #: command are read from, as of a wrapper's ``inner``).
        self.inner = self.controllers.get("cool", self.controllers.get("heat"))
        self.reset()

    @property
    def horizon(self) -> int:  # type: ignore[override]
        """Forecast steps wanted at the next call: the most any mode's controller wants.

        A day-ahead planner's changes from call to call.
        """
        return max(c.horizon for c in self.controllers.values())

    @property
    def reads_home(self) -> bool:
        """Whether a mode's controller reads the home (then all get the home's forecast)."""
        return any(getattr(c, "reads_home", False) for c in self.controllers.values())

    def battery_setpoint(self) -> float | None:
        """The battery power the active mode's controller asks for [W].

        None: the home's self-consumption rule.
        """
        ask = getattr(self.controllers.get(self.mode()), "battery_setpoint", None)
        return ask() if callable(ask) else None

    @property
    def command_min(self) -> float | None:
        """The smallest running command of the mode controllers [-] (the largest of theirs)."""
        values = [command_min_of(c) for c in self.controllers.values()]
        known = [v for v in values if v is not None]
        return max(known) if known else None

    def reset(self, *, seed=None):
        """Reset every mode's controller and the changeover."""
        for inner in self.controllers.values():
            inner.reset(seed=seed)
        self.changeover.reset()
        self._seed = seed
        self._mode: str | None = None
        self._info: dict[str, float] = {}

    def step(self, observation, forecast):
        """The command of the mode the changeover picks [-] (:meth:`mode` gives the mode)."""
        mode = self.changeover.update(observation)
        if mode not in self.controllers:  # a schedule of a mode this unit has no controller for
            raise ConfigError(f"the changeover asks for {mode!r}; the controllers are "
                              f"{sorted(self.controllers)}")  # fmt: skip
        if not self.track_inactive and mode != self._mode and self._mode is not None:
            self.controllers[mode].reset(seed=self._seed)  # its mode comes: a fresh start
        stopped = None
        command = 0.0
        for name, inner in self.controllers.items():
            if name != mode and not self.track_inactive:
                continue
            seen = observation
            if name != observation.get("mode", "cool") or name != mode:
                if stopped is None:
                    stopped = _stopped(observation)
                seen = stopped
            value = inner.step(seen, forecast)
            if name == mode:
                command = value
                self._info = {**inner.info(), "heating": 1.0 if mode == "heat" else 0.0,
                              "changeovers": float(self.changeover.changes)}  # fmt: skip
        self._mode = mode
        return command

    def mode(self) -> str:
        """The mode of the last command: ``"heat"`` or ``"cool"``."""
        return self._mode if self._mode is not None else next(iter(self.controllers))

    def info(self):
        """The active controller's signals, ``heating`` (1 heating, 0 cooling) and the changes."""
        return dict(self._info)


def _stopped(observation):
    """The observation as a controller whose actuator did not run sees it."""
    if isinstance(observation, Observation):  # built directly: dataclasses.replace is slow
        o = observation
        return Observation(o.time, o.temp_in, o.hum_ratio_in, o.temp_out, o.power_elec, 0.0,
                           False, 0.0, o.mode, o.defrost)  # fmt: skip
    return {**dict(observation), "command": 0.0, "running": False, "speed": 0.0}
