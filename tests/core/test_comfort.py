"""Comfort as the standards define it: named definitions, their basis, the set-points that
follow the band, and the one error line for a bad definition."""

from __future__ import annotations

import dataclasses
import json

import pytest

from hvaclab.cli import main
from hvaclab.comfort import (
    COMFORT_DEFINITIONS,
    ComfortBand,
    comfort_definition,
    comfort_from_table,
    default_band,
)
from hvaclab.control import make, reference_id, role_id
from hvaclab.errors import ConfigError


def test_the_named_definitions_are_en_16798_1_and_the_study():
    # EN 16798-1:2019 annex B, mechanically cooled residential buildings, operative
    # temperature: I 23.5-25.5, II 23.0-26.0, III 22.0-27.0 °C; the study's 24-27 °C on air.
    expected = {
        "study": (24.0, 27.0, "air"),
        "en16798-1-i": (23.5, 25.5, "operative"),
        "en16798-1-ii": (23.0, 26.0, "operative"),
        "en16798-1-iii": (22.0, 27.0, "operative"),
    }
    got = {n: (b.lower, b.upper, b.basis) for n, b in COMFORT_DEFINITIONS.items()}
    assert got == expected
    assert default_band() == comfort_definition("study")
    assert comfort_definition("en16798-1-ii").column == "temp_op"
    assert "EN 16798-1" in comfort_definition("en16798-1-ii").source


def test_a_band_change_moves_the_set_point_controllers():
    band = ComfortBand(23.0, 26.0)
    for cid in (role_id("thermostat"), reference_id()):
        default = make(cid, command_min=0.23)
        moved = make(cid, band=band, command_min=0.23)
        assert default.setpoint == 26.0  # 27 - 1 K of hysteresis
        assert moved.setpoint == 25.0  # 26 - 1 K: the unit switches on at the upper limit
        explicit = make(cid, band=band, command_min=0.23, setpoint=24.5)
        assert explicit.setpoint == 24.5  # unless set explicitly


def test_tables_give_a_definition_or_one_clear_error():
    assert comfort_from_table({"name": "en16798-1-iii"}) == comfort_definition("en16798-1-iii")
    assert comfort_from_table({}) == default_band()
    band = comfort_from_table({"upper": 26.0, "basis": "operative"})
    assert (band.lower, band.upper, band.basis) == (24.0, 26.0, "operative")
    for table, match in (
        ({"name": "en16798-1-ii", "upper": 26.0}, "either name"),
        ({"name": "cat-ii"}, "unknown comfort definition"),
        ({"upper": "warm"}, "must be a number"),
        ({"basis": "radiant"}, "basis"),
        ({"lower": 27.0, "upper": 24.0}, "lower < upper"),
        ({"band": 1}, "unknown key"),
        ({"name": ["x"]}, "name must be a string"),
        ({"basis": ["air"]}, "basis must be a string"),
    ):
        with pytest.raises(ConfigError, match=match):
            comfort_from_table(table)


def test_kpis_json_records_the_comfort_definition(tmp_path):
    out = tmp_path / "b"
    args = ["benchmark", "--hours", "6", "--controllers", reference_id(), "--out", str(out)]
    assert main([*args, "--comfort", "en16798-1-ii"]) == 0
    payload = json.loads((out / "kpis.json").read_text(encoding="utf-8"))
    assert payload["comfort"]["name"] == "en16798-1-ii"
    assert payload["comfort"]["basis"] == "operative"
    assert (payload["comfort"]["lower"], payload["comfort"]["upper"]) == (23.0, 26.0)
    assert "EN 16798-1" in payload["comfort"]["source"]


@pytest.mark.parametrize("value", ["cat-ii", ""])
def test_a_bad_comfort_name_is_one_error_line(value, tmp_path, capsys):
    code = main(["benchmark", "--comfort", value, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: ")
    assert not (tmp_path / "o").exists()


def test_the_gym_env_refuses_an_operative_band():
    gym = pytest.importorskip("hvaclab.interfaces.gym")
    with pytest.raises(ConfigError, match="operative"):
        gym.ResidentialCoolingEnv(band=comfort_definition("en16798-1-ii"))


@pytest.mark.parametrize("value", ["-1", "nan", "1000", "0.1", "x"])
def test_a_bad_warmup_is_one_error_line(value, tmp_path, capsys):
    # Negative, not finite, over 31 days, not a whole number of the weather's 15-min steps.
    code = main(["benchmark", "--warmup", value, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: ")
    assert not (tmp_path / "o").exists()


def test_the_warmup_comes_from_the_days_before_when_the_weather_has_them(shared_weather_dir):
    from hvaclab.weather import load_weather
    from hvaclab.weather.core import with_warmup

    source = load_weather(shared_weather_dir / "chicago.epw")
    window = source.select("07-18", 48.0)
    extended, how = with_warmup(window, 24.0, source)
    assert how == "preceding data"
    before = source.select("07-17", 24.0).data["temp_out"].to_numpy()
    assert extended.data["temp_out"].to_numpy()[:25].tolist() == before.tolist()
    # The bundled 48 h has no day before: its first day is repeated.
    from hvaclab.weather import tirana_2023_07

    tirana = tirana_2023_07()
    extended, how = with_warmup(tirana, 24.0, tirana)
    assert how == "first day repeated"
    day = tirana.data["temp_out"].to_numpy()[:96]
    assert extended.data["temp_out"].to_numpy()[:96].tolist() == day.tolist()


def test_the_sensitivity_table_reads_each_band_on_each_basis():
    from hvaclab import Scenario
    from hvaclab.bench.sensitivity import BANDS, ranking_sensitivity
    from hvaclab.weather import tirana_2023_07

    ids = (role_id("thermostat"), reference_id())
    weather = tirana_2023_07().select(hours=12.0)
    sens = ranking_sensitivity(Scenario(weather, warmup_hours=6.0), controllers=ids)
    table = sens.table
    assert set(table.index.get_level_values("band")) == set(BANDS)
    for band in BANDS:  # the reference saves nothing against itself
        assert table.loc[(band, reference_id()), "saving_pct"] == 0.0
    # The study's band and EN III share the upper limit 27 °C, so the thermostats' set-points
    # (upper limit minus the hysteresis) and hence their runs are the same; EN II's 26 °C is
    # another run.
    onoff = role_id("thermostat")
    same = table.loc[("study", onoff)], table.loc[("en16798-1-iii", onoff)]
    assert same[0]["saving_pct"] == same[1]["saving_pct"]
    assert table.loc[("en16798-1-ii", onoff), "saving_pct"] != same[0]["saving_pct"]
    # Scored on operative temperature, a cooled house in July is warmer than its air.
    assert (table["discomfort_operative"] >= table["discomfort_air"]).all()
    assert len(sens.recommended) == len(BANDS) * 2 * 2


def test_the_study_load_preset_delivers_the_studys_mean_cooling():
    # The study's Table 4: PI + hysteresis cools 0.91 kW on average over its 48 h. The preset's
    # floor area is the calibration's, rounded to 0.01 m2 (re-run it if the plant changes).
    from hvaclab.bench.study_load import STUDY_MEAN_COOLING, calibrate, mean_cooling
    from hvaclab.plant.house import STUDY_LOAD_FLOOR_AREA, house_preset, resized

    assert mean_cooling(STUDY_LOAD_FLOOR_AREA) == pytest.approx(STUDY_MEAN_COOLING, rel=0.01)
    assert calibrate() == pytest.approx(STUDY_LOAD_FLOOR_AREA, rel=0.01)
    preset = house_preset("study-load")
    for name, value in resized(STUDY_LOAD_FLOOR_AREA).items():
        assert getattr(preset, name) == value
    with pytest.raises(ConfigError, match="unknown house preset"):
        house_preset("tiny")


def test_the_study_load_preset_is_a_real_house():
    # A smaller house of the same construction, not one whose physics is scaled away: every
    # per-m2 and per-element value is the default house's, and the time constant, air changes,
    # gains and absorptances sit in the ranges real dwellings take (study_load.PLAUSIBLE).
    from hvaclab.bench.study_load import PLAUSIBLE, STUDY_MEAN_COOLING, STUDY_MEAN_POWER
    from hvaclab.plant.house import SIZE_FIELDS, HouseParams, house_network, house_preset

    preset, default = house_preset("study-load"), HouseParams()
    assert 20.0 < preset.floor_area < 40.0
    ratio = preset.floor_area / default.floor_area
    for name in dataclasses.fields(HouseParams):
        if name.name in SIZE_FIELDS:
            assert getattr(preset, name.name) == pytest.approx(getattr(default, name.name) * ratio)
        elif name.name != "floor_area":
            assert getattr(preset, name.name) == getattr(default, name.name), name.name
    window_to_floor = preset.window_area / preset.floor_area
    assert window_to_floor == pytest.approx(default.window_area / default.floor_area)
    tau = house_network(preset).time_constant / 3600.0
    checks = {
        "time_constant": tau,
        "air_changes": preset.air_changes,
        "internal_gains": preset.internal_gains,
        "absorptance": preset.absorptance_wall,
    }
    for name, value in checks.items():
        low, high = PLAUSIBLE[name]
        assert low <= value <= high, (name, value)
    assert PLAUSIBLE["absorptance"][0] <= preset.absorptance_roof <= PLAUSIBLE["absorptance"][1]
    # The former preset (one factor of 0.2793 on conductances, aperture and gains) fails them.
    former = dataclasses.replace(
        default, air_changes=0.8 * 0.2793, internal_gains=4.0 * 0.2793,
        u_wall=1.2 * 0.2793, u_roof=0.75 * 0.2793, u_floor=0.45 * 0.2793,
        u_window=2.8 * 0.2793, thermal_bridges=0.05 * 0.2793,
    )  # fmt: skip
    assert house_network(former).time_constant / 3600.0 > PLAUSIBLE["time_constant"][1]
    assert former.air_changes < PLAUSIBLE["air_changes"][0]
    # The study's Table 4 point: 0.91 kW of cooling for 0.038 kW of electricity, COP 24.
    assert STUDY_MEAN_COOLING / STUDY_MEAN_POWER == pytest.approx(23.9, abs=0.1)


def test_a_bad_house_preset_is_one_error_line(tmp_path, capsys):
    code = main(["benchmark", "--house", "tiny", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "unknown house preset" in err[0]
