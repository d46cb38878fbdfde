"""
System identification: ARX models, their quality measures, the order search, the state space.

The state-space form is the one the controllers use.

Typical use (the ``hvaclab identify`` pipeline)::

    from hvaclab import ident

    table = ident.order_search(outputs, inputs, nk_min_per_input=(1, 0))
    choice = ident.select_structure(table)["selected"]
    models = {name: choice.model().fit(y, inputs) for name, y in outputs.items()}
    sys = ident.stack_models(models, sample_time=600.0)
    hvaclab.model.save_model("model.json", sys, arx=models, meta={"fit_test_pct": ...})

Modules: :mod:`~hvaclab.ident.metrics` (loss, FPE, nAIC, AIC, AICc, BIC, FIT),
:mod:`~hvaclab.ident.arx` (:class:`ArxModel`), :mod:`~hvaclab.ident.search`,
:mod:`~hvaclab.ident.statespace`. Model files are :mod:`hvaclab.model.files`.
"""

from __future__ import annotations

from hvaclab.ident.arx import ArxModel, NotFittedError
from hvaclab.ident.metrics import aic, aicc, bic, fit_percent, fpe, loss, naic
from hvaclab.ident.search import (
    TABLE_COLUMNS,
    ArxStructure,
    order_search,
    select_structure,
    summary_table,
)
from hvaclab.ident.statespace import (
    arx_to_statespace,
    initial_state,
    stack_models,
)

__all__ = [
    "TABLE_COLUMNS",
    "ArxModel",
    "ArxStructure",
    "NotFittedError",
    "aic",
    "aicc",
    "arx_to_statespace",
    "bic",
    "fit_percent",
    "fpe",
    "initial_state",
    "loss",
    "naic",
    "order_search",
    "select_structure",
    "stack_models",
    "summary_table",
]
