"""
The models the model-based controllers are built from, identified on the plant they will run on.

:func:`mpc_model` for the study's MPC, :func:`economic_models` for ``mpc-economic``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hvaclab.control.economic import EconomicModels, PowerModel
from hvaclab.design.experiments import identification, run_excitation
from hvaclab.errors import ConfigError
from hvaclab.ident.search import record_search
from hvaclab.ident.statespace import stack_models
from hvaclab.model.statespace import StateSpaceModel
from hvaclab.plant.plant import Plant
from hvaclab.units import SECONDS_PER_HOUR

#: Inputs of the economic model's identification.
ECONOMIC_INPUTS = ("speed", "on", "temp_out")
#: Identification experiments (multi-level excitations with different seeds) per plant.
N_EXPERIMENTS = 4


def mpc_model(
    plant: Plant, *, sample_time: float = 600.0, signal: str = "prbs", seed: int = 0
) -> StateSpaceModel:
    """
    The study's MPC model, identified on a plant.

    A PRBS excitation between minimum and full speed over the plant's weather period, the ARX order
    search, the chosen structure in state space
    (:func:`~hvaclab.design.experiments.identification`). The structure is chosen as before the
    cross-validated choice (on the test part, first-step powers): on the benchmark's plant both
    choose ARX(3,3,0) and the closed loop is the same to the bit; on the bundled 48 h alone
    the cross-validated choice is (3,3,0) where this one is (4,3,0) (docs/identification.md).

    Parameters
    ----------
    plant : Plant
        The plant the MPC will run on (house, unit, weather period, step).
    sample_time : float, default 600
        The MPC's period. [s]
    signal : str, default "prbs"
        Excitation (see :func:`~hvaclab.ident.excitation.excitation`).
    seed : int, default 0
        Seed of the excitation.

    Returns
    -------
    StateSpaceModel
        Inputs ``speed``, disturbance ``temp_out``, the five identified outputs; its
        ``input_min`` is the unit's smallest running command (the excitation's low level).
    """
    system = identification(
        plant, signal, sample_time, seed=seed, power_average=False, folds=0, fit_tolerance=0.0
    ).system
    return dataclasses.replace(system, input_min=(plant.heat_pump.command_min,))


def economic_models(
    plant: Plant, *, sample_time: float = 600.0, seed: int = 0, estimator: str = "oe"
) -> EconomicModels:
    """
    ``mpc-economic``'s models, identified on a plant: the temperature model and the power model.

    The temperature model's inputs are the command, the running flag and the outdoor temperature.
    Both come from :data:`N_EXPERIMENTS` multi-level excitations with off periods (excitation seeds
    ``N_EXPERIMENTS * seed`` onwards, so seeds give disjoint sets), each over the plant's weather
    period.

    The structure is chosen by its simulation FIT on the last experiment when estimated on the
    others, then estimated on all. One 48 h experiment leaves the slow dynamics to chance: over
    ten seeds the closed-loop energy ranged 38.35-44.67 kWh; over four experiments,
    38.30-38.60 kWh (ten disjoint sets of four).

    Parameters
    ----------
    plant : Plant
        The plant ``mpc-economic`` will run on.
    sample_time : float, default 600
        [s]
    seed : int, default 0
        Seed of the excitations.
    estimator : {"oe", "arx"}, default "oe"
        Output error (the coefficients minimise the simulation error: what a 12 h plan
        needs) or ARX (the study's method). With one experiment, output error overfits short
        records (16 h of Tirana: 7.4 K h of discomfort in closed loop); with four it does not.

    Returns
    -------
    EconomicModels
        Its temperature model's ``input_min`` is the unit's smallest running command (and 1,
        the running flag's value while running).
    """
    if not isinstance(plant, Plant):
        raise ConfigError("economic_models needs a Plant")
    duration = plant.n_steps * plant.dt
    # Holds of 1 to 8 h reach the building mass; a short record gets proportionally shorter
    # holds (a sixth and a twenty-fourth of it), so it still holds several levels.
    min_hold, max_hold = (
        min(SECONDS_PER_HOUR, duration / 24),
        min(8 * SECONDS_PER_HOUR, duration / 6),
    )
    records, powers = [], []
    for k in range(N_EXPERIMENTS):
        data = run_excitation(
            plant, "multilevel", sample_time, seed=seed * N_EXPERIMENTS + k,
            off_probability=0.4, power_average=True, min_hold=min_hold, max_hold=max_hold,
        )  # fmt: skip
        u = data["speed"].to_numpy()
        temp_out = data["temp_out"].to_numpy()
        inputs = np.column_stack([u, (u > 0).astype(float), temp_out])
        records.append((data["temp_in"].to_numpy(), inputs))
        powers.append((u, temp_out, data["power_elec"].to_numpy()))
    # The structure: estimated on all experiments but the last, scored on the last; then
    # estimated again on all of them.
    search = record_search(records[:-1], records[-1:], estimator=estimator)
    fitted = search.structure.model(estimator).fit_records(records)
    model = stack_models(
        {"temp_in": fitted}, sample_time, manipulated=(0, 1), disturbances=(2,),
        input_names=ECONOMIC_INPUTS, units={"on": "-"},
    )  # fmt: skip
    model = dataclasses.replace(model, input_min=(plant.heat_pump.command_min, 1.0))
    u, temp_out, power_elec = (np.concatenate(column) for column in zip(*powers, strict=True))
    power = PowerModel.fit(u, temp_out, power_elec)
    return EconomicModels(model=model, power=power, fit_test_pct=search.fit_sim_test)
