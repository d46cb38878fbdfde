"""
Saving and loading identified models as JSON (``model.json``).

The file holds the MIMO state-space model the controllers use, and beside it the ARX orders
and coefficients it came from, the test FIT per output and the training range, so a reader can
tell what the model is and how good it was. Floats are written with ``repr`` precision, so a
round trip is exact. Schema (version 1)::

    {
      "schema_version": 1,
      "sample_time": 600.0,                                  # [s]
      "inputs":       [{"name": "speed", "unit": "-", "min": 0.23}],  # manipulated (B, D)
      "disturbances": [{"name": "temp_out", "unit": "°C"}],  # measured disturbances (E, F)
      "outputs":      [{"name": "temp_in", "unit": "°C"}, ...],
      "orders":       {"temp_in": {"na": 2, "nb": [2, 2], "nk": [1, 0]}, ...},
      "coefficients": {"temp_in": {"a": [...], "b": [[...], [...]]}, ...},
      "fit_test_pct": {"temp_in": 93.1, ...},                # [%], from meta
      "training":     {...},                                 # from meta, free form
      "meta":         {...},                                 # the rest of meta
      "A": [[...]], "B": [[...]], "E": [[...]], "C": [[...]], "D": [[...]], "F": [[...]]
    }

An input's ``"min"`` is the smallest running value it was identified over
(:attr:`~hvaclab.model.StateSpaceModel.input_min`); it is written when the model records it,
for every manipulated input, and a file without it loads as a model that records none.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hvaclab.errors import ConfigError, InputFileError, ModelFileError
from hvaclab.io import write_json
from hvaclab.model.statespace import StateSpaceModel

__all__ = ["SCHEMA_VERSION", "load_model", "save_model"]

#: Version of the model-file layout this module writes and reads.
SCHEMA_VERSION = 1

_REQUIRED = (
    "schema_version",
    "sample_time",
    "inputs",
    "disturbances",
    "outputs",
    "orders",
    "coefficients",
    "fit_test_pct",
    "training",
    "A",
    "B",
    "E",
    "C",
    "D",
    "F",
)


def _signals(names, units, smallest=None) -> list[dict]:
    out = [{"name": n, "unit": u} for n, u in zip(names, units, strict=True)]
    if smallest is not None:
        for signal, value in zip(out, smallest, strict=True):
            signal["min"] = value
    return out


def save_model(
    path: str | os.PathLike,
    sys: StateSpaceModel,
    *,
    arx: Mapping[str, Any],
    meta: Mapping,
) -> Path:
    """
    Write an identified model to a JSON file, atomically.

    Parameters
    ----------
    path : path-like
        Destination file; its folder must exist.
    sys : StateSpaceModel
        The stacked model (see :func:`~hvaclab.ident.statespace.stack_models`).
    arx : mapping of str to ArxModel
        The fitted ARX model of each output of ``sys``, by output name.
    meta : mapping
        Must hold ``"fit_test_pct"`` (mapping output name -> simulation FIT on the test part
        [%]) and ``"training"`` (the estimation range, e.g. ``{"start": 0.0, "end": 120960.0}``
        in s, free form). Other keys are stored under ``"meta"`` and must be JSON-serialisable.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ConfigError
        ``arx`` does not match the outputs of ``sys``, or ``meta`` lacks a key.
    """
    if not isinstance(sys, StateSpaceModel):
        raise ConfigError(f"sys must be a StateSpaceModel, got {type(sys).__name__}")
    if list(arx) != list(sys.output_names):
        raise ConfigError(
            f"arx models {list(arx)} must match the outputs of sys {list(sys.output_names)}, "
            f"in order"
        )
    missing = [k for k in ("fit_test_pct", "training") if k not in meta]
    if missing:
        raise ConfigError(f"meta lacks key(s) {missing}")
    fit = dict(meta["fit_test_pct"])
    if set(fit) != set(sys.output_names):
        raise ConfigError(
            f"meta['fit_test_pct'] must give one FIT per output {list(sys.output_names)}, "
            f"got {list(fit)}"
        )
    for model in arx.values():
        model._check_fitted()
    data = {
        "schema_version": SCHEMA_VERSION,
        "sample_time": sys.sample_time,
        "inputs": _signals(sys.input_names, sys.input_units, sys.input_min),
        "disturbances": _signals(sys.disturbance_names, sys.disturbance_units),
        "outputs": _signals(sys.output_names, sys.output_units),
        "orders": {
            name: {"na": int(m.a_.size), "nb": list(m.nb_), "nk": list(m.nk_)}
            for name, m in arx.items()
        },
        "coefficients": {
            name: {"a": m.a_.tolist(), "b": [b.tolist() for b in m.b_]} for name, m in arx.items()
        },
        "fit_test_pct": {name: float(fit[name]) for name in sys.output_names},
        "training": meta["training"],
        "meta": {k: v for k, v in meta.items() if k not in ("fit_test_pct", "training")},
    }
    for name in "ABECDF":
        data[name] = getattr(sys, name).tolist()
    return write_json(path, data)


def _reject_constant(token: str):
    raise ValueError(f"non-finite number {token}")


def _matrix(path: Path, data: dict, name: str, rows: int, cols: int) -> np.ndarray:
    value = data[name]
    bad = ModelFileError(
        f"model file {path}: {name} must be a {rows} x {cols} matrix (nested lists of numbers)"
    )
    if not isinstance(value, list) or len(value) != rows:
        raise bad
    for row in value:
        if not isinstance(row, list) or len(row) != cols:
            raise bad
        for v in row:
            if v is None or isinstance(v, bool) or not isinstance(v, int | float):
                raise ModelFileError(
                    f"model file {path}: {name} has an entry {v!r} that is not a finite number"
                )
            if not math.isfinite(v):
                raise ModelFileError(f"model file {path}: {name} has a non-finite entry {v!r}")
    return np.array(value, dtype=float).reshape(rows, cols)


def _signal_list(path: Path, data: dict, key: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    value = data[key]
    if not isinstance(value, list) or not all(
        isinstance(s, dict) and isinstance(s.get("name"), str) and isinstance(s.get("unit"), str)
        for s in value
    ):
        raise ModelFileError(
            f'model file {path}: {key} must be a list of {{"name": str, "unit": str}} objects'
        )
    return tuple(s["name"] for s in value), tuple(s["unit"] for s in value)


def _input_min(path: Path, data: dict) -> tuple[float, ...] | None:
    """The inputs' ``"min"`` entries: one finite number per input, or none at all."""
    given = [s for s in data["inputs"] if "min" in s]
    if not given:
        return None
    if len(given) != len(data["inputs"]):
        raise ModelFileError(
            f'model file {path}: inputs give "min" for some inputs only; give it for every '
            "input or for none"
        )
    values = [s["min"] for s in given]
    if not all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in values
    ):
        raise ModelFileError(f'model file {path}: an input\'s "min" must be a finite number')
    return tuple(float(v) for v in values)


def _check_arx_sections(path: Path, data: dict, outputs: tuple[str, ...], n_inputs: int) -> int:
    """Validate orders and coefficients; return the state dimension they imply."""
    n_total = 0
    for key in ("orders", "coefficients", "fit_test_pct"):
        section = data[key]
        if not isinstance(section, dict) or set(section) != set(outputs):
            raise ModelFileError(
                f"model file {path}: {key} must have one entry per output {list(outputs)}"
            )
    for name in outputs:
        order, coef = data["orders"][name], data["coefficients"][name]
        fit = data["fit_test_pct"][name]
        if fit is None or isinstance(fit, bool) or not isinstance(fit, int | float):
            raise ModelFileError(f"model file {path}: fit_test_pct[{name!r}] is not a number")
        try:
            na, nb, nk = order["na"], list(order["nb"]), list(order["nk"])
            a, b = list(coef["a"]), [list(row) for row in coef["b"]]
        except (KeyError, TypeError) as exc:
            raise ModelFileError(
                f"model file {path}: orders/coefficients of {name!r} are malformed ({exc})"
            ) from None
        ints = [na, *nb, *nk]
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in ints):
            raise ModelFileError(f"model file {path}: orders of {name!r} must be integers")
        if len(nb) != n_inputs or len(nk) != n_inputs or len(b) != n_inputs:
            raise ModelFileError(
                f"model file {path}: {name!r} needs nb, nk and b for each of the {n_inputs} "
                f"input(s)"
            )
        if len(a) != na or any(len(row) != k for row, k in zip(b, nb, strict=True)):
            raise ModelFileError(
                f"model file {path}: coefficients of {name!r} do not match its orders "
                f"(na={na}, nb={nb})"
            )
        values = [*a, *(v for row in b for v in row)]
        if not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in values
        ):
            raise ModelFileError(
                f"model file {path}: coefficients of {name!r} must be finite numbers"
            )
        n_total += max(na, *(k + m - 1 for k, m in zip(nk, nb, strict=True)))
    return n_total


def load_model(path: str | os.PathLike) -> tuple[StateSpaceModel, dict]:
    """
    Read a model written by :func:`save_model`.

    Parameters
    ----------
    path : path-like
        The JSON file.

    Returns
    -------
    sys : StateSpaceModel
        The state-space model, equal (``==``) to the one saved.
    info : dict
        Every other section of the file as read: ``schema_version``, ``orders``,
        ``coefficients``, ``fit_test_pct``, ``training``, ``meta``.

    Raises
    ------
    InputFileError
        The file does not exist or cannot be read.
    ModelFileError
        Not JSON, another schema version, a missing key, matrices whose shapes disagree with
        each other or with the signal lists and orders, or a non-finite number; the message
        names the file and the problem.
    """
    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"model file not found: {path}")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"model file {path} cannot be read: {exc}") from None
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except ValueError as exc:
        raise ModelFileError(f"model file {path} is not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ModelFileError(f"model file {path} must hold a JSON object")
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise ModelFileError(f"model file {path} lacks key(s) {missing}")
    version = data["schema_version"]
    if version != SCHEMA_VERSION or isinstance(version, bool):
        raise ModelFileError(
            f"model file {path} has schema_version {version!r}; this hvaclab reads "
            f"{SCHEMA_VERSION}"
        )
    sample_time = data["sample_time"]
    if (
        isinstance(sample_time, bool)
        or not isinstance(sample_time, int | float)
        or not math.isfinite(sample_time)
        or sample_time <= 0
    ):
        raise ModelFileError(f"model file {path}: sample_time must be a positive number of s")
    in_names, in_units = _signal_list(path, data, "inputs")
    in_min = _input_min(path, data)
    dist_names, dist_units = _signal_list(path, data, "disturbances")
    out_names, out_units = _signal_list(path, data, "outputs")
    n_u, n_d, n_y = len(in_names), len(dist_names), len(out_names)
    if not isinstance(data["A"], list):
        raise ModelFileError(f"model file {path}: A must be a square matrix")
    n = len(data["A"])
    n_arx = _check_arx_sections(path, data, out_names, n_u + n_d)
    if n_arx != n:
        raise ModelFileError(
            f"model file {path}: A has {n} states but the ARX orders imply {n_arx}"
        )
    matrices = {
        "A": _matrix(path, data, "A", n, n),
        "B": _matrix(path, data, "B", n, n_u),
        "E": _matrix(path, data, "E", n, n_d),
        "C": _matrix(path, data, "C", n_y, n),
        "D": _matrix(path, data, "D", n_y, n_u),
        "F": _matrix(path, data, "F", n_y, n_d),
    }
    try:
        sys = StateSpaceModel(
            **matrices,
            sample_time=float(sample_time),
            input_names=in_names,
            disturbance_names=dist_names,
            output_names=out_names,
            output_units=out_units,
            input_units=in_units,
            disturbance_units=dist_units,
            input_min=in_min,
        )
    except ConfigError as exc:
        raise ModelFileError(f"model file {path}: {exc}") from None
    in_sys = {*"ABECDF", "sample_time", "inputs", "disturbances", "outputs"}
    info = {k: v for k, v in data.items() if k not in in_sys}
    info.setdefault("meta", {})
    return sys, info
