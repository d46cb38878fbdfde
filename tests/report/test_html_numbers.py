"""The report's tables: one number format per column, whatever the values' size."""

from hvaclab.report.html import _fmt


def test_a_column_keeps_its_decimals_above_a_thousand():
    # A season's energies: 1054.53 kWh beside 738.59 kWh, not "1,055" beside "738.59".
    cells = [_fmt(v, 2) for v in (1054.53, 738.59, 12345.678)]
    assert cells == ["1054.53", "738.59", "12345.68"]
    assert {len(c.split(".")[1]) for c in cells} == {2}
    assert _fmt(1234) == "1234"  # counts stay whole, without a thousands separator
    assert _fmt(float("nan")) == "&ndash;" and _fmt(None) == "&ndash;"
