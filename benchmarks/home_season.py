"""
Price-, PV- and grid-aware control over a cooling or heating season: the issue's comparison.

Runs ``run_benchmark`` on one weather period for the controllers of the home (PI + hysteresis,
the pre-cooling/pre-heating rule, the day-ahead LP, the economic MPC and the stochastic MPC)
under a time-of-use tariff and under day-ahead prices, each without and with PV and a battery;
then the stochastic MPC beside the deterministic one under noisy forecasts over several seeds
(the same draws for both: one forecast provider per seed, called alike by both). Prints markdown
tables of cost, energy (and the benchmark's end-state correction of it: the heat a run leaves in
the house), CO2, self-consumption and comfort (degree-hours below and above the band), and the
wall time of each run.

Run: ``python benchmarks/home_season.py [--weather FILE] [--start MM-DD] [--days N]
[--modes cool|heat] [--dayahead FILE.toml] [--co2 KG_PER_KWH|FILE.csv] [--seeds N]``.
The cooling season: the defaults (Tokyo, 07-01, 30 days; about 20 min on two cores). The heating
season: ``--weather chicago.epw --start 01-08 --days 28 --modes heat --dayahead
docs/examples/home/belpex-2019-winter.toml --co2 docs/examples/home/pjm_2022_q1_co2.csv``
(PJM's hourly CO2 for both tariffs).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONTROLLERS = ("pi-hysteresis", "tou-precool", "lp-dayahead", "mpc-economic", "mpc-stochastic")
TARIFFS = {
    "TOU (ontario-ulo)": "ontario-ulo",
    "day-ahead (BELPEX 2019 + fees)": str(ROOT / "docs/examples/home/belpex-2019.toml"),
}
CO2 = 0.167  # BOPTEST's AIB 2018 factor, for the TOU tariff (which has none) [kg/kWh]


def _co2_signal(text):
    """``--co2``: None (the tariff's, else :data:`CO2`), an intensity, or a CSV's co2 column."""
    from hvaclab.home.series import read_series_csv
    from hvaclab.home.signal import Constant

    if text is None:
        return None
    try:
        return Constant(float(text))
    except ValueError:
        return read_series_csv(text, ("co2",), what="CO2 file")["co2"]


def _scenario(weather, source, tariff, with_pv, forecast="perfect", seed=0, modes=("cool",),
              co2=None, house="default", unit_scale=1.0):  # fmt: skip
    import dataclasses

    from hvaclab import Scenario
    from hvaclab.bench.cases import scaled_heat_pump
    from hvaclab.home import parse_tariff
    from hvaclab.home.battery import BatteryParams
    from hvaclab.home.home import Home
    from hvaclab.home.pv import PVParams
    from hvaclab.home.signal import Constant
    from hvaclab.plant.heat_pump import HeatPumpParams
    from hvaclab.plant.house import house_preset
    from hvaclab.sim.forecast import ForecastSpec

    chosen = parse_tariff(tariff)
    if co2 is not None:  # the site's grid, whatever the tariff says
        chosen = dataclasses.replace(chosen, co2=co2)
    elif chosen.co2 is None:
        chosen = dataclasses.replace(chosen, co2=Constant(CO2))
    home = Home(
        tariff=chosen,
        pv=PVParams(3.0) if with_pv else None,
        battery=BatteryParams(5.0, 2500.0, 2500.0) if with_pv else None,
    )
    return Scenario(weather, warmup_source=source, home=home, modes=modes,
                    house=house_preset(house),
                    heat_pump=scaled_heat_pump(HeatPumpParams(), unit_scale),
                    forecast=ForecastSpec.parse(forecast), seed=seed)  # fmt: skip


def _row(cid, result):
    k, h = result.kpis[cid], result.home_kpis[cid]
    end = result.end_states.get(cid)
    corrected = f"{end.energy_corrected:.1f}" if end is not None else "-"
    sc = f"{h.self_consumption:.1f}" if h.self_consumption == h.self_consumption else "-"
    return (f"| {cid} | {h.cost:.2f} | {k.energy_elec:.1f} | {corrected} | "
            f"{h.energy_import:.1f} | {h.co2:.1f} | {sc} | {k.temp_in_mean:.2f} | "
            f"{k.discomfort_cold:.2f} | {k.discomfort_hot:.2f} | {k.violation_max:.2f} | "
            f"{k.solve_time_us_p99 / 1000:.1f} |")  # fmt: skip


HEAD = ("| controller | cost | unit energy [kWh] | corrected [kWh] | import [kWh] | CO2 [kg] | "
        "self-consumption [%] | mean indoor [°C] | below band [K h] | above band [K h] | "
        "worst [K] | p99 step [ms] |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|")  # fmt: skip


def _other(only):
    """The choices ``--only`` leaves open: both tariffs or both homes when it names neither."""
    out = set()
    if not only & {"tou", "dayahead"}:
        out |= {"tou", "dayahead"}
    if not only & {"bare", "pv"}:
        out |= {"bare", "pv"}
    return out


def main() -> None:
    from hvaclab.bench.benchmark import run_benchmark
    from hvaclab.weather import load_weather

    parser = argparse.ArgumentParser()
    parser.add_argument("--weather", default=str(ROOT.parent / "shared/data/weather/tokyo.epw"))
    parser.add_argument("--start", default="07-01")
    parser.add_argument("--days", type=float, default=30.0)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--rmse", type=float, default=1.0)
    parser.add_argument("--modes", default="cool", choices=("cool", "heat"))
    parser.add_argument("--dayahead", default=TARIFFS["day-ahead (BELPEX 2019 + fees)"],
                        help="the day-ahead tariff (a TOML file)")  # fmt: skip
    parser.add_argument("--co2", default=None, help="kg/kWh or a CSV with a co2 column")
    parser.add_argument("--house", default="default", help="a house preset")
    parser.add_argument("--unit-scale", type=float, default=1.0, help="the unit's size [-]")
    parser.add_argument("--only", default="", help="run only these tables: tou, dayahead, "
                        "bare, pv (comma-separated; default: all)")  # fmt: skip
    args = parser.parse_args()
    only = {o for o in args.only.split(",") if o}
    plant = {"house": args.house, "unit_scale": args.unit_scale}
    source = load_weather(args.weather)
    weather = source.select(args.start, args.days * 24.0)
    modes, co2 = (args.modes,), _co2_signal(args.co2)
    tariffs = {
        "tou": ("TOU (ontario-ulo)", "ontario-ulo"),
        "dayahead": (f"day-ahead ({Path(args.dayahead).stem} + fees)", args.dayahead),
    }
    print(f"# {weather.name}, {args.days:g} days from {args.start}, {args.modes}ing; house "
          f"{args.house}, unit x{args.unit_scale:g}\n")  # fmt: skip
    for key, (label, tariff) in tariffs.items():
        for with_pv in (False, True):
            if only and not ({key, "pv" if with_pv else "bare"} <= only | _other(only)):
                continue
            scenario = _scenario(weather, source, tariff, with_pv, modes=modes, co2=co2,
                                 **plant)  # fmt: skip
            currency = scenario.home.tariff.currency
            start = time.perf_counter()
            result = run_benchmark(scenario, CONTROLLERS)
            wall = time.perf_counter() - start
            extra = "PV 3 kWp + battery 5 kWh / 2.5 kW" if with_pv else "no PV, no battery"
            print(f"## {label}, {extra} (cost in {currency}; {wall:.0f} s)\n")
            print(HEAD)
            for cid in CONTROLLERS:
                if cid in result.kpis:
                    print(_row(cid, result))
            for cid, error in result.failures.items():
                print(f"| {cid} | failed: {error} |")
            print(flush=True)
    print(f"## Stochastic vs deterministic MPC, noisy:{args.rmse:g} forecasts, TOU "
          "(ontario-ulo), no PV\n")  # fmt: skip
    print("| seed | controller | cost | unit energy [kWh] | discomfort [K h] | worst [K] | "
          "time in band [%] |\n|---|---|---|---|---|---|---|")  # fmt: skip
    totals: dict[str, list[float]] = {}
    for seed in range(args.seeds):
        scenario = _scenario(weather, source, "ontario-ulo", False, f"noisy:{args.rmse}", seed,
                             modes, co2, **plant)  # fmt: skip
        result = run_benchmark(scenario, ("mpc-economic", "mpc-stochastic"))
        for cid in ("mpc-economic", "mpc-stochastic"):
            k, h = result.kpis[cid], result.home_kpis[cid]
            totals.setdefault(cid, []).append(k.discomfort)
            print(f"| {seed} | {cid} | {h.cost:.2f} | {k.energy_elec:.1f} | {k.discomfort:.2f} "
                  f"| {k.violation_max:.2f} | {k.time_in_band:.1f} |", flush=True)  # fmt: skip
    for cid, values in totals.items():
        print(f"\n{cid}: mean discomfort {sum(values) / len(values):.2f} K h over "
              f"{len(values)} seeds")  # fmt: skip


if __name__ == "__main__":
    main()
