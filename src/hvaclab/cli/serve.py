"""``hvaclab serve``: the plant as a BOPTEST-compatible HTTP service."""

from __future__ import annotations

import logging
import time
from typing import Annotated

import typer


def serve(
    host: Annotated[str, typer.Option(help="Address to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="TCP port (BOPTEST v0.x used 5000).")] = 5000,
    weather: Annotated[
        str | None,
        typer.Option(help="A year of weather (EPW or CSV); default: synthetic Tirana 2023."),
    ] = None,
):
    """The plant as a BOPTEST-compatible HTTP service (test case residential_cooling).

    Prints its URL and "ready" once it accepts requests; Ctrl-C stops it (exit status 130).
    """
    from hvaclab.interfaces.boptest.app import create_app
    from hvaclab.interfaces.boptest.serve import check_address, serve_in_thread

    check_address(host, port)  # port 0 and bad addresses are errors here, as before
    level = "info" if logging.getLogger().isEnabledFor(logging.INFO) else "warning"
    app = create_app(weather=weather)
    with serve_in_thread(app, host=host, port=port, log_level=level) as url:
        print(f"hvaclab serve: BOPTEST-compatible service at {url} (test case "
              "residential_cooling)", flush=True)  # fmt: skip
        print("ready (Ctrl-C stops)", flush=True)
        while True:
            time.sleep(3600.0)
