"""
System identification: ARX models, their quality measures, the order search and the
state-space form the controllers use.

Typical use (the ``hvaclab identify`` pipeline)::

    from hvaclab import ident

    table = ident.order_search(outputs, inputs, nk_min_per_input=(1, 0))
    choice = ident.select_structure(table)["selected"]
    models = {name: choice.model().fit(y, inputs) for name, y in outputs.items()}
    sys = ident.stack_models(models, sample_time=600.0)
    ident.save_model("model.json", sys, arx=models, meta={"fit_test_pct": ..., "training": ...})

Modules: :mod:`~hvaclab.ident.metrics` (loss, FPE, nAIC, AIC, AICc, BIC, FIT),
:mod:`~hvaclab.ident.arx` (:class:`ArxModel`), :mod:`~hvaclab.ident.search`,
:mod:`~hvaclab.ident.statespace`, :mod:`~hvaclab.ident.model_io`.
"""

from __future__ import annotations

from hvaclab.ident.arx import ArxModel, NotFittedError
from hvaclab.ident.metrics import aic, aicc, bic, fit_percent, fpe, loss, naic
from hvaclab.ident.model_io import SCHEMA_VERSION, load_model, save_model
from hvaclab.ident.search import (
    TABLE_COLUMNS,
    ArxStructure,
    order_search,
    select_structure,
    summary_table,
)
from hvaclab.ident.statespace import (
    GLOSSARY_UNITS,
    StateSpaceModel,
    arx_to_statespace,
    initial_state,
    stack_models,
)

__all__ = [
    "GLOSSARY_UNITS",
    "SCHEMA_VERSION",
    "TABLE_COLUMNS",
    "ArxModel",
    "ArxStructure",
    "NotFittedError",
    "StateSpaceModel",
    "aic",
    "aicc",
    "arx_to_statespace",
    "bic",
    "fit_percent",
    "fpe",
    "initial_state",
    "load_model",
    "loss",
    "naic",
    "order_search",
    "save_model",
    "select_structure",
    "stack_models",
    "summary_table",
]
