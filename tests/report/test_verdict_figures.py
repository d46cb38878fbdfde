"""The figures say what the verdict says: the comparison, the weekly savings, the carpet plots."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from hvaclab.comfort import ComfortBand
from hvaclab.report.figures import plot_comparison  # draws on the Agg backend
from hvaclab.report.season_figures import plot_carpet, plot_weekly_savings

BAND = ComfortBand(24.0, 27.0)


def _run(temps):
    frame = pd.DataFrame({"temp_in": np.asarray(temps, dtype=float)})
    return SimpleNamespace(plant=SimpleNamespace(timeseries=frame))


def _row(energy, corrected, spread, total, own):
    return {"energy_elec": energy, "energy_elec_corrected": corrected,
            "energy_correction_uncertainty": spread, "discomfort": total,
            "discomfort_attributable": own}  # fmt: skip


def test_the_comparison_shows_the_recommendations_own_discomfort_and_marks_the_verdict():
    # A season where the house is cold without cooling: every controller's total discomfort
    # is about 950 K h, its own is what the recommendation counts.
    table = {"on-off": _row(1060.0, 1054.5, 0.5, 950.0, 32.3),
             "pi-hysteresis": _row(740.0, 738.6, 0.3, 960.0, 45.4),
             "mpc-economic": _row(565.0, 563.1, 0.2, 940.0, 23.5)}  # fmt: skip
    runs = {cid: _run([25.0, 26.0, 27.5]) for cid in table}
    axes = plot_comparison(runs, table, 26.0, band=BAND, recommended="mpc-economic", limit=30.5)
    energy, own = axes[1], axes[2]
    assert [p.get_height() for p in own.patches] == [32.3, 45.4, 23.5]  # not ~950
    assert [p.get_height() for p in energy.patches] == [1054.5, 738.6, 563.1]  # corrected
    values = [t.get_text() for t in own.texts]
    assert values == ["32.3", "45.4", "23.5"]  # each bar's value
    assert [t.get_text() for t in energy.texts] == ["1054.5", "738.6", "563.1"]
    labels = [t.get_text() for t in own.get_xticklabels()]
    assert labels[-1] == "mpc-economic *"
    assert "mpc-economic" in axes[0].figure._suptitle.get_text()
    assert any(line.get_ydata()[0] == 30.5 for line in own.get_lines())  # the limit
    # The comfort band as the error it allows, on the temperature axes.
    spans = [p for p in axes[0].patches if p.get_label().startswith("comfort band")]
    assert len(spans) == 1
    bottom, height = spans[0].get_y(), spans[0].get_height()
    assert (bottom, bottom + height) == (pytest.approx(-2.0), pytest.approx(1.0))
    import matplotlib.pyplot as plt

    plt.close(axes[0].figure)


def test_the_weekly_savings_axis_is_robust_and_names_the_weeks_beyond():
    rng = np.random.default_rng(3)
    savings = pd.DataFrame({
        "pi-hysteresis": np.zeros(16),
        "mpc": np.r_[rng.normal(-40.0, 20.0, 15), -1185.0],  # a week the reference hardly ran
        "mpc-economic": rng.normal(25.0, 5.0, 16),
    })  # fmt: skip
    (a,) = plot_weekly_savings(savings, "pi-hysteresis")
    low, high = a.get_ylim()
    assert -1185.0 < low < -40.0 and high > 25.0
    notes = [t.get_text() for t in a.texts]
    assert any("1 more" in n and "-1185 %" in n for n in notes), notes
    legend = [t.get_text() for t in a.get_legend().get_texts()]
    assert "median" in legend and "mean" in legend
    import matplotlib.pyplot as plt

    plt.close(a.figure)


def test_the_carpet_states_its_colour_range_and_arrows_the_clipped_hours():
    start = pd.Timestamp("2023-06-01", tz="UTC")
    index = np.arange(0, 3 * 86400, 3600.0)
    runs = {"cold": pd.DataFrame({"temp_in": np.full(index.size, 18.0)}, index=index),
            "band": pd.DataFrame({"temp_in": np.full(index.size, 25.0)}, index=index)}  # fmt: skip
    axes = plot_carpet(runs, start, BAND)
    figure = axes[0].figure
    title = figure._suptitle.get_text()
    assert "23-28 °C" in title and "18.0-25.0 °C" in title and "end colours" in title
    assert axes[0].get_title() == "cold (18.0-18.0 °C)"
    # The colour bar's arrow shows that some hours lie below its scale.
    (colorbar,) = [c.colorbar for a in axes for c in a.collections if c.colorbar is not None]
    assert colorbar.extend == "min"
    import matplotlib.pyplot as plt

    plt.close(figure)
