"""The compiled all-pole filter equals scipy.signal.lfilter bit for bit."""

import numpy as np
import pytest
import scipy.signal

from hvaclab.model.filters import all_pole


@pytest.mark.parametrize("na", [1, 2, 3, 5])
def test_equals_lfilter_with_initial_state(na):
    rng = np.random.default_rng(na)
    # A stable A(q): poles inside the unit circle.
    poles = 0.95 * rng.uniform(-1.0, 1.0, na)
    a_poly = np.real(np.poly(poles))
    x = rng.standard_normal(5000) * 3.0
    zi = rng.standard_normal(na)
    ours = all_pole(a_poly, x, zi)
    theirs = scipy.signal.lfilter([1.0], a_poly, x, zi=zi)[0]
    assert np.array_equal(ours, theirs)


def test_columns_filtered_alone_as_lfilter_axis_0():
    rng = np.random.default_rng(7)
    a_poly = np.array([1.0, -1.6, 0.64])
    x = rng.standard_normal((3000, 4))
    assert np.array_equal(all_pole(a_poly, x), scipy.signal.lfilter([1.0], a_poly, x, axis=0))


def test_leading_coefficient_normalised_as_lfilter():
    x = np.linspace(-1.0, 1.0, 200)
    a_poly = np.array([2.0, -1.2, 0.3])
    assert np.array_equal(all_pole(a_poly, x), scipy.signal.lfilter([1.0], a_poly, x))
    assert np.array_equal(all_pole([4.0], x), scipy.signal.lfilter([1.0], [4.0], x))


def test_impulse_response_of_first_order():
    impulse = np.eye(1, 6)[0]
    assert np.allclose(all_pole([1.0, -0.5], impulse), 0.5 ** np.arange(6))


def test_a_wrong_initial_state_or_leading_zero_is_refused():
    x = np.ones((10, 3))
    with pytest.raises(ValueError, match="zi"):
        all_pole([1.0, -0.5, 0.1], x, zi=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="leading"):
        all_pole([0.0, 1.0], x)
