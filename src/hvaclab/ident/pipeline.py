"""
The identification study on data: order search, chosen model, state space.

Arrays in, models out. :func:`hvaclab.design.identification` runs the excitation on a plant first.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from hvaclab.ident.arx import ArxModel
from hvaclab.ident.crossval import MIN_BLOCK, add_cross_validation
from hvaclab.ident.excitation import INPUTS, OUTPUTS
from hvaclab.ident.search import ArxStructure, order_search, select_structure, structure_rows
from hvaclab.ident.statespace import stack_models
from hvaclab.model.statespace import StateSpaceModel

#: Blocks of the cross-validation that chooses an ARX structure (:func:`identify`).
DEFAULT_FOLDS = 5


@dataclass(frozen=True)
class IdentificationResult:
    """What the identification study produced."""

    data: pd.DataFrame
    """The sampled excitation run (inputs and outputs, index time [s])."""
    table: pd.DataFrame
    """Every structure x output with FPE, nAIC, AIC, AICc, BIC and both FITs."""
    selected: ArxStructure
    """The structure chosen by the FIT of the priority outputs (temp_in, power_elec): the
    cross-validated FIT, or with ``folds=0`` the simulation FIT on the test part."""
    fpe_min: ArxStructure
    """The structure minimising FPE (summed over outputs)."""
    naic_min: ArxStructure
    """The structure minimising nAIC (summed over outputs)."""
    models: dict
    """Fitted :class:`~hvaclab.ident.arx.ArxModel` of each output (training part)."""
    system: StateSpaceModel
    """The stacked state-space model for control."""
    fit_test_pct: dict
    """Simulation FIT on the test part, per output. [%]"""
    n_train: int
    """Samples in the training part."""
    signal: str
    """Excitation signal name."""
    estimator: str = "arx"
    """``"arx"`` (equation error, the study's) or ``"oe"`` (output error)."""
    folds: int = 0
    """Blocks of the cross-validation that chose the structure; 0: chosen on the test part."""
    fit_tolerance: float = 0.0
    """Parsimony margin of the choice. [%]"""

    @property
    def sample_time(self) -> float:
        """The sample time of the identified models [s]."""
        return self.system.sample_time

    def to_pandas(self) -> pd.DataFrame:
        """The study's Table 2, a copy of :attr:`table`: criteria and FITs of each structure."""
        return self.table.copy()

    def plot(self, ax=None):
        """
        Plot the order-search criteria of every structure (the study's Figs. 5-6).

        Returns the Axes (:func:`hvaclab.report.figures.plot_order_criteria`).
        """
        from hvaclab.report.figures import plot_order_criteria

        return plot_order_criteria(self.table, ax=ax)

    def poles(self) -> dict[str, np.ndarray]:
        """The poles of each output's model (roots of its A polynomial)."""
        return {name: model.poles_ for name, model in self.models.items()}

    def pole_max(self) -> dict[str, float]:
        """The largest pole modulus of each output's model (below 1: stable) [-]."""
        return {name: model.pole_max_ for name, model in self.models.items()}

    def predictions(self) -> pd.DataFrame:
        """Simulated model outputs over the test part (initialised from the samples before)."""
        u = self.data[list(INPUTS)].to_numpy()
        columns = {}
        for name, model in self.models.items():
            y = self.data[name].to_numpy()
            n0 = self.n_train - model.n_lags_
            pred = model.predict(y[n0:], u[n0:], horizon=None)
            columns[name] = pred[model.n_lags_ :]
        return pd.DataFrame(columns, index=self.data.index[self.n_train :])

    def meta(self) -> dict:
        """What :func:`~hvaclab.model.files.save_model` stores besides the matrices."""
        t = self.data.index.to_numpy()
        return {
            "fit_test_pct": self.fit_test_pct,
            "training": {"start": float(t[0]), "end": float(t[self.n_train - 1])},
            "signal": self.signal,
            "estimator": self.estimator,
            "structure": self.selected.label,
            "selection": {
                "criterion": "fit_cv" if self.folds else "fit_sim_test",
                "folds": self.folds,
                "fit_tolerance": self.fit_tolerance,
            },
            "fpe_min": self.fpe_min.label,
            "naic_min": self.naic_min.label,
            "pole_max": self.pole_max(),
            "stable": all(m.stable_ for m in self.models.values()),
        }


def identify(
    data: pd.DataFrame,
    *,
    signal: str = "step",
    train_fraction: float = 0.7,
    na=range(1, 5),
    nb=range(1, 5),
    nk=range(0, 3),
    nk_min_per_input=None,
    priority=("temp_in", "power_elec"),
    estimator: str = "arx",
    outputs: Sequence[str] = OUTPUTS,
    folds: int | None = None,
    fit_tolerance: float = 1.0,
) -> IdentificationResult:
    """
    Identify one MISO ARX model per output and the state-space model for control.

    Parameters
    ----------
    data : DataFrame
        Identification data, columns :data:`~hvaclab.ident.excitation.INPUTS` and
        :data:`~hvaclab.ident.excitation.OUTPUTS`, index time [s] (as
        :func:`hvaclab.design.run_excitation` returns).
    signal : str, default "step"
        Name of the excitation that produced ``data`` (recorded in the result).
    train_fraction : float, default 0.7
        Share of the samples used for estimation; the rest is the test part.
    na, nb, nk, nk_min_per_input
        The grid (see :func:`~hvaclab.ident.search.order_search`).
    priority : sequence of str
        Outputs whose FIT chooses the structure.
    estimator : {"arx", "oe"}, default "arx"
        Equation error (the study's ARX) or output error
        (:class:`~hvaclab.ident.oe.OutputErrorModel`: the coefficients minimise the simulation
        error; slower, better over long horizons).
    outputs : sequence of str, default OUTPUTS
        The outputs to model (a real unit's log measures fewer than the plant).
    folds : int, optional
        Choose the structure by blocked cross-validation over the whole record, in this many
        blocks (:mod:`hvaclab.ident.crossval`: each block simulated by the model estimated on
        the others; the table's ``fit_cv`` and ``stable_cv``); 0 chooses by the simulation FIT
        on the test part, as the study did. Default: 5 for ARX, 0 for output error (whose
        fits cost 20-50 times as much; the margin alone chose the same structure on the
        default plant). Either way the models are estimated on the estimation part and their
        reported FIT is on the test part.
    fit_tolerance : float, default 1.0
        Parsimony margin: the structure with the fewest parameters among those within this
        many points of the best FIT (:func:`~hvaclab.ident.search.select_structure`). The
        margin and the cross-validation keep the choice from swinging between structures on
        near-identical data (docs/identification.md). [%]

    Returns
    -------
    IdentificationResult
    """
    ys = {name: data[name].to_numpy(dtype=float) for name in outputs}
    inputs = data[list(INPUTS)].to_numpy(dtype=float)
    table = order_search(
        ys,
        inputs,
        na=na,
        nb=nb,
        nk=nk,
        train_fraction=train_fraction,
        input_names=INPUTS,
        nk_min_per_input=nk_min_per_input,
        estimator=estimator,
    )
    if folds is None:
        # A record too short for the default blocks (a few hours' benchmark) is cross-validated
        # in as many as it holds, or chosen on its test part below two.
        fitting = len(data) // MIN_BLOCK
        folds = min(DEFAULT_FOLDS, fitting) if estimator == "arx" and fitting >= 2 else 0
    if folds:
        table = add_cross_validation(table, ys, inputs, folds=folds, estimator=estimator)
    choice = select_structure(
        table, priority, fit_tolerance=fit_tolerance,
        criterion="fit_cv" if folds else "fit_sim_test",
    )  # fmt: skip
    n_train = int(table.attrs["n_train"])
    structure = choice["selected"]
    models: dict[str, ArxModel] = {
        name: structure.model(estimator).fit(y[:n_train], inputs[:n_train])
        for name, y in ys.items()
    }
    sample = float(np.median(np.diff(data.index.to_numpy())))
    system = stack_models(models, sample_time=sample, input_names=INPUTS)
    chosen = structure_rows(table, structure)
    fit = {name: float(chosen.loc[chosen["output"] == name, "fit_sim_test"].iloc[0])
           for name in outputs}  # fmt: skip
    return IdentificationResult(
        data=data,
        table=table,
        selected=structure,
        fpe_min=choice["fpe_min"],
        naic_min=choice["naic_min"],
        models=models,
        system=system,
        fit_test_pct=fit,
        n_train=n_train,
        signal=signal,
        estimator=estimator,
        folds=folds,
        fit_tolerance=fit_tolerance,
    )
