"""
Experiments on a plant on a controller's behalf: excitation runs and the study's identification.

The excitation runs are those that identification needs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from hvaclab import progress
from hvaclab.errors import ConfigError
from hvaclab.ident.excitation import OUTPUTS, excitation
from hvaclab.ident.pipeline import IdentificationResult, identify
from hvaclab.plant.plant import Plant
from hvaclab.units import SECONDS_PER_HOUR

#: The identification's excitation: the study's full-amplitude step, repeated (its test part
#: then holds steps as its estimation part does; docs/identification.md).
STUDY_SIGNAL = "steps"
#: Shortest weather period an identification run needs (several command levels). [h]
MIN_HOURS = 6.0
#: Longest identification experiment: on a longer period (a season) the experiment runs over
#: its first 14 days. A model identified on two weeks of excitation is as good as the
#: structures allow, and identifying on a whole season would take minutes. [h]
MAX_HOURS = 14 * 24.0


def run_excitation(
    plant: Plant,
    signal: str = "multilevel",
    sample_time: float = 600.0,
    *,
    seed: int = 0,
    off_probability: float = 0.0,
    power_average: bool = False,
    min_hold: float = 1800.0,
    max_hold: float = 3 * 3600.0,
    mode: str | None = None,
    outputs: Sequence[str] = OUTPUTS,
    warmup: float = 0.0,
) -> pd.DataFrame:
    """
    Run the plant open loop under an excitation and sample it for identification.

    The run is over the plant's period or its first :data:`MAX_HOURS` (14 days), whichever is
    shorter.

    Parameters
    ----------
    plant : Plant
        The plant (its house, unit, weather period and step); it is reset and run.
    signal : str
        See :func:`~hvaclab.ident.excitation.excitation`; its low level is the unit's
        ``command_min``.
    sample_time : float, default 600
        Sampling period, a multiple of the plant step (600 s is the MPC's). [s]
    seed : int
        Seed of the random signals.
    off_probability : float, default 0
        For ``multilevel``: the share of holds spent off.
    power_average : bool, default False
        Give each sample's powers as their means over the sample interval instead of over its
        first plant step: the energy the command of the sample costs, speed ramp and start-up
        included (what an energy model needs; the first-step values lag a changed command).
    min_hold, max_hold : float, default 1800 and 10800
        For ``prbs`` and ``multilevel``: shortest and longest hold of a level. [s]
    mode : {"cool", "heat"}, optional
        The unit's mode throughout (default: the plant's initial one, cooling): a heating
        experiment is the same excitation in ``"heat"`` on winter weather.
    outputs : sequence of str, default OUTPUTS
        The time-series columns to record (a heating experiment records ``power_heat``
        where a cooling one records ``power_cool``).
    warmup : float, default 0
        Leave the first ``warmup`` seconds out of the record: the excitation runs from the
        plant's start, the record begins after it. For a plant whose weather begins with a
        warm-up (a benchmark's: its first day repeated before the period), identifying on the
        period alone keeps the warm-up's join out of the estimate (docs/identification.md). A
        whole number of samples. [s]

    Returns
    -------
    pandas.DataFrame
        Index: time [s]. Columns :data:`~hvaclab.ident.excitation.INPUTS` + ``outputs``.
        Sample ``k`` holds the command over [t_k, t_k + T_s), the outdoor and indoor
        temperatures at t_k, and the powers over the first plant step after t_k, or with
        ``power_average`` their means over [t_k, t_k + T_s). After a change of command the
        first step shows a sixth of the change in electrical power and 1-2 % of it in the
        coils' powers (the speed ramps at 1.5 rps/s, the coils lag by 60-90 s), the sample
        after it all of it: the first-step powers answer a command mostly one sample late.
        The means hold 85-95 % of the change in the command's own sample (nk = 0, as the
        study's Simscape powers follow the compressor) and are what the command costs.
    """
    if not isinstance(plant, Plant):
        raise ConfigError("run_excitation needs a Plant")
    ratio = sample_time / plant.dt
    if ratio < 1 or abs(ratio - round(ratio)) > 1e-9:
        raise ConfigError(
            f"sample time {sample_time:g} s must be a whole multiple of the plant step "
            f"{plant.dt:g} s (the design stage samples its identification runs at the "
            "controller's period: choose a plant step that divides it, or give a model file)"
        )
    hours = plant.n_steps * plant.dt / SECONDS_PER_HOUR
    if hours < MIN_HOURS - 1e-9:
        raise ConfigError(
            f"the design stage identifies models on the plant's weather period, which needs "
            f"at least {MIN_HOURS:g} h; this plant has {hours:g} h (use a longer period, or "
            "give a model file)"
        )
    skip = warmup / sample_time
    if not (math.isfinite(skip) and skip >= 0.0 and abs(skip - round(skip)) < 1e-9):
        raise ConfigError(
            f"warmup {warmup!r} s must be >= 0 and a whole number of {sample_time:g} s samples"
        )
    if hours - warmup / SECONDS_PER_HOUR < MIN_HOURS - 1e-9:
        raise ConfigError(
            f"a {warmup / SECONDS_PER_HOUR:g} h warm-up leaves less than {MIN_HOURS:g} h of "
            f"this plant's {hours:g} h to identify on"
        )
    per_sample = round(ratio)
    n_steps = min(
        plant.n_steps, math.floor((MAX_HOURS * SECONDS_PER_HOUR + warmup) / plant.dt + 1e-9)
    )
    n_samples = n_steps // per_sample
    u = excitation(
        signal, n_samples, sample_time, seed=seed, off_probability=off_probability,
        min_hold=min_hold, max_hold=max_hold, command_min=plant.heat_pump.command_min,
    )  # fmt: skip
    commands = np.repeat(u, per_sample)
    commands = np.concatenate([commands, np.full(n_steps - commands.size, u[-1])])
    full = plant.run(commands, modes=mode, partial=True).timeseries
    ts = full.iloc[: n_samples * per_sample : per_sample]
    data = pd.DataFrame({"speed": u, "temp_out": ts["temp_out"].to_numpy()}, index=ts.index)
    for name in outputs:
        values = ts[name].to_numpy()
        if power_average and name != "temp_in":
            values = full[name].to_numpy()[: n_samples * per_sample]
            values = values.reshape(n_samples, per_sample).mean(axis=1)
        data[name] = values
    return data.iloc[round(skip) :]


def identification(
    plant: Plant,
    signal: str = STUDY_SIGNAL,
    sample_time: float = 600.0,
    *,
    seed: int = 0,
    power_average: bool = True,
    mode: str | None = None,
    outputs: Sequence[str] = OUTPUTS,
    warmup: float = 0.0,
    **options,
) -> IdentificationResult:
    """
    The study's identification on a plant.

    An excitation run, then :func:`~hvaclab.ident.pipeline.identify` on its data (the
    structure chosen by cross-validation with a parsimony margin, unless ``options`` say
    otherwise).

    Parameters
    ----------
    plant : Plant
    signal : {"steps", "step", "prbs", "multilevel"}, default "steps"
        The study's full-amplitude step repeated every 6 h (:data:`STUDY_SIGNAL`); ``step``
        is the study's single step (docs/identification.md: why it gives poor models here).
    sample_time : float, default 600
        [s]
    seed : int, default 0
        Seed of the random excitations.
    power_average : bool, default True
        Powers as their means over each sample (:func:`run_excitation`).
    mode : {"cool", "heat"}, optional
        The unit's mode (default: the plant's, cooling).
    outputs : sequence of str, default OUTPUTS
        The outputs recorded and modelled.
    warmup : float, default 0
        The plant's warm-up, run but not recorded (:func:`run_excitation`). [s]
    **options
        For :func:`~hvaclab.ident.pipeline.identify` (``train_fraction``, ``estimator``,
        ``folds``, ``fit_tolerance``, the grid ...).

    Returns
    -------
    IdentificationResult
    """
    with progress.task(f"identification: {signal} excitation run and the ARX order search"):
        data = run_excitation(
            plant, signal, sample_time, seed=seed, power_average=power_average, mode=mode,
            outputs=outputs, warmup=warmup,
        )  # fmt: skip
        return identify(data, signal=signal, outputs=outputs, **options)
