"""
The ``study-load`` house: the default house with its load scaled to the study's.

The study's Table 4 gives PI + hysteresis a mean cooling of 0.91 kW over its 48 h, from a unit
of 7-9 kW (its Table 1): about an eighth of its capacity on average. The default house asks
four times that of the same class of unit, which changes how much cycling and low-speed
operation matter. :func:`calibrate` finds the one factor on the house's conductances, solar
aperture and internal gains (:data:`~hvaclab.plant.house.STUDY_LOAD_FIELDS`) at which
PI + hysteresis delivers the study's mean cooling on the bundled 48 h (after the benchmark's
24 h warm-up) with the default unit. It matches an input condition the study reports, not the
results being compared.
"""

from __future__ import annotations

import dataclasses

import scipy.optimize

from hvaclab.bench.case import run_case
from hvaclab.control import reference_id
from hvaclab.plant.house import HouseParams, scaled_load
from hvaclab.sim.scenario import WARMUP_HOURS, Scenario
from hvaclab.weather import Weather, tirana_2023_07

#: The study's mean cooling of PI + hysteresis over its 48 h (Table 4). [kW]
STUDY_MEAN_COOLING = 0.9117


def mean_cooling(scale: float, weather: Weather | None = None) -> float:
    """
    Mean cooling of the reference controller on the house scaled by ``scale`` [kW].

    The reference controller is PI + hysteresis; the mean is over the period after the benchmark's
    warm-up.
    """
    window = weather if weather is not None else tirana_2023_07()
    house = dataclasses.replace(HouseParams(), **scaled_load(scale))
    scenario = Scenario(window, house=house, warmup_hours=WARMUP_HOURS, warmup_source=window)
    return run_case(scenario, reference_id()).kpis.power_cool_mean


def calibrate(target: float = STUDY_MEAN_COOLING, weather: Weather | None = None) -> float:
    """
    The load factor at which PI + hysteresis delivers ``target`` mean cooling [kW].

    Returns
    -------
    float
        The factor, to 1e-4. [-]
    """
    return float(
        scipy.optimize.brentq(
            lambda s: mean_cooling(s, weather) - target, 0.11, 1.0, xtol=1e-4, rtol=1e-6
        )
    )
