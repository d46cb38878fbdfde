"""
Excitation signals for identification runs.

:func:`hvaclab.design.run_excitation` runs them on a plant.

The study identified its model from one 48 h simulation with a full-amplitude step of the
compressor command (seed section 3.2). hvaclab offers that step; the same step repeated
(``steps``: between minimum and full speed every 6 h, so that the test part holds steps too:
the default of ``hvaclab identify``, docs/identification.md says why); a pseudo-random binary
sequence between minimum and full speed; and multi-level random steps within [0.23, 1],
optionally with off periods. Every signal switches only at multiples of the sample time, so
each sample's command is constant over its interval, and only ``multilevel`` with off periods
leaves the running range (a command below the unit's minimum switches it off: a hard
nonlinearity no ARX model fits).
"""

from __future__ import annotations

import numpy as np

from hvaclab.errors import ConfigError

SIGNALS = ("step", "steps", "prbs", "multilevel")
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
    command_min: float,
) -> np.ndarray:
    """
    A compressor command sequence, one value per sample.

    Parameters
    ----------
    signal : {"step", "steps", "prbs", "multilevel"}
        ``step``: minimum speed until ``step_at``, then full speed (the study's full-amplitude
        step); ``steps``: the same step repeated, minimum and full speed alternately, each
        held ``step_at`` (an eighth of the record if that is shorter, so that every part of
        the record, its test part too, holds steps both ways); ``prbs``: random switches
        between minimum and full speed, each level held for a random multiple of
        ``min_hold``; ``multilevel``: random levels uniform in [0.23, 1]
        held for ``min_hold`` .. ``max_hold``, and with probability ``off_probability`` an off
        period instead.
    n_samples : int
        Length. [-]
    sample_time : float
        Sampling period. [s]
    seed : int
        Random seed (prbs, multilevel).
    step_at, min_hold, max_hold : float
        ``step_at``: the step's time (``step``) or each level's hold (``steps``); the
        shortest and longest holds of ``prbs`` and ``multilevel``. [s]
    off_probability : float
        [-]
    command_min : float
        The unit's smallest running command (the low level of ``step`` and ``prbs``; its
        :attr:`~hvaclab.plant.heat_pump.HeatPumpParams.command_min`). [-]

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
    if signal == "steps":
        hold = max(1, min(round(step_at / sample_time), n_samples // 8))
        return np.where((np.arange(n_samples) // hold) % 2 == 0, command_min, 1.0)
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
