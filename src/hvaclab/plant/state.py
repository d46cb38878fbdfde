"""
The plant's state, so that windows of a long period chain exactly.

What a :class:`~hvaclab.plant.plant.Plant` starts from and what
:meth:`~hvaclab.plant.plant.Plant.state` returns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hvaclab.errors import ConfigError

#: The unit's modes: the four-way valve's two positions. (Off is a command of 0.)
MODES = ("cool", "heat")


@dataclass(frozen=True)
class PlantState:
    """
    Initial state of the plant.

    By default the house's slow variables only, the unit off and its coils at rest.

    The other fields carry the refrigerant side's state, so that a plant reset to
    :meth:`Plant.state` of another continues it exactly: consecutive windows of a long period
    chained this way give the run of one plant over the whole period.
    """

    temp_in: float = 26.0
    """Indoor air temperature. [°C]"""
    temp_mass: float = 26.0
    """Temperature of the building mass. [°C]"""
    hum_ratio_in: float | None = None
    """Indoor humidity ratio; ``None`` takes the outdoor value at the start. [kg/kg]"""
    speed_rps: float = 0.0
    """Compressor speed; 0: stopped. [rps]"""
    coil: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    """States of the coils' first-order lags: delivered sensible and latent cooling [W],
    condensate rate [kg/s], condenser rejection [W]."""
    off_time: float = math.inf
    """Time since the compressor last stopped (``inf``: never, the anti-short-cycle delay has
    passed). [s]"""
    starts: int = 0
    """Compressor starts so far."""
    power_elec: float | None = None
    """Electrical power over the step before, shown by the first observation; ``None``: the
    controls' standby power (unit off). [W]"""
    command: float = 0.0
    """Command applied over the step before, shown by the first observation. [-]"""
    mode: str = "cool"
    """The unit's mode, ``"cool"`` or ``"heat"`` (the four-way valve's position)."""
    frost_mass: float = 0.0
    """Frost on the outdoor coil. [kg]"""
    defrost: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    """A defrost under way: its energy still to deliver and at its start [J], the frost at its
    start [kg] and its time so far [s]; zeros when none is."""
    defrosts: int = 0
    """Defrosts so far."""
    migrated: float | None = None
    """Share of the capacity the refrigerant migrated off-cycle still takes (pumped back after a
    start); ``None``: as far as the time off has let it migrate (none while running). [-]"""
    coil_water: float = 0.0
    """Water held on the indoor coil (condensate not yet drained or evaporated). [kg]"""

    def __post_init__(self):
        for name in ("temp_in", "temp_mass"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not -30.0 <= value <= 60.0:
                raise ConfigError(f"initial.{name} = {value!r} is outside -30..60 °C")
        w = self.hum_ratio_in
        if w is not None and (not isinstance(w, int | float) or not 0.0 < w < 0.05):
            raise ConfigError(f"initial.hum_ratio_in = {w!r} is outside 0..0.05 kg/kg")

        def number(value) -> bool:
            return isinstance(value, int | float) and not isinstance(value, bool)

        if not (number(self.speed_rps) and 0.0 <= self.speed_rps < math.inf):
            raise ConfigError(f"initial.speed_rps = {self.speed_rps!r} must be finite and >= 0")
        coil = self.coil
        if not (
            isinstance(coil, tuple)
            and len(coil) == 4
            and all(number(v) and math.isfinite(v) for v in coil)
        ):
            raise ConfigError(f"initial.coil = {coil!r} must be a tuple of four finite numbers")
        if not (number(self.off_time) and self.off_time >= 0.0):  # also rejects NaN
            raise ConfigError(f"initial.off_time = {self.off_time!r} s must be >= 0")
        if not (isinstance(self.starts, int) and not isinstance(self.starts, bool)) or (
            self.starts < 0
        ):
            raise ConfigError(f"initial.starts = {self.starts!r} must be an integer >= 0")
        p = self.power_elec
        if p is not None and not (number(p) and 0.0 <= p < math.inf):
            raise ConfigError(f"initial.power_elec = {p!r} W must be finite and >= 0")
        if not (number(self.command) and 0.0 <= self.command <= 1.0):
            raise ConfigError(f"initial.command = {self.command!r} is outside [0, 1]")
        if self.mode not in MODES:
            raise ConfigError(f"initial.mode = {self.mode!r} is not one of {MODES}")
        if not (number(self.frost_mass) and 0.0 <= self.frost_mass < math.inf):
            raise ConfigError(f"initial.frost_mass = {self.frost_mass!r} kg must be >= 0")
        d = self.defrost
        finite = isinstance(d, tuple) and all(number(v) and 0.0 <= v < math.inf for v in d)
        if not (finite and len(d) == 4):
            raise ConfigError(f"initial.defrost = {d!r} must be four finite numbers >= 0")
        m = self.migrated
        if m is not None and not (number(m) and 0.0 <= m <= 1.0):
            raise ConfigError(f"initial.migrated = {m!r} is outside [0, 1]")
        if not (number(self.coil_water) and 0.0 <= self.coil_water < math.inf):
            raise ConfigError(f"initial.coil_water = {self.coil_water!r} kg must be >= 0")
        if not (isinstance(self.defrosts, int) and not isinstance(self.defrosts, bool)) or (
            self.defrosts < 0
        ):
            raise ConfigError(f"initial.defrosts = {self.defrosts!r} must be an integer >= 0")
