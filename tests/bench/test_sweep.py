"""Campaign parsing and ids, the results store, resume after kill -9, failing cases, and
serial / Dask reproducibility of sweeps."""

from __future__ import annotations

import io
import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
import tomllib

import numpy as np
import pandas as pd
import pytest

from hvaclab.bench.campaign import load_campaign, parse_campaign
from hvaclab.bench.cases import SCALED_FIELDS, Case, WeatherSpec, scaled_heat_pump
from hvaclab.bench.examples import example_campaign
from hvaclab.bench.store import ResultStore
from hvaclab.bench.sweep import REPRODUCIBLE_KPIS, run_sweep
from hvaclab.cli.sweep import sweep_command
from hvaclab.errors import ConfigError, InputFileError, WeatherError
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.weather.synthetic import CLIMATES, synthetic_profile

#: Short periods keep each closed-loop run near 0.1 s; the code paths are those of 48 h.
SHORT = '{name = "tirana-2023-07", hours = 12}'


def _campaign(text: str, tmp_path=None):
    base = tmp_path if tmp_path is not None else None
    return parse_campaign(tomllib.loads(textwrap.dedent(text)), "test.toml", base)


def _write(tmp_path, text: str, name: str = "campaign.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


# --- campaign files ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[axes]\nseeds = [0]\n[plant]\nx = 1\n", "plant"),
        ("[axes]\nseed = [0]\n", "seed"),
        ("[campaign]\nworkers = 2\n[axes]\nseeds = [0]\n", "workers"),
        ('[[cases]]\ncontroller = "mpc"\nrmse = 0.5\n', "rmse"),
        ('[axes]\nweather = [{name = "tirana-2023-07", length = 12}]\n', "length"),
        ("[axes]\nseeds = [0]\n[houses.leaky]\nair_change = 1.5\n", "air_change"),
        ("[axes]\nseeds = [0]\n[heat_pump]\nua_condenser = 1.0\n", "ua_condenser"),
        ("[axes]\nseeds = [0]\n[controllers.mpc-fast]\nweight_mv = 1\n", "mpc-fast"),
    ],
)
def test_unknown_keys_raise_config_error_naming_them(text, key):
    with pytest.raises(ConfigError, match=key):
        _campaign(text)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('[axes]\ncontrollers = ["pid"]\n', "unknown controller 'pid'"),
        ('[axes]\nweather = ["atlantis"]\n', "unknown weather 'atlantis'"),
        ('[axes]\nhouse = ["castle"]\n', "unknown house 'castle'"),
        ("[axes]\nforecast_rmse = [-0.5]\n", "forecast_rmse"),
        ("[axes]\nunit_scale = [9.0]\n", "unit_scale"),
        ("[axes]\nseeds = []\n", "non-empty"),
        ("[axes]\nseeds = [true]\n", "seed"),
        ('[axes]\nweather = [{name = "tirana-2023-07", start = "13-40"}]\n', "13-40"),
        ("[campaign]\nname = 'x'\n", "no cases"),
    ],
)
def test_bad_values_raise_config_error(text, match):
    with pytest.raises(ConfigError, match=match):
        _campaign(text)


def test_load_campaign_errors_name_the_file(tmp_path):
    with pytest.raises(OSError, match="not found"):
        load_campaign(tmp_path / "missing.toml")
    bad = _write(tmp_path, "[axes\n", "bad.toml")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        load_campaign(bad)


def test_axes_expand_to_their_product_in_order_then_explicit_cases(tmp_path):
    camp = _campaign(
        """
        [axes]
        weather = ["tirana-2023-07", "hot-dry", "data/x.epw"]
        controllers = ["on-off", "mpc"]
        forecast_rmse = [0, 0.5]
        seeds = [0, 1]

        [[cases]]
        controller = "mpc-economic"
        seed = 7

        [[cases]]            # the same as the first product case: kept once
        controller = "on-off"
        """,
        tmp_path,
    )
    assert len(camp.cases) == 3 * 2 * 2 * 2 + 1
    assert camp.duplicates == 1
    first, second, last = camp.cases[0], camp.cases[1], camp.cases[-1]
    # The innermost axis (seeds) varies fastest.
    assert (first.controller, first.forecast_rmse, first.seed) == ("on-off", 0.0, 0)
    assert (second.controller, second.forecast_rmse, second.seed) == ("on-off", 0.0, 1)
    assert (last.controller, last.seed, last.weather.name) == ("mpc-economic", 7, "tirana-2023-07")
    # Relative weather files are taken relative to the campaign's folder, made absolute.
    files = {c.weather.file for c in camp.cases if c.weather.file}
    assert files == {str(tmp_path / "data" / "x.epw")}
    assert len({c.id for c in camp.cases}) == len(camp.cases)


def test_example_campaign_is_the_documented_product():
    camp = example_campaign()
    assert len(camp.cases) == 4 * 7 * 3 * 3
    assert {c.weather.name for c in camp.cases} == {"tirana-2023-07", *CLIMATES}
    assert {c.forecast_rmse for c in camp.cases} == {0.0, 0.5, 1.0}
    assert len(camp.limited(5).cases) == 5
    with pytest.raises(ConfigError, match="limit"):
        camp.limited(0)


# --- stable ids --------------------------------------------------------------------------


def test_case_ids_are_stable_hashes_of_the_canonical_settings():
    base = _campaign('[[cases]]\ncontroller = "pi-hysteresis"\n').cases[0]
    # Pinned: an id must not change between processes, machines or hvaclab versions (the
    # store resumes by id). Change it only with SETTINGS_SCHEMA.
    assert base.id == "154217d62b923ccd"  # SETTINGS_SCHEMA 2 (warm-up)
    # Spelling does not matter: key order, 1 vs 1.0, defaults written out, a preset vs the
    # same values inline, the settings of other controllers.
    same = _campaign(
        """
        [controllers.mpc]
        weight_mv = 3.0
        [comfort]
        upper = 27
        lower = 24
        [[cases]]
        seed = 0
        unit_scale = 1
        house = {floor_area = 120}
        controller = "pi-hysteresis"
        weather = {name = "tirana-2023-07", hours = 48}
        """
    ).cases[0]
    assert same.id == base.id
    light = '[[cases]]\ncontroller = "on-off"\nhouse = {mass_class = "light"}\n'
    inline = _campaign(light).cases[0]
    preset = _campaign('[[cases]]\ncontroller = "on-off"\nhouse = "light"\n').cases[0]
    assert inline.id == preset.id
    # Anything that changes the run changes the id.
    others = [
        '[[cases]]\ncontroller = "pi-hysteresis"\nseed = 1\n',
        '[[cases]]\ncontroller = "pi-hysteresis"\nforecast_rmse = 0.5\n',
        '[[cases]]\ncontroller = "pi-hysteresis"\nunit_scale = 1.2\n',
        '[[cases]]\ncontroller = "pi-hysteresis"\nhouse = "insulated"\n',
        '[[cases]]\ncontroller = "pi-hysteresis"\nweather = "hot-dry"\n',
        '[campaign]\ndt = 5.0\n[[cases]]\ncontroller = "pi-hysteresis"\n',
        '[comfort]\nupper = 26.0\n[[cases]]\ncontroller = "pi-hysteresis"\n',
        '[controllers.pi-hysteresis]\nkp = 0.5\n[[cases]]\ncontroller = "pi-hysteresis"\n',
    ]
    ids = {_campaign(t).cases[0].id for t in others}
    assert len(ids) == len(others) and base.id not in ids
    # The plant key ignores controller, forecast and seed: identification is shared.
    mpc = _campaign('[[cases]]\ncontroller = "mpc"\nforecast_rmse = 1.0\nseed = 3\n').cases[0]
    assert mpc.plant_key == base.plant_key


#: Ids and plant keys computed by revision de4aa65 (before cases held HouseParams and
#: HeatPumpParams): a store written then must resume, so these must never change.
PINNED_EXAMPLE = [
    ("on-off", 0.0, "9d80c81a647821fd"),
    ("pi-hysteresis", 0.5, "ad8994d80237be48"),
    ("pi-variable-setpoint", 1.0, "ec62ca4919836262"),
    ("pi-variable-setpoint-gradient", 0.0, "9564d3804f5bedf8"),
    ("mpc", 0.5, "46ce5a725f3f9484"),
]
PINNED_CUSTOM = """
[campaign]
dt = 5.0
warmup = 12
[heat_pump]
ua_cond = 1800
refrigerant = "R32"
[comfort]
lower = 23.5
upper = 26
[controllers.mpc]
weight_mv = 3.0
[houses.leaky]
air_changes = 1.5
storeys = 2
[[cases]]
controller = "mpc"
house = {floor_area = 150, mass_class = "heavy", u_wall = 1}
unit_scale = 1.5
forecast_rmse = 0.5
seed = 3
weather = {name = "hot-dry", hours = 24}
[[cases]]
controller = "on-off"
house = "leaky"
unit_scale = 0.75
weather = {name = "tirana-year", start = "06-01", hours = 2928}
[[cases]]
controller = "pi-hysteresis"
house = "insulated"
"""
# (controller, house label, id, plant key), from revision de4aa65.
PINNED_CUSTOM_IDS = [
    ("mpc", "custom-d2103f", "59543f32a4e66f00", "dde70cd506f97ae3"),
    ("on-off", "leaky", "216f50c7d113505a", "463ffad66b048bfb"),
    ("pi-hysteresis", "insulated", "71f56f474d9c2071", "a9ae597d412cfe53"),
]


def test_case_ids_are_those_of_revision_de4aa65():
    first = example_campaign().cases[:5]
    assert [(c.controller, c.forecast_rmse, c.id) for c in first] == PINNED_EXAMPLE
    assert {c.plant_key for c in first} == {"a9eef8aa6514ab2b"}
    cases = _campaign(PINNED_CUSTOM).cases
    assert [(c.controller, c.house, c.id, c.plant_key) for c in cases] == PINNED_CUSTOM_IDS
    # The same case built from objects (not from TOML) has the same id.
    mpc = cases[0]
    rebuilt = Case(
        weather=WeatherSpec("hot-dry", hours=24.0),
        house="custom-d2103f",
        house_params=mpc.house_params,
        base_unit=HeatPumpParams(ua_cond=1800.0, refrigerant="R32"),
        unit_scale=1.5,
        controller="mpc",
        controller_settings={"weight_mv": 3.0},
        forecast_rmse=0.5,
        seed=3,
        dt=5.0,
        comfort=mpc.comfort,
        warmup_hours=12.0,
    )
    assert rebuilt.id == mpc.id and rebuilt == mpc


def test_a_cases_scenario_is_its_plant_and_forecast():
    case = _campaign(PINNED_CUSTOM).cases[0]
    scenario = case.scenario()
    assert scenario.house == case.house_params
    assert scenario.heat_pump == scaled_heat_pump(case.base_unit, 1.5)
    assert scenario.heat_pump.ua_cond == 1.5 * 1800.0 and scenario.heat_pump.refrigerant == "R32"
    assert (scenario.dt, scenario.warmup_hours, scenario.seed) == (5.0, 12.0, 3)
    assert scenario.forecast.label == "noisy:0.5" and scenario.band == case.comfort
    # The period, after 12 h of warm-up (the 48 h profile's first day repeated).
    assert scenario.weather.duration == 24 * 3600.0
    assert scenario.plant_weather.duration == 36 * 3600.0
    assert scenario.warmup_weather == "first day repeated"
    assert _campaign('[[cases]]\ncontroller = "on-off"\n').cases[0].forecast.kind == "perfect"
    # A season's warm-up is the data before it.
    season = _campaign(PINNED_CUSTOM).cases[1].scenario()
    assert season.warmup_weather == "preceding data"
    assert season.plant_weather.start == season.weather.start - pd.Timedelta(hours=12)


def test_unit_scale_multiplies_size_fields_only():
    base = HeatPumpParams()
    big = scaled_heat_pump(base, 1.5)
    for name in SCALED_FIELDS:
        # Exact up to one rounding of the product.
        assert getattr(big, name) == pytest.approx(1.5 * getattr(base, name), rel=1e-15)
    unchanged = [f for f in base.__dataclass_fields__ if f not in SCALED_FIELDS]
    assert all(getattr(big, f) == getattr(base, f) for f in unchanged)


# --- synthetic weather -------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(CLIMATES))
def test_synthetic_profiles_have_their_documented_extremes(name):
    climate = CLIMATES[name]
    weather = synthetic_profile(name)
    temp = weather.data["temp_out"]
    assert weather.duration == 48 * 3600.0
    # PCHIP through the hourly design-day points keeps the hourly extremes exactly
    # (1e-9 K: floating-point only).
    assert temp.max() == pytest.approx(max(climate.temp_max), abs=1e-9)
    assert temp.min() == pytest.approx(min(climate.temp_max) - climate.daily_range, abs=1e-9)
    assert np.allclose(weather.data["hum_ratio_out"], climate.hum_ratio)
    assert weather.data["ghi"].max() > 700.0  # clear summer sky at noon
    with pytest.raises(WeatherError, match="unknown synthetic profile"):
        synthetic_profile("arctic")


# --- the store ---------------------------------------------------------------------------


def test_store_never_overwrites_a_done_row_and_allows_one_writer(tmp_path):
    row = {"case_id": "abc", "status": "done", "settings": {"x": 1},
           "kpis": {"energy_elec": 1.5, "cop_mean": float("nan")}}  # fmt: skip
    with ResultStore(tmp_path) as store:
        store.record([row])
        store.record([{**row, "status": "failed", "error": "late failure", "kpis": None}])
        with pytest.raises(ConfigError, match="another sweep"):
            ResultStore(tmp_path)
        store.record([{"case_id": "def", "status": "failed", "settings": {}, "error": "boom"}])
        store.record([{"case_id": "def", "status": "done", "settings": {}, "kpis": {}}])
        frame = store.frame()
    assert frame.loc["abc", "status"] == "done" and frame.loc["abc", "energy_elec"] == 1.5
    assert np.isnan(frame.loc["abc", "cop_mean"])  # NaN is stored as NULL, read as NaN
    assert frame.loc["def", "status"] == "done"  # a failed row is replaced by a rerun
    journal = sqlite3.connect(tmp_path / "results.sqlite").execute("PRAGMA journal_mode")
    assert journal.fetchone()[0] == "wal"


# --- running sweeps ----------------------------------------------------------------------


def _rows(out):
    with ResultStore(out, writer=False) as store:
        return store.frame()


def test_a_failing_case_is_recorded_with_its_message_and_the_others_complete(tmp_path):
    (tmp_path / "broken.epw").write_text("this is not an EPW file\n", encoding="utf-8")
    path = _write(
        tmp_path,
        f"""
        [axes]
        weather = [{SHORT}, "broken.epw", "missing.csv"]
        controllers = ["pi-hysteresis", "mpc"]
        """,
    )
    out = tmp_path / "out"
    console = _quiet_console()
    result = sweep_command(config=path, out=out, serial=True, console=console)
    assert (result["done"], result["failed"], result["skipped"]) == (2, 4, 0)
    summary = json.loads((out / "summary.json").read_text())
    assert {k: summary[k] for k in ("done", "failed", "skipped", "total")} == {
        "done": 2, "failed": 4, "skipped": 0, "total": 6}  # fmt: skip
    rows = _rows(out)
    failed = rows[rows["status"] == "failed"]
    assert set(failed["weather"]) == {"broken", "missing"}
    assert failed["error"].str.contains("broken.epw|missing.csv").all()
    # The MPC of a plant whose weather cannot be read says so through its identification.
    assert (
        failed.loc[failed["controller"] == "mpc", "error"]
        .str.startswith("identification failed")
        .all()
    )
    done = rows[rows["status"] == "done"]
    assert done["energy_elec"].gt(0).all() and done["error"].isna().all()
    assert (done["hvaclab_version"] == __import__("hvaclab").__version__).all()


_KILL_SCRIPT = """
import sys
from hvaclab.bench.campaign import load_campaign
from hvaclab.bench.sweep import run_sweep
run_sweep(load_campaign(sys.argv[1]), sys.argv[2], serial=True)
"""


def test_kill_9_midway_then_rerun_keeps_every_case_exactly_once(tmp_path):
    path = _write(
        tmp_path,
        f"""
        [axes]
        weather = [{SHORT}]
        controllers = ["on-off", "pi-hysteresis"]
        seeds = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]
        """,
    )
    camp = load_campaign(path)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", _KILL_SCRIPT, str(path), str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    at_kill = 0
    deadline = time.monotonic() + 60.0
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            at_kill = _count_done(out)
            if at_kill >= 3:
                break
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()
    at_kill = _count_done(out)
    # Killed midway: some cases committed, not all (the remaining ~20 take about 2 s).
    assert 3 <= at_kill < len(camp.cases)
    assert not (out / "summary.json").exists()

    summary = run_sweep(camp, out, serial=True)
    expected = (len(camp.cases) - at_kill, 0, at_kill)
    assert (summary.done, summary.failed, summary.skipped) == expected
    db = sqlite3.connect(out / "results.sqlite")
    ids = [r[0] for r in db.execute("SELECT case_id FROM cases WHERE status = 'done'")]
    assert sorted(ids) == sorted(c.id for c in camp.cases)  # none lost, none duplicated
    assert db.execute("SELECT COUNT(*) FROM cases").fetchone()[0] == len(camp.cases)
    # A third run has nothing left to do.
    again = run_sweep(camp, out, serial=True)
    assert (again.done, again.failed, again.skipped) == (0, 0, len(camp.cases))


def _count_done(out) -> int:
    try:
        db = sqlite3.connect(f"file:{out / 'results.sqlite'}?mode=ro", uri=True, timeout=5)
        try:
            return db.execute("SELECT COUNT(*) FROM cases WHERE status = 'done'").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:  # not created yet
        return 0


@pytest.mark.slow
def test_kpis_identical_serially_and_on_one_or_two_dask_workers(tmp_path):
    pytest.importorskip("distributed")
    camp = _campaign(
        f"""
        [campaign]
        batch_size = 2
        [axes]
        weather = [{SHORT}, {{name = "hot-humid", hours = 12}}]
        controllers = ["pi-variable-setpoint-gradient", "mpc-gradient", "mpc-economic"]
        forecast_rmse = [0.0, 1.0]
        """
    )
    frames = {}
    for label, options in {"serial": {"serial": True}, "one": {"workers": 1},
                           "two": {"workers": 2}}.items():  # fmt: skip
        summary = run_sweep(camp, tmp_path / label, **options)
        assert (summary.done, summary.failed) == (len(camp.cases), 0)
        frames[label] = _rows(tmp_path / label).sort_index()
    serial = frames["serial"][list(REPRODUCIBLE_KPIS)].to_numpy()
    # Every KPI a number, but a mode's COP where the mode delivered nothing (heating here).
    numbers = [k for k in REPRODUCIBLE_KPIS if k != "cop_heat"]
    assert np.isfinite(frames["serial"][numbers].to_numpy()).all()
    for label in ("one", "two"):
        other = frames[label][list(REPRODUCIBLE_KPIS)].to_numpy()
        # Same code, same seeds, same identification: equal to rounding (1e-12, relative).
        np.testing.assert_allclose(other, serial, rtol=1e-12, atol=1e-12)
    assert frames["two"]["worker"].nunique() == 2  # both workers really ran cases


def test_example_with_limit_runs_the_first_cases_and_reports(tmp_path):
    out = tmp_path / "out"
    console = _quiet_console()
    result = sweep_command(out=out, example=True, limit=3, serial=True, report=True,
                           console=console)  # fmt: skip
    assert (result["done"], result["failed"], result["skipped"]) == (3, 0, 0)
    rows = _rows(out)
    # The example's first cases span the controllers and forecast errors (its ordering).
    expected = [c.controller for c in example_campaign().cases[:3]]
    assert sorted(rows["controller"]) == sorted(expected) and len(set(expected)) == 3
    for name in ("savings.csv", "forecast.csv", "forecast.png"):
        assert (out / "report" / name).is_file()
    text = console.file.getvalue()
    assert "3 done" in text and "0 failed" in text
    # Report alone, on the same folder; and the argument checks.
    assert sweep_command(out=out, report=True, console=console)["report"]["rows"]["done"] == 3
    with pytest.raises(ConfigError, match="campaign file, --example"):
        sweep_command(out=out, console=console)
    with pytest.raises(ConfigError, match="--serial"):
        sweep_command(out=out, example=True, serial=True, workers=2, console=console)
    with pytest.raises(ConfigError, match="no sweep results"):
        sweep_command(out=tmp_path / "empty", report=True, console=console)


def test_timeseries_are_written_as_parquet_before_the_row(tmp_path):
    pytest.importorskip("pyarrow")
    camp = _campaign(
        f"""
        [campaign]
        timeseries = true
        [[cases]]
        weather = {SHORT}
        controller = "on-off"
        """
    )
    run_sweep(camp, tmp_path, serial=True)
    frame = pd.read_parquet(tmp_path / "timeseries" / f"{camp.cases[0].id}.parquet")
    assert len(frame) == 12 * 360 and "temp_in" in frame  # 12 h of 10 s steps


def test_dask_is_imported_lazily_and_its_absence_is_a_config_error(monkeypatch):
    code = "import sys, hvaclab.bench.sweep; print('distributed' in sys.modules)"
    env = {**os.environ}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          check=True)  # fmt: skip
    assert done.stdout.strip() == "False"
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    camp = _campaign('[[cases]]\ncontroller = "on-off"\n')
    with pytest.raises(ConfigError, match=r"hvaclab\[sweep\]"):
        run_sweep(camp, "unused", workers=1)


def _quiet_console():
    from rich.console import Console

    return Console(file=io.StringIO(), width=120)


@pytest.mark.xdist_group("default_benchmark")  # its readers on one worker: it runs once
def test_a_case_runs_the_benchmarks_warmup_and_gives_its_kpis(default_benchmark):
    # The same controller on the same plant: a sweep case and the benchmark agree to 1e-9,
    # both after the default 24 h warm-up (left out of the KPIs).
    from hvaclab.bench.sweep import clear_plant_cache, run_sweep_case
    from hvaclab.control import reference_id

    clear_plant_cache()
    case = _campaign(f'[[cases]]\ncontroller = "{reference_id()}"\n').cases[0]
    assert case.warmup_hours == 24.0
    outcome = run_sweep_case(case, None)
    bench = default_benchmark.kpis[reference_id()]  # the default scenario
    for key in ("energy_elec", "discomfort", "temp_in_mean", "compressor_starts"):
        assert outcome["kpis"][key] == pytest.approx(getattr(bench, key), rel=1e-9, abs=1e-12)
    no_warmup = _campaign(
        f'[campaign]\nwarmup = 0\n[[cases]]\ncontroller = "{reference_id()}"\n'
    ).cases[0]
    assert no_warmup.id != case.id and no_warmup.plant_key != case.plant_key
    for bad in ("-1", "0.1", '"a day"'):  # whole hours only, checked before any case runs
        with pytest.raises(ConfigError, match="warmup"):
            _campaign(f'[campaign]\nwarmup = {bad}\n[[cases]]\ncontroller = "on-off"\n')


def test_the_savings_table_applies_the_end_state_correction():
    from hvaclab.bench.sweep import savings_table
    from hvaclab.control import reference_id

    common = {"weather": "w", "house": "default", "unit_scale": 1.0, "forecast_rmse": 0.0}
    frame = pd.DataFrame(
        [
            {**common, "controller": reference_id(), "energy_elec": 40.0, "discomfort": 0.0,
             "heat_stored_change": 0.5, "cop_mean": 3.0},
            {**common, "controller": "mpc", "energy_elec": 36.0, "discomfort": 1.0,
             "heat_stored_change": 2.5, "cop_mean": 4.0},
        ]
    )  # fmt: skip
    table = savings_table(frame).xs("mpc", level="controller")
    assert table["saving_pct"].iloc[0] == pytest.approx(10.0)
    # 2 kWh thermal stored beyond the reference's, at COP 4: +0.5 kWh -> 36.5 against 40.
    assert table["saving_corrected_pct"].iloc[0] == pytest.approx(100 * (1 - 36.5 / 40.0))


def test_a_tariff_axis_sweeps_homes_and_tabulates_their_bills(tmp_path):
    # The tariff, pv and battery axes: the home around the unit, its KPIs in the store and a
    # cost table beside PI + hysteresis's; cases without a home keep their ids (and a tariff
    # file is read when the campaign is, its path made absolute).
    from hvaclab.bench.home_table import home_table
    from hvaclab.report.sweep import report

    (tmp_path / "flat.toml").write_text('name = "flat"\ndefault = 0.2\n', encoding="utf-8")
    campaign = _campaign(
        f"""
        [axes]
        weather = [{SHORT}]
        controllers = ["pi-hysteresis", "tou-precool"]
        tariff = ["ontario-ulo", "flat.toml"]
        pv = ["none", "3"]
        battery = ["none"]
        """,
        tmp_path,
    )
    assert len(campaign.cases) == 8
    flat = next(c for c in campaign.cases if c.tariff.endswith("flat.toml"))
    assert flat.tariff == str(tmp_path / "flat.toml") and flat.tariff_label == "flat"
    assert flat.settings()["home"] == {"tariff": flat.tariff, "pv": "", "battery": ""}
    bare = _campaign('[[cases]]\ncontroller = "pi-hysteresis"\n').cases[0]
    assert bare.id == "154217d62b923ccd" and "home" not in bare.settings()
    out = tmp_path / "out"
    summary = run_sweep(campaign, out, serial=True)
    assert (summary.done, summary.failed) == (8, 0)
    with ResultStore(out, writer=False) as store:
        frame = store.frame("done")
    assert set(frame["tariff"]) == {"ontario-ulo", "flat"} and set(frame["pv"]) == {"", "3"}
    assert frame["cost"].notna().all() and (frame["energy_pv"][frame["pv"] == "3"] > 0).all()
    table = home_table(frame)
    assert len(table) == 8 and (table["n"] == 1).all()
    ref = table.xs("pi-hysteresis", level="controller")["saving_pct"]
    assert (ref == 0.0).all()
    # A flat price and no PV: the pre-cooling rule has nothing to shift, it is the PI.
    flat_bare = table.xs(("flat", ""), level=("tariff", "pv"))["cost"]
    assert flat_bare.nunique() == 1
    assert "home.csv" in report(out)["written"]


def test_bad_home_axes_are_config_errors_naming_them(tmp_path):
    with pytest.raises(ConfigError, match="unknown tariff 'nope'"):
        _campaign('[axes]\ntariff = ["nope"]\n')
    with pytest.raises(ConfigError, match=r"\[axes\] battery: battery capacity"):
        _campaign('[axes]\nbattery = ["-5"]\n')
    with pytest.raises(ConfigError, match="modes 'both'"):
        _campaign('[campaign]\nmodes = "both"\n[axes]\nseeds = [0]\n')
    with pytest.raises(InputFileError):
        _campaign('[axes]\ntariff = ["missing.toml"]\n', tmp_path)


def test_a_heating_campaign_runs_its_cases_heating(tmp_path):
    # [campaign] modes = "heat": the cases' scenarios heat (their ids and plant keys differ from
    # the same cases cooling) and the store says so.
    text = """
        [campaign]
        modes = "{modes}"
        [axes]
        weather = [{{name = "tirana-year", start = "01-20", hours = 12}}]
        controllers = ["pi-hysteresis", "tou-precool"]
        tariff = ["ontario-ulo"]
        """
    heating = _campaign(text.format(modes="heat"))
    cooling = _campaign(text.format(modes="cool"))
    assert heating.cases[0].scenario().modes == ("heat",)
    assert heating.cases[0].id != cooling.cases[0].id
    assert heating.cases[0].plant_key != cooling.cases[0].plant_key
    out = tmp_path / "out"
    assert run_sweep(heating, out, serial=True).done == 2
    with ResultStore(out, writer=False) as store:
        frame = store.frame("done")
    assert set(frame["modes"]) == {"heat"} and (frame["energy_heat"] > 1.0).all()
    assert frame["cost"].notna().all()
