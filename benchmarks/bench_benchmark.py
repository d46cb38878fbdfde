"""
End-to-end time of ``hvaclab benchmark`` (the main job), as a user runs it, with the property
tables and performance map cached; and its stages measured in-process.

Run: ``python benchmarks/bench_benchmark.py``. The study's workflow took about 30 min per
48 h simulation of its Simscape model, so seven controllers and the identification run would
take about 4 h there.
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

STUDY_SECONDS_PER_RUN = 30 * 60.0
RUNS_IN_A_BENCHMARK = 8  # the identification run and seven controllers


def end_to_end(repeats: int = 3) -> list[float]:
    exe = shutil.which("hvaclab") or f"{sys.executable} -m hvaclab.cli"
    times = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run(
                [*exe.split(), "benchmark", "--out", out], check=True, capture_output=True
            )
            times.append(time.perf_counter() - start)
    return times


def stages() -> dict[str, float]:
    from hvaclab.bench.benchmark import run_benchmark

    marks = {}
    last = [time.perf_counter()]

    def tick(label):
        now = time.perf_counter()
        marks[label] = now - last[0]
        last[0] = now

    run_benchmark(progress=tick)
    return marks


def main() -> None:
    print(f"{os.cpu_count()} CPUs, Python {sys.version.split()[0]}")
    times = end_to_end()
    median = statistics.median(times)
    print(f"hvaclab benchmark end to end: median {median:.2f} s of {len(times)} "
          f"({', '.join(f'{t:.2f}' for t in times)})")  # fmt: skip
    study = STUDY_SECONDS_PER_RUN * RUNS_IN_A_BENCHMARK
    print(f"the study's workflow for the same runs (reported 30 min per 48 h): {study:.0f} s, "
          f"{study / median:,.0f} times longer")  # fmt: skip
    print("stages in-process (s):")
    for label, seconds in stages().items():
        print(f"  {label:34s} {seconds:6.2f}")


if __name__ == "__main__":
    main()
