"""The report's tables: one number format per column, whatever the values' size."""

import pytest

from hvaclab.report.html import _fmt


def test_a_column_keeps_its_decimals_above_a_thousand():
    # A season's energies: 1054.53 kWh beside 738.59 kWh, not "1,055" beside "738.59".
    cells = [_fmt(v, 2) for v in (1054.53, 738.59, 12345.678)]
    assert cells == ["1054.53", "738.59", "12345.68"]
    assert {len(c.split(".")[1]) for c in cells} == {2}
    assert _fmt(1234) == "1234"  # counts stay whole, without a thousands separator
    assert _fmt(float("nan")) == "&ndash;" and _fmt(None) == "&ndash;"


def test_the_reports_savings_have_the_sweeps_sign():
    # One sign everywhere: a saving is 100 (1 - E / E_reference), positive = less energy
    # (the benchmark's report, a sweep's savings table, a season's weekly savings).
    import pandas as pd

    from hvaclab.bench.season import weekly_savings
    from hvaclab.bench.sweep import savings_table
    from hvaclab.control import reference_id
    from hvaclab.report.html import _compared, _saving

    ref = reference_id()
    table = {ref: {"energy_elec": 100.0}, "mpc": {"energy_elec": 80.0}}
    assert _saving(table, "mpc", ref) == pytest.approx(20.0, rel=1e-12)
    assert _compared(20.0, "energy ", "PI") == "20 % less energy than PI"
    weekly = weekly_savings({ref: pd.Series([100.0]), "mpc": pd.Series([80.0])}, ref)
    assert weekly["mpc"].iloc[0] == pytest.approx(20.0, rel=1e-12)
    case = {"weather": "w", "house": "h", "unit_scale": 1.0, "forecast_rmse": 0.0,
            "discomfort": 0.0, "heat_stored_change": 0.0, "cop_mean": 4.0}  # fmt: skip
    rows = pd.DataFrame({**case, "controller": [ref, "mpc"], "energy_elec": [100.0, 80.0]})
    assert savings_table(rows).loc[("w", "mpc", 0.0), "saving_pct"] == pytest.approx(
        20.0, rel=1e-12
    )
