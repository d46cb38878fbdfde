"""The recommendation: never a controller outside the comfort limit, the limit a user's choice."""

from __future__ import annotations

import json

import pytest

from hvaclab.bench.ranking import recommend
from hvaclab.cli import main


def _table(**discomfort_energy):
    return {cid: {"discomfort": d, "energy_elec": e} for cid, (d, e) in discomfort_energy.items()}


def test_recommend_is_the_least_energy_within_the_limit_and_never_outside():
    table = _table(a=(0.0, 50.0), b=(0.4, 40.0), c=(3.0, 30.0))
    assert recommend(table) == "b"  # c uses less but is outside 0.5 K h
    assert recommend(table, max_discomfort=5.0) == "c"
    assert recommend(table, max_discomfort=0.0) == "a"
    # None within the limit: none recommended (it used to fall back to the least energy).
    assert recommend(_table(mpc=(10.7, 38.4), pi=(6.5, 44.2))) is None


def test_a_benchmark_where_none_qualifies_says_so(tmp_path, capsys):
    # The variable set-point PI overcools the first night: about 1.4 K h in the first 6 h.
    # No warm-up: the first night from the initial 26 °C, as the study starts.
    args = ["benchmark", "--hours", "6", "--warmup", "0", "--controllers", "pi-variable-setpoint"]
    out = tmp_path / "strict"
    assert main([*args, "--out", str(out)]) == 0  # the default limit, 0.5 K h
    payload = json.loads((out / "kpis.json").read_text(encoding="utf-8"))
    assert payload["controllers"]["pi-variable-setpoint"]["discomfort"] > 0.5
    rec = payload["recommendation"]
    assert (rec["controller"], rec["draws"], rec["max_discomfort"]) == (None, [], 0.5)
    assert "corrected" in rec["rule"]
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "No recommendation" in page and "Recommendation:" not in page
    assert "no recommendation" in capsys.readouterr().out
    # A wider limit, set by the user, admits it: 16 K h per 48 h is 2 K h over these 6 h.
    out = tmp_path / "wide"
    assert main([*args, "--max-discomfort", "16", "--out", str(out)]) == 0
    payload = json.loads((out / "kpis.json").read_text(encoding="utf-8"))
    assert payload["recommendation"]["controller"] == "pi-variable-setpoint"
    assert payload["recommendation"]["limit"] == pytest.approx(2.0)
    assert "Recommendation: pi-variable-setpoint" in (out / "report.html").read_text("utf-8")


@pytest.mark.parametrize("value", ["-1", "nan", "inf", "x"])
def test_a_bad_limit_is_one_error_line(value, tmp_path, capsys):
    code = main(["benchmark", "--max-discomfort", value, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: ")
    assert not (tmp_path / "o").exists()


def test_a_difference_within_the_corrections_uncertainty_is_a_draw():
    from hvaclab.bench.ranking import draws

    def row(energy, corrected, uncertainty, discomfort=0.0):
        return {
            "energy_elec": energy,
            "energy_elec_corrected": corrected,
            "energy_correction_uncertainty": uncertainty,
            "discomfort": discomfort,
        }

    table = {
        "a": row(38.40, 40.28, 0.18),
        "b": row(38.36, 40.40, 0.18),  # less energy, but 0.12 kWh more once corrected: a draw
        "c": row(38.30, 41.00, 0.10),  # the least uncorrected, 0.72 kWh more corrected
        "d": row(30.00, 30.00, 5.00, discomfort=9.0),  # outside the comfort limit
    }
    # Ranked on the corrected energy: on the uncorrected one c would win.
    assert recommend(table) == "a"
    assert draws(table) == ["b"]
    table["b"] = row(38.36, 40.40, 0.0)
    table["a"] = row(38.30, 40.28, 0.0)
    assert draws(table) == []  # with no uncertainty, 0.12 kWh ranks them


def test_the_limit_is_per_48_hours_of_period():
    from hvaclab.bench.ranking import comfort_limit

    assert comfort_limit(0.5, 48.0) == pytest.approx(0.5)
    assert comfort_limit(0.5, 122 * 24.0) == pytest.approx(30.5)
    assert comfort_limit(0.5, 6.0) == pytest.approx(0.0625)


def test_cold_the_house_has_without_cooling_is_not_counted_against_a_controller():
    from hvaclab.bench.benchmark import attributable_discomfort

    # Above the band all counts; below it only beyond the free-floating house's 90 K h.
    assert attributable_discomfort(2.0, 95.0, 90.0) == pytest.approx(7.0)
    assert attributable_discomfort(2.0, 80.0, 90.0) == pytest.approx(2.0)
    table = {
        "overcools": {"discomfort": 95.0, "discomfort_attributable": 25.0, "energy_elec": 30.0},
        "floats": {"discomfort": 91.0, "discomfort_attributable": 1.0, "energy_elec": 40.0},
    }
    assert recommend(table, max_discomfort=5.0) == "floats"
    assert recommend(table, max_discomfort=30.0) == "overcools"


def test_a_cooling_only_controller_is_never_warmer_than_the_house_without_cooling():
    """The free-floating reference bounds every controller's cold discomfort from below (a
    cooling-only unit only takes heat out), on cool early-June days of the synthetic Tirana
    year where the house floats below the band at night."""
    from hvaclab import Scenario
    from hvaclab.bench.benchmark import run_benchmark
    from hvaclab.weather import load_weather

    source = load_weather("tirana-year")
    weather = source.select("06-10", 48.0)
    ids = ["on-off", "pi-variable-setpoint", "mpc"]
    result = run_benchmark(Scenario(weather, warmup_source=source), controllers=ids)
    free = result.free_floating
    assert free is not None and free.discomfort_cold > 1.0  # the house is cool at night
    assert free.compressor_starts == 0  # its energy is the unit's standby alone
    table = result.kpi_table()
    for cid in ids:
        assert table[cid]["discomfort_cold"] >= free.discomfort_cold - 1e-9, cid
        assert table[cid]["temp_in_mean"] <= free.temp_in_mean + 1e-9, cid
        excess = table[cid]["discomfort_cold"] - free.discomfort_cold
        assert table[cid]["discomfort_attributable"] == pytest.approx(
            table[cid]["discomfort_hot"] + excess
        )
