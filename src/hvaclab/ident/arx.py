r"""
ARX models with one output and several inputs (MISO), estimated by linear least squares.

The model, with MATLAB's conventions (System Identification Toolbox ``arx``):

.. math::

    y(t) + a_1 y(t-1) + \dots + a_{n_a} y(t-n_a)
    = \sum_j \left[ b_{j,1} u_j(t-n_{k,j}) + \dots
      + b_{j,n_{b,j}} u_j(t-n_{k,j}-n_{b,j}+1) \right] + e(t)

:math:`n_k` counts the leading zeros of :math:`B_j(q)`, so :math:`n_k = 0` means direct
feedthrough (:math:`u_j(t)` acts on :math:`y(t)`). The model has :math:`d = n_a + \sum_j
n_{b,j}` free parameters and needs :math:`n = \max(n_a, \max_j(n_{k,j} + n_{b,j} - 1))` past
samples before the first sample it can predict; ``n`` is also the state dimension of its
state-space form (:mod:`hvaclab.ident.statespace`).

Estimation minimises the one-step prediction errors on the samples where every regressor
exists (from sample ``n`` on), with a QR factorisation of the column-scaled regressor matrix
(never the normal equations, whose condition number is the square of the regressors').

Prediction and simulation are vectorised (:func:`hvaclab.model.filters.all_pole`, equal to
:func:`scipy.signal.lfilter`'s all-pole filter); the k-step
predictor uses the exact filters :math:`\hat y(t|t-k) = F_k B u(t) + (1 - F_k A) y(t)` with
:math:`F_k` the first ``k`` terms of the impulse response of :math:`1/A` (Ljung 1999, 3.2).

References
----------
.. [1] L. Ljung, System Identification: Theory for the User, 2nd ed., Prentice Hall, 1999,
   sections 3.2, 4.2 and 7.3.
.. [2] MathWorks, System Identification Toolbox documentation: ``arx``, ``predict``, ``sim``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

import numpy as np
import scipy.linalg

from hvaclab.errors import ConfigError, DataError, HvaclabError
from hvaclab.ident import metrics
from hvaclab.model.filters import all_pole
from hvaclab.model.statespace import as_inputs as _as_inputs
from hvaclab.model.statespace import check_finite as _check_finite

__all__ = ["ArxModel", "NotFittedError"]


class NotFittedError(HvaclabError, ValueError, AttributeError):
    """A model was used before :meth:`ArxModel.fit` (scikit-learn's convention)."""


def _as_order(value, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ConfigError(f"{name} must be an integer >= {minimum}, got {value}")
    return int(value)


def _per_input(value, name: str, minimum: int, n_inputs: int) -> tuple[int, ...]:
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return (_as_order(value, name, minimum),) * n_inputs
    if isinstance(value, str) or not isinstance(value, Sequence | np.ndarray):
        raise ConfigError(f"{name} must be an int or one int per input, got {value!r}")
    values = tuple(_as_order(v, f"{name}[{i}]", minimum) for i, v in enumerate(value))
    if len(values) != n_inputs:
        raise ConfigError(
            f"{name} has {len(values)} entries but the data have {n_inputs} input(s); "
            f"give one per input or a single int"
        )
    return values


def _as_output(y, name: str = "y") -> np.ndarray:
    y = np.asarray(y, dtype=float)
    if y.ndim == 2 and y.shape[1] == 1:
        y = y[:, 0]
    if y.ndim != 1:
        raise DataError(f"{name} must be one output series of shape (N,), got shape {y.shape}")
    _check_finite(y, name)
    return y


def _check_lengths(y: np.ndarray, u: np.ndarray) -> None:
    if y.shape[0] != u.shape[0]:
        raise DataError(
            f"y and u must have the same number of samples, got {y.shape[0]} and {u.shape[0]}"
        )


class ArxModel:
    r"""
    Multi-input, single-output ARX model estimated by least squares.

    Parameters
    ----------
    na : int, default 2
        Number of poles, the order of :math:`A(q)`; 0 gives an FIR model. [-]
    nb : int or sequence of int, default (2, 2)
        Number of coefficients of each :math:`B_j(q)`, >= 1; an int applies to every input. [-]
    nk : int or sequence of int, default (0, 0)
        Input delay of each input in samples, >= 0 (0 = direct feedthrough). [-]

    Attributes
    ----------
    a_ : ndarray, shape (na,)
        :math:`a_1 \dots a_{n_a}`, with the sign of :math:`y(t) + a_1 y(t-1) + \dots`.
        [-]
    b_ : list of ndarray
        Per input, :math:`b_{j,1} \dots b_{j,n_b}` multiplying :math:`u_j(t-n_k) \dots
        u_j(t-n_k-n_b+1)`. [unit of y / unit of u_j]
    theta_ : ndarray, shape (``n_params_``,)
        All parameters in the order ``a_`` then each ``b_[j]``.
    param_cov_ : ndarray, shape (``n_params_``, ``n_params_``)
        Covariance of ``theta_``, :math:`\hat\sigma^2 (\Phi^\top\Phi)^{-1}`, from the R factor.
    param_std_ : ndarray, shape (``n_params_``,)
        Standard errors of ``theta_``.
    noise_variance_ : float
        :math:`\hat\sigma^2 = \sum e^2 / (N - d)`, the unbiased residual variance. [unit of y²]
    loss_ : float
        MATLAB's loss function :math:`V`: mean squared one-step error on the estimation
        samples. [unit of y²]
    n_params_ : int
        :math:`d = n_a + \sum_j n_{b,j}`.
    n_samples_ : int
        Number of samples the estimate used, ``N - n_lags_``.
    n_lags_ : int
        :math:`n = \max(n_a, \max_j(n_{k,j}+n_{b,j}-1))`: past samples needed to predict.
    n_inputs_ : int
        Number of inputs seen by ``fit``.
    nb_, nk_ : tuple of int
        The orders resolved per input.
    fpe_, naic_ : float
        Akaike's final prediction error [unit of y²] and the normalised AIC [-] on the
        estimation data (:mod:`hvaclab.ident.metrics`).

    Examples
    --------
    >>> model = ArxModel(na=2, nb=(2, 2), nk=(1, 0)).fit(y, u)  # doctest: +SKIP
    >>> y_sim = model.simulate(u_new, y_init=y[-2:], u_init=u[-2:])  # doctest: +SKIP
    """

    def __init__(
        self, na: int = 2, nb: int | Sequence[int] = (2, 2), nk: int | Sequence[int] = (0, 0)
    ) -> None:
        self.na = na
        self.nb = nb
        self.nk = nk

    def __repr__(self) -> str:
        def show(value):
            return repr(tuple(value)) if isinstance(value, list | np.ndarray) else repr(value)

        return f"ArxModel(na={self.na!r}, nb={show(self.nb)}, nk={show(self.nk)})"

    def get_params(self, deep: bool = True) -> dict:
        """Hyper-parameters as given to ``__init__`` (scikit-learn's convention)."""
        return {"na": self.na, "nb": self.nb, "nk": self.nk}

    # ------------------------------------------------------------------ estimation
    def _resolve(self, n_inputs: int) -> tuple[int, tuple[int, ...], tuple[int, ...]]:
        na = _as_order(self.na, "na", 0)
        nb = _per_input(self.nb, "nb", 1, n_inputs)
        nk = _per_input(self.nk, "nk", 0, n_inputs)
        return na, nb, nk

    def fit(self, y, u) -> ArxModel:
        """
        Estimate the coefficients from one output and its inputs.

        Parameters
        ----------
        y : array_like, shape (N,)
            Measured output. [any unit]
        u : array_like, shape (N, n_inputs) or (N,)
            Measured inputs, one column per input. [any unit per column]

        Returns
        -------
        ArxModel
            ``self``, fitted.

        Raises
        ------
        ConfigError
            A bad order (na < 0, nb < 1, nk < 0, not an int, wrong count per input).
        DataError
            NaN or infinite data, mismatched lengths, a constant input, too few samples for
            the order, or regressors that are linearly dependent.
        """
        return self.fit_records([(y, u)])

    def fit_records(self, records) -> ArxModel:
        """
        Estimate the coefficients from several records (experiments) at once.

        Each record gives its own regressors (no sample of one is a lag of another), and one
        least-squares problem is solved over all of them (MATLAB's ``merge`` of data sets).

        Parameters
        ----------
        records : sequence of (y, u)
            Each as in :meth:`fit`, with the same number of inputs.

        Returns
        -------
        ArxModel
            ``self``, fitted; ``n_samples_`` counts the usable samples of all records.

        Raises
        ------
        ConfigError, DataError
            As :meth:`fit`; an input constant over *all* records is an error.
        """
        return self._fit_arrays(_as_records(records))

    def _fit_arrays(self, data: list[tuple[np.ndarray, np.ndarray]]) -> ArxModel:
        """:meth:`fit_records` on records already checked by :func:`_as_records`."""
        n_inputs = data[0][1].shape[1]
        na, nb, nk = self._resolve(n_inputs)
        n_lags = max(na, *(k + b - 1 for k, b in zip(nk, nb, strict=True)))
        d = na + sum(nb)
        n_total = sum(y.shape[0] for y, _ in data)
        m = n_total - n_lags * len(data)
        short = [i for i, (y, _) in enumerate(data) if y.shape[0] <= n_lags]
        if short and len(data) > 1:
            raise DataError(
                f"{self!r} needs more than {n_lags} samples in every record; record {short[0]} "
                f"has {data[short[0]][0].shape[0]}"
            )
        if m <= d or short:
            raise DataError(
                f"{self!r} has {d} parameters and needs more than {d} usable samples after "
                f"the first {n_lags} (at least {n_lags + d + 1} samples); got {n_total}"
            )
        for j in range(n_inputs):
            column = np.concatenate([u[:, j] for _, u in data])
            if np.ptp(column) == 0.0:
                raise DataError(
                    f"input {j} is constant ({column[0]:g}) over the estimation data; a constant "
                    f"input does not excite the system, so its coefficients cannot be identified"
                )

        phi = np.vstack([_regressors(y, u, na, nb, nk, n_lags) for y, u in data])
        target = np.concatenate([y[n_lags:] for y, _ in data])
        # Scale the columns to unit norm: the QR is then insensitive to the inputs' units (W
        # against a 0..1 command) and the rank test below is relative.
        scale = np.linalg.norm(phi, axis=0)
        scale[scale == 0.0] = 1.0
        # QR of [Phi | y] without forming Q: R_aug = [[R, z], [0, rho]] and theta = R^-1 z.
        r_aug = scipy.linalg.qr(
            np.column_stack((phi / scale, target)), mode="r", check_finite=False
        )[0]
        r, z = r_aug[:d, :d], r_aug[:d, d]
        diag = np.abs(np.diag(r))
        tol = max(m, d) * np.finfo(float).eps * 10.0
        if diag.min() <= tol * diag.max():
            bad = int(np.argmin(diag))
            raise DataError(
                f"{self!r}: the regressors are linearly dependent (column {bad} of "
                f"{_column_names(na, nb, nk)}); the data do not excite this structure (an input "
                f"constant over the window, noise-free data of a lower order, or a duplicated "
                f"input)"
            )
        # One back substitution gives theta (first column) and R^-1 for the covariance.
        rhs = np.column_stack((z, np.eye(d)))
        sol = scipy.linalg.solve_triangular(r, rhs, check_finite=False)
        theta = sol[:, 0] / scale
        r_inv = sol[:, 1:] / scale[:, None]
        residuals = target - phi @ theta
        sse = float(residuals @ residuals)

        self.n_inputs_ = n_inputs
        self.nb_ = nb
        self.nk_ = nk
        self.n_lags_ = n_lags
        self.n_params_ = d
        self.n_samples_ = m
        self.theta_ = theta
        self.a_ = theta[:na].copy()
        splits = np.cumsum((na, *nb))
        self.b_ = [theta[splits[j] : splits[j + 1]].copy() for j in range(len(nb))]
        self.loss_ = sse / m
        self.noise_variance_ = sse / (m - d)
        self.param_cov_ = self.noise_variance_ * (r_inv @ r_inv.T)
        self.param_std_ = np.sqrt(np.diag(self.param_cov_))
        self.fpe_ = metrics.fpe(self.loss_, m, d)
        self.naic_ = metrics.naic(self.loss_, m, d) if self.loss_ > 0 else -math.inf
        return self

    # ------------------------------------------------------------------ polynomials
    def _check_fitted(self) -> None:
        if not hasattr(self, "theta_"):
            raise NotFittedError(f"{self!r} is not fitted yet; call fit(y, u) first")

    @property
    def a_poly_(self) -> np.ndarray:
        r""":math:`A(q)` as ``[1, a_1, ..., a_na]``, coefficients of :math:`q^0, q^{-1}, \dots`."""
        self._check_fitted()
        return np.concatenate(([1.0], self.a_))

    @property
    def poles_(self) -> np.ndarray:
        """Poles of the model: the roots of :math:`z^{n_a} A(z)` (none for an FIR model)."""
        self._check_fitted()
        return np.roots(self.a_poly_) if self.a_.size else np.zeros(0, dtype=complex)

    @property
    def pole_max_(self) -> float:
        """Largest pole modulus (0 for an FIR model); below 1 the model is stable [-]."""
        poles = self.poles_
        return float(np.max(np.abs(poles))) if poles.size else 0.0

    @property
    def stable_(self) -> bool:
        """True when every pole lies strictly inside the unit circle."""
        return self.pole_max_ < 1.0

    @property
    def b_poly_(self) -> list[np.ndarray]:
        r"""Each :math:`B_j(q)` as coefficients of :math:`q^0, q^{-1}, \dots`.

        Leading zeros included (``nk_[j]`` of them).
        """
        self._check_fitted()
        return [np.concatenate((np.zeros(k), b)) for k, b in zip(self.nk_, self.b_, strict=True)]

    # ------------------------------------------------------------------ use
    def _history(self, past, need: int, width: int | None, name: str) -> np.ndarray:
        """The last ``need`` samples of a past record, zeros if none was given."""
        shape = (need,) if width is None else (need, width)
        if past is None:
            return np.zeros(shape)
        past = _as_output(past, name) if width is None else _as_inputs(past, width, name)
        if past.shape[0] < need:
            raise DataError(
                f"{name} has {past.shape[0]} sample(s) but {self!r} needs the last {need} "
                f"before the window (give n_lags_ = {self.n_lags_} to be safe)"
            )
        return past[past.shape[0] - need :]

    def simulate(self, u, y_init=None, u_init=None) -> np.ndarray:
        """
        Pure simulation (infinite prediction horizon) of the difference equation.

        Parameters
        ----------
        u : array_like, shape (N, n_inputs) or (N,)
            Inputs over the window to simulate. [unit of each input]
        y_init : array_like, shape (>= na,), optional
            Measured outputs just before the window, oldest first; the last ``na`` are used.
            Zeros if omitted. [unit of y]
        u_init : array_like, shape (>= max(nk + nb) - 1, n_inputs), optional
            Inputs just before the window, oldest first; the last ``max(nk + nb) - 1`` are
            used. Zeros if omitted. Passing the last ``n_lags_`` samples of both always works.
            [unit of each input]

        Returns
        -------
        ndarray, shape (N,)
            Simulated output over the window. [unit of y]
        """
        self._check_fitted()
        u = _as_inputs(u, self.n_inputs_)
        na = self.a_.size
        need_u = max(k + b for k, b in zip(self.nk_, self.nb_, strict=True)) - 1
        y_past = self._history(y_init, na, None, "y_init")
        u_past = self._history(u_init, need_u, self.n_inputs_, "u_init")
        return self._simulate(u, y_past, u_past)

    def _simulate(self, u: np.ndarray, y_past: np.ndarray, u_past: np.ndarray) -> np.ndarray:
        """Simulation from exactly the needed history (``na`` outputs, inputs as needed)."""
        n_steps, n_past_u = u.shape[0], u_past.shape[0]
        u_full = np.concatenate((u_past, u)) if n_past_u else u
        # The FIR part B(q) u, past inputs included (np.convolve: lfilter with a = [1] is
        # several times slower for these short filters).
        w = np.zeros(n_steps)
        for b_poly, column in zip(self.b_poly_, u_full.T, strict=True):
            w += np.convolve(column, b_poly)[n_past_u : n_past_u + n_steps]
        na = self.a_.size
        if na == 0:
            return w
        a_poly = self.a_poly_
        # Initial state of lfilter's transposed direct form II for 1/A(q) from the past
        # outputs (scipy.signal.lfiltic with b = [1], written out: na is at most a few):
        # zi[m] = -sum_{i=m+1}^{na} a_i y(-(i-m)), y(-1) being the newest past sample.
        zi = np.array([-(a_poly[m + 1 :] @ y_past[na - 1 - np.arange(na - m)]) for m in range(na)])
        with np.errstate(over="ignore", invalid="ignore"):
            return all_pole(a_poly, w, zi)

    def predict(self, y, u, horizon: int | float | None = 1) -> np.ndarray:
        r"""
        k-step-ahead prediction over a record whose first samples give the initial conditions.

        Parameters
        ----------
        y : array_like, shape (N,)
            Measured output over the record. [unit of y]
        u : array_like, shape (N, n_inputs) or (N,)
            Inputs over the record. [unit of each input]
        horizon : int, float or None, default 1
            Prediction horizon ``k`` in samples: ``y_hat[t]`` uses measured outputs up to
            ``t - k`` and all inputs up to ``t``. 1 = one-step prediction; ``None`` or
            ``np.inf`` = pure simulation (MATLAB ``compare``'s default). [samples]

        Returns
        -------
        ndarray, shape (N,)
            ``y_hat``. The first ``n_lags_`` samples are the initial conditions and are copied
            from ``y``; predictions start at sample ``n_lags_``. Where ``t - k`` falls inside
            the initial conditions the prediction runs from them (so ``horizon >= N`` equals
            :meth:`simulate` started from the first ``n_lags_`` samples). [unit of y]

        Raises
        ------
        ConfigError
            ``horizon`` is not a positive integer, ``None`` or ``inf``.
        DataError
            Bad data, or fewer than ``n_lags_`` samples.
        """
        self._check_fitted()
        y = _as_output(y)
        u = _as_inputs(u, self.n_inputs_)
        _check_lengths(y, u)
        n, n_total = self.n_lags_, y.shape[0]
        if n_total < n:
            raise DataError(f"{self!r} needs at least {n} samples of initial conditions")
        k = _horizon(horizon)

        y_hat = y.copy()
        if n_total == n:
            return y_hat
        na = self.a_.size
        need_u = max(kk + b for kk, b in zip(self.nk_, self.nb_, strict=True)) - 1
        if k >= n_total - n:
            y_hat[n:] = self._simulate(u[n:], y[n - na : n], u[n - need_u : n])
            return y_hat

        # Samples n .. n+k-2 are predicted from the initial conditions alone: a simulation.
        if k > 1:
            y_hat[n : n + k - 1] = self._simulate(
                u[n : n + k - 1], y[n - na : n], u[n - need_u : n]
            )
        # From n+k-1 on, the exact k-step predictor is a pair of FIR filters.
        if k == 1:
            # One step: the regressors times theta, the difference equation itself.
            y_hat[n:] = _regressors(y, u, na, self.nb_, self.nk_, n) @ self.theta_
            return y_hat
        f_k = all_pole(self.a_poly_, np.eye(1, int(k))[0])
        fir = np.zeros(n_total)
        for b_poly, column in zip(self.b_poly_, u.T, strict=True):
            fir += np.convolve(column, np.convolve(f_k, b_poly))[:n_total]
        g = -np.convolve(f_k, self.a_poly_)
        g[:k] = 0.0  # exactly zero in theory: y(t-k) is the newest measurement used
        if na:
            fir += np.convolve(y, g)[:n_total]
        y_hat[n + k - 1 :] = fir[n + k - 1 :]
        return y_hat

    def fit_percent(self, y, u, *, horizon: int | float | None) -> float:
        """
        FIT of the model's ``horizon``-step prediction on a record (see :meth:`predict`).

        Parameters
        ----------
        y : array_like, shape (N,)
            Measured output. [unit of y]
        u : array_like, shape (N, n_inputs) or (N,)
            Inputs. [unit of each input]
        horizon : int, float or None
            Required, so that the caller says which FIT is meant: 1 for one-step
            prediction, ``None`` or ``np.inf`` for simulation. [samples]

        Returns
        -------
        float
            FIT over samples ``n_lags_`` onwards (the first samples are initial
            conditions). [%]
        """
        y_hat = self.predict(y, u, horizon=horizon)
        y = _as_output(y)
        return metrics.fit_percent(y[self.n_lags_ :], y_hat[self.n_lags_ :])


def _horizon(horizon) -> float | int:
    """A prediction horizon as an int >= 1, or ``math.inf`` for ``None`` / ``inf``."""
    if horizon is None or (isinstance(horizon, float) and math.isinf(horizon)):
        return math.inf
    try:
        ok = not isinstance(horizon, bool) and float(horizon).is_integer() and horizon >= 1
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError(f"horizon must be an integer >= 1, None or inf, not {horizon!r}")
    return int(horizon)


def _as_records(records) -> list[tuple[np.ndarray, np.ndarray]]:
    """Validated ``(y, u)`` records with the same number of inputs, as float arrays."""
    records = list(records)
    if not records:
        raise DataError("fit_records needs at least one record")
    data: list[tuple[np.ndarray, np.ndarray]] = []
    for index, (y, u) in enumerate(records):
        label = f"record {index}: " if len(records) > 1 else ""
        y = _as_output(y, f"{label}y")
        u = _as_inputs(u, None, f"{label}u")
        if data and u.shape[1] != data[0][1].shape[1]:
            raise DataError(
                f"record {index} has {u.shape[1]} input column(s), record 0 has "
                f"{data[0][1].shape[1]}"
            )
        _check_lengths(y, u)
        data.append((y, u))
    return data


def _regressors(y, u, na, nb, nk, n_lags) -> np.ndarray:
    """Regressor matrix Φ with rows t = n_lags .. N-1, columns ordered like ``theta_``."""
    n_total = y.shape[0]
    m = n_total - n_lags
    phi = np.empty((m, na + sum(nb)))
    col = 0
    for i in range(1, na + 1):
        phi[:, col] = -y[n_lags - i : n_total - i]
        col += 1
    for j, (b, k) in enumerate(zip(nb, nk, strict=True)):
        for i in range(1, b + 1):
            lag = k + i - 1
            phi[:, col] = u[n_lags - lag : n_total - lag, j]
            col += 1
    return phi


def _column_names(na, nb, nk) -> list[str]:
    names = [f"-y(t-{i})" for i in range(1, na + 1)]
    for j, (b, k) in enumerate(zip(nb, nk, strict=True)):
        names += [f"u{j}(t-{k + i - 1})" for i in range(1, b + 1)]
    return names
