"""
Two runs' outputs compared number by number: a refactor must not change a result.

Compares two ``hvaclab benchmark`` output folders (``kpis.json``: every controller's KPIs,
the end-state correction, the free-floating house, the recommendation and the season's monthly
table) or two sweep stores (``results.sqlite``: every case's status and KPIs, by case id), and
prints the largest relative difference of each kind. Timing KPIs (solve times) and wall times
measure the computer, not the result, and are left out.

Run: ``python benchmarks/compare_outputs.py OLD NEW [--tol 1e-9]``; the exit status is 1 when a
number differs by more than the tolerance or a controller, case or key is missing on one side.
"""

from __future__ import annotations

import argparse
import json
import math
import sqlite3
import sys
from pathlib import Path

#: Keys that measure the computer, not the result.
TIMING = ("solve_time_us_p50", "solve_time_us_p99", "wall_time_s", "compute_time_s")


def _numbers(value, prefix: str = ""):
    """Every number in a JSON value, by its path (timing keys left out)."""
    if isinstance(value, dict):
        for key, item in value.items():
            if key not in TIMING:
                yield from _numbers(item, f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _numbers(item, f"{prefix}[{i}]")
    elif isinstance(value, bool) or value is None or isinstance(value, str):
        yield prefix, value
    elif isinstance(value, int | float):
        yield prefix, float(value)


def _relative(a, b) -> float:
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) and math.isnan(b):
            return 0.0
        scale = max(abs(a), abs(b), 1e-12)
        return abs(a - b) / scale
    return 0.0 if a == b else math.inf


def compare_benchmark(old: Path, new: Path) -> dict[str, float]:
    """Largest relative difference per section of ``kpis.json``."""
    keys = ("controllers", "recommendation", "free_floating", "end_state", "season", "failed")
    a = json.loads((old / "kpis.json").read_text())
    b = json.loads((new / "kpis.json").read_text())
    out = {}
    for key in keys:
        left, right = dict(_numbers(a.get(key))), dict(_numbers(b.get(key)))
        if set(left) != set(right):
            missing = sorted(set(left) ^ set(right))[:5]
            print(f"{key}: keys differ, e.g. {missing}")
            out[key] = math.inf
            continue
        out[key] = max((_relative(left[k], right[k]) for k in left), default=0.0)
    return out


def compare_sweep(old: Path, new: Path) -> dict[str, float]:
    """Largest relative difference of each KPI column over the cases, by case id."""

    def rows(path: Path) -> dict[str, dict]:
        with sqlite3.connect(path / "results.sqlite") as db:
            db.row_factory = sqlite3.Row
            return {r["case_id"]: dict(r) for r in db.execute("SELECT * FROM cases")}

    a, b = rows(old), rows(new)
    if set(a) != set(b):
        print(f"case ids differ: {len(set(a) ^ set(b))} on one side only")
        return {"case ids": math.inf}
    skip = {"wall_time_s", "worker", "finished_at", "hvaclab_version", *TIMING}
    out: dict[str, float] = {}
    for cid, row in a.items():
        for col, value in row.items():
            if col in skip:
                continue
            other = b[cid][col]
            va = float(value) if isinstance(value, int | float) else value
            vb = float(other) if isinstance(other, int | float) else other
            out[col] = max(out.get(col, 0.0), _relative(va, vb))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    parser.add_argument("--tol", type=float, default=1e-9)
    args = parser.parse_args(argv)
    sweep = (args.old / "results.sqlite").exists()
    diffs = (compare_sweep if sweep else compare_benchmark)(args.old, args.new)
    worst = max(diffs.values(), default=0.0)
    for key, value in diffs.items():
        print(f"{key:28s} {value:.3g}")
    verdict = "same" if worst <= args.tol else "DIFFERENT"
    print(f"{'sweep' if sweep else 'benchmark'}: largest relative difference {worst:.3g} "
          f"(tolerance {args.tol:g}): {verdict}")  # fmt: skip
    return 0 if worst <= args.tol else 1


if __name__ == "__main__":
    sys.exit(main())
