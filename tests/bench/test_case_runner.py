"""One scenario, one case runner: every path that runs a controller builds it through
``hvaclab.design.build`` and gives the same run of the same scenario."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import hvaclab
from hvaclab import Scenario, run_case
from hvaclab.bench.benchmark import run_benchmark
from hvaclab.bench.cases import Case, WeatherSpec
from hvaclab.bench.kpis import TIMING_KPIS
from hvaclab.bench.sweep import clear_plant_cache, identify_models, run_sweep_case
from hvaclab.cli import main
from hvaclab.control import reference_id
from hvaclab.design import builder as build_module
from hvaclab.errors import ConfigError
from hvaclab.hardware.runtime import build_controllers
from hvaclab.interfaces.boptest.case import ResidentialCoolingCase
from hvaclab.sim import ClosedLoop
from hvaclab.weather import load_weather

SRC = Path(__file__).resolve().parents[2] / "src" / "hvaclab"
#: A model-based controller (its design made on the scenario's plant) and the reference.
IDS = ("mpc", reference_id())
#: Columns a run is compared on (the plant's own, at every 10 s step).
COLUMNS = ("temp_in", "temp_mass", "hum_ratio_in", "power_elec", "command", "speed")


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    """12 h of the bundled profile after a 6 h warm-up: what a sweep case of it runs."""
    source = load_weather("tirana-2023-07")
    return Scenario(source.select(None, 12.0), warmup_hours=6.0, warmup_source=source)


@pytest.fixture
def built(monkeypatch) -> list[str]:
    """The ids of the controllers built through hvaclab.design.build (the one place that
    calls the registry's make)."""
    calls: list[str] = []
    real = build_module.make

    def counting(controller_id, **kwargs):
        calls.append(controller_id)
        return real(controller_id, **kwargs)

    monkeypatch.setattr(build_module, "make", counting)
    return calls


@pytest.fixture(scope="module")
def cases(scenario) -> dict[str, hvaclab.CaseResult]:
    """The reference: run_case on the scenario."""
    return {cid: run_case(scenario, cid) for cid in IDS}


def _same_run(a: pd.DataFrame, b: pd.DataFrame, what: str) -> None:
    assert len(a) == len(b), what
    for name in COLUMNS:
        np.testing.assert_allclose(b[name].to_numpy(), a[name].to_numpy(), rtol=0, atol=1e-9,
                                   err_msg=f"{what}: {name}")  # fmt: skip


def _same_kpis(a: dict, b: dict, what: str) -> None:
    for key, value in a.items():
        if key in TIMING_KPIS:
            continue  # the computer's, not the run's
        got = float("nan") if b[key] is None else b[key]  # JSON writes NaN as null
        assert got == pytest.approx(value, rel=1e-12, abs=1e-12, nan_ok=True), (what, key)


def test_the_benchmark_runs_the_cases(scenario, cases, built):
    result = run_benchmark(scenario, IDS)
    # The controllers, and the end-state run-outs' two common controllers (the reference, and
    # the same held lower; built once).
    assert sorted(built) == sorted([*IDS, reference_id(), reference_id()])
    for cid in IDS:
        _same_run(cases[cid].run.plant.timeseries, result.runs[cid].plant.timeseries, cid)
        _same_kpis(cases[cid].kpis.to_dict(), result.kpis[cid].to_dict(), cid)
    assert result.designs["mpc_model"].plant == scenario.plant_fingerprint()


def test_a_sweep_case_is_the_scenario_and_one_controller(scenario, cases, built):
    clear_plant_cache()
    for cid in IDS:
        case = Case(WeatherSpec(name="tirana-2023-07", hours=12.0), controller=cid,
                    warmup_hours=6.0)  # fmt: skip
        assert case.scenario().fingerprint() == scenario.fingerprint()
        designs = identify_models(case, case.models_needed)
        record = run_sweep_case(case, designs, timeseries=True)
        assert record["status"] == "done", record["error"]
        _same_kpis(cases[cid].kpis.to_dict(), record["kpis"], cid)
        _same_run(cases[cid].test_run.plant.timeseries, record["timeseries"], cid)
    assert sorted(built) == sorted(IDS)


def test_simulate_runs_the_case(scenario, cases, built, tmp_path):
    import json

    from hvaclab import io

    for cid in IDS:
        out = tmp_path / cid
        code = main(["simulate", "--controller", cid, "--hours", "12", "--warmup", "6",
                     "--out", str(out)])  # fmt: skip
        assert code in (0, None)
        # The case's series written as simulate writes its own (rounded per column).
        io.write_frame_csv(tmp_path / f"{cid}-case.csv", cases[cid].to_pandas())
        expected = pd.read_csv(tmp_path / f"{cid}-case.csv")
        _same_run(expected, pd.read_csv(out / "timeseries.csv"), cid)
        summary = json.loads((out / "summary.json").read_text())
        _same_kpis(cases[cid].kpis.to_dict(), summary["kpis"], cid)
    assert sorted(built) == sorted(IDS)


def test_the_service_runs_the_reference_case(scenario, cases, built):
    cid = reference_id()
    service = ResidentialCoolingCase(scenario.plant())  # its baseline: the reference
    assert built == [cid]
    service.set_step({"step": 3600.0})
    while not service.loop.done:
        service.advance({})
    _same_run(cases[cid].run.plant.timeseries, service.plant.result().timeseries, "service")


def test_the_hardware_runtime_builds_the_same_controllers(scenario, cases, built):
    plant = scenario.plant()
    controllers, designs = build_controllers(IDS, plant, scenario.band)
    assert sorted(built) == sorted(IDS)
    assert designs["mpc_model"].plant == scenario.plant_fingerprint()
    for cid, controller in controllers.items():
        run = ClosedLoop(plant, controller, scenario.provider(), seed=scenario.seed).run()
        _same_run(cases[cid].run.plant.timeseries, run.plant.timeseries, f"runtime {cid}")


def test_designs_are_cached_by_plant_fingerprint(scenario):
    first = run_case(scenario, "mpc").design
    again = run_case(scenario.replace(seed=3), "mpc").design  # the same plant, another seed
    assert again is first
    other = run_case(scenario.replace(warmup_hours=0.0), "mpc").design  # another plant
    assert other is not first and other.plant["hash"] != first.plant["hash"]


def test_a_scenario_checks_its_fields():
    with pytest.raises(ConfigError, match="dt"):
        Scenario(dt=7.0)  # 48 h is 24685.7 steps of 7 s: not a whole number
    with pytest.raises(ConfigError, match="warm-up"):
        Scenario(warmup_hours=1.5)
    with pytest.raises(ConfigError, match="house must be a HouseParams"):
        Scenario(house={"floor_area": 100.0})
    with pytest.raises(ConfigError, match="unknown forecast"):
        hvaclab.ForecastSpec.parse("oracle")
    assert hvaclab.ForecastSpec.parse("noisy:0.5") == hvaclab.ForecastSpec("noisy", 0.5)
    assert hvaclab.ForecastSpec.parse("noisy:0.5").label == "noisy:0.5"
    assert math.isclose(Scenario().warmup_seconds, 86400.0)


def _calls_of(name: str, path: Path) -> list[int]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [node.lineno for node in ast.walk(tree) if isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name) and node.func.id == name]  # fmt: skip


def test_only_the_design_stage_builds_registered_controllers():
    """The registry's make() is called in hvaclab.design.build only: no second copy of
    "design a controller's models, build it" anywhere in the package."""
    callers = {}
    for path in SRC.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        if "import make" not in text and "make," not in text:
            continue
        lines = _calls_of("make", path)
        if lines:
            callers[str(path.relative_to(SRC))] = lines
    assert set(callers) == {"design/builder.py"}, callers


def test_every_result_object_has_to_pandas_and_plot(cases):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hvaclab.bench.benchmark import BenchmarkResult
    from hvaclab.ident.pipeline import IdentificationResult
    from hvaclab.interfaces.boptest.client import BoptestRun
    from hvaclab.plant.result import PlantResult
    from hvaclab.sim import ClosedLoopResult

    for cls in (PlantResult, ClosedLoopResult, hvaclab.CaseResult, BenchmarkResult,
                IdentificationResult, BoptestRun):  # fmt: skip
        assert callable(getattr(cls, "to_pandas", None)), cls.__name__
        assert callable(getattr(cls, "plot", None)), cls.__name__
    case = cases[reference_id()]
    for result in (case, case.run, case.run.plant):
        frame = result.to_pandas()
        assert isinstance(frame, pd.DataFrame) and "temp_in" in frame and len(frame) > 0
        assert result.plot() is not None
        plt.close("all")
    series = case.kpis.to_pandas()
    assert series["energy_elec"] == case.kpis.energy_elec
    assert series.attrs["units"]["energy_elec"] == "kWh"
