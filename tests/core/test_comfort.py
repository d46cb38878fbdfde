"""Comfort as the standards define it: named definitions, their basis, the set-points that
follow the band, and the one error line for a bad definition."""

from __future__ import annotations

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
    # factor is the calibration's, rounded to 4 figures (re-run it if the plant changes).
    from hvaclab.bench.study_load import STUDY_MEAN_COOLING, calibrate, mean_cooling
    from hvaclab.plant.house import STUDY_LOAD_SCALE, house_preset, scaled_load

    assert mean_cooling(STUDY_LOAD_SCALE) == pytest.approx(STUDY_MEAN_COOLING, rel=0.01)
    assert calibrate() == pytest.approx(STUDY_LOAD_SCALE, rel=0.01)
    preset = house_preset("study-load")
    for name, value in scaled_load(STUDY_LOAD_SCALE).items():
        assert getattr(preset, name) == value
    assert preset.floor_area == house_preset("default").floor_area  # geometry unchanged
    with pytest.raises(ConfigError, match="unknown house preset"):
        house_preset("tiny")


def test_a_bad_house_preset_is_one_error_line(tmp_path, capsys):
    code = main(["benchmark", "--house", "tiny", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "unknown house preset" in err[0]
