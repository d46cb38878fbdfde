"""
Train PPO (Stable-Baselines3) on hvaclab's vector environment; score it on held-out weeks.

The agent learns on the synthetic Tirana year's summer, 1 June to 31 July (random 48 h
episodes, 600 s control steps, 64 plants in one compiled vector environment, initial indoor
temperature drawn in 24-29 °C), then runs as a controller (hvaclab.interfaces.gym.agent) on
weeks it never saw, 1-7 and 8-14 August, after the benchmark's 24 h warm-up, and on the
benchmark's default case (Tirana's measured 15-16 July 2023, hvaclab.Scenario()), beside
PI + hysteresis and the MPCs, all scored by the benchmark's KPIs (hvaclab.bench.case.run_case,
the study's 24-27 °C band). The reward is the environment's default, -(0.25 €/kWh * energy +
1 €/(K h) * discomfort): the agent's objective is the "cost" column.

Needs ``pip install 'hvaclab[rl]'`` (torch 2.13 CPU, stable-baselines3). One core (torch's
threads set to 1); about 4 min with the defaults on this project's 2-core machine:

    python benchmarks/train_ppo.py                       # train, evaluate, write the figure
    python benchmarks/train_ppo.py --timesteps 200000    # a shorter try

Writes docs/learning-ppo.png (the learning curve) and benchmarks/results/train_ppo.json
(timesteps, wall time, curve, every KPI), and prints the table docs/learning.md quotes.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PRICE, COMFORT_WEIGHT = 0.25, 1.0
TRAIN = ("06-01", 24.0 * 61)  # 1 June to 31 July
WEEKS = ("08-01", "08-08")  # held out: the two weeks after (the warmest of August)
BASELINES = ("pi-hysteresis", "mpc", "mpc-gradient")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    parser.add_argument("--timesteps", type=int, default=3_000_000)
    parser.add_argument("--envs", type=int, default=64)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--figure", type=Path, default=ROOT / "docs" / "learning-ppo.png")
    parser.add_argument("--results", type=Path, default=ROOT / "benchmarks/results/train_ppo.json")
    args = parser.parse_args()

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from hvaclab.bench.case import run_case
    from hvaclab.interfaces.gym.agent import AgentController
    from hvaclab.interfaces.gym.sb3 import make_sb3
    from hvaclab.sim.scenario import Scenario
    from hvaclab.weather import load_weather

    torch.set_num_threads(1)
    year = load_weather("tirana-year")
    train = Scenario(year.select(*TRAIN), warmup_hours=0.0)
    kwargs = {"control_step": 600.0, "start": "random", "episode_hours": 48.0,
              "randomize": {"temp_in": (24.0, 29.0)}, "price": PRICE,
              "comfort_weight": COMFORT_WEIGHT}  # fmt: skip
    raw = make_sb3(args.envs, scenario=train, **kwargs)
    venv = VecNormalize(VecMonitor(raw), norm_obs=True, norm_reward=True, gamma=0.99)
    venv.seed(args.seed)

    curve: list[tuple[int, float, float]] = []
    started = time.perf_counter()

    class Curve(BaseCallback):
        def _on_rollout_end(self) -> None:
            episodes = self.model.ep_info_buffer
            if episodes:
                mean = float(np.mean([e["r"] for e in episodes]))
                curve.append((self.num_timesteps, time.perf_counter() - started, mean))
                print(f"{self.num_timesteps:>9} steps  {curve[-1][1]:6.0f} s  "
                      f"return {mean:8.3f} €/48 h", flush=True)  # fmt: skip

        def _on_step(self) -> bool:
            return True

    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=2048, n_epochs=5,
                learning_rate=3e-4, gamma=0.99, gae_lambda=0.95, clip_range=0.2,
                policy_kwargs={"net_arch": [64, 64]}, seed=args.seed, device="cpu",
                verbose=0)  # fmt: skip
    model.learn(args.timesteps, callback=Curve())
    train_seconds = time.perf_counter() - started
    print(f"trained {args.timesteps} steps in {train_seconds:.0f} s")

    venv.training = False

    def policy(obs: np.ndarray) -> np.ndarray:
        action, _ = model.predict(venv.normalize_obs(obs[None, :]), deterministic=True)
        return action[0]

    rows = []
    cases = {week: Scenario(year.select(week, 168.0), warmup_source=year) for week in WEEKS}
    cases["tirana-2023-07"] = Scenario()
    for week, scenario in cases.items():
        start = scenario.plant_weather.start
        tod = start.hour * 3600.0 + start.minute * 60.0 + start.second
        agent = AgentController(policy, raw.env.settings, tod, id="ppo")
        for controller in (*BASELINES, agent):
            t0 = time.perf_counter()
            result = run_case(scenario, controller)
            k = result.kpis
            cost = PRICE * k.energy_elec + COMFORT_WEIGHT * k.discomfort
            rows.append({"week": week, "controller": result.controller,
                         "energy_elec": k.energy_elec, "discomfort": k.discomfort,
                         "discomfort_hot": k.discomfort_hot,
                         "discomfort_cold": k.discomfort_cold, "cost": cost,
                         "compressor_starts": k.compressor_starts,
                         "time_in_band": k.time_in_band,
                         "seconds": time.perf_counter() - t0})  # fmt: skip
            r = rows[-1]
            print(
                f"{week:<14} {r['controller']:<14} energy {r['energy_elec']:6.2f} kWh  "
                f"discomfort {r['discomfort']:6.2f} K h  cost {r['cost']:6.2f} €  "
                f"starts {r['compressor_starts']:4d}  in band {r['time_in_band']:5.1f} %"
            )

    args.results.parent.mkdir(parents=True, exist_ok=True)
    args.results.write_text(json.dumps({
        "timesteps": args.timesteps, "envs": args.envs, "seed": args.seed,
        "train_seconds": train_seconds, "torch": torch.__version__,
        "curve": curve, "evaluation": rows,
    }, indent=1) + "\n")  # fmt: skip
    _figure(curve, args.figure)
    print(f"wrote {args.results} and {args.figure}")


def _figure(curve, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = np.array([c[0] for c in curve])
    returns = np.array([c[2] for c in curve])
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    ax.plot(steps / 1e6, returns)
    ax.set_xlabel("environment steps (millions, 600 s each)")
    ax.set_ylabel("mean episode return [€ / 48 h]")
    ax.set_title("PPO on hvaclab's vector env (64 plants), Tirana summer")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
