r"""
The plant's heating rating: EN 14825 SCOP, and its steady heating beside independent units.

The plant enters :func:`hvaclab.sizing.scop.scop` as a function of the outdoor temperature: at
each bin its heating at full and minimum speed, and the COP at any capacity between, from its
steady heating cycle (:func:`~hvaclab.plant.heating.solve_heating_cycle`) at EN 14825's indoor
20 °C and an outdoor wet bulb 1 K below the dry bulb (its air-to-air test points: -7/-8, 2/1,
7/6, 12/11 °C). Capacity is net (the indoor fan's heat added), power the whole unit's
(compressor, both fans, controls). The steady cycle has a clean outdoor coil: the frost and
defrost of points A and B, which EN 14825 measures as an average over a defrost period, are in
the plant's time loop but not in this rating, so the SCOP here is that of a unit without defrost
losses. The powers out of active mode are the plant's: controls (``power_controls``) in
thermostat-off, standby and off mode, the crankcase heater (``power_crankcase``) in its mode.

The independent sides: the EnergyPlus heating coil (:mod:`hvaclab.sizing.reference_heating`,
scaled to the plant's full-speed capacity at 8.3 °C) and the published units of
:mod:`hvaclab.sizing.sources`, each with its own declared curves.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hvaclab.plant.heat_pump import HeatPumpParams, fan_power
from hvaclab.plant.heating import solve_heating_cycle
from hvaclab.psychro import P_STANDARD, hum_ratio_sat
from hvaclab.sizing import reference_heating, scop, sources
from hvaclab.sizing.reference import hum_ratio_from_wet_bulb

#: EN 14825's outdoor wet-bulb depression at its air-to-air heating points. [K]
WET_BULB_DEPRESSION = 1.0
#: Speeds on which the plant's heating is solved per bin temperature. [-]
SPEED_POINTS = 19


def outdoor_rel_hum(temp_out: float, depression: float = WET_BULB_DEPRESSION) -> float:
    """Outdoor relative humidity (over liquid water) at a dry bulb and a wet-bulb depression."""
    hum = max(hum_ratio_from_wet_bulb(temp_out, temp_out - depression), 1e-5)
    return float(min(max(hum / hum_ratio_sat(temp_out, over_ice=False), 0.05), 1.0))


def plant_heating_point(
    heat_pump: HeatPumpParams, speed, temp_out: float, temp_in: float = scop.TEMP_IN
) -> dict[str, np.ndarray]:
    """
    The plant's steady heating, net, at speeds and one outdoor temperature.

    Returns
    -------
    dict
        ``capacity`` (net heating) [W], ``power`` (the whole unit) [W], ``cop`` [-].
    """
    hp = heat_pump
    speed = np.asarray(speed, dtype=float)
    cyc = solve_heating_cycle(hp, speed, temp_in, temp_out, outdoor_rel_hum(temp_out))
    net = cyc["power_heat"] + fan_power(speed, hp.replace(power_fan_out=0.0))
    power = cyc["power_comp"] + fan_power(speed, hp, cyc["fan_out_fraction"]) + hp.power_controls
    return {"capacity": net, "power": power, "cop": net / power}


def plant_heating_unit(heat_pump: HeatPumpParams) -> Callable:
    """
    The plant as :func:`hvaclab.sizing.scop.scop` takes a unit.

    Returns
    -------
    callable
        ``unit(temp_out [°C]) -> (capacity_max [W], cop_at(capacity [W]) -> COP [-],
        capacity_min [W])``; no capacity outside the unit's heating limits.
    """
    hp = heat_pump
    speeds = np.linspace(hp.speed_min, hp.speed_max, SPEED_POINTS)
    cache: dict[float, dict] = {}

    def model(temp_out: float):
        if not hp.temp_out_heat_min <= temp_out <= hp.temp_out_heat_max:
            return 0.0, lambda _q: 0.0, 0.0
        if temp_out not in cache:
            cache[temp_out] = plant_heating_point(hp, speeds, temp_out)
        at = cache[temp_out]
        caps, cops = at["capacity"], at["cop"]

        def cop_at(capacity: float) -> float:
            return float(np.interp(capacity, caps, cops))

        return float(caps[-1]), cop_at, float(caps[0])

    return model


def plant_scop(heat_pump: HeatPumpParams | None = None) -> dict[str, dict]:
    """
    The plant's EN 14825 SCOP in the three reference heating seasons.

    Returns
    -------
    dict
        Per season (``average``, ``warmer``, ``colder``): :func:`hvaclab.sizing.scop.scop`'s
        result.
    """
    hp = heat_pump or HeatPumpParams()
    return scop.scop_all(
        plant_heating_unit(hp),
        power_to=hp.power_controls,
        power_sb=hp.power_controls,
        power_off=hp.power_controls,
        power_ck=hp.power_crankcase + hp.power_controls,
    )


def reference_scop(heat_pump: HeatPumpParams | None = None) -> dict[str, dict]:
    """The EnergyPlus heating coil's SCOP, scaled to the plant's capacity at 8.3 °C."""
    hp = heat_pump or HeatPumpParams()
    rated = float(
        plant_heating_point(hp, hp.speed_max, sources.RATING_TEMP["heating"])["capacity"]
    )
    return scop.scop_all(reference_heating.heating_unit(rated))


def source_scops(units=None) -> dict[str, dict]:
    """Each published unit's SCOP, from its own curves (units with too few points left out)."""
    units = sources.load_sources() if units is None else units
    out = {}
    for unit in units:
        try:
            model = sources.heating_unit(unit)
        except Exception:
            continue
        out[unit.id] = scop.scop_all(model)
    return out


def heating_reference_comparison(heat_pump: HeatPumpParams | None = None) -> list[dict]:
    """
    The plant's heating beside the EnergyPlus heating coil at EN 14825's points and speeds.

    Both at indoor 20 °C and the same outdoor air; the coil scaled to the plant's net capacity
    at 8.3 °C and full speed; the plant's speed maps to the coil's capacity fraction as its
    compressor speed over the maximum. The coil's capacity and COP include its frost and defrost
    model (it has no clean-coil mode below 7.2 °C); the plant's are the clean coil's.

    Returns
    -------
    list of dict
        Per point: ``temp_out`` [°C], ``fraction`` [-], ``plant`` and ``reference`` with
        ``capacity`` [W] and ``cop`` [-].
    """
    hp = heat_pump or HeatPumpParams()
    rated = float(
        plant_heating_point(hp, hp.speed_max, sources.RATING_TEMP["heating"])["capacity"]
    )
    coil = reference_heating.HEAT_PUMP_VSAS_HEATING
    low = float(coil.capacity_fractions[0])
    rows = []
    for temp in (12.0, 7.0, 2.0, -7.0, -15.0):
        hum = hum_ratio_from_wet_bulb(temp, temp - WET_BULB_DEPRESSION)
        for fraction in (max(hp.speed_min / hp.speed_max, low), 0.6, 1.0):
            plant = plant_heating_point(hp, fraction * hp.speed_max, temp)
            ref = reference_heating.heating_point(
                fraction, scop.TEMP_IN, temp, rated, hum_out=hum, pressure=P_STANDARD
            )
            rows.append(
                {
                    "temp_out": temp,
                    "fraction": fraction,
                    "plant": {"capacity": float(plant["capacity"]), "cop": float(plant["cop"])},
                    "reference": {"capacity": ref["capacity"], "cop": ref["cop"]},
                }
            )
    return rows
