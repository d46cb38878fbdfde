"""
Figures of plant runs. Each function takes optional Axes and returns the Axes it drew on.
"""

from __future__ import annotations

import numpy as np

#: Seconds in an hour (the time axes are in hours).
SECONDS_PER_HOUR = 3600.0


def _axes(ax, n: int, height: float = 2.4):
    if ax is not None:
        return np.atleast_1d(ax)
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    _, axes = plt.subplots(n, 1, figsize=(9, height * n), sharex=True, constrained_layout=True)
    return np.atleast_1d(axes)


def plot_plant_run(result, ax=None):
    """
    Temperatures, compressor command and speed, and powers of one plant run.

    Parameters
    ----------
    result : hvaclab.plant.plant.PlantResult
        The run.
    ax : sequence of three Axes, optional
        Where to draw; created if omitted.

    Returns
    -------
    ndarray of Axes
    """
    axes = _axes(ax, 3)
    ts = result.timeseries
    hours = ts.index.to_numpy() / SECONDS_PER_HOUR
    a0, a1, a2 = axes[:3]
    a0.plot(hours, ts["temp_out"], color="tab:orange", label="outdoor")
    a0.plot(hours, ts["temp_in"], color="tab:blue", label="indoor air")
    a0.plot(hours, ts["temp_mass"], color="tab:gray", lw=0.8, label="building mass")
    a0.set_ylabel("temperature [°C]")
    a0.legend(loc="upper left", ncol=3, fontsize="small")
    a1.step(hours, ts["command"], where="post", color="tab:purple", lw=0.8, label="command")
    a1.plot(hours, ts["speed"], color="k", lw=0.8, label="actual speed")
    a1.set_ylabel("speed [-]")
    a1.set_ylim(-0.05, 1.05)
    a1.legend(loc="upper left", ncol=2, fontsize="small")
    kw = 1e-3
    a2.plot(hours, ts["power_cool"] * kw, color="tab:blue", lw=0.8, label="cooling")
    a2.plot(hours, ts["power_cond"] * kw, color="tab:red", lw=0.8, label="condenser")
    a2.plot(hours, ts["power_house"] * kw, color="tab:green", lw=0.8, label="house load")
    a2.plot(hours, ts["power_elec"] * kw, color="k", lw=0.8, label="electrical")
    a2.set_ylabel("power [kW]")
    a2.set_xlabel("time [h]")
    a2.legend(loc="upper left", ncol=4, fontsize="small")
    for a in axes[:3]:
        a.grid(alpha=0.3)
    title = f"{result.weather_name}: {result.hours:g} h at dt = {result.dt:g} s"
    a0.set_title(title, fontsize="medium")
    return axes


def save_figure(axes, path) -> None:
    """Save the figure that holds ``axes`` to ``path`` (PNG, 110 dpi) and close it."""
    import matplotlib.pyplot as plt

    fig = np.atleast_1d(axes)[0].figure
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_validation(sweep: dict, ax=None):
    """
    Cooling, compressor and condenser power of ASHPC and the plant across outdoor temperature.

    Parameters
    ----------
    sweep : dict
        From :func:`hvaclab.sizing.validation.sweep_outdoor`.
    ax : sequence of three Axes, optional

    Returns
    -------
    ndarray of Axes
    """
    if ax is None:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(1, 3, figsize=(12, 3.8), constrained_layout=True)
    axes = np.atleast_1d(ax)
    temps = sweep["temps_out"]
    titles = {
        "power_cool": "cooling (evaporator)",
        "power_comp": "compressor input",
        "power_cond": "condenser rejection",
    }
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    for a, (key, title) in zip(axes, titles.items(), strict=False):
        for colour, (speed, models) in zip(colours, sweep["speeds"].items(), strict=False):
            a.plot(temps, models["plant"][key] / 1e3, color=colour, label=f"plant, u = {speed:g}")
            a.plot(
                temps,
                models["ashpc"][key] / 1e3,
                color=colour,
                ls="--",
                label=f"ASHPC, u = {speed:g}",
            )
        a.set_title(title, fontsize="medium")
        a.set_xlabel("outdoor temperature [°C]")
        a.set_ylabel("power [kW]")
        a.grid(alpha=0.3)
    axes[0].legend(fontsize="small")
    return axes
