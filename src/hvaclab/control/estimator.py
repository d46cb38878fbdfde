"""
State estimation for the model-based controllers: a steady-state Kalman filter.

The filter runs on the identified model augmented with an integrating disturbance on the measured
output.

The augmented model is :math:`x^+ = A x + B u + E d`, :math:`w^+ = w` and
:math:`y = C x + D u + F d + w` (MATLAB MPC's default output disturbance model: it makes the
loop offset-free). The filter is in "current" form: at each period the prior is updated with
the new measurement, then propagated with the inputs that were really applied.

:meth:`OutputDisturbanceKalman.update` is the reference, in numpy;
:meth:`OutputDisturbanceKalman.update_fast` does the same arithmetic in a small numba kernel
(:func:`kalman_update`) on a preallocated estimate, for the controllers' fast paths (a few
microseconds less of small-array overhead per period). ``tests/control/test_mpc.py`` checks
that both give the same closed loop to 1e-9. Without numba, :data:`AVAILABLE` is False and the
controllers use the reference.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.linalg

from hvaclab._compat import NUMBA_AVAILABLE, njit

#: Whether numba compiles the kernels (else they run as pure Python).
AVAILABLE = NUMBA_AVAILABLE


@njit(cache=True, nogil=True)
def _kalman_update(
    xa, propagate, y, u, d, d_prev, a, b, e, c, d_u, d_d, gain
):  # pragma: no cover - compiled; tested against OutputDisturbanceKalman.update
    """
    :meth:`OutputDisturbanceKalman.update` in place on ``xa`` = [x; w].

    If ``propagate``, x <- A x + B u + E d_prev; then the correction with the measurement ``y``.
    """
    n = a.shape[0]
    nu = b.shape[1]
    if propagate:
        x = np.empty(n)
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += a[i, j] * xa[j]
            for k in range(nu):
                acc += b[i, k] * u[k]
            x[i] = acc + e[i] * d_prev
        for i in range(n):
            xa[i] = x[i]
    predicted = 0.0
    for i in range(n):
        predicted += c[i] * xa[i]
    predicted += xa[n]
    for k in range(nu):
        predicted += d_u[k] * u[k]
    innovation = y - (predicted + d_d * d)
    for i in range(n + 1):
        xa[i] += gain[i] * innovation


#: The compiled measurement update (typed alias of the numba dispatcher).
kalman_update: Callable[..., Any] = _kalman_update


class OutputDisturbanceKalman:
    """
    Steady-state Kalman filter with an output integrator, for one measured output.

    Parameters
    ----------
    a : ndarray, shape (n, n)
        State matrix.
    b : ndarray, shape (n, nu)
        Manipulated-input matrix.
    e : ndarray, shape (n,)
        Disturbance (outdoor temperature) column.
    c : ndarray, shape (n,)
        Measured output row.
    d_u : ndarray, shape (nu,)
        Feedthrough of the manipulated inputs to the measured output.
    d_d : float
        Feedthrough of the disturbance.
    noise_state, noise_disturbance, noise_measurement : float
        Variances of the state noise, the integrated disturbance's increments and the
        measurement noise (per period).
    """

    def __init__(self, a, b, e, c, d_u, d_d, *, noise_state, noise_disturbance, noise_measurement):
        self.a = np.asarray(a, dtype=float)
        self.b = np.atleast_2d(np.asarray(b, dtype=float).reshape(self.a.shape[0], -1))
        self.e = np.asarray(e, dtype=float).ravel()
        self.c = np.asarray(c, dtype=float).ravel()
        self.d_u = np.atleast_1d(np.asarray(d_u, dtype=float))
        self.d_d = float(d_d)
        n = self.n = self.a.shape[0]
        aa = np.zeros((n + 1, n + 1))
        aa[:n, :n] = self.a
        aa[n, n] = 1.0
        ca = np.concatenate([self.c, [1.0]])[None, :]
        q = np.diag(np.concatenate([np.full(n, noise_state), [noise_disturbance]]))
        r = np.array([[noise_measurement]])
        p_prior = scipy.linalg.solve_discrete_are(aa.T, ca.T, q, r)
        self.gain = (p_prior @ ca.T / (ca @ p_prior @ ca.T + r)).ravel()
        # The compiled update's operands, as contiguous writable copies (one kernel signature
        # whatever the model's arrays are), and its preallocated estimate.
        a, b, e, c, d_u, gain = (
            np.array(v, dtype=float, order="C")
            for v in (self.a, self.b, self.e, self.c, self.d_u, self.gain)
        )
        self._kernel_args = (a, b, e, c, d_u, self.d_d, gain)
        self._buffer = np.zeros(n + 1)
        self.reset()

    def reset(self) -> None:
        """Forget the estimate (the next measurement initialises it)."""
        self.xa: np.ndarray | None = None
        self._d = 0.0

    def steady_state(self, y: float, u, d: float) -> np.ndarray:
        """[x; w]: the model's steady state at inputs ``u``, ``d`` with output ``y``."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        # lstsq: an identified model may have a pole at or beyond 1 (then any consistent x).
        x = np.linalg.lstsq(np.eye(self.n) - self.a, self.b @ u + self.e * d, rcond=None)[0]
        w = y - (self.c @ x + self.d_u @ u + self.d_d * d)
        return np.concatenate([x, [w]])

    def update(self, y: float, u, d: float) -> np.ndarray:
        """
        Propagate over the last period with the inputs applied then, and correct with ``y``.

        Parameters
        ----------
        y : float
            The measurement now.
        u : array-like
            Manipulated inputs applied over the last period (also used for the feedthrough of
            the measurement, since the new move is not decided yet).
        d : float
            Disturbance now.

        Returns
        -------
        ndarray
            Filtered [x; w].
        """
        u = np.atleast_1d(np.asarray(u, dtype=float))
        if self.xa is None:
            xa = self.steady_state(y, u, d)
        else:
            n = self.n
            x = self.a @ self.xa[:n] + self.b @ u + self.e * self._d
            xa = np.concatenate([x, self.xa[n:]])
        predicted = self.c @ xa[: self.n] + xa[self.n] + self.d_u @ u + self.d_d * d
        xa = xa + self.gain * (y - predicted)
        self.xa = xa
        self._d = d
        return xa

    def update_fast(self, y: float, u: np.ndarray, d: float) -> np.ndarray:
        """
        :meth:`update` by the compiled kernel (:func:`kalman_update`), to 1e-9.

        ``u`` must be a float64 array (one value per manipulated input). Returns the filter's
        own preallocated [x; w], which the next update overwrites: copy it to keep it.
        """
        y, d = float(y), float(d)
        buffer = self._buffer
        if self.xa is None:  # the first measurement: the steady state, corrected
            buffer[:] = self.steady_state(y, u, d)
            propagate = False
        else:
            if self.xa is not buffer:  # the last update was the reference's
                buffer[:] = self.xa
            propagate = True
        kalman_update(buffer, propagate, y, u, d, self._d, *self._kernel_args)
        self.xa, self._d = buffer, d
        return buffer
