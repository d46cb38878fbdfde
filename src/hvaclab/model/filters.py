"""
The all-pole filter :math:`y = x / A(q)` of the identification's simulations, compiled.

``scipy.signal.lfilter([1], a, x, zi=zi)`` computes the same, in the same order of operations
(its transposed direct form II), so the results are bit-for-bit equal (tested); it is written
here because importing ``scipy.signal`` costs about 0.35 s, a sixth of a benchmark's start,
for this one filter.
"""

from __future__ import annotations

import numpy as np

from hvaclab._compat import njit


@njit(cache=True, nogil=True)
def _all_pole(a, x, z, y) -> None:  # pragma: no cover - compiled
    n_taps = a.size - 1
    for t in range(x.shape[0]):
        for c in range(x.shape[1]):
            out = z[0, c] + x[t, c]
            for m in range(n_taps - 1):
                z[m, c] = z[m + 1, c] - out * a[m + 1]
            z[n_taps - 1, c] = 0.0 - out * a[n_taps]
            y[t, c] = out


def all_pole(a_poly, x, zi=None) -> np.ndarray:
    """
    Filter ``x`` along its first axis by :math:`1/A(q)`, ``a_poly = [1, a_1, ..., a_na]``.

    Parameters
    ----------
    a_poly : array-like
        Denominator, leading coefficient 1 (normalised here otherwise).
    x : array-like, shape (n,) or (n, m)
        Input; each column filtered alone.
    zi : array-like, shape (na,) or (na, m), optional
        Initial state of the transposed direct form II (``scipy.signal.lfilter``'s ``zi``);
        zero by default.

    Returns
    -------
    ndarray
        Same shape as ``x``.
    """
    a = np.asarray(a_poly, dtype=float)
    x = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size == 0 or a[0] == 0.0:
        raise ValueError("a_poly must be a non-empty vector with a non-zero leading coefficient")
    if a[0] != 1.0:  # as lfilter: both polynomials divided by a_0
        x = x * (1.0 / a[0])
        a = a / a[0]
    if a.size == 1:
        return x.copy()
    columns = x.reshape(x.shape[0], -1)
    z = np.zeros((a.size - 1, columns.shape[1]))
    if zi is not None:
        zi = np.asarray(zi, dtype=float)
        if zi.shape not in ((a.size - 1,), (a.size - 1, 1), z.shape):
            raise ValueError(f"zi of shape {zi.shape}: expected ({a.size - 1},) or {z.shape}")
        z[:] = zi.reshape(a.size - 1, -1)
    y = np.empty_like(columns)
    _all_pole(a, np.ascontiguousarray(columns), z, y)
    return y.reshape(x.shape)
