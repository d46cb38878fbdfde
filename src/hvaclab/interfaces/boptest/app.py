"""
The FastAPI application of the ``residential_cooling`` service.

A thin layer over :class:`~.case.ResidentialCoolingCase` and :class:`~.registry.TestRegistry`.

It serves BOPTEST's v0.x single-test paths (``/advance``, ...), its service paths
(``POST /testcases/residential_cooling/select`` then ``/advance/{testid}``, ...), and BOPTEST's
JSON envelope ``{"status": int, "message": str, "payload": ...}`` with the HTTP code equal to
``status``. FastAPI is optional (``pip install hvaclab[serve]``): :func:`create_app` imports
it, this module does not.
"""

from __future__ import annotations

import json
import time

from hvaclab import __version__
from hvaclab.errors import ConfigError, HvaclabError
from hvaclab.interfaces.boptest.bodies import check_fields, parse_body
from hvaclab.interfaces.boptest.data import TestCaseData, default_data
from hvaclab.interfaces.boptest.points import (
    FORECAST_POINTS,
    INPUTS,
    MEASUREMENTS,
    TESTCASE_NAME,
)
from hvaclab.interfaces.boptest.registry import (
    IDLE_TIMEOUT,
    MAX_TESTS,
    CapacityError,
    NotFoundError,
    TestRegistry,
    UnknownTestError,
)
from hvaclab.interfaces.boptest.submit import NotEndedError, submit
from hvaclab.weather import Weather

#: BOPTEST API version this service follows (``GET /version``).
API_VERSION = "0.8.0"


def require_extra(module: str):
    """The optional module ``module`` of the ``[serve]`` extra, imported.

    A ConfigError if it is not installed.
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ConfigError(
            f"the BOPTEST service needs {module}, which is not installed; "
            "install hvaclab[serve] (pip install 'hvaclab[serve]')"
        ) from None


def create_app(
    *,
    max_tests: int = MAX_TESTS,
    idle_timeout: float = IDLE_TIMEOUT,
    weather: Weather | str | None = None,
    data: TestCaseData | None = None,
):
    """
    The FastAPI application of the ``residential_cooling`` service.

    Parameters
    ----------
    weather : Weather or str, optional
        The year of weather (an EPW or CSV path, a bundled name, or a Weather); default the
        synthetic Tirana year.
    data : TestCaseData, optional
        The test case's data, instead of ``weather``.
    max_tests : int, default 64
        Cap on concurrent tests selected on the service paths.
    idle_timeout : float, default 3600
        Idle time after which a test expires. [s]

    Returns
    -------
    fastapi.FastAPI
        With the registry as ``app.state.registry``.

    Raises
    ------
    ConfigError
        If FastAPI is not installed, or for a bad setting.

    Notes
    -----
    Handlers are ``async`` and do their (short, CPU-bound) work on the event loop: requests
    are served one at a time, so no two touch a test at once and an advance pays no thread
    hand-off. Long calls (``/initialize`` with a long warm-up, an advance that opens a new
    14-day window, ``/results`` over weeks) take tens of milliseconds to seconds and hold other
    clients for that time.
    """
    fastapi = require_extra("fastapi")
    if data is None:
        data = default_data() if weather is None else TestCaseData(weather)
    registry = TestRegistry(max_tests=max_tests, idle_timeout=idle_timeout, data=data)
    from fastapi.exceptions import RequestValidationError
    from starlette.exceptions import HTTPException
    from starlette.requests import Request
    from starlette.responses import Response

    app = fastapi.FastAPI(
        title="hvaclab BOPTEST-compatible service",
        version=__version__,
        description=f"Test case {TESTCASE_NAME}: hvaclab's residential air conditioner.",
    )
    app.state.registry = registry
    last_purge = [time.monotonic()]

    def envelope(status: int, message: str, payload, **extra) -> Response:
        body = json.dumps(
            {"status": status, "message": message, "payload": payload, **extra},
            allow_nan=False,
        )
        return Response(body, status_code=status, media_type="application/json")

    def error(exc: Exception) -> Response:
        if isinstance(exc, CapacityError):
            return envelope(429, str(exc), None)
        if isinstance(exc, NotFoundError):
            return envelope(404, str(exc), None)
        if isinstance(exc, UnknownTestError):
            # BOPTEST's web server answers a bad testid with express-validator's
            # {"errors": [...]}; both that list and the envelope are given.
            errors = [{"msg": f"Invalid testid: {exc.testid}", "param": "testid",
                       "value": exc.testid, "location": "params"}]  # fmt: skip
            return envelope(400, str(exc), None, errors=errors)
        if isinstance(
            exc, NotEndedError
        ):  # BOPTEST's own status for it (interfaces.boptest.submit)
            return envelope(500, str(exc), None)
        if isinstance(exc, HvaclabError):  # every intended error is the client's input
            return envelope(400, str(exc), None)
        # Never a traceback: the exception's class and message only.
        return envelope(500, f"internal error: {type(exc).__name__}: {exc}", None)

    @app.exception_handler(HTTPException)
    async def _http_error(request, exc):  # unknown path, wrong method: still the envelope
        return envelope(
            exc.status_code, f"{request.method} {request.url.path}: {exc.detail}", None
        )

    @app.exception_handler(RequestValidationError)
    async def _validation_error(request, exc):
        return envelope(400, f"{request.method} {request.url.path}: bad request ({exc})", None)

    def route(method: str, op: str, handler, *, needs_body: bool = False) -> None:
        """Register ``/op`` (v0.x single test) and ``/op/{testid}`` (service)."""

        async def call(request: Request, testid: str | None):
            try:
                now = time.monotonic()
                if now - last_purge[0] > 1.0:
                    registry.purge()
                    last_purge[0] = now
                body = {}
                if needs_body:
                    raw = await request.body()
                    body = parse_body(
                        raw, request.headers.get("content-type", ""), request.url.query
                    )
                case = registry.get(testid)
                message, payload = handler(case, body)
            except Exception as exc:
                return error(exc)
            return envelope(200, message, payload)

        async def single(request: Request):
            return await call(request, None)

        async def service(request: Request, testid: str):
            return await call(request, testid)

        # This module defers annotations; FastAPI needs the class itself to inject the request.
        single.__annotations__["request"] = Request
        service.__annotations__["request"] = Request

        app.add_api_route(f"/{op}", single, methods=[method], name=f"{op}_{method}")
        app.add_api_route(
            f"/{op}/{{testid}}", service, methods=[method], name=f"{op}_{method}_testid"
        )

    route("GET", "name", lambda c, b: ("Queried the name successfully.", {"name": TESTCASE_NAME}))
    route("GET", "inputs", lambda c, b: ("Queried the inputs successfully.", INPUTS))
    route(
        "GET",
        "measurements",
        lambda c, b: ("Queried the measurements successfully.", MEASUREMENTS),
    )
    route(
        "GET",
        "forecast_points",
        lambda c, b: ("Queried the forecast points successfully.", FORECAST_POINTS),
    )
    route("GET", "step", lambda c, b: c.get_step())
    route("PUT", "step", lambda c, b: c.set_step(b), needs_body=True)
    route("GET", "scenario", lambda c, b: c.get_scenario())
    route("PUT", "scenario", lambda c, b: c.set_scenario(b), needs_body=True)
    route("GET", "kpi", lambda c, b: c.get_kpis())
    route("POST", "advance", lambda c, b: c.advance(b), needs_body=True)
    route("PUT", "forecast", lambda c, b: c.get_forecast(b), needs_body=True)
    route("PUT", "results", lambda c, b: c.get_results(b), needs_body=True)
    route("POST", "submit", lambda c, b: submit(c, b, API_VERSION), needs_body=True)

    def initialize(case, body):
        check_fields(body, ("start_time", "warmup_period", "final_time"), "initialize")
        final = body.get("final_time") or None  # BOPTEST's service: falsy means no end
        return case.initialize(body.get("start_time", 0.0), body.get("warmup_period", 0.0), final)

    route("PUT", "initialize", initialize, needs_body=True)

    @app.get("/version")
    async def version():
        return envelope(
            200,
            "Queried the version successfully.",
            {"version": API_VERSION, "hvaclab": __version__},
        )

    @app.get("/testcases")
    async def testcases():
        # BOPTEST's service answers this and select without the envelope.
        return Response(json.dumps([{"testcaseid": TESTCASE_NAME}]), media_type="application/json")

    @app.post("/testcases/{name}/select")
    async def select(name: str):
        try:
            testid = registry.select(name)
        except Exception as exc:
            return error(exc)
        return Response(json.dumps({"testid": testid}), media_type="application/json")

    @app.get("/status/{testid}")
    async def status(testid: str):
        # BOPTEST answers a bare JSON string ("Running" once a test has started).
        try:
            registry.get(testid)
        except Exception as exc:
            return error(exc)
        return Response(json.dumps("Running"), media_type="application/json")

    @app.put("/stop/{testid}")
    async def stop(testid: str):
        try:
            registry.stop(testid)
        except Exception as exc:
            return error(exc)
        return envelope(200, f"Stopped test {testid}.", None)

    return app
