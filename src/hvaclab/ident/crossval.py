"""
Blocked cross-validation of ARX structures: a FIT that does not hang on one split.

The study scores every structure by its simulation FIT on the last 30 % of one record. On a
short record that score swings: a structure whose slowest pole the data barely determine can
gain or lose tens of FIT points when the data change in the fourth digit, and the best
structure changes with it. Cross-validation scores a structure on every part of the record
instead: the record is cut into ``folds`` contiguous blocks, the model is estimated on the
others (as separate records, so no block's samples are lags of another's:
:meth:`~hvaclab.ident.arx.ArxModel.fit_records`), simulated over the block from the block's
first samples, and the blocks' errors are pooled into one FIT.

References
----------
.. [1] L. Ljung, System Identification: Theory for the User, 2nd ed., Prentice Hall, 1999,
   section 16.5 (cross-validation, model structure selection).
.. [2] S. Arlot, A. Celisse, "A survey of cross-validation procedures for model selection",
   Statistics Surveys 4 (2010), section 8.1 (blocked folds for dependent data).
"""

from __future__ import annotations

import itertools
import numbers

import numpy as np
import pandas as pd

from hvaclab.errors import ConfigError, DataError
from hvaclab.ident.arx import ArxModel

__all__ = ["add_cross_validation", "blocks", "cross_validated_fit"]

#: Smallest usable block: a block must hold more samples than the structure's lags and leave
#: some to score. [samples]
MIN_BLOCK = 8


def blocks(n_samples: int, folds: int) -> list[tuple[int, int]]:
    """
    Contiguous blocks covering ``range(n_samples)``, as equal as whole samples allow.

    Parameters
    ----------
    n_samples : int
        Record length. [samples]
    folds : int
        Number of blocks, >= 2. [-]

    Returns
    -------
    list of (start, stop)
        Half-open sample ranges, in order.

    Raises
    ------
    ConfigError
        ``folds`` is not an integer >= 2, or the blocks would be shorter than
        :data:`MIN_BLOCK` samples.
    """
    if isinstance(folds, bool) or not isinstance(folds, numbers.Integral) or folds < 2:
        raise ConfigError(f"folds must be an integer >= 2, got {folds!r}")
    if n_samples < folds * MIN_BLOCK:
        raise ConfigError(
            f"{n_samples} samples make {folds} blocks shorter than {MIN_BLOCK} samples; "
            "use fewer folds or a longer record"
        )
    edges = np.linspace(0, n_samples, folds + 1).round().astype(int)
    return [(int(a), int(b)) for a, b in itertools.pairwise(edges)]


def cross_validated_fit(model: ArxModel, y, u, folds: int = 5) -> tuple[float, bool]:
    r"""
    Simulation FIT of a structure by blocked cross-validation, and whether it stayed stable.

    Parameters
    ----------
    model : ArxModel
        An unfitted model of the structure (an :class:`ArxModel` or an
        :class:`~hvaclab.ident.oe.OutputErrorModel`); it is not modified.
    y : array_like, shape (N,)
        Output record. [unit of y]
    u : array_like, shape (N, n_inputs)
        Input record. [unit of each input]
    folds : int, default 5
        Number of blocks. [-]

    Returns
    -------
    fit : float
        :math:`100 (1 - \sqrt{\sum_f \lVert y_f - \hat y_f\rVert^2} /
        \sqrt{\sum_f \lVert y_f - \bar y_f\rVert^2})`: each block ``f`` simulated by the model
        estimated on the other blocks, from the block's first ``n_lags_`` samples, and
        compared with the block's own mean. ``-inf`` if a simulation diverged, NaN if no
        block could be scored. [%]
    stable : bool
        Whether every block's model is stable.

    Raises
    ------
    ConfigError
        Bad ``folds`` (see :func:`blocks`).
    """
    y = np.asarray(y, dtype=float)
    u = np.asarray(u, dtype=float)
    error = spread = 0.0
    stable, scored = True, False
    for start, stop in blocks(y.shape[0], folds):
        records = [(y[a:b], u[a:b]) for a, b in ((0, start), (stop, y.shape[0])) if b - a > 0]
        fitted = type(model)(**model.get_params())
        try:
            fitted.fit_records([r for r in records if r[0].shape[0] > _lags(model, u)])
        except DataError:
            continue  # the other blocks cannot estimate it: this block is not scored
        n = fitted.n_lags_
        y_block, u_block = y[start:stop], u[start:stop]
        if y_block.shape[0] <= n + 1:
            continue
        stable = stable and fitted.stable_
        measured = y_block[n:]
        with np.errstate(over="ignore", invalid="ignore"):
            simulated = fitted.predict(y_block, u_block, horizon=None)[n:]
            error += float(np.sum((measured - simulated) ** 2))
        spread += float(np.sum((measured - measured.mean()) ** 2))
        scored = True
    if not scored or spread == 0.0:
        return float("nan"), stable
    if not np.isfinite(error):
        return -float("inf"), False
    return 100.0 * (1.0 - np.sqrt(error / spread)), stable


def _lags(model: ArxModel, u: np.ndarray) -> int:
    """The lags of a model's structure on inputs like ``u``, before it is fitted."""
    params = model.get_params()
    nb, nk = (np.broadcast_to(np.atleast_1d(params[k]), u.shape[1]) for k in ("nb", "nk"))
    return int(max(params["na"], *(nk + nb - 1)))


def add_cross_validation(
    table: pd.DataFrame, outputs, inputs, *, folds: int = 5, estimator: str = "arx",
    n_samples: int | None = None,
) -> pd.DataFrame:  # fmt: skip
    """
    Add each structure's cross-validated FIT to :func:`~hvaclab.ident.search.order_search`'s table.

    Parameters
    ----------
    table : pandas.DataFrame
        The order-search table.
    outputs : mapping of str to array_like
        The outputs the table was made from. [glossary unit]
    inputs : array_like, shape (N, n_inputs)
        Its inputs. [glossary unit per column]
    folds : int, default 5
        Blocks of the cross-validation (:func:`cross_validated_fit`). [-]
    estimator : {"arx", "oe"}, default "arx"
    n_samples : int, optional
        Cross-validate on the first ``n_samples`` only (the estimation part, so that the test
        part stays unseen by the choice); default: the whole record. [samples]

    Returns
    -------
    pandas.DataFrame
        A copy with the columns ``fit_cv`` [%] and ``stable_cv`` (every block's model stable).
    """
    from hvaclab.ident.search import ArxStructure

    names = table.attrs.get("input_names") or tuple(
        c[3:] for c in table.columns if c.startswith("nk_")
    )
    u = np.asarray(inputs, dtype=float)[:n_samples]
    fits, stable = [], []
    for row in table.itertuples(index=False):
        delays = tuple(int(getattr(row, f"nk_{n}")) for n in names)
        model = ArxStructure(int(row.na), int(row.nb), int(row.nk), delays).model(estimator)
        y = np.asarray(outputs[row.output], dtype=float)[:n_samples]
        fit, ok = cross_validated_fit(model, y, u, folds)
        fits.append(fit)
        stable.append(ok and np.isfinite(fit))
    out = table.copy()
    out["fit_cv"] = fits
    out["stable_cv"] = stable
    return out
