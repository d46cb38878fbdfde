"""
A client written the way BOPTEST's example client (``examples/python/interface.py``,
``control_test``) is, with ``requests``, against a real ``hvaclab serve`` process on a free
loopback port: select, name/inputs/measurements, scenario or initialize with warm-up, step,
scenario query, advance with the baseline (empty inputs) until the payload is empty, kpi,
results, stop.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("uvicorn")
requests = pytest.importorskip("requests")

from hvaclab.interfaces.boptest.data import default_data  # noqa: E402
from hvaclab.interfaces.boptest.kpis import KPI_UNITS  # noqa: E402

AREA = 120.0  # floor area of the default house [m2]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def url():
    port = _free_port()
    script = Path(sys.executable).with_name("hvaclab")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "hvaclab.cli"]
    process = subprocess.Popen(
        [*command, "serve", "--host", "127.0.0.1", "--port", str(port)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )  # fmt: skip
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120.0
        while True:
            try:
                if requests.get(f"{base}/version", timeout=2.0).status_code == 200:
                    break
            except requests.ConnectionError:
                pass
            if process.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"hvaclab serve did not start: {process.stderr.read()[-2000:]}")
            time.sleep(0.2)
        yield base
    finally:
        process.terminate()
        process.wait(timeout=30)


def control_test(url, scenario=None, start_time=0.0, warmup_period=0.0, length=86400.0,
                 step=300.0):  # fmt: skip
    """BOPTEST's example ``control_test`` with the baseline controller (no inputs)."""

    def check_response(response):
        assert response.status_code == 200, response.text
        return response.json()["payload"]

    testid = requests.post(f"{url}/testcases/residential_cooling/select").json()["testid"]
    try:
        name = check_response(requests.get(f"{url}/name/{testid}"))
        inputs = check_response(requests.get(f"{url}/inputs/{testid}"))
        measurements = check_response(requests.get(f"{url}/measurements/{testid}"))
        if scenario is not None:
            res = check_response(requests.put(f"{url}/scenario/{testid}", json=scenario))
            res = res["time_period"]
            if res is None:
                res = check_response(requests.put(
                    f"{url}/initialize/{testid}",
                    json={"start_time": start_time, "warmup_period": warmup_period},
                ))  # fmt: skip
                final_time = start_time + length
                total_time_steps = int(length / step)
            else:
                start_time = int(res["time"])
                final_time = 10e9
                total_time_steps = int((365 * 24 * 3600) / step)
        else:
            res = check_response(requests.put(
                f"{url}/initialize/{testid}",
                json={"start_time": start_time, "warmup_period": warmup_period},
            ))  # fmt: skip
            final_time = start_time + length
            total_time_steps = int(length / step)
        control_step = check_response(requests.put(f"{url}/step/{testid}", json={"step": step}))
        current = requests.get(f"{url}/scenario/{testid}").json()
        u: dict = {}
        times = []
        for _ in range(total_time_steps):
            y = check_response(requests.post(f"{url}/advance/{testid}", json=u))
            if not y:
                break
            times.append(y["time"])
        kpi = check_response(requests.get(f"{url}/kpi/{testid}"))
        points = list(measurements.keys()) + list(inputs.keys())
        results = check_response(requests.put(
            f"{url}/results/{testid}",
            json={"point_names": points, "start_time": start_time, "final_time": final_time},
        ))  # fmt: skip
        end = requests.get(f"{url}/advance/{testid}")  # wrong method: the envelope's 405
        assert end.status_code == 405 and end.json()["status"] == 405
    finally:
        stopped = requests.put(f"{url}/stop/{testid}")
    assert stopped.status_code == 200
    return {
        "name": name, "init": res, "step": control_step, "scenario": current, "times": times,
        "kpi": kpi, "results": results, "start_time": start_time,
    }  # fmt: skip


def test_example_client_on_the_study_period(url):
    from hvaclab import Scenario, run_case
    from hvaclab.control import reference_id

    out = control_test(url, scenario={"time_period": "study_48h"}, step=600.0)
    period = default_data().periods["study_48h"]
    assert out["name"] == {"name": "residential_cooling"}
    assert out["step"] == {"step": 600.0}
    assert set(out["scenario"]["payload"]) == {"electricity_price", "time_period",
        "temperature_uncertainty", "solar_uncertainty", "seed"}  # fmt: skip
    assert out["start_time"] == period.start
    assert len(out["times"]) == 288 and out["times"][-1] == period.end
    assert set(out["kpi"]) == set(KPI_UNITS)
    results = out["results"]
    assert results["time"][0] == period.start and results["time"][-1] == period.end
    assert len(results["time"]) == 48 * 120 + 1 and len(results["reaTZon_y"]) == 48 * 120 + 1
    # The benchmark's energy for the reference controller on the same weather and warm-up.
    year = default_data().weather
    scenario = Scenario(year.select("07-15", 48), warmup_hours=24.0, warmup_source=year)
    energy = run_case(scenario, reference_id()).kpis.energy_elec
    assert out["kpi"]["ener_tot"] * AREA == pytest.approx(energy, rel=1e-9)


def test_example_client_on_typical_cool_day(url):
    out = control_test(
        url,
        scenario={"time_period": "typical_cool_day", "electricity_price": "highly_dynamic"},
        step=3600.0,
    )
    period = default_data().periods["typical_cool_day"]
    assert out["start_time"] == period.start
    assert len(out["times"]) == 14 * 24 and out["times"][-1] == period.end
    assert out["kpi"]["ener_tot"] > 0.0 and out["kpi"]["cost_tot"] > 0.0
    assert out["results"]["time"][-1] == period.end


def test_example_client_from_any_start_time_with_an_odd_step(url):
    start = 23_456_789.0  # late September, not on any stamp or plant step
    out = control_test(url, start_time=start, warmup_period=2 * 86400.0, length=3600.0,
                       step=101.0)  # fmt: skip
    assert out["times"][:3] == [start + 101.0, start + 202.0, start + 303.0]
    assert len(out["times"]) == 35  # int(3600 / 101) advances
    assert out["results"]["time"][0] >= start and out["results"]["time"][-1] == out["times"][-1]


def test_example_client_stops_cleanly_past_the_end_of_the_year(url):
    duration = default_data().duration
    out = control_test(url, start_time=duration - 7200.0, length=86400.0, step=900.0)
    assert out["times"][-1] == duration and len(out["times"]) == 8  # then {} ended the loop
