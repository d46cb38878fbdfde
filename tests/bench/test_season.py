"""A benchmark over a season: monthly KPIs that add up, resampling that keeps energies, the
long-run outputs, and the options' bad values."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hvaclab.bench import season
from hvaclab.bench.kpis import energy, kpis
from hvaclab.cli import EXIT_BAD_INPUT, main
from hvaclab.comfort import default_band
from hvaclab.plant.plant import Plant
from hvaclab.weather import load_weather


@pytest.fixture(scope="module")
def month_crossing_run():
    """20 days of the synthetic Tirana year across the June/July boundary, cycling."""
    weather = load_weather("tirana-year", start="06-21", hours=20 * 24.0)
    plant = Plant(weather=weather, dt=10.0)
    n = plant.n_steps
    commands = np.where(
        (np.arange(n) // 90) % 4 == 0, 0.0, 0.3 + 0.7 * ((np.arange(n) // 360) % 3) / 2
    )
    return plant.run(commands)


def test_the_months_add_up_to_the_season(month_crossing_run):
    ts, dt = month_crossing_run.timeseries, month_crossing_run.dt
    table = season.monthly(ts, dt, month_crossing_run.start, default_band())
    assert list(table.index) == ["2023-06", "2023-07"]
    assert table["days"].sum() == pytest.approx(20.0)
    whole = kpis(ts, dt)
    # 1e-9: the same step sums, partitioned by month.
    assert table["energy_elec"].sum() == pytest.approx(whole.energy_elec, rel=1e-9)
    assert table["energy_cool"].sum() == pytest.approx(whole.energy_cool, rel=1e-9)
    cop = table["energy_cool"] / table["energy_elec"]
    np.testing.assert_allclose(table["cop_seasonal"], cop, rtol=1e-12)
    assert (table["power_elec_peak_15min"] <= whole.power_elec_peak_15min + 1e-12).all()


@pytest.mark.parametrize("tz", ["Etc/GMT+6", "America/Chicago", "Europe/Tirane"])
def test_month_slices_are_the_calendar_months_of_local_time(tz):
    # Against the mask of each step's local month (what monthly() used to copy), across a
    # year's boundary and, in the named zones, both daylight-saving changes.
    start = pd.Timestamp("2023-01-01 00:10", tz=tz)
    index = pd.Index(np.arange(0.0, 400 * 86400.0, 10.0)[5:])
    when = start + pd.to_timedelta(index.to_numpy(), unit="s")
    key = when.year.to_numpy() * 100 + when.month.to_numpy()
    expected = {}
    for month in pd.unique(key):
        rows = np.flatnonzero(key == month)
        expected[f"{month // 100:04d}-{month % 100:02d}"] = (int(rows[0]), int(rows[-1]) + 1)
    assert season.month_slices(index, start) == expected
    assert list(season.month_slices(index, start)) == list(expected)  # in order


@pytest.mark.parametrize("step", [60.0, 70.0, 600.0])
def test_resampling_keeps_every_energy(month_crossing_run, step):
    ts, dt = month_crossing_run.timeseries, month_crossing_run.dt
    small = season.resample(ts, dt, step)
    assert len(small) == -(-len(ts) // round(step / dt))
    for column in ("power_elec", "power_cool", "power_comp", "power_house"):
        exact = energy(ts[column].to_numpy(), dt)
        assert season.resampled_energy(small, column, dt, step, len(ts)) == pytest.approx(
            exact, rel=1e-9
        )
    # An interval mean of a state lies between the interval's extremes.
    block = ts["temp_in"].to_numpy()[: round(step / dt)]
    assert block.min() <= small["temp_in"].iloc[0] <= block.max()


def test_weekly_energy_counts_whole_weeks_only(month_crossing_run):
    ts, dt = month_crossing_run.timeseries, month_crossing_run.dt
    weeks = season.weekly_energy(ts, dt, month_crossing_run.start)
    # 21 June 2023 is a Wednesday: the whole weeks start on the Mondays 26 June, 3 July.
    assert list(weeks.index) == ["2023-06-26", "2023-07-03"]
    assert weeks.sum() < kpis(ts, dt).energy_elec
    savings = season.weekly_savings({"a": weeks, "b": weeks * 0.9}, "a")
    np.testing.assert_allclose(savings["b"], 10.0)
    spread = season.savings_spread(savings)
    assert spread.loc["b", "weeks"] == 2 and spread.loc["b", "mean"] == pytest.approx(10.0)


def test_a_long_benchmark_writes_its_months_and_parquet(tmp_path):
    out = tmp_path / "season"
    args = ["benchmark", "--weather", "tirana-year", "--start", "06-26", "--days", "9",
            "--controllers", "on-off,pi-hysteresis", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    data = json.loads((out / "kpis.json").read_text())
    months = data["season"]["monthly"]
    for cid, rows in months.items():
        assert [r["month"] for r in rows] == ["2023-06", "2023-07"]
        total = sum(r["energy_elec"] for r in rows)
        assert total == pytest.approx(data["controllers"][cid]["energy_elec"], rel=1e-9)
    assert data["timeseries"]["step_s"] == 60.0
    frame = pd.read_parquet(out / "timeseries" / "pi-hysteresis.parquet")
    assert len(frame) == 9 * 24 * 60  # 60 s means over the nine days
    kwh = frame["power_elec"].sum() * 60.0 / 3.6e6
    assert kwh == pytest.approx(data["controllers"]["pi-hysteresis"]["energy_elec"], rel=1e-9)
    for name in ("monthly.csv", "weekly.csv", "monthly.png", "carpet.png", "weekly-savings.png"):
        assert (out / name).is_file(), name
    assert "The season, month by month" in (out / "report.html").read_text()
    # The user guide's season table is made from such a folder (benchmarks/season_table.py).
    table = _season_table_script().season_table(out).splitlines()
    rows = {line.split(" | ")[0].lstrip("| ").rstrip(" *"): line for line in table[2:4]}
    assert set(rows) == {"on-off", "pi-hysteresis"}
    june = months["on-off"][0]["energy_elec"]
    assert rows["on-off"].split(" | ")[1].startswith(f"{june:.1f} / ")
    saving = 1 - (data["controllers"]["on-off"]["energy_elec_corrected"]
                  / data["controllers"]["pi-hysteresis"]["energy_elec_corrected"])  # fmt: skip
    assert f"on-off {100 * saving:+.1f} %" in table[-2]


def _season_table_script():
    """benchmarks/season_table.py, loaded from its file (benchmarks/ is not a package)."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "season_table.py"
    spec = importlib.util.spec_from_file_location("season_table", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--days", "400"], "not in the data, which cover 2023-01-01 00:00 to 2024-01-01"),
        (["--start", "13-01", "--days", "10"], "13-01"),
        (["--days", "10", "--resample", "7s"], "multiple of the plant step"),
        (["--days", "10", "--resample", "soon"], "not a duration"),
        (["--days", "2", "--hours", "48"], "not both"),
        (["--days", "-3"], "--days"),
        (["--days", "10", "--timeseries", "xls"], "csv or parquet"),
    ],
)
def test_bad_season_options_are_one_error_line(extra, needle, tmp_path, capsys):
    out = tmp_path / "bad"
    status = main(["benchmark", "--weather", "tirana-year", *extra, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_BAD_INPUT
    assert len(err) == 1 and err[0].startswith("error:") and needle in err[0]
    assert not out.exists()


@pytest.mark.parametrize("command", ["benchmark", "simulate"])
def test_a_period_longer_than_an_epw_year_is_exit_2_with_the_files_range(
    command, shared_weather_dir, tmp_path, capsys
):
    epw = str(shared_weather_dir / "chicago.epw")
    out = tmp_path / "bad"
    extra = ["--days", "400"] if command == "benchmark" else ["--hours", "9600", "--speed", "0.5"]
    status = main([command, "--weather", epw, "--start", "06-01", *extra, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_BAD_INPUT and len(err) == 1, err
    assert "a period of 400 days is longer than the data, which cover 2023-01-01 01:00 to " \
           "2024-01-01 00:00 (UTC-06:00), one year of hourly data" in err[0]  # fmt: skip
    assert "--repeat-weather" in err[0]
    assert not out.exists()


def test_a_repeated_year_is_said(capsys):
    from hvaclab.cli.common import repeated_year_warning
    from hvaclab.weather import Weather

    index = pd.date_range("2023-01-01 01:00", periods=8760, freq="h", tz="UTC")
    frame = pd.DataFrame({"temp_out": 20.0, "hum_ratio_out": 0.01, "ghi": 0.0, "dni": 0.0,
                          "dhi": 0.0, "pressure": 101325.0}, index=index)  # fmt: skip
    year = Weather(frame, "year", 41.0, 19.0, 100.0, "test")
    repeated_year_warning(year, year.select("06-01", 24 * 365.0))
    assert capsys.readouterr().err == ""  # a year crossing its end is not a repeat
    repeated_year_warning(year, year.select("06-01", 24 * 400.0, repeat=True))
    assert capsys.readouterr().err == (
        "warning: the 400-day period repeats the year of year (--repeat-weather)\n"
    )


def test_the_season_example_campaign_is_a_season_per_controller():
    from hvaclab.bench.benchmark import default_controllers
    from hvaclab.bench.examples import example_campaign

    campaign = example_campaign("season")
    assert sorted(c.controller for c in campaign.cases) == sorted(default_controllers())
    for case in campaign.cases:
        assert (case.weather.name, case.weather.start, case.weather.hours) == (
            "tirana-year",
            "06-01",
            2928.0,
        )
    with pytest.raises(Exception, match="unknown example campaign"):
        example_campaign("winter")


def test_sweep_example_season_runs_a_season_case(tmp_path):
    out = tmp_path / "sw"
    args = ["sweep", "--example", "season", "--limit", "1", "--serial", "--out", str(out)]
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["done"] == 1 and summary["failed"] == 0
