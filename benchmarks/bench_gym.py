"""
Speed of the Gym environments beside other revisions of hvaclab, measured in the same run.

Single environment steps/s (60 s control steps, a 48 h episode of the bundled Tirana weather,
through ``gymnasium.make`` and unwrapped), reset time, and the vector environment's env-steps/s
with 256 plants (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``; a
revision without a native one runs Gymnasium's ``SyncVectorEnv`` of 16 copies, its speed per
env-step does not depend on the count). Each revision runs in its own process with its
``src`` on the path::

    python benchmarks/bench_gym.py                                  # this checkout
    python benchmarks/bench_gym.py --before ../other-checkout       # and another one beside it

Timings are the best of three repeats (the machine is shared).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _best(function, repeats: int = 3) -> float:
    """The shortest of ``repeats`` timings of ``function()``. [s]"""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def child() -> dict:
    """The measurements of the hvaclab on the path."""
    import gymnasium as gym
    import numpy as np

    import hvaclab.interfaces.gym as hg

    out: dict = {}
    action = np.array([0.6], dtype=np.float32)

    def episode(env) -> int:
        env.reset(seed=0)
        n = 0
        while True:
            n += 1
            if env.step(action)[3]:
                return n

    for label, env in (
        ("single_make", gym.make(hg.ENV_ID, control_step=60.0)),
        ("single_unwrapped", hg.ResidentialCoolingEnv(control_step=60.0)),
    ):
        steps = episode(env)  # compiles / loads the compiled code
        out[f"{label}_steps_per_s"] = steps / _best(lambda env=env: episode(env))
    env = hg.ResidentialCoolingEnv(control_step=60.0)
    env.reset(seed=0)
    out["reset_ms"] = 1e3 * _best(lambda: [env.reset() for _ in range(200)]) / 200
    spec = gym.spec(hg.ENV_ID)
    if spec.vector_entry_point is not None:
        n, mode = 256, "vector_entry_point"
    else:
        n, mode = 16, "sync"
    vec = gym.make_vec(hg.ENV_ID, num_envs=n, vectorization_mode=mode, control_step=60.0)
    vec.reset(seed=0)
    actions = np.full((n, 1), 0.6, dtype=np.float32)
    steps = 400 if mode == "vector_entry_point" else 100

    def run() -> None:
        for _ in range(steps):
            vec.step(actions)

    run()
    out["vector_mode"] = f"{mode} x {n}"
    out["vector_env_steps_per_s"] = n * steps / _best(run)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    parser.add_argument("--before", type=Path, action="append", default=[],
                        help="another checkout to measure beside this one")  # fmt: skip
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--json", type=Path, help="write the figures here too")
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child()))
        return
    rows = {}
    for tree in (ROOT, *args.before):
        env = dict(os.environ, PYTHONPATH=str(Path(tree).resolve() / "src"))
        done = subprocess.run([sys.executable, __file__, "--child"], env=env, check=True,
                              capture_output=True, text=True)  # fmt: skip
        rev = subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True).stdout.strip()  # fmt: skip
        rows[f"{tree} ({rev})"] = json.loads(done.stdout.strip().splitlines()[-1])
    keys = ("single_make_steps_per_s", "single_unwrapped_steps_per_s", "reset_ms",
            "vector_env_steps_per_s", "vector_mode")  # fmt: skip
    print("| checkout | " + " | ".join(keys) + " |")
    print("|---" * (len(keys) + 1) + "|")
    for name, r in rows.items():
        cells = [f"{r[k]:,.0f}" if k.endswith("_s") else (f"{r[k]:.3f}" if k == "reset_ms"
                 else str(r[k])) for k in keys]  # fmt: skip
        print(f"| {name} | " + " | ".join(cells) + " |")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
