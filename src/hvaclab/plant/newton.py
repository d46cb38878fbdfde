"""The damped two-unknown Newton iteration the cycle solvers share (cooling and heating)."""

from __future__ import annotations

import numpy as np


def newton2(residuals, x, y, x_bounds, y_bounds, tol, max_iter, step_limit=(4.0, 4.0)):
    """
    Damped Newton iteration on two equations in two unknowns, vectorised over points.

    ``residuals(x, y, index)`` returns the two residual arrays at the points ``index`` (``x``,
    ``y`` holding those points' values). The Jacobian comes from forward differences; steps are
    clipped to ``step_limit`` and iterates to the bounds. A point stops iterating once its step
    falls below ``tol`` (only the others are evaluated further: a map's points converge at
    different rates). Returns ``x, y, converged`` (residuals below 1e-6 kW and steps below tol).
    """
    x, y = x.copy(), y.copy()
    n = x.size
    lo_x, hi_x = (np.broadcast_to(np.asarray(b, dtype=float), (n,)) for b in x_bounds)
    lo_y, hi_y = (np.broadcast_to(np.asarray(b, dtype=float), (n,)) for b in y_bounds)
    h = 1e-4 * np.array([1.0, step_limit[1] / step_limit[0]])
    converged = np.zeros(n, dtype=bool)
    active = np.arange(n)
    for _ in range(max_iter):
        xa, ya = x[active], y[active]
        # The two calls at x first: remember_last then reuses their part in x alone.
        r1, r2 = residuals(xa, ya, active)
        c1, c2 = residuals(xa, ya + h[1], active)
        a1, a2 = residuals(xa + h[0], ya, active)
        j11, j21 = (a1 - r1) / h[0], (a2 - r2) / h[0]
        j12, j22 = (c1 - r1) / h[1], (c2 - r2) / h[1]
        det = j11 * j22 - j12 * j21
        with np.errstate(divide="ignore", invalid="ignore"):
            dx = -(j22 * r1 - j12 * r2) / det
            dy = -(-j21 * r1 + j11 * r2) / det
        dx = np.clip(np.nan_to_num(dx), -step_limit[0], step_limit[0])
        dy = np.clip(np.nan_to_num(dy), -step_limit[1], step_limit[1])
        x[active] = np.clip(xa + dx, lo_x[active], hi_x[active])
        y[active] = np.clip(ya + dy, lo_y[active], hi_y[active])
        done = (np.abs(dx) < tol) & (np.abs(dy) < tol)
        converged[active[done]] = True
        active = active[~done]
        if active.size == 0:
            break
    r1, r2 = residuals(x, y, np.arange(n))
    ok = converged & (np.abs(r1) < 1e-6) & (np.abs(r2) < 1e-6)
    return x, y, ok


def remember_last(function):
    """
    ``function(x, index)``, which returns its last result again for the same ``x`` and ``index``.

    :func:`newton2` evaluates the residuals at ``(x, y + h)`` and ``(x, y - h)`` with the very
    array ``x`` of ``(x, y)``: a part of the residuals that depends on ``x`` alone (a cycle's
    evaporator, most of a map's cost) is then computed once for the three. ``x`` is matched by
    identity (the object is held, so its id cannot be reused), ``index`` by value.
    """
    last: list = [None, None, None]

    def remembered(x, index):
        if x is last[0] and (index is last[1] or np.array_equal(index, last[1])):
            return last[2]
        result = function(x, index)
        last[:] = [x, index, result]
        return result

    return remembered
