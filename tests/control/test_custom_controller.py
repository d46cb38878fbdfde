"""docs/custom-controller.md: a controller of one's own, built on a small model, no plant."""

from __future__ import annotations

import dataclasses
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hvaclab.control import make, registered, unregister
from hvaclab.control.checks import CHECKS, check_controller
from hvaclab.errors import ConfigError
from hvaclab.model import StateSpaceModel

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "preview_thermostat.py"


def _load_example():
    spec = importlib.util.spec_from_file_location("preview_thermostat", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def example():
    module = _load_example()
    module.register_example()
    yield module
    unregister(module.SPEC.id)


@pytest.fixture
def two_state_model():
    """Air and mass of a house at 600 s: cooling lowers the air, the outdoors warms both."""
    return StateSpaceModel(
        A=[[0.80, 0.15], [0.02, 0.97]],
        B=[[-1.2], [0.0]],
        E=[[0.05], [0.01]],
        C=[[1.0, 0.0]],
        D=[[0.0]],
        F=[[0.0]],
        sample_time=600.0,
        input_names=("speed",),
        disturbance_names=("temp_out",),
        output_names=("temp_in",),
        output_units=("°C",),
    )


def test_the_example_builds_from_its_registry_entry_and_passes_every_check(
    example, two_state_model
):
    assert "preview-thermostat" in registered()
    # No plant: the checks drive it through a synthetic episode (milliseconds).
    controller = make("preview-thermostat", design=two_state_model, command_min=0.3)
    check_controller(controller, command_min=0.3)
    assert controller.command >= 0.3
    assert controller.info()["on"] in (0.0, 1.0)


def test_the_example_needs_its_design(example):
    with pytest.raises(ConfigError, match=r"hvaclab\.design\.mpc_model"):
        make("preview-thermostat")


def test_the_example_takes_its_smallest_command_from_the_model_or_the_run(
    example, two_state_model
):
    # A hand-made model records no input range: the command must be given.
    with pytest.raises(ConfigError, match=r"smallest running command: command_min=") as err:
        make("preview-thermostat", design=two_state_model)
    assert "hvaclab.design.build" in str(err.value)
    recorded = dataclasses.replace(two_state_model, input_min=(0.35,))
    assert make("preview-thermostat", design=recorded).command_min == 0.35
    given = make("preview-thermostat", design=recorded, command_min=0.3)
    assert given.command_min == 0.3  # the run's wins


def test_each_check_runs_alone_and_names_what_fails(two_state_model):
    module = _load_example()
    good = module.PreviewThermostat(two_state_model, command_min=0.3)
    for check in CHECKS.values():
        check(good)  # each usable alone

    class Infeasible(module.PreviewThermostat):
        def step(self, observation, forecast):
            return 0.1  # between off and the smallest running command

    with pytest.raises(AssertionError, match="expected a float in"):
        CHECKS["feasible_commands"](Infeasible(two_state_model, command_min=0.3))

    class Drifting(module.PreviewThermostat):
        def reset(self, *, seed=None):
            super().reset(seed=seed)
            self.setpoint += 1.0  # state that reset() does not restore

    with pytest.raises(AssertionError, match="not deterministic"):
        CHECKS["reset_determinism"](Drifting(two_state_model, command_min=0.3))

    class NaNInfo(module.PreviewThermostat):
        def info(self):
            return {"predicted": float("nan")}

    with pytest.raises(AssertionError, match="finite numbers"):
        CHECKS["finite_info"](NaNInfo(two_state_model, command_min=0.3))


def test_an_installed_package_registers_through_an_entry_point(monkeypatch):
    import importlib.metadata

    from hvaclab.control.registry import PLUGIN_GROUP, load_plugins

    monkeypatch.syspath_prepend(str(EXAMPLE.parent))
    points = [
        importlib.metadata.EntryPoint(
            "preview-thermostat", "preview_thermostat:register_example", PLUGIN_GROUP
        ),
        importlib.metadata.EntryPoint("broken", "no_such_module_here:register", PLUGIN_GROUP),
    ]
    monkeypatch.setattr(
        importlib.metadata, "entry_points", lambda group: points if group == PLUGIN_GROUP else []
    )
    with pytest.warns(RuntimeWarning, match="'broken'"):
        loaded = load_plugins()
    try:
        assert loaded == ["preview-thermostat"]
        assert "preview-thermostat" in registered()
    finally:
        unregister("preview-thermostat")
    assert "preview-thermostat" not in registered()


def _installed_plugin(tmp_path) -> dict:
    """An environment where the example is an installed package's entry point: a dist-info
    folder on the path (as pip writes it), the module beside it."""
    info = tmp_path / "preview_thermostat_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: preview-thermostat-plugin\nVersion: 0.1\n"
    )
    (info / "entry_points.txt").write_text(
        "[hvaclab.controllers]\npreview-thermostat = preview_thermostat:register_example\n"
    )
    import os

    path = os.pathsep.join([str(tmp_path), str(EXAMPLE.parent), *sys.path])
    return {**os.environ, "PYTHONPATH": path}


@pytest.mark.parametrize(
    "first",
    ["import preview_thermostat", "import hvaclab.control", "from hvaclab.control import spec"],
)
def test_a_plugin_registers_whatever_is_imported_first(tmp_path, first):
    # A plugin's tests usually import the plugin first, which imports hvaclab.control: its
    # entry point is resolved when the registry is first asked, never mid-import (no
    # circular import, no "unknown controller").
    code = (
        "import warnings\n"
        "warnings.simplefilter('error')\n"  # a plugin that failed to load warns
        f"{first}\n"
        "from hvaclab.control import make, registered\n"
        "assert 'preview-thermostat' in registered(), registered()\n"
        "assert registered()[:2] == ('on-off', 'pi-hysteresis')\n"  # the built-ins first
        "from hvaclab.control.registry import spec\n"
        "print(spec('preview-thermostat').design)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=_installed_plugin(tmp_path))  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "mpc_model"


def test_the_command_line_lists_an_installed_plugin(tmp_path):
    code = "import sys; from hvaclab.cli import main; sys.exit(main(['simulate', '--list']))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=_installed_plugin(tmp_path))  # fmt: skip
    assert done.returncode == 0, done.stderr
    ids = [line.split()[0] for line in done.stdout.splitlines()]
    assert ids[-1] == "preview-thermostat" and len(ids) == len(registered()) + 1
    assert "one-period-ahead" in done.stdout.splitlines()[-1]  # its summary


def test_the_example_runs_in_closed_loop_on_a_model_designed_on_the_plant(example):
    from hvaclab import design
    from hvaclab.plant.plant import Plant
    from hvaclab.sim import run_closed_loop
    from hvaclab.weather import tirana_2023_07

    plant = Plant(weather=tirana_2023_07().select(hours=12.0))
    controller, _ = design.build("preview-thermostat", plant)
    assert controller.command_min == plant.heat_pump.command_min
    run = run_closed_loop(controller, plant)
    ts = run.plant.timeseries
    # It cools (the unit runs at its command) and holds the house near its set-point band.
    assert set(np.unique(ts["command"])) <= {0.0, controller.command}
    assert ts["running"].any() and ts["temp_in"].iloc[-360:].max() < 27.5
    assert len(run.controller_log) == 12 * 6  # one call per 600 s, the model's period


def test_check_attributes_names_what_is_missing(two_state_model):
    module = _load_example()

    class Nameless(module.PreviewThermostat):
        id = ""

    with pytest.raises(AssertionError, match="id must be a non-empty string"):
        CHECKS["attributes"](Nameless(two_state_model, command_min=0.3))
    bad = module.PreviewThermostat(two_state_model, command_min=0.3)
    bad.horizon = 0
    with pytest.raises(AssertionError, match="horizon must be a positive integer"):
        check_controller(bad)
