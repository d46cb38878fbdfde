"""
The BOPTEST-compatible service and the client adapter, over loopback HTTP.

Each API test checks a field, type or unit BOPTEST documents: its OpenAPI document
(``service/web/server/docs/openapi.yaml``), its test case (``testcase.py``) and web server
(``service/web/server/src``) in github.com/ibpsa/project1-boptest.
"""

from __future__ import annotations

import dataclasses
import gc
import json
import math
import socket
import subprocess
import sys
import threading
import uuid
import weakref

import numpy as np
import pytest

pytest.importorskip("fastapi")
pytest.importorskip("uvicorn")
httpx = pytest.importorskip("httpx")

from hvaclab import Scenario, run_case  # noqa: E402
from hvaclab.bench.kpis import boptest_kpis  # noqa: E402
from hvaclab.control import Controller, make, reference_id  # noqa: E402
from hvaclab.errors import ConfigError  # noqa: E402
from hvaclab.interfaces.boptest import client as adapter  # noqa: E402
from hvaclab.interfaces.boptest.app import create_app  # noqa: E402
from hvaclab.interfaces.boptest.case import ResidentialCoolingCase  # noqa: E402
from hvaclab.interfaces.boptest.data import TEMPLATE_CACHE, TestCaseData, default_data  # noqa: E402
from hvaclab.interfaces.boptest.kpis import KPI_UNITS  # noqa: E402
from hvaclab.interfaces.boptest.points import INPUTS, MEASUREMENTS  # noqa: E402
from hvaclab.interfaces.boptest.registry import CapacityError, TestRegistry  # noqa: E402
from hvaclab.interfaces.boptest.scenario import (  # noqa: E402
    EMISSION_FACTOR,
    PRICE_CONSTANT,
    PRICE_DAY,
    PRICE_NIGHT,
)
from hvaclab.interfaces.boptest.serve import serve, serve_in_thread  # noqa: E402
from hvaclab.units import KELVIN  # noqa: E402

AREA = 120.0  # floor area of the default house [m2]
STATE = set(MEASUREMENTS) | set(INPUTS) | {"time"}  # BOPTEST's _get_full_current_state


@pytest.fixture(scope="module")
def url():
    with serve_in_thread(create_app(max_tests=64)) as base:
        yield base


@pytest.fixture(scope="module")
def study_reference():
    """What hvaclab.bench computes for the reference controller on the study period: the
    same year's 15-16 July, the same 24 h warm-up from the days before, the same plant."""
    year = default_data().weather
    scenario = Scenario(year.select("07-15", 48), warmup_hours=24.0, warmup_source=year)
    case = run_case(scenario, reference_id())
    assert scenario.warmup_weather == "preceding data"
    return case.kpis, case.test_run


@pytest.fixture
def client(url):
    with httpx.Client(base_url=url, timeout=60.0) as c:
        yield c


def select(client) -> str:
    response = client.post("/testcases/residential_cooling/select")
    assert response.status_code == 200
    testid = response.json()["testid"]
    uuid.UUID(testid)  # a real uuid
    return testid


def ok(response) -> object:
    assert response.status_code == 200, response.text
    body = response.json()
    assert body["status"] == 200 and isinstance(body["message"], str)
    return body["payload"]


# -- the API ------------------------------------------------------------------------------


def test_metadata_follows_boptest(client):
    testid = select(client)
    assert ok(client.get(f"/name/{testid}")) == {"name": "residential_cooling"}
    inputs = ok(client.get(f"/inputs/{testid}"))
    # Ours, and the same input under BOPTEST's heat pump case's names.
    assert set(inputs) == {
        "oveSpeed_u",
        "oveSpeed_activate",
        "oveHeaPumY_u",
        "oveHeaPumY_activate",
    }
    assert inputs["oveSpeed_u"]["Minimum"] == 0.0 and inputs["oveSpeed_u"]["Maximum"] == 1.0
    measurements = ok(client.get(f"/measurements/{testid}"))
    assert measurements["reaTZon_y"]["Unit"] == "K" and measurements["reaPEle_y"]["Unit"] == "W"
    for meta in (*inputs.values(), *measurements.values()):
        assert set(meta) == {"Unit", "Description", "Minimum", "Maximum"}
    points = ok(client.get(f"/forecast_points/{testid}"))
    assert {"TDryBul", "HGloHor", "LowerSetp[1]", "UpperSetp[1]", "EmissionsElectricPower",
            "PriceElectricPowerConstant", "PriceElectricPowerDynamic",
            "PriceElectricPowerHighlyDynamic"} <= set(points)  # fmt: skip
    for meta in points.values():
        assert set(meta) == {"Unit", "Description"}  # SignalMeta
    assert ok(client.get("/version"))["version"].startswith("0.")
    assert client.get("/testcases").json() == [{"testcaseid": "residential_cooling"}]
    # GET /status/{testid}: a bare JSON string.
    status = client.get(f"/status/{testid}")
    assert status.status_code == 200 and status.json() == "Running"
    ok(client.put(f"/stop/{testid}"))


def test_put_step_returns_the_step_and_any_step_is_accepted(client):
    testid = select(client)
    assert ok(client.put(f"/step/{testid}", json={"step": 600})) == {"step": 600.0}
    assert ok(client.get(f"/step/{testid}")) == 600.0
    # BOPTEST takes any step >= 0 (not a multiple of the plant's 10 s).
    assert ok(client.put(f"/step/{testid}", json={"step": 101})) == {"step": 101.0}
    times = [ok(client.post(f"/advance/{testid}", json={}))["time"] for _ in range(3)]
    assert times == [101.0, 202.0, 303.0]
    assert ok(client.put(f"/step/{testid}", json={"step": "0"})) == {"step": 0.0}
    ok(client.put(f"/stop/{testid}"))


def test_put_scenario_returns_every_key(client):
    testid = select(client)
    keys = {"electricity_price", "time_period", "temperature_uncertainty",
            "solar_uncertainty", "seed"}  # fmt: skip
    got = ok(client.put(f"/scenario/{testid}", json={"electricity_price": "dynamic"}))
    assert set(got) == keys
    assert got["electricity_price"] == "dynamic" and got["time_period"] is None
    assert got["seed"] is None and got["temperature_uncertainty"] is None
    now = ok(client.get(f"/scenario/{testid}"))
    assert set(now) == keys and now["electricity_price"] == "dynamic"
    # "none" and null both mean no uncertainty (BOPTEST's set_scenario).
    for value in ("none", None):
        got = ok(client.put(f"/scenario/{testid}", json={"temperature_uncertainty": value}))
        assert got["temperature_uncertainty"] is None
    # A time period initialises the test: its payload is the initial state.
    got = ok(client.put(f"/scenario/{testid}", json={"time_period": "typical_cool_day"}))
    period = default_data().periods["typical_cool_day"]
    assert set(got["time_period"]) == STATE and got["time_period"]["time"] == period.start
    assert period.end - period.start == 14 * 86400 and period.warmup == 7 * 86400
    ok(client.put(f"/stop/{testid}"))


def test_initialize_returns_measurements_and_inputs(client):
    testid = select(client)
    start = 12_345_600.0  # late May
    y = ok(client.put(f"/initialize/{testid}", json={"start_time": start,
                                                     "warmup_period": 86400}))  # fmt: skip
    assert set(y) == STATE and y["time"] == start
    assert y["oveSpeed_activate"] == 0.0 and 0.0 <= y["oveSpeed_u"] <= 1.0
    assert 250.0 < y["reaTZon_y"] < 320.0  # K
    ok(client.put(f"/stop/{testid}"))


def test_results_include_the_sample_at_the_current_time(client):
    testid = select(client)
    ok(client.put(f"/step/{testid}", json={"step": 3600}))
    y = ok(client.post(f"/advance/{testid}", json={"oveSpeed_u": 0.5, "oveSpeed_activate": 1}))
    names = ["reaTZon_y", "reaPEle_y", "oveSpeed_u", "oveSpeed_activate"]
    body = {"point_names": names, "start_time": 0, "final_time": 3600}
    res = ok(client.put(f"/results/{testid}", json=body))
    assert res["time"][:3] == [0.0, 30.0, 60.0] and res["time"][-1] == 3600.0  # every 30 s
    assert len(res["time"]) == 121 and all(len(res[n]) == 121 for n in names)
    # The last sample is what the advance reported at 3600 s.
    for name in names:
        assert res[name][-1] == pytest.approx(y[name], rel=1e-12)
    assert res["oveSpeed_u"][1:] == [0.5] * 120 and res["oveSpeed_activate"][1:] == [1.0] * 120
    ok(client.put(f"/stop/{testid}"))


def test_the_baseline_command_is_reported_when_not_activated(client):
    testid = select(client)
    ok(client.put(f"/scenario/{testid}", json={"time_period": "study_48h"}))
    ok(client.put(f"/step/{testid}", json={"step": 600}))
    ys = [ok(client.post(f"/advance/{testid}", json={"oveSpeed_u": 0.9, "oveSpeed_activate": 0}))
          for _ in range(144)]  # fmt: skip
    # What the overwrite block passes on: the baseline's command, not 0 and not the 0.9 sent.
    assert all(y["oveSpeed_u"] == y["reaCom_y"] for y in ys)
    assert any(y["oveSpeed_u"] > 0.0 for y in ys) and all(y["oveSpeed_u"] != 0.9 for y in ys)
    assert all(y["oveSpeed_activate"] == 0.0 for y in ys)
    ok(client.put(f"/stop/{testid}"))


def test_infinity_literals_are_accepted_and_clipped(client):
    testid = select(client)
    ok(client.put(f"/step/{testid}", json={"step": 600}))
    for literal, expected in (("Infinity", 1.0), ("-Infinity", 0.0)):
        content = f'{{"oveSpeed_u": {literal}, "oveSpeed_activate": 1}}'
        response = client.post(f"/advance/{testid}", content=content,
                               headers={"Content-Type": "application/json"})  # fmt: skip
        y = ok(response)
        assert y["oveSpeed_u"] == expected and response.json()["message"].startswith("WARNING")
    ok(client.put(f"/stop/{testid}"))


def test_a_start_time_anywhere_in_the_year(client):
    data = default_data()
    testid = select(client)
    ok(client.put(f"/step/{testid}", json={"step": 900}))
    for start in (0.0, 4_000_321.0, 16_000_000.0, data.duration - 1800.0):
        y = ok(client.put(f"/initialize/{testid}", json={"start_time": start,
                                                         "warmup_period": 3600}))  # fmt: skip
        assert y["time"] == start
        nxt = ok(client.post(f"/advance/{testid}", json={}))
        assert nxt["time"] == min(start + 900.0, data.duration)
    ok(client.put(f"/stop/{testid}"))


def test_past_the_end_gives_an_empty_payload(client):
    testid = select(client)
    start = 20_000_000.0
    ok(
        client.put(
            f"/initialize/{testid}",
            json={"start_time": start, "warmup_period": 0, "final_time": start + 1500},
        )
    )
    ok(client.put(f"/step/{testid}", json={"step": 600}))
    times = [ok(client.post(f"/advance/{testid}", json={}))["time"] for _ in range(3)]
    assert times == [start + 600, start + 1200, start + 1500]  # the last capped at the end
    response = client.post(f"/advance/{testid}", json={})
    assert ok(response) == {} and "End of test case scenario" in response.json()["message"]
    ok(client.put(f"/stop/{testid}"))


def test_unknown_test_case_is_404_and_unknown_testid_400(client):
    response = client.post("/testcases/bestest_air/select")
    assert response.status_code == 404 and "bestest_air" in response.json()["message"]
    for method, path in (("GET", "/status/nope"), ("POST", "/advance/nope"),
                         ("PUT", "/stop/nope")):  # fmt: skip
        response = client.request(method, path)
        body = response.json()
        assert response.status_code == 400 and body["status"] == 400
        assert body["errors"][0]["msg"] == "Invalid testid: nope"  # express-validator's list


@pytest.mark.parametrize(
    ("method", "path", "content", "needle"),
    [
        (
            "POST",
            "/advance/{testid}",
            '{"oveTSet_u": 300}',
            "Unexpected input variable: oveTSet_u",
        ),
        ("POST", "/advance/{testid}", '{"oveSpeed_u": 0.5,', "Invalid JSON"),
        ("POST", "/advance/{testid}", '["oveSpeed_u"]', "must be an object"),
        (
            "POST",
            "/advance/{testid}",
            '{"oveSpeed_u": "fast", "oveSpeed_activate": 1}',
            "Invalid value 'fast' for input oveSpeed_u",
        ),
        ("POST", "/advance/{testid}", '{"oveSpeed_u": NaN, "oveSpeed_activate": 1}', "NaN"),
        ("POST", "/advance/{testid}", '{"oveSpeed_activate": 1}', "needs a value"),
        (
            "POST",
            "/advance/{testid}",
            '{"oveSpeed_u": 0.5, "oveSpeed_activate": 2}',
            "able to be converted to a 1 or 0",
        ),
        ("PUT", "/step/{testid}", '{"step": -600}', "Value must not be negative"),
        ("PUT", "/step/{testid}", '{"step": Infinity}', "finite"),
        ("PUT", "/step/{testid}", '{"step": "soon"}', "Invalid value 'soon' for parameter step"),
        ("PUT", "/initialize/{testid}", '{"start_time": 1e9}', "start_time"),
        ("PUT", "/initialize/{testid}", '{"start_time": -1}', "must not be negative"),
        ("PUT", "/initialize/{testid}", '{"start_time": 0, "warmup_period": -1}', "warmup"),
        ("PUT", "/initialize/{testid}", '{"start_time": 7200, "final_time": 3600}', "after"),
        ("PUT", "/forecast/{testid}", '{"point_names": ["Nope"], "horizon": 600}', "'Nope'"),
        ("PUT", "/forecast/{testid}", '{"point_names": ["TDryBul"], "interval": 0}', "positive"),
        ("PUT", "/forecast/{testid}", '{"point_names": ["TDryBul"], "interval": 1}', "points"),
        ("PUT", "/forecast/{testid}", '{"point_names": ["TDryBul"], "horizon": -1}', "negative"),
        ("PUT", "/results/{testid}", '{"point_names": ["reaTZon_y"], "start_time": "x"}', "'x'"),
        ("PUT", "/results/{testid}", '{"point_names": ["TDryBul"]}', "Invalid point name"),
        ("PUT", "/scenario/{testid}", '{"electricity_price": "cheap"}', "cheap"),
        ("PUT", "/scenario/{testid}", '{"time_period": "mix_day"}', "mix_day"),
        ("PUT", "/scenario/{testid}", '{"temperature_uncertainty": "huge"}', "huge"),
        ("PUT", "/scenario/{testid}", '{"solar_uncertainty": 3}', "solar_uncertainty"),
        ("PUT", "/scenario/{testid}", '{"seed": -4}', "non-negative integer"),
        ("PUT", "/scenario/{testid}", '{"seed": 1.5}', "non-negative integer"),
    ],
)
def test_bad_input_gives_400_with_a_message(client, method, path, content, needle):
    testid = select(client)
    response = client.request(
        method, path.format(testid=testid), content=content,
        headers={"Content-Type": "application/json"},
    )  # fmt: skip
    assert response.status_code == 400, response.text
    body = response.json()
    assert body["status"] == 400 and body["payload"] is None
    assert needle in body["message"]
    assert "Traceback" not in body["message"]
    ok(client.put(f"/stop/{testid}"))  # a bad request leaves the test usable


def test_unknown_paths_keep_the_envelope(client):
    response = client.get("/nope")
    assert response.status_code == 404 and response.json()["status"] == 404


def test_tests_expire_and_are_capped():
    # Idle time is made, not waited for: a select may take longer than any short timeout on a
    # loaded machine (the first one loads the year of data).
    registry = TestRegistry(max_tests=2, idle_timeout=60.0)
    a = registry.select("residential_cooling")
    registry.select("residential_cooling")
    with pytest.raises(CapacityError, match="already runs 2 tests"):
        registry.select("residential_cooling")
    for case in registry.tests.values():
        case.last_used -= 61.0  # both idle longer than the timeout
    registry.select("residential_cooling")  # purges the expired ones first
    assert a not in registry.tests and len(registry.tests) == 1
    with pytest.raises(ConfigError, match="Invalid testid"):
        registry.get(a)


def test_capacity_gives_429():
    with serve_in_thread(create_app(max_tests=1)) as base, httpx.Client(base_url=base) as c:
        select(c)
        response = c.post("/testcases/residential_cooling/select")
        assert response.status_code == 429 and "1 tests" in response.json()["message"]


# -- scenarios ----------------------------------------------------------------------------


def test_forecast_points_over_the_year(client):
    data = default_data()
    testid = select(client)
    start = 16_848_000.0  # 15 July, 01:00 local (CEST)
    ok(client.put(f"/initialize/{testid}", json={"start_time": start, "warmup_period": 0}))
    names = ["TDryBul", "HGloHor", "LowerSetp[1]", "UpperSetp", "PriceElectricPowerConstant",
             "PriceElectricPowerDynamic", "EmissionsElectricPower"]  # fmt: skip
    fc = ok(
        client.put(
            f"/forecast/{testid}", json={"point_names": names, "horizon": 86400, "interval": 1800}
        )
    )
    assert fc["time"] == [start + 1800.0 * i for i in range(49)]
    truth = data.weather.sample(fc["time"])
    assert fc["TDryBul"] == pytest.approx((truth["temp_out"] + KELVIN).tolist(), abs=1e-9)
    # A test of the client's own window on a case that heats and cools: the year's band (from
    # the heating band's lower bound to the cooling band's upper).
    band = data.period_band(None)
    assert (band.lower, band.upper) == (data.heating_band.lower, data.band.upper)
    assert fc["LowerSetp[1]"] == [band.lower + KELVIN] * 49
    assert fc["UpperSetp"] == [band.upper + KELVIN] * 49
    assert set(fc["PriceElectricPowerConstant"]) == {PRICE_CONSTANT}
    assert set(fc["EmissionsElectricPower"]) == {EMISSION_FACTOR}
    # Day rate 07:00-22:00 local time: 01:00 CEST is night, 12:00 day.
    local_hours = data.weather.times(fc["time"]).hour
    for hour, price in zip(local_hours, fc["PriceElectricPowerDynamic"], strict=True):
        assert price == (PRICE_DAY if 7 <= hour < 22 else PRICE_NIGHT)
    # Near the end of the data the last value is held.
    ok(client.put(f"/initialize/{testid}", json={"start_time": data.duration - 3600}))
    fc = ok(
        client.put(
            f"/forecast/{testid}",
            json={"point_names": ["TDryBul"], "horizon": 7200, "interval": 3600},
        )
    )
    assert fc["TDryBul"][1] == fc["TDryBul"][2]
    ok(client.put(f"/stop/{testid}"))


def test_temperature_uncertainty_follows_boptest_error_model():
    case = ResidentialCoolingCase()
    case.initialize(16_848_000.0, 0.0)
    body = {"point_names": ["TDryBul"], "horizon": 24 * 3600, "interval": 3600}
    perfect = case.get_forecast(body)[1]["TDryBul"]
    errors = {}
    for level in ("low", "high"):
        draws = []
        for seed in range(1, 61):
            case.set_scenario({"temperature_uncertainty": level, "seed": seed})
            draws.append([p - f for p, f in zip(perfect, case.get_forecast(body)[1]["TDryBul"],
                                                strict=True)])  # fmt: skip
        errors[level] = draws
    import numpy as np

    low, high = np.asarray(errors["low"]), np.asarray(errors["high"])
    # The first error is N(F0, K0): K0 = 0.6 K (low), 1.5 K (high); 60 draws: +-25 %.
    assert np.std(low[:, 0]) == pytest.approx(0.6, rel=0.25)
    assert np.std(high[:, 0]) == pytest.approx(1.5, rel=0.25)
    # The AR(1) errors grow with the horizon towards K / sqrt(1 - F^2) (1.0 K low, 2.2 K high).
    assert np.std(high[:, -1]) > np.std(low[:, -1])
    # Seeded: the same seed gives the same forecast; another seed another.
    case.set_scenario({"temperature_uncertainty": "medium", "seed": 7})
    first = case.get_forecast(body)[1]["TDryBul"]
    case.set_scenario({"temperature_uncertainty": "medium", "seed": 7})
    assert case.get_forecast(body)[1]["TDryBul"] == first
    case.set_scenario({"temperature_uncertainty": "medium", "seed": 8})
    assert case.get_forecast(body)[1]["TDryBul"] != first
    # BOPTEST: at most 48 h under uncertainty; another interval is a note, not an error.
    with pytest.raises(ConfigError, match="48"):
        case.get_forecast({**body, "horizon": 49 * 3600})
    message, _ = case.get_forecast({**body, "interval": 1800})
    assert "hourly intervals" in message


def test_solar_uncertainty_stays_within_boptest_bounds():
    case = ResidentialCoolingCase()
    case.initialize(16_848_000.0, 0.0)
    body = {"point_names": ["HGloHor"], "horizon": 24 * 3600, "interval": 3600}
    perfect = case.get_forecast(body)[1]["HGloHor"]
    case.set_scenario({"solar_uncertainty": "high", "seed": 3})
    noisy = case.get_forecast(body)[1]["HGloHor"]
    assert noisy != perfect
    for p, n in zip(perfect, noisy, strict=True):
        assert 0.2 * p - 1e-9 <= n <= 2.0 * p + 1e-9  # clipped to [0.2, 2] x the truth


def test_price_scenarios_change_only_the_cost(client):
    kpis = {}
    for price in ("constant", "dynamic", "highly_dynamic"):
        testid = select(client)
        ok(client.put(f"/scenario/{testid}", json={"electricity_price": price}))
        ok(
            client.put(
                f"/initialize/{testid}", json={"start_time": 16_848_000.0, "warmup_period": 0}
            )
        )
        ok(client.put(f"/step/{testid}", json={"step": 6 * 3600}))
        for _ in range(4):
            ok(client.post(f"/advance/{testid}", json={}))
        kpis[price] = ok(client.get(f"/kpi/{testid}"))
        ok(client.put(f"/stop/{testid}"))
    c, d, h = kpis["constant"], kpis["dynamic"], kpis["highly_dynamic"]
    assert c["ener_tot"] > 0.0 and c["ener_tot"] == d["ener_tot"] == h["ener_tot"]
    assert c["cost_tot"] == pytest.approx(PRICE_CONSTANT * c["ener_tot"], rel=1e-12)
    assert PRICE_NIGHT * d["ener_tot"] < d["cost_tot"] < PRICE_DAY * d["ener_tot"]
    assert h["cost_tot"] != c["cost_tot"]
    assert c["emis_tot"] == pytest.approx(EMISSION_FACTOR * c["ener_tot"], rel=1e-12)


# -- against the benchmark ----------------------------------------------------------------


def test_the_study_period_gives_the_benchmark_energy(client, study_reference):
    # v0.x paths (no testid): the embedded pi-hysteresis drives the unit at its own 60 s
    # clock, so hourly advances without activation reproduce the benchmark's run.
    expected, _ = study_reference
    ok(client.put("/scenario", json={"time_period": "study_48h"}))
    ok(client.put("/step", json={"step": 3600}))
    n = 0
    while ok(client.post("/advance", json={"oveSpeed_u": 0.9, "oveSpeed_activate": 0})):
        n += 1
    assert n == 48
    got = ok(client.get("/kpi"))
    assert got["ener_tot"] * AREA == pytest.approx(expected.energy_elec, rel=1e-9)
    assert got["tdis_tot"] == pytest.approx(expected.discomfort, rel=1e-6, abs=1e-12)


def test_client_adapter_matches_the_benchmark_on_the_study_period(url, study_reference):
    expected, run = study_reference
    # pi-hysteresis samples every 60 s in the benchmark; the adapter drives it at that step.
    pi = make(reference_id(), command_min=0.23)  # the served unit's smallest command
    result = adapter.run(pi, url, scenario={"time_period": "study_48h"}, step=60.0)
    got = result.kpis
    assert set(got) == set(KPI_UNITS)
    assert got["ener_tot"] * AREA == pytest.approx(expected.energy_elec, rel=1e-9)
    assert got["tdis_tot"] == pytest.approx(expected.discomfort, rel=1e-6, abs=1e-9)
    assert got["pele_tot"] > 0.0 and got["time_rat"] > 0.0
    ts = result.timeseries
    assert len(ts) == 2880 + 1  # 48 h of 60 s steps, plus the call that met the end
    temp_ref = run.plant.timeseries["temp_in"].to_numpy()[::6]
    assert abs(ts["temp_in"].to_numpy()[:2880] - temp_ref).max() < 1e-9
    assert result.testid is not None


def test_client_adapter_over_a_14_day_period_equals_the_in_process_test(url):
    scenario = {"time_period": "typical_cool_day", "electricity_price": "dynamic"}
    result = adapter.run(make("on-off"), url, scenario=scenario, step=600.0)
    assert len(result.timeseries) == 14 * 144 + 1
    # The same controller driving an in-process test through the same calls.
    controller = make("on-off")
    case = ResidentialCoolingCase()
    y = case.set_scenario(scenario)[1]["time_period"]
    case.set_step({"step": 600.0})
    controller.reset(seed=0)
    body = {"point_names": ["TDryBul", "HGloHor"], "horizon": controller.horizon * 600.0,
            "interval": 600.0}  # fmt: skip
    commands = []
    while y:
        obs = adapter._observation(y, adapter.PointMap(), commands[-1] if commands else 0.0)
        fc = adapter._forecast(case.get_forecast(body)[1], adapter.PointMap(), obs["time"],
                               600.0, controller.horizon)  # fmt: skip
        commands.append(float(controller.step(obs, fc)))
        y = case.advance({"oveSpeed_u": commands[-1], "oveSpeed_activate": 1})[1]
    assert result.timeseries["command"].tolist() == commands
    alone = case.get_kpis()[1]
    for name in ("ener_tot", "tdis_tot", "cost_tot", "pele_tot"):
        assert result.kpis[name] == pytest.approx(alone[name], rel=1e-12, abs=1e-15)
    assert alone["ener_tot"] > 0.0


def test_adapter_errors_are_clear(url):
    with pytest.raises(adapter.BoptestError, match="bestest_air"):
        adapter.run(make("pi-hysteresis", command_min=0.23), url, "bestest_air")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nobody listens here once the socket closes
    with pytest.raises(adapter.BoptestError, match="cannot reach"):
        adapter.run(
            make("pi-hysteresis", command_min=0.23), f"http://127.0.0.1:{port}", timeout=2.0
        )
    with pytest.raises(ConfigError, match="url"):
        adapter.run(make("pi-hysteresis", command_min=0.23), "ftp://example.org")


# -- load ---------------------------------------------------------------------------------


def test_twenty_concurrent_clients_without_errors_or_cross_talk(url):
    n_clients, n_advances = 20, 100
    failures: list[str] = []
    finals: dict[int, dict] = {}

    def settings(i):
        return 300.0 + 31.0 * i, round(0.3 + 0.03 * i, 6)  # step [s], command [-]

    def client_run(i):
        step, command = settings(i)
        try:
            with httpx.Client(base_url=url, timeout=60.0) as c:
                testid = select(c)
                ok(c.put(f"/step/{testid}", json={"step": step}))
                body = {"oveSpeed_u": command, "oveSpeed_activate": 1}
                for k in range(1, n_advances + 1):
                    response = c.post(f"/advance/{testid}", json=body)
                    if response.status_code != 200:  # 5xx above all
                        failures.append(f"client {i}: HTTP {response.status_code}")
                        return
                    y = response.json()["payload"]
                    if y["time"] != pytest.approx(k * step, abs=1e-6):  # its own clock only
                        failures.append(f"client {i}: time {y['time']} after {k} x {step} s")
                        return
                finals[i] = y
                ok(c.put(f"/stop/{testid}"))
        except Exception as exc:  # collected: a thread's exception would be lost
            failures.append(f"client {i}: {exc!r}")

    threads = [threading.Thread(target=client_run, args=(i,)) for i in range(n_clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=180.0)
    assert not failures, failures
    assert len(finals) == n_clients
    # No cross-talk: each test ends exactly where the same inputs take a private test case.
    for i, y in finals.items():
        step, command = settings(i)
        case = ResidentialCoolingCase()
        case.set_step({"step": step})
        for _ in range(n_advances):
            _, alone = case.advance({"oveSpeed_u": command, "oveSpeed_activate": 1})
        assert y["reaTZon_y"] == alone["reaTZon_y"] and y["reaPEle_y"] == alone["reaPEle_y"]


# -- serve() and optional dependencies ----------------------------------------------------


@pytest.mark.parametrize(
    ("host", "port", "needle"),
    [
        ("", 5000, "host"),
        ("not a host!", 5000, "host"),
        ("127.0.0.1", 0, "port"),
        ("127.0.0.1", 70000, "port"),
        ("127.0.0.1", "5000", "port"),
        ("127.0.0.1", True, "port"),
    ],
)
def test_serve_rejects_bad_addresses(host, port, needle):
    with pytest.raises(ConfigError, match=needle):
        serve(host=host, port=port)


def test_serve_reports_a_busy_port():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        with pytest.raises(ConfigError, match="cannot listen"):
            serve(host="127.0.0.1", port=port)


def test_import_hvaclab_works_without_the_optional_dependencies():
    script = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("fastapi", "uvicorn", "gymnasium", "starlette"):
            raise ImportError(f"blocked {name}")
sys.meta_path.insert(0, Block())
import importlib, pkgutil
import hvaclab, hvaclab.interfaces, hvaclab.interfaces.boptest
for module in pkgutil.iter_modules(hvaclab.interfaces.boptest.__path__):
    importlib.import_module(f"hvaclab.interfaces.boptest.{module.name}")
from hvaclab.errors import ConfigError
out = []
try:
    hvaclab.interfaces.boptest.app.create_app()
except ConfigError as exc:
    out.append(str(exc))
try:
    import hvaclab.interfaces.gym
except ConfigError as exc:
    out.append(str(exc))
print(json.dumps(out))
"""
    done = subprocess.run(
        [sys.executable, "-c", "import json\n" + script],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    messages = json.loads(done.stdout)
    assert len(messages) == 2
    assert "hvaclab[serve]" in messages[0] and "hvaclab[gym]" in messages[1]


# -- a test over the whole year: chained plant windows ------------------------------------

POINTS = [*MEASUREMENTS, *INPUTS]


@pytest.fixture(scope="module")
def daily_windows():
    """The synthetic year served on one-day plant windows (the service's are 14 days)."""
    return TestCaseData(window=86400.0)


def _drive(case, start, warmup, final, *, price="dynamic"):
    """The baseline to the first window boundary (a day after the warm-up's start, landed on),
    then 1234 s advances alternating a cycling override with the baseline, the override
    running the unit over the advances that cross the other boundaries; the payloads."""
    case.set_scenario({"electricity_price": price})
    case.initialize(start, warmup, final)
    t0 = start - warmup
    boundaries = [t0 + 86_400.0 * i for i in (2, 3)]
    case.set_step({"step": 86_400.0 - warmup})
    payloads = [case.advance({})[1]]
    case.set_step({"step": 1234.0})
    i = 0
    while True:
        t = case.time
        if any(t < b <= t + 2 * 1234.0 for b in boundaries):
            body = {"oveSpeed_u": 0.8, "oveSpeed_activate": 1}
        elif i % 3 == 2:
            body = {}
        else:
            body = {"oveSpeed_u": 0.8 * (i % 2), "oveSpeed_activate": 1}
        y = case.advance(body)[1]
        if not y:
            return payloads
        payloads.append(y)
        i += 1


def test_a_test_across_window_boundaries_equals_one_plant(daily_windows):
    # July, 15:00 local: the baseline runs the unit at the first boundary, the override at
    # the others; a one-day window each, against the one plant of a 14-day window.
    t0 = 16_329_600.0 + 15 * 3600.0
    start, warmup = t0 + 43_200.0, 43_200.0
    final = start + 2.6 * 86400
    chained, single = ResidentialCoolingCase(daily_windows), ResidentialCoolingCase()
    a = _drive(chained, start, warmup, final)
    b = _drive(single, start, warmup, final)
    assert chained.plant is not single.plant and single.plant.n_steps >= 3 * 8640
    assert chained._window.index == 3  # three boundaries crossed, one landed on
    assert a[0]["time"] == t0 + 86_400.0 and len(a) == len(b) > 140
    assert a[0]["reaOn_y"] == 1.0 and a[0]["oveSpeed_activate"] == 0.0  # the baseline runs
    on = {y["time"]: y["reaOn_y"] for y in a}
    for boundary in (t0 + 2 * 86_400.0, t0 + 3 * 86_400.0):
        before = max(t for t in on if t < boundary)
        assert on[before] == 1.0 and on[min(t for t in on if t > boundary)] == 1.0
    for y, z in zip(a, b, strict=True):
        assert y["time"] == z["time"]
        for name in POINTS:
            assert y[name] == pytest.approx(z[name], rel=1e-12, abs=1e-9), (y["time"], name)
    body = {"point_names": POINTS, "start_time": -math.inf, "final_time": math.inf}
    got, want = chained.get_results(body)[1], single.get_results(body)[1]
    assert got["time"] == want["time"] and len(got["time"]) == round(3.1 * 86400 / 30) + 1
    for name in POINTS:
        np.testing.assert_allclose(got[name], want[name], rtol=1e-12, atol=1e-9, err_msg=name)
    # A part of the results that straddles a boundary is the same part of the whole.
    boundary = t0 + 2 * 86400
    part = {"point_names": ["reaTZon_y"], "start_time": boundary - 95, "final_time": boundary + 61}
    piece = chained.get_results(part)[1]
    assert piece["time"] == [boundary - 90 + 30 * i for i in range(6)]
    i0 = got["time"].index(boundary - 90)
    assert piece["reaTZon_y"] == got["reaTZon_y"][i0 : i0 + 6]
    # The KPIs over the windows: those of the one plant, and boptest_kpis on its series.
    kpis, alone = chained.get_kpis()[1], single.get_kpis()[1]
    for name in ("tdis_tot", "ener_tot", "cost_tot", "emis_tot", "pele_tot"):
        assert kpis[name] == pytest.approx(alone[name], rel=1e-9, abs=1e-12), name
    ts = single.plant.result().timeseries.iloc[round(warmup / 10.0) :]
    band = default_data().period_band(None)  # the band of a test of the client's own window
    reference = boptest_kpis(ts, 10.0, band, floor_area=AREA, price=0.0,
                             emission_factor=EMISSION_FACTOR)  # fmt: skip
    for name in ("tdis_tot", "ener_tot", "emis_tot", "pele_tot"):
        assert kpis[name] == pytest.approx(reference[name], rel=1e-9), name
    mid = start + (np.arange(len(ts)) + 0.5) * 10.0
    cost = np.sum(ts["power_elec"].to_numpy() * default_data().price("dynamic", mid)) * 10.0
    assert kpis["cost_tot"] == pytest.approx(cost / 3.6e6 / AREA, rel=1e-9)
    assert kpis["tdis_tot"] > 0.0 and kpis["ener_tot"] > 0.0


class _LookAhead(Controller):
    """A baseline that reads its forecast two hours ahead: its command follows the outdoor
    temperature then."""

    id = "test-look-ahead"
    sample_time = 60.0
    horizon = 120

    def step(self, observation, forecast):
        return min(max(0.6 + 0.02 * (forecast.temp_out[-1] - 25.0), 0.23), 1.0)


def test_a_forecast_reading_baseline_sees_past_the_window_end(daily_windows):
    # Near a window's end the baseline's forecast reaches into the next window's weather.
    runs = []
    for data in (daily_windows, default_data()):
        case = ResidentialCoolingCase(data, baseline=_LookAhead())
        case.initialize(16_329_600.0, 0.0, 16_329_600.0 + 2.5 * 86400)
        case.set_step({"step": 3000.0})
        while case.advance({})[1]:
            pass
        runs.append(case.get_results({"point_names": ["reaCom_y", "reaTZon_y"]})[1])
    chained, single = runs
    for name in ("reaCom_y", "reaTZon_y"):
        np.testing.assert_allclose(chained[name], single[name], rtol=1e-12, atol=1e-9)
    assert len(set(chained["reaCom_y"])) > 100  # the forecast moves the command


def test_passed_windows_are_released(daily_windows):
    case = ResidentialCoolingCase(daily_windows)
    case.initialize(1_000_000.0, 0.0)
    case.set_step({"step": 21_600.0})
    plants = []
    for _ in range(4 * 5):  # five days
        plants.append(weakref.ref(case.plant))
        case.advance({})
    plants.append(weakref.ref(case.plant))
    gc.collect()
    alive = {id(p()) for p in plants if p() is not None}
    assert alive == {id(case.plant)}  # the current window's plant only
    assert len(case._results.archive) == 5  # what results need of the passed ones
    assert len(daily_windows._templates) <= TEMPLATE_CACHE


def test_full_period_starts_at_the_year_start_without_a_warm_up(client):
    testid = select(client)
    data = default_data()
    full = data.periods["full_period"]
    assert (full.start, full.warmup, full.end) == (0.0, 0.0, data.duration)
    y = ok(client.put(f"/scenario/{testid}", json={"time_period": "full_period"}))["time_period"]
    # Nothing precedes time 0: the state is the plant's initial one, not warmed up.
    assert y["time"] == 0.0 and y["reaTZon_y"] == pytest.approx(26.0 + KELVIN, abs=1e-12)
    assert ok(client.get(f"/scenario/{testid}"))["time_period"] == "full_period"
    ok(client.put(f"/step/{testid}", json={"step": 16 * 86400}))  # past the first window
    assert ok(client.post(f"/advance/{testid}", json={}))["time"] == 16 * 86400.0
    res = ok(client.put(f"/results/{testid}", json={"point_names": ["reaTZon_y"]}))
    assert res["time"][0] == 0.0 and res["time"][-1] == 16 * 86400.0
    assert len(res["time"]) == 16 * 2880 + 1 and res["reaTZon_y"][0] == y["reaTZon_y"]
    assert ok(client.get(f"/kpi/{testid}"))["ener_tot"] > 0.0
    ok(client.put(f"/stop/{testid}"))


def test_a_test_runs_to_the_end_of_the_year_then_gives_an_empty_payload(client):
    testid = select(client)
    data = default_data()
    start = data.duration - 3 * 86400.0
    ok(client.put(f"/initialize/{testid}", json={"start_time": start, "warmup_period": 0}))
    ok(client.put(f"/step/{testid}", json={"step": 86400.0 + 3600.0}))
    times = [ok(client.post(f"/advance/{testid}", json={}))["time"] for _ in range(3)]
    assert times == [start + 90_000.0, start + 180_000.0, data.duration]
    response = client.post(f"/advance/{testid}", json={})
    assert ok(response) == {} and "End of test case scenario" in response.json()["message"]
    ok(client.put(f"/stop/{testid}"))


def test_full_period_runs_over_chained_windows_to_the_data_end():
    year = default_data().weather
    five_days = dataclasses.replace(year, data=year.data.iloc[16_320 : 16_320 + 5 * 96 + 1])
    data = TestCaseData(five_days, window=86400.0)
    assert data.periods["full_period"].end == 5 * 86400.0
    case = ResidentialCoolingCase(data)
    assert case.set_scenario({"time_period": "full_period"})[1]["time_period"]["time"] == 0.0
    case.set_step({"step": 86400.0})
    times = []
    while y := case.advance({})[1]:
        times.append(y["time"])
    assert times == [86400.0 * i for i in range(1, 6)] and case._window.index == 4
    assert case.advance({"oveSpeed_u": 1.0, "oveSpeed_activate": 1})[1] == {}
    results = case.get_results({"point_names": ["reaPEle_y"]})[1]
    assert len(results["time"]) == 5 * 2880 + 1 and results["time"][-1] == 5 * 86400.0


def test_full_period_on_an_epw_year(shared_weather_dir):
    data = TestCaseData(str(shared_weather_dir / "chicago.epw"))
    full = data.periods["full_period"]
    assert (full.start, full.end) == (0.0, 365 * 86400.0)
    case = ResidentialCoolingCase(data)
    assert case.set_scenario({"time_period": "full_period"})[1]["time_period"]["time"] == 0.0
    case.set_step({"step": 15 * 86400.0})  # across the first boundary (14 days)
    assert case.advance({})[1]["time"] == 15 * 86400.0 and case._window.index == 1
    kpis = case.get_kpis()[1]
    assert kpis["tdis_tot"] > 0.0  # January in Chicago: cold, and the unit only cools
