"""
Latency of the BOPTEST-compatible service's ``/advance`` with a 600 s control step, and a
load test, for this tree and an earlier revision measured in the same run.

Series: the test case in process (no HTTP), then the service on loopback (uvicorn in a
thread of this process) through a kept-alive ``http.client`` connection (what
:func:`hvaclab.interfaces.boptest.client.run` uses) and through ``httpx`` if installed; each
with the override activated and with the embedded baseline (pi-hysteresis) acting. Each series has
``N_CALLS`` timed advances on the study's 48 h (``time_period`` ``study_48h`` where the
revision has it, else its whole 48 h weather: the same days), re-initialised untimed when the
period ends. Then 20 concurrent clients x 100 advances: count of non-200 answers, wall time
and the median advance under load.

The earlier revision (default ``HEAD``: the last commit, before this tree's uncommitted work)
is checked out into a temporary ``git worktree`` and this script runs again there with its
sources (same interpreter and dependencies, only ``PYTHONPATH`` differs).

BOPTEST itself is not measured: it needs Docker (and its web, worker and Redis services),
which this environment does not have; its users report hundreds of milliseconds per advance
(REFERENCE section 7).

Run: ``python benchmarks/bench_boptest.py [--rev REV] [--no-compare]``.
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import platform
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

N_CALLS = 1000
STEP = 600.0
WARMUP_CALLS = 20
N_CLIENTS, N_LOAD_ADVANCES = 20, 100
ROOT = Path(__file__).resolve().parents[1]


def _stats(seconds: list[float]) -> tuple[float, float, float]:
    ms = np.asarray(seconds) * 1e3
    return float(np.median(ms)), float(np.percentile(ms, 99)), float(ms.mean())


def _start_case(case) -> None:
    try:
        case.set_scenario({"time_period": "study_48h"})
    except Exception:  # an earlier revision: its whole weather is the study's 48 h
        case.initialize(0.0, 0.0)


def _service():
    """The service's test case and server start: this tree's modules, or those of an earlier
    revision (one ``hvaclab.interfaces.server`` module before the ``boptest`` package)."""
    try:
        from hvaclab.interfaces.boptest.case import ResidentialCoolingCase
        from hvaclab.interfaces.boptest.serve import serve_in_thread
    except ImportError:
        from hvaclab.interfaces.server import ResidentialCoolingCase, serve_in_thread
    return ResidentialCoolingCase, serve_in_thread


def in_process(active: bool) -> list[float]:
    ResidentialCoolingCase, _ = _service()
    case = ResidentialCoolingCase()
    _start_case(case)
    case.set_step({"step": STEP})
    body = {"oveSpeed_u": 0.5, "oveSpeed_activate": 1 if active else 0}
    times = []
    while len(times) < N_CALLS + WARMUP_CALLS:
        t = time.perf_counter()
        _, y = case.advance(body)
        elapsed = time.perf_counter() - t
        if not y:  # the period ended: start again, untimed
            _start_case(case)
            continue
        times.append(elapsed)
    return times[WARMUP_CALLS:]


class _Client:
    def __init__(self, url: str):
        host, port = url.removeprefix("http://").split(":")
        self.conn = http.client.HTTPConnection(host, int(port), timeout=60)

    def call(self, method, path, body=None, check=True):
        data = None if body is None else json.dumps(body).encode()
        self.conn.request(method, path, body=data, headers={"Content-Type": "application/json"})
        response = self.conn.getresponse()
        decoded = json.loads(response.read())
        if check and response.status != 200:
            raise RuntimeError(f"{method} {path}: {response.status} {decoded}")
        return response.status, decoded

    def start(self, testid):
        status, _ = self.call("PUT", f"/scenario/{testid}", {"time_period": "study_48h"}, False)
        if status != 200:
            self.call("PUT", f"/scenario/{testid}", {"time_period": "full_period"})


def over_http_client(url: str, active: bool) -> list[float]:
    c = _Client(url)
    testid = c.call("POST", "/testcases/residential_cooling/select")[1]["testid"]
    c.start(testid)
    c.call("PUT", f"/step/{testid}", {"step": STEP})
    body = {"oveSpeed_u": 0.5, "oveSpeed_activate": 1 if active else 0}
    times = []
    while len(times) < N_CALLS + WARMUP_CALLS:
        t = time.perf_counter()
        y = c.call("POST", f"/advance/{testid}", body)[1]["payload"]
        elapsed = time.perf_counter() - t
        if not y:
            c.start(testid)
            continue
        times.append(elapsed)
    c.call("PUT", f"/stop/{testid}")
    c.conn.close()
    return times[WARMUP_CALLS:]


def over_httpx(url: str, active: bool) -> list[float] | None:
    try:
        import httpx
    except ImportError:
        return None
    with httpx.Client(base_url=url, timeout=30) as c:
        testid = c.post("/testcases/residential_cooling/select").json()["testid"]

        def start():
            if c.put(f"/scenario/{testid}", json={"time_period": "study_48h"}).status_code != 200:
                c.put(f"/scenario/{testid}", json={"time_period": "full_period"})

        start()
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
                start()
                continue
            times.append(elapsed)
        c.put(f"/stop/{testid}")
    return times[WARMUP_CALLS:]


def load(url: str) -> dict:
    """20 clients x 100 advances at once: errors, wall time, median advance under load."""
    statuses: list[int] = []
    latencies: list[float] = []
    clocks_ok = [True]
    lock = threading.Lock()

    def client(i: int) -> None:
        c = _Client(url)
        step = 300.0 + 30.0 * i  # multiples of 10 s: an earlier revision needs them
        testid = c.call("POST", "/testcases/residential_cooling/select")[1]["testid"]
        c.call("PUT", f"/step/{testid}", {"step": step})
        body = {"oveSpeed_u": 0.3 + 0.03 * i, "oveSpeed_activate": 1}
        for k in range(1, N_LOAD_ADVANCES + 1):
            t = time.perf_counter()
            status, decoded = c.call("POST", f"/advance/{testid}", body, check=False)
            elapsed = time.perf_counter() - t
            with lock:
                statuses.append(status)
                latencies.append(elapsed)
                if status == 200 and abs(decoded["payload"]["time"] - k * step) > 1e-6:
                    clocks_ok[0] = False
        c.call("PUT", f"/stop/{testid}", check=False)
        c.conn.close()

    threads = [threading.Thread(target=client, args=(i,)) for i in range(N_CLIENTS)]
    start = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.perf_counter() - start
    return {
        "requests": len(statuses),
        "non_200": sum(s != 200 for s in statuses),
        "5xx": sum(s >= 500 for s in statuses),
        "own_clocks": clocks_ok[0],
        "wall_s": wall,
        "median_ms": float(np.median(latencies) * 1e3),
    }


def measure() -> dict:
    _, serve_in_thread = _service()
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
        stress = load(url)
    return {"rows": rows, "load": stress}


def _other_revision(rev: str) -> dict:
    folder = Path(tempfile.mkdtemp(prefix="hvaclab-rev-")) / "tree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(folder), rev],
                   check=True, capture_output=True)  # fmt: skip
    try:
        env = {**os.environ, "PYTHONPATH": str(folder / "src")}
        done = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--json"],
                              check=True, capture_output=True, text=True, env=env)  # fmt: skip
        return json.loads(done.stdout.strip().splitlines()[-1])
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(folder)],
                       check=False, capture_output=True)  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rev", default="HEAD", help="earlier revision (default HEAD)")
    parser.add_argument("--no-compare", action="store_true", help="this tree only")
    parser.add_argument("--json", action="store_true", help="print one JSON line (internal)")
    args = parser.parse_args()
    if args.json:
        print(json.dumps(measure()))
        return
    results = {"this tree": measure()}
    if not args.no_compare:
        results[f"revision {args.rev}"] = _other_revision(args.rev)
    print(f"/advance, {STEP:g} s step, {N_CALLS} timed calls per series")
    print(f"Python {platform.python_version()} on {platform.machine()} ({sys.platform})")
    for label, result in results.items():
        print(f"\n{label}")
        print(f"{'series':<34} {'median ms':>10} {'p99 ms':>8} {'mean ms':>8}")
        for name, (median, p99, mean) in result["rows"]:
            print(f"{name:<34} {median:>10.2f} {p99:>8.2f} {mean:>8.2f}")
        s = result["load"]
        print(
            f"load {N_CLIENTS} clients x {N_LOAD_ADVANCES}: {s['requests']} advances, "
            f"{s['non_200']} non-200 ({s['5xx']} 5xx), own clocks {s['own_clocks']}, "
            f"{s['wall_s']:.2f} s wall, median {s['median_ms']:.2f} ms under load"
        )
        loopback = [m for name, (m, _, _) in result["rows"] if "http.client" in name]
        print(
            f"target: median <= 2 ms on loopback -> {'met' if max(loopback) <= 2.0 else 'MISSED'}"
        )
    print(f"\n{'BOPTEST (reported, not run here)':<34} hundreds of ms -- needs Docker")


if __name__ == "__main__":
    main()
