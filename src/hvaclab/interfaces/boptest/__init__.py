"""
BOPTEST: the plant as a BOPTEST-compatible HTTP service, and a client for BOPTEST servers.

The service serves the test case ``residential_cooling`` (``hvaclab serve``); the client drives any
hvaclab controller against a BOPTEST server.

The service, bottom to top:

- :mod:`~hvaclab.interfaces.boptest.points`: the point vocabulary (inputs, measurements,
  forecast points) and hvaclab's quantities as BOPTEST points (°C -> K);
- :mod:`~hvaclab.interfaces.boptest.bodies`: request bodies, parsed and validated with
  BOPTEST's message wording;
- :mod:`~hvaclab.interfaces.boptest.scenario`: the scenarios: the one tariff and emission
  table, the time periods, ``PUT /scenario``'s validation (the forecast errors of the
  uncertainty scenarios are BOPTEST's emulator in :mod:`hvaclab.sim.forecast`);
- :mod:`~hvaclab.interfaces.boptest.data`: :class:`~.data.TestCaseData`, the read-only part
  of the test case shared by every test (a year of weather, its periods and prices, plants);
- :mod:`~hvaclab.interfaces.boptest.window`, :mod:`~hvaclab.interfaces.boptest.results`,
  :mod:`~hvaclab.interfaces.boptest.kpis`: a test's plant windows, its ``/results`` and its
  ``/kpi`` (:mod:`hvaclab.bench.kpis`' definitions summed over the windows);
- :mod:`~hvaclab.interfaces.boptest.case`: :class:`~.case.ResidentialCoolingCase`, one test
  in pure Python with BOPTEST's method names and ``(message, payload)`` returns;
- :mod:`~hvaclab.interfaces.boptest.registry`: the tests of a service;
- :mod:`~hvaclab.interfaces.boptest.app`: :func:`~.app.create_app`, the FastAPI layer;
- :mod:`~hvaclab.interfaces.boptest.serve`: :func:`~.serve.serve` and
  :func:`~.serve.serve_in_thread` (the socket and uvicorn).

The client: :mod:`~hvaclab.interfaces.boptest.client` (:func:`~.client.run`, standard library
only).

FastAPI and uvicorn are optional (``pip install hvaclab[serve]``): :func:`~.app.create_app` and
the servers import them when called; importing any module of this package does not.
"""
