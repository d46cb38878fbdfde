"""Output-error estimation: consistency where ARX is biased, the exact Jacobian, prediction."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from hvaclab.errors import ConfigError
from hvaclab.ident.arx import ArxModel
from hvaclab.ident.oe import OutputErrorModel
from hvaclab.ident.search import order_search

# A slow, well-damped second-order system (poles 0.95 and 0.7), two inputs:
# F(q) = 1 - 1.65 q^-1 + 0.665 q^-2; B1 = 0.2 q^-1 + 0.1 q^-2; B2 = 0.05 q^-1.
F_TRUE = np.array([-1.65, 0.665])
B_TRUE = [np.array([0.2, 0.1]), np.array([0.05])]
NB, NK = (2, 1), (1, 1)


def true_output(u):
    """Noise-free output of the true system from rest (the oracle: scipy's lfilter)."""
    f = np.r_[1.0, F_TRUE]
    y = scipy.signal.lfilter(np.r_[0.0, B_TRUE[0]], f, u[:, 0])
    return y + scipy.signal.lfilter(np.r_[0.0, B_TRUE[1]], f, u[:, 1])


@pytest.fixture
def record():
    rng = np.random.default_rng(3)
    n = 1500
    u1 = np.repeat(rng.uniform(0.0, 1.0, n // 15 + 1), 15)[:n]
    u2 = np.repeat(rng.normal(0.0, 1.0, n // 25 + 1), 25)[:n]
    u = np.column_stack([u1, u2])
    clean = true_output(u)
    y = clean + rng.normal(0.0, 0.05, n)  # white noise on the OUTPUT: an OE system
    return y, u, clean


def test_oe_is_consistent_where_arx_is_biased(record):
    y, u, _ = record
    arx = ArxModel(2, NB, NK).fit(y, u)
    oe = OutputErrorModel(2, NB, NK).fit(y, u)
    truth = np.r_[F_TRUE, B_TRUE[0], B_TRUE[1]]
    err_arx = np.linalg.norm(arx.theta_ - truth)
    err_oe = np.linalg.norm(oe.theta_ - truth)
    # ARX's equation error is coloured by F(q) here, so its estimate is biased.
    assert err_arx > 0.05
    assert err_oe < 0.2 * err_arx
    # The static gain of input 1, B1(1)/F(1) = 0.3 / 0.015 = 20, is what an MPC plans with.
    gain = oe.b_[0].sum() / (1.0 + oe.a_.sum())
    assert gain == pytest.approx(20.0, rel=0.03)
    assert oe.loss_ < oe.arx_loss_


def test_simulation_error_is_the_noise_level(record):
    y, u, clean = record
    oe = OutputErrorModel(2, NB, NK).fit(y, u)
    sim = oe.predict(y, u, horizon=None)
    n = oe.n_lags_
    assert np.sqrt(oe.loss_) == pytest.approx(0.05, rel=0.1)
    assert np.sqrt(np.mean((sim[n:] - clean[n:]) ** 2)) < 0.02


def test_every_horizon_predicts_the_simulation(record):
    y, u, _ = record
    oe = OutputErrorModel(2, NB, NK).fit(y, u)
    sim = oe.predict(y, u, horizon=None)
    np.testing.assert_array_equal(oe.predict(y, u, horizon=1), sim)
    np.testing.assert_array_equal(oe.predict(y, u, horizon=7), sim)
    with pytest.raises(ConfigError):
        oe.predict(y, u, horizon=0)


def test_jacobian_matches_finite_differences(record):
    y, u, _ = record
    oe = OutputErrorModel(2, NB, NK).fit(y[:300], u[:300])
    theta = oe.theta_.copy()
    jac = oe._sim_jacobian(theta, y[:300], u[:300])
    numeric = np.empty_like(jac)
    for i in range(theta.size):
        step = 1e-6 * max(1.0, abs(theta[i]))
        up, down = theta.copy(), theta.copy()
        up[i] += step
        down[i] -= step
        numeric[:, i] = (
            oe._sim_residuals(up, y[:300], u[:300]) - oe._sim_residuals(down, y[:300], u[:300])
        ) / (2 * step)
    np.testing.assert_allclose(jac, numeric, rtol=1e-5, atol=1e-7)


def test_noise_free_data_give_the_true_system(record):
    _, u, clean = record
    oe = OutputErrorModel(2, NB, NK).fit(clean, u)
    np.testing.assert_allclose(oe.theta_, np.r_[F_TRUE, B_TRUE[0], B_TRUE[1]], atol=1e-8)


def test_order_search_with_oe_scores_simulation_error(record):
    y, u, _ = record
    table = order_search({"y": y}, u, na=[1, 2], nb=[1, 2], nk=[1], estimator="oe")
    assert table.attrs["estimator"] == "oe"
    best = table.loc[table["fit_sim_test"].idxmax()]
    assert (best["na"], best["nb"]) == (2, 2)
    arx = order_search({"y": y}, u, na=[2], nb=[2], nk=[1])
    oe_row = table[(table["na"] == 2) & (table["nb"] == 2)].iloc[0]
    assert oe_row["fit_sim_test"] > arx["fit_sim_test"].iloc[0]
    with pytest.raises(ConfigError, match="estimator"):
        order_search({"y": y}, u, estimator="pem")


def test_unstable_poles_are_reflected_into_the_unit_circle():
    from hvaclab.ident.oe import _pole_max, _stabilised

    f = np.real(np.poly([1.25, 0.5]))[1:]  # poles 1.25 and 0.5
    poles = np.sort(np.abs(np.roots(np.r_[1.0, _stabilised(f)])))
    np.testing.assert_allclose(poles, [0.5, 0.8])
    np.testing.assert_array_equal(_stabilised(F_TRUE), F_TRUE)  # stable: unchanged
    assert _pole_max(np.array([])) == 0.0


def test_oe_models_are_stable_even_where_arx_is_not():
    # The study's single step excites the plant poorly: many ARX estimates of its grid are
    # unstable. Every output-error model of the same grid must come out stable and finite.
    import itertools

    from hvaclab.design import run_excitation
    from hvaclab.ident.oe import _pole_max
    from hvaclab.plant.plant import Plant

    data = run_excitation(Plant(), "step", 600.0)
    u = data[["speed", "temp_out"]].to_numpy()[:202]
    unstable_starts = 0
    for name in ("temp_in", "power_cond"):
        y = data[name].to_numpy()[:202]
        for na, nb, nk in itertools.product(range(1, 5), range(1, 5), range(0, 3)):
            arx = ArxModel(na, nb, nk).fit(y, u)
            oe = OutputErrorModel(na, nb, nk).fit(y, u)
            unstable_starts += _pole_max(arx.a_) >= 1.0
            assert _pole_max(oe.a_) < 1.0, (name, na, nb, nk)
            assert np.isfinite(oe.loss_) and np.all(np.isfinite(oe.param_cov_))
    assert unstable_starts > 0  # the path is exercised


def test_predict_rejects_bad_input_with_a_data_error(record):
    from hvaclab.errors import DataError

    y, u, _ = record
    oe = OutputErrorModel(2, NB, NK).fit(y, u)
    with pytest.raises(DataError):
        oe.predict(3.0, u)


def test_record_search_scores_on_independent_experiments(record):
    from hvaclab.ident.search import record_search

    y, u, _ = record
    train, test = [(y[:700], u[:700]), (y[700:1200], u[700:1200])], [(y[1200:], u[1200:])]
    result = record_search(train, test, na=[1, 2, 3], nb=[1, 2], nk=[1])
    structure, table = result.structure, result.table
    assert len(table) == 6 and table["fit_sim_test"].notna().all()
    # The chosen structure contains the true one (over-parameterised ones tie with it on
    # noisy data); one pole is clearly too few.
    assert structure.na >= 2 and structure.nb >= 2
    fit = table.set_index(["na", "nb"])["fit_sim_test"]
    assert fit[(2, 2)] > fit.max() - 0.5
    assert fit[(1, 2)] < fit[(2, 2)] - 2.0
    # A parsimony margin takes the smallest structure within it of the best FIT.
    small = record_search(
        train, test, na=[1, 2, 3], nb=[1, 2], nk=[1], fit_tolerance=0.5
    ).structure
    assert small.n_params <= structure.n_params
    assert fit[(small.na, small.nb)] >= fit.max() - 0.5
    tiny = record_search(train, test, na=[1, 2, 3], nb=[1, 2], nk=[1], fit_tolerance=1e3).structure
    assert (tiny.na, tiny.nb) == (1, 1)
    # The merged OE estimate from both experiments recovers the system (output noise 0.05).
    oe = structure.model("oe").fit_records(iter(train))  # any iterable of records
    gain = oe.b_[0].sum() / (1.0 + oe.a_.sum())
    assert gain == pytest.approx(20.0, rel=0.03)
