"""
Grid search over ARX structures (na, nb, nk) for several outputs, and one structure for all.

The structure shared by all outputs is chosen as in the study's identification (its Table 2).

Each output gets its own MISO ARX model on the same inputs. The record is split in time:
the first ``train_fraction`` (70 %) estimates the model and gives the information criteria
(loss, FPE, nAIC, AIC, AICc, BIC, all on estimation data); the rest (30 %) is the test part,
where the model is compared with the measurement

- in pure simulation (``fit_sim_test``, MATLAB ``compare``'s default; the study chose orders
  by it, :func:`hvaclab.ident.pipeline.identify` by its blocked cross-validated counterpart,
  :mod:`hvaclab.ident.crossval`), started from the measured samples just before the test part,
  and
- in one-step prediction (``fit_1step_test``), reported for completeness: it is near 100 % for
  almost any ARX model and says little about a model used for prediction over a horizon.

Example
-------
>>> table = order_search({"temp_in": temp_in, "power_elec": power_elec}, inputs)  # doctest: +SKIP
>>> choice = select_structure(table)  # doctest: +SKIP
>>> model = choice["selected"].model().fit(temp_in, inputs)  # doctest: +SKIP
"""

from __future__ import annotations

import itertools
import numbers
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from hvaclab.errors import ConfigError, DataError
from hvaclab.ident import metrics
from hvaclab.ident.arx import ArxModel, _as_inputs, _as_output
from hvaclab.ident.oe import OutputErrorModel

__all__ = [
    "TABLE_COLUMNS",
    "ArxStructure",
    "SearchResult",
    "order_search",
    "record_search",
    "select_structure",
    "summary_table",
]

#: Columns of :func:`order_search`'s table, in order; then ``n_samples`` and one
#: ``nk_<input name>`` column per input.
TABLE_COLUMNS = (
    "output",
    "na",
    "nb",
    "nk",
    "n_params",
    "loss",
    "fpe",
    "naic",
    "aic",
    "aicc",
    "bic",
    "fit_sim_test",
    "fit_1step_test",
    "pole_max",
    "stable",
    "fpe_multi",
    "naic_multi",
)
#: Scale of an output to the study's units for the multi-output criteria: powers in kW
#: (hvaclab's series are in W), temperatures in °C.
STUDY_UNIT_SCALE = {"power_": 1e-3}


def _study_scale(name: str) -> float:
    return next((v for k, v in STUDY_UNIT_SCALE.items() if name.startswith(k)), 1.0)


def multi_output_criteria(residuals, n_params: int) -> tuple[float, float]:
    r"""
    MATLAB's multi-output FPE and nAIC of one structure from its outputs' residuals.

    .. math::

        V = \det\Big(\frac{1}{N} E^T E\Big), \quad
        \mathrm{FPE} = V \frac{1 + d/N}{1 - d/N}, \quad
        \mathrm{nAIC} = \log V + \frac{2 d}{N}

    Parameters
    ----------
    residuals : array_like, shape (N, n_outputs)
        Prediction errors on the estimation data, one column per output, in the units the
        criteria are wanted in (the study's: °C and kW). [output units]
    n_params : int
        Estimated parameters of all outputs together, ``d``. [-]

    Returns
    -------
    fpe, naic : float
        NaN when ``d >= N`` or the loss matrix is singular.

    References
    ----------
    .. [1] MathWorks, System Identification Toolbox: ``fpe`` and ``aic`` (normalized AIC) for
       multi-output models, loss function det(E'E/N).
    """
    e = np.asarray(residuals, dtype=float)
    if e.ndim == 1:
        e = e[:, None]
    n = e.shape[0]
    if n == 0 or n_params >= n:
        return float("nan"), float("nan")
    v = float(np.linalg.det(e.T @ e / n))
    if not v > 0.0:
        return float("nan"), float("nan")
    ratio = n_params / n
    return v * (1.0 + ratio) / (1.0 - ratio), float(np.log(v) + 2.0 * ratio)


_KEY = ["na", "nb", "nk"]


@dataclass(frozen=True)
class ArxStructure:
    """One ARX structure of the grid, the same for every output."""

    na: int
    """Number of poles. [-]"""
    nb: int
    """Number of B coefficients, the same for every input. [-]"""
    nk: int
    """Delay of the grid point; inputs with a minimum delay use ``nk_per_input``. [samples]"""
    nk_per_input: tuple[int, ...]
    """Delay actually used for each input, ``max(nk, nk_min_per_input[j])``. [samples]"""

    @property
    def label(self) -> str:
        """The study's notation, ``"(2,2,0)"``; per-input delays shown when they differ."""
        if all(k == self.nk for k in self.nk_per_input):
            return f"({self.na},{self.nb},{self.nk})"
        return f"({self.na},{self.nb},{tuple(self.nk_per_input)})".replace(" ", "")

    @property
    def n_params(self) -> int:
        """Free parameters of one output's model, ``na + nb * n_inputs`` [-]."""
        return self.na + self.nb * len(self.nk_per_input)

    def model(self, estimator: str = "arx") -> ArxModel:
        """
        An unfitted model with this structure.

        An :class:`ArxModel` (``estimator="arx"``) or an
        :class:`~hvaclab.ident.oe.OutputErrorModel` (``"oe"``).
        """
        if estimator not in ESTIMATORS:
            raise ConfigError(f"unknown estimator {estimator!r}; expected one of {ESTIMATORS}")
        cls = ArxModel if estimator == "arx" else _oe_class()
        return cls(na=self.na, nb=(self.nb,) * len(self.nk_per_input), nk=tuple(self.nk_per_input))


#: What :func:`select_structure` can rank by: the simulation FIT on the test part (the
#: study's) or the blocked cross-validated FIT (:mod:`hvaclab.ident.crossval`).
CRITERIA = ("fit_sim_test", "fit_cv")
#: Estimators :func:`order_search` can use: equation error (ARX) or simulation error (OE).
ESTIMATORS = ("arx", "oe")


def _oe_class():

    return OutputErrorModel


def _orders(values, name: str, minimum: int) -> list[int]:
    if isinstance(values, numbers.Integral):
        values = [values]
    if not isinstance(values, Iterable):
        raise ConfigError(f"{name} must be an int or an iterable of ints, got {values!r}")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < minimum:
            raise ConfigError(f"{name} values must be integers >= {minimum}, got {v!r}")
        out.append(int(v))
    if not out:
        raise ConfigError(f"{name} is empty; give at least one order")
    return sorted(set(out))


def order_search(
    outputs: Mapping[str, np.ndarray],
    inputs,
    *,
    na: Iterable[int] = range(1, 5),
    nb: Iterable[int] = range(1, 5),
    nk: Iterable[int] = range(0, 3),
    train_fraction: float = 0.7,
    input_names: Sequence[str] = ("speed", "temp_out"),
    nk_min_per_input: Sequence[int] | None = None,
    estimator: str = "arx",
) -> pd.DataFrame:
    """
    Fit every ARX structure of a grid to every output and score it.

    Parameters
    ----------
    outputs : mapping of str to array_like, each shape (N,)
        Measured outputs by name, e.g. ``{"temp_in": ..., "power_elec": ...}``. [glossary unit]
    inputs : array_like, shape (N, n_inputs)
        Measured inputs shared by all outputs, columns named by ``input_names``.
        [glossary unit per column]
    na, nb, nk : iterable of int
        Grid values of the number of poles (>= 0), of B coefficients (>= 1, the same for every
        input) and of the delay (>= 0, the same for every input unless raised by
        ``nk_min_per_input``). The default grid has 4 x 4 x 3 = 48 structures. [-], [-], [samples]
    train_fraction : float, default 0.7
        Share of the record, from its start, used for estimation; the rest is the test
        part. [-]
    input_names : sequence of str, default ("speed", "temp_out")
        One name per input column.
    nk_min_per_input : sequence of int, optional
        Minimum delay per input: input ``j`` uses ``max(nk, nk_min_per_input[j])``. ``(1, 0)``
        keeps the compressor command out of direct feedthrough while the outdoor temperature
        may still act at once: MATLAB's MPC rejects a direct feedthrough from a manipulated
        variable (it allows one from a measured disturbance). Grid points that become
        duplicates are kept once (with the larger grid ``nk``). [samples]
    estimator : {"arx", "oe"}, default "arx"
        ``"oe"`` refines every structure's ARX estimate on the simulation error
        (:class:`~hvaclab.ident.oe.OutputErrorModel`); its criteria are then on the
        simulation error too.

    Returns
    -------
    pandas.DataFrame
        One row per output and structure, columns :data:`TABLE_COLUMNS` (criteria on the
        estimation part, ``fit_*_test`` [%] on the test part), then ``n_samples`` (estimation
        samples used) and ``nk_<input name>`` (delay used per input). ``attrs`` holds
        ``input_names``, ``n_train`` and ``n_test``. A structure that cannot be estimated on
        these data (e.g. linearly dependent regressors) gets NaN criteria and FITs, with a
        warning.

    Raises
    ------
    ConfigError
        Bad grid values, ``train_fraction`` outside (0, 1), names or minimum delays that do
        not match the inputs.
    DataError
        NaN or infinite data, mismatched lengths, an input constant over the estimation part,
        too few samples.
    """
    if not isinstance(outputs, Mapping) or not outputs:
        raise ConfigError("outputs must be a non-empty mapping of output name to series")
    if estimator not in ESTIMATORS:
        raise ConfigError(f"unknown estimator {estimator!r}; expected one of {ESTIMATORS}")
    u = _as_inputs(inputs, None, "inputs")
    n_total, n_inputs = u.shape
    names = tuple(input_names)
    if len(names) != n_inputs or len(set(names)) != n_inputs:
        raise ConfigError(
            f"input_names must give one distinct name per input column; got {names} for "
            f"{n_inputs} column(s)"
        )
    if nk_min_per_input is None:
        nk_min = (0,) * n_inputs
    else:
        nk_min = tuple(_orders([v], "nk_min_per_input", 0)[0] for v in nk_min_per_input)
        if len(nk_min) != n_inputs:
            raise ConfigError(
                f"nk_min_per_input has {len(nk_min)} entries, expected one per input {names}"
            )
    if not isinstance(train_fraction, numbers.Real) or not 0.0 < train_fraction < 1.0:
        raise ConfigError(f"train_fraction must be in (0, 1), got {train_fraction!r}")
    ys = {}
    for name, series in outputs.items():
        y = _as_output(series, f"output {name!r}")
        if y.shape[0] != n_total:
            raise DataError(f"output {name!r} has {y.shape[0]} samples but inputs have {n_total}")
        ys[str(name)] = y
    n_train = round(train_fraction * n_total)
    n_test = n_total - n_train
    if n_train < 2 or n_test < 2:
        raise DataError(
            f"{n_total} samples split at {train_fraction} leave {n_train} for estimation and "
            f"{n_test} for test; both need at least 2"
        )
    for j, name in enumerate(names):
        if np.ptp(u[:n_train, j]) == 0.0:
            raise DataError(
                f"input {name!r} is constant ({u[0, j]:g}) over the estimation part (the first "
                f"{n_train} samples); it does not excite the system"
            )

    structures: dict[tuple, ArxStructure] = {}
    for a, b, k in itertools.product(
        _orders(na, "na", 0), _orders(nb, "nb", 1), _orders(nk, "nk", 0)
    ):
        per_input = tuple(max(k, m) for m in nk_min)
        structures[(a, b, per_input)] = ArxStructure(a, b, k, per_input)  # larger k wins

    rows = []
    failed = []
    residuals: dict[tuple, dict[str, np.ndarray]] = {}  # per structure, per output [study units]
    u_train = u[:n_train]
    for out_name, y in ys.items():
        y_train, y_test = y[:n_train], y[n_train:]
        for s in structures.values():
            row = {"output": out_name, "na": s.na, "nb": s.nb, "nk": s.nk}
            row["n_params"] = s.n_params
            try:
                model = s.model(estimator).fit(y_train, u_train)
            except DataError as exc:
                failed.append(f"{out_name} {s.label}: {exc}")
                row.update(dict.fromkeys(TABLE_COLUMNS[5:], np.nan), n_samples=0, stable=False)
            else:
                n = model.n_lags_
                start = n_train - n  # simulation starts from the measured samples before
                if start < 0:
                    raise DataError(f"the estimation part is shorter than {s.label}'s lags")
                seg_y, seg_u = y[start:], u[start:]
                v, m, d = model.loss_, model.n_samples_, model.n_params_
                with np.errstate(divide="ignore"):
                    row.update(
                        loss=v,
                        fpe=model.fpe_,
                        naic=model.naic_,
                        aic=metrics.aic(v, m, d),
                        aicc=metrics.aicc(v, m, d),
                        bic=metrics.bic(v, m, d),
                        fit_sim_test=metrics.fit_percent(
                            y_test, model.predict(seg_y, seg_u, horizon=None)[n:]
                        ),
                        fit_1step_test=metrics.fit_percent(
                            y_test, model.predict(seg_y, seg_u, horizon=1)[n:]
                        ),
                        n_samples=m,
                        pole_max=model.pole_max_,
                        stable=model.stable_,
                    )
                # The criteria's residuals: one-step errors for ARX, simulation errors for OE
                # (what each estimator minimises and what its loss_ measures).
                horizon = 1 if estimator == "arx" else None
                fitted = model.predict(y_train, u_train, horizon=horizon)[n:]
                key = (s.na, s.nb, s.nk_per_input)
                residuals.setdefault(key, {})[out_name] = (y_train[n:] - fitted) * _study_scale(
                    out_name
                )
            for j, name in enumerate(names):
                row[f"nk_{name}"] = s.nk_per_input[j]
            rows.append(row)
    if failed and len(failed) == len(rows):
        raise DataError("no structure could be estimated: " + failed[0])
    if failed:
        warnings.warn(
            f"{len(failed)} of {len(rows)} fits failed and have NaN scores, e.g. {failed[0]}",
            RuntimeWarning,
            stacklevel=2,
        )
    for row in rows:
        per_output = residuals.get((row["na"], row["nb"], tuple(row[f"nk_{n}"] for n in names)))
        if per_output is None or len(per_output) < len(ys):
            row["fpe_multi"] = row["naic_multi"] = np.nan
            continue
        e = np.column_stack([per_output[o] for o in ys])
        row["fpe_multi"], row["naic_multi"] = multi_output_criteria(e, row["n_params"] * len(ys))
    table = pd.DataFrame(rows)
    table = table[[*TABLE_COLUMNS, "n_samples", *(f"nk_{n}" for n in names)]]
    table["stable"] = table["stable"].astype(bool)
    int_columns = ["na", "nb", "nk", "n_params", "n_samples", *(f"nk_{n}" for n in names)]
    table[int_columns] = table[int_columns].astype(int)
    table.attrs.update(input_names=names, n_train=n_train, n_test=n_test, estimator=estimator)
    return table


@dataclass(frozen=True)
class SearchResult:
    """What :func:`record_search` chose, and how every structure scored."""

    structure: ArxStructure
    """The structure with the best mean simulation FIT over the test records, or the smallest
    one within ``fit_tolerance`` of it."""
    table: pd.DataFrame
    """One row per structure: ``na``, ``nb``, ``nk``, ``n_params``, ``loss`` (on the
    estimation records), ``fit_sim_test`` (mean over the test records, each simulated from its
    first samples); NaN where the structure cannot be estimated."""
    fit_sim_test: float
    """Simulation FIT of the chosen structure on the test records. [%]"""
    estimator: str
    """``"oe"`` or ``"arx"``."""
    n_train_records: int
    """Estimation experiments. [-]"""
    n_test_records: int
    """Test experiments. [-]"""


def record_search(
    train_records,
    test_records,
    *,
    na: Iterable[int] = range(1, 5),
    nb: Iterable[int] = range(1, 5),
    nk: Iterable[int] = range(0, 2),
    estimator: str = "oe",
    fit_tolerance: float = 0.0,
) -> SearchResult:
    """
    Choose one output's structure with separate experiments.

    Estimate on some records, score by simulation FIT on others (cross-validation on independent
    data, where :func:`order_search` splits one record in time).

    Parameters
    ----------
    train_records, test_records : sequence of (y, u)
        Estimation and validation experiments (each ``y`` shape (N,), ``u`` (N, n_inputs)).
    na, nb, nk : iterable of int
        The grid, as in :func:`order_search` (one ``nb`` and ``nk`` for every input).
    estimator : {"oe", "arx"}, default "oe"
    fit_tolerance : float, default 0.0
        Parsimony margin: the structure with the fewest parameters among those whose FIT is
        within ``fit_tolerance`` of the best (ties: the better FIT). [%]

    Returns
    -------
    SearchResult
        The chosen structure, its FIT and the table of every structure.

    Raises
    ------
    DataError
        No structure could be estimated.
    """
    if estimator not in ESTIMATORS:
        raise ConfigError(f"unknown estimator {estimator!r}; expected one of {ESTIMATORS}")
    if not train_records or not test_records:
        raise ConfigError("record_search needs at least one estimation and one test record")
    n_inputs = _as_inputs(train_records[0][1], None).shape[1]
    rows, structures = [], {}
    for a, b, k in itertools.product(
        _orders(na, "na", 0), _orders(nb, "nb", 1), _orders(nk, "nk", 0)
    ):
        s = ArxStructure(a, b, k, (k,) * n_inputs)
        row: dict[str, float] = {"na": a, "nb": b, "nk": k, "n_params": s.n_params}
        try:
            model = s.model(estimator).fit_records(train_records)
        except DataError:
            row.update(loss=np.nan, fit_sim_test=np.nan)
        else:
            fits = []
            for y, u in test_records:
                y = _as_output(y)
                n = model.n_lags_
                if y.shape[0] <= n:  # too short to test this structure on
                    fits.append(np.nan)
                    continue
                fits.append(metrics.fit_percent(y[n:], model.predict(y, u, horizon=None)[n:]))
            row.update(loss=model.loss_, fit_sim_test=float(np.mean(fits)))
        rows.append(row)
        structures[(a, b, k)] = s
    table = pd.DataFrame(rows)
    valid = table.dropna(subset=["fit_sim_test"])
    if valid.empty:
        raise DataError("no structure could be estimated on these records")
    near = valid[valid["fit_sim_test"] >= valid["fit_sim_test"].max() - fit_tolerance]
    best = near.sort_values(["n_params", "fit_sim_test"], ascending=[True, False]).iloc[0]
    key = (int(best["na"]), int(best["nb"]), int(best["nk"]))
    return SearchResult(
        structure=structures[key], table=table, fit_sim_test=float(best["fit_sim_test"]),
        estimator=estimator, n_train_records=len(train_records),
        n_test_records=len(test_records),
    )  # fmt: skip


def _input_names(table: pd.DataFrame) -> tuple[str, ...]:
    names = table.attrs.get("input_names")
    if names is None:
        names = tuple(c[3:] for c in table.columns if c.startswith("nk_"))
    return tuple(names)


def _structures(table: pd.DataFrame) -> pd.DataFrame:
    """One row per structure with the per-input delays."""
    names = _input_names(table)
    cols = [*_KEY, "n_params", *(f"nk_{n}" for n in names)]
    return table[cols].drop_duplicates(_KEY).set_index(_KEY)


def _structure_at(info: pd.DataFrame, key, names) -> ArxStructure:
    row = info.loc[key]
    na, nb, nk = (int(v) for v in key)
    return ArxStructure(na, nb, nk, tuple(int(row[f"nk_{n}"]) for n in names))


def _check_table(table: pd.DataFrame) -> None:
    missing = [c for c in TABLE_COLUMNS if c not in getattr(table, "columns", ())]
    if missing:
        raise ConfigError(f"table lacks column(s) {missing}; pass the table from order_search")
    if table.empty:
        raise ConfigError("table is empty")


def select_structure(
    table: pd.DataFrame,
    priority: Sequence[str] = ("temp_in", "power_elec"),
    *,
    fit_tolerance: float = 0.0,
    criterion: str = "fit_sim_test",
) -> dict[str, ArxStructure]:
    """
    Choose one structure for all outputs from :func:`order_search`'s table.

    Parameters
    ----------
    table : pandas.DataFrame
        The table from :func:`order_search`.
    priority : sequence of str, default ("temp_in", "power_elec")
        Outputs whose simulation FIT decides (the study's controller needs the indoor
        temperature and the electrical power most). Empty means all outputs.
    fit_tolerance : float, default 0.0
        Parsimony margin. 0 applies the rule below exactly. A positive value takes, among the
        structures whose priority FIT is within ``fit_tolerance`` of the best, the one with
        the fewest parameters (then the best priority FIT, then the best FIT over all
        outputs). Over-parameterised structures that contain the true one simulate almost
        exactly as well (a few 0.001 % on test data), so the exact rule often picks one of
        them; a margin of about 0.1 % picks the smallest adequate structure. [%]
    criterion : {"fit_sim_test", "fit_cv"}, default "fit_sim_test"
        The FIT that ranks: on the test part (the study's), or by blocked cross-validation
        (:func:`hvaclab.ident.crossval.add_cross_validation`'s column; the structure must then
        also be stable on every block, ``stable_cv``, if any structure is).

    Returns
    -------
    dict
        ``"selected"``: among the structures whose models of every output are stable (the
        table's ``stable`` column: every output here is a stable physical quantity), the one
        that maximises the mean ``criterion`` over the priority outputs; ties go to the
        larger mean over all outputs, then to fewer parameters. ``"fpe_min"`` and
        ``"naic_min"``: the structures (stable or not, as the study's Table 2 reports them)
        that minimise MATLAB's multi-output FPE and nAIC in the study's units (the
        ``fpe_multi`` and ``naic_multi`` columns; for a table without them, the sums over
        outputs). Each value is an :class:`ArxStructure`. A structure that failed for any
        output ranks last.

    Raises
    ------
    ConfigError
        Not an order-search table, a priority output missing from it, or an unknown
        criterion.
    DataError
        Every structure has an unstable model of some output.
    """
    _check_table(table)
    priority = tuple(priority)
    known = list(dict.fromkeys(table["output"]))
    unknown = [p for p in priority if p not in known]
    if unknown:
        raise ConfigError(f"priority output(s) {unknown} are not in the table; it has {known}")
    if criterion not in CRITERIA or criterion not in table:
        raise ConfigError(
            f"criterion {criterion!r} is not one of {CRITERIA} in the table (fit_cv: "
            "hvaclab.ident.crossval.add_cross_validation)"
        )
    names = _input_names(table)
    info = _structures(table)
    fit = table[criterion].astype(float).fillna(-np.inf)
    # Every output here is a stable physical quantity: a structure with an unstable model of
    # any of them is never selected (a table without the column counts as stable); chosen by
    # cross-validation, its models estimated on every block should be stable too.
    stable = table["stable"].astype(bool) if "stable" in table else pd.Series(True, table.index)
    robust = stable & table["stable_cv"].astype(bool) if criterion == "fit_cv" else stable
    multi = "fpe_multi" in table and "naic_multi" in table
    work = table[_KEY].assign(
        fit_all=fit,
        fit_prio=fit.where(table["output"].isin(priority or known)),
        fpe=table["fpe_multi"] if multi else table["fpe"].astype(float),
        naic=table["naic_multi"] if multi else table["naic"].astype(float),
        stable=stable,
        robust=robust,
    )
    grouped = work.groupby(_KEY, sort=True)
    score = pd.DataFrame(
        {
            "fit_prio": grouped["fit_prio"].mean(),
            "fit_all": grouped["fit_all"].mean(),
            # Multi-output criteria are one value per structure; per-output ones are summed.
            # min_count: a structure with a failed (NaN) output sums to NaN, not to a partial sum
            "fpe": grouped["fpe"].first() if multi else grouped["fpe"].sum(min_count=len(known)),
            "naic": (
                grouped["naic"].first() if multi else grouped["naic"].sum(min_count=len(known))
            ),
            "stable": grouped["stable"].all(),
            "robust": grouped["robust"].all(),
        }
    ).join(info["n_params"])
    score["fit_prio"] = score["fit_prio"].fillna(-np.inf)
    if not score["stable"].any():
        raise DataError("every structure has an unstable model of some output; none is chosen")
    if not (np.isfinite(fit_tolerance) and fit_tolerance >= 0.0):
        raise ConfigError(f"fit_tolerance must be >= 0 percentage points, got {fit_tolerance!r}")
    if not score["robust"].any():
        warnings.warn(
            "no structure stays stable on every cross-validation block; choosing among those "
            "stable on the estimation part",
            RuntimeWarning,
            stacklevel=2,
        )
    candidates = score[score["robust"]] if score["robust"].any() else score[score["stable"]]
    if fit_tolerance > 0.0:
        best_fit = candidates["fit_prio"].max()
        near = candidates[candidates["fit_prio"] >= best_fit - fit_tolerance]
        order, ascending = ["n_params", "fit_prio", "fit_all"], [True, False, False]
    else:
        near = candidates
        order, ascending = ["fit_prio", "fit_all", "n_params"], [False, False, True]
    best = near.sort_values(order, ascending=ascending, kind="stable").index[0]
    fpe_best = score.sort_values(["fpe", "n_params"], kind="stable", na_position="last").index[0]
    naic_best = score.sort_values(["naic", "n_params"], kind="stable", na_position="last").index[0]
    return {
        "selected": _structure_at(info, best, names),
        "fpe_min": _structure_at(info, fpe_best, names),
        "naic_min": _structure_at(info, naic_best, names),
    }


def structure_rows(table: pd.DataFrame, structure: ArxStructure) -> pd.DataFrame:
    """The rows of :func:`order_search`'s table that belong to one structure (every output)."""
    _check_table(table)
    rows = table[
        (table["na"] == structure.na)
        & (table["nb"] == structure.nb)
        & (table["nk"] == structure.nk)
    ]
    for name, delay in zip(_input_names(table), structure.nk_per_input, strict=True):
        rows = rows[rows[f"nk_{name}"] == delay]
    return rows


def summary_table(table: pd.DataFrame) -> pd.DataFrame:
    """
    Per structure: multi-output FPE and nAIC, mean test FIT, and stability.

    MATLAB's multi-output FPE and nAIC (the study's units), the mean simulation test FIT over
    outputs, and whether every output's model is stable.

    Parameters
    ----------
    table : pandas.DataFrame
        The table from :func:`order_search`.

    Returns
    -------
    pandas.DataFrame
        Columns ``structure`` (the study's label, e.g. ``"(2,2,0)"``), ``na``, ``nb``, ``nk``,
        ``nk_<input>``, ``n_params`` (per output), ``fpe_multi`` and ``naic_multi`` (one value
        per structure, on the outputs together in °C and kW; a table without them gives the
        per-output ``naic`` mean instead, and no FPE: a mean of FPEs mixes units), ``fit_sim_test``
        [%] (mean over outputs), ``stable`` (every output's model), sorted like the study's
        Table 2: best mean simulation FIT first (then fewer parameters). A structure that
        failed for an output has NaN means and comes last.
    """
    _check_table(table)
    names = _input_names(table)
    info = _structures(table)
    multi = "fpe_multi" in table and "naic_multi" in table
    values = table[[*_KEY, "naic", "fit_sim_test"]]
    grouped = values.groupby(_KEY, sort=True)
    counts = grouped.size()
    means = grouped.sum(min_count=1).div(counts, axis=0)
    # A NaN anywhere in a group makes its mean NaN: a partial mean would flatter a failure.
    means[grouped.count().lt(counts, axis=0)] = np.nan
    if multi:
        per_structure = table.groupby(_KEY, sort=True)[["fpe_multi", "naic_multi"]].first()
        means = per_structure.join(means[["fit_sim_test"]])
    stable = table["stable"].astype(bool) if "stable" in table else pd.Series(True, table.index)
    means["stable"] = stable.groupby([table[k] for k in _KEY], sort=True).all()
    out = info.join(means).reset_index()
    out.insert(
        0,
        "structure",
        [_structure_at(info, tuple(k), names).label for k in out[_KEY].itertuples(index=False)],
    )
    out = out.sort_values(
        ["fit_sim_test", "n_params"], ascending=[False, True], na_position="last", kind="stable"
    )
    return out.reset_index(drop=True)
