"""The independent reference (EnergyPlus's variable-speed DX coil curves) and EN 14825 SEER."""

from __future__ import annotations

import ast
import itertools
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hvaclab.cli import main
from hvaclab.errors import ConfigError
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.steady import steady_state
from hvaclab.sizing import reference, seer
from hvaclab.sizing.reference import (
    HEAT_PUMP_VSAS,
    hum_ratio_from_wet_bulb,
    reference_point,
    wet_bulb,
)

REFERENCE_FILE = Path(reference.__file__)


# --- (a) the reference shares no code with the plant ------------------------------------------


def test_reference_module_imports_nothing_from_the_plant():
    tree = ast.parse(REFERENCE_FILE.read_text(encoding="utf-8"))
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, "a relative import could reach the plant"
            imported.add(node.module or "")
    hvaclab_modules = {m for m in imported if m.split(".")[0] == "hvaclab"}
    assert hvaclab_modules <= {"hvaclab.errors", "hvaclab.psychro"}, hvaclab_modules
    allowed = {"__future__", "math", "dataclasses", "numpy", "hvaclab"}
    assert {m.split(".")[0] for m in imported} <= allowed


def test_reference_module_loads_without_the_plant_in_a_fresh_interpreter():
    # Load the file on its own (the package hvaclab.sizing imports ASHPC, which does use the
    # plant), then list every hvaclab.plant module that got imported: there must be none.
    path = str(REFERENCE_FILE)
    probe = (
        "import importlib.util, sys\n"
        f"spec = importlib.util.spec_from_file_location('probe_reference', {path!r})\n"
        "module = importlib.util.module_from_spec(spec)\n"
        "sys.modules[spec.name] = module  # dataclasses look their module up\n"
        "spec.loader.exec_module(module)\n"
        "module.reference_point(1.0, 19.44, 35.0, 6758.0)\n"
        "print(sorted(m for m in sys.modules if m.startswith('hvaclab.plant')))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True
    )
    assert result.stdout.strip() == "[]", result.stdout + result.stderr


# --- (b) the curves with their own equations ---------------------------------------------------


def test_rated_point_returns_the_rated_capacity_and_cop():
    # EnergyPlus's rating point, 19.44 °C wet bulb indoors / 35 °C outdoors, top speed, flow
    # fraction 1: the curves equal 1 to their printed digits (CAPFT 0.99937, EIRFT 1.00093),
    # so the tolerance is 0.1 %.
    point = reference_point(1.0, 19.44, 35.0, rated_capacity=6758.0)
    assert point["cap_fff"] == pytest.approx(1.0, abs=1e-12)
    assert point["eir_fff"] == pytest.approx(1.0, abs=1e-12)
    assert point["cap_ft"] == pytest.approx(1.0, rel=1e-3)
    assert point["eir_ft"] == pytest.approx(1.0, rel=1e-3)
    assert point["capacity"] == pytest.approx(6758.0, rel=1e-3)
    assert point["cop"] == pytest.approx(4.0, rel=1e-3)
    assert point["speed_level"] == 10.0 and point["scale_factor"] == 1.0


def test_every_speed_returns_its_rated_capacity_and_the_scale_is_one_factor():
    # Each speed at its own capacity fraction and design flow reproduces that speed's reference
    # capacity and COP; another rated capacity multiplies every capacity and power by the same
    # factor and leaves the COP alone.
    caps = HEAT_PUMP_VSAS.capacities
    for k, cap in enumerate(caps):
        at = reference_point(cap / caps[-1], 19.44, 35.0, rated_capacity=caps[-1])
        assert at["speed_level"] == pytest.approx(k + 1)
        assert at["capacity"] == pytest.approx(cap * at["cap_ft"], rel=1e-12)
        assert at["cop"] == pytest.approx(HEAT_PUMP_VSAS.cops[k] / at["eir_ft"], rel=1e-12)
        scaled = reference_point(cap / caps[-1], 19.44, 35.0, rated_capacity=8400.0)
        assert scaled["capacity"] / at["capacity"] == pytest.approx(8400.0 / caps[-1], rel=1e-12)
        assert scaled["cop"] == pytest.approx(at["cop"], rel=1e-12)


def test_curves_by_hand_off_the_rating_point():
    # HPACCoolCapFT and HPACCOOLEIRFT written out from HeatPumpVSAS.idf at 17 °C wet bulb /
    # 28 °C outdoors, and the flow curves at 0.8; a point halfway between speeds 4 and 5.
    wb, db, ff = 17.0, 28.0, 0.8
    cap_ft = (
        0.766956 + 0.0107756 * wb - 0.0000414703 * wb**2 + 0.00134961 * db
        - 0.000261144 * db**2 + 0.000457488 * wb * db
    )  # fmt: skip
    eir_ft = (
        0.297145 + 0.0430933 * wb - 0.000748766 * wb**2 + 0.00597727 * db
        + 0.000482112 * db**2 - 0.000956448 * wb * db
    )  # fmt: skip
    cap_fff, eir_fff = 0.8 + 0.2 * ff, 1.156 - 0.1816 * ff + 0.0256 * ff**2
    q4, q5, v4, v5 = 2911.3, 3581.7, 0.1963104, 0.226512
    fraction = 0.5 * (q4 + q5) / 6758.0
    point = reference_point(fraction, wb, db, 6758.0, air_flow=ff * 0.5 * (v4 + v5))
    assert point["speed_level"] == pytest.approx(4.5)
    assert point["flow_fraction"] == pytest.approx(ff)
    assert point["capacity"] == pytest.approx(0.5 * (q4 + q5) * cap_ft * cap_fff, rel=1e-12)
    assert point["cop"] == pytest.approx(4.0 / (eir_ft * eir_fff), rel=1e-12)


def test_curve_inputs_are_limited_to_their_ranges():
    # EnergyPlus replaces inputs beyond a curve's limits by the limits: 50 °C outdoors is
    # evaluated at 46.11 °C, a flow fraction of 2 at 1.5.
    hot = reference_point(1.0, 19.0, 50.0, 6758.0)
    limit = reference_point(1.0, 19.0, 46.11111, 6758.0)
    assert hot["capacity"] == pytest.approx(limit["capacity"], rel=1e-12)
    wide = reference_point(1.0, 19.0, 35.0, 6758.0, air_flow=2.0 * 0.37752)
    assert wide["cap_fff"] == pytest.approx(0.8 + 0.2 * 1.5)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"capacity_fraction": 0.1},  # below the lowest speed: the unit would cycle
        {"capacity_fraction": 1.2},
        {"rated_capacity": 0.0},
        {"rated_capacity": float("nan")},
        {"air_flow": -0.1},
        {"temp_out": float("inf")},
    ],
)
def test_reference_rejects_bad_input(kwargs):
    args = {"capacity_fraction": 1.0, "temp_wb_in": 19.0, "temp_out": 35.0}
    args["rated_capacity"] = 8000.0
    args.update(kwargs)
    with pytest.raises(ConfigError):
        reference_point(**args)


def test_wet_bulb_round_trip_and_the_energyplus_rating_humidity():
    # EnergyPlus's rating state 26.67 °C / 19.44 °C wet bulb has a humidity ratio of 0.01125
    # (its RatedInletAirHumRat); our ASHRAE eq. (33) gives 0.01116, within 1 % (EnergyPlus
    # evaluates its own psychrometric routines).
    w = hum_ratio_from_wet_bulb(26.67, 19.44)
    assert w == pytest.approx(0.01125, rel=1e-2)
    assert wet_bulb(26.67, w) == pytest.approx(19.44, abs=1e-5)
    assert wet_bulb(27.0, hum_ratio_from_wet_bulb(27.0, 27.0)) == pytest.approx(27.0, abs=1e-5)
    with pytest.raises(ConfigError):
        wet_bulb(27.0, 0.05)  # above saturation
    with pytest.raises(ConfigError):
        hum_ratio_from_wet_bulb(27.0, 28.0)


# --- (c) the plant beside the reference ---------------------------------------------------------


@pytest.fixture(scope="module")
def comparison():
    return seer.reference_comparison()


def test_plant_vs_reference_errors_are_finite_and_reported(comparison, capsys):
    rows = comparison["rows"]
    assert len(rows) >= 8
    # The brief's corners: minimum speed at 20-25 °C outdoors, full speed at 40-46 °C.
    assert any(r["command"] == 0.23 and 20.0 <= r["temp_out"] <= 25.0 for r in rows)
    assert any(r["command"] == 1.0 and 40.0 <= r["temp_out"] <= 46.0 for r in rows)
    assert comparison["scale_factor"] == pytest.approx(
        comparison["rated_capacity"] / HEAT_PUMP_VSAS.capacities[-1]
    )
    # The table is printed into the test's captured output (pytest -rP shows it, a failure
    # shows it), not into pytest's progress line.
    print("\nplant vs EnergyPlus HeatPumpVSAS reference, 27 °C / 19 °C wet bulb indoors")
    print(" T_out  u    Q plant/ref [W]   err   P plant/ref [W]  err   COP plant/ref  err")
    for r in rows:
        p, q, e = r["plant"], r["reference"], r["error_pct"]
        print(
            f"{r['temp_out']:5.0f} {r['command']:5.2f} {p['capacity']:8.0f} /"
            f"{q['capacity']:6.0f} {e['capacity']:+6.1f}% {p['power']:6.0f} /"
            f"{q['power']:5.0f} {e['power']:+6.1f}% {p['cop']:6.2f} /{q['cop']:5.2f}"
            f" {e['cop']:+6.1f}%"
        )
    assert "plant vs EnergyPlus" in capsys.readouterr().out
    for r in rows:
        for key in seer.REFERENCE_COMPARED:
            assert math.isfinite(r["error_pct"][key]), (r["temp_out"], r["command"], key)
            # Not an accuracy claim: the differences are reported, not bounded (at minimum
            # speed the plant's COP is about twice the reference's, whose rated COP is 4.0 at
            # every speed). This guard only catches unit blunders (W against kW, a wrong
            # speed): every ratio must stay within a factor of 4.
            ratio = r["plant"][key] / r["reference"][key]
            assert 0.25 < ratio < 4.0, (r["temp_out"], r["command"], key, ratio)


def test_reference_follows_speed_and_outdoor_temperature(comparison):
    # Capacity rises with speed at 35 °C and falls with outdoor temperature at full speed, on
    # both sides; the reference's speed level maps 30 rps to between speeds 1 and 2.
    rows = {(r["temp_out"], r["command"]): r for r in comparison["rows"]}
    for side in ("plant", "reference"):
        at35 = [rows[(35.0, u)][side]["capacity"] for u in (0.23, 0.6, 1.0)]
        assert at35 == sorted(at35)
        full = [rows[(t, 1.0)][side]["capacity"] for t in (20.0, 30.0, 40.0, 46.0)]
        assert full == sorted(full, reverse=True)
    assert 1.0 < rows[(35.0, 0.23)]["reference"]["speed_level"] < 2.0
    assert rows[(35.0, 1.0)]["reference"]["speed_level"] == 10.0


def test_comparison_is_on_energyplus_basis(comparison):
    # Plant power without the indoor fan (EnergyPlus's coil power excludes it), capacity the
    # plant's gross power_cool, at 27 °C / 19 °C wet bulb.
    hp = HeatPumpParams()
    row = next(r for r in comparison["rows"] if r["temp_out"] == 35.0 and r["command"] == 1.0)
    state = steady_state(1.0, 27.0, 35.0, hum_ratio_from_wet_bulb(27.0, 19.0))
    assert row["plant"]["capacity"] == pytest.approx(state["power_cool"])
    assert row["plant"]["power"] == pytest.approx(state["power_elec"] - hp.power_fan_in)


# --- SEER and EER A-D (EN 14825) ----------------------------------------------------------------


@pytest.fixture(scope="module")
def rating():
    return seer.seer()


def test_seer_reference_season_and_points(rating):
    assert sum(seer.BIN_HOURS) == 2602.0 and len(seer.BIN_HOURS) == len(seer.BIN_TEMPS) == 24
    points = {p["name"]: p for p in rating["points"]}
    assert [round(100 * points[n]["part_load"]) for n in "ABCD"] == [100, 74, 47, 21]
    design = steady_state(1.0, 27.0, 35.0, hum_ratio_from_wet_bulb(27.0, 19.0))
    # EN 14511 net capacity: the coil's gross capacity minus the indoor fan's heat, which the
    # plant adds to the room air (55 W at full speed).
    hp = HeatPumpParams()
    assert rating["p_design"] == pytest.approx(design["power_cool"] - hp.power_fan_in)
    for p in rating["points"]:
        fan_in = p["capacity_gross"] - p["capacity"]
        assert hp.power_fan_in * hp.airflow_min_fraction**3 - 1e-9 <= fan_in
        assert fan_in <= hp.power_fan_in + 1e-9
        assert p["eer"] == pytest.approx(p["capacity"] / p["power"], rel=1e-12)
    # B and C: the speed is set to the part load (bisection to 1e-4).
    for name in "BC":
        assert points[name]["capacity"] == pytest.approx(points[name]["load"], rel=2e-4)
        assert points[name]["cr"] == 1.0 and points[name]["eer_bin"] == points[name]["eer"]
    # D: 21 % of the design load is below the minimum-speed capacity, so the unit cycles.
    d = points["D"]
    assert d["command"] == HeatPumpParams().command_min and d["cr"] < 1.0
    assert d["eer_bin"] == pytest.approx(d["eer"] * (1.0 - 0.25 * (1.0 - d["cr"])))


def test_seer_by_hand_from_the_points(rating):
    # SEERon recomputed from the four EER_bin values with an explicit loop (linear between
    # the points, held beyond them) and the bin table; SEER from a reversible unit's hours
    # (the default unit heats) with its crankcase heater.
    anchors = sorted((p["temp_out"], p["eer_bin"]) for p in rating["points"])

    def eer_at(t):
        if t <= anchors[0][0]:
            return anchors[0][1]
        if t >= anchors[-1][0]:
            return anchors[-1][1]
        for (t0, e0), (t1, e1) in itertools.pairwise(anchors):
            if t0 <= t <= t1:
                return e0 + (e1 - e0) * (t - t0) / (t1 - t0)
        raise AssertionError(t)

    num = den = 0.0
    for t, h in zip(seer.BIN_TEMPS, seer.BIN_HOURS, strict=True):
        load = rating["p_design"] * (t - 16.0) / 19.0
        num += h * load
        den += h * load / eer_at(t)
    assert rating["seer_on"] == pytest.approx(num / den, rel=1e-12)
    q_c = rating["p_design"] * 350.0 / 1e3
    unit = HeatPumpParams()
    assert rating["appliance"] == "reversible"
    low = ((221.0 + 2142.0) * unit.power_controls + 2672.0 * unit.power_crankcase) / 1e3
    assert rating["seer"] == pytest.approx(q_c / (q_c / rating["seer_on"] + low), rel=1e-12)
    assert rating["seer"] < rating["seer_on"]
    print(f"\nSEER {rating['seer']:.2f}, SEERon {rating['seer_on']:.2f}, EER A-D", end=" ")
    print(" ".join(f"{p['name']} {p['eer']:.2f}" for p in rating["points"]))


def test_seer_options_move_it_the_right_way(rating):
    cooling_only = seer.seer(appliance="cooling-only", power_crankcase=0.0)
    assert cooling_only["seer_on"] == pytest.approx(rating["seer_on"])
    assert cooling_only["seer"] > rating["seer"]  # no crankcase heater to pay for
    no_heater = seer.seer(power_crankcase=0.0)
    assert no_heater["seer"] > cooling_only["seer"]  # and no off-mode hours when reversible
    no_cycling_loss = seer.seer(cd=0.0)
    assert no_cycling_loss["seer_on"] > rating["seer_on"]


@pytest.mark.parametrize(
    "kwargs", [{"appliance": "window"}, {"cd": 1.5}, {"power_low": -1.0}, {"cd": float("nan")}]
)
def test_seer_rejects_bad_input(kwargs):
    with pytest.raises(ConfigError):
        seer.seer(**kwargs)


# --- hvaclab validate -------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.xdist_group("validate_run")
def test_validate_writes_the_reference_and_seer(validate_run):
    tmp_path, printed = validate_run
    assert "EnergyPlus" in printed and "SEER" in printed and "EER" in printed
    # Both tables compare in one order: the plant first, then what it is compared with.
    assert "plant / ASHPC [kW], plant vs ASHPC [%]" in printed
    assert "plant / reference, plant vs reference [%]" in " ".join(printed.split())
    first = json.loads((tmp_path / "validation.json").read_text())["points"][0]
    cooling = (
        f"{first['plant']['power_cool'] / 1e3:.2f} / {first['ashpc']['power_cool'] / 1e3:.2f}"
    )
    assert cooling in printed
    data = json.loads((tmp_path / "validation.json").read_text())
    assert data["points"]  # the ASHPC table is still there
    assert len(data["reference"]["rows"]) == len(seer.REFERENCE_POINTS)
    assert data["reference"]["source"]["file"] == "testfiles/HeatPumpVSAS.idf"
    assert np.isfinite(data["seer"]["seer"]) and len(data["seer"]["points"]) == 4
    lines = (tmp_path / "reference.csv").read_text().splitlines()
    assert len(lines) == len(seer.REFERENCE_POINTS) + 1
    assert "error_pct_cop" in lines[0]
    for name in ("validation.csv", "validation.png"):
        assert (tmp_path / name).exists()


def test_validate_bad_out_is_one_error_line(tmp_path, capsys):
    target = tmp_path / "a_file"
    target.write_text("x")
    assert main(["validate", "--out", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")


def test_full_speed_agreement_is_pinned(comparison):
    # Regression bounds, not an accuracy claim: at full speed the plant and the reference agree
    # within a few per cent on capacity (measured +1.6 to +9.0 %), and the COP error grows with
    # the outdoor temperature (measured -4.5 % at 35 °C, -11.5 % at 46 °C, +25.6 % at 20 °C).
    # A change of the plant that moves these by more than about 5 points should be looked at.
    full = {r["temp_out"]: r["error_pct"] for r in comparison["rows"] if r["command"] == 1.0}
    assert all(-5.0 < e["capacity"] < 15.0 for e in full.values()), full
    assert -10.0 < full[35.0]["cop"] < 1.0
    assert full[46.0]["cop"] < full[35.0]["cop"] < full[20.0]["cop"]
