"""
``PUT /results`` of one ``residential_cooling`` test.

Its 30 s grid from the warm-up's start, the samples kept of passed plant windows, and the query.
"""

from __future__ import annotations

import math

import numpy as np

from hvaclab.interfaces.boptest.bodies import check_fields, read_number, read_point_names
from hvaclab.interfaces.boptest.points import INPUTS, MEASUREMENTS, measurement_points
from hvaclab.interfaces.boptest.window import Window

#: Spacing of ``/results`` (BOPTEST samples its results every 30 s). [s]
RESULTS_INTERVAL = 30.0


class Results:
    """
    The results of one test: every :data:`RESULTS_INTERVAL` of the year, and the current time.

    The grid starts at the warm-up's start.

    Parameters
    ----------
    t0 : float
        Start of the test's first window (the warm-up's start). [s]
    dt : float
        Plant step. [s]

    Notes
    -----
    A passed window keeps its samples on the grid (states and powers as float64, the two
    flags as int8), so the whole test's results are served after its plant is released.
    """

    def __init__(self, t0: float, dt: float):
        self.t0, self.dt = t0, dt
        self.grid_first = math.ceil((t0 - 1e-9) / RESULTS_INTERVAL) * RESULTS_INTERVAL
        self.archive: list[tuple[int, dict[str, np.ndarray]]] = []
        """Each passed window's first grid index and samples."""
        self.archived = 0
        """Grid samples kept from passed windows."""

    def span(self, w: Window) -> tuple[int, int]:
        """The grid's samples that fall on window ``w``'s steps before its end.

        The first's index on the grid and their number.
        """
        dt, first = self.dt, self.archived
        # Samples map to the nearest plant step; those before the window's end are its own.
        limit = w.base + w.steps
        beyond = math.ceil((self.t0 + limit * dt - self.grid_first) / RESULTS_INTERVAL) + 2
        g = np.arange(first, max(beyond, first))
        steps = np.rint((self.grid_first + RESULTS_INTERVAL * g - self.t0) / dt)
        return first, int(np.count_nonzero(steps < limit))

    def keep(self, w: Window) -> None:
        """Keep the samples of window ``w``, which the test is leaving."""
        first, count = self.span(w)
        if count:
            g = np.arange(first, first + count)
            times = self.grid_first + RESULTS_INTERVAL * g
            samples = w.samples(times, self.t0, self.dt)
            for name in ("running", "activate"):
                samples[name] = samples[name].astype(np.int8)
            self.archive.append((first, samples))
            self.archived += count

    def query(self, body: dict, clock: float, window: Window) -> tuple[str, dict]:
        """
        Results ``{"point_names": [...], "start_time": s, "final_time": s}`` within the bounds.

        The default bounds are from the grid's start to now.

        Parameters
        ----------
        body : dict
            The request.
        clock : float
            The test's time now. [s]
        window : Window
            The current window.

        Returns
        -------
        message, payload
            ``{"time": [...], name: [...]}``; each value what a measurement at that time reads
            (an advance's payload): states at the time, powers averaged over the plant step
            that ends there; ``oveSpeed_u`` the command the unit got (BOPTEST: "the values used
            for simulation"), and ``oveSpeed_activate`` the flag of that step.
        """
        check_fields(body, ("point_names", "point_name", "start_time", "final_time"), "results")
        names = read_point_names(body, (*MEASUREMENTS, *INPUTS), "inputs and measurements")
        start = read_number(body.get("start_time", 0.0), "start_time", finite=False)
        final = read_number(body.get("final_time", clock), "final_time", finite=False)
        first, step = self.grid_first, RESULTS_INTERVAL
        # The grid first + step * g below clock (+1e-9), within [start, final] (+-1e-9).
        size = max(0, math.ceil((clock + 1e-9 - first) / step))
        if start <= first:
            lo = 0
        elif start > clock + step:  # infinity too
            lo = size
        else:
            lo = min(math.ceil((start - 1e-9 - first) / step), size)
        if final >= clock:
            hi = size
        elif final < first - step:  # -infinity too
            hi = 0
        else:
            hi = min(math.floor((final + 1e-9 - first) / step) + 1, size)
        on_grid = size > 0 and abs(first + step * (size - 1) - clock) <= 1e-9
        with_clock = not on_grid and start - 1e-9 <= clock <= final + 1e-9
        pieces: list[dict[str, np.ndarray]] = []
        archived = min(hi, self.archived)
        for g0, samples in self.archive:  # passed windows
            a, b = max(lo, g0), min(archived, g0 + len(samples["temp_in"]))
            if a < b:
                pieces.append({n: v[a - g0 : b - g0] for n, v in samples.items()})
        live = first + step * np.arange(max(lo, self.archived), max(hi, self.archived))
        if with_clock:
            live = np.append(live, clock)
        if live.size or not pieces:
            pieces.append(window.samples(live, self.t0, self.dt))
        times = first + step * np.arange(lo, max(lo, hi))
        if with_clock:
            times = np.append(times, clock)
        value = {n: np.concatenate([p[n] for p in pieces]).astype(float) for n in pieces[0]}
        columns = measurement_points(value)
        payload = {"time": times.tolist()}
        for name in names:
            payload[name] = columns[name].tolist()
        return f"Queried results data successfully for point names {names}.", payload
