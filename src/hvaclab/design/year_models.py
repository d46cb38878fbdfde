"""
The year's ``mpc-economic`` models: one house, two actuators, identified on both seasons.

:func:`economic_year_models` runs :data:`~hvaclab.design.models.N_EXPERIMENTS` multi-level
experiments with off periods in each mode, on the plant's heating and cooling season windows
(:func:`~hvaclab.design.seasons.season_plant`), and estimates one temperature model with the
inputs of both modes (:data:`~hvaclab.control.economic_year.YEAR_INPUTS`, each zero in the
other mode's experiments) and the outdoor temperature: the house's dynamics are shared, each
mode's gain its own. Its structure is chosen by the simulation FIT on the last experiment of
each mode when estimated on the others, then estimated on all; each mode's power model is
fitted to its own experiments' interval-mean powers. Registered as the joint design of
``economic_models`` (:data:`hvaclab.design.records.JOINT_DESIGNS`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hvaclab.control.economic import PowerModel
from hvaclab.control.economic_year import YEAR_INPUTS, YearEconomicModels
from hvaclab.design.experiments import run_excitation
from hvaclab.design.models import N_EXPERIMENTS
from hvaclab.design.records import JOINT_DESIGNS
from hvaclab.design.seasons import season_plant
from hvaclab.errors import ConfigError
from hvaclab.ident.search import record_search
from hvaclab.ident.statespace import stack_models
from hvaclab.plant.plant import Plant
from hvaclab.units import SECONDS_PER_HOUR

__all__ = ["economic_year_models"]


def economic_year_models(
    plant: Plant, *, sample_time: float = 600.0, seed: int = 0, estimator: str = "oe"
) -> YearEconomicModels:
    """
    The year's ``mpc-economic`` models, identified on a plant's two seasons.

    Parameters
    ----------
    plant : Plant
        The plant the controller will run on (its weather must have a winter).
    sample_time : float, default 600
        [s]
    seed : int, default 0
        Seed of the excitations (``N_EXPERIMENTS * seed`` onwards in each mode).
    estimator : {"oe", "arx"}, default "oe"
        As :func:`~hvaclab.design.models.economic_models`.

    Returns
    -------
    YearEconomicModels
        Its temperature model's ``input_min``: the unit's smallest command and 1 for each mode.
    """
    if not isinstance(plant, Plant):
        raise ConfigError("economic_year_models needs a Plant")
    records: dict[str, list] = {"heat": [], "cool": []}
    powers: dict[str, list] = {"heat": [], "cool": []}
    for mode in ("heat", "cool"):
        part = season_plant(plant, mode)
        duration = part.n_steps * part.dt
        # As economic_models: holds of 1 to 8 h, shorter on a short record.
        min_hold = min(SECONDS_PER_HOUR, duration / 24)
        max_hold = min(8 * SECONDS_PER_HOUR, duration / 6)
        for k in range(N_EXPERIMENTS):
            data = run_excitation(
                part, "multilevel", sample_time, seed=seed * N_EXPERIMENTS + k,
                off_probability=0.4, power_average=True, min_hold=min_hold, max_hold=max_hold,
                mode=mode,
            )  # fmt: skip
            u = data["speed"].to_numpy()
            temp_out = data["temp_out"].to_numpy()
            zero = np.zeros_like(u)
            columns = (u, (u > 0).astype(float))
            mine = [*columns, zero, zero] if mode == "cool" else [zero, zero, *columns]
            records[mode].append((data["temp_in"].to_numpy(), np.column_stack([*mine, temp_out])))
            powers[mode].append((u, temp_out, data["power_elec"].to_numpy()))
    train = records["heat"][:-1] + records["cool"][:-1]
    test = records["heat"][-1:] + records["cool"][-1:]
    search = record_search(train, test, estimator=estimator)
    fitted = search.structure.model(estimator).fit_records(records["heat"] + records["cool"])
    model = stack_models(
        {"temp_in": fitted}, sample_time, manipulated=(0, 1, 2, 3), disturbances=(4,),
        input_names=(*YEAR_INPUTS, "temp_out"),
        units={"speed_cool": "-", "on_cool": "-", "speed_heat": "-", "on_heat": "-"},
    )  # fmt: skip
    command_min = plant.heat_pump.command_min
    model = dataclasses.replace(model, input_min=(command_min, 1.0, command_min, 1.0))
    fits = {
        mode: PowerModel.fit(*(np.concatenate(c) for c in zip(*powers[mode], strict=True)))
        for mode in ("heat", "cool")
    }
    return YearEconomicModels(model, fits["cool"], fits["heat"], search.fit_sim_test)


JOINT_DESIGNS["economic_models"] = economic_year_models
