"""Blocked cross-validation: the blocks, the pooled FIT by hand, stability, the table columns."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from hvaclab.errors import ConfigError
from hvaclab.ident.arx import ArxModel
from hvaclab.ident.crossval import add_cross_validation, blocks, cross_validated_fit
from hvaclab.ident.search import ArxStructure, order_search, select_structure


@pytest.fixture(scope="module")
def record():
    """ARX(2,2,1) with two inputs, small equation noise, 600 samples."""
    rng = np.random.default_rng(7)
    n = 600
    u = np.column_stack(
        [np.repeat(rng.choice([0.23, 1.0], size=n // 12 + 1), 12)[:n],
         30 + 5 * np.sin(2 * np.pi * np.arange(n) / 144) + 0.3 * rng.standard_normal(n)]
    )  # fmt: skip
    w = scipy.signal.lfilter([0.0, 2.0, 1.0], [1.0], u[:, 0])
    w += scipy.signal.lfilter([0.0, 0.05, 0.03], [1.0], u[:, 1])
    y = scipy.signal.lfilter([1.0], [1.0, -1.2, 0.35], w + 0.002 * rng.standard_normal(n))
    return y, u


def test_blocks_cover_the_record_in_order():
    assert blocks(288, 5) == [(0, 58), (58, 115), (115, 173), (173, 230), (230, 288)]
    assert blocks(16, 2) == [(0, 8), (8, 16)]
    for bad in (1, 0, 2.0, True):
        with pytest.raises(ConfigError, match="folds must be an integer >= 2"):
            blocks(100, bad)
    with pytest.raises(ConfigError, match="shorter than 8 samples"):
        blocks(30, 4)


def test_pooled_fit_equals_a_computation_by_hand(record):
    y, u = record
    fit, stable = cross_validated_fit(ArxModel(2, 2, 1), y, u, folds=3)
    error = spread = 0.0
    for start, stop in [(0, 200), (200, 400), (400, 600)]:
        others = [(y[a:b], u[a:b]) for a, b in ((0, start), (stop, 600)) if b > a]
        model = ArxModel(2, 2, 1).fit_records(others)
        sim = model.simulate(u[start + 2 : stop], y_init=y[start : start + 2],
                             u_init=u[start : start + 2])  # fmt: skip
        measured = y[start + 2 : stop]
        error += np.sum((measured - sim) ** 2)
        spread += np.sum((measured - measured.mean()) ** 2)
    # The same fits and simulations, summed in the same order: equal to rounding.
    assert fit == pytest.approx(100 * (1 - np.sqrt(error / spread)), abs=1e-9)
    assert stable
    # The true structure simulates each block almost exactly; a too-small one does not.
    assert fit > 99.0
    assert cross_validated_fit(ArxModel(1, 1, 1), y, u, folds=3)[0] < fit - 5.0


def test_an_unstable_block_model_marks_the_structure():
    # An unstable system: the model estimated on the other blocks is unstable too, and the
    # structure is marked (select_structure passes it over), however well it simulates.
    rng = np.random.default_rng(3)
    n = 400
    u = np.column_stack([rng.standard_normal(n), rng.standard_normal(n)])
    y = scipy.signal.lfilter([0.0, 1.0], [1.0, -1.02], u[:, 0])
    fit, stable = cross_validated_fit(ArxModel(1, 1, 1), y, u, folds=4)
    assert not stable and fit > 99.0
    y_stable = scipy.signal.lfilter([0.0, 1.0], [1.0, -0.9], u[:, 0])
    assert cross_validated_fit(ArxModel(1, 1, 1), y_stable, u, folds=4)[1]


def test_table_columns_and_the_cross_validated_choice(record):
    y, u = record
    outputs = {"temp_in": y, "power_elec": 1000.0 * y}
    table = order_search(outputs, u, na=[1, 2, 3], nb=[1, 2, 3], nk=[0, 1])
    cv = add_cross_validation(table, outputs, u, folds=4)
    assert list(cv.columns) == [*table.columns, "fit_cv", "stable_cv"]
    assert cv.attrs == table.attrs
    assert not table.equals(cv) and "fit_cv" not in table  # a copy
    row = cv[(cv["output"] == "temp_in") & (cv["na"] == 2) & (cv["nb"] == 2) & (cv["nk"] == 1)]
    expected = cross_validated_fit(ArxModel(2, 2, 1), y, u, folds=4)[0]
    assert row["fit_cv"].iloc[0] == pytest.approx(expected, abs=1e-12)
    # The parsimony margin picks the true structure; the exact rule one containing it.
    choice = select_structure(cv, fit_tolerance=0.5, criterion="fit_cv")["selected"]
    assert choice == ArxStructure(2, 2, 1, (1, 1))
    exact = select_structure(cv, criterion="fit_cv")["selected"]
    assert exact.na >= 2 and exact.nb + exact.nk - 1 >= 2
    # On the first rows only: the estimation part, so that the test part stays unseen.
    part = add_cross_validation(table, outputs, u, folds=4, n_samples=420)
    assert not np.allclose(part["fit_cv"], cv["fit_cv"])
    with pytest.raises(ConfigError, match="criterion 'fit_cv' is not one of"):
        select_structure(table, criterion="fit_cv")
    with pytest.raises(ConfigError, match="criterion 'aic'"):
        select_structure(cv, criterion="aic")


def test_the_choice_falls_back_to_stable_on_the_estimation_part_with_a_warning(record):
    y, u = record
    outputs = {"temp_in": y, "power_elec": y}
    table = add_cross_validation(order_search(outputs, u, na=[2], nb=[1, 2], nk=[1]), outputs, u)
    table["stable_cv"] = False
    with pytest.warns(RuntimeWarning, match="no structure stays stable"):
        choice = select_structure(table, criterion="fit_cv")
    assert choice["selected"] == ArxStructure(2, 2, 1, (1, 1))


def test_a_short_record_is_cross_validated_in_the_blocks_it_holds():
    # A benchmark of a few hours gives a short record: the default folds shrink to what it
    # holds (here 36 samples: 4 blocks of 9).
    from hvaclab import design
    from hvaclab.ident.crossval import MIN_BLOCK
    from hvaclab.ident.pipeline import identify
    from hvaclab.plant.plant import Plant

    data = design.run_excitation(Plant(), "steps", power_average=True)
    short = identify(data.iloc[30:66], signal="steps")  # a step at sample 36
    assert short.meta()["selection"]["folds"] == 36 // MIN_BLOCK == 4
