"""hvaclab.report.figures.envelope: a long line drawn by its per-bucket extremes."""

import itertools

import numpy as np

from hvaclab.report.figures import envelope


def test_the_envelope_keeps_every_extreme_and_the_time_order():
    x = np.arange(17280) * 10.0
    rng = np.random.default_rng(5)
    y = np.sin(x / 5000.0) + 0.1 * rng.normal(size=x.size)
    y[1234] = 9.0  # one 10 s spike
    y[9999] = -7.0
    ex, ey = envelope(x, y, points=2000)
    assert ex.size == ey.size == 2000
    assert np.all(np.diff(ex) >= 0.0)
    assert ey.max() == 9.0 and ey.min() == -7.0
    # Every point drawn is a sample of the line, at its own time.
    index = np.searchsorted(x, ex)
    np.testing.assert_array_equal(y[index], ey)
    # Each bucket's extremes are kept: the envelope's range over a bucket is the line's.
    edges = np.linspace(0, x.size, 1001).astype(int)
    for a, b in itertools.pairwise(edges):
        inside = (ex >= x[a]) & (ex <= x[b - 1])
        assert ey[inside].max() == y[a:b].max() and ey[inside].min() == y[a:b].min()


def test_a_short_line_is_drawn_as_it_is():
    x, y = np.arange(10.0), np.arange(10.0) ** 2
    ex, ey = envelope(x, y, points=100)
    np.testing.assert_array_equal(ex, x)
    np.testing.assert_array_equal(ey, y)


def test_time_axes_read_the_sites_clock():
    import pandas as pd

    from hvaclab.report.figures import clock

    start = pd.Timestamp("2023-07-15 00:00", tz="Europe/Tirane")
    import matplotlib.dates as mdates

    x = clock([0.0, 3600.0, 86400.0 + 1800.0], start)
    shown = [mdates.num2date(v).strftime("%Y-%m-%dT%H:%M") for v in x]
    assert shown == ["2023-07-15T00:00", "2023-07-15T01:00", "2023-07-16T00:30"]
    np.testing.assert_array_equal(clock([0.0, 5400.0], None), [0.0, 1.5])  # no start: hours
