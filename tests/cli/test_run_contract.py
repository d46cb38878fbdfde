"""What every command promises around a run: exit statuses (0, 1, 2, 130 with a real SIGINT),
output hygiene (umask, owned files only, stale files removed, --out checked first), settings
checked before any work, provenance, and the same KPIs from simulate as from the benchmark."""

from __future__ import annotations

import json
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import pandas as pd
import pytest

from hvaclab import __version__
from hvaclab.cli import EXIT_BAD_INPUT, EXIT_FAILURES, EXIT_INTERRUPTED, main
from hvaclab.control import Controller
from hvaclab.io import MANIFEST, OutputFolder

# --- helpers -----------------------------------------------------------------------------


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def _old_results(out: Path) -> dict[str, bytes]:
    """An output folder as an earlier run and its user left it."""
    out.mkdir(parents=True)
    (out / "summary.json").write_text('{"old": true}\n')
    (out / "kpis.json").write_text('{"old": true}\n')
    (out / "notes-of-the-user.txt").write_text("mine\n")
    return _snapshot(out)


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    return lines[0]


# --- 2: bad input, every command ---------------------------------------------------------

BAD = {
    "simulate": ["simulate", "--speed", "1.5"],
    "simulate --dt 7": ["simulate", "--speed", "0.5", "--dt", "7"],
    "benchmark": ["benchmark", "--controllers", "no-such-controller"],
    "benchmark --dt 7": ["benchmark", "--dt", "7"],
    "identify": ["identify", "--signal", "chirp"],
    "validate": ["validate", "--out", "{file}"],
    "sweep": ["sweep"],
    "serve": ["serve", "--port", "70000"],
}


@pytest.mark.parametrize("args", BAD.values(), ids=BAD.keys())
def test_bad_input_is_status_2_with_one_error_line(args, tmp_path, capsys):
    afile = tmp_path / "a-file"
    afile.write_text("x")
    args = [a.replace("{file}", str(afile)) for a in args]
    out = tmp_path / "out"
    if "--out" not in args and args[0] not in ("serve",):
        args = [*args, "--out", str(out)]
    assert main(args) == EXIT_BAD_INPUT
    _one_error_line(capsys.readouterr().err)
    assert not out.exists()  # nothing written, not even the folder


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc (Linux)")
@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "--speed", "0.5"],
        ["benchmark", "--controllers", "on-off"],
        ["identify"],
        ["validate"],
        ["sweep", "--example", "--limit", "1", "--serial"],
    ],
    ids=lambda a: a[0],
)
def test_unwritable_out_is_an_error_before_any_work(args, capsys):
    assert main([*args, "--out", "/proc/hvaclab-x"]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err)
    assert "/proc/hvaclab-x" in line
    assert "wrote" not in capsys.readouterr().out


def test_dt_that_does_not_divide_the_period_names_it(capsys):
    assert main(["simulate", "--speed", "0.5", "--dt", "7", "--out", "unused"]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "--dt 7" in line and "whole steps" in line


# --- 3: settings checked before any work -------------------------------------------------

SETTINGS = {
    "bad value, model-free": ("[controllers.on-off]\nhysteresis = -1.0\n", "on-off"),
    "bad value, pi": ("[controllers.pi-hysteresis]\nkp = -1\n", "kp"),
    "unknown key, mpc": ("[controllers.mpc]\nhorizon = 5\n", "prediction_horizon"),
    "unknown key, mpc-economic": ("[controllers.mpc-economic]\nbogus = 1\n", "discomfort_price"),
    "bad value, mpc-economic": ("[controllers.mpc-economic]\nblocks = [0]\n", "blocks"),
}


@pytest.mark.parametrize("text, named", SETTINGS.values(), ids=SETTINGS.keys())
def test_controller_settings_are_checked_before_any_work(text, named, tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_text(text)
    out = tmp_path / "out"
    assert main(["benchmark", "--config", str(config), "--out", str(out)]) == EXIT_BAD_INPUT
    line = _one_error_line(capsys.readouterr().err)
    assert named in line and "c.toml" in line
    assert not out.exists()  # the output folder is made just before the work starts


def test_campaign_settings_are_checked_before_any_case(tmp_path, capsys):
    campaign = tmp_path / "c.toml"
    campaign.write_text('[axes]\ncontrollers = ["on-off"]\n[controllers.on-off]\nhysteresis = 0\n')
    out = tmp_path / "store"
    assert main(["sweep", str(campaign), "--serial", "--out", str(out)]) == EXIT_BAD_INPUT
    assert "hysteresis" in _one_error_line(capsys.readouterr().err)
    assert not out.exists()


# --- output hygiene ----------------------------------------------------------------------


def test_output_folder_replaces_only_its_own_files(tmp_path):
    out = tmp_path / "r"
    with OutputFolder(out, "demo") as first:
        for name in ("a.txt", "sub/b.txt", "sub/c.txt"):
            (first.staging / name).parent.mkdir(parents=True, exist_ok=True)
            (first.staging / name).write_text("1")
        first.commit(last="a.txt")
    (out / "user.txt").write_text("mine")
    (out / "sub" / "user.txt").write_text("mine")
    with OutputFolder(out, "demo") as second:
        (second.staging / "a.txt").write_text("2")
        second.commit()
    assert sorted(_snapshot(out)) == [MANIFEST, "a.txt", "sub/user.txt", "user.txt"]
    assert (out / "a.txt").read_text() == "2"
    assert json.loads((out / MANIFEST).read_text())["files"] == ["a.txt"]


def test_output_folder_left_as_it_was_when_the_run_fails(tmp_path):
    out = tmp_path / "new" / "r"
    with pytest.raises(RuntimeError), OutputFolder(out, "demo") as folder:
        (folder.staging / "x.txt").write_text("partial")
        raise RuntimeError("the run failed")
    assert not (tmp_path / "new").exists()  # created for the run, removed with it
    existing = tmp_path / "old"
    before = _old_results(existing)
    with pytest.raises(RuntimeError), OutputFolder(existing, "demo") as folder:
        (folder.staging / "summary.json").write_text("partial")
        raise RuntimeError("the run failed")
    assert _snapshot(existing) == before
    assert not list(existing.glob(".staging-*"))


@pytest.mark.parametrize("mask", [0o022, 0o027])
def test_output_files_honour_the_umask(mask, tmp_path):
    out = tmp_path / "o"
    old = os.umask(mask)
    try:
        assert main(["simulate", "--speed", "0.5", "--hours", "2", "--out", str(out)]) == 0
    finally:
        os.umask(old)
    files = [p for p in out.rglob("*") if p.is_file()]
    assert {p.name for p in files} >= {"timeseries.csv", "summary.json", "simulate.png"}
    for path in files:
        assert path.stat().st_mode & 0o777 == 0o666 & ~mask, path


@pytest.fixture(scope="module")
def subset_rerun(tmp_path_factory):
    """A benchmark of three controllers, then one of one of them into the same folder."""
    out = tmp_path_factory.mktemp("rerun") / "r"
    ids = "on-off,pi-hysteresis,pi-variable-setpoint"
    assert main(["benchmark", "--controllers", ids, "--warmup", "0", "--out", str(out)]) == 0
    first = set(_snapshot(out))
    (out / "user-notes.txt").write_text("mine")
    (out / "timeseries" / "user.csv").write_text("mine")
    args = ["benchmark", "--controllers", "on-off", "--warmup", "0", "--out", str(out)]
    assert main(args) == 0
    return out, first


def test_subset_rerun_leaves_no_file_of_the_earlier_run(subset_rerun):
    out, first = subset_rerun
    now = set(_snapshot(out))
    gone = {"run-pi-hysteresis.png", "run-pi-variable-setpoint.png",
            "timeseries/pi-hysteresis.csv", "timeseries/pi-variable-setpoint.csv"}  # fmt: skip
    assert gone <= first
    assert not gone & now
    owned = json.loads((out / MANIFEST).read_text())["files"]
    assert now == {*owned, MANIFEST, "user-notes.txt", "timeseries/user.csv"}
    kpis = json.loads((out / "kpis.json").read_text())
    assert list(kpis["controllers"]) == ["on-off"]


def test_a_users_files_survive_a_rerun(subset_rerun):
    out, _ = subset_rerun
    assert (out / "user-notes.txt").read_text() == "mine"
    assert (out / "timeseries" / "user.csv").read_text() == "mine"


# --- 1: a benchmark with a failing controller; provenance --------------------------------


class _Broken(Controller):
    """A controller whose step raises, as a solver that fails mid-run would."""

    id = "test-broken"
    sample_time = 60.0
    horizon = 1

    def __init__(self, threshold: float = 1.0):
        self.threshold = threshold

    def reset(self, *, seed=None):
        return None

    def step(self, observation, forecast):
        from hvaclab.errors import SolverError

        raise SolverError("the test controller's solver failed")

    def info(self):
        return {}


@pytest.fixture(scope="module")
def broken_benchmark(tmp_path_factory):
    from hvaclab.control import ControllerSpec, register
    from hvaclab.control.registry import unregister

    register(ControllerSpec("test-broken", _Broken, summary="fails"))
    folder = tmp_path_factory.mktemp("broken")
    config = folder / "my.toml"
    config.write_text(
        "[house]\nfloor_area = 150.0\n\n[comfort]\nlower = 23.0\nupper = 26.0\n\n"
        "[controllers.pi-hysteresis]\nkp = 0.9\n\n[controllers.mpc]\nweight_mv = 5.0\n"
    )
    out = folder / "out"
    args = ["benchmark", "--controllers", "pi-hysteresis,test-broken,mpc", "--config",
            str(config), "--forecast", "noisy:0.5", "--seed", "3", "--warmup", "0",
            "--out", str(out)]  # fmt: skip
    try:
        status = main(args)
    finally:
        unregister("test-broken")
    return status, out, args


def test_benchmark_with_a_failed_controller_is_status_1_and_says_so(broken_benchmark, capsys):
    status, out, _ = broken_benchmark
    assert status == EXIT_FAILURES
    kpis = json.loads((out / "kpis.json").read_text())
    assert "SolverError" in kpis["failed"]["test-broken"]
    assert set(kpis["controllers"]) == {"pi-hysteresis", "mpc"}  # the others ran
    assert "test-broken" in (out / "report.html").read_text()


def test_kpis_json_provenance_matches_the_config_that_produced_it(broken_benchmark):
    _, out, args = broken_benchmark
    record = json.loads((out / "kpis.json").read_text())["provenance"]
    assert record["hvaclab_version"] == __version__
    assert record["command_line"].split()[1:] == args
    assert record["house"]["params"]["floor_area"] == 150.0
    assert record["house"]["preset"] is None  # the config's house, not a preset
    assert (record["comfort"]["lower"], record["comfort"]["upper"]) == (23.0, 26.0)
    assert record["controllers"]["pi-hysteresis"]["kp"] == 0.9
    assert record["controllers"]["mpc"]["weight_mv"] == 5.0
    assert record["seeds"]["forecast"] == 3
    weather = record["weather"]
    assert weather["name"] == "tirana-2023-07" and weather["hours"] == 48.0
    assert weather["plant_step_s"] == 10.0
    model = record["models"]["mpc_model"]
    assert model["order"]["states"] >= 1 and model["designed_on_simulated_plant"] is True
    assert model["designed_on"]["house"] == record["house"]["hash"]
    assert 0.0 < record["compute_time_s"] < record["wall_time_s"]
    assert "Provenance" in (out / "report.html").read_text()


# --- 1: sweeps ---------------------------------------------------------------------------


def test_sweep_with_failed_cases_is_status_1(tmp_path, capsys):
    campaign = tmp_path / "c.toml"
    campaign.write_text(
        '[campaign]\nwarmup = 0\n[axes]\nweather = ["tirana-2023-07", "missing.epw"]\n'
        'controllers = ["on-off"]\n'
    )
    out = tmp_path / "store"
    assert main(["sweep", str(campaign), "--serial", "--out", str(out)]) == EXIT_FAILURES
    assert "1 done, 1 failed" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["done"], summary["failed"]) == (1, 1)
    assert summary["hvaclab_version"] == __version__ and summary["command_line"]


def test_sweep_without_a_live_worker_gives_up_with_status_1(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    from hvaclab.bench.store import ResultStore

    campaign = tmp_path / "c.toml"
    campaign.write_text(
        '[campaign]\nwarmup = 0\n[axes]\ncontrollers = ["on-off", "pi-hysteresis"]\n'
    )
    out = tmp_path / "store"
    assert main(["sweep", str(campaign), "--serial", "--out", str(out)]) == 0
    capsys.readouterr()
    campaign.write_text(
        campaign.read_text().replace('"pi-hysteresis"', '"pi-hysteresis", "pi-variable-setpoint"')
    )
    cluster = distributed.LocalCluster(n_workers=0, dashboard_address=None, processes=False)
    try:
        args = ["sweep", str(campaign), "--scheduler", cluster.scheduler_address,
                "--worker-timeout", "1", "--out", str(out)]  # fmt: skip
        assert main(args) == EXIT_FAILURES
    finally:
        cluster.close()
    printed = " ".join(capsys.readouterr().out.split())
    assert "waiting up to 1 s" in printed and "no live Dask worker" in printed
    with ResultStore(out, writer=False) as store:
        assert store.count().get("done") == 2  # the store kept what it had


def test_example_campaign_starts_with_controllers_and_forecasts_mixed():
    from hvaclab.bench.benchmark import default_controllers
    from hvaclab.bench.examples import example_campaign

    cases = example_campaign().cases
    first = cases[:6]
    assert len({c.controller for c in first}) == 6
    assert len({c.forecast_rmse for c in first}) == 3
    assert len({c.id for c in cases}) == len(cases) == 4 * len(default_controllers()) * 3 * 3


# --- simulate --controller: the benchmark's KPIs ----------------------------------------


def test_simulate_controller_reports_the_benchmark_kpis(tmp_path, capsys):
    from hvaclab.bench.kpis import KPI_UNITS, kpis, short_cycling
    from hvaclab.comfort import default_band

    out = tmp_path / "o"
    assert main(["simulate", "--controller", "on-off", "--hours", "12", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["kpis"]) == set(KPI_UNITS)
    frame = pd.read_csv(out / "timeseries.csv", index_col="time")
    again = kpis(frame, 10.0, default_band())
    # The CSV keeps 6 significant digits: the KPIs recomputed from it agree to about 1e-5.
    for key in ("energy_elec", "discomfort", "time_in_band", "power_elec_peak_15min"):
        assert summary["kpis"][key] == pytest.approx(getattr(again, key), rel=1e-4, abs=1e-6)
    assert summary["kpis"]["compressor_starts"] == again.compressor_starts
    expected = short_cycling(again.compressor_starts, 12.0, "on-off")
    assert summary["warnings"] == ([expected] if expected else [])
    assert summary["provenance"]["controllers"]["on-off"]["hysteresis"] == 1.0
    # The table prints each quantity once: the seasonal COP is the KPIs' cop_mean.
    assert capsys.readouterr().out.count("COP") == 1
    assert summary["cop_seasonal"] == pytest.approx(summary["kpis"]["cop_mean"], rel=1e-12)


@pytest.mark.xdist_group("default_benchmark")  # its readers on one worker: it runs once
def test_simulate_controller_is_the_benchmarks_run(default_benchmark, tmp_path):
    # The benchmark's default case (the bundled 48 h after its 24 h warm-up): simulate's
    # default warm-up is the benchmark's, so the same controller gives the same numbers.
    from hvaclab.bench.kpis import TIMING_KPIS

    out = tmp_path / "o"
    assert main(["simulate", "--controller", "mpc", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["warmup"] == {"hours": 24.0, "weather": "first day repeated"}
    bench = default_benchmark.kpis["mpc"].to_dict()
    for key, value in bench.items():
        if key in TIMING_KPIS:
            continue
        # The same run in the same process type: equal to rounding (1e-9 relative).
        got = summary["kpis"][key]  # JSON has no NaN: a KPI without data is null
        got = float("nan") if got is None else got
        assert got == pytest.approx(value, rel=1e-9, abs=1e-9, nan_ok=True), key
    test = default_benchmark.test_run("mpc").plant.summary()
    assert summary["energy_elec"] == pytest.approx(test["energy_elec"], rel=1e-9)
    # Without the warm-up (--warmup 0) the run starts cold: other numbers.
    cold = tmp_path / "cold"
    assert main(["simulate", "--controller", "mpc", "--warmup", "0", "--out", str(cold)]) == 0
    summary0 = json.loads((cold / "summary.json").read_text())
    assert summary0["warmup"]["hours"] == 0.0
    assert abs(summary0["kpis"]["discomfort"] - bench["discomfort"]) > 1.0


def test_an_open_loop_run_has_no_warmup(tmp_path, capsys):
    args = ["simulate", "--speed", "0.5", "--hours", "2", "--warmup", "24", "--out", str(tmp_path)]
    assert main(args) == EXIT_BAD_INPUT
    assert "--warmup needs --controller" in capsys.readouterr().err
    assert main([*args[:-4], "--warmup", "0", "--out", str(tmp_path)]) == 0


def test_short_cycling_warns_above_the_documented_rate():
    from hvaclab.bench.kpis import STARTS_PER_DAY_MAX, short_cycling

    limit = int(STARTS_PER_DAY_MAX)
    assert short_cycling(limit, 24.0) is None
    assert "short cycling" in short_cycling(limit + 1, 24.0)
    assert short_cycling(limit + 1, 48.0) is None  # a rate per day, not a count


def test_library_warnings_stay_out_of_normal_output(capsys, tmp_path):
    import hvaclab.cli.run
    from hvaclab.cli.common import _quiet_libraries

    # The README's set-up: a clone named hvaclab with its .venv inside, so every library's
    # path has a folder named hvaclab; the filter goes by the package's own folder.
    venv = tmp_path / "hvaclab" / ".venv" / "lib" / "python3.11" / "site-packages"
    library = venv / "distributed" / "node.py"
    library.parent.mkdir(parents=True)
    library.write_text("")
    with _quiet_libraries():
        warnings.warn_explicit(
            "Port 8787 is already in use", UserWarning, "/x/distributed/node.py", 1
        )
        warnings.warn_explicit("a library inside the clone", UserWarning, str(library), 1)
        warnings.warn_explicit(
            "a warning of hvaclab's own", UserWarning, hvaclab.cli.run.__file__, 1
        )
    err = capsys.readouterr().err
    assert "8787" not in err and "inside the clone" not in err
    assert err == "warning: a warning of hvaclab's own\n"


# --- 130: a real SIGINT, every command ---------------------------------------------------


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _lines(stream, into: queue.Queue) -> None:
    for line in iter(stream.readline, ""):
        into.put(line)
    stream.close()


def _interrupt_after(args: list[str], marker: str, *, on_stdout: bool = False) -> tuple:
    """Start ``hvaclab ARGS``, wait for ``marker`` in its output (the work has started), send
    SIGINT, and return (status, stdout, stderr)."""
    cmd = [sys.executable, "-m", "hvaclab.cli", *args]
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "COLUMNS": "130"}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)  # fmt: skip
    out_q: queue.Queue = queue.Queue()
    err_q: queue.Queue = queue.Queue()
    threads = [
        threading.Thread(target=_lines, args=(stream, q), daemon=True)
        for stream, q in ((proc.stdout, out_q), (proc.stderr, err_q))
    ]
    for t in threads:
        t.start()
    watched, seen = (out_q if on_stdout else err_q), []
    deadline = time.monotonic() + 600.0  # generous: a loaded 2-core machine
    try:
        while not any(marker in line for line in seen):
            if proc.poll() is not None and watched.empty():
                pytest.fail(f"{args[:2]} ended ({proc.returncode}) before {marker!r}: {seen}")
            if time.monotonic() > deadline:
                pytest.fail(f"no {marker!r} from {args[:2]}: {seen}")
            try:
                seen.append(watched.get(timeout=1.0))
            except queue.Empty:
                pass
        os.kill(proc.pid, signal.SIGINT)
        status = proc.wait(timeout=600.0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    for t in threads:
        t.join(timeout=30.0)
    drained = {"out": [], "err": []}
    for name, q in (("out", out_q), ("err", err_q)):
        while not q.empty():
            drained[name].append(q.get())
    text_out = "".join((seen if on_stdout else []) + drained["out"])
    text_err = "".join(([] if on_stdout else seen) + drained["err"])
    return status, text_out, text_err


INTERRUPTED = {
    "simulate": (["simulate", "--speed", "0.5", "--dt", "0.5"], "simulate: "),
    "benchmark": (["benchmark", "--controllers", "on-off,pi-hysteresis,mpc"],
                  "identification (study) done"),
    # After the last run: while the figure worker and this process write the files.
    "benchmark-files": (["benchmark", "--controllers", "on-off,pi-hysteresis,mpc"],
                        "benchmark: mpc done"),
    "identify": (["identify", "--sample-time", "60"], "excitation run started"),
    "validate": (["validate"], "validate: started"),
}  # fmt: skip


@pytest.mark.parametrize("args, marker", INTERRUPTED.values(), ids=INTERRUPTED.keys())
def test_sigint_is_status_130_and_leaves_the_outputs_as_they_were(args, marker, tmp_path):
    out = tmp_path / "out"
    before = _old_results(out)
    status, _, err = _interrupt_after(["--verbose", *args, "--out", str(out)], marker)
    assert status == EXIT_INTERRUPTED, err
    assert err.strip().splitlines()[-1] == "interrupted"
    assert "Traceback" not in err
    assert _snapshot(out) == before  # staging removed, nothing replaced


def test_sigint_stops_a_sweep_with_the_store_intact(tmp_path):
    from hvaclab.bench.store import ResultStore

    out = tmp_path / "store"
    args = ["--verbose", "sweep", "--example", "--limit", "40", "--serial", "--out", str(out)]
    status, _, err = _interrupt_after(args, "sweep: case")
    assert status == EXIT_INTERRUPTED, err
    assert err.strip().splitlines()[-1] == "interrupted"
    with ResultStore(out, writer=False) as store:  # readable, unlocked, finished cases kept
        assert store.count().get("done", 0) >= 1


def test_sigint_stops_serve_after_it_printed_its_url_and_ready(tmp_path):
    pytest.importorskip("uvicorn")
    port = _free_port()
    status, out, err = _interrupt_after(["serve", "--port", str(port)], "ready", on_stdout=True)
    assert f"http://127.0.0.1:{port}" in out
    assert status == EXIT_INTERRUPTED, err
    assert err.strip().splitlines()[-1] == "interrupted"
