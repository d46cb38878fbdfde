r"""
Discrete-time state-space form of identified ARX models, for the controllers.

Each MISO ARX model becomes an observer-canonical realisation (exact, no approximation)

.. math::

    x(t+1) = A x(t) + B u(t), \qquad y(t) = C x(t) + D u(t)

with :math:`n = \max(n_a, \max_j(n_{k,j} + n_{b,j} - 1))` states. The per-output blocks are
stacked block-diagonally into one MIMO model whose input columns are split into manipulated
inputs (``B``, ``D``) and measured disturbances (``E``, ``F``):

.. math::

    x(t+1) = A x(t) + B u(t) + E d(t), \qquad y(t) = C x(t) + D u(t) + F d(t)

``D`` is non-zero only for a manipulated input with :math:`n_k = 0`; MATLAB's MPC rejects such a
model, and a controller that accepts it must treat :math:`y(k)` as depending on the move
decided at :math:`k`.

The state of the observer canonical form is a function of past data only,
:math:`x_i(t) = \sum_{k=i}^{n} [-a_k y(t-1-k+i) + \sum_j \beta_{j,k} u_j(t-1-k+i)]`, which
:func:`initial_state` evaluates so that a state-space simulation starts exactly where the ARX
simulation from the same measured history starts.

References
----------
.. [1] MathWorks, System Identification Toolbox documentation: ``idss``, ``ss`` of an ``idpoly``
   (observer canonical form).
.. [2] T. Kailath, Linear Systems, Prentice Hall, 1980, section 2.1.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import scipy.linalg

from hvaclab.errors import ConfigError, DataError
from hvaclab.ident.arx import ArxModel
from hvaclab.model.statespace import StateSpaceModel
from hvaclab.units import COLUMN_UNITS

__all__ = [
    "arx_to_statespace",
    "initial_state",
    "stack_models",
]


def _beta(model: ArxModel, n: int) -> np.ndarray:
    """beta[j, i] = coefficient of q^-i in input j's polynomial, i = 0..n."""
    beta = np.zeros((model.n_inputs_, n + 1))
    for j, poly in enumerate(model.b_poly_):
        beta[j, : poly.size] = poly
    return beta


def _padded_a(model: ArxModel, n: int) -> np.ndarray:
    a = np.zeros(n)
    a[: model.a_.size] = model.a_
    return a


def arx_to_statespace(model: ArxModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    r"""
    Observer canonical state-space realisation of a fitted MISO ARX model.

    Parameters
    ----------
    model : ArxModel
        A fitted model with ``n_inputs`` inputs.

    Returns
    -------
    A : ndarray, shape (n, n)
        First column :math:`-a_1 \dots -a_n` (:math:`a_i = 0` beyond ``na``), identity above
        the diagonal. [-]
    B : ndarray, shape (n, n_inputs)
        :math:`B_{i,j} = \beta_{j,i} - a_i \beta_{j,0}`. [unit of y / unit of u_j]
    C : ndarray, shape (1, n)
        :math:`[1, 0, \dots, 0]`. [-]
    D : ndarray, shape (1, n_inputs)
        :math:`\beta_{j,0}`, non-zero only where ``nk = 0``. [unit of y / unit of u_j]

    Notes
    -----
    ``n = max(na, max_j(nk_j + nb_j - 1))``. A static model (``na = 0`` and every input with
    ``nk = 0, nb = 1``) has ``n = 0``: ``A``, ``B``, ``C`` are empty and ``y = D u``.
    """
    model._check_fitted()
    n = model.n_lags_
    a = _padded_a(model, n)
    beta = _beta(model, n)
    A = np.zeros((n, n))
    if n:
        A[:, 0] = -a
        A[np.arange(n - 1), np.arange(1, n)] = 1.0
    B = (beta[:, 1:] - np.outer(beta[:, 0], a)).T
    C = np.zeros((1, n))
    if n:
        C[0, 0] = 1.0
    D = beta[:, :1].T.copy()
    return A, B, C, D


def _partition(manipulated, disturbances, n_inputs: int) -> tuple[list[int], list[int]]:
    mv = [int(i) for i in manipulated]
    dv = [int(i) for i in disturbances]
    if sorted(mv + dv) != list(range(n_inputs)):
        raise ConfigError(
            f"manipulated {tuple(mv)} and disturbances {tuple(dv)} must split the model's "
            f"{n_inputs} input columns 0..{n_inputs - 1}, each exactly once"
        )
    return mv, dv


def stack_models(
    models: Mapping[str, ArxModel],
    sample_time: float,
    manipulated: Sequence[int] = (0,),
    disturbances: Sequence[int] = (1,),
    *,
    input_names: Sequence[str] = ("speed", "temp_out"),
    units: Mapping[str, str] | None = None,
) -> StateSpaceModel:
    """
    Stack fitted MISO ARX models (same inputs) into one block-diagonal MIMO state space.

    Parameters
    ----------
    models : mapping of str to ArxModel
        Fitted models by output name; the outputs keep this order.
    sample_time : float
        Sampling period the models were identified at. [s]
    manipulated, disturbances : sequence of int, default (0,) and (1,)
        ARX input columns that are manipulated inputs (into ``B``, ``D``) and measured
        disturbances (into ``E``, ``F``); together they must list every column once.
    input_names : sequence of str, default ("speed", "temp_out")
        Name of each ARX input column.
    units : mapping of str to str, optional
        Unit per input or output name; names not given take
        :data:`hvaclab.units.COLUMN_UNITS`, else ``""``.

    Returns
    -------
    StateSpaceModel
        States ordered output by output (the first output's block first).

    Raises
    ------
    ConfigError
        No models, models with different numbers of inputs, or a bad input split.
    """
    if not isinstance(models, Mapping) or not models:
        raise ConfigError("models must be a non-empty mapping of output name to ArxModel")
    blocks = {name: arx_to_statespace(m) for name, m in models.items()}
    n_inputs = {m.n_inputs_ for m in models.values()}
    if len(n_inputs) != 1:
        raise ConfigError(f"all models must have the same inputs, got input counts {n_inputs}")
    (n_in,) = n_inputs
    mv, dv = _partition(manipulated, disturbances, n_in)
    names = tuple(input_names)
    if len(names) != n_in:
        raise ConfigError(f"input_names {names} must name all {n_in} ARX input columns")
    lookup = {**COLUMN_UNITS, **(units or {})}
    A = scipy.linalg.block_diag(*(b[0] for b in blocks.values()))
    C = scipy.linalg.block_diag(*(b[2] for b in blocks.values()))
    n = sum(b[0].shape[0] for b in blocks.values())
    A = A.reshape(n, n)  # block_diag of empty blocks may lose a dimension
    C = C.reshape(len(blocks), n)
    B_all = np.vstack([b[1] for b in blocks.values()]).reshape(n, n_in)
    D_all = np.vstack([b[3] for b in blocks.values()])
    return StateSpaceModel(
        A=A,
        B=B_all[:, mv],
        E=B_all[:, dv],
        C=C,
        D=D_all[:, mv],
        F=D_all[:, dv],
        sample_time=sample_time,
        input_names=tuple(names[i] for i in mv),
        disturbance_names=tuple(names[i] for i in dv),
        output_names=tuple(str(k) for k in models),
        output_units=tuple(lookup.get(str(k), "") for k in models),
        input_units=tuple(lookup.get(names[i], "") for i in mv),
        disturbance_units=tuple(lookup.get(names[i], "") for i in dv),
    )


def _one_state(model: ArxModel, y_past, u_past) -> np.ndarray:
    model._check_fitted()
    n = model.n_lags_
    a = _padded_a(model, n)
    beta = _beta(model, n)
    na = model.a_.size
    need_u = max(k + b for k, b in zip(model.nk_, model.nb_, strict=True)) - 1
    # Histories padded with zeros to n samples (the coefficients beyond na and beyond each
    # input's last lag are zero, so the padding never enters).
    y_hist = np.zeros(n)
    u_hist = np.zeros((n, model.n_inputs_))
    if na:
        y_hist[n - na :] = model._history(y_past, na, None, "y_past")
    if need_u:
        u_hist[n - need_u :] = model._history(u_past, need_u, model.n_inputs_, "u_past")
    # x_i = sum_{k=i..n} (-a_k y(t0-1-(k-i)) + beta_k . u(t0-1-(k-i))), with y_hist[-1] = y(t0-1)
    x = np.zeros(n)
    for i in range(1, n + 1):
        k = np.arange(i, n + 1)
        back = k - i + 1  # samples before t0
        x[i - 1] = np.sum(-a[k - 1] * y_hist[n - back]) + np.sum(beta[:, k].T * u_hist[n - back])
    return x


def initial_state(model, y_past, u_past) -> np.ndarray:
    """
    State at the first sample of a window, consistent with the measured data before it.

    Starting :meth:`StateSpaceModel.simulate` (or ``step``) from this state reproduces
    :meth:`ArxModel.simulate` with ``y_init=y_past, u_init=u_past`` exactly.

    Parameters
    ----------
    model : ArxModel or mapping of str to ArxModel
        One fitted model, or the mapping given to :func:`stack_models` (states concatenated
        in the same order).
    y_past : array_like
        Outputs before the window, oldest first: shape (>= na,) for one model; for a mapping,
        a mapping of the same names to such series, or an array of shape (N_past, n_y) with
        columns in the mapping's order. ``None`` means zeros. [output units]
    u_past : array_like, shape (N_past, n_inputs)
        ARX inputs before the window (all columns, manipulated and disturbance), oldest
        first; at least ``max(nk + nb) - 1`` rows. ``None`` means zeros. [input units]

    Returns
    -------
    ndarray, shape (n,)
        The state.
    """
    if isinstance(model, ArxModel):
        return _one_state(model, y_past, u_past)
    if not isinstance(model, Mapping) or not model:
        raise ConfigError("model must be an ArxModel or a non-empty mapping of them")
    names = list(model)
    if y_past is None:
        columns = dict.fromkeys(names)
    elif isinstance(y_past, Mapping):
        missing = [n for n in names if n not in y_past]
        if missing:
            raise DataError(f"y_past lacks output(s) {missing}")
        columns = {n: y_past[n] for n in names}
    else:
        arr = np.asarray(y_past, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != len(names):
            raise DataError(
                f"y_past must have shape (N_past, {len(names)}) for outputs {names}, "
                f"got {arr.shape}"
            )
        columns = {n: arr[:, i] for i, n in enumerate(names)}
    parts = [_one_state(model[n], columns[n], u_past) for n in names]
    return np.concatenate(parts) if parts else np.zeros(0)
