"""
Latency of the BOPTEST-compatible service's ``/advance`` with a 600 s control step.

Measured in one run: the test case in process (no HTTP), then the service on loopback
(uvicorn in a thread of this process) through a kept-alive ``http.client`` connection (what
:func:`hvaclab.interfaces.boptest.run` uses) and through ``httpx`` if installed; each with the
override activated and with the embedded baseline (pi-hysteresis) acting. Each series has
``N_CALLS`` timed advances; when the 48 h scenario ends the test is re-initialised, untimed.

BOPTEST itself is not measured: it needs Docker (and its web, worker and Redis services),
which this environment does not have. Its users report hundreds of milliseconds per advance
(REFERENCE section 7, issue 8); the figure printed for it below is that report, not a
measurement.

Run: ``python benchmarks/bench_boptest.py``. Prints a table; figures go in docs/interfaces.md.
"""

from __future__ import annotations

import http.client
import json
import platform
import sys
import time

import numpy as np

N_CALLS = 1000
STEP = 600.0
WARMUP_CALLS = 20


def _stats(seconds: list[float]) -> tuple[float, float, float]:
    ms = np.asarray(seconds) * 1e3
    return float(np.median(ms)), float(np.percentile(ms, 99)), float(ms.mean())


def in_process(active: bool) -> list[float]:
    from hvaclab.interfaces.server import ResidentialCoolingCase

    case = ResidentialCoolingCase()
    case.set_step({"step": STEP})
    body = {"oveSpeed_u": 0.5, "oveSpeed_activate": 1 if active else 0}
    times = []
    while len(times) < N_CALLS + WARMUP_CALLS:
        t = time.perf_counter()
        _, y = case.advance(body)
        elapsed = time.perf_counter() - t
        if not y:  # the scenario ended: start again, untimed
            case.initialize(0.0, 0.0)
            continue
        times.append(elapsed)
    return times[WARMUP_CALLS:]


def over_http_client(url: str, active: bool) -> list[float]:
    host, port = url.removeprefix("http://").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=30)

    def call(method, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        conn.request(method, path, body=data, headers={"Content-Type": "application/json"})
        response = conn.getresponse()
        decoded = json.loads(response.read())
        if response.status != 200:
            raise RuntimeError(f"{method} {path}: {response.status} {decoded}")
        return decoded

    testid = call("POST", "/testcases/residential_cooling/select")["testid"]
    call("PUT", f"/step/{testid}", {"step": STEP})
    body = {"oveSpeed_u": 0.5, "oveSpeed_activate": 1 if active else 0}
    times = []
    while len(times) < N_CALLS + WARMUP_CALLS:
        t = time.perf_counter()
        y = call("POST", f"/advance/{testid}", body)["payload"]
        elapsed = time.perf_counter() - t
        if not y:
            call("PUT", f"/initialize/{testid}", {"start_time": 0, "warmup_period": 0})
            continue
        times.append(elapsed)
    call("PUT", f"/stop/{testid}")
    conn.close()
    return times[WARMUP_CALLS:]


def over_httpx(url: str, active: bool) -> list[float] | None:
    try:
        import httpx
    except ImportError:
        return None
    with httpx.Client(base_url=url, timeout=30) as c:
        testid = c.post("/testcases/residential_cooling/select").json()["testid"]
        c.put(f"/step/{testid}", json={"step": STEP})
        body = {"oveSpeed_u": 0.5, "oveSpeed_activate": 1 if active else 0}
        times = []
        while len(times) < N_CALLS + WARMUP_CALLS:
            t = time.perf_counter()
            response = c.post(f"/advance/{testid}", json=body)
            y = response.json()["payload"]
            elapsed = time.perf_counter() - t
            if response.status_code != 200:
                raise RuntimeError(response.text)
            if not y:
                c.put(f"/initialize/{testid}", json={"start_time": 0, "warmup_period": 0})
                continue
            times.append(elapsed)
        c.put(f"/stop/{testid}")
    return times[WARMUP_CALLS:]


def main() -> None:
    from hvaclab.interfaces.server import serve_in_thread

    rows = []
    for active in (True, False):
        label = "override" if active else "baseline"
        rows.append((f"in process, {label}", _stats(in_process(active))))
    with serve_in_thread() as url:
        for active in (True, False):
            label = "override" if active else "baseline"
            rows.append((f"loopback http.client, {label}", _stats(over_http_client(url, active))))
            times = over_httpx(url, active)
            if times is not None:
                rows.append((f"loopback httpx, {label}", _stats(times)))
    print(f"/advance, {STEP:g} s step, {N_CALLS} timed calls per series")
    print(f"Python {platform.python_version()} on {platform.machine()} ({sys.platform})")
    print(f"{'series':<34} {'median ms':>10} {'p99 ms':>8} {'mean ms':>8}")
    for name, (median, p99, mean) in rows:
        print(f"{name:<34} {median:>10.2f} {p99:>8.2f} {mean:>8.2f}")
    print(
        f"{'BOPTEST (reported, not run here)':<34} {'hundreds':>10}"
        "   -- needs Docker; REFERENCE section 7"
    )
    loopback = [m for name, (m, _, _) in rows if name.startswith("loopback http.client")]
    print(f"target: median <= 5 ms on loopback -> {'met' if max(loopback) <= 5.0 else 'MISSED'}")


if __name__ == "__main__":
    main()
