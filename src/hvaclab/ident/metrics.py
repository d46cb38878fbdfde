r"""
Quality measures of identified models.

The definitions are the MATLAB System Identification Toolbox's.

All functions are pure and vectorised: ``loss``, ``n_samples`` and ``n_params`` may be scalars
or arrays that broadcast. ``loss`` is the determinant of the residual covariance
:math:`V = \det(E^\top E / N)`, which for one output is the mean squared one-step prediction
error on the estimation data.

``fit_percent`` compares whatever prediction it is given: it does not know whether ``y_hat``
is a one-step prediction or a pure simulation. Callers must say which in the name they store
it under (hvaclab uses ``fit_sim_*`` for simulation, the MATLAB ``compare`` default, and
``fit_1step_*`` for one-step prediction, which is near 100 % for any ARX model and useless for
choosing orders).

References
----------
.. [1] MathWorks, System Identification Toolbox documentation: ``fpe``, ``aic``
   ("Akaike's Information Criterion"), ``goodnessOfFit``, ``compare``.
.. [2] L. Ljung, System Identification: Theory for the User, 2nd ed., Prentice Hall, 1999,
   section 16.4.
"""

from __future__ import annotations

import numpy as np

from hvaclab.errors import DataError

__all__ = ["aic", "aicc", "bic", "fit_percent", "fpe", "loss", "naic"]

_LOG_2PI = float(np.log(2.0 * np.pi))


def _out(value):
    """A 0-d result as a Python float, anything else as an array."""
    value = np.asarray(value, dtype=float)
    return float(value) if value.ndim == 0 else value


def _check_counts(n_samples, n_params):
    n_samples = np.asarray(n_samples, dtype=float)
    n_params = np.asarray(n_params, dtype=float)
    if np.any(n_samples <= 0):
        raise DataError(f"n_samples must be positive, got {n_samples}")
    if np.any(n_params < 0):
        raise DataError(f"n_params must be >= 0, got {n_params}")
    return n_samples, n_params


def loss(residuals) -> float:
    r"""
    Loss function :math:`V = \det(E^\top E / N)` of prediction errors.

    Parameters
    ----------
    residuals : array_like, shape (N,) or (N, ny)
        Prediction errors, one row per sample and one column per output. [unit of the output]

    Returns
    -------
    float
        :math:`V`; for one output the mean squared error. [unit² per output]

    Raises
    ------
    DataError
        Empty or non-finite residuals.
    """
    e = np.asarray(residuals, dtype=float)
    if e.ndim == 1:
        e = e[:, None]
    if e.ndim != 2 or e.shape[0] == 0:
        raise DataError(f"residuals must have shape (N,) or (N, ny) with N > 0, got {e.shape}")
    if not np.all(np.isfinite(e)):
        raise DataError("residuals contain NaN or infinite values")
    n = e.shape[0]
    if e.shape[1] == 1:
        return float(e[:, 0] @ e[:, 0] / n)
    return float(np.linalg.det(e.T @ e / n))


def fpe(loss, n_samples, n_params):
    r"""
    Akaike's final prediction error.

    Parameters
    ----------
    loss : float or array_like
        Loss function :math:`V` on the estimation data (see :func:`loss`). [unit²]
    n_samples : int or array_like
        Number of estimation samples :math:`N` the loss was computed on. [-]
    n_params : int or array_like
        Number of free parameters :math:`d` (for ARX, na + sum of nb). [-]

    Returns
    -------
    float or ndarray
        :math:`\mathrm{FPE} = V (1 + d/N) / (1 - d/N)`. [unit²]

    Raises
    ------
    DataError
        :math:`d \geq N` (the criterion is undefined) or a non-positive N.

    Examples
    --------
    MathWorks' documented example:

    >>> round(fpe(1.6575, 300, 6), 4)
    1.7252
    """
    n, d = _check_counts(n_samples, n_params)
    if np.any(d >= n):
        raise DataError(f"FPE needs fewer parameters than samples, got d={d}, N={n}")
    return _out(np.asarray(loss, dtype=float) * (1.0 + d / n) / (1.0 - d / n))


def naic(loss, n_samples, n_params):
    r"""
    Normalised Akaike information criterion, :math:`\log V + 2 d / N`.

    Parameters
    ----------
    loss : float or array_like
        Loss function :math:`V` on the estimation data. [unit²]
    n_samples : int or array_like
        Number of estimation samples :math:`N`. [-]
    n_params : int or array_like
        Number of free parameters :math:`d`. [-]

    Returns
    -------
    float or ndarray
        nAIC (natural logarithm). [-]

    Examples
    --------
    >>> round(naic(1.6575, 300, 6), 4)
    0.5453
    """
    n, d = _check_counts(n_samples, n_params)
    return _out(np.log(np.asarray(loss, dtype=float)) + 2.0 * d / n)


def aic(loss, n_samples, n_params, n_outputs=1):
    r"""
    Raw Akaike information criterion.

    :math:`N \log V + 2 d + N n_y (\log 2\pi + 1)`.

    Parameters
    ----------
    loss : float or array_like
        Loss function :math:`V` on the estimation data. [unit²]
    n_samples : int or array_like
        Number of estimation samples :math:`N`. [-]
    n_params : int or array_like
        Number of free parameters :math:`d`. [-]
    n_outputs : int, default 1
        Number of outputs :math:`n_y`. [-]

    Returns
    -------
    float or ndarray
        AIC. [-]

    Examples
    --------
    >>> round(aic(1.6575, 300, 6), 1)
    1015.0
    """
    n, d = _check_counts(n_samples, n_params)
    v = np.asarray(loss, dtype=float)
    return _out(n * np.log(v) + 2.0 * d + n * n_outputs * (_LOG_2PI + 1.0))


def aicc(loss, n_samples, n_params, n_outputs=1):
    r"""
    Small-sample corrected AIC, :math:`\mathrm{AIC} + 2 d (d + 1) / (N - d - 1)`.

    Parameters
    ----------
    loss : float or array_like
        Loss function :math:`V` on the estimation data. [unit²]
    n_samples : int or array_like
        Number of estimation samples :math:`N`. [-]
    n_params : int or array_like
        Number of free parameters :math:`d`. [-]
    n_outputs : int, default 1
        Number of outputs :math:`n_y`. [-]

    Returns
    -------
    float or ndarray
        AICc. [-]

    Raises
    ------
    DataError
        :math:`N - d - 1 \leq 0`.

    Examples
    --------
    >>> round(aicc(1.6575, 300, 6), 1)
    1015.2
    """
    n, d = _check_counts(n_samples, n_params)
    if np.any(n - d - 1 <= 0):
        raise DataError(f"AICc needs N - d - 1 > 0, got d={d}, N={n}")
    return _out(aic(loss, n, d, n_outputs) + 2.0 * d * (d + 1.0) / (n - d - 1.0))


def bic(loss, n_samples, n_params, n_outputs=1):
    r"""
    Bayesian information criterion.

    :math:`N \log V + N (n_y \log 2\pi + 1) + d \log N`.

    Parameters
    ----------
    loss : float or array_like
        Loss function :math:`V` on the estimation data. [unit²]
    n_samples : int or array_like
        Number of estimation samples :math:`N`. [-]
    n_params : int or array_like
        Number of free parameters :math:`d`. [-]
    n_outputs : int, default 1
        Number of outputs :math:`n_y`. [-]

    Returns
    -------
    float or ndarray
        BIC. [-]

    Examples
    --------
    >>> round(bic(1.6575, 300, 6), 1)
    1037.2
    """
    n, d = _check_counts(n_samples, n_params)
    v = np.asarray(loss, dtype=float)
    return _out(n * np.log(v) + n * (n_outputs * _LOG_2PI + 1.0) + d * np.log(n))


def fit_percent(y, y_hat):
    r"""
    Normalised root-mean-square fit, per output column.

    :math:`100 (1 - \lVert y - \hat y\rVert / \lVert y - \bar y\rVert)`.

    Parameters
    ----------
    y : array_like, shape (N,) or (N, ny)
        Measured output. [unit of the output]
    y_hat : array_like, same shape as ``y``
        Model output to compare: a simulation or a k-step prediction; the caller must record
        which. [unit of the output]

    Returns
    -------
    float or ndarray of shape (ny,)
        FIT; 100 is a perfect match, 0 is no better than the mean, and a prediction that
        diverged (non-finite values) scores ``-inf``. [%]

    Raises
    ------
    DataError
        Shapes differ, ``y`` is empty, non-finite or constant (the FIT is then undefined).
    """
    y = np.asarray(y, dtype=float)
    y_hat = np.asarray(y_hat, dtype=float)
    if y.shape != y_hat.shape:
        raise DataError(f"y and y_hat must have the same shape, got {y.shape} and {y_hat.shape}")
    if y.ndim not in (1, 2) or y.shape[0] == 0:
        raise DataError(f"y must have shape (N,) or (N, ny) with N > 0, got {y.shape}")
    if not np.all(np.isfinite(y)):
        raise DataError("measured y contains NaN or infinite values")
    spread = np.linalg.norm(y - y.mean(axis=0), axis=0)
    if np.any(spread == 0.0):
        raise DataError("measured y is constant, so its FIT is undefined")
    with np.errstate(over="ignore", invalid="ignore"):
        error = np.linalg.norm(y - y_hat, axis=0)
        result = 100.0 * (1.0 - error / spread)
    result = np.where(np.isfinite(result), result, -np.inf)
    return _out(result)
