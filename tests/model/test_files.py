"""Model files: exact round trip and clear errors for malformed files."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from hvaclab.errors import ConfigError, InputFileError, ModelFileError
from hvaclab.ident.arx import ArxModel
from hvaclab.ident.statespace import stack_models
from hvaclab.model.files import SCHEMA_VERSION, load_model, save_model

META = {
    "fit_test_pct": {"temp_in": 93.25, "power_elec": 90.5},
    "training": {"start": 0.0, "end": 120960.0},
    "excitation": "steps",
}


@pytest.fixture
def identified():
    rng = np.random.default_rng(8)
    n = 300
    u = np.column_stack([rng.uniform(0.23, 1.0, n), 30 + rng.standard_normal(n)])
    models = {}
    for name, (na, nb, nk) in {
        "temp_in": (2, (2, 2), (1, 0)),
        "power_elec": (1, (3, 1), (0, 0)),
    }.items():
        y = rng.standard_normal(n).cumsum() * 0.1 + u[:, 0]
        models[name] = ArxModel(na=na, nb=nb, nk=nk).fit(y, u)
    return stack_models(models, sample_time=600.0), models


@pytest.fixture
def saved(tmp_path, identified):
    sys, models = identified
    path = tmp_path / "model.json"
    save_model(path, sys, arx=models, meta=META)
    return path


def test_round_trip_is_exact(saved, identified):
    sys, models = identified
    loaded, info = load_model(saved)
    assert loaded == sys  # every matrix bit for bit, names, units, sample time
    for name in "ABECDF":
        assert np.array_equal(getattr(loaded, name), getattr(sys, name))
    assert info["schema_version"] == SCHEMA_VERSION
    assert info["fit_test_pct"] == META["fit_test_pct"]
    assert info["training"] == META["training"]
    assert info["meta"] == {"excitation": "steps"}
    assert info["orders"]["temp_in"] == {"na": 2, "nb": [2, 2], "nk": [1, 0]}
    # JSON floats carry repr precision: the coefficients come back exactly.
    assert info["coefficients"]["power_elec"]["a"] == models["power_elec"].a_.tolist()
    assert info["coefficients"]["temp_in"]["b"][1] == models["temp_in"].b_[1].tolist()


def test_file_has_the_documented_keys(saved):
    data = json.loads(saved.read_text(encoding="utf-8"))
    for key in (
        "schema_version",
        "sample_time",
        "orders",
        "coefficients",
        "fit_test_pct",
        "inputs",
        "disturbances",
        "outputs",
        "training",
        "A",
        "B",
        "E",
        "C",
        "D",
        "F",
    ):
        assert key in data, key
    assert data["inputs"] == [{"name": "speed", "unit": "-"}]
    assert data["disturbances"] == [{"name": "temp_out", "unit": "°C"}]
    assert data["outputs"][1] == {"name": "power_elec", "unit": "W"}


def test_the_input_range_round_trips_and_a_file_without_it_loads_as_none(
    tmp_path, saved, identified
):
    # The design stage records the smallest running command the model was identified over;
    # the file keeps it with the input, and a file written without it still loads.
    sys, models = identified
    assert sys.input_min is None and load_model(saved)[0].input_min is None
    recorded = dataclasses.replace(sys, input_min=(0.23,))
    assert recorded != sys  # part of the model's equality
    path = tmp_path / "recorded.json"
    save_model(path, recorded, arx=models, meta=META)
    data = json.loads(path.read_text(encoding="utf-8"))
    assert data["inputs"] == [{"name": "speed", "unit": "-", "min": 0.23}]
    loaded, _ = load_model(path)
    assert loaded == recorded and loaded.input_min == (0.23,)
    rewrite(path, lambda d: d["inputs"][0].update(min="low"))
    with pytest.raises(ModelFileError, match=r"\"min\" must be a finite number"):
        load_model(path)


def test_static_model_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    u = rng.standard_normal((40, 2))
    model = ArxModel(na=0, nb=1, nk=0).fit(2 * u[:, 0] + u[:, 1], u)
    sys = stack_models({"power_elec": model}, 60.0)
    path = tmp_path / "static.json"
    save_model(
        path,
        sys,
        arx={"power_elec": model},
        meta={"fit_test_pct": {"power_elec": 100.0}, "training": None},
    )
    loaded, _ = load_model(path)
    assert loaded == sys and loaded.n_states == 0


def rewrite(path, change):
    data = json.loads(path.read_text(encoding="utf-8"))
    change(data)
    path.write_text(json.dumps(data), encoding="utf-8")


def _drop_b_row(d):
    d["B"].pop()


def _short_c_row(d):
    d["C"][0].pop()


def _null_entry(d):
    d["A"][0][0] = None


def _bad_version(d):
    d["schema_version"] = 99


def _bad_orders(d):
    d["orders"]["temp_in"]["na"] = 3


def _more_delay(d):
    d["orders"]["temp_in"]["nk"] = [3, 0]  # 4 states for temp_in instead of 2


def _missing_fit(d):
    del d["fit_test_pct"]["power_elec"]


@pytest.mark.parametrize(
    "change, match",
    [
        (lambda d: d.pop("A"), r"lacks key\(s\) \['A'\]"),
        (lambda d: d.pop("orders"), r"lacks key\(s\) \['orders'\]"),
        (_drop_b_row, "B must be a 4 x 1 matrix"),
        (_short_c_row, "C must be a 2 x 4 matrix"),
        (_null_entry, "A has an entry None that is not a finite number"),
        (_bad_version, "schema_version 99"),
        (_bad_orders, "coefficients of 'temp_in' do not match its orders"),
        (_missing_fit, "fit_test_pct must have one entry per output"),
        (_more_delay, "A has 4 states but the ARX orders imply 6"),
    ],
)
def test_malformed_files_raise_model_file_error(saved, change, match):
    rewrite(saved, change)
    with pytest.raises(ModelFileError, match=match) as info:
        load_model(saved)
    assert str(saved) in str(info.value)  # the message names the file
    assert isinstance(info.value, ValueError)


def test_nan_token_and_broken_json(saved):
    text = saved.read_text(encoding="utf-8")
    saved.write_text(text.replace('"sample_time": 600.0', '"sample_time": NaN'), "utf-8")
    with pytest.raises(ModelFileError, match="not valid JSON: non-finite number NaN") as info:
        load_model(saved)
    assert str(saved) in str(info.value)
    saved.write_text(text[: len(text) // 2], encoding="utf-8")
    with pytest.raises(ModelFileError, match=f"{saved.name} is not valid JSON"):
        load_model(saved)
    saved.write_text("[1, 2]", encoding="utf-8")
    with pytest.raises(ModelFileError, match="must hold a JSON object"):
        load_model(saved)


def test_missing_file_is_an_input_file_error(tmp_path):
    with pytest.raises(InputFileError, match="model file not found") as info:
        load_model(tmp_path / "nope.json")
    assert isinstance(info.value, OSError)


def test_save_checks_its_arguments(tmp_path, identified):
    sys, models = identified
    with pytest.raises(ConfigError, match="meta lacks"):
        save_model(tmp_path / "m.json", sys, arx=models, meta={"training": None})
    with pytest.raises(ConfigError, match="must match the outputs"):
        save_model(tmp_path / "m.json", sys, arx={"temp_in": models["temp_in"]}, meta=META)
    assert not (tmp_path / "m.json").exists()
