"""
The result of a plant run (:class:`PlantResult`).

Its time series, final state and the parameters that produced it, with its energies, energy
balances and summary.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from hvaclab.errors import ConfigError
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.house import HouseNetwork, HouseParams
from hvaclab.units import COLUMN_UNITS, JOULES_PER_KWH, SECONDS_PER_HOUR

#: Columns of :attr:`PlantResult.timeseries`, with their units (the glossary's names).
COLUMNS = COLUMN_UNITS


@dataclass(frozen=True)
class PlantResult:
    """One plant run: its time series, final state and the parameters that produced it."""

    timeseries: pd.DataFrame
    """One row per plant step; columns :data:`COLUMNS`; index = step start in seconds.
    States are at the step start, flows are averages over the step."""
    dt: float
    """Plant step. [s]"""
    final: dict
    """State after the last step: temperatures [°C], humidity [kg/kg], stored coil energy [J],
    compressor starts, frost [kg], defrosts, the water on the indoor coil [kg] and the
    migrated refrigerant's share of the capacity [-]."""
    house: HouseParams
    """The house simulated."""
    heat_pump: HeatPumpParams
    """The unit simulated."""
    network: HouseNetwork = field(repr=False)
    """The house's RC network."""
    weather_name: str = ""
    """Name of the weather data."""
    start: pd.Timestamp | None = None
    """Local time of the first step."""
    grid_exits: int = 0
    """Running steps outside the performance map (clamped to its edge)."""
    offset: float = 0.0
    """Time simulated before the first row (a warm-up left out, :meth:`since`). [s]"""

    def since(self, seconds: float) -> PlantResult:
        """
        The part of the run from ``seconds`` on (the test window after a warm-up).

        Its index is counted from there; ``final`` is the run's.

        Parameters
        ----------
        seconds : float
            Start of the part, a plant step's start. [s]
        """
        if seconds == 0.0:
            return self
        ts = self.timeseries
        first = int(np.searchsorted(ts.index.to_numpy(), seconds - 1e-9))
        part = ts.iloc[first:].copy(deep=False)  # shares the data: a season's is large
        part.index = pd.Index(part.index.to_numpy() - seconds, name=ts.index.name)
        start = self.start + pd.Timedelta(seconds=seconds) if self.start is not None else None
        return dataclasses.replace(
            self, timeseries=part, start=start, offset=self.offset + seconds
        )

    @property
    def hours(self) -> float:
        """Simulated duration [h]."""
        return len(self.timeseries) * self.dt / SECONDS_PER_HOUR

    def energy(self, column: str) -> float:
        """Time integral of a power column [kWh]."""
        return float(self.timeseries[column].sum() * self.dt / JOULES_PER_KWH)

    def _energy_where(self, column: str, rows) -> float:
        """Time integral of a power column over some rows [kWh]."""
        values = self.timeseries[column].to_numpy()[rows]
        return float(values.sum() * self.dt / JOULES_PER_KWH)

    def energy_balance(self) -> dict[str, float]:
        """
        Residuals of the run's energy balances (near machine precision for an honest plant).

        Defined for a whole run from its initial state (not for a part after a warm-up: the
        coils' stored energy at its start is not recorded).

        Returns
        -------
        dict
            ``refrigerant`` [J]: condenser rejection minus cooling minus compressor power,
            integrated, plus the energy left stored in the coils at the end;
            ``house`` [J]: stored heat change minus the integrated net heat into the air and
            mass; ``frost`` [kg]: the frost on the outdoor coil's change minus what froze on it
            and melted off it (a defrost's melting included); ``coil_water`` [kg]: the water
            on the indoor coil's change minus what condensed on it, evaporated off it and
            drained; ``refrigerant_relative``, ``house_relative``, ``frost_relative`` and
            ``coil_water_relative`` [-]: the same over the integrated outdoor-coil exchange, the
            integrated gross heat flows, the frost and the water that came and went. In
            heating the coil's heat removal (``power_cool``, ``power_sens``) and the outdoor
            coil's rejection (``power_cond``) are negative: the balances hold signed.
        """
        if self.offset > 0.0:
            raise ConfigError(
                "the energy balance is defined for a whole run, not for a part after a warm-up"
            )
        ts, dt = self.timeseries, self.dt
        e_cond = ts["power_cond"].sum() * dt
        e_cool = ts["power_cool"].sum() * dt
        e_comp = ts["power_comp"].sum() * dt
        stored = self.final["stored_heat_cond"] - self.final["stored_cold_evap"]
        refrigerant = e_cond - e_cool - e_comp + stored
        net = self.network
        first = ts.iloc[0]
        stored_house = net.cap_air * (self.final["temp_in"] - first["temp_in"]) + net.cap_mass * (
            self.final["temp_mass"] - first["temp_mass"]
        )
        flows = (ts["power_house"] - ts["power_sens"]).sum() * dt
        gross = (ts["power_house"].abs() + ts["power_sens"].abs()).sum() * dt
        house = stored_house - flows
        frost_change = self.final["frost_mass"] - first["frost_mass"]
        frost_flows = (ts["frost_rate"] - ts["melt_rate"]).sum() * dt
        frost_gross = (ts["frost_rate"] + ts["melt_rate"]).sum() * dt
        water = self.final["coil_water"] - first["coil_water"]
        water -= (ts["cond_rate"] - ts["evap_rate"] - ts["drain_rate"]).sum() * dt
        water_gross = (ts["cond_rate"] + ts["evap_rate"] + ts["drain_rate"]).sum() * dt
        return {
            "refrigerant": float(refrigerant),
            "refrigerant_relative": float(refrigerant / max(abs(e_cond), 1.0)),
            "house": float(house),
            "house_relative": float(house / max(gross, 1.0)),
            "frost": float(frost_change - frost_flows),
            "frost_relative": float((frost_change - frost_flows) / max(frost_gross, 1e-3)),
            "coil_water": float(water),
            "coil_water_relative": float(water / max(water_gross, 1e-3)),
        }

    def summary(self) -> dict:
        """
        Means and energies of the run.

        Returns
        -------
        dict
            Energies [kWh], mean powers [kW], temperatures [°C], seasonal COP [-], compressor
            starts and running share [%], plus the period.
        """
        ts = self.timeseries
        e_elec = self.energy("power_elec")
        heating = ts["mode"].to_numpy() == 1
        e_cool = (
            self.energy("power_cool")
            if not heating.any()
            else self._energy_where("power_cool", ~heating)
        )
        e_heat = self.energy("power_heat")
        delivered = e_cool + e_heat
        return {
            "weather": self.weather_name,
            "start": None if self.start is None else self.start.isoformat(),
            "hours": self.hours,
            "dt": self.dt,
            "energy_elec": e_elec,
            "energy_cool": e_cool,
            "energy_sens": self.energy("power_sens"),
            "energy_lat": self.energy("power_lat"),
            "energy_cond": self.energy("power_cond"),
            "energy_house": self.energy("power_house"),
            "power_elec_mean": float(ts["power_elec"].mean() / 1e3),
            "power_cool_mean": float(ts["power_cool"].mean() / 1e3),
            "power_cond_mean": float(ts["power_cond"].mean() / 1e3),
            "power_house_mean": float(ts["power_house"].mean() / 1e3),
            "temp_in_mean": float(ts["temp_in"].mean()),
            "temp_in_min": float(ts["temp_in"].min()),
            "temp_in_max": float(ts["temp_in"].max()),
            "rel_hum_in_mean": float(ts["rel_hum_in"].mean()),
            "temp_out_mean": float(ts["temp_out"].mean()),
            "energy_heat": e_heat,
            "energy_defrost": self.energy("power_defrost"),
            "energy_crankcase": self.energy("power_crankcase"),
            "cop_seasonal": delivered / e_elec if e_elec > 0 else None,
            "compressor_starts": int(self.final["compressor_starts"]),
            "defrosts": int(self.final.get("defrosts", 0)),
            "running_pct": float(100.0 * ts["running"].mean()),
            "grid_exits": self.grid_exits,
        }

    def to_pandas(self) -> pd.DataFrame:
        """The time series (a copy): one row per plant step, columns from the glossary."""
        return self.timeseries.copy()

    def plot(self, ax=None):
        """
        Plot temperatures, command and powers against time.

        Parameters
        ----------
        ax : sequence of three matplotlib Axes, optional
            Axes to draw on; new ones are created if omitted.

        Returns
        -------
        ndarray of Axes
        """
        from hvaclab.report.figures import plot_plant_run

        return plot_plant_run(self, ax=ax)
