"""Year-round runs: heating controllers that hold a winter day, KPIs split by mode that add up,
months and seasons of a year, the free-floating discount where it applies, and bad input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hvaclab.bench import season
from hvaclab.bench.benchmark import own_discomfort
from hvaclab.bench.case import run_case
from hvaclab.bench.kpis import kpis
from hvaclab.cli import EXIT_BAD_INPUT, main
from hvaclab.comfort import HEATING_DEFINITIONS, ComfortBand
from hvaclab.design.seasons import auto_modes, check_season, season_window
from hvaclab.errors import ConfigError
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.sim.scenario import Scenario
from hvaclab.weather import load_weather


@pytest.fixture(scope="module")
def tirana_year():
    return load_weather("tirana-year")


@pytest.fixture(scope="module")
def winter_day(tirana_year):
    """20 January of the Tirana year (2-12 °C outdoors), the unit heating only."""
    return Scenario(tirana_year.select("01-20", 24.0), warmup_source=tirana_year, modes=("heat",))


@pytest.mark.parametrize(("cid", "slack"), [("pi-hysteresis", 0.0), ("on-off", 0.3)])
def test_a_heating_controller_keeps_a_winter_day_inside_its_band(winter_day, cid, slack):
    case = run_case(winter_day, cid)
    ts = case.to_pandas()
    band = HEATING_DEFINITIONS["study"]  # 20-25 °C on air
    assert winter_day.score_band == band
    assert (ts["mode"] == 1).all() and case.kpis.energy_heat > 50.0  # it heated all day
    # The PI holds the band outside the defrosts; On-Off undershoots its lower switching point
    # by the tenths of a kelvin the compressor's start and ramp take (as it overshoots in
    # cooling). A defrost stops the indoor fan for minutes: the room air then falls about a
    # kelvin, and is back in the band within 20 min of the defrost's end.
    defrost = ts["defrost"] == 1
    assert defrost.any()
    recovering = defrost.astype(float).rolling(120, min_periods=1).max() > 0  # 20 min at 10 s
    assert ts["temp_in"][~recovering].min() >= band.lower - slack
    assert ts["temp_in"][recovering].min() >= band.lower - 1.5
    assert ts["temp_in"].max() <= band.upper
    if slack == 0.0:  # its only discomfort: the defrosts' dips
        assert case.kpis.discomfort < 0.05 * case.kpis.defrosts
    assert case.kpis.cop_heat > 2.0 and np.isnan(case.kpis.cop_cool)
    assert case.kpis.energy_elec == pytest.approx(case.kpis.energy_elec_heat, rel=1e-12)


@pytest.fixture(scope="module")
def shoulder_run(tirana_year):
    """Ten days of September in the Tirana year, heating and cooling, PI + hysteresis."""
    scenario = Scenario(
        tirana_year.select("09-15", 240.0), warmup_source=tirana_year, modes=("heat", "cool")
    )
    return scenario, run_case(scenario, "pi-hysteresis")


def test_a_unit_that_heats_and_cools_changes_mode_and_its_kpis_add_up(shoulder_run):
    scenario, case = shoulder_run
    ts, dt = case.to_pandas(), scenario.dt
    k = case.kpis
    assert scenario.score_band.lower == 20.0 and scenario.score_band.upper == 27.0
    assert k.changeovers >= 1 and k.energy_heat > 0.0 and k.energy_cool > 0.0
    assert k.changeovers == int(np.count_nonzero(np.diff(ts["mode"].to_numpy())))
    # Each mode's electricity partitions the run's (1e-9: the same sums, split by mode).
    assert k.energy_elec_heat + k.energy_elec_cool == pytest.approx(k.energy_elec, rel=1e-9)
    assert k.cop_mean == pytest.approx((k.energy_cool + k.energy_heat) / k.energy_elec)
    # The changeover's minimum time: no two changes within an hour.
    changes = np.flatnonzero(np.diff(ts["mode"].to_numpy())) * dt
    assert np.all(np.diff(changes) >= 3600.0 - dt)
    table = season.monthly(ts, dt, scenario.weather.start, scenario.score_band)
    assert list(table.index) == ["2023-09"]
    for column in ("energy_elec", "energy_heat", "energy_cool", "energy_elec_heat",
                   "energy_elec_cool", "energy_defrost"):  # fmt: skip
        assert table[column].sum() == pytest.approx(getattr(k, column), rel=1e-9, abs=1e-12)
    assert table["changeovers"].sum() <= k.changeovers  # a change at midnight is no month's


def test_a_years_energy_is_the_sum_of_its_months():
    # A year of 10-minute steps, heating in winter and cooling in summer, random powers.
    rng = np.random.default_rng(7)
    dt = 600.0
    n = 365 * 144
    start = pd.Timestamp("2023-01-01", tz="Europe/Tirane")
    day = np.arange(n) // 144
    heating = (day < 105) | (day > 300)
    power = rng.uniform(8.0, 2500.0, n)
    cool = np.where(heating, -rng.uniform(0, 6000, n), rng.uniform(0, 6000, n))
    ts = pd.DataFrame(
        {
            "power_elec": power, "power_cool": cool, "power_heat": np.where(heating, -cool, 0.0),
            "power_defrost": np.where(heating, rng.uniform(0, 50, n), 0.0),
            "defrost": (rng.uniform(size=n) < 0.01).astype(int), "mode": heating.astype(int),
            "temp_in": rng.normal(23.0, 2.0, n), "temp_op": rng.normal(23.0, 2.0, n),
            "rel_hum_in": np.full(n, 50.0), "command": rng.uniform(0, 1, n),
            "running": (power > 100).astype(int), "cop": np.full(n, 3.0),
        },
        index=pd.Index(np.arange(n) * dt, name="time"),
    )  # fmt: skip
    band = ComfortBand(20.0, 27.0)
    table = season.monthly(ts, dt, start, band)
    year = kpis(ts, dt, band)
    assert len(table) == 12 and table["days"].sum() == pytest.approx(365.0)
    for column in ("energy_elec", "energy_heat", "energy_cool", "energy_elec_heat",
                   "energy_elec_cool", "energy_defrost"):  # fmt: skip
        assert table[column].sum() == pytest.approx(getattr(year, column), rel=1e-9)
    seasons = season.season_table(table, latitude=41.3)
    assert list(seasons.index) == ["winter", "spring", "summer", "autumn", "winter (2)"]
    assert seasons["energy_elec"].sum() == pytest.approx(year.energy_elec, rel=1e-9)
    assert seasons.loc["summer", "energy_heat"] == 0.0
    assert seasons.loc["winter", "energy_cool"] == 0.0
    south = season.season_table(table, latitude=-33.9)
    assert south.index[0] == "summer"  # January in the southern hemisphere
    verdicts = season.season_verdicts({"a": table, "b": table * 1.1}, 0.5, 41.3)
    assert verdicts["summer"]["recommended"] in ("a", None)
    assert verdicts["summer"]["limit"] == pytest.approx(0.5 * 92 * 24 / 48)


def test_the_free_floating_discount_is_kept_for_one_mode_and_dropped_for_two():
    class Free:
        discomfort_hot, discomfort_cold = 50.0, 30.0

    # Cooling only: the house's own cold is not counted; heating only: its own warmth.
    assert own_discomfort(2.0, 35.0, Free, "cool") == pytest.approx(7.0)
    assert own_discomfort(60.0, 1.0, Free, "heat") == pytest.approx(11.0)


def test_which_modes_a_period_calls_for(tirana_year):
    unit = HeatPumpParams()
    assert auto_modes(tirana_year.select("07-01", 48.0), unit) == ("cool",)
    assert auto_modes(tirana_year.select("01-10", 48.0), unit) == ("heat",)
    assert auto_modes(tirana_year, unit) == ("heat", "cool")
    assert auto_modes(tirana_year, HeatPumpParams(reversible=False)) == ("cool",)
    with pytest.raises(ConfigError, match="has no winter"):
        check_season(tirana_year.select("07-01", 48.0), ("heat",))
    # The heating experiments run on a fortnight of typical winter days, not the coldest.
    window = season_window(tirana_year, "heat")
    days = window.duration / 86400.0
    assert days == pytest.approx(14.0) and window.data["temp_out"].mean() < 12.0


@pytest.mark.parametrize(
    ("config", "extra", "needle"),
    [
        ("[comfort.heating]\nlower = 24.5\nupper = 27.5\n", [], "lies above the cooling band"),
        ("[changeover]\ndeadband = 0.0\n", [], "deadband"),
        ("[changeover]\ndeadband = -1.0\n", [], "deadband"),
        ('[changeover]\nmodes = "dry"\n', [], "expected cool, heat"),
        ("", ["--modes", "heat", "--start", "07-10"], "has no winter"),
        ("", ["--modes", "sideways"], "expected cool, heat"),
    ],
)
def test_bad_year_round_input_is_one_error_line(config, extra, needle, tmp_path, capsys):
    path = tmp_path / "year.toml"
    path.write_text(config)
    out = tmp_path / "bad"
    args = ["benchmark", "--weather", "tirana-year", "--config", str(path), "--out", str(out)]
    status = main([*args, *(extra or ["--start", "01-10", "--days", "10"])])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_BAD_INPUT
    assert len(err) == 1 and err[0].startswith("error:") and needle in err[0]
    assert not out.exists()
