"""Quality measures against MathWorks' documented figures and hand computations."""

from __future__ import annotations

import numpy as np
import pytest

from hvaclab.errors import DataError
from hvaclab.ident.metrics import aic, aicc, bic, fit_percent, fpe, loss, naic

# MathWorks' documented example (System Identification Toolbox, "Loss Function and Model
# Quality Metrics"): V = 1.6575, N = 300, d = 6, one output.
V, N, D = 1.6575, 300, 6


def test_fpe_and_naic_match_matlab_documented_example():
    # Printed to 4 decimals: half a unit of the last digit is the tolerance.
    assert fpe(loss=V, n_samples=N, n_params=D) == pytest.approx(1.7252, abs=5e-5)
    assert naic(loss=V, n_samples=N, n_params=D) == pytest.approx(0.5453, abs=5e-5)


def test_aic_aicc_bic_match_matlab_documented_example():
    # Printed to 1 decimal: half a unit of the last digit.
    assert aic(V, N, D, n_outputs=1) == pytest.approx(1015.0, abs=0.05)
    assert aicc(V, N, D, n_outputs=1) == pytest.approx(1015.2, abs=0.05)
    assert bic(V, N, D, n_outputs=1) == pytest.approx(1037.2, abs=0.05)


def test_criteria_formulas_exactly():
    # The formulas of REFERENCE section 2 evaluated independently; only rounding differs (1e-12).
    v, n, d, ny = 0.37, 1000, 9, 2
    assert fpe(v, n, d) == pytest.approx(v * (1 + d / n) / (1 - d / n), rel=1e-12)
    assert naic(v, n, d) == pytest.approx(np.log(v) + 2 * d / n, rel=1e-12)
    ref_aic = n * np.log(v) + 2 * d + n * ny * (np.log(2 * np.pi) + 1)
    assert aic(v, n, d, ny) == pytest.approx(ref_aic, rel=1e-12)
    assert aicc(v, n, d, ny) == pytest.approx(ref_aic + 2 * d * (d + 1) / (n - d - 1), rel=1e-12)
    ref_bic = n * np.log(v) + n * (ny * np.log(2 * np.pi) + 1) + d * np.log(n)
    assert bic(v, n, d, ny) == pytest.approx(ref_bic, rel=1e-12)


def test_criteria_are_vectorised():
    losses = np.array([1.0, 2.0, 4.0])
    out = fpe(losses, 100, np.array([1, 2, 3]))
    assert isinstance(out, np.ndarray) and out.shape == (3,)
    assert out[1] == pytest.approx(2.0 * 1.02 / 0.98, rel=1e-12)
    assert isinstance(fpe(1.0, 100, 2), float)


def test_fpe_rejects_as_many_parameters_as_samples():
    with pytest.raises(DataError, match="fewer parameters than samples"):
        fpe(1.0, 6, 6)
    with pytest.raises(ValueError, match="N - d - 1"):
        aicc(1.0, 7, 6)


def test_loss_is_mse_for_one_output_and_determinant_for_several():
    e = np.array([1.0, -2.0, 3.0, 0.0])
    assert loss(e) == pytest.approx(14.0 / 4, rel=1e-15)  # exact up to one rounding
    e2 = np.array([[1.0, 0.0], [0.0, 2.0], [-1.0, 0.0], [0.0, -2.0]])
    # E'E/N = diag(0.5, 2) -> det 1.
    assert loss(e2) == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(DataError, match="NaN"):
        loss([1.0, np.nan])


def test_fit_percent_reference_points():
    y = np.array([1.0, 2.0, 3.0, 4.0])
    assert fit_percent(y, y) == pytest.approx(100.0, abs=1e-12)
    assert fit_percent(y, np.full(4, y.mean())) == pytest.approx(0.0, abs=1e-12)
    # ||y - yhat|| = 1, ||y - mean|| = sqrt(5): FIT = 100 (1 - 1/sqrt(5)), exact to rounding.
    y_hat = y + np.array([1.0, 0.0, 0.0, 0.0])
    assert fit_percent(y, y_hat) == pytest.approx(100 * (1 - 1 / np.sqrt(5)), rel=1e-12)


def test_fit_percent_per_column_and_diverged_prediction():
    y = np.column_stack([[1.0, 2.0, 3.0], [0.0, 0.0, 3.0]])
    out = fit_percent(y, y)
    assert out.shape == (2,) and np.allclose(out, 100.0, atol=1e-12)
    bad = fit_percent(np.array([1.0, 2.0, 3.0]), np.array([1.0, np.inf, np.nan]))
    assert bad == -np.inf


def test_fit_percent_rejects_constant_or_mismatched_data():
    with pytest.raises(DataError, match="constant"):
        fit_percent(np.ones(5), np.ones(5))
    with pytest.raises(ValueError, match="same shape"):
        fit_percent(np.arange(5.0), np.arange(4.0))
