"""
Clients no one on the team wrote, against ``hvaclab serve``: BOPTEST's own API tests and
VOLTTRON's BOPTEST client.

Usage::

    python benchmarks/external_clients.py [--boptest DIR] [--volttron DIR] [--modbus HOURS]

- ``--boptest DIR``: a copy of github.com/ibpsa/project1-boptest (at least
  ``testing/utilities.py``). Its ``partialTestAPI`` (25 tests: version, name, inputs,
  measurements, step, initialize, advance, forecasts, scenario, results, submit and every
  invalid-input test) runs against the service through a test class set up as BOPTEST's own
  ``testing/test_testcase1.py`` sets up its ``API`` class, for the ``residential_cooling``
  case. The tests compare with references under ``testing/references/<case>/`` and write them
  where there are none: the first pass writes them, a second pass checks the service against
  them (a deterministic service passes both).
- ``--volttron DIR``: a copy of github.com/eclipse-volttron/volttron-boptest's
  ``volttron-lib-boptest-integration/src`` (the package ``boptest_integration``). Its
  ``BopTestSimIntegrationLocal`` drives a test over the v0.x paths, as VOLTTRON's agent does:
  forms for initialize, step, advance and results, JSON for forecasts.

- ``--modbus HOURS``: an On-Off thermostat written here with pyModbusTCP from the register map
  in docs/hardware.md alone (read the input block, decide every 60 s of the unit's clock, write
  ``enable`` and ``speed_command``), driving ``hvaclab emulate``'s emulator (x200, held until
  the first ``enable``) for HOURS; its energy against the registry's ``on-off`` in hvaclab's
  own closed loop on the same plant.

Both need ``requests`` (and BOPTEST's tests pandas). With requests 2.32 or later one of
BOPTEST's tests (``test_set_get_scenario``) fails in the client, which refuses to send
``-Infinity`` in a JSON body; ``--infinity`` lets it send it, as earlier requests did. The
service runs in its own process on a free loopback port. Prints one line per failure and a
summary; exits 1 if a test failed.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

API_TEST = """
import json, requests, requests.models, unittest, utilities

if {infinity}:  # as requests before 2.32 did: -Infinity literals in JSON bodies
    _dumps = json.dumps
    requests.models.complexjson.dumps = (
        lambda obj, **kw: _dumps(obj, **{{**kw, "allow_nan": True}}))

class API(unittest.TestCase, utilities.partialTestAPI):
    def setUp(self):
        self.name = "residential_cooling"
        self.url = "{url}"
        self.step_ref = 3600
        self.test_time_period = "peak_cool_day"
        # <u>_activate 0 for test_advance_false_overwrite, as testcase1's API test has it.
        self.input = {{"oveSpeed_activate": 0, "oveSpeed_u": 0.5}}
        self.measurement = "reaTZon_y"
        self.forecast_point = "TDryBul"
        self.testid = requests.post(
            "{{0}}/testcases/{{1}}/select".format(self.url, self.name)).json()["testid"]
        requests.put("{{0}}/step/{{1}}".format(self.url, self.testid),
                     json={{"step": self.step_ref}})

    def tearDown(self):
        requests.put("{{0}}/stop/{{1}}".format(self.url, self.testid))
"""


@contextlib.contextmanager
def service():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    process = subprocess.Popen(
        [sys.executable, "-m", "hvaclab.cli", "serve", "--port", str(port)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    import requests

    try:
        end = time.monotonic() + 120
        while time.monotonic() < end:
            with contextlib.suppress(requests.ConnectionError):
                if requests.get(f"{url}/version", timeout=2).status_code == 200:
                    break
            time.sleep(0.2)
        yield url
    finally:
        process.terminate()
        process.wait(30)


def boptest_api_tests(
    checkout: Path, url: str, passes: int = 2, infinity: bool = False
) -> list[tuple[str, bool]]:
    """Run BOPTEST's partialTestAPI; ``(test, passed)`` of the last pass.

    ``infinity``: let ``requests`` send ``-Infinity`` in JSON, as it did before 2.32
    (``test_set_get_scenario`` asks for results from ``-np.inf``; requests 2.32 and later
    refuse to send that body).
    """
    work = Path(tempfile.mkdtemp(prefix="boptest-api-"))
    testing = work / "testing"
    testing.mkdir()
    (testing / "references" / "residential_cooling").mkdir(parents=True)
    shutil.copy(checkout / "testing" / "utilities.py", testing / "utilities.py")
    (testing / "test_hvaclab_api.py").write_text(
        API_TEST.format(url=url, infinity=infinity), encoding="utf-8"
    )
    sys.path.insert(0, str(testing))
    results: list[tuple[str, bool]] = []
    for k in range(passes):
        sys.modules.pop("test_hvaclab_api", None)
        module = importlib.import_module("test_hvaclab_api")
        suite = unittest.defaultTestLoader.loadTestsFromTestCase(module.API)
        ids = [t.id() for t in suite]
        outcome = unittest.TextTestRunner(stream=io.StringIO(), verbosity=0).run(suite)
        failed = {t.id(): text for t, text in outcome.failures + outcome.errors}
        results = [(i.rsplit(".", 1)[-1], i not in failed) for i in ids]
        print(f"BOPTEST API tests, pass {k + 1} ({'writes' if k == 0 else 'checks'} "
              f"references): {sum(ok for _, ok in results)} of {len(results)} passed")  # fmt: skip
        for name, text in failed.items():
            print(f"  FAILED {name.rsplit('.', 1)[-1]}: {text.strip().splitlines()[-1][:300]}")
    sys.path.remove(str(testing))
    return results


def volttron_client(src: Path, url: str) -> list[tuple[str, bool]]:
    """VOLTTRON's BopTestSimIntegrationLocal through a short test; ``(call, passed)``."""
    sys.path.insert(0, str(src))
    from boptest_integration.boptest_integration import BopTestSimIntegrationLocal

    sim = BopTestSimIntegrationLocal(url=url)
    names = ["reaTZon_y", "reaPEle_y"]
    checks: list[tuple[str, bool]] = []

    def check(call: str, condition) -> None:
        try:
            ok = bool(condition())
        except Exception as exc:  # a client's failure is a result here
            print(f"  {call}: {type(exc).__name__}: {exc}")
            ok = False
        checks.append((call, ok))

    check("get_name", lambda: sim.get_name() == "residential_cooling")
    check("get_inputs", lambda: "oveSpeed_u" in sim.get_inputs())
    check("get_measurements", lambda: "reaTZon_y" in sim.get_measurements())
    check("get_forecast_points", lambda: "TDryBul" in sim.get_forecast_points())
    check("put_initialize (form)", lambda: sim.put_initialize(start_time=15552000.0,
          warmup_period=86400.0)["time"] == 15552000.0)  # fmt: skip
    # Its put_step returns the HTTP response.
    check("put_step (form)", lambda: sim.put_step(step=900.0).status_code == 200)
    check("get_step", lambda: sim.get_step() == 900.0)
    ys = [sim.post_advance(data={"oveSpeed_u": 0.6, "oveSpeed_activate": 1}) for _ in range(8)]
    check("post_advance (form, 8 steps)", lambda: ys[-1]["time"] == 15552000.0 + 8 * 900.0
          and abs(ys[-1]["oveSpeed_u"] - 0.6) < 1e-9)  # fmt: skip
    res = sim.put_results(point_names=names)
    check("put_results (form, two point_names, -inf..inf)",
          lambda: res["status"] == 200 and set(names) <= set(res["payload"]))  # fmt: skip
    check("put_forecast (JSON)", lambda: len(sim.put_forecast(point_names=["TDryBul"],
          horizon=3600, interval=900)["TDryBul"]) == 5)  # fmt: skip
    check("get_kpi", lambda: sim.get_kpi()["ener_tot"] > 0.0)
    check("put_scenario (form)", lambda: sim.put_scenario(time_period="peak_cool_day",
          electricity_price="dynamic")["electricity_price"] == "dynamic")  # fmt: skip
    print(f"VOLTTRON client: {sum(ok for _, ok in checks)} of {len(checks)} calls as expected")
    for call, ok in checks:
        if not ok:
            print(f"  FAILED {call}")
    sys.path.remove(str(src))
    return checks


def modbus_on_off(hours: float, speedup: float = 200.0) -> list[tuple[str, bool]]:
    """The third-party On-Off loop over Modbus against the in-process loop; ``(what, ok)``."""
    from pyModbusTCP.client import ModbusClient

    from hvaclab import design
    from hvaclab.bench.kpis import kpis
    from hvaclab.comfort import default_band
    from hvaclab.hardware.emulator import Emulator, EmulatorThread
    from hvaclab.plant.plant import Plant
    from hvaclab.plant.state import PlantState
    from hvaclab.sim import ClosedLoop

    warm = PlantState(temp_in=29.0, temp_mass=29.0)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    emu = Emulator(Plant(initial=warm), speedup=speedup, hold=True)
    wall = time.perf_counter()
    with EmulatorThread(emu, port=port):
        client = ModbusClient(host="127.0.0.1", port=port, unit_id=1, timeout=2.0)
        on, next_call, late = False, 0, 0
        while True:
            words = client.read_input_registers(0, 12)
            if words is None:
                continue
            clock = (words[0] << 16) | words[1]
            temp = (words[2] - 65536 if words[2] >= 32768 else words[2]) * 0.01
            if clock >= hours * 3600:
                break
            if clock >= next_call:
                late += clock - next_call >= 10  # past the plant step of its instant
                on = temp > 27.0 or (on and temp >= 25.0)  # set-point 26 °C +- 1 K
                client.write_multiple_registers(0, [1, 10000 if on else 0])
                next_call += 60
            time.sleep(0.002)
        client.close()
        energy_modbus = emu.snapshot()["energy_wh"] / 1000.0
    wall = time.perf_counter() - wall
    plant = Plant(initial=warm)
    controller, _ = design.build("on-off", plant, band=default_band())
    loop = ClosedLoop(plant, controller)
    loop.advance(hours * 3600.0)
    energy_own = kpis(loop.result().plant.timeseries, plant.dt, default_band()).energy_elec
    diff = 100.0 * (energy_modbus / energy_own - 1.0)
    print(f"pyModbusTCP On-Off loop, {hours:g} h at x{speedup:g} ({wall:.0f} s): "
          f"{energy_modbus:.4f} kWh over Modbus, {energy_own:.4f} kWh in-process "
          f"({diff:+.3f} %), {late} late instants")  # fmt: skip
    return [("modbus on-off within 0.1 %", abs(diff) <= 0.1)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--boptest", type=Path, help="a copy of ibpsa/project1-boptest")
    parser.add_argument(
        "--infinity",
        action="store_true",
        help="let requests send -Infinity in JSON bodies (as before 2.32)",
    )
    parser.add_argument(
        "--volttron", type=Path, help="volttron-boptest's volttron-lib-boptest-integration/src"
    )
    parser.add_argument("--modbus", type=float, metavar="HOURS",
                        help="a pyModbusTCP On-Off loop on the emulator for HOURS")  # fmt: skip
    args = parser.parse_args()
    if args.boptest is None and args.volttron is None and args.modbus is None:
        parser.error("give --boptest DIR, --volttron DIR or --modbus HOURS")
    results: list[tuple[str, bool]] = []
    if args.modbus is not None:
        results += modbus_on_off(args.modbus)
    if args.boptest is not None or args.volttron is not None:
        with service() as url:
            if args.boptest is not None:
                results += boptest_api_tests(args.boptest, url, infinity=args.infinity)
            if args.volttron is not None:
                results += volttron_client(args.volttron, url)
    failed = [name for name, ok in results if not ok]
    print(f"{len(results) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
