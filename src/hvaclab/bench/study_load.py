"""
The ``study-load`` house: the default house's construction on the floor area of the study's load.

The study's Table 4 gives PI + hysteresis a mean cooling of 0.91 kW over its 48 h, from a unit
of 7-9 kW (its Table 1): about an eighth of its capacity on average. The default 120 m2 house
asks four times that of the same class of unit, which changes how much cycling and low-speed
operation matter. :func:`calibrate` finds the floor area at which PI + hysteresis delivers the
study's mean cooling on the bundled 48 h (after the benchmark's 24 h warm-up) with the default
unit, the house resized with the same construction
(:func:`~hvaclab.plant.house.resized`: transmittances, air changes, internal gains per m2,
absorptances and mass per m2 the default's; windows and moisture gains in proportion to the
floor). It matches an input condition the study reports, not the results being compared.

The study's operating point cannot be matched on both its columns: Table 4 gives PI +
hysteresis 0.91 kW of mean cooling for 0.038 kW of mean electrical power, a COP of 24, which no
vapour-compression unit reaches at these temperatures (the study's power column looks
mis-scaled, REFERENCE section 1). The preset matches the cooling; energies are compared as
ratios.

An earlier preset multiplied the default house's conductances, solar aperture and internal
gains by one factor (0.28): a 48.8 h time constant, 0.22 air changes an hour, 1.1 W/m2 of
gains and absorptances of 0.14-0.18, none of which a real house has. :data:`PLAUSIBLE` holds the
ranges the preset is tested against.
"""

from __future__ import annotations

import dataclasses

import scipy.optimize

from hvaclab.bench.case import run_case
from hvaclab.control import reference_id
from hvaclab.plant.house import HouseParams, resized
from hvaclab.sim.scenario import WARMUP_HOURS, Scenario
from hvaclab.weather import Weather, tirana_2023_07

#: The study's mean cooling of PI + hysteresis over its 48 h (Table 4). [kW]
STUDY_MEAN_COOLING = 0.9117
#: The study's mean electrical power of PI + hysteresis over its 48 h (Table 4). [kW]
STUDY_MEAN_POWER = 0.0381
#: Ranges a dwelling's parameters take, that the preset must sit in: the building time constant
#: [h] (ISO 13790's C_m / H; hvaclab's light and heavy 120 m2 houses give 10 and 24 h, a
#: post-2015 envelope 27 h), the air changes [1/h] (tight new to leaky old dwellings), the
#: internal gains per floor area [W/m2] (occupants, appliances, lighting) and the solar
#: absorptance of walls and roof [-] (white to dark surfaces).
PLAUSIBLE = {
    "time_constant": (8.0, 40.0),
    "air_changes": (0.3, 1.5),
    "internal_gains": (2.0, 8.0),
    "absorptance": (0.2, 0.95),
}
#: Floor areas the calibration searches. [m2]
FLOOR_AREA_RANGE = (12.0, 120.0)


def study_load_house(floor_area: float) -> HouseParams:
    """The default house's construction on ``floor_area`` [m2] (:func:`resized`)."""
    return dataclasses.replace(HouseParams(), **resized(floor_area))


def mean_cooling(floor_area: float, weather: Weather | None = None) -> float:
    """
    Mean cooling of the reference controller on the house of ``floor_area`` [kW].

    The reference controller is PI + hysteresis; the mean is over the period after the
    benchmark's warm-up.
    """
    window = weather if weather is not None else tirana_2023_07()
    house = study_load_house(floor_area)
    scenario = Scenario(window, house=house, warmup_hours=WARMUP_HOURS, warmup_source=window)
    return run_case(scenario, reference_id()).kpis.power_cool_mean


def calibrate(target: float = STUDY_MEAN_COOLING, weather: Weather | None = None) -> float:
    """
    The floor area at which PI + hysteresis delivers ``target`` mean cooling [kW].

    Returns
    -------
    float
        The floor area, to 0.01 m2. [m2]
    """
    return float(
        scipy.optimize.brentq(
            lambda a: mean_cooling(a, weather) - target, *FLOOR_AREA_RANGE, xtol=1e-2, rtol=1e-6
        )
    )
