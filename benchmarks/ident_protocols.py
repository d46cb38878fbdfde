"""
Why the study's identification protocol gives poor models on hvaclab's plant, and what fixes it.

Each row is one identification of the default plant (the bundled 48 h, 600 s, 70/30, the
default grid) with one thing changed: the excitation, the sampling of the powers, the rule
that chooses the structure, the data handling. Prints the table of docs/identification.md
(structure, test FIT per output, mean) and the diagnostics quoted there, and draws
``identification-protocols.png``.

Run: ``python benchmarks/ident_protocols.py [--out DIR]`` (about a minute on two cores); with
``HVACLAB_SHARED_WEATHER`` pointing at a folder holding chicago.epw and tokyo.epw it adds them.
"""

from __future__ import annotations

import argparse
import os
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hvaclab.design import identification, run_excitation
from hvaclab.ident.crossval import add_cross_validation
from hvaclab.ident.excitation import INPUTS, OUTPUTS
from hvaclab.ident.pipeline import identify
from hvaclab.ident.search import order_search, select_structure, structure_rows
from hvaclab.plant.plant import Plant
from hvaclab.sim.scenario import Scenario
from hvaclab.weather import load_weather, tirana_2023_07

STUDY_MEAN_FIT = 87.22  # the study's Table 2, ARX(2,2,0) [%]
OLD_RULE = {"folds": 0, "fit_tolerance": 0.0}  # chosen on the test part, as the study did
NOTE = (
    "Default plant, bundled 48 h, 600 s samples, 70/30 split.\n\n"
    "step: the study's single full-amplitude step (6 h at\nminimum speed, then full speed);\n"
    "its test part holds one command.\n\n"
    "steps: the same step repeated every 6 h; its test part\nholds steps both ways.\n\n"
    "first-step powers: the plant's first 10 s after t_k;\n"
    "averaged: the mean over [t_k, t_k + 600 s).\n\n"
    "test-part choice: the best FIT of temp_in and power_elec\non the test part (the study's);"
    "\ncross-validated: the fewest parameters within 1 point\nof the best FIT over 5 blocks."
)


def with_low_level(plant: Plant, data, low: float):
    """``data``'s experiment again with its low command replaced by ``low`` (0: off)."""
    per = round(600.0 / plant.dt)
    u = np.where(data["speed"].to_numpy() > 0.5, 1.0, low)
    full = plant.run(np.repeat(u, per), partial=True).timeseries
    out = data.copy()
    out["speed"] = u
    out["temp_in"] = full["temp_in"].to_numpy()[::per]
    for name in OUTPUTS[1:]:
        out[name] = full[name].to_numpy().reshape(len(u), per).mean(axis=1)
    return out


def detrended(data):
    """The data less the means of the estimation part (MATLAB's ``detrend(data, 0)``)."""
    return data - data.iloc[: round(0.7 * len(data))].mean()


def with_solar(data):
    """The protocol's choice with the solar gain as a third measured input (not the study's)."""
    ys = {name: data[name].to_numpy() for name in OUTPUTS}
    u = data[[*INPUTS, "power_solar"]].to_numpy()
    table = order_search(ys, u, input_names=(*INPUTS, "solar"))
    table = add_cross_validation(table, ys, u)
    chosen = select_structure(table, fit_tolerance=1.0, criterion="fit_cv")["selected"]
    fit = structure_rows(table, chosen).set_index("output")["fit_sim_test"]
    return chosen.label, {name: float(fit[name]) for name in OUTPUTS}


def rows(plant: Plant):
    """(label, data, identify options) of every protocol compared."""
    step_first = run_excitation(plant, "step")
    step_mean = run_excitation(plant, "step", power_average=True)
    steps_first = run_excitation(plant, "steps")
    steps = run_excitation(plant, "steps", power_average=True)
    bench = Scenario(weather=tirana_2023_07()).plant()  # 24 h warm-up (first day repeated)
    yield "step, first-step powers, test-part choice (before)", step_first, OLD_RULE
    yield "step, averaged powers, test-part choice", step_mean, OLD_RULE
    yield "step, averaged powers, cross-validated", step_mean, {}
    yield "steps, first-step powers, test-part choice", steps_first, OLD_RULE
    yield "steps, first-step powers, cross-validated", steps_first, {}
    yield "steps, averaged powers, cross-validated (the protocol)", steps, {}
    off = with_low_level(plant, steps, 0.0)
    yield "steps, low level off (0) instead of minimum speed", off, {}
    yield "steps, means of the estimation part removed", detrended(steps), {}
    yield (
        "steps, benchmark plant: warm-up and join recorded",
        run_excitation(bench, "steps", power_average=True),
        {},
    )
    yield (
        "steps, benchmark plant: warm-up run, not recorded",
        run_excitation(bench, "steps", power_average=True, warmup=24 * 3600.0),
        {},
    )
    yield (
        "prbs (seed 0), averaged powers, cross-validated",
        run_excitation(plant, "prbs", power_average=True),
        {},
    )


def over_seeds(plant: Plant, signal: str, off_probability: float = 0.0) -> str:
    """Mean test FIT over six seeds of a random excitation: their mean, least and largest [%]."""
    means = []
    for seed in range(6):
        data = run_excitation(
            plant, signal, seed=seed, power_average=True, off_probability=off_probability
        )
        means.append(np.mean(list(identify(data, signal=signal).fit_test_pct.values())))
    return f"{np.mean(means):.1f} [{min(means):.1f}-{max(means):.1f}]"


def spread(data, n_train: int) -> dict[str, float]:
    """Standard deviation of each output over the test part (FIT's denominator) [unit]."""
    return {name: float(data[name].iloc[n_train:].std()) for name in OUTPUTS}


def change_shares(plant: Plant) -> dict[str, tuple[float, float]]:
    """Share of a command step in the first-step sample and in the sample mean, per power."""
    first = run_excitation(plant, "steps")
    mean = run_excitation(plant, "steps", power_average=True)
    out = {}
    for name in ("power_elec", "power_cool", "power_cond"):
        shares = []
        for data in (first, mean):
            y = data[name].to_numpy()
            shares.append((y[36] - y[35]) / (y[37] - y[35]))
        out[name] = (shares[0], shares[1])
    return out


def static_ceiling(data) -> dict[str, float]:
    """FIT of static least-squares fits of power_elec on samples whose command held [%]."""
    held = np.r_[False, np.diff(data["speed"].to_numpy()) == 0]
    u, t = data["speed"].to_numpy()[held], data["temp_out"].to_numpy()[held]
    y = data["power_elec"].to_numpy()[held]
    out = {}
    for label, x in (
        ("u, T_out (no constant)", np.column_stack([u, t])),
        ("1, u, T_out", np.column_stack([np.ones_like(u), u, t])),
        ("1, u, T_out, u*T_out", np.column_stack([np.ones_like(u), u, t, u * t])),
    ):
        coef = np.linalg.lstsq(x, y, rcond=None)[0]
        out[label] = 100 * (1 - np.linalg.norm(y - x @ coef) / np.linalg.norm(y - y.mean()))
    return out


def figure(plant: Plant, path: Path, results: list) -> None:
    """Four panels: the two test parts, a command change at 10 s, the mean FIT per row."""
    fig = plt.figure(figsize=(12, 12))
    grid = fig.add_gridspec(3, 2, height_ratios=[1, 1, 1.3])
    top = [fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])]
    hours = lambda index: np.asarray(index) / 3600.0  # noqa: E731
    for ax, signal in zip(top, ("step", "steps"), strict=True):
        opts = OLD_RULE if signal == "step" else {}
        data = run_excitation(plant, signal, power_average=signal == "steps")
        result = identify(data, signal=signal, **opts)
        test = data.iloc[result.n_train :]
        pred = result.predictions()
        ax.plot(hours(data.index), data["power_cool"] / 1e3, color="0.6", lw=1, label="plant")
        fit = result.fit_test_pct["power_cool"]
        ax.plot(hours(pred.index), pred["power_cool"] / 1e3, "r--", lw=1.5,
                label=f"ARX{result.selected.label}, FIT {fit:.1f} %")  # fmt: skip
        ax.axvspan(hours(test.index)[0], hours(test.index)[-1], color="0.92", zorder=0)
        twin = ax.twinx()
        twin.step(hours(data.index), data["speed"], where="post", color="tab:blue", lw=0.8)
        twin.set_ylim(0, 3.2)
        twin.set_ylabel("command [-]", color="tab:blue")
        ax.set_title(f"{signal}: cooling power, test part shaded", fontsize="medium")
        ax.set_xlabel("time [h]")
        ax.set_ylabel("cooling [kW]")
        ax.legend(loc="lower left", fontsize="small")
    ax = fig.add_subplot(grid[1, 0])
    commands = np.repeat(np.r_[np.full(36, plant.heat_pump.command_min), np.ones(4)], 60)
    ts = plant.run(commands, partial=True).timeseries
    t = (ts.index.to_numpy() - 36 * 600.0) / 60.0
    colors = {"power_elec": "k", "power_cool": "tab:blue", "power_cond": "tab:red"}
    for name, color in colors.items():
        y = ts[name].to_numpy()
        y0, y1 = y[36 * 60 - 1], y[37 * 60 + 30]
        norm = (y - y0) / (y1 - y0)
        ax.plot(t, norm, color=color, lw=1.2, label=name)
        ax.plot(0.0, norm[36 * 60], "o", color=color, mfc="none")
        ax.hlines(norm[36 * 60 : 37 * 60].mean(), 0, 10, color=color, ls=":")
    ax.set_xlim(-3, 20)
    ax.set_ylim(-0.1, 1.15)
    ax.set_xlabel("minutes after the command steps from minimum to full speed")
    ax.set_ylabel("share of the change [-]")
    ax.set_title("sampling: first 10 s step (o) against the 600 s mean (dotted)",
                 fontsize="medium")  # fmt: skip
    ax.legend(fontsize="small", loc="lower right")
    ax = fig.add_subplot(grid[1, 1])
    ax.axis("off")
    ax.text(0.0, 0.95, NOTE, va="top", fontsize="small", wrap=True)
    ax = fig.add_subplot(grid[2, :])
    labels = [r[0] for r in results]
    means = [np.mean(list(r[2].values())) for r in results]
    colors = ["tab:green" if "(the protocol)" in lab else "0.8" for lab in labels]
    ax.barh(range(len(labels)), np.clip(means, 0, None), color=colors)
    ax.axvline(STUDY_MEAN_FIT, color="r", ls="--")
    ax.set_title("mean test FIT per protocol; dashed: the study's ARX(2,2,0), 87.2 %",
                 fontsize="medium")  # fmt: skip
    for i, (label, result, mean) in enumerate(zip(labels, results, means, strict=True)):
        ax.text(1.0, i, f"{label}: ARX{result[1]}", va="center", fontsize="small")
        ax.text(max(mean, 0.0) + 0.5, i, f"{mean:.1f}", va="center", fontsize="small")
    ax.set_yticks([])
    ax.invert_yaxis()
    ax.set_xlim(0, 100)
    ax.set_xlabel("mean test FIT over the five outputs [%]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def print_row(label: str, structure: str, fit: dict[str, float]) -> None:
    """One row of the table, FIT per output and their mean [%]."""
    cells = " | ".join(f"{fit[name]:.1f}" for name in OUTPUTS)
    print(f"| {label} | {structure} | {cells} | {np.mean(list(fit.values())):.1f} |")


def main() -> None:
    """Print the table and the diagnostics; write the figure."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("."), help="folder for the figure")
    args = parser.parse_args()
    warnings.simplefilter("ignore", RuntimeWarning)
    plant = Plant()
    results = []
    print("| protocol | structure | " + " | ".join(OUTPUTS) + " | mean |")
    print("|---" * (len(OUTPUTS) + 3) + "|")
    for label, data, options in rows(plant):
        result = identify(data, **options)
        fit = result.fit_test_pct
        results.append((label, result.selected.label, fit))
        print_row(label, result.selected.label, fit)
    solar = run_excitation(plant, "steps", power_average=True, outputs=(*OUTPUTS, "power_solar"))
    print_row("steps, solar gain as a third input", *with_solar(solar))
    print(f"prbs, six seeds: mean test FIT {over_seeds(plant, 'prbs')}")
    print(f"multilevel, six seeds: {over_seeds(plant, 'multilevel')}")
    print(f"multilevel, 40 % off, six seeds: {over_seeds(plant, 'multilevel', 0.4)}")
    for climate in ("hot-dry", "hot-humid", "temperate"):
        fit = identification(Plant(weather=load_weather(climate))).fit_test_pct
        print(f"steps on {climate}: mean test FIT {np.mean(list(fit.values())):.1f}")
    folder = os.environ.get("HVACLAB_SHARED_WEATHER")
    for name, start in (("chicago.epw", "07-15"), ("tokyo.epw", "08-01")):
        path = Path(folder or ".") / name
        if not path.is_file():
            continue  # the EPW files are not bundled
        other = Plant(weather=load_weather(str(path), start=start, hours=48))
        data = run_excitation(other, "steps", power_average=True,
                              outputs=(*OUTPUTS, "power_solar"))  # fmt: skip
        fit = identify(data).fit_test_pct
        label, solar_fit = with_solar(data)
        print(f"steps on {name} from {start}: mean test FIT {np.mean(list(fit.values())):.1f} "
              f"(power_house {fit['power_house']:.1f}); with the solar gain as an input "
              f"{label} {np.mean(list(solar_fit.values())):.1f}")  # fmt: skip
    n_train = round(0.7 * 288)
    for signal in ("step", "steps"):
        data = run_excitation(plant, signal, power_average=True)
        sd = spread(data, n_train)
        print(f"{signal}: test-part std " + ", ".join(f"{k} {v:.3g}" for k, v in sd.items()))
    for name, (first, mean) in change_shares(plant).items():
        print(f"{name}: first-step sample {first:.1%} of a step, sample mean {mean:.1%}")
    prbs = run_excitation(plant, "prbs", power_average=True)
    for label, value in static_ceiling(prbs).items():
        print(f"static power_elec on PRBS holds, {label}: FIT {value:.1f} %")
    path = args.out / "identification-protocols.png"
    figure(plant, path, results)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
