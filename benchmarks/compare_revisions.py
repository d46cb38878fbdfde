"""
An ``hvaclab`` command of this tree beside an earlier revision, measured in the same run.

Checks out ``REV`` (default ``HEAD~1``) into a temporary git worktree, then runs the command
(default: the default ``hvaclab benchmark``) alternately with that revision's sources and this
tree's (the same interpreter and installed dependencies; only ``PYTHONPATH`` differs), and
reports per revision: the end-to-end wall time (median of the repeats), the CPU time and the
peak memory of the largest process. For a benchmark, also every controller's energy (and the
largest difference between the two) and the median and p99 controller call time of each MPC
from ``kpis.json``; for a sweep, its cases per second from ``summary.json``.

Run: ``python benchmarks/compare_revisions.py [REV] [--repeats N] [--command "ARGS"]``, e.g.
``--command "sweep --example --workers 2"`` or
``--command "benchmark --weather ../shared/data/weather/tokyo.epw --start 06-01 --days 122"``.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _worktree(rev: str, folder: Path) -> Path:
    subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(folder), rev],
        check=True,
        capture_output=True,
    )
    return folder / "src"


def _run(src: Path, out: Path, command: list[str]) -> tuple[float, float, float, dict]:
    """Wall [s], CPU [s] and peak memory [MB] of one run, and its ``kpis.json`` or
    ``summary.json``."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    code = "import sys; from hvaclab.cli import main; sys.exit(main(sys.argv[1:]))"
    start = time.perf_counter()
    child = subprocess.Popen(
        [sys.executable, "-c", code, *command, "--out", str(out)],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed ({child.returncode}): "
                         f"{child.stderr.read().decode()[-2000:]}")  # fmt: skip
    cpu = usage.ru_utime + usage.ru_stime
    peak_mb = usage.ru_maxrss / 1024.0  # the largest process of the run [MB]
    kpis, summary = out / "kpis.json", out / "summary.json"
    data = json.loads((kpis if kpis.exists() else summary).read_text(encoding="utf-8"))
    return wall, cpu, peak_mb, data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[1])
    parser.add_argument("rev", nargs="?", default="HEAD~1")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--command", default="benchmark", help="hvaclab's arguments")
    args = parser.parse_args()
    command = shlex.split(args.command)
    print(f"{os.cpu_count()} CPUs, Python {sys.version.split()[0]}; {args.rev} vs this tree; "
          f"hvaclab {args.command}")  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        old_src = _worktree(args.rev, Path(tmp) / "old")
        trees = {args.rev: old_src, "this tree": ROOT / "src"}
        walls: dict[str, list[float]] = {name: [] for name in trees}
        cpus: dict[str, list[float]] = {name: [] for name in trees}
        peaks: dict[str, list[float]] = {name: [] for name in trees}
        outputs: dict[str, list[dict]] = {name: [] for name in trees}
        try:
            for _ in range(args.repeats):
                for name, src in trees.items():
                    out = Path(tmp) / f"out-{len(walls[name])}-{name.replace(' ', '')}"
                    wall, cpu, peak, data = _run(src, out, command)
                    walls[name].append(wall)
                    cpus[name].append(cpu)
                    peaks[name].append(peak)
                    outputs[name].append(data)
                    shutil.rmtree(out)
        finally:
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(Path(tmp) / "old")],
                capture_output=True,
            )
    for name, times in walls.items():
        print(
            f"{name:>12}: end to end median {statistics.median(times):.2f} s wall "
            f"({', '.join(f'{t:.2f}' for t in times)}), "
            f"{statistics.median(cpus[name]):.2f} s CPU (user + system), "
            f"largest process {max(peaks[name]):.0f} MB"
        )
        if "done" in outputs[name][0]:  # a sweep's summary
            rates = [d["done"] / w for d, w in zip(outputs[name], times, strict=True)]
            print(f"{'':>14}{outputs[name][0]['done']} cases; {statistics.median(rates):.2f} "
                  f"cases/s end to end (median; best {max(rates):.2f})")  # fmt: skip
    ratio = statistics.median(walls["this tree"]) / statistics.median(walls[args.rev])
    cpu_ratio = statistics.median(cpus["this tree"]) / statistics.median(cpus[args.rev])
    print(f"new/old end to end: wall {ratio:.3f}, CPU {cpu_ratio:.3f}")
    if "controllers" in outputs["this tree"][0]:
        _compare_kpis(outputs[args.rev][0]["controllers"], outputs["this tree"][0]["controllers"])


def _compare_kpis(old: dict, new: dict) -> None:
    """Each controller's energy and MPC call times, old beside new."""
    worst = 0.0
    print(f"{'controller':>30} {'energy old':>12} {'energy new':>12} {'|diff| kWh':>11}"
          f" {'p50 us old/new':>16} {'p99 us old/new':>16}")  # fmt: skip
    for cid in new:
        if cid not in old:
            continue
        diff = abs(new[cid]["energy_elec"] - old[cid]["energy_elec"])
        worst = max(worst, diff)
        p50 = f"{old[cid]['solve_time_us_p50']:.0f}/{new[cid]['solve_time_us_p50']:.0f}"
        p99 = f"{old[cid]['solve_time_us_p99']:.0f}/{new[cid]['solve_time_us_p99']:.0f}"
        print(
            f"{cid:>30} {old[cid]['energy_elec']:12.6f} {new[cid]['energy_elec']:12.6f} "
            f"{diff:11.2e} {p50:>16} {p99:>16}"
        )
    print(f"largest energy difference {worst:.2e} kWh")


if __name__ == "__main__":
    main()
