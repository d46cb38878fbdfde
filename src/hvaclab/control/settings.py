"""
The settings of the model predictive controllers, checked when they are made.

Plain dataclasses (standard library only), so that the registry knows the controllers' settings
and checks their values without importing numpy and the solvers
(:mod:`hvaclab.control.library`); :mod:`hvaclab.control.mpc` and
:mod:`hvaclab.control.economic` use them and export them under their own names too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from hvaclab.comfort import ComfortBand, default_band
from hvaclab.errors import ConfigError
from hvaclab.ranges import check_positive

if TYPE_CHECKING:
    from hvaclab.home.objective import Objective

__all__ = ["EconomicSettings", "MpcSettings"]


def _objective() -> type[Objective]:
    # hvaclab.home imports pandas: imported when a settings object is made, not with the
    # registry (simulate --list).
    from hvaclab.home.objective import Objective

    return Objective


@dataclass(frozen=True)
class MpcSettings:
    """Settings of the MPC; the defaults are the study's Table 3."""

    sample_time: float = 600.0
    """Control period; must equal the model's sample time. [s]"""
    prediction_horizon: int = 5
    """Prediction horizon p. [samples]"""
    control_horizon: int = 1
    """Control horizon m (free moves; the last is held to the end of the horizon). [samples]"""
    weight_output: float = 0.7
    """Weight on the indoor-temperature tracking error (enters squared). [1/K]"""
    weight_mv: float = 10.0
    """Weight on the command's distance to ``mv_target`` (enters squared). [-]"""
    weight_mv_rate: float = 0.15
    """Weight on command changes (enters squared). [-]"""
    mv_min: float | None = None
    """Lower command limit (hard): the unit's smallest running command; None: the model's
    (:attr:`~hvaclab.model.StateSpaceModel.input_min`, which the design stage records). [-]"""
    mv_max: float = 1.0
    """Upper command limit (hard). [-]"""
    mv_target: float = 0.0
    """Command the MV term pulls toward (MATLAB's nominal value, 0 here). [-]"""
    output_scale: float = 1.0
    """Scale factor of the indoor temperature. [K]"""
    mv_scale: float = 1.0
    """Scale factor of the command. [-]"""
    setpoint: float = 26.0
    """Reference of the indoor temperature over the horizon. [°C]"""
    band: ComfortBand | None = field(default_factory=default_band)
    """Soft bounds on the indoor temperature (None: unbounded, MATLAB's default). hvaclab's
    default is the comfort band: an MPC should know where comfort ends."""
    slack_weight: float = 1e5
    """Weight of the squared slack of the soft output bounds (absolute, as MATLAB's). [-]"""
    noise_measurement: float = 0.05**2
    """Variance of the temperature measurement noise (Kalman filter). [K2]"""
    noise_disturbance: float = 0.05**2
    """Variance per period of the integrated output disturbance (Kalman filter). [K2]"""
    noise_state: float = 1e-6
    """Variance per period of the model states' process noise (Kalman filter). [-]"""
    allow_unstable: bool = False
    """Accept a prediction model with a pole on or outside the unit circle (refused by default:
    every output the MPC predicts is a stable physical quantity)."""

    def __post_init__(self) -> None:
        if not isinstance(self.allow_unstable, bool):
            raise ConfigError(
                f"mpc.allow_unstable must be true or false, got {self.allow_unstable!r}"
            )
        check_positive("sample_time", self.sample_time)
        for name in ("prediction_horizon", "control_horizon"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"mpc.{name} must be a positive integer, got {value!r}")
        if self.control_horizon > self.prediction_horizon:
            raise ConfigError(
                f"mpc.control_horizon ({self.control_horizon}) exceeds the prediction horizon "
                f"({self.prediction_horizon})"
            )
        for name in ("weight_output", "weight_mv", "weight_mv_rate"):
            check_positive(f"mpc.{name}", getattr(self, name), allow_zero=True)
        for name in ("output_scale", "mv_scale", "slack_weight", "noise_measurement",
                     "noise_disturbance"):  # fmt: skip
            check_positive(f"mpc.{name}", getattr(self, name))
        check_positive("mpc.noise_state", self.noise_state, allow_zero=True)
        low = 0.0 if self.mv_min is None else self.mv_min
        if not 0.0 <= low < self.mv_max <= 1.0:
            raise ConfigError(f"mpc MV limits {self.mv_min}..{self.mv_max} must lie in [0, 1]")
        if self.weight_output == 0.0 and self.weight_mv == 0.0 and self.weight_mv_rate == 0.0:
            raise ConfigError("mpc weights are all zero: the problem has no objective")


@dataclass(frozen=True)
class EconomicSettings:
    """Settings of ``mpc-economic``."""

    sample_time: float = 600.0
    """Control period; the model's sample time. [s]"""
    blocks: tuple[int, ...] = (1, 1, 1, 1, 2, 2, 4, 6, 6, 12, 12, 12, 12)
    """Lengths of the move blocks; their sum is the prediction horizon (default 72 = 12 h: long
    enough to see that cooling the building mass at dawn, at a high COP, lowers the afternoon
    load). [-]"""
    band: ComfortBand = field(default_factory=default_band)
    """Comfort band (soft)."""
    binary_blocks: int = 4
    """How many leading blocks carry a binary on/off decision; later blocks relax it to
    [0, 1] (far moves are re-planned anyway: the relaxation buys a long horizon cheaply). [-]"""
    margin: float = 0.05
    """The optimiser aims this far inside the band's limits (model error). [K]"""
    discomfort_price: float = 5.0
    """Linear price of discomfort. [kWh per K h]"""
    discomfort_price_quadratic: float = 20.0
    """Quadratic price of discomfort. [kWh per (K^2 h)]"""
    weight_rate: float = 1.0
    """Penalty on command changes between blocks. [kWh per unit command squared]"""
    command_min: float | None = None
    """The unit's smallest running command; None: the temperature model's (the command's
    :attr:`~hvaclab.model.StateSpaceModel.input_min`, which the design stage records). [-]"""
    noise_measurement: float = 0.05**2
    """Kalman filter: temperature measurement variance. [K2]"""
    noise_disturbance: float = 0.05**2
    """Kalman filter: variance per period of the integrated output disturbance. [K2]"""
    noise_state: float = 1e-6
    """Kalman filter: model-state noise variance per period. [-]"""
    allow_unstable: bool = False
    """Accept a temperature model with a pole on or outside the unit circle (refused by
    default)."""
    objective: Objective = field(default_factory=lambda: _objective()())
    """What it minimises when it receives the home's signals (the run's objective,
    :class:`~hvaclab.home.objective.Objective`; :mod:`hvaclab.control.economic_home`); the
    unit's energy by default, and always without a home."""

    def __post_init__(self):
        if not isinstance(self.allow_unstable, bool):
            raise ConfigError(
                f"mpc-economic.allow_unstable must be true or false, got {self.allow_unstable!r}"
            )
        check_positive("mpc-economic.sample_time", self.sample_time)
        if not self.blocks or not all(isinstance(b, int) and b >= 1 for b in self.blocks):
            raise ConfigError("mpc-economic.blocks must be positive integers")
        if not (
            isinstance(self.binary_blocks, int) and 1 <= self.binary_blocks <= len(self.blocks)
        ):
            raise ConfigError(
                f"mpc-economic.binary_blocks must be between 1 and {len(self.blocks)}"
            )
        for name in ("margin", "discomfort_price", "discomfort_price_quadratic", "weight_rate"):
            check_positive(f"mpc-economic.{name}", getattr(self, name), allow_zero=True)
        if self.discomfort_price == 0 and self.discomfort_price_quadratic == 0:
            raise ConfigError("mpc-economic needs a positive discomfort price")
        if self.command_min is not None and not 0.0 < self.command_min < 1.0:
            raise ConfigError("mpc-economic.command_min must lie in (0, 1)")
        if 2 * self.margin >= self.band.upper - self.band.lower:
            raise ConfigError("mpc-economic.margin leaves no room inside the band")
        if not isinstance(self.objective, _objective()):
            raise ConfigError("mpc-economic.objective must be an Objective (--objective)")

    @property
    def horizon(self) -> int:
        """Prediction horizon [samples]."""
        return int(sum(self.blocks))
