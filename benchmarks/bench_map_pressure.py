"""
The performance map across site pressures: its solve time, and why it is solved per site.

Prints, for each map (cooling, heating clean and frosted), the CPU and wall time of one solve
at a new pressure; then, at sea level, Denver (1609 m) and a site's weather file's mean pressure
(default chicago.epw of the shared weather, 24 h from 15 July, as ``bench_first_hour.py`` runs
it), how far a cooling map interpolated linearly between maps solved 10 kPa apart (60-110 kPa)
lies from the cycle solved at that pressure, beside how far the map's own interpolation in its
four axes lies from it at sea level: sensible and latent capacity and compressor power at random
points of the grid's range, in percent of the unit's full-speed rating (8 kW sensible, 3 kW
latent, 2.5 kW compressor), the 99th percentile and the largest.

Run: ``python benchmarks/bench_map_pressure.py [--weather EPW] [--points N]``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from hvaclab.plant import performance_map as pm
from hvaclab.plant.heat_pump import HeatPumpParams, solve_cycle
from hvaclab.plant.refrigerant import cycle_properties
from hvaclab.psychro import P_STANDARD, hum_ratio_sat, pressure_at_altitude
from hvaclab.weather import load_weather

QUANTITIES = ("power_sens", "power_lat", "power_comp")
SCALE = np.array([8000.0, 3000.0, 2500.0])  # the default unit's full-speed rating [W]


def _shared_site() -> Path | None:
    shared = os.environ.get("HVACLAB_SHARED_WEATHER")
    root = Path(__file__).resolve().parents[1]
    path = (
        Path(shared) if shared else root.parent / "shared" / "data" / "weather"
    ) / "chicago.epw"
    return path if path.exists() else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[1])
    parser.add_argument("--weather", type=Path, default=_shared_site())
    parser.add_argument("--points", type=int, default=3000)
    args = parser.parse_args()
    cycle = HeatPumpParams().cycle
    cycle_properties(cycle.refrigerant, cycle.superheat, cycle.subcooling)
    print(f"load average {os.getloadavg()[0]:.2f}")
    for mode in pm.MODES:
        wall, cpu = time.perf_counter(), time.process_time()
        pm._solve_speeds(cycle, 90000.0, mode, np.arange(pm._SPEED_POINTS))
        one = (time.perf_counter() - wall, time.process_time() - cpu)
        wall = time.perf_counter()
        pm._solve_grid(cycle, 90000.0, mode)
        print(f"{mode:13s} map: {one[1]:.2f} s CPU, {one[0]:.2f} s in one process, "
              f"{time.perf_counter() - wall:.2f} s by the workers")  # fmt: skip
    rng = np.random.default_rng(0)
    n = args.points
    speed, temp_in = rng.uniform(30.0, 120.0, n), rng.uniform(10.0, 40.0, n)
    temp_out, hum = rng.uniform(-5.0, 50.0, n), rng.uniform(0.002, 0.024, n)
    hum = np.minimum(hum, 0.97 * hum_ratio_sat(temp_in, 110e3))  # below saturation at all nodes

    def solved(pressure: float) -> np.ndarray:
        out = solve_cycle(cycle, speed, temp_in, hum, temp_out, pressure)
        return np.stack([out[q] for q in QUANTITIES])

    def spread(estimate: np.ndarray, exact: np.ndarray) -> str:
        error = 100.0 * np.abs(estimate - exact) / SCALE[:, None]
        p99, top = np.percentile(error, 99, axis=1), error.max(axis=1)
        return "  ".join(
            f"{q[6:]} {a:.2f}/{b:.2f} %" for q, a, b in zip(QUANTITIES, p99, top, strict=True)
        )

    sea = solved(P_STANDARD)
    own = pm.performance_map(cycle, P_STANDARD).interpolate(speed, temp_in, temp_out, hum)
    print(f"the map's own interpolation at sea level (p99/max): "
          f"{spread(np.stack([own[q] for q in QUANTITIES]), sea)}")  # fmt: skip
    sites = {"sea level": P_STANDARD, "Denver 1609 m": float(pressure_at_altitude(1609.0))}
    if args.weather is not None:
        wx = load_weather(str(args.weather)).select("07-15", 24.0)
        sites[args.weather.name] = float(np.mean(wx.data["pressure"]))
    nodes = np.arange(60e3, 110e3 + 1.0, 10e3)
    at_nodes = {p: solved(p) for p in nodes}
    for name, pressure in sites.items():
        i = min(int(np.searchsorted(nodes, pressure)) - 1, len(nodes) - 2)
        w = (pressure - nodes[i]) / (nodes[i + 1] - nodes[i])
        between = (1.0 - w) * at_nodes[nodes[i]] + w * at_nodes[nodes[i + 1]]
        print(f"{name} ({pressure / 1000:.1f} kPa): linear in pressure over 10 kPa (p99/max): "
              f"{spread(between, solved(pressure))}; against sea level's map "
              f"{spread(sea, solved(pressure))}")  # fmt: skip


if __name__ == "__main__":
    main()
