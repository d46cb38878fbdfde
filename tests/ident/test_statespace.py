"""State-space form: the observer canonical formulas and equality with the ARX simulation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hvaclab.errors import ConfigError, DataError
from hvaclab.ident.arx import ArxModel
from hvaclab.ident.statespace import (
    StateSpaceModel,
    arx_to_statespace,
    initial_state,
    stack_models,
)


def fitted(na, nb, nk, seed=0, n=400):
    """An ARX model fitted to data of a stable system (coefficients are then generic)."""
    rng = np.random.default_rng(seed)
    speed = np.repeat(rng.uniform(0.23, 1.0, n // 4 + 1), 4)[:n]
    u = np.column_stack([speed, 25 + 5 * rng.standard_normal(n)])
    y = np.zeros(n)
    for t in range(3, n):  # a stable second-order response with a little noise
        y[t] = 1.2 * y[t - 1] - 0.4 * y[t - 2] + 2.0 * u[t - 1, 0] + 0.1 * u[t, 1]
    y += 0.05 * rng.standard_normal(n)
    return ArxModel(na=na, nb=nb, nk=nk).fit(y, u), y, u


def test_observer_canonical_matrices_by_hand():
    model, _, _ = fitted(2, (2, 3), (0, 1))
    a1, a2 = model.a_
    (b10, b11), (b21, b22, b23) = model.b_
    A, B, C, D = arx_to_statespace(model)
    # n = max(2, 0+2-1, 1+3-1) = 3; beta_1 = [b10, b11, 0, 0], beta_2 = [0, b21, b22, b23].
    np.testing.assert_array_equal(A, [[-a1, 1, 0], [-a2, 0, 1], [0, 0, 0]])
    B_hand = [[b11 - a1 * b10, b21], [0 - a2 * b10, b22], [0.0, b23]]
    np.testing.assert_allclose(B, B_hand, rtol=1e-15, atol=0)  # one multiply-add: exact-ish
    np.testing.assert_array_equal(C, [[1, 0, 0]])
    np.testing.assert_array_equal(D, [[b10, 0.0]])


@pytest.mark.parametrize(
    "na, nb, nk",
    [
        (2, (2, 2), (0, 0)),  # feedthrough of both inputs
        (2, (2, 2), (2, 2)),  # two samples of delay
        (1, (3, 2), (1, 0)),  # na < nb: the state dimension comes from B
        (3, (1, 1), (1, 0)),
        (0, (2, 1), (1, 0)),  # FIR
    ],
)
def test_state_space_simulation_equals_arx_simulation(na, nb, nk):
    model, y, u = fitted(na, nb, nk)
    sys = stack_models({"temp_in": model}, sample_time=600.0)
    ss = sys.simulate(u[:, 0], u[:, 1])[:, 0]
    # Zero initial conditions in both; lfilter and the state recursion sum in different
    # orders: rounding only (1e-10 on outputs of O(10)).
    np.testing.assert_allclose(ss, model.simulate(u), rtol=0, atol=1e-10)
    # Started mid-record from the measured past, via initial_state.
    start = 123
    x0 = initial_state(model, y[:start], u[:start])
    ss = sys.simulate(u[start:, 0], u[start:, 1], x0=x0)[:, 0]
    arx = model.simulate(u[start:], y_init=y[:start], u_init=u[:start])
    np.testing.assert_allclose(ss, arx, rtol=0, atol=1e-10)
    # And ARX simulation from real history differs from one from zeros: the test bites.
    assert np.max(np.abs(arx - model.simulate(u[start:]))) > 1e-3 or model.n_lags_ == 0


def test_stacked_model_is_block_diagonal_in_output_order():
    m1, y1, u = fitted(2, (2, 2), (0, 0), seed=1)
    m2, y2, _ = fitted(1, (3, 2), (1, 0), seed=1)
    m3, y3, _ = fitted(2, (1, 1), (2, 0), seed=1)
    models = {"temp_in": m1, "power_elec": m2, "power_cond": m3}
    sys = stack_models(models, sample_time=60.0)
    n = (2, 3, 2)
    assert sys.A.shape == (7, 7) and sys.B.shape == (7, 1) and sys.E.shape == (7, 1)
    assert sys.C.shape == (3, 7) and sys.D.shape == (3, 1) and sys.F.shape == (3, 1)
    assert sys.output_names == ("temp_in", "power_elec", "power_cond")
    assert sys.input_names == ("speed",) and sys.disturbance_names == ("temp_out",)
    assert sys.output_units == ("°C", "W", "W") and sys.input_units == ("-",)
    assert sys.disturbance_units == ("°C",)
    A1 = arx_to_statespace(m1)[0]
    np.testing.assert_array_equal(sys.A[:2, :2], A1)
    assert np.all(sys.A[:2, 2:] == 0) and np.all(sys.A[2:, :2] == 0)
    # D is non-zero only for the nk = 0 speed input (first output).
    assert sys.D[0, 0] != 0 and sys.D[1, 0] == 0 and sys.D[2, 0] == 0
    # Simulation from the measured past matches each output's ARX simulation.
    start = 200
    ys = np.column_stack([y1, y2, y3])
    x0 = initial_state(models, ys[:start], u[:start])
    assert x0.shape == (sum(n),)
    by_name = {"temp_in": y1[:start], "power_elec": y2[:start], "power_cond": y3[:start]}
    np.testing.assert_array_equal(x0, initial_state(models, by_name, u[:start]))
    out = sys.simulate(u[start:, :1], u[start:, 1:], x0=x0)
    for i, (m, y) in enumerate(zip(models.values(), (y1, y2, y3), strict=True)):
        ref = m.simulate(u[start:], y_init=y[:start], u_init=u[:start])
        np.testing.assert_allclose(out[:, i], ref, rtol=0, atol=1e-10)


def test_step_matches_simulate():
    model, y, u = fitted(2, (2, 2), (0, 1))
    sys = stack_models({"temp_in": model}, sample_time=600.0)
    x = initial_state(model, y[:50], u[:50])
    ref = sys.simulate(u[50:60, 0], u[50:60, 1], x0=x)
    for t in range(10):
        x, y_t = sys.step(x, u[50 + t, :1], u[50 + t, 1:])
        np.testing.assert_allclose(y_t, ref[t], rtol=0, atol=1e-12)  # same operations


def test_static_model_has_no_states():
    rng = np.random.default_rng(2)
    u = rng.standard_normal((50, 2))
    y = 3.0 * u[:, 0] - u[:, 1]
    model = ArxModel(na=0, nb=1, nk=0).fit(y, u)
    A, B, C, D = arx_to_statespace(model)
    assert A.shape == (0, 0) and B.shape == (0, 2) and C.shape == (1, 0)
    np.testing.assert_allclose(D, [[3.0, -1.0]], atol=1e-12)
    sys = stack_models({"power_elec": model}, 600.0)
    np.testing.assert_allclose(sys.simulate(u[:, 0], u[:, 1])[:, 0], y, atol=1e-12)
    assert initial_state(model, None, None).shape == (0,)


def test_swapped_roles_and_bad_partitions():
    model, _, _ = fitted(2, (2, 2), (1, 0))
    sys = stack_models({"temp_in": model}, 600.0, manipulated=(1,), disturbances=(0,))
    assert sys.input_names == ("temp_out",) and sys.disturbance_names == ("speed",)
    for mv, dv in (((0,), ()), ((0, 1), (1,)), ((2,), (0,))):
        with pytest.raises(ConfigError, match="must split"):
            stack_models({"temp_in": model}, 600.0, manipulated=mv, disturbances=dv)
    with pytest.raises(ConfigError, match="non-empty"):
        stack_models({}, 600.0)


def test_state_space_model_is_frozen_and_validated():
    model, _, _ = fitted(2, (2, 2), (1, 0))
    sys = stack_models({"temp_in": model}, 600.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sys.sample_time = 60.0
    with pytest.raises(ValueError, match="read-only"):
        sys.A[0, 0] = 1.0
    assert sys == dataclasses.replace(sys)
    assert sys != dataclasses.replace(sys, sample_time=60.0)
    fields = {f: getattr(sys, f) for f in "ABECDF"}
    names = dict(
        sample_time=600.0,
        input_names=("speed",),
        disturbance_names=("temp_out",),
        output_names=("temp_in",),
        output_units=("°C",),
    )
    with pytest.raises(ConfigError, match=r"B has shape \(2, 2\), expected \(2, 1\)"):
        StateSpaceModel(**{**fields, "B": np.zeros((2, 2))}, **names)
    with pytest.raises(ConfigError, match="sample_time"):
        StateSpaceModel(**fields, **{**names, "sample_time": 0.0})
    with pytest.raises(DataError, match="state must have 2"):
        sys.simulate(np.zeros(3), np.zeros(3), x0=np.zeros(3))
