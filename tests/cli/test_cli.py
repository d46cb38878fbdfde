"""The command line: files written, and bad input as one line ``error: ...`` with status 2."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pandas as pd
import pytest

from hvaclab.cli import EXIT_BAD_INPUT, main
from hvaclab.plant.result import COLUMNS


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """One successful 6 h run, shared by the tests that only read its files."""
    out = tmp_path_factory.mktemp("sim")
    status = main(["simulate", "--speed", "0.6", "--hours", "6", "--out", str(out)])
    assert status == 0
    return out


def test_simulate_writes_timeseries_summary_and_figure(finished_run):
    frame = pd.read_csv(finished_run / "timeseries.csv", index_col="time")
    assert list(frame.columns) == list(COLUMNS)
    assert len(frame) == 6 * 3600 // 10
    summary = json.loads((finished_run / "summary.json").read_text())
    assert summary["hours"] == pytest.approx(6.0)
    # The summary's energy is the integral of the written series (to the CSV's 6 digits).
    energy = frame["power_elec"].sum() * 10.0 / 3.6e6
    assert summary["energy_elec"] == pytest.approx(energy, rel=1e-5)
    assert (finished_run / "simulate.png").stat().st_size > 10_000


def _snapshot(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


BAD_INPUTS = {
    "command above 1": ["--speed", "1.5"],
    "command not a number": ["--speed", "fast"],
    "negative command": ["--speed", "-0.2"],
    "no command": [],
    "two commands": ["--speed", "0.5", "--speed-profile", "x.csv"],
    "missing weather file": ["--speed", "0.5", "--weather", "no/such/file.epw"],
    "unknown weather name": ["--speed", "0.5", "--weather", "atlantis"],
    "bad start date": ["--speed", "0.5", "--start", "13-45"],
    "zero hours": ["--speed", "0.5", "--hours", "0"],
    "too many hours": ["--speed", "0.5", "--hours", "100"],
    "zero time step": ["--speed", "0.5", "--dt", "0"],
    "time step not a number": ["--speed", "0.5", "--dt", "abc"],
    "unknown option": ["--speed", "0.5", "--colour", "red"],
    "missing profile": ["--speed-profile", "no-such-profile.csv"],
    "a mode the unit does not have": ["--speed", "0.5", "--mode", "dry"],
    "heating with a controller": ["--controller", "onoff", "--mode", "heat"],
    "missing unit file": ["--speed", "0.5", "--config", "no/such/unit.toml"],
}


def test_heating_with_a_cooling_only_unit_file_is_one_error_line(finished_run, tmp_path, capsys):
    unit = tmp_path / "unit.toml"
    unit.write_text("[heat_pump]\nreversible = false\n")
    out = tmp_path / "out"
    shutil.copytree(finished_run, out)
    before = _snapshot(out)
    capsys.readouterr()
    args = ["simulate", "--speed", "0.5", "--mode", "heat", "--config", str(unit)]
    status = main([*args, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_BAD_INPUT
    assert len(err) == 1 and err[0].startswith("error: ") and "reversible" in err[0]
    assert _snapshot(out) == before


def test_a_bad_source_file_is_one_error_line(tmp_path, capsys):
    bad = tmp_path / "unit.toml"
    bad.write_text("[source]\nid = 'x'\n[[unit]\n")  # not TOML
    status = main(["validate", "--source", str(bad), "--out", str(tmp_path / "v")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_BAD_INPUT
    assert len(err) == 1 and err[0].startswith("error: ") and "unit.toml" in err[0]
    assert not (tmp_path / "v").exists()


@pytest.mark.parametrize("args", BAD_INPUTS.values(), ids=BAD_INPUTS.keys())
def test_bad_input_is_one_error_line_status_2_and_leaves_results_intact(
    args, finished_run, tmp_path, capsys
):
    out = tmp_path / "out"
    shutil.copytree(finished_run, out)
    before = _snapshot(out)
    capsys.readouterr()
    status = main(["simulate", *args, "--out", str(out)])
    captured = capsys.readouterr()
    assert status == EXIT_BAD_INPUT
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "Traceback" not in captured.err + captured.out
    assert _snapshot(out) == before


BAD_PROFILES = {
    "no command column": "time,speed\n0,0.5\n",
    "command out of range": "time,command\n0,0.5\n600,1.4\n",
    "time not increasing": "time,command\n0,0.5\n600,0.6\n300,0.7\n",
    "not starting at zero": "time,command\n60,0.5\n",
    "not a number": "time,command\n0,abc\n",
    "empty": "",
}


@pytest.mark.parametrize("text", BAD_PROFILES.values(), ids=BAD_PROFILES.keys())
def test_bad_speed_profile_is_one_error_line(text, tmp_path, capsys):
    profile = tmp_path / "profile.csv"
    profile.write_text(text)
    status = main(["simulate", "--speed-profile", str(profile), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_BAD_INPUT
    assert len(err) == 1 and err[0].startswith("error: ") and "profile" in err[0]
    assert not (tmp_path / "o").exists()


def test_bad_weather_file_contents_are_one_error_line(tmp_path, capsys):
    bad = tmp_path / "garbage.epw"
    bad.write_text("this is not a weather file\n1,2,3\n")
    status = main(["simulate", "--speed", "0.5", "--weather", str(bad), "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == EXIT_BAD_INPUT
    assert len(err) == 1 and "garbage.epw" in err[0]


def test_speed_profile_is_held_between_rows(tmp_path):
    profile = tmp_path / "profile.csv"
    profile.write_text("time,command\n0,0.0\n3600,1.0\n7200,0.4\n")
    out = tmp_path / "o"
    assert (
        main(["simulate", "--speed-profile", str(profile), "--hours", "3", "--out", str(out)]) == 0
    )
    frame = pd.read_csv(out / "timeseries.csv", index_col="time")
    assert set(frame.loc[: 3600 - 10, "command"]) == {0.0}
    assert set(frame.loc[3600 : 7200 - 10, "command"]) == {1.0}
    assert set(frame.loc[7200:, "command"]) == {0.4}


def test_console_script_runs_as_installed(tmp_path):
    # The real entry point, in a new process: the error path prints no traceback.
    exe = shutil.which("hvaclab")
    cmd = [exe] if exe else [sys.executable, "-m", "hvaclab.cli"]
    done = subprocess.run([*cmd, "simulate", "--speed", "7"], capture_output=True, text=True)
    assert done.returncode == EXIT_BAD_INPUT
    assert done.stderr.strip() == "error: compressor command 7.0 is outside [0, 1]"
    assert subprocess.run([*cmd, "--version"], capture_output=True, text=True).returncode == 0


@pytest.mark.parametrize(
    ("args", "shows"),
    [
        (["--help"], "Commands:"),
        (["simulate", "--help"], "--controller"),
        (["benchmark", "--help"], "--controllers"),
        (["simulate", "--list"], "mpc-economic"),
    ],
)
def test_help_and_the_list_load_no_command_s_libraries(args, shows):
    # Each command imports what it runs when it runs: --help and --list (and the BLAS thread
    # setting, which counts only before numpy is loaded) must not wait for numpy, SciPy or
    # CoolProp; --list reads the registry, which builds no controller.
    code = (
        "import sys\n"
        "from hvaclab.cli import main\n"
        f"assert main({args!r}) == 0\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & "
        "{'numpy', 'scipy', 'CoolProp', 'pandas', 'matplotlib', 'numba', 'daqp'}))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert shows in done.stdout
    assert done.stdout.strip().splitlines()[-1] == "[]"
    # No count of controllers that a plugin would make wrong ("all seven").
    assert "seven" not in done.stdout


def test_the_console_script_ends_the_process_with_the_command_s_status():
    # hvaclab.cli.console (the console script, python -m hvaclab.cli) skips the interpreter's
    # teardown but not the exit handlers, and what the command printed reaches a pipe whole.
    code = (
        "import atexit, sys\n"
        "atexit.register(lambda: print('exit handler ran', flush=True))\n"
        "from hvaclab.cli import console\n"
        "console()\n"
        "print('not reached')\n"
    )
    for args, status in ((["simulate", "--list"], 0), (["simulate", "--hours", "-1"], 2)):
        done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                              text=True)  # fmt: skip
        assert done.returncode == status, done.stderr
        assert done.stdout.rstrip().endswith("exit handler ran")
        assert "not reached" not in done.stdout
    assert done.stderr.startswith("error: ")  # the bad input's one line
    module = [sys.executable, "-m", "hvaclab.cli", "simulate", "--list"]
    assert "mpc-economic" in subprocess.run(module, capture_output=True, text=True).stdout


def test_every_command_shares_the_one_exit_contract():
    # The statuses are defined once (hvaclab.cli.common), the hardware commands included.
    import ast
    from pathlib import Path

    import hvaclab
    from hvaclab.cli import app

    names = {c.name or c.callback.__name__ for c in app.registered_commands}
    assert {"simulate", "benchmark", "sweep", "serve", "validate", "identify"} <= names
    assert {"emulate", "run", "analyze"} <= names
    src = Path(hvaclab.__file__).parent
    defined = [
        f"{path.relative_to(src)}:{node.lineno}"
        for path in sorted(src.rglob("*.py"))
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.Assign)
        for target in node.targets
        if isinstance(target, ast.Name) and target.id.startswith("EXIT_")
    ]
    assert [d.split(":")[0] for d in defined] == [str(Path("cli") / "common.py")] * 4, defined


def test_a_winter_run_heats_with_defrosts_and_its_balances_close(tmp_path, capsys):
    out = tmp_path / "winter"
    args = ["simulate", "--mode", "heat", "--speed", "0.7", "--weather", "tirana-year"]
    status = main([*args, "--start", "01-15", "--hours", "48", "--out", str(out)])
    assert status == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["command"]["mode"] == "heat"
    assert summary["energy_heat"] > 0.0 and summary["energy_cool"] == 0.0
    balance = summary["energy_balance"]
    for name in ("refrigerant_relative", "house_relative", "frost_relative"):
        assert abs(balance[name]) < 1e-12, name
    frame = pd.read_csv(out / "timeseries.csv", index_col="time")
    assert (frame["mode"] == 1).all()
    # Tirana's January nights: air near 0 °C and humid, so the outdoor coil frosts.
    assert summary["defrosts"] > 0 and frame["defrost"].sum() > 0
    assert "heating energy" in capsys.readouterr().out


@pytest.mark.parametrize(
    "before",
    [
        "sys.setprofile(lambda *args: None)",  # a profiler writes its report at exit
        "threading.Thread(target=time.sleep, args=(0.3,)).start()",  # the interpreter waits
    ],
)
def test_the_console_exits_normally_where_the_interpreter_is_still_needed(before):
    # Under a profiler or tracer, or with a thread that is not a daemon, the console script
    # exits as Python does (SystemExit), so what runs after it (a profiler's report, the
    # caller's finally, the thread) still runs.
    code = (
        "import sys, threading, time\n"
        f"{before}\n"
        "from hvaclab.cli import console\n"
        "try:\n"
        "    console()\n"
        "finally:\n"
        "    sys.setprofile(None)\n"
        "    print('the caller went on', flush=True)\n"
    )
    done = subprocess.run([sys.executable, "-c", code, "simulate", "--list"],
                          capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.rstrip().endswith("the caller went on")
