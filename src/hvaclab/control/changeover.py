"""
Mode changeover of a unit that heats and cools: when it heats, when it cools.

A reversible unit's four-way valve sets its mode; the controllers of each mode decide whether
it runs. :class:`Changeover` decides the mode from the indoor temperature, as the "auto" mode
of a split unit's thermostat does: heating below the middle of the year's band less half a
deadband, cooling above it plus half the deadband, the mode held in between and for at least
a minimum time after each change (a change of mode stops a running compressor, and a unit that
flips between heating and cooling within minutes wastes both). :class:`ScheduleChangeover`
follows a fixed schedule instead (a heating-only season is the schedule ``[(0, "heat")]``).

Both read only the observation (its ``time`` [s] and ``temp_in`` [°C]) and have the same small
interface: ``reset()``, ``update(observation) -> mode``, ``mode`` and ``changes``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

from hvaclab.comfort import ComfortBand
from hvaclab.errors import ConfigError
from hvaclab.observation import Observation
from hvaclab.ranges import is_number

__all__ = [
    "UNIT_MODES",
    "Changeover",
    "ChangeoverSettings",
    "ScheduleChangeover",
    "check_modes",
]

#: The unit's modes a controller can run it in.
UNIT_MODES = ("cool", "heat")
#: The two modes by name (a mode, not a fragment of a controller id such as tou-pre*cool*).
COOL, HEAT = UNIT_MODES


def check_modes(modes: object, where: str = "modes") -> tuple[str, ...]:
    """
    The modes of a run as a tuple in the order ``("heat", "cool")``.

    Parameters
    ----------
    modes : sequence of str or str
        ``"cool"``, ``"heat"``, both (``"heat,cool"`` or a sequence).
    where : str
        How messages name the value.

    Raises
    ------
    ConfigError
        For an empty, unknown or repeated mode.
    """
    names = modes.split(",") if isinstance(modes, str) else modes
    if not isinstance(names, Sequence) or isinstance(names, bytes):
        raise ConfigError(f"{where} {modes!r}: expected cool, heat or heat,cool")
    names = [str(n).strip() for n in names]
    if not names or any(n not in UNIT_MODES for n in names) or len(set(names)) != len(names):
        raise ConfigError(f"{where} {modes!r}: expected cool, heat or heat,cool")
    return tuple(m for m in ("heat", "cool") if m in names)


@dataclass(frozen=True)
class ChangeoverSettings:
    """Settings of the indoor-temperature changeover (:class:`Changeover`)."""

    deadband: float = 2.0
    """Width of the indoor temperatures around the year band's middle in which the mode is held:
    the unit changes to heating half of it below the middle, to cooling half of it above. [K]"""
    min_hours: float = 1.0
    """Shortest time between two changes of mode. [h]"""

    def __post_init__(self) -> None:
        if not is_number(self.deadband) or self.deadband <= 0.0:
            raise ConfigError(f"changeover deadband {self.deadband!r} K must be a positive number")
        if not is_number(self.min_hours) or self.min_hours < 0.0:
            raise ConfigError(f"changeover min_hours {self.min_hours!r} h must be a number >= 0")

    def to_dict(self) -> dict[str, float]:
        """For ``kpis.json``."""
        return {"deadband": float(self.deadband), "min_hours": float(self.min_hours)}


class Changeover:
    r"""
    The mode from the indoor temperature, with a deadband and a minimum time between changes.

    Parameters
    ----------
    heating, cooling : ComfortBand
        The season bands; the mode changes around the middle of the heating band's lower limit
        and the cooling band's upper limit.
    settings : ChangeoverSettings, optional
        Deadband and minimum time (default 2 K, 1 h).

    Notes
    -----
    With the middle :math:`T_m`, the deadband :math:`d` and the time since the last change
    :math:`\tau`: heating when :math:`T_{in} < T_m - d/2`, cooling when
    :math:`T_{in} > T_m + d/2`, the mode held otherwise and while :math:`\tau` is below the
    minimum time. The first call chooses by :math:`T_{in} < T_m` without waiting.

    Raises
    ------
    ConfigError
        If the deadband does not fit inside the year's band.
    """

    def __init__(
        self,
        heating: ComfortBand,
        cooling: ComfortBand,
        settings: ChangeoverSettings | None = None,
    ):
        self.settings = settings if settings is not None else ChangeoverSettings()
        if not isinstance(self.settings, ChangeoverSettings):
            raise ConfigError("Changeover settings must be a ChangeoverSettings")
        self.middle = 0.5 * (heating.lower + cooling.upper)
        width = cooling.upper - heating.lower
        if self.settings.deadband >= width:
            raise ConfigError(
                f"changeover deadband {self.settings.deadband:g} K must be narrower than the "
                f"year's band {heating.lower:g}-{cooling.upper:g} °C ({width:g} K)"
            )
        half = 0.5 * self.settings.deadband
        self.heat_below = self.middle - half
        """Indoor temperature below which the unit changes to heating. [°C]"""
        self.cool_above = self.middle + half
        """Indoor temperature above which the unit changes to cooling. [°C]"""
        self.min_time = self.settings.min_hours * 3600.0
        self.reset()

    def reset(self) -> None:
        """No mode chosen yet; no change counted."""
        self.mode: str | None = None
        self.changes = 0
        self._held = 0.0  # time in the present mode [s]
        self._last = math.nan

    def update(self, observation: Observation) -> str:
        """The mode for the next period (``"heat"`` or ``"cool"``)."""
        t, temp = float(observation["time"]), float(observation["temp_in"])
        # Time in the mode accumulates over the calls; a clock that restarts (a run chained
        # from windows, each from 0) adds nothing for that call.
        if t > self._last:
            self._held += t - self._last
        self._last = t
        if self.mode is None:
            self.mode = "heat" if temp < self.middle else "cool"
            self._held = 0.0
            return self.mode
        if self._held < self.min_time - 1e-9:
            return self.mode
        wanted = self.mode
        if temp < self.heat_below:
            wanted = "heat"
        elif temp > self.cool_above:
            wanted = "cool"
        if wanted != self.mode:
            self.mode, self._held = wanted, 0.0
            self.changes += 1
        return self.mode


class ScheduleChangeover:
    """
    The mode from a schedule: ``[(time, mode), ...]``, each mode from its time on.

    Parameters
    ----------
    schedule : sequence of (float, str)
        Start times [s from the run's start, increasing, the first 0] and modes (``"heat"`` or
        ``"cool"``).
    """

    def __init__(self, schedule: Sequence[tuple[float, str]]):
        entries: list[tuple] = (
            [tuple(e) for e in schedule] if isinstance(schedule, Sequence) else []
        )
        if not entries or any(len(e) != 2 for e in entries):
            raise ConfigError("a changeover schedule is a non-empty list of (time, mode)")
        times: list = [e[0] for e in entries]
        if (
            not all(is_number(t) for t in times)
            or times[0] != 0
            or any(b <= a for a, b in itertools.pairwise(times))
        ):
            raise ConfigError(
                "a changeover schedule's times must be numbers of seconds, increasing from 0"
            )
        for _, mode in entries:
            if mode not in UNIT_MODES:
                raise ConfigError(f"changeover schedule mode {mode!r}: expected heat or cool")
        self.schedule = [(float(t), str(m)) for t, m in entries]
        self.reset()

    def reset(self) -> None:
        """Back to the schedule's start; no change counted."""
        self.mode: str | None = None
        self.changes = 0

    def update(self, observation: Observation) -> str:
        """The scheduled mode at the observation's time."""
        t = float(observation["time"])
        mode = self.schedule[0][1]
        for start, name in self.schedule:
            if start <= t + 1e-9:
                mode = name
        if self.mode is not None and mode != self.mode:
            self.changes += 1
        self.mode = mode
        return mode
