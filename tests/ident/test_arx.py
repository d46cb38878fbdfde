"""ARX estimation, prediction and simulation against known systems and plain loops."""

from __future__ import annotations

import numpy as np
import pytest

from hvaclab.errors import ConfigError, DataError
from hvaclab.ident import metrics
from hvaclab.ident.arx import ArxModel, NotFittedError

# The known system: y(t) - 1.5 y(t-1) + 0.7 y(t-2) = u1(t) + 0.5 u1(t-1)
#                                                  + 0.3 u2(t-1) - 0.2 u2(t-2) + 0.1 u2(t-3) + e(t)
A_TRUE = np.array([-1.5, 0.7])
B_TRUE = [np.array([1.0, 0.5]), np.array([0.3, -0.2, 0.1])]
NB, NK = (2, 3), (0, 1)


def loop_simulate(a, b, nk, u, y_past=(), u_past=None, noise=None):
    """The difference equation, one sample at a time (the oracle). Past samples oldest first."""
    u = np.asarray(u, dtype=float)
    y_past = np.asarray(y_past, dtype=float)
    u_past = np.zeros((0, u.shape[1])) if u_past is None else np.asarray(u_past, dtype=float)
    uu = np.vstack([u_past, u])
    yy = np.concatenate([y_past, np.zeros(u.shape[0])])
    off_y, off_u = y_past.size, u_past.shape[0]

    def y_at(t):
        return yy[t + off_y] if t + off_y >= 0 else 0.0

    def u_at(t, j):
        return uu[t + off_u, j] if t + off_u >= 0 else 0.0

    for t in range(u.shape[0]):
        acc = 0.0 if noise is None else noise[t]
        for i, ai in enumerate(a, start=1):
            acc -= ai * y_at(t - i)
        for j, (bj, kj) in enumerate(zip(b, nk, strict=True)):
            for i, bji in enumerate(bj, start=1):
                acc += bji * u_at(t - kj - i + 1, j)
        yy[t + off_y] = acc
    return yy[off_y:]


def prbs(rng, n, hold=5):
    """Random binary levels held for a few samples: persistently exciting, like a PRBS."""
    levels = rng.choice([0.0, 1.0], size=n // hold + 1)
    return np.repeat(levels, hold)[:n]


@pytest.fixture
def data():
    rng = np.random.default_rng(42)
    n = 800
    u = np.column_stack([prbs(rng, n), prbs(rng, n, hold=7) * 2.0 - 1.0])
    y = loop_simulate(A_TRUE, B_TRUE, NK, u)
    return y, u


def test_noise_free_data_recover_the_true_parameters(data):
    y, u = data
    model = ArxModel(na=2, nb=NB, nk=NK).fit(y, u)
    # Noise-free, well-conditioned least squares: only rounding remains (1e-9 is generous).
    np.testing.assert_allclose(model.a_, A_TRUE, atol=1e-9)
    for est, true in zip(model.b_, B_TRUE, strict=True):
        np.testing.assert_allclose(est, true, atol=1e-9)
    assert model.loss_ < 1e-20
    assert model.n_params_ == 7
    assert model.n_lags_ == 3  # max(na=2, 0+2-1, 1+3-1)
    assert model.n_samples_ == y.size - 3


def test_white_noise_estimates_lie_within_three_standard_errors():
    rng = np.random.default_rng(7)
    n, sigma = 3000, 0.2
    u = np.column_stack([prbs(rng, n), prbs(rng, n, hold=3)])
    e = sigma * rng.standard_normal(n)
    y = loop_simulate(A_TRUE, B_TRUE, NK, u, noise=e)
    model = ArxModel(na=2, nb=NB, nk=NK).fit(y, u)
    truth = np.concatenate([A_TRUE, *B_TRUE])
    # ARX with white equation noise is consistent and asymptotically normal; with a fixed seed
    # every parameter must lie within 3 standard errors (a 0.3 % event per parameter).
    z = np.abs(model.theta_ - truth) / model.param_std_
    assert np.all(z < 3.0), z
    # The unbiased noise variance: relative standard error sqrt(2/N) ~ 2.6 %; 4 of them.
    assert model.noise_variance_ == pytest.approx(sigma**2, rel=0.1)


def test_estimate_and_covariance_match_independent_solvers():
    rng = np.random.default_rng(3)
    n = 400
    u = np.column_stack([rng.standard_normal(n), rng.standard_normal(n)])
    y = loop_simulate(A_TRUE, B_TRUE, NK, u, noise=0.5 * rng.standard_normal(n))
    model = ArxModel(na=2, nb=NB, nk=NK).fit(y, u)
    # Build the regressors by hand (rows t = 3..N-1) and solve with lstsq and with the normal
    # equations: on these well-conditioned data they agree with the QR path to ~1e-10.
    t = np.arange(3, n)
    phi = np.column_stack(
        [-y[t - 1], -y[t - 2], u[t, 0], u[t - 1, 0], u[t - 1, 1], u[t - 2, 1], u[t - 3, 1]]
    )
    theta, *_ = np.linalg.lstsq(phi, y[t], rcond=None)
    np.testing.assert_allclose(model.theta_, theta, rtol=1e-10, atol=1e-12)
    res = y[t] - phi @ theta
    d = 7
    assert model.loss_ == pytest.approx(res @ res / t.size, rel=1e-10)
    assert model.noise_variance_ == pytest.approx(res @ res / (t.size - d), rel=1e-10)
    cov = model.noise_variance_ * np.linalg.inv(phi.T @ phi)
    np.testing.assert_allclose(model.param_cov_, cov, rtol=1e-8, atol=1e-14)
    np.testing.assert_allclose(model.param_std_, np.sqrt(np.diag(cov)), rtol=1e-8)
    assert model.fpe_ == pytest.approx(metrics.fpe(model.loss_, t.size, d), rel=1e-14)
    assert model.naic_ == pytest.approx(metrics.naic(model.loss_, t.size, d), rel=1e-14)


def test_one_step_prediction_is_the_difference_equation(data):
    y, u = data
    rng = np.random.default_rng(0)
    y_noisy = y + 0.05 * rng.standard_normal(y.size)
    model = ArxModel(na=2, nb=NB, nk=NK).fit(y_noisy, u)
    a, (b1, b2) = model.a_, model.b_
    y_hat = model.predict(y_noisy, u, horizon=1)
    for t in (3, 4, 100, y.size - 1):
        hand = (
            -a[0] * y_noisy[t - 1]
            - a[1] * y_noisy[t - 2]
            + b1[0] * u[t, 0]
            + b1[1] * u[t - 1, 0]
            + b2[0] * u[t - 1, 1]
            + b2[1] * u[t - 2, 1]
            + b2[2] * u[t - 3, 1]
        )
        assert y_hat[t] == pytest.approx(hand, rel=1e-12, abs=1e-12)  # rounding only
    np.testing.assert_array_equal(y_hat[:3], y_noisy[:3])  # initial conditions copied


@pytest.fixture
def noisy_model():
    rng = np.random.default_rng(11)
    n = 600
    u = np.column_stack([prbs(rng, n), rng.standard_normal(n)])
    y = loop_simulate(A_TRUE, B_TRUE, NK, u, noise=0.1 * rng.standard_normal(n))
    return ArxModel(na=2, nb=NB, nk=NK).fit(y, u), y, u


def test_simulation_equals_a_python_loop(noisy_model):
    model, y, u = noisy_model
    # Zero initial conditions: lfilter and the loop differ only by rounding (1e-12 on O(10)).
    sim = model.simulate(u)
    ref = loop_simulate(model.a_, model.b_, model.nk_, u)
    np.testing.assert_allclose(sim, ref, rtol=0, atol=1e-12)
    # Started mid-record from the measured past.
    start = 250
    sim = model.simulate(u[start:], y_init=y[:start], u_init=u[:start])
    ref = loop_simulate(
        model.a_, model.b_, model.nk_, u[start:], y[start - 3 : start], u[start - 3 : start]
    )
    np.testing.assert_allclose(sim, ref, rtol=0, atol=1e-12)


def loop_k_step(model, y, u, k):
    """k-step prediction by brute force: from measured y up to t-k, iterate k steps."""
    n = model.n_lags_
    out = y.copy()
    for t in range(n, y.size):
        s = max(t - k, n - 1)  # newest measured sample used
        seg = loop_simulate(
            model.a_, model.b_, model.nk_, u[s + 1 : t + 1], y[: s + 1], u[: s + 1]
        )
        out[t] = seg[-1]
    return out


@pytest.mark.parametrize("k", [1, 2, 5])
def test_k_step_prediction_equals_brute_force(noisy_model, k):
    model, y, u = noisy_model
    y, u = y[:120], u[:120]
    # Different summation orders (FIR filters versus iteration): rounding, 1e-10 on O(10).
    np.testing.assert_allclose(
        model.predict(y, u, horizon=k), loop_k_step(model, y, u, k), rtol=0, atol=1e-10
    )


def test_horizon_one_and_infinite_are_one_step_and_simulation(noisy_model):
    model, y, u = noisy_model
    n = model.n_lags_
    one = model.predict(y, u, horizon=1)
    # horizon=1 through the general k-step machinery would be the same; compare with the
    # regressor form written out in test_one_step_prediction_is_the_difference_equation and
    # with the brute force above; here: horizon 1 = 1.0 (float spelling).
    np.testing.assert_array_equal(model.predict(y, u, horizon=1.0), one)
    sim = model.simulate(u[n:], y_init=y[:n], u_init=u[:n])
    for horizon in (None, np.inf, y.size, 10 * y.size):
        np.testing.assert_allclose(model.predict(y, u, horizon=horizon)[n:], sim, atol=1e-12)
    # A long but finite horizon goes through the FIR predictor and still matches (1e-9: the
    # FIR taps of a 400-step predictor accumulate more rounding).
    np.testing.assert_allclose(
        model.predict(y, u, horizon=y.size - n - 1)[n:], sim, rtol=0, atol=1e-9
    )


def test_fit_percent_method_requires_the_horizon(noisy_model):
    model, y, u = noisy_model
    with pytest.raises(TypeError):
        model.fit_percent(y, u)  # no silent default between one-step and simulation
    one = model.fit_percent(y, u, horizon=1)
    sim = model.fit_percent(y, u, horizon=None)
    n = model.n_lags_
    expected = metrics.fit_percent(y[n:], model.predict(y, u, horizon=1)[n:])
    assert one == pytest.approx(expected, rel=1e-14)
    assert one > sim  # one-step prediction sees the measured output


def test_feedthrough_and_fir_structures():
    rng = np.random.default_rng(5)
    n = 300
    u = rng.standard_normal((n, 1))
    y = 2.0 * u[:, 0] - 0.5 * np.concatenate([[0.0], u[:-1, 0]])  # FIR, nk = 0
    model = ArxModel(na=0, nb=2, nk=0).fit(y, u)
    np.testing.assert_allclose(model.b_[0], [2.0, -0.5], atol=1e-12)
    assert model.a_.shape == (0,)
    np.testing.assert_allclose(model.simulate(u), y, atol=1e-12)
    np.testing.assert_allclose(model.predict(y, u[:, 0], horizon=3), y, atol=1e-12)


def test_repr_and_estimator_contract():
    model = ArxModel(na=2, nb=(2, 2), nk=(0, 0))
    assert repr(model) == "ArxModel(na=2, nb=(2, 2), nk=(0, 0))"
    assert repr(ArxModel()) == "ArxModel(na=2, nb=(2, 2), nk=(0, 0))"
    bad = ArxModel(na=-1)  # __init__ stores, fit validates
    assert bad.get_params() == {"na": -1, "nb": (2, 2), "nk": (0, 0)}
    assert not hasattr(model, "a_")
    with pytest.raises(NotFittedError, match="not fitted"):
        model.simulate(np.zeros((5, 2)))
    rng = np.random.default_rng(0)
    u = rng.standard_normal((50, 2))
    assert model.fit(rng.standard_normal(50), u) is model


# ---------------------------------------------------------------- bad data and bad orders
@pytest.fixture
def clean():
    rng = np.random.default_rng(1)
    n = 100
    return rng.standard_normal(n), rng.standard_normal((n, 2))


@pytest.mark.parametrize("where", ["y", "u"])
@pytest.mark.parametrize("value, word", [(np.nan, "NaN"), (np.inf, "an infinite value")])
def test_non_finite_data_are_rejected(clean, where, value, word):
    y, u = clean
    if where == "y":
        y = y.copy()
        y[17] = value
    else:
        u = u.copy()
        u[17, 1] = value
    with pytest.raises(DataError, match=rf"{where} contains {word}.*sample 17"):
        ArxModel().fit(y, u)


def test_length_mismatch_is_rejected(clean):
    y, u = clean
    with pytest.raises(ValueError, match="same number of samples, got 99 and 100"):
        ArxModel().fit(y[:-1], u)


def test_too_few_samples_for_the_order(clean):
    y, u = clean
    # ARX(4, (4, 4), (2, 2)): d = 12, n = 5 -> needs at least 18 samples.
    with pytest.raises(DataError, match=r"12 parameters.*at least 18 samples"):
        ArxModel(na=4, nb=4, nk=2).fit(y[:17], u[:17])
    ArxModel(na=4, nb=4, nk=2).fit(y[:18], u[:18])  # the boundary case works


def test_constant_input_is_rejected(clean):
    y, u = clean
    u = u.copy()
    u[:, 0] = 0.23
    with pytest.raises(DataError, match=r"input 0 is constant.*does not excite"):
        ArxModel().fit(y, u)


def test_linearly_dependent_regressors_are_rejected(clean):
    y, u = clean
    u = np.column_stack([u[:, 0], 2.0 * u[:, 0]])  # a duplicated input
    with pytest.raises(DataError, match="linearly dependent"):
        ArxModel(na=1, nb=1, nk=0).fit(y, u)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"na": -1}, "na must be an integer >= 0"),
        ({"na": 1.5}, "na must be an integer"),
        ({"nb": 0}, "nb must be an integer >= 1"),
        ({"nb": (2, 0)}, r"nb\[1\] must be an integer >= 1"),
        ({"nk": -1}, "nk must be an integer >= 0"),
        ({"nb": (2, 2, 2)}, "3 entries but the data have 2"),
        ({"nk": "0"}, "nk must be an int or one int per input"),
    ],
)
def test_bad_orders_raise_config_error(clean, kwargs, match):
    y, u = clean
    with pytest.raises(ConfigError, match=match):
        ArxModel(**kwargs).fit(y, u)
    with pytest.raises(ValueError):
        ArxModel(**kwargs).fit(y, u)


def test_bad_horizon_and_short_history(noisy_model):
    model, y, u = noisy_model
    for horizon in (0, -1, 2.5, "3", True):
        with pytest.raises(ConfigError, match="horizon"):
            model.predict(y, u, horizon=horizon)
    with pytest.raises(DataError, match="needs the last 2"):
        model.simulate(u, y_init=y[:1], u_init=u[:3])
    with pytest.raises(DataError, match="fitted with 2"):
        model.simulate(u[:, :1])


def test_fit_records_is_one_least_squares_over_separate_experiments(data):
    y, u = data
    # Two experiments cut from one record: noise-free, both give the true system exactly,
    # and no regressor of the second uses a sample of the first.
    first, second = (y[:400], u[:400]), (y[400:], u[400:])
    model = ArxModel(2, NB, NK).fit_records([first, second])
    np.testing.assert_allclose(model.a_, A_TRUE, atol=1e-10)
    assert model.n_samples_ == (400 - model.n_lags_) * 2
    # With noise, the merged estimate equals least squares on the stacked regressors.
    rng = np.random.default_rng(1)
    noisy = [(yy + rng.normal(0, 0.1, yy.size), uu) for yy, uu in (first, second)]
    merged = ArxModel(2, NB, NK).fit_records(noisy)
    from hvaclab.ident.arx import _regressors

    n = merged.n_lags_
    phi = np.vstack([_regressors(yy, uu, 2, NB, NK, n) for yy, uu in noisy])
    target = np.concatenate([yy[n:] for yy, _ in noisy])
    np.testing.assert_allclose(merged.theta_, np.linalg.lstsq(phi, target, rcond=None)[0],
                               rtol=1e-9)  # fmt: skip
    with pytest.raises(DataError):
        ArxModel(2, NB, NK).fit_records([])


def test_fit_records_names_the_record_at_fault(data):
    y, u = data
    with pytest.raises(DataError, match="record 1 has 1 input"):
        ArxModel(2, NB, NK).fit_records([(y, u), (y, u[:, 0])])
    with pytest.raises(DataError, match="record 1 has 3"):
        ArxModel(2, NB, NK).fit_records([(y, u), (y[:3], u[:3])])
    # A generator of records works like a list.
    model = ArxModel(2, NB, NK).fit_records(r for r in [(y[:400], u[:400]), (y[400:], u[400:])])
    np.testing.assert_allclose(model.a_, A_TRUE, atol=1e-10)
