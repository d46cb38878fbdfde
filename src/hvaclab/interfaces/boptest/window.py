"""
One plant window of a ``residential_cooling`` test, and what a measurement reads on it.

A test is chained from consecutive plants (:data:`~.data.WINDOW`, 14 days).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from hvaclab.plant.plant import Plant
from hvaclab.sim import ClosedLoop


@dataclass
class Window:
    """One plant of a test: steps ``base`` to ``base + steps`` of the test's 10 s clock."""

    index: int
    base: int
    """First step, counted from the test's first (the warm-up's start)."""
    steps: int
    """Plant steps it serves."""
    plant: Plant
    loop: ClosedLoop
    initial: dict
    """The observation at its start."""
    active_before: float
    """``oveSpeed_activate`` over the step before its start."""
    active: list[tuple[int, int]] = dataclasses.field(default_factory=list)
    """Its steps ``[k0, k1)`` under an activated override."""
    cache: tuple[int, object] | None = None

    def timeseries(self):
        """The plant's time series so far (cached until it advances), or None."""
        k = self.plant.k
        if k == 0:
            return None
        if self.cache is None or self.cache[0] != k:
            self.cache = (k, self.plant.result().timeseries)
        return self.cache[1]

    def samples(self, times: np.ndarray, t0: float, dt: float) -> dict[str, np.ndarray]:
        """
        What a measurement reads at ``times`` on this window (its steps, or now).

        States at the time, powers, speed, command and running over the plant step that ends there,
        the activation flag of that step.

        Parameters
        ----------
        times : numpy.ndarray
            Times of the year, on this window's steps or now. [s]
        t0 : float
            Start of the test's first window (the warm-up's start). [s]
        dt : float
            Plant step. [s]

        Returns
        -------
        dict
            hvaclab's quantities (:func:`~.points.measurement_points`' keys), arrays.
        """
        k_now = self.plant.k
        k = np.minimum(np.rint((times - t0) / dt).astype(int) - self.base, k_now)
        ts = self.timeseries()
        o, init = self.loop.observation, self.initial

        def state(column):  # at the step start k (k_now: the current state)
            if ts is None:
                return np.full(k.size, float(init[column]))
            values = np.empty(k.size)
            inner = k < k_now
            values[inner] = ts[column].to_numpy()[k[inner]]
            values[~inner] = o[column]
            return values

        def ending(column, initial):  # over the step ending at k (k = 0: the initial value)
            values = np.full(k.size, float(initial))
            if ts is not None:
                col = ts[column].to_numpy(dtype=float)
                after = k > 0
                values[after] = col[k[after] - 1]
            return values

        flags = np.zeros(max(k_now, 1))
        for k0, k1 in self.active:
            flags[k0:k1] = 1.0
        return {
            "temp_in": state("temp_in"),
            "hum_ratio_in": state("hum_ratio_in"),
            "temp_out": state("temp_out"),
            "power_elec": ending("power_elec", init["power_elec"]),
            "speed": ending("speed", init["speed"]),
            "command": ending("command", init["command"]),
            "running": ending("running", 1.0 if init["running"] else 0.0),
            "activate": np.where(k > 0, flags[np.maximum(k - 1, 0)], self.active_before),
        }
