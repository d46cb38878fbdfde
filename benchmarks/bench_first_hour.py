"""
A new user's first commands, timed beside an earlier revision in the same run.

What issue 27 set targets for: ``hvaclab --help`` and ``hvaclab simulate --list`` (at most
0.5 s), the default ``hvaclab benchmark`` with warm caches (at most 4 s) and with empty ones
(at most 20 s), and a simulation on a new EPW site (a weather file whose performance map is not
cached yet; at most 3 s of set-up). Checks out ``REV`` (default ``main``) into a temporary git
worktree and runs each command alternately with that revision's sources and this tree's (the
same interpreter and installed packages; only ``PYTHONPATH`` differs), and prints the median and
the range of each, its CPU time, and the target.

- warm: the commands' caches as a second run finds them (one untimed run first fills them),
  the design store included (the default plant's identified models:
  :mod:`hvaclab.design.store`); and warm but with the designs made again
  (``HVACLAB_DESIGN_STORE=0``), what a benchmark on a changed house or unit costs;
- cold: an empty hvaclab cache (``HVACLAB_CACHE_DIR``: refrigerant tables and performance
  maps) and an empty numba cache (``NUMBA_CACHE_DIR``: the compiled kernels), new for every
  run, as on a fresh clone (``--no-cold`` leaves it out);
- new site: ``simulate --speed 0.5`` on 24 h of an EPW file (``--new-site EPW``; default
  chicago.epw of the shared weather, ``$HVACLAB_SHARED_WEATHER`` or ``../shared/data/weather``)
  with the refrigerant tables and the kernels cached but no performance map for the file's site
  pressure, beside the same command with every cache warm: the difference is the new site's
  set-up.

Both trees' sources are compiled to bytecode first (``compileall``), as ``pip install`` does
for a user (an environment with ``PYTHONDONTWRITEBYTECODE`` set would otherwise compile them
again in every run, about half a second), and every command runs in an empty folder of its
own (the current folder is the first place Python looks for a module).

Each tree's warm benchmark's energies are printed too (``kpis.json``): a change that should not
move the results shows that it does not.

Run: ``python benchmarks/bench_first_hour.py [REV] [--repeats N] [--no-cold] [--new-site EPW]``.
On a shared machine, run it when it is otherwise idle: the commands of a few hundred
milliseconds move with the load (the CPU times move less).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from compare_revisions import ROOT, _worktree

#: The console script's entry (``hvaclab.cli.console``: the command, then an exit without the
#: interpreter's teardown), or ``main`` in a revision before it.
CODE = (
    "import sys, hvaclab.cli as c\n"
    "c.console() if hasattr(c, 'console') else sys.exit(c.main(sys.argv[1:]))"
)


def _time(
    src: Path, args: list[str], env: dict[str, str] | None = None, cwd: Path | None = None
) -> tuple[float, float]:
    """Wall and CPU time [s] of one ``hvaclab ARGS``, a new interpreter with ``src`` on the path.

    The CPU time (user and system, of the command's process and the workers it waited for)
    moves less with the machine's load than the wall time.
    """
    full = {**os.environ, **(env or {}), "PYTHONPATH": str(src)}
    with tempfile.TemporaryFile() as err:  # a file: a pipe could fill while we wait
        start = time.perf_counter()
        child = subprocess.Popen([sys.executable, "-c", CODE, *args], env=full, cwd=cwd,
                                 stdout=subprocess.DEVNULL, stderr=err)  # fmt: skip
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.perf_counter() - start
        if os.waitstatus_to_exitcode(status) != 0:
            err.seek(0)
            raise SystemExit(f"hvaclab {' '.join(args)} failed with {src}: "
                             f"{err.read().decode()[-2000:]}")  # fmt: skip
    return wall, usage.ru_utime + usage.ru_stime


def _fresh(tmp: Path, name: str) -> dict[str, str]:
    """Empty hvaclab and numba caches for one run."""
    folder = Path(tempfile.mkdtemp(prefix=f"{name}-", dir=tmp))
    return {"HVACLAB_CACHE_DIR": str(folder / "hvaclab"), "NUMBA_CACHE_DIR": str(folder / "nb")}


def _tables_only(tmp: Path, name: str, warm: dict[str, str]) -> dict[str, str]:
    """A cache with the refrigerant tables of the ``warm`` caches and no performance map.

    The kernels are those ``warm`` compiled (its numba cache): only the map is new.
    """
    env = _fresh(tmp, name)
    target = Path(env["HVACLAB_CACHE_DIR"])
    target.mkdir(parents=True)
    for table in Path(warm["HVACLAB_CACHE_DIR"]).glob("refrigerant-*"):
        shutil.copy2(table, target / table.name)
    env["NUMBA_CACHE_DIR"] = warm["NUMBA_CACHE_DIR"]
    return env


def _default_site() -> Path | None:
    """chicago.epw of the shared weather, if there is one."""
    shared = os.environ.get("HVACLAB_SHARED_WEATHER")
    folder = Path(shared) if shared else ROOT.parent / "shared" / "data" / "weather"
    path = folder / "chicago.epw"
    return path if path.exists() else None


def _energies(out: Path) -> dict[str, float]:
    """Each controller's electrical energy [kWh] in a benchmark's ``kpis.json``."""
    controllers = json.loads((out / "kpis.json").read_text())["controllers"]
    return {cid: k["energy_elec"] for cid, k in controllers.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[1])
    parser.add_argument("rev", nargs="?", default="main")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-cold", action="store_true", help="leave out the empty-cache run")
    parser.add_argument("--new-site", type=Path, default=_default_site(),
                        help="an EPW file for the new-site run (default chicago.epw)")  # fmt: skip
    args = parser.parse_args()
    load = os.getloadavg()[0]
    print(f"{os.cpu_count()} CPUs, Python {sys.version.split()[0]}, load average {load:.2f}; "
          f"{args.rev} vs this tree; {args.repeats} repeats")  # fmt: skip
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        trees = {args.rev: _worktree(args.rev, tmp / "old"), "this tree": ROOT / "src"}
        for src in trees.values():  # the bytecode a user's install has
            subprocess.run([sys.executable, "-m", "compileall", "-q", str(src)], check=True)
        here = tmp / "cwd"  # an empty current folder for every command
        here.mkdir()
        warm = {name: _fresh(tmp, f"warm-{i}") for i, name in enumerate(trees)}
        outs = {name: tmp / f"out-{i}" for i, name in enumerate(trees)}
        bench = ["benchmark", "--out", "{out}/benchmark"]
        cases: dict[str, tuple[list[str], str, str]] = {
            "hvaclab --help": (["--help"], "warm", "0.5 s"),
            "hvaclab simulate --list": (["simulate", "--list"], "warm", "0.5 s"),
            "hvaclab benchmark (warm)": (bench, "warm", "4 s"),
            "hvaclab benchmark (warm, designs made again)": (bench, "nostore", ""),
        }
        if not args.no_cold:
            cases["hvaclab benchmark (empty caches)"] = (bench, "cold", "20 s")
        if args.new_site is not None:
            site = ["simulate", "--speed", "0.5", "--weather", str(args.new_site.resolve()),
                    "--start", "07-15", "--hours", "24", "--out", "{out}/simulate"]  # fmt: skip
            cases[f"simulate on {args.new_site.name} (warm)"] = (site, "warm", "")
            cases[f"simulate on {args.new_site.name} (new site)"] = (site, "site", "+3 s")
        times: dict[str, dict[str, list[float]]] = {c: {n: [] for n in trees} for c in cases}
        cpus: dict[str, dict[str, list[float]]] = {c: {n: [] for n in trees} for c in cases}
        try:
            for name, src in trees.items():  # fill each tree's warm caches (and bytecode)
                _time(src, [a.format(out=outs[name]) for a in bench], warm[name], here)
                if args.new_site is not None:  # and the warm site's map
                    site_warm = cases[f"simulate on {args.new_site.name} (warm)"][0]
                    _time(src, [a.format(out=outs[name]) for a in site_warm], warm[name], here)
            for _ in range(args.repeats):
                for case, (command, kind, _target) in cases.items():
                    for i, (name, src) in enumerate(trees.items()):
                        env = warm[name]
                        if kind == "cold":
                            env = _fresh(tmp, f"cold-{i}")
                        elif kind == "site":
                            env = _tables_only(tmp, f"site-{i}", warm[name])
                        elif kind == "nostore":  # what a changed house or unit costs
                            env = {**warm[name], "HVACLAB_DESIGN_STORE": "0"}
                        command_args = [a.format(out=outs[name]) for a in command]
                        wall, cpu = _time(src, command_args, env, here)
                        times[case][name].append(wall)
                        cpus[case][name].append(cpu)
            energies = {name: _energies(outs[name] / "benchmark") for name in trees}
        except (OSError, KeyError, ValueError) as exc:  # the timings are still worth printing
            energies = {}
            print(f"no energies: {exc}")
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tmp / "old")], capture_output=True)  # fmt: skip
    width = max(len(c) for c in cases)
    print(f"{'wall median (range); CPU median':{width}}  "
          + "  ".join(f"{n:>38}" for n in trees) + "  target")  # fmt: skip
    for case, by_tree in times.items():
        cells = [
            f"{statistics.median(t):6.2f} s ({min(t):.2f}-{max(t):.2f}); CPU "
            f"{statistics.median(cpus[case][name]):.2f} s"
            for name, t in by_tree.items()
        ]
        print(f"{case:{width}}  " + "  ".join(f"{c:>38}" for c in cells) + f"  {cases[case][2]}")
    if args.new_site is not None:
        new, known = (
            times[f"simulate on {args.new_site.name} ({k})"] for k in ("new site", "warm")
        )
        setup = [statistics.median(new[n]) - statistics.median(known[n]) for n in trees]
        print(f"{'new site: set-up (new minus warm)':{width}}  "
              + "  ".join(f"{s:>36.2f} s" for s in setup) + "  3 s")  # fmt: skip
    if not energies:
        return
    print("energy of the warm benchmark [kWh]: " + ", ".join(
        f"{cid} {' / '.join(f'{energies[n][cid]:.4f}' for n in trees)}"
        for cid in energies[args.rev]))  # fmt: skip
    largest = max(
        abs(energies[args.rev][c] - energies["this tree"][c]) for c in energies[args.rev]
    )
    print(f"largest energy difference {largest:.2e} kWh")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
