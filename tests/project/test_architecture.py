"""The wiring: the registry says what a controller needs, one closed loop serves every
interface, model-based controllers are designed on the plant they run on."""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hvaclab import Scenario, design
from hvaclab.cli import main
from hvaclab.control import make, reference_id, registered, spec
from hvaclab.errors import ConfigError
from hvaclab.plant.plant import Plant
from hvaclab.sim import ClosedLoop, PerfectForecast, run_closed_loop
from hvaclab.units import COLUMN_UNITS

SRC = Path(__file__).resolve().parents[2] / "src" / "hvaclab"
DOCS = Path(__file__).resolve().parents[2] / "docs"


# --- no controller picked out by its id outside the registry ---------------------------------


def _docstrings(tree: ast.AST) -> set[int]:
    """ids of the docstring nodes (documentation may name controllers; logic may not)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                out.add(id(body[0].value))
    return out


def id_references(path: Path, ids) -> list[str]:
    """
    Places in a module that pick controllers out by their ids: a string literal that is an id
    or quotes one (TOML, JSON), or a fragment of one tested with ``startswith``, ``endswith``
    or ``in`` (``cid.startswith("pi-")``, ``"economic" in cid``). Docstrings are left out.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docs = _docstrings(tree)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            text = node.value
            if text in ids or any(f'"{i}"' in text or f"'{i}'" in text for i in ids):
                found.append(f"{path.name}:{node.lineno}: {text[:60]!r}")
        fragments = []
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            if node.func.attr in ("startswith", "endswith", "removeprefix", "removesuffix"):
                fragments = [a.value for a in node.args if isinstance(a, ast.Constant)]
        if isinstance(node, ast.Compare) and any(
            isinstance(op, ast.In | ast.NotIn) for op in node.ops
        ):
            fragments = [node.left.value] if isinstance(node.left, ast.Constant) else []
        for fragment in fragments:
            if isinstance(fragment, str) and fragment and any(fragment in i for i in ids):
                found.append(f"{path.name}:{node.lineno}: tests an id fragment {fragment!r}")
    return found


#: Packages and modules that must not pick controllers out by id (the registry's job).
SCANNED = ("bench", "sim", "interfaces", "hardware", "report", "design", "cli")


def test_no_controller_id_appears_outside_the_registry():
    ids = registered()
    paths = [
        p
        for name in SCANNED
        for p in (sorted((SRC / name).rglob("*.py")) if (SRC / name).is_dir() else [SRC / name])
    ]
    assert len(paths) > 20  # the scan reads the modules it claims to
    found = [hit for path in paths for hit in id_references(path, ids)]
    assert not found, "controller ids outside the registry:\n" + "\n".join(found)


def test_the_scan_would_catch_an_id(tmp_path):
    # The test above must be able to fail: the same scan on modules that do what it forbids.
    ids = registered()
    cases = {
        "literal": 'def f(cid):\n    return cid == "mpc-gradient"\n',
        "prefix": 'def f(cid):\n    return cid.startswith("pi-")\n',
        "fragment": 'def f(cid):\n    return "economic" in cid\n',
        "toml": 'TOML = """controllers = ["on-off"]"""\n',
    }
    for name, code in cases.items():
        module = tmp_path / f"{name}.py"
        module.write_text(code, encoding="utf-8")
        assert id_references(module, ids), name
    clean = tmp_path / "clean.py"
    clean.write_text('"""Docs may say "mpc"."""\nX = "mpc_model"\n', encoding="utf-8")
    assert id_references(clean, ids) == []


# --- the registry says what each controller needs ---------------------------------------------


def test_every_spec_names_a_known_design_or_none():
    for cid in registered():
        name = spec(cid).design
        assert name is None or name in design.DESIGNS, cid


def test_a_model_based_controller_without_its_design_is_a_config_error_naming_it():
    for cid in registered():
        name = spec(cid).design
        if name is None:
            continue
        with pytest.raises(ConfigError, match=rf"hvaclab\.design\.{name}"):
            make(cid)


def test_a_model_free_controller_refuses_a_design():
    with pytest.raises(ConfigError, match="model-free"):
        make(reference_id(), design=object())


def _two_state_model(**fields):
    from hvaclab.model import StateSpaceModel

    return StateSpaceModel(
        A=[[0.80, 0.15], [0.02, 0.97]], B=[[-1.2], [0.0]], E=[[0.05], [0.01]], C=[[1.0, 0.0]],
        D=[[0.0]], F=[[0.0]], sample_time=600.0, input_names=("speed",),
        disturbance_names=("temp_out",), output_names=("temp_in",), output_units=("°C",),
        **fields,
    )  # fmt: skip


def test_the_context_reaches_the_model_based_controllers():
    from hvaclab.comfort import ComfortBand

    band = ComfortBand(23.0, 26.0)
    for cid in registered():
        if spec(cid).design != "mpc_model":
            continue
        controller = make(cid, design=_two_state_model(), band=band, command_min=0.3)
        mpc = getattr(controller, "inner", controller)
        assert mpc.settings.mv_min == 0.3, cid  # the unit's smallest command
        assert mpc.settings.band == band, cid
        if controller is not mpc:  # the gradient rule uses the same band's upper limit
            assert controller.band == band, cid
        # Without the context: the smallest command the model records, and the study's band.
        recorded = _two_state_model(input_min=(0.35,))
        plain = make(cid, design=recorded)
        plain = getattr(plain, "inner", plain)
        assert plain.settings.mv_min == 0.35 and plain.settings.band.upper == 27.0, cid
        # A model that records none, and no context: an error, never a default unit's.
        with pytest.raises(ConfigError, match=r"mv_min=.*hvaclab\.design\.build"):
            make(cid, design=_two_state_model())


def test_the_runs_context_is_not_a_controller_setting(tmp_path):
    from hvaclab.bench.config import load_config
    from hvaclab.control.registry import check_settings

    cid = reference_id()
    for name, where in (("command_min", r"\[heat_pump\]"), ("band", r"\[comfort\]")):
        with pytest.raises(ConfigError, match=f"the run's, not a controller's setting.*{where}"):
            check_settings(cid, {name: 0.4})
        # What used to end in a TypeError after the designs had run.
        with pytest.raises(ConfigError, match="not a controller's setting"):
            design.build(cid, Plant(), {name: 0.4})
    path = tmp_path / "c.toml"
    path.write_text(f"[controllers.{cid}]\ncommand_min = 0.4\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="heat_pump"):
        load_config(path)


def test_the_context_reaches_only_the_controllers_that_take_it():
    from hvaclab.comfort import ComfortBand

    band = ComfortBand(23.0, 26.0)
    for cid in registered():
        s = spec(cid)
        if s.design is not None:
            continue
        controller = make(cid, band=band, command_min=0.3)
        inner = getattr(controller, "inner", controller)
        if "command_min" in s.uses:
            assert inner.command_min == 0.3, cid
        if "band" in s.uses:
            assert inner.band == band, cid
        else:
            assert not hasattr(inner, "band"), cid
        if "command_min" not in s.uses:
            assert not hasattr(inner, "command_min"), cid


# --- one closed loop: the service, the Gym env and run_closed_loop agree ----------------------


def _overrides(n_steps: int):
    """Every fourth 600 s step overridden: off, minimum, full, a middle value in turn."""
    values = (0.0, 0.23, 1.0, 0.6)
    return [values[(k // 4) % 4] if k % 4 == 3 else None for k in range(n_steps)]


def _forecast_reader_600(plant):
    # A controller that reads the forecast (the gradient rule looks one period ahead) and keeps
    # state (the PI's integrator), sampled at the Gym env's 600 s control step.
    return design.build("pi-variable-setpoint-gradient", plant, {"sample_time": 600.0})[0]


def _pi_600(plant):
    return design.build(reference_id(), plant, {"sample_time": 600.0})[0]


def test_the_service_the_gym_env_and_run_closed_loop_give_the_same_trajectory(short_plant):
    gym_env = pytest.importorskip("hvaclab.interfaces.gym")
    from hvaclab.interfaces.boptest.case import ResidentialCoolingCase

    plant = short_plant
    step = 600.0
    n = round(plant.n_steps * plant.dt / step)
    overrides = _overrides(n)

    # 1. run_closed_loop with the overrides as a function of time.
    reference = run_closed_loop(
        _forecast_reader_600(plant), plant, override=lambda t: overrides[round(t / step)]
    ).plant.timeseries

    # 2. The BOPTEST service, its baseline the same controller, the overrides as oveSpeed.
    case = ResidentialCoolingCase(plant, baseline=_forecast_reader_600(plant))
    case.set_step({"step": step})
    for u in overrides:
        body = {} if u is None else {"oveSpeed_u": u, "oveSpeed_activate": 1}
        case.advance(body)
    service = case.plant.result().timeseries

    # 3. The Gym env, the controller outside it: its command, or the override, as the action.
    env = gym_env.ResidentialCoolingEnv(weather=plant.weather, control_step=step)
    env.reset(options={"temp_in": plant.initial.temp_in})
    controller = _forecast_reader_600(plant)
    controller.reset(seed=0)
    forecasts = PerfectForecast(plant.weather)
    infos = []
    for u in overrides:
        observation = env.plant_observation()
        fc = forecasts(env.time, controller.sample_time, controller.horizon)
        command = controller.step(observation, fc)
        action = np.array([command if u is None else u], dtype=np.float64)
        infos.append(env.step(action)[4])

    per = round(step / plant.dt)
    for name in ("temp_in", "temp_mass", "power_elec", "command", "speed"):
        a = reference[name].to_numpy()
        np.testing.assert_allclose(service[name].to_numpy(), a, rtol=0, atol=1e-9, err_msg=name)
    # The Gym env reports each control step: the state at its end, its mean power, the command.
    ends = reference["temp_in"].to_numpy()[per::per]
    gym_temp = np.array([info["temp_in"] for info in infos])
    np.testing.assert_allclose(gym_temp[:-1], ends, rtol=0, atol=1e-9)
    mean_power = reference["power_elec"].to_numpy().reshape(n, -1).mean(axis=1)
    gym_power = np.array([info["power_elec"] for info in infos])
    np.testing.assert_allclose(gym_power, mean_power, rtol=1e-12, atol=1e-9)
    commands = reference["command"].to_numpy()[::per]
    np.testing.assert_allclose([info["command"] for info in infos], commands, rtol=0, atol=1e-9)
    # The overrides acted: the command is the override over every overridden period.
    per_period = reference["command"].to_numpy().reshape(n, -1)
    for k, u in enumerate(overrides):
        if u is not None:
            assert np.all(per_period[k] == u), k
    # And the forecast mattered: the gradient rule shut the unit down at least once.
    assert reference["command"].eq(0.0).any()


def test_the_service_with_its_60_s_baseline_equals_run_closed_loop(short_plant):
    # The service's baseline samples every 60 s inside each 600 s advance (its chunking); an
    # override holds for the whole advance.
    from hvaclab.interfaces.boptest.case import ResidentialCoolingCase

    plant, step = short_plant, 600.0
    n = round(plant.n_steps * plant.dt / step)
    overrides = _overrides(n)
    reference = run_closed_loop(
        design.build(reference_id(), plant)[0], plant, override=lambda t: overrides[int(t // step)]
    ).plant.timeseries
    case = ResidentialCoolingCase(plant)
    case.set_step({"step": step})
    for u in overrides:
        case.advance({} if u is None else {"oveSpeed_u": u, "oveSpeed_activate": 1})
    service = case.plant.result().timeseries
    for name in ("temp_in", "power_elec", "command"):
        np.testing.assert_allclose(
            service[name].to_numpy(), reference[name].to_numpy(), rtol=0, atol=1e-9
        )
    # Between overrides the 60 s baseline changed the command within an advance.
    commands = reference["command"].to_numpy().reshape(n, -1)
    free = [k for k, u in enumerate(overrides) if u is None]
    assert any(np.unique(commands[k]).size > 1 for k in free)


def test_closed_loop_advances_in_any_chunks_like_one_run(short_plant):
    whole = run_closed_loop(_pi_600(short_plant), short_plant).plant.timeseries
    loop = ClosedLoop(short_plant, _pi_600(short_plant))
    for seconds in (30.0, 600.0, 1234.0, 10.0, 7200.0):
        loop.advance(seconds)
    while not loop.done:
        loop.advance(3600.0)
    chunked = loop.result().plant.timeseries
    np.testing.assert_array_equal(chunked["temp_in"].to_numpy(), whole["temp_in"].to_numpy())


def test_a_loop_without_controller_needs_an_override(short_plant):
    loop = ClosedLoop(short_plant)
    with pytest.raises(ConfigError, match="override"):
        loop.advance(600.0)


# --- model-based controllers are designed on the plant they run on ----------------------------


def test_simulate_designs_the_mpc_on_the_simulated_plant(shared_weather_dir, tmp_path, capsys):
    epw = shared_weather_dir / "chicago.epw"
    out = tmp_path / "sim"
    args = ["simulate", "--controller", "mpc", "--weather", str(epw), "--start", "07-18"]
    # Without warm-up: the plant simulated is the 24 h period alone.
    assert main([*args, "--hours", "24", "--warmup", "0", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    record = summary["models"]["mpc_model"]
    assert record["designed_on_simulated_plant"] is True
    assert record["source"] == "designed"
    assert record["designed_on"]["weather"] == summary["weather"]
    # The model designed on Chicago is not the bundled Tirana plant's.
    from hvaclab.weather import load_weather

    chicago = Plant(weather=load_weather(str(epw), start="07-18", hours=24.0))
    tirana = Plant()
    a, b = design.mpc_model(chicago), design.mpc_model(tirana)
    assert record["designed_on"]["hash"] == design.plant_fingerprint(chicago)["hash"]
    assert record["designed_on"]["hash"] != design.plant_fingerprint(tirana)["hash"]
    assert a.A.shape != b.A.shape or not np.allclose(a.A, b.A)


def test_a_model_file_is_recorded_as_such(tmp_path):
    ident_out = tmp_path / "ident"
    assert main(["identify", "--signal", "prbs", "--out", str(ident_out)]) == 0
    out = tmp_path / "sim"
    model = ident_out / "model.json"
    args = ["simulate", "--controller", "mpc", "--model", str(model), "--hours", "12"]
    assert main([*args, "--out", str(out)]) == 0
    record = json.loads((out / "summary.json").read_text(encoding="utf-8"))["models"]
    # identify ran on the bundled 48 h; this run simulates its first 12 h: another plant.
    assert record["mpc_model"]["source"] == str(model)
    assert record["mpc_model"]["designed_on_simulated_plant"] is False


def test_model_for_a_model_free_controller_is_one_error_line(tmp_path, capsys):
    args = ["simulate", "--controller", reference_id(), "--model", str(tmp_path / "m.json")]
    assert main([*args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "model-free" in err[0]


# --- the core: one table of column units, the glossary agrees ---------------------------------


def test_every_column_unit_is_the_glossarys():
    text = (DOCS / "glossary.md").read_text(encoding="utf-8")
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 2 and cells[0].startswith("`") and cells[0].endswith("`"):
            for name in cells[0].split(","):
                rows.setdefault(name.strip().strip("`"), cells[1])
    missing = [n for n in COLUMN_UNITS if n not in rows]
    assert not missing, f"not in docs/glossary.md: {missing}"
    wrong = {n: (u, rows[n]) for n, u in COLUMN_UNITS.items() if rows[n] != u}
    assert not wrong, f"unit in code vs glossary: {wrong}"


def test_plant_columns_are_the_column_unit_table():
    from hvaclab.plant.result import COLUMNS

    plant = Plant()
    ts = plant.run(0.5).timeseries
    assert set(ts.columns) == set(COLUMNS) and COLUMNS is COLUMN_UNITS


# --- the design stage returns typed results ---------------------------------------------------


def test_build_runs_each_named_design_once_per_plant(short_plant, monkeypatch):
    ran = []
    real = design.records.DESIGNS.copy()
    for name, function in real.items():  # count the design runs
        monkeypatch.setitem(
            design.records.DESIGNS,
            name,
            lambda plant, _f=function, _n=name: ran.append(_n) or _f(plant),
        )
    design.clear_design_cache()
    built = {cid: design.build(cid, short_plant) for cid in registered()}
    named = {spec(c).design for c in registered()} - {None}
    assert sorted(ran) == sorted(named)  # controllers naming one design share it
    for cid, (controller, record) in built.items():
        assert controller.id == cid
        if spec(cid).design is None:
            assert record is None, cid
            continue
        assert record.name == spec(cid).design
        assert record.plant == design.plant_fingerprint(short_plant), cid
        assert math.isfinite(record.wall_time_s)
    # A plant built again from the same parts has the same fingerprint: no new design.
    again = Plant(short_plant.house, short_plant.heat_pump, short_plant.weather,
                  dt=short_plant.dt)  # fmt: skip
    design.build("mpc", again)
    assert sorted(ran) == sorted(named)
    design.clear_design_cache()


def test_kpis_json_records_where_each_model_was_designed():
    from hvaclab.bench.benchmark import run_benchmark
    from hvaclab.report.files import benchmark_payload
    from hvaclab.weather import tirana_2023_07

    weather = tirana_2023_07().select(hours=6.0)
    result = run_benchmark(Scenario(weather), controllers=("mpc", reference_id()))
    payload = benchmark_payload(result, wall_time=0.0)
    record = payload["models"]["mpc_model"]
    assert record["designed_on_simulated_plant"] is True
    assert record["controllers"] == ["mpc"]
    assert record["designed_on"] == payload["plant"]
    # The plant simulated, and designed on: the 6 h period after its 24 h warm-up.
    assert payload["plant"]["hours"] == pytest.approx(6.0 + payload["warmup"]["hours"])
    assert payload["warmup"] == {
        "hours": 24.0,
        "weather": "first day repeated",
        "note": "run with each controller before the period, left out of the KPIs",
    }
    json.dumps(payload, default=str)  # serialisable as kpis.json


def test_simulate_runs_the_mpc_designed_on_its_own_plant(tmp_path):
    # A bundled climate other than Tirana (never skipped): the command's run equals an MPC
    # built from a model designed on that plant, and its record says so.
    from hvaclab.weather import load_weather

    out = tmp_path / "sim"
    args = ["simulate", "--controller", "mpc", "--weather", "hot-dry", "--hours", "24",
            "--warmup", "0"]  # fmt: skip
    assert main([*args, "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    plant = Plant(weather=load_weather("hot-dry", hours=24.0))
    model = design.mpc_model(plant)
    # Without command_min the MPC takes the model's smallest command: the plant's unit's.
    expected = run_closed_loop(make("mpc", design=model), plant).plant.summary()
    assert summary["energy_elec"] == pytest.approx(expected["energy_elec"], rel=1e-12)
    record = summary["models"]["mpc_model"]
    assert record["designed_on"]["hash"] == design.plant_fingerprint(plant)["hash"]
    assert record["designed_on"]["hash"] != design.plant_fingerprint(Plant())["hash"]
    assert record["designed_on_simulated_plant"] is True


def test_setting_values_are_checked_before_any_design_runs():
    from hvaclab.control.registry import check_settings

    for cid, settings, match in (
        ("mpc", {"allow_unstable": "yes"}, "allow_unstable"),
        ("mpc-gradient", {"prediction_horizon": 0}, "prediction_horizon"),
        ("mpc-economic", {"margin": -1.0}, "margin"),
    ):
        with pytest.raises(ConfigError, match=match):
            check_settings(cid, settings)
    check_settings("mpc", {"weight_mv": 5.0})  # a good value passes
