"""The identification study on the plant: excitation, pipeline, and ``hvaclab identify``."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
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


@pytest.mark.parametrize("signal", ["step", "steps", "prbs", "multilevel"])
def test_excitation_signals_are_feasible_commands_switching_on_the_sample_grid(signal):
    u = excitation(signal, 288, 600.0, seed=4, command_min=COMMAND_MIN)
    assert u.shape == (288,)
    assert np.all((u == 0.0) | ((u >= 0.23) & (u <= 1.0)))
    if signal in ("step", "steps"):
        assert set(np.unique(u)) == {0.23, 1.0}
    else:
        assert len(np.unique(u)) >= 2
    with pytest.raises(ConfigError, match="unknown excitation"):
        excitation("sine", 10, 600.0, command_min=COMMAND_MIN)


def test_steps_are_the_studys_step_repeated():
    # Minimum speed for 6 h, full speed for 6 h, and so on: the first 12 h are the study's
    # step; a record shorter than 48 h gets holds of an eighth of it.
    u = excitation("steps", 288, 600.0, command_min=COMMAND_MIN)
    step = excitation("step", 288, 600.0, command_min=COMMAND_MIN)
    np.testing.assert_array_equal(u[:72], step[:72])
    changes = np.flatnonzero(np.diff(u)) + 1
    np.testing.assert_array_equal(changes, np.arange(36, 288, 36))
    short = excitation("steps", 96, 600.0, command_min=COMMAND_MIN)  # 16 h
    np.testing.assert_array_equal(np.flatnonzero(np.diff(short)) + 1, np.arange(12, 96, 12))
    assert short[0] == COMMAND_MIN


def test_identification_data_sampling_convention():
    data = design.run_excitation(Plant(), "prbs", 600.0, seed=1)
    assert list(data.columns) == ["speed", "temp_out", *OUTPUTS]
    assert len(data) == 288
    np.testing.assert_allclose(np.diff(data.index.to_numpy()), 600.0)
    with pytest.raises(ConfigError, match="multiple of the plant step"):
        design.run_excitation(Plant(), "step", 605.0)


@pytest.fixture(scope="module")
def study():
    # The protocol: the study's full-amplitude step repeated every 6 h, 600 s, 70/30, powers
    # averaged over each sample, the structure chosen by cross-validation with a margin.
    return design.identification(Plant())


def test_the_protocol_reaches_the_studys_mean_fit_with_a_stable_model(study):
    # The study's Table 2: ARX(2,2,0) with a mean simulation FIT of 87.22 % on the test part,
    # above 90 % for the indoor temperature and the electrical power (seed section 3.2).
    assert study.signal == "steps"
    assert set(study.fit_test_pct) == set(OUTPUTS)
    assert all(p < 1.0 for p in study.pole_max().values())
    assert study.system.is_stable()
    fit = study.fit_test_pct
    assert np.mean(list(fit.values())) >= 87.22
    assert fit["temp_in"] >= 90.0
    # The electrical power falls short of 90 %: its sensitivity to the outdoor temperature
    # grows with the speed, which no model linear in both can follow (docs/identification.md).
    assert 80.0 <= fit["power_elec"] < 90.0
    assert study.meta()["selection"] == {"criterion": "fit_cv", "folds": 5, "fit_tolerance": 1.0}
    # Its test part holds steps both ways, as its estimation part does.
    assert set(study.data["speed"].iloc[study.n_train :]) == {COMMAND_MIN, 1.0}


def test_the_studys_single_step_leaves_its_test_part_at_one_command():
    # The study's protocol as it was: one step, first-step powers, chosen on the test part.
    step = design.identification(Plant(), "step", power_average=False, folds=0, fit_tolerance=0.0)
    test = step.data.iloc[step.n_train :]
    assert test["speed"].nunique() == 1  # the test part checks no response to the command
    assert np.mean(list(step.fit_test_pct.values())) < 70.0
    assert step.system.is_stable()
    # Only structures with an unstable model of some output reach the study's claim (above
    # 90 % for both the indoor temperature and the electrical power).
    table = step.table
    claim = table[table["output"].isin(["temp_in", "power_elec"])].groupby(["na", "nb", "nk"])
    score = claim["fit_sim_test"].min()
    meets = score >= 90.0
    stable = table.groupby(["na", "nb", "nk"])["stable"].all()
    # The structure that comes nearest to the claim has an unstable model of some output.
    assert not (meets & stable).any() and not stable[score.idxmax()]


def test_near_identical_data_give_the_same_structure():
    # On the single step, a relative perturbation of 1e-4 of the outputs moves the test FIT of
    # the larger structures by tens of points: chosen on the test part alone, the structure
    # swings. Cross-validated with a margin, it does not; nor between two PRBS seeds.
    plant = Plant()
    data = design.run_excitation(plant, "step", power_average=True)
    rng = np.random.default_rng(1)
    variants = [data]
    for _ in range(2):
        noisy = data.copy()
        for name in OUTPUTS:
            noisy[name] = noisy[name] * (1.0 + 1e-4 * rng.standard_normal(len(noisy)))
        variants.append(noisy)
    on_test = {identify(d, signal="step", folds=0, fit_tolerance=0.0).selected for d in variants}
    assert len(on_test) > 1
    chosen = {identify(d, signal="step").selected.label for d in variants}
    assert chosen == {"(3,3,0)"}
    seeds = {design.identification(plant, "prbs", seed=s).selected.label for s in (0, 1)}
    assert seeds == {"(3,3,0)"}


def test_first_step_powers_lag_a_command_change_and_the_means_do_not():
    # At the first step (sample 36) the speed ramps for a minute and the coils lag by 60-90 s:
    # the plant's first 10 s step after the change shows a sixth of the electrical power's
    # change and 1-2 % of the coils'; the mean over the sample 85-95 %.
    plant = Plant()
    first = design.run_excitation(plant, "steps")
    mean = design.run_excitation(plant, "steps", power_average=True)
    for name in ("power_elec", "power_cool", "power_cond"):
        for data, low, high in ((first, 0.0, 0.2), (mean, 0.8, 1.0)):
            y = data[name].to_numpy()
            assert low < (y[36] - y[35]) / (y[37] - y[35]) < high, name


def test_a_warm_up_is_run_but_not_recorded():
    plant = Plant()
    full = design.run_excitation(plant, "steps")
    tail = design.run_excitation(plant, "steps", warmup=6 * 3600.0)
    pd.testing.assert_frame_equal(tail, full.iloc[36:])
    with pytest.raises(ConfigError, match="whole number of 600 s samples"):
        design.run_excitation(plant, "steps", warmup=100.0)
    with pytest.raises(ConfigError, match="leaves less than 6 h"):
        design.run_excitation(plant, "steps", warmup=45 * 3600.0)


def test_a_heating_experiment_reuses_the_protocol():
    # The same excitation in heat mode on a winter day, recording the heating power.
    from hvaclab.weather import load_weather

    plant = Plant(weather=load_weather("tirana-year", start="01-10", hours=24))
    outputs = ("temp_in", "power_elec", "power_heat")
    data = design.run_excitation(plant, "steps", mode="heat", outputs=outputs, power_average=True)
    assert list(data.columns) == ["speed", "temp_out", *outputs]
    full, low = (data.loc[data["speed"] == v, "power_heat"].mean() for v in (1.0, COMMAND_MIN))
    assert full > 2.0 * low > 0.0
    result = identify(data, signal="steps", outputs=outputs)
    assert set(result.fit_test_pct) == set(outputs) and result.system.is_stable()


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
    # The benchmark identifies on its plant's 48 h after the 24 h warm-up; hvaclab identify
    # --warmup 24 runs on the same plant and chooses the same structure, and each output names
    # the difference with the other's default.
    assert main(["identify", "--warmup", "24", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    meta = json.loads((tmp_path / "model.json").read_text())["meta"]
    bench = default_benchmark.identification
    assert meta["structure"] == bench.selected.label
    assert meta["designed_on"]["hash"] == default_benchmark.plant["hash"]
    assert "as hvaclab benchmark identifies" in printed
    note = default_benchmark.identification_note()
    assert f"ARX{bench.selected.label} on the plant's 48 h after its 24 h warm-up" in note
    assert "hvaclab identify runs on the bundled 48 h without it (--warmup 24: this one)" in note


def test_a_long_runs_identification_note_names_the_experiments_14_days():
    # A season's experiment runs over the plant's first 14 days (design.experiments.MAX_HOURS),
    # not the whole season: the note says so.
    from types import SimpleNamespace

    from hvaclab import Scenario
    from hvaclab.bench.benchmark import BenchmarkResult
    from hvaclab.weather import load_weather

    source = load_weather("tirana-year")
    scenario = Scenario(source.select("06-01", 30 * 24.0), warmup_source=source)
    ident = SimpleNamespace(signal="steps", selected=SimpleNamespace(label="(3,3,0)"))
    result = SimpleNamespace(identification=ident, weather=scenario.weather, warmup_hours=24.0,
                             scenario=scenario, identification_stored=None)  # fmt: skip
    note = BenchmarkResult.identification_note(result)
    assert note == (
        "identification (steps excitation): ARX(3,3,0) on the plant's first 336 h after its "
        "24 h warm-up (run, not recorded)"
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
