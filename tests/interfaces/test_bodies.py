"""
The BOPTEST service's request bodies as clients send them: JSON, forms with repeated keys (as
VOLTTRON's BOPTEST client sends ``point_names``; BOPTEST's web server parses forms with
express's ``urlencoded({extended: true})``, which collects repeated keys in a list), query
strings; ``/submit`` as BOPTEST answers it without a dashboard; and a fuzz of malformed,
extreme and nested bodies, each a 4xx in BOPTEST's envelope, never a 500.
"""

from __future__ import annotations

import json
import random
from urllib.parse import urlencode

import pytest

pytest.importorskip("fastapi")
httpx = pytest.importorskip("httpx")

from fastapi.testclient import TestClient  # noqa: E402

from hvaclab.interfaces.boptest.app import create_app  # noqa: E402
from hvaclab.interfaces.boptest.bodies import parse_body  # noqa: E402
from hvaclab.interfaces.boptest.points import FORECAST_POINTS, MEASUREMENTS  # noqa: E402

FORM = {"Content-Type": "application/x-www-form-urlencoded"}
JSON = {"Content-Type": "application/json"}


@pytest.fixture(scope="module")
def app():
    return create_app(max_tests=8)


@pytest.fixture
def client(app):
    # Server exceptions become responses: a 500 is seen as a 500, not raised here.
    with TestClient(app, raise_server_exceptions=False) as c:
        yield c


def points_form(names, **extra) -> str:
    """``point_names`` repeated, as VOLTTRON's client (``requests`` ``data=``) sends a list."""
    return urlencode([("point_names", n) for n in names] + list(extra.items()))


def envelope(response, status: int):
    assert response.status_code == status, response.text
    body = response.json()
    assert body["status"] == status and isinstance(body["message"], str)
    return body


# --- forms, JSON and query strings -------------------------------------------------------------


def test_a_form_collects_repeated_keys_as_express_does():
    body = parse_body(
        b"point_names=a&point_names=b&start_time=0&x[]=1&x[]=2&y[k]=v", FORM["Content-Type"]
    )
    assert body == {"point_names": ["a", "b"], "start_time": "0", "x": ["1", "2"], "y": {"k": "v"}}
    assert parse_body(b"point_names=a", FORM["Content-Type"]) == {"point_names": "a"}


def test_form_encoded_results_and_forecast_return_every_point_asked_for(client):
    names = sorted(MEASUREMENTS)[:3]
    envelope(client.put("/initialize", data={"start_time": 0, "warmup_period": 0}), 200)
    envelope(client.put("/step", data={"step": 1800}), 200)
    envelope(client.post("/advance", data={}), 200)
    form = urlencode(
        [("point_names", n) for n in names] + [("start_time", 0), ("final_time", 1800)]
    )
    payload = envelope(client.put("/results", content=form, headers=FORM), 200)["payload"]
    assert set(payload) == {*names, "time"}
    points = sorted(FORECAST_POINTS)[:2]
    form = urlencode(
        [("point_names", n) for n in points] + [("horizon", 3600), ("interval", 1800)]
    )
    payload = envelope(client.put("/forecast", content=form, headers=FORM), 200)["payload"]
    assert set(payload) == {*points, "time"} and len(payload["time"]) == 3


def test_json_form_and_query_string_give_the_same_answer(client):
    names = sorted(MEASUREMENTS)[:2]
    envelope(client.put("/initialize", json={"start_time": 0, "warmup_period": 0}), 200)
    envelope(client.put("/step", params={"step": 600}), 200)
    assert envelope(client.get("/step"), 200)["payload"] == 600
    envelope(client.post("/advance", json={}), 200)
    asked = {"point_names": names, "start_time": 0, "final_time": 600}
    by_json = client.put("/results", json=asked).json()["payload"]
    form = urlencode(
        [("point_names", n) for n in names] + [("start_time", 0), ("final_time", 600)]
    )
    by_form = client.put("/results", content=form, headers=FORM).json()["payload"]
    by_query = client.put(f"/results?{form}").json()["payload"]
    assert by_json == by_form == by_query
    # A key in both the query string and the body is ambiguous: refused.
    body = envelope(client.put("/step?step=60", json={"step": 120}), 400)
    assert "step" in body["message"]


# --- /submit -----------------------------------------------------------------------------------


def run_scenario(client, testid: str) -> None:
    envelope(client.put(f"/scenario/{testid}", json={"time_period": "peak_cool_day"}), 200)
    envelope(client.put(f"/step/{testid}", json={"step": 86400}), 200)
    while envelope(client.post(f"/advance/{testid}", json={}), 200)["payload"]:
        pass


def test_submit_answers_as_boptest_without_a_dashboard(client):
    testid = client.post("/testcases/residential_cooling/select").json()["testid"]
    submit = f"/submit/{testid}"
    asked = {
        "api_key": "valid_api_key",
        "tag1": "baseline",
        "tag2": "unit_test",
        "unit_test": "True",
    }
    # BOPTEST (testcase.py, post_results_to_dashboard): 500 before a scenario has run to its end.
    body = envelope(client.post(submit, json=asked), 500)
    assert "Formal test scenario" in body["message"]
    envelope(client.post(submit, json={"tag1": "x"}), 400)  # no api_key (the worker's 400)
    run_scenario(client, testid)
    body = envelope(client.post(submit, json=asked), 200)
    assert body["message"] == "/submit API run in unit test mode"
    result = body["payload"]["payload"]["results"][0]
    assert body["payload"]["dash_url"] == "/api/results"
    assert result["buildingType"] == {"uid": "residential_cooling"}
    assert result["tags"] == ["baseline", "unit_test"] and result["isShared"] is True
    assert result["account"] == {"apiKey": "valid_api_key"}
    assert result["scenario"]["timePeriod"] == "peak_cool_day"
    assert result["scenario"]["seed"] == "none"  # None as "none", keys in camel case
    assert result["controlStep"] == "86400.0"
    kpis = client.get(f"/kpi/{testid}").json()["payload"]
    assert result["kpis"] == kpis
    # Eleven tags, a tag or a key that is not a string: 400, BOPTEST's messages.
    many = {f"tag{i}": str(i) for i in range(1, 12)}
    assert (
        "limit is 10"
        in envelope(client.post(submit, json={"api_key": "k", **many}), 400)["message"]
    )
    envelope(client.post(submit, json={"api_key": 3, "unit_test": "True"}), 400)
    envelope(client.post(submit, json={"api_key": "k", "tag1": [1], "unit_test": "True"}), 400)
    # Not in unit-test mode: there is no dashboard to post to.
    body = envelope(client.post(submit, json={"api_key": "k"}), 400)
    assert "dashboard" in body["message"]
    # A form as VOLTTRON-style clients send it.
    form = urlencode({"api_key": "k", "tag1": "a", "unit_test": "True"})
    envelope(client.post(submit, content=form, headers=FORM), 200)


# --- hostile bodies ----------------------------------------------------------------------------

# /step last: a hostile step (1e308 s is a valid one) is reset before the next advance, which
# would otherwise run to the end of the year.
ROUTES = [
    ("PUT", "/initialize/{testid}"), ("PUT", "/scenario/{testid}"), ("POST", "/advance/{testid}"),
    ("PUT", "/forecast/{testid}"), ("PUT", "/results/{testid}"), ("POST", "/submit/{testid}"),
    ("PUT", "/step/{testid}"),
]  # fmt: skip
KEYS = ["start_time", "warmup_period", "final_time", "step", "time_period", "electricity_price",
        "temperature_uncertainty", "solar_uncertainty", "seed", "oveSpeed_u", "oveSpeed_activate",
        "point_names", "horizon", "interval", "api_key", "tag1", "unit_test", "x", ""]  # fmt: skip


def hostile_value(rng: random.Random, depth: int = 0):
    atoms = [
        0, -1, 1, 10**400, -(10**400), 1e308, -1e308, 5e-324, 2**63, 1.5, True, False, None,
        "", "0", "1e999", "-1e999", "Infinity", "nan", "NaN", "x" * 10_000, "\x00", "é",
        "peak_cool_day", "reaTZon_y", "TDryBul", "1e308", "12345678901234567890123",
    ]  # fmt: skip
    choice = rng.random()
    if depth < 3 and choice < 0.15:
        return [hostile_value(rng, depth + 1) for _ in range(rng.randint(0, 4))]
    if depth < 3 and choice < 0.25:
        return {rng.choice(KEYS): hostile_value(rng, depth + 1) for _ in range(rng.randint(0, 3))}
    return rng.choice(atoms)


def hostile_bodies(rng: random.Random):
    """(content, content type) pairs."""
    yield b"[" * 100_000 + b"]" * 100_000, JSON["Content-Type"]  # deeper than any parser's stack
    yield b'{"step": ' + b"[" * 50_000 + b"]" * 50_000 + b"}", JSON["Content-Type"]
    yield b'{"point_names": ["' + b"a" * 2_000_000 + b'"]}', JSON["Content-Type"]
    yield b'{"step": 1' + b"0" * 5000 + b"}", JSON["Content-Type"]  # past int()'s digit limit
    yield b'{"step": 1e400}', JSON["Content-Type"]
    yield b"\xff\xfe\x00", JSON["Content-Type"]
    yield b"\xff\xfe\x00", FORM["Content-Type"]
    yield b"a[b][c][d]=1&a=2", FORM["Content-Type"]
    yield b"point_names[99999999999]=x", FORM["Content-Type"]
    yield b"&&&==&", FORM["Content-Type"]
    yield b"step=1&step=2", FORM["Content-Type"]
    yield b"step=" + b"9" * 5000, FORM["Content-Type"]
    yield b"{}", "text/plain"
    yield b'{"step": 60}', "application/json; charset=latin-1"
    yield b"null", JSON["Content-Type"]
    yield b'"step"', JSON["Content-Type"]
    for _ in range(80):
        value = {rng.choice(KEYS): hostile_value(rng) for _ in range(rng.randint(1, 4))}
        try:
            text = json.dumps(value)
        except ValueError:
            continue
        yield text.encode(), JSON["Content-Type"]
        if rng.random() < 0.3:
            pairs = [(k, v if isinstance(v, str) else json.dumps(v)) for k, v in value.items()]
            yield urlencode(pairs).encode(), FORM["Content-Type"]


def test_every_hostile_body_is_a_4xx_in_the_envelope(client):
    rng = random.Random(28)
    testid = client.post("/testcases/residential_cooling/select").json()["testid"]
    seen, failures = 0, []
    for content, kind in hostile_bodies(rng):
        for method, path in ROUTES:
            response = client.request(method, path.format(testid=testid), content=content,
                                      headers={"Content-Type": kind})  # fmt: skip
            body = response.json()
            assert body["status"] == response.status_code, body
            # BOPTEST's one 500 of a well-formed body: /submit before a scenario's end.
            expected = path.startswith("/submit") and "Formal test scenario" in body["message"]
            if response.status_code >= 500 and not expected:
                failures.append((method, path, content[:120], body["message"][:300]))
            assert "Traceback" not in body["message"]
            seen += 1
        # Whatever was sent, the test goes on answering.
        envelope(client.put(f"/step/{testid}", json={"step": 600}), 200)
    assert not failures, "\n".join(map(str, failures[:20]))
    assert seen > 500
