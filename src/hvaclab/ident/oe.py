r"""
Output-error (OE) estimation: ARX coefficients refined to minimise the *simulation* error.

The ARX structure's coefficients, refined to minimise the simulation error instead of the one-step
equation error.

An ARX fit minimises :math:`\sum (A(q) y - B(q) u)^2`, which weights the residual by
:math:`A(q)`, a high-pass filter for a slow thermal system: it fits the fast dynamics and
leaves the slow ones (the building mass, hours to days) poorly determined. Here that is the
difference between a model that sees pre-cooling in the morning still helping in the afternoon
and one that forgets it within two hours. The output-error model

.. math::

    y(t) = \sum_j \frac{B_j(q)}{F(q)} u_j(t) + e(t)

has the same transfer function as the ARX model with :math:`A = F`, so it converts to the
same state space (:func:`hvaclab.ident.statespace.arx_to_statespace`), but its coefficients
minimise :math:`\sum_t (y(t) - \hat y_{sim}(t))^2` over the estimation record, started from the
measured samples before it (MATLAB's ``oe`` with the ARX estimate as initial guess; Ljung,
*System Identification*, 2nd ed., section 4.2). The minimisation is Levenberg-Marquardt on the
exact simulation residuals (:func:`scipy.optimize.least_squares`), each residual evaluation one
``lfilter`` call.

Because the noise model is 1, the k-step predictor of an OE model is its simulation for every
k; :meth:`OutputErrorModel.predict` returns that.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from hvaclab.errors import DataError
from hvaclab.ident import metrics
from hvaclab.ident.arx import ArxModel, _as_records, _horizon
from hvaclab.model.filters import all_pole

__all__ = ["OutputErrorModel"]

#: Largest pole modulus accepted for the refined model: a simulation model must be stable.
_STABLE = 1.0 - 1e-9
#: Bound on a residual of a diverging trial simulation. [unit of y]
_RESID_MAX = 1e6


class OutputErrorModel(ArxModel):
    r"""
    MISO output-error model :math:`y = \sum_j B_j/F\, u_j + e`.

    Estimated by minimising the simulation error from the ARX estimate.

    Parameters and attributes are those of :class:`~hvaclab.ident.arx.ArxModel` (``a_`` holds
    the coefficients of :math:`F(q)`), with these differences:

    Attributes
    ----------
    loss_ : float
        Mean squared *simulation* error on the estimation samples. [unit of y²]
    param_cov_ : ndarray
        :math:`\hat\sigma^2 (J^\top J)^{+}` from the Jacobian of the simulation residuals at
        the estimate.
    arx_theta_ : ndarray
        The ARX estimate (the refinement starts from it, unstable poles reflected).
    arx_loss_ : float
        Mean squared simulation error of that ARX estimate. [unit of y²]
    n_evaluations_ : int
        Residual evaluations used by the minimisation.

    Examples
    --------
    >>> model = OutputErrorModel(na=3, nb=(3, 3), nk=(1, 0)).fit(y, u)  # doctest: +SKIP
    >>> model.loss_ <= model.arx_loss_  # doctest: +SKIP
    True
    """

    def __repr__(self) -> str:
        return "OutputErrorModel" + super().__repr__()[len("ArxModel") :]

    def _set_theta(self, theta: np.ndarray) -> None:
        na = len(self.a_)
        self.theta_ = np.asarray(theta, dtype=float).copy()
        self.a_ = self.theta_[:na].copy()
        splits = np.cumsum((na, *self.nb_))
        self.b_ = [self.theta_[splits[j] : splits[j + 1]].copy() for j in range(len(self.nb_))]

    def _sim_residuals(self, theta, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Simulation error on samples ``n_lags_`` onwards for coefficients ``theta``."""
        self._set_theta(theta)
        n, na = self.n_lags_, len(self.a_)
        need_u = max(k + b for k, b in zip(self.nk_, self.nb_, strict=True)) - 1
        with np.errstate(over="ignore", invalid="ignore"):
            y_sim = self._simulate(u[n:], y[n - na : n], u[n - need_u : n])
            resid = y_sim - y[n:]
        # An unstable trial step diverges; a large bounded residual makes the solver reject it.
        return np.clip(np.nan_to_num(resid, nan=_RESID_MAX), -_RESID_MAX, _RESID_MAX)

    def _sim_jacobian(self, theta, y: np.ndarray, u: np.ndarray, resid=None) -> np.ndarray:
        r"""
        Exact Jacobian of :meth:`_sim_residuals`.

        With the initial conditions fixed,
        :math:`F(q)\,\partial\hat y/\partial f_i = -q^{-i}\hat y` and
        :math:`F(q)\,\partial\hat y/\partial b_{j,i} = q^{-n_{k,j}-i+1} u_j`, all columns filtered
        by :math:`1/F(q)` in one call (:func:`~hvaclab.model.filters.all_pole`).
        """
        n, na = self.n_lags_, len(self.a_)
        n_total = y.shape[0]
        if resid is None:  # else: the simulation residuals at theta, already set on self
            resid = self._sim_residuals(theta, y, u)
        y_full = y.copy()
        y_full[n:] = resid + y[n:]
        drive = np.empty((n_total - n, theta.size))
        for i in range(1, na + 1):
            drive[:, i - 1] = -y_full[n - i : n_total - i]
        col = na
        for j, (k, nb) in enumerate(zip(self.nk_, self.nb_, strict=True)):
            for i in range(nb):
                lag = k + i
                drive[:, col] = u[n - lag : n_total - lag, j]
                col += 1
        with np.errstate(over="ignore", invalid="ignore"):
            jac = all_pole(self.a_poly_, drive)
        return np.where(np.isfinite(jac), jac, 0.0)

    def fit(self, y, u) -> OutputErrorModel:
        """
        Estimate by ARX, then refine the coefficients on the simulation error.

        Parameters
        ----------
        y : array_like, shape (N,)
            Measured output. [any unit]
        u : array_like, shape (N, n_inputs) or (N,)
            Measured inputs. [any unit per column]

        Returns
        -------
        OutputErrorModel
            ``self``, fitted. The refinement starts from the ARX estimate, its unstable poles
            (if any) reflected into the unit circle; if it would end unstable or worse than its
            start, the start is kept (so the model is stable whenever ARX's is, and often when
            it is not).

        Raises
        ------
        ConfigError, DataError
            As :meth:`ArxModel.fit`.
        """
        return self.fit_records([(y, u)])

    def fit_records(self, records) -> OutputErrorModel:
        """
        :meth:`fit` over several records (experiments).

        The ARX start from all of them (:meth:`ArxModel.fit_records`), then the summed simulation
        error of every record, each simulated from its own first samples.

        Parameters
        ----------
        records : sequence of (y, u)

        Returns
        -------
        OutputErrorModel
            ``self``, fitted.
        """
        data = _as_records(records)
        self._fit_arrays(data)  # the ARX estimate
        na = len(self.a_)
        arx_theta = self.theta_.copy()
        last = {}  # the solver asks for the Jacobian where it has just simulated

        def residuals(theta):
            last["theta"] = theta.copy()
            last["resid"] = [self._sim_residuals(theta, y, u) for y, u in data]
            return np.concatenate(last["resid"])

        def jacobian(theta):
            if "theta" not in last or not np.array_equal(last["theta"], theta):
                residuals(theta)
            self._set_theta(theta)
            pairs = zip(data, last["resid"], strict=True)
            return np.vstack([self._sim_jacobian(theta, y, u, r) for (y, u), r in pairs])

        # A simulation model must be stable: an unstable ARX estimate (it happens on poorly
        # exciting data) starts from its poles reflected into the unit circle, as MATLAB's oe.
        theta0 = np.r_[_stabilised(arx_theta[:na]), arx_theta[na:]]
        start_resid = residuals(theta0)
        start_loss = float(start_resid @ start_resid) / start_resid.size
        arx_resid = residuals(arx_theta)
        self.arx_loss_ = float(arx_resid @ arx_resid) / arx_resid.size
        # Scale each parameter by its starting magnitude so the steps are relative.
        scale = np.maximum(np.abs(theta0), 1e-6)
        sol = scipy.optimize.least_squares(
            residuals, theta0, jac=jacobian, method="lm", x_scale=scale, xtol=1e-10,
            ftol=1e-10, max_nfev=20 * (theta0.size + 1),
        )  # fmt: skip
        theta, resid = sol.x, sol.fun
        loss = float(resid @ resid) / resid.size
        if not np.isfinite(loss) or loss > start_loss or _pole_max(theta[:na]) >= _STABLE:
            theta, resid, loss = theta0, start_resid, start_loss
        if _pole_max(theta[:na]) >= _STABLE:  # nothing stable found: the ARX estimate stays
            theta = arx_theta
            resid = residuals(theta)
            loss = float(resid @ resid) / resid.size
        m, d = resid.size, theta.size
        if m <= d:
            raise DataError(f"{self!r} needs more than {d} samples for its {d} parameters")
        jac = jacobian(theta)
        self._set_theta(theta)
        self.arx_theta_ = arx_theta
        self.n_evaluations_ = int(sol.nfev)
        self.loss_ = loss
        self.n_samples_ = m
        self.noise_variance_ = float(resid @ resid) / (m - d)
        self.param_cov_ = self.noise_variance_ * np.linalg.pinv(jac.T @ jac)
        self.param_std_ = np.sqrt(np.clip(np.diag(self.param_cov_), 0.0, None))
        self.fpe_ = metrics.fpe(self.loss_, m, d)
        self.naic_ = metrics.naic(self.loss_, m, d) if self.loss_ > 0 else -np.inf
        return self

    def predict(self, y, u, horizon: int | float | None = 1) -> np.ndarray:
        """
        The model's prediction over a record: its simulation from the first ``n_lags_`` samples.

        For an output-error model every k-step predictor is that simulation (the horizon is
        checked, then ignored).

        See :meth:`ArxModel.predict` for the parameters and the return value.
        """
        _horizon(horizon)  # checked, then ignored
        return super().predict(y, u, horizon=None)


def _pole_max(f_coefficients: np.ndarray) -> float:
    """Largest pole modulus of F(q) = 1 + f_1 q^-1 + ... (0 for an FIR model)."""
    if f_coefficients.size == 0:
        return 0.0
    return float(np.max(np.abs(np.roots(np.r_[1.0, f_coefficients]))))


def _stabilised(f_coefficients: np.ndarray) -> np.ndarray:
    """F(q) with every pole outside the unit circle reflected to 1 / conj(pole)."""
    if _pole_max(f_coefficients) < _STABLE:
        return f_coefficients.copy()
    poles = np.roots(np.r_[1.0, f_coefficients])
    outside = np.abs(poles) >= _STABLE
    poles[outside] = 1.0 / np.conj(poles[outside])
    poles = np.where(np.abs(poles) >= _STABLE, poles * 0.99, poles)  # poles on the circle
    return np.real(np.poly(poles))[1:]
