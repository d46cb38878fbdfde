"""
Excitation signals for identification runs and the data they produce.

The study identified its model from one 48 h simulation with a full-amplitude step of the
compressor command (seed section 3.2). hvaclab offers that step and two richer signals:
a pseudo-random binary sequence between minimum and full speed, and multi-level random steps
within [0.23, 1], optionally with off periods. Every signal switches only at multiples of the
sample time, so each sample's command is constant over its interval.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hvaclab.control.base import COMMAND_MIN
from hvaclab.errors import ConfigError

SIGNALS = ("step", "prbs", "multilevel")
#: Outputs recorded for identification, in the study's order.
OUTPUTS = ("temp_in", "power_elec", "power_cond", "power_cool", "power_house")
#: Inputs: the manipulated compressor command, then the measured outdoor temperature.
INPUTS = ("speed", "temp_out")


def excitation(
    signal: str,
    n_samples: int,
    sample_time: float,
    *,
    seed: int = 0,
    step_at: float = 6 * 3600.0,
    min_hold: float = 1800.0,
    max_hold: float = 3 * 3600.0,
    off_probability: float = 0.0,
    command_min: float = COMMAND_MIN,
) -> np.ndarray:
    """
    A compressor command sequence, one value per sample.

    Parameters
    ----------
    signal : {"step", "prbs", "multilevel"}
        ``step``: minimum speed until ``step_at``, then full speed (the study's full-amplitude
        step); ``prbs``: random switches between minimum and full speed, each level held for a
        random multiple of ``min_hold``; ``multilevel``: random levels uniform in [0.23, 1]
        held for ``min_hold`` .. ``max_hold``, and with probability ``off_probability`` an off
        period instead.
    n_samples : int
        Length. [-]
    sample_time : float
        Sampling period. [s]
    seed : int
        Random seed (prbs, multilevel).
    step_at, min_hold, max_hold : float
        [s]
    off_probability : float
        [-]
    command_min : float, default 0.23
        The unit's smallest running command (the low level of ``step`` and ``prbs``). [-]

    Returns
    -------
    ndarray
        Commands in {0} U [command_min, 1]. [-]
    """
    if signal not in SIGNALS:
        raise ConfigError(f"unknown excitation signal {signal!r}; expected one of {SIGNALS}")
    if n_samples < 1 or sample_time <= 0.0:
        raise ConfigError("excitation needs at least one sample and a positive sample time")
    if not 0.0 <= off_probability < 1.0:
        raise ConfigError(f"off_probability {off_probability} is outside [0, 1)")
    if not 0.0 < command_min < 1.0:
        raise ConfigError(f"command_min {command_min} is outside (0, 1)")
    if signal == "step":
        u = np.full(n_samples, command_min)
        # At step_at, or a quarter into a period shorter than 4 step_at (so both levels occur).
        k = min(round(step_at / sample_time), n_samples // 4)
        u[max(k, 1) :] = 1.0
        return u
    rng = np.random.default_rng(seed)
    hold_min = max(1, round(min_hold / sample_time))
    hold_max = max(hold_min, round(max_hold / sample_time))
    u = np.empty(n_samples)
    k, level = 0, 1.0
    while k < n_samples:
        hold = int(rng.integers(hold_min, hold_max + 1))
        if signal == "prbs":
            level = command_min if level == 1.0 else 1.0
            hold = hold_min * int(rng.integers(1, max(2, hold_max // hold_min) + 1))
        elif rng.random() < off_probability:
            level = 0.0
        else:
            level = float(rng.uniform(command_min, 1.0))
        u[k : k + hold] = level
        k += hold
    return u


def identification_data(
    signal: str = "multilevel",
    sample_time: float = 600.0,
    *,
    plant=None,
    seed: int = 0,
    off_probability: float = 0.0,
    power_average: bool = False,
    min_hold: float = 1800.0,
    max_hold: float = 3 * 3600.0,
) -> pd.DataFrame:
    """
    Run the plant open loop under an excitation and sample it for identification.

    Parameters
    ----------
    signal : str
        See :func:`excitation`.
    sample_time : float, default 600
        Sampling period, a multiple of the plant step (600 s is the MPC's). [s]
    plant : Plant, optional
        Default: the default plant (Tirana, 48 h, 10 s).
    seed : int
        Seed of the random signals.
    off_probability : float, default 0
        For ``multilevel``: the share of holds spent off.
    power_average : bool, default False
        Give each sample's powers as their means over the sample interval instead of over its
        first plant step: the energy the command of the sample costs, speed ramp and start-up
        included (what an energy model needs; the first-step values lag a changed command).
    min_hold, max_hold : float, default 1800 and 10800
        For ``prbs`` and ``multilevel``: shortest and longest hold of a level (see
        :func:`excitation`). [s]

    Returns
    -------
    pandas.DataFrame
        Index: time [s]. Columns :data:`INPUTS` + :data:`OUTPUTS`. Sample ``k`` holds the
        command over [t_k, t_k + T_s), the outdoor and indoor temperatures at t_k, and the
        powers over the first plant step after t_k (so electrical and coil powers respond to
        the command of their own sample, nk = 0, as they do in the study's Simscape model,
        while the indoor temperature can only respond one sample later).
    """
    from hvaclab.plant.plant import Plant

    plant = plant if plant is not None else Plant()
    ratio = sample_time / plant.dt
    if ratio < 1 or abs(ratio - round(ratio)) > 1e-9:
        raise ConfigError(
            f"sample time {sample_time:g} s must be a whole multiple of the plant step "
            f"{plant.dt:g} s"
        )
    per_sample = round(ratio)
    n_samples = plant.n_steps // per_sample
    u = excitation(
        signal, n_samples, sample_time, seed=seed, off_probability=off_probability,
        min_hold=min_hold, max_hold=max_hold, command_min=plant.heat_pump.command_min,
    )  # fmt: skip
    commands = np.repeat(u, per_sample)
    commands = np.concatenate([commands, np.full(plant.n_steps - commands.size, u[-1])])
    full = plant.run(commands).timeseries
    ts = full.iloc[: n_samples * per_sample : per_sample]
    data = pd.DataFrame({"speed": u, "temp_out": ts["temp_out"].to_numpy()}, index=ts.index)
    for name in OUTPUTS:
        values = ts[name].to_numpy()
        if power_average and name != "temp_in":
            values = full[name].to_numpy()[: n_samples * per_sample]
            values = values.reshape(n_samples, per_sample).mean(axis=1)
        data[name] = values
    return data
