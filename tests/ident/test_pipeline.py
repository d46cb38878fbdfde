"""The identification study on the plant: excitation, pipeline, and ``hvaclab identify``."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from hvaclab import design
from hvaclab.cli import EXIT_BAD_INPUT, main
from hvaclab.errors import ConfigError
from hvaclab.ident.excitation import OUTPUTS, excitation
from hvaclab.ident.pipeline import identify
from hvaclab.model.files import load_model
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.plant import Plant

COMMAND_MIN = HeatPumpParams().command_min  # the default unit's smallest running command


@pytest.mark.parametrize("signal", ["step", "prbs", "multilevel"])
def test_excitation_signals_are_feasible_commands_switching_on_the_sample_grid(signal):
    u = excitation(signal, 288, 600.0, seed=4, command_min=COMMAND_MIN)
    assert u.shape == (288,)
    assert np.all((u == 0.0) | ((u >= 0.23) & (u <= 1.0)))
    if signal == "step":
        assert set(np.unique(u)) == {0.23, 1.0}
    else:
        assert len(np.unique(u)) >= 2
    with pytest.raises(ConfigError, match="unknown excitation"):
        excitation("sine", 10, 600.0, command_min=COMMAND_MIN)


def test_identification_data_sampling_convention():
    data = design.run_excitation(Plant(), "prbs", 600.0, seed=1)
    assert list(data.columns) == ["speed", "temp_out", *OUTPUTS]
    assert len(data) == 288
    np.testing.assert_allclose(np.diff(data.index.to_numpy()), 600.0)
    with pytest.raises(ConfigError, match="multiple of the plant step"):
        design.run_excitation(Plant(), "step", 605.0)


@pytest.fixture(scope="module")
def study():
    return design.identification(Plant())  # the study's setting: full-amplitude step, 600 s, 70/30


def test_chosen_model_is_stable_and_the_study_claim_needs_an_unstable_one(study):
    # The study's claim (seed section 3.2): simulation FIT on the test part above 90 % for the
    # indoor temperature and the electrical power. On our plant with the study's single step,
    # no structure whose models are all stable reaches it, the structure that comes nearest has
    # an unstable model of some output, and the chosen (stable) one falls short
    # (docs/identification.md).
    assert set(study.fit_test_pct) == set(OUTPUTS)
    assert all(p < 1.0 for p in study.pole_max().values())
    assert study.system.is_stable()
    table = study.table
    claim = table[table["output"].isin(["temp_in", "power_elec"])].groupby(["na", "nb", "nk"])
    score = claim["fit_sim_test"].min()
    meets = score >= 90.0
    stable = table.groupby(["na", "nb", "nk"])["stable"].all()
    assert not (meets & stable).any() and not stable[score.idxmax()]
    assert score.max() > 85.0
    assert min(study.fit_test_pct["temp_in"], study.fit_test_pct["power_elec"]) < 90.0


def test_reported_fit_is_the_fit_of_the_saved_model(study):
    # The FIT in the table comes from order_search; recompute it from the final models.
    from hvaclab.ident.metrics import fit_percent

    pred = study.predictions()
    for name in OUTPUTS:
        measured = study.data[name].to_numpy()[study.n_train :]
        assert fit_percent(measured, pred[name].to_numpy()) == pytest.approx(
            study.fit_test_pct[name], abs=1e-9
        )


def test_state_space_reproduces_the_arx_models_on_the_data(study):
    # Simulating the stacked state space from rest equals simulating every ARX model from
    # rest (the conversion is exact; 1e-8 relative to the signal size).
    u = study.data["speed"].to_numpy()
    d = study.data["temp_out"].to_numpy()
    y_ss = study.system.simulate(u, d)
    inputs = np.column_stack([u, d])
    for j, name in enumerate(OUTPUTS):
        y_arx = study.models[name].simulate(inputs)
        scale = np.abs(y_arx).max()
        np.testing.assert_allclose(y_ss[:, j], y_arx, rtol=0, atol=1e-8 * scale)


def _printed_rows(out: str) -> dict[str, str]:
    """The printed table's rows by structure label."""
    rows = {}
    for line in out.splitlines():
        cells = [c.strip() for c in line.strip("│┃ ").split("│")]
        if cells and cells[0].startswith("(") and cells[0].endswith(")"):
            rows[cells[0]] = line
    return rows


def test_identify_command_writes_orders_model_and_figures(tmp_path, capsys):
    assert main(["identify", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    model = json.loads((tmp_path / "model.json").read_text())
    # The chosen structure is always in the printed table, marked, with the criteria's
    # minima, even when it is not among the best by mean FIT (the step's chosen one is not).
    rows, meta = _printed_rows(printed), model["meta"]
    assert "chosen" in rows[meta["structure"]]
    assert "FPE minimum" in rows[meta["fpe_min"]]
    assert "nAIC minimum" in rows[meta["naic_min"]]
    assert "identified on the bundled 48 h alone" in printed and "--warmup 24" in printed
    assert meta["warmup"] == {"hours": 0.0, "weather": "none"}
    for key in ("sample_time", "orders", "fit_test_pct", "A", "B", "E", "C", "D"):
        assert key in model
    assert model["sample_time"] == 600.0
    assert set(model["orders"]) == set(OUTPUTS)
    system, _ = load_model(tmp_path / "model.json")
    assert system.output_names == OUTPUTS
    rows = (tmp_path / "orders.csv").read_text().strip().splitlines()
    assert len(rows) - 1 == 5 * 48  # every output x structure
    for name in ("data", "criteria", "predictions"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000


@pytest.mark.xdist_group("default_benchmark")  # its readers on one worker: it runs once
def test_identify_with_the_benchmarks_warmup_chooses_as_the_benchmark(
    default_benchmark, tmp_path, capsys
):
    # The benchmark identifies on its plant (the 24 h warm-up and the 48 h); hvaclab identify
    # --warmup 24 runs on the same plant and chooses the same structure, and each output names
    # the difference with the other's default.
    assert main(["identify", "--warmup", "24", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    meta = json.loads((tmp_path / "model.json").read_text())["meta"]
    bench = default_benchmark.identification
    assert meta["structure"] == bench.selected.label
    assert meta["designed_on"]["hash"] == default_benchmark.plant["hash"]
    assert "the plant hvaclab benchmark identifies on" in printed
    note = default_benchmark.identification_note()
    assert f"ARX{bench.selected.label} on the plant's 72 h" in note
    assert "hvaclab identify runs on the bundled 48 h alone (--warmup 24: this one)" in note


def test_a_long_runs_identification_note_names_the_experiments_14_days():
    # A season's experiment runs over the plant's first 14 days (design.experiments.MAX_HOURS),
    # not the whole season: the note says so.
    from types import SimpleNamespace

    from hvaclab import Scenario
    from hvaclab.bench.benchmark import BenchmarkResult
    from hvaclab.weather import load_weather

    source = load_weather("tirana-year")
    scenario = Scenario(source.select("06-01", 30 * 24.0), warmup_source=source)
    ident = SimpleNamespace(signal="step", selected=SimpleNamespace(label="(2,4,0)"))
    result = SimpleNamespace(identification=ident, weather=scenario.weather,
                             warmup_hours=24.0, scenario=scenario)  # fmt: skip
    note = BenchmarkResult.identification_note(result)
    assert note == (
        "identification (step excitation): ARX(2,4,0) on the plant's first 336 h, the 24 h "
        "warm-up and the period's first 312 h"
    )


@pytest.mark.parametrize(
    "args",
    [["--signal", "chirp"], ["--train-fraction", "1.5"], ["--sample-time", "0"],
     ["--sample-time", "605"], ["--estimator", "pem"], ["--warmup", "-1"],
     ["--warmup", "2.5"]],
)  # fmt: skip
def test_identify_bad_options_are_one_error_line(args, tmp_path, capsys):
    status = main(["identify", *args, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_BAD_INPUT
    assert len(err) == 1 and err[0].startswith("error: ")
    assert not (tmp_path / "o").exists()


def test_output_error_identification_on_multilevel_data():
    # Output error fits what the order search scores (the simulation). On multi-level data it
    # simulates the test part about as well as ARX or better, never fits the estimation part
    # worse, and the result records which estimator made it. (On the study's single step it
    # generalises worse: docs/identification.md.)
    data = design.run_excitation(Plant(), "multilevel", 600.0, seed=0)
    grid = {"na": [3, 4], "nb": [3, 4], "nk": [0, 1]}
    arx = identify(data, signal="multilevel", **grid)
    oe = identify(data, signal="multilevel", estimator="oe", **grid)
    assert oe.estimator == "oe" and oe.meta()["estimator"] == "oe"
    assert all(type(m).__name__ == "OutputErrorModel" for m in oe.models.values())
    assert all(m.loss_ <= m.arx_loss_ for m in oe.models.values())
    for name in ("temp_in", "power_elec"):
        assert oe.fit_test_pct[name] > arx.fit_test_pct[name] - 1.0


def test_identification_experiments_stop_after_14_days():
    """On a season the design stage's excitation runs over the first MAX_HOURS only."""
    import pandas as pd

    from hvaclab.design.experiments import MAX_HOURS, run_excitation
    from hvaclab.plant.plant import Plant
    from hvaclab.weather import load_weather

    two_days = load_weather("tirana-2023-07")
    # The bundled 48 h repeated ten times: 20 days, longer than the experiment's limit.
    data = pd.concat(
        [two_days.data.iloc[:-1].set_axis(two_days.data.index[:-1] + pd.Timedelta(days=2 * i))
         for i in range(10)]
    )  # fmt: skip
    weather = dataclasses.replace(two_days, data=data, name="repeated")
    plant = Plant(weather=weather, dt=60.0)
    assert plant.n_steps * plant.dt > MAX_HOURS * 3600.0
    sampled = run_excitation(plant, "multilevel", 600.0)
    assert len(sampled) == MAX_HOURS * 3600.0 / 600.0
    assert sampled.index[-1] == MAX_HOURS * 3600.0 - 600.0
