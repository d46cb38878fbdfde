"""
A client adapter: any hvaclab controller drives a BOPTEST server.

The server is hvaclab's own (``hvaclab serve``) or BOPTEST itself.

:func:`run` selects a test (BOPTEST v0.7+ service paths, ``POST /testcases/{name}/select``),
or falls back to the single-test paths of a v0.4-v0.6 server (port 5000, no testid) when the
server has no ``/testcases``; initialises it, sets the control step, then loops::

    forecast = PUT /forecast      (outdoor temperature and irradiance, K -> °C)
    command  = controller.step(observation, forecast)
    y        = POST /advance      {"oveSpeed_u": command, "oveSpeed_activate": 1}

until the scenario ends (an empty payload), and returns the KPIs of ``GET /kpi`` with the time
series the controller saw. Units are converted at this boundary: BOPTEST's temperatures are in
K, hvaclab's in °C. Point names default to the ``residential_cooling`` test case; pass a
:class:`PointMap` for another test case.

Only the standard library is used (``http.client`` with a kept-alive connection).
"""

from __future__ import annotations

import http.client
import json
import math
import select
import time
import urllib.parse
from dataclasses import dataclass

import numpy as np
import pandas as pd

from hvaclab.errors import ConfigError, HvaclabError
from hvaclab.observation import Observation
from hvaclab.ranges import is_number
from hvaclab.sim import Forecast
from hvaclab.units import KELVIN


class BoptestError(HvaclabError, ConnectionError):
    """A BOPTEST server cannot be reached, answered with an error, or sent malformed data."""


@dataclass(frozen=True)
class PointMap:
    """Names of the BOPTEST points the adapter reads and writes (``None``: not available)."""

    temp_in: str = "reaTZon_y"
    """Zone air temperature measurement. [K]"""
    temp_out: str = "weaSta_reaWeaTDryBul_y"
    """Outdoor temperature measurement (BOPTEST's weather-station name). [K]"""
    power_elec: str | None = "reaPEle_y"
    """Electrical power measurement (0 if None). [W]"""
    hum_ratio_in: str | None = "reaXZon_y"
    """Zone humidity ratio measurement (0.010 if None). [kg/kg]"""
    speed: str | None = "reaSpe_y"
    """Actual compressor speed in command units (the last command if None). [-]"""
    running: str | None = "reaOn_y"
    """Compressor running flag (last command > 0 if None). [-]"""
    command: str | None = "reaCom_y"
    """Command applied (the last command sent if None). [-]"""
    input: str = "oveSpeed"
    """Overwrite block of the command: ``<input>_u`` and ``<input>_activate``."""
    forecast_temp_out: str = "TDryBul"
    """Forecast point of the outdoor temperature. [K]"""
    forecast_ghi: str | None = "HGloHor"
    """Forecast point of the global horizontal irradiance (zeros if None). [W/m2]"""


@dataclass(frozen=True)
class BoptestRun:
    """One run of a controller against a BOPTEST server."""

    kpis: dict
    """``GET /kpi`` at the end (BOPTEST names and units: ``tdis_tot`` [K h], ``ener_tot``
    [kWh/m2], ...)."""
    timeseries: pd.DataFrame
    """One row per control step: what the controller saw and sent. Columns ``temp_in`` [°C],
    ``temp_out`` [°C], ``power_elec`` [W], ``command`` [-], ``solve_time_us`` [us]; index =
    server time at the step start [s]."""
    controller: str
    """Controller id."""
    testcase: str
    """Test case name."""
    testid: str | None
    """The test's id (None on a single-test server)."""
    url: str
    """Server address."""
    step: float
    """Control step. [s]"""

    def to_pandas(self) -> pd.DataFrame:
        """The time series (a copy): a row per control step."""
        return self.timeseries.copy()

    def plot(self, ax=None):
        """Indoor and outdoor temperature and the command over the test; returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, sharex=True, figsize=(10, 5))
        ts = self.timeseries
        hours = ts.index.to_numpy() / 3600.0
        ax[0].plot(hours, ts["temp_in"], label="indoor")
        ax[0].plot(hours, ts["temp_out"], label="outdoor")
        ax[0].set_ylabel("temperature [°C]")
        ax[0].legend()
        ax[1].step(hours, ts["command"], where="post")
        ax[1].set_ylabel("command [-]")
        ax[1].set_xlabel("time [h]")
        return ax


class _Http:
    """JSON over one kept-alive HTTP connection, with BOPTEST's envelope unwrapped."""

    def __init__(self, url: str, timeout: float):
        parts = urllib.parse.urlsplit(url)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ConfigError(f"url {url!r} must be an http:// or https:// address")
        self.url = url.rstrip("/")
        self._https = parts.scheme == "https"
        self._host = parts.hostname
        self._port = parts.port
        self._base = parts.path.rstrip("/")
        self._timeout = timeout
        self._conn: http.client.HTTPConnection | None = None

    def close(self) -> None:
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def _connection(self) -> http.client.HTTPConnection:
        conn = self._conn
        if conn is not None and conn.sock is not None:
            # A kept-alive connection the server has closed reads as ready (EOF): reconnect
            # before sending, so a POST is never sent twice.
            readable, _, _ = select.select([conn.sock], [], [], 0.0)
            if readable:
                self.close()
        if self._conn is None:
            cls = http.client.HTTPSConnection if self._https else http.client.HTTPConnection
            self._conn = cls(self._host, self._port, timeout=self._timeout)
        return self._conn

    def raw(self, method: str, path: str, body: dict | None = None) -> tuple[int, object]:
        """Send; returns the HTTP status and the decoded JSON (None if the body is empty)."""
        data = None if body is None else json.dumps(body, allow_nan=False).encode()
        headers = {"Accept": "application/json"}
        if data is not None:
            headers["Content-Type"] = "application/json"
        attempts = 1 if method == "POST" else 2  # never resend a POST (it may have run)
        for attempt in range(attempts):
            try:
                conn = self._connection()
                conn.request(method, self._base + path, body=data, headers=headers)
                response = conn.getresponse()
                content = response.read()
                break
            except (OSError, http.client.HTTPException) as exc:
                self.close()
                if attempt == attempts - 1:
                    raise BoptestError(
                        f"{method} {self.url}{path}: cannot reach the server ({exc})"
                    ) from None
        try:
            decoded = json.loads(content) if content.strip() else None
        except ValueError:
            decoded = content.decode("utf-8", "replace")[:200]
        return response.status, decoded

    def call(self, method: str, path: str, body: dict | None = None):
        """Send; returns the payload, or raises :class:`BoptestError` for any failure."""
        status, decoded = self.raw(method, path, body)
        message = ""
        payload = decoded
        if isinstance(decoded, dict) and {"status", "payload"} <= set(decoded):
            message = str(decoded.get("message", ""))
            payload = decoded["payload"]
        if status != 200:
            shown = message or (decoded if isinstance(decoded, str) else json.dumps(decoded))
            raise BoptestError(f"{method} {self.url}{path}: HTTP {status}: {shown}")
        return payload


def _value(y: dict, name: str | None, default: float) -> float:
    if name is None or name not in y:
        return default
    value = y[name]
    if not is_number(value):
        raise BoptestError(f"measurement {name} = {value!r} is not a finite number")
    return float(value)


def _observation(y: dict, points: PointMap, last_command: float) -> Observation:
    """The hvaclab observation from BOPTEST measurements (K -> °C)."""
    for name in (points.temp_in, points.temp_out):
        if name not in y:
            raise BoptestError(
                f"the server's measurements have no {name!r}; pass a PointMap with the test "
                f"case's names (it sent {', '.join(sorted(y))})"
            )
    speed = _value(y, points.speed, last_command)
    return Observation(
        time=_value(y, "time", 0.0),
        temp_in=_value(y, points.temp_in, 0.0) - KELVIN,
        hum_ratio_in=_value(y, points.hum_ratio_in, 0.010),
        temp_out=_value(y, points.temp_out, 0.0) - KELVIN,
        power_elec=_value(y, points.power_elec, 0.0),
        speed=speed,
        running=bool(_value(y, points.running, 1.0 if last_command > 0.0 else 0.0) > 0.5),
        command=_value(y, points.command, last_command),
    )


def _forecast(payload, points: PointMap, time_now: float, step: float, horizon: int):
    """The hvaclab Forecast from a ``PUT /forecast`` payload (K -> °C), ``horizon + 1`` points."""
    if not isinstance(payload, dict) or points.forecast_temp_out not in payload:
        raise BoptestError(f"the forecast has no {points.forecast_temp_out!r} series")

    def series(name, offset):
        values = np.asarray(payload[name], dtype=float) - offset
        if values.size == 0 or not np.all(np.isfinite(values)):
            raise BoptestError(f"forecast {name} is empty or not finite")
        if values.size < horizon + 1:  # the data end: hold the last value
            values = np.concatenate([values, np.full(horizon + 1 - values.size, values[-1])])
        return values[: horizon + 1]

    temp = series(points.forecast_temp_out, KELVIN)
    if points.forecast_ghi is not None and points.forecast_ghi in payload:
        ghi = series(points.forecast_ghi, 0.0)
    else:
        ghi = np.zeros(horizon + 1)
    return Forecast(time=time_now, step=step, temp_out=temp, ghi=ghi)


def run(
    controller,
    url: str = "http://127.0.0.1:5000",
    testcase: str = "residential_cooling",
    *,
    step: float | None = None,
    horizon: int | None = None,
    start_time: float = 0.0,
    warmup_period: float = 0.0,
    scenario: dict | None = None,
    final_time: float | None = None,
    points: PointMap | None = None,
    max_steps: int | None = None,
    seed: int | None = 0,
    timeout: float = 60.0,
    stop: bool = True,
) -> BoptestRun:
    """
    Run an hvaclab controller against a BOPTEST server until the scenario ends.

    Parameters
    ----------
    controller : Controller
        Any hvaclab controller (``hvaclab.control.make(id)``).
    url : str, default "http://127.0.0.1:5000"
        The server (``hvaclab serve``, a BOPTEST v0.7+ service, or a v0.4+ single test).
    testcase : str, default "residential_cooling"
        Test case to select (on a single-test server: checked against ``GET /name``).
    step : float, optional
        Control step; default the controller's ``sample_time``. [s]
    horizon : int, optional
        Forecast steps handed to the controller; default its ``horizon``.
    start_time, warmup_period : float, default 0
        ``PUT /initialize`` arguments. [s]
    scenario : dict, optional
        ``PUT /scenario`` body, sent first (e.g. ``{"time_period": "typical_cool_day",
        "electricity_price": "dynamic"}``); with a ``time_period`` the server initialises the
        test itself and ``start_time``, ``warmup_period`` and ``final_time`` are not used.
    final_time : float, optional
        End of the test, sent with ``PUT /initialize`` (BOPTEST's service accepts it). [s]
    points : PointMap, optional
        Point names (default: ``residential_cooling``'s).
    max_steps : int, optional
        Stop after this many control steps even if the scenario goes on.
    seed : int, optional
        Passed to ``controller.reset``.
    timeout : float, default 60
        Per-request timeout. [s]
    stop : bool, default True
        ``PUT /stop/{testid}`` at the end (service servers).

    Returns
    -------
    BoptestRun

    Raises
    ------
    ConfigError
        For a bad argument or a server that runs another test case.
    BoptestError
        If the server cannot be reached or answers with an error (the message is BOPTEST's).
    """
    points = points if points is not None else PointMap()
    if not isinstance(testcase, str) or not testcase or "/" in testcase:
        raise ConfigError(f"testcase {testcase!r} must be a test case name")
    step = float(controller.sample_time if step is None else step)
    if not (math.isfinite(step) and step > 0.0):
        raise ConfigError(f"step = {step!r} s must be a positive number")
    horizon = int(controller.horizon if horizon is None else horizon)
    if horizon < 1:
        raise ConfigError(f"horizon = {horizon!r} must be a positive number of steps")
    if max_steps is not None and (not isinstance(max_steps, int) or max_steps < 1):
        raise ConfigError(f"max_steps = {max_steps!r} must be a positive integer")
    if not (isinstance(timeout, int | float) and timeout > 0.0):
        raise ConfigError(f"timeout = {timeout!r} s must be positive")
    client = _Http(url, float(timeout))
    testid = None
    try:
        status, selected = client.raw("POST", f"/testcases/{testcase}/select")
        if status == 200 and isinstance(selected, dict) and "testid" in selected:
            testid = str(selected["testid"])
            suffix = f"/{testid}"
        elif status in (404, 405) and not isinstance(client.raw("GET", "/testcases")[1], list):
            # No service paths: a single-test server (a service's select 404s a bad name).
            suffix = ""
            name = client.call("GET", "/name")
            name = name.get("name") if isinstance(name, dict) else name
            if name != testcase:
                raise ConfigError(f"the server at {url} runs test case {name!r}, not {testcase!r}")
        else:
            message = selected.get("message") if isinstance(selected, dict) else selected
            raise BoptestError(f"POST {url}/testcases/{testcase}/select: HTTP {status}: {message}")
        y = None
        if scenario is not None:
            if not isinstance(scenario, dict):
                raise ConfigError(f"scenario = {scenario!r} must be a dict")
            applied = client.call("PUT", f"/scenario{suffix}", scenario)
            if isinstance(applied, dict) and isinstance(applied.get("time_period"), dict):
                y = applied["time_period"]  # the period's initial state
        if y is None:
            init = {"start_time": start_time, "warmup_period": warmup_period}
            if final_time is not None:
                init["final_time"] = final_time
            y = client.call("PUT", f"/initialize{suffix}", init)
        client.call("PUT", f"/step{suffix}", {"step": step})
        forecast_names = [points.forecast_temp_out]
        if points.forecast_ghi is not None:
            forecast_names.append(points.forecast_ghi)
        forecast_body = {
            "point_names": forecast_names,
            "horizon": horizon * step,
            "interval": step,
        }
        controller.reset(seed=seed)
        rows: list[dict] = []
        times: list[float] = []
        command = 0.0
        clock = time.perf_counter
        while isinstance(y, dict) and y and (max_steps is None or len(rows) < max_steps):
            obs = _observation(y, points, command)
            fc = _forecast(
                client.call("PUT", f"/forecast{suffix}", forecast_body),
                points,
                obs["time"],
                step,
                horizon,
            )
            start = clock()
            command = float(controller.step(obs, fc))
            elapsed = clock() - start
            rows.append(
                {
                    "temp_in": obs["temp_in"],
                    "temp_out": obs["temp_out"],
                    "power_elec": obs["power_elec"],
                    "command": command,
                    "solve_time_us": 1e6 * elapsed,
                }
            )
            times.append(obs["time"])
            u = {f"{points.input}_u": command, f"{points.input}_activate": 1}
            y = client.call("POST", f"/advance{suffix}", u)
        kpis = client.call("GET", f"/kpi{suffix}")
        if not isinstance(kpis, dict):
            raise BoptestError(f"GET {url}/kpi{suffix}: expected a dict of KPIs, got {kpis!r}")
    finally:
        if stop and testid is not None:
            try:
                client.call("PUT", f"/stop/{testid}")
            except BoptestError:
                pass  # the run's own error (if any) matters more than a failed clean-up
        client.close()
    frame = pd.DataFrame(rows, index=pd.Index(times, name="time", dtype=float))
    return BoptestRun(
        kpis=kpis,
        timeseries=frame,
        controller=str(getattr(controller, "id", type(controller).__name__)),
        testcase=testcase,
        testid=testid,
        url=url,
        step=step,
    )
