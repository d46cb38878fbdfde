"""
The discrete-time state-space model the controllers use, independent of how it was obtained.

:class:`StateSpaceModel` is the neutral currency between identification
(:mod:`hvaclab.ident`, which produces it), the design stage (:mod:`hvaclab.design`) and the
model-based controllers (:mod:`hvaclab.control`, which consume it): none of them needs to know
the others.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from hvaclab.errors import ConfigError, DataError
from hvaclab.units import COLUMN_UNITS


def check_finite(values: np.ndarray, name: str) -> None:
    """Raise :class:`~hvaclab.errors.DataError` naming the first NaN or infinite sample."""
    bad = ~np.isfinite(values)
    if bad.any():
        where = np.argwhere(bad)[0]
        kind = "NaN" if np.isnan(values[tuple(where)]) else "an infinite value"
        at = f"sample {where[0]}" + (f", column {where[1]}" if values.ndim == 2 else "")
        raise DataError(f"{name} contains {kind} at {at}; remove or fill it before fitting")


def as_inputs(u, n_inputs: int | None, name: str = "u") -> np.ndarray:
    """Inputs as a finite (N, n_inputs) float array (a 1-D array is one column)."""
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    if u.ndim != 2:
        raise DataError(f"{name} must have shape (N, n_inputs), got shape {u.shape}")
    if n_inputs is not None and u.shape[1] != n_inputs:
        raise DataError(
            f"{name} has {u.shape[1]} input column(s) but the model was fitted with {n_inputs}"
        )
    check_finite(u, name)
    return u


def _frozen_matrix(value, name: str) -> np.ndarray:
    m = np.array(value, dtype=float)
    if m.ndim != 2:
        raise ConfigError(f"{name} must be a 2-D matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ConfigError(f"{name} contains NaN or infinite entries")
    m.setflags(write=False)
    return m


def _input_min(value, n_inputs: int) -> tuple[float, ...]:
    """``input_min`` as a tuple of finite floats, one per manipulated input."""
    if isinstance(value, str) or not hasattr(value, "__len__"):
        raise ConfigError(f"input_min must be a sequence of numbers, got {value!r}")
    if len(value) != n_inputs:
        raise ConfigError(f"input_min has {len(value)} entries, expected {n_inputs}")
    for v in value:
        if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
            raise ConfigError(f"input_min must hold numbers, got {v!r}")
        if not np.isfinite(v):
            raise ConfigError(f"input_min must hold finite numbers, got {v!r}")
    return tuple(float(v) for v in value)


@dataclass(frozen=True, eq=False)
class StateSpaceModel:
    r"""
    Discrete-time MIMO model :math:`x^+ = A x + B u + E d`, :math:`y = C x + D u + F d`.

    Matrices are stored as read-only float arrays; ``==`` compares every field exactly.
    """

    A: np.ndarray
    """State matrix, shape (n, n). [-]"""
    B: np.ndarray
    """Manipulated-input matrix, shape (n, n_u). [state unit / input unit]"""
    E: np.ndarray
    """Measured-disturbance matrix, shape (n, n_d). [state unit / disturbance unit]"""
    C: np.ndarray
    """Output matrix, shape (n_y, n). [-]"""
    D: np.ndarray
    """Feedthrough of the manipulated inputs, shape (n_y, n_u). [output unit / input unit]"""
    F: np.ndarray
    """Feedthrough of the disturbances, shape (n_y, n_d). [output unit / disturbance unit]"""
    sample_time: float
    """Sampling period of the model. [s]"""
    input_names: tuple[str, ...]
    """Names of the manipulated inputs (glossary names, e.g. ``("speed",)``)."""
    disturbance_names: tuple[str, ...]
    """Names of the measured disturbances (e.g. ``("temp_out",)``)."""
    output_names: tuple[str, ...]
    """Names of the outputs, in the row order of ``C``."""
    output_units: tuple[str, ...]
    """Unit of each output (e.g. ``"°C"``, ``"W"``)."""
    input_units: tuple[str, ...] | None = None
    """Unit of each manipulated input; ``None`` becomes the glossary's unit or ``""``."""
    disturbance_units: tuple[str, ...] | None = None
    """Unit of each disturbance; ``None`` becomes the glossary's unit or ``""``."""
    input_min: tuple[float, ...] | None = None
    """The smallest running value of each manipulated input the model was identified over
    (the unit's smallest running command for ``speed``; 1 for a running flag), in input
    units; ``None``: not recorded. A controller built on the model takes its smallest running
    command from it. [input units]"""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in "ABECDF":
            set_(self, name, _frozen_matrix(getattr(self, name), name))
        for name in ("input_names", "disturbance_names", "output_names", "output_units"):
            value = getattr(self, name)
            if isinstance(value, str):
                raise ConfigError(
                    f"{name} must be a sequence of strings, not the string {value!r}"
                )
            set_(self, name, tuple(str(v) for v in value))
        for units, names in (
            ("input_units", self.input_names),
            ("disturbance_units", self.disturbance_names),
        ):
            value = getattr(self, units)
            if value is None:
                value = tuple(COLUMN_UNITS.get(n, "") for n in names)
            set_(self, units, tuple(str(v) for v in value))
        try:
            sample_time = float(self.sample_time)
        except (TypeError, ValueError):
            sample_time = float("nan")
        if not (np.isfinite(sample_time) and sample_time > 0.0):
            raise ConfigError(
                f"sample_time must be a positive number of seconds, got {self.sample_time!r}"
            )
        set_(self, "sample_time", sample_time)
        n, n_y = self.n_states, len(self.output_names)
        n_u, n_d = len(self.input_names), len(self.disturbance_names)
        expected = {
            "A": (n, n),
            "B": (n, n_u),
            "E": (n, n_d),
            "C": (n_y, n),
            "D": (n_y, n_u),
            "F": (n_y, n_d),
        }
        for name, shape in expected.items():
            if getattr(self, name).shape != shape:
                raise ConfigError(
                    f"{name} has shape {getattr(self, name).shape}, expected {shape} for "
                    f"{n} states, {n_u} input(s), {n_d} disturbance(s) and {n_y} output(s)"
                )
        for name, ref in (
            ("output_units", n_y),
            ("input_units", n_u),
            ("disturbance_units", n_d),
        ):
            if len(getattr(self, name)) != ref:
                raise ConfigError(f"{name} has {len(getattr(self, name))} entries, expected {ref}")
        if self.input_min is not None:
            set_(self, "input_min", _input_min(self.input_min, n_u))

    def __eq__(self, other) -> bool:
        if not isinstance(other, StateSpaceModel):
            return NotImplemented
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            same = np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b
            if not same:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]  # numpy fields: not hashable

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A``: the model's poles [-]."""
        return np.linalg.eigvals(self.A) if self.n_states else np.zeros(0, dtype=complex)

    def pole_max(self) -> float:
        """Largest pole modulus (0 without states); below 1 the model is stable [-]."""
        poles = self.poles()
        return float(np.max(np.abs(poles))) if poles.size else 0.0

    def is_stable(self) -> bool:
        """True when every pole lies strictly inside the unit circle."""
        return self.pole_max() < 1.0

    @property
    def n_states(self) -> int:
        """Number of states ``n`` [-]."""
        return self.A.shape[0]

    def _signals(self, u, d):
        u = as_inputs(u, len(self.input_names), "u")
        d = as_inputs(d, len(self.disturbance_names), "d")
        if u.shape[0] != d.shape[0]:
            raise DataError(
                f"u and d must have the same length, got {u.shape[0]} and {d.shape[0]}"
            )
        return u, d

    def _state(self, x) -> np.ndarray:
        if x is None:
            return np.zeros(self.n_states)
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.shape != (self.n_states,):
            raise DataError(f"state must have {self.n_states} entries, got {x.shape[0]}")
        if not np.all(np.isfinite(x)):
            raise DataError("state contains NaN or infinite entries")
        return x

    def simulate(self, u, d, x0=None) -> np.ndarray:
        """
        Simulate the model over a window.

        Parameters
        ----------
        u : array_like, shape (N, n_u) or (N,)
            Manipulated inputs. [input units]
        d : array_like, shape (N, n_d) or (N,)
            Measured disturbances. [disturbance units]
        x0 : array_like, shape (n,), optional
            State at the first sample (see :func:`initial_state`); zero if omitted.

        Returns
        -------
        ndarray, shape (N, n_y)
            Outputs. [output units]
        """
        u, d = self._signals(u, d)
        x = self._state(x0)
        n_steps = u.shape[0]
        drive = u @ self.B.T + d @ self.E.T  # input term of every step at once
        states = np.empty((n_steps, self.n_states))
        a_t = self.A.T
        for t in range(n_steps):
            states[t] = x
            x = x @ a_t + drive[t]
        return states @ self.C.T + u @ self.D.T + d @ self.F.T

    def step(self, x, u, d) -> tuple[np.ndarray, np.ndarray]:
        """
        Advance one sample.

        Parameters
        ----------
        x : array_like, shape (n,)
            State at this sample.
        u : array_like, shape (n_u,)
            Manipulated inputs held over the sample. [input units]
        d : array_like, shape (n_d,)
            Measured disturbances at this sample. [disturbance units]

        Returns
        -------
        x_next : ndarray, shape (n,)
            State at the next sample.
        y : ndarray, shape (n_y,)
            Outputs at this sample. [output units]
        """
        x = self._state(x)
        u = np.asarray(u, dtype=float).reshape(-1)
        d = np.asarray(d, dtype=float).reshape(-1)
        if u.shape != (len(self.input_names),) or d.shape != (len(self.disturbance_names),):
            raise DataError(
                f"step needs u with {len(self.input_names)} and d with "
                f"{len(self.disturbance_names)} entries, got {u.shape[0]} and {d.shape[0]}"
            )
        y = self.C @ x + self.D @ u + self.F @ d
        return self.A @ x + self.B @ u + self.E @ d, y
