"""
Calibrate the compressor's speed-dependent efficiencies against the independent sources.

The plant's cooling COP at part speed, over its COP at the rated point (full speed, 35 °C
outdoors, 80 °F / 67 °F wet bulb indoors), is set beside the six published units of
``hvaclab.sizing.sources`` (NEEP data, each over its own rated point) at 95 °F (35 °C) and 82 °F
(27.8 °C) outdoors. Each source point is compared with the plant at the same capacity ratio (the
plant's speed chosen so that its capacity over its rated capacity equals the source's, within
the plant's speed range: below its minimum capacity the plant is taken at minimum speed, above
its maximum at maximum speed). Residual = plant minus source, in COP ratio.

The fit moves only the minimum-speed efficiencies (the maximum-speed ones fix the rated point,
which the benchmark's unit keeps): ``eta_vol_at_min`` and the product ``eta_is_at_min *
eta_motor_at_min`` (only their product enters the plant's compressor power, so the motor value
stays at its default and the isentropic one carries the fit). Bounds, physical:

- volumetric efficiency at 30 rps in [0.74, 0.92]: the ACHP pi-group correlation of a Hitachi
  variable-speed rolling-piston R410A compressor (CenterHighPerformanceBuildingsPurdue/ACHP,
  ``ACHP/Compressor_VariableSpeed_HitachiRotary.py``) gives 0.74 (coefficients at commit
  a0fc2bce80e4acc4991db2ae111f3e073346aab0) to 0.91 (commit
  23d173a73f55059b164f9f07f836f93f865dd57f) at 30 rps and a pressure ratio of 2.6;
- overall (isentropic times motor and inverter) efficiency at minimum speed between 0.85 and
  1.00 times the one at maximum speed: the same correlation's overall efficiency goes as
  (N / 60 rps)^0.0744 in both coefficient sets, 0.90 times from 120 to 30 rps.

Run: ``PYTHONPATH=src python benchmarks/calibrate_compressor.py [--json OUT]`` (about 20 s).
It prints the parameters, the residual per source point before and after, and the spread check
(the plant's minimum- and maximum-speed points against the range of the sources). It proposes
values; it changes no default (``HeatPumpParams`` stays as it is).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from hvaclab.plant.heat_pump import HeatPumpParams, fan_power, solve_cycle
from hvaclab.sizing import sources
from hvaclab.sizing.reference import hum_ratio_from_wet_bulb

TEMP_IN, TEMP_WB_IN = 26.67, 19.44  # 80 °F / 67 °F
TEMPS = (35.0, (82.0 - 32.0) / 1.8)
SPEEDS = np.linspace(30.0, 120.0, 19)
VOL_BOUNDS = (0.74, 0.92)
OVERALL_RATIO_BOUNDS = (0.85, 1.00)
PROPOSED_ETA_VOL_AT_MIN = 0.85


def plant_curves(hp: HeatPumpParams) -> dict:
    """Net capacity and COP over the rated point, on a speed grid, at both temperatures."""
    hum = hum_ratio_from_wet_bulb(TEMP_IN, TEMP_WB_IN)
    speed = np.concatenate([SPEEDS, SPEEDS])
    temp_out = np.repeat(TEMPS, SPEEDS.size)
    cyc = solve_cycle(hp, speed, TEMP_IN, hum, temp_out)
    fan_in = fan_power(speed, hp.replace(power_fan_out=0.0))
    fans = fan_power(speed, hp, cyc["fan_out_fraction"])
    net = cyc["power_cool"] - fan_in  # AHRI's net capacity: the indoor fan's heat removed
    power = cyc["power_comp"] + fans + hp.power_controls
    rated = SPEEDS.size - 1  # full speed at 35 °C
    out = {}
    for k, t in enumerate(TEMPS):
        sl = slice(k * SPEEDS.size, (k + 1) * SPEEDS.size)
        out[t] = {
            "capacity_ratio": net[sl] / net[rated],
            "cop_ratio": (net[sl] / power[sl]) / (net[rated] / power[rated]),
        }
    out["rated"] = {"capacity": float(net[rated]), "cop": float(net[rated] / power[rated])}
    return out


def source_points() -> list[dict]:
    """The sources' cooling points at 95 and 82 °F used by the comparison."""
    rows = sources.normalised_table(sources.load_sources(), modes=("cooling",))
    keep = []
    for r in rows:
        # minimum speed at both temperatures, and maximum speed at 82 °F. The 95 °F rated and
        # maximum points are the rating itself, or an over-speed the plant does not have.
        if r["speed"] == "minimum" or (r["speed"] == "maximum" and r["temp_out"] < 30.0):
            keep.append(r)
    return keep


def residuals(hp: HeatPumpParams, points: list[dict]) -> list[dict]:
    curves = plant_curves(hp)
    out = []
    for p in points:
        t = min(TEMPS, key=lambda x: abs(x - p["temp_out"]))
        cap, cop = curves[t]["capacity_ratio"], curves[t]["cop_ratio"]
        q = min(max(p["capacity_ratio"], cap[0]), cap[-1])
        plant = float(np.interp(q, cap, cop))
        out.append(
            {
                "unit": p["unit"],
                "temp_out": p["temp_out"],
                "speed": p["speed"],
                "capacity_ratio": p["capacity_ratio"],
                "source_cop_ratio": p["cop_ratio"],
                "plant_capacity_ratio": q,
                "plant_cop_ratio": plant,
                "residual": plant - p["cop_ratio"],
            }
        )
    return out


def spread_check(hp: HeatPumpParams, points: list[dict]) -> list[dict]:
    curves = plant_curves(hp)
    checks = []
    for t in TEMPS:
        for speed, index in (("minimum", 0), ("maximum", -1)):
            values = [
                p["cop_ratio"]
                for p in points
                if p["speed"] == speed and abs(p["temp_out"] - t) < 1e-6
            ]
            if not values:
                continue
            plant = float(curves[t]["cop_ratio"][index])
            checks.append(
                {
                    "temp_out": t,
                    "speed": speed,
                    "plant": plant,
                    "low": min(values),
                    "median": float(np.median(values)),
                    "high": max(values),
                    "inside": min(values) <= plant <= max(values),
                }
            )
    return checks


def unit_with(base: HeatPumpParams, eta_vol_min: float, overall_ratio: float) -> HeatPumpParams:
    overall_max = base.eta_is_at_max * base.eta_motor_at_max
    eta_is_min = overall_ratio * overall_max / base.eta_motor_at_min
    return base.replace(eta_vol_at_min=eta_vol_min, eta_is_at_min=eta_is_min)


def fit(base: HeatPumpParams, points: list[dict]):
    def cost(x):
        hp = unit_with(base, *np.clip(x, [VOL_BOUNDS[0], OVERALL_RATIO_BOUNDS[0]],
                                      [VOL_BOUNDS[1], OVERALL_RATIO_BOUNDS[1]]))  # fmt: skip
        return float(sum(r["residual"] ** 2 for r in residuals(hp, points)))

    overall0 = base.eta_is_at_min * base.eta_motor_at_min
    ratio0 = overall0 / (base.eta_is_at_max * base.eta_motor_at_max)
    x0 = np.clip([base.eta_vol_at_min, ratio0], [VOL_BOUNDS[0], OVERALL_RATIO_BOUNDS[0]],
                 [VOL_BOUNDS[1], OVERALL_RATIO_BOUNDS[1]])  # fmt: skip
    result = minimize(
        cost, x0, method="Powell", bounds=[VOL_BOUNDS, OVERALL_RATIO_BOUNDS],
        options={"xtol": 1e-3, "ftol": 1e-6},
    )  # fmt: skip
    return unit_with(base, *result.x), result


def profile(base: HeatPumpParams, points: list[dict], vols=(0.74, 0.80, 0.85, 0.92)) -> list:
    """The best overall-efficiency ratio and RMS residual at fixed volumetric efficiencies."""
    out = []
    for vol in vols:

        def cost(ratio, vol=vol):
            rows = residuals(unit_with(base, vol, ratio), points)
            return float(np.mean([r["residual"] ** 2 for r in rows]))

        best = minimize_scalar(cost, bounds=OVERALL_RATIO_BOUNDS, method="bounded",
                               options={"xatol": 1e-3})  # fmt: skip
        out.append({"eta_vol_at_min": vol, "overall_ratio": float(best.x),
                    "rms": float(np.sqrt(best.fun))})  # fmt: skip
    return out


def table(columns: dict[str, list[dict]]) -> str:
    """Per source point: the source's ratios and, per named plant, its ratio and residual."""
    names = list(columns)
    head = f"{'unit':26s} {'T_out':>6s} {'speed':8s} {'q~ src':>7s} {'COP~ src':>8s}" + "".join(
        f" {name:>10s} {'resid':>7s}" for name in names
    )
    lines = [head, "-" * len(head)]
    for rows in zip(*columns.values(), strict=True):
        a = rows[0]
        line = (
            f"{a['unit']:26s} {a['temp_out']:6.1f} {a['speed']:8s} {a['capacity_ratio']:7.3f} "
            f"{a['source_cop_ratio']:8.3f}"
        )
        lines.append(
            line + "".join(f" {r['plant_cop_ratio']:10.3f} {r['residual']:+7.3f}" for r in rows)
        )
    rms = {n: np.sqrt(np.mean([r["residual"] ** 2 for r in rows])) for n, rows in columns.items()}
    lines.append("RMS residual: " + ", ".join(f"{n} {v:.3f}" for n, v in rms.items()))
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[1])
    parser.add_argument("--json", help="write the result to this JSON file")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    base = HeatPumpParams()
    points = source_points()
    fitted, result = fit(base, points)
    # The data hardly tell the volumetric efficiency from the overall one (the profile below):
    # the proposal takes eta_vol_at_min at the middle of the cited range and the overall
    # ratio that fits best with it.
    vol = PROPOSED_ETA_VOL_AT_MIN
    ratio = profile(base, points, vols=(vol,))[0]["overall_ratio"]
    proposed = unit_with(base, vol, ratio)
    units = {"before": base, "fitted": fitted, "proposed": proposed}
    rows = {name: residuals(hp, points) for name, hp in units.items()}
    print("Parameters (before / fitted freely / proposed):")
    for name in ("eta_vol_at_min", "eta_vol_at_max", "eta_is_at_min", "eta_is_at_max",
                 "eta_motor_at_min", "eta_motor_at_max"):  # fmt: skip
        print(f"  {name:18s} " + " / ".join(f"{getattr(hp, name):.3f}" for hp in units.values()))
    for label, hp in units.items():
        rated = plant_curves(hp)["rated"]
        overall = (hp.eta_is_at_min * hp.eta_motor_at_min) / (
            hp.eta_is_at_max * hp.eta_motor_at_max
        )
        print(
            f"  {label:8s}: rated net capacity {rated['capacity']:.0f} W, COP {rated['cop']:.3f}; "
            f"overall efficiency min/max speed {overall:.3f}"
        )
    print()
    print(table(rows))
    print()
    print("Spread check (plant's COP ratio at its minimum / maximum speed against the sources'):")
    for label, hp in units.items():
        for c in spread_check(hp, points):
            print(
                f"  {label:8s} {c['temp_out']:5.1f} °C {c['speed']:8s} plant {c['plant']:.3f}  "
                f"sources {c['low']:.3f}..{c['high']:.3f} (median {c['median']:.3f})  "
                f"{'inside' if c['inside'] else 'OUTSIDE'}"
            )
    print("\nProfile: the best overall-efficiency ratio (min/max speed) at fixed eta_vol_at_min:")
    prof = profile(base, points)
    for row in prof:
        hp = unit_with(base, row["eta_vol_at_min"], row["overall_ratio"])
        print(
            f"  eta_vol_at_min {row['eta_vol_at_min']:.2f}: "
            f"overall ratio {row['overall_ratio']:.3f} (eta_is_at_min {hp.eta_is_at_min:.3f}), "
            f"RMS residual {row['rms']:.3f}"
        )
    print(f"\n({result.nfev} evaluations, {time.perf_counter() - start:.1f} s)")
    if args.json:
        payload = {
            name: {
                "eta_vol_at_min": hp.eta_vol_at_min,
                "eta_is_at_min": hp.eta_is_at_min,
                "residuals": rows[name],
                "spread": spread_check(hp, points),
            }
            for name, hp in units.items()
        } | {"profile": prof}
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(payload, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
