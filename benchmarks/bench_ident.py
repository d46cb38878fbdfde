"""
Speed of the identification: the full order search (5 outputs x 48 ARX structures, fits and
test-part simulations and one-step predictions) on 48 h of synthetic data sampled at 600 s
(N = 288) and at 60 s (N = 2880), and one ARX fit beside the same fit by SIPPY and
SysIdentPy when they are installed (measured in the same run).

Run: ``python benchmarks/bench_ident.py``. Prints the figures. The peers are not hvaclab
dependencies; install them by hand (``pip install sippy-unipi sysidentpy``) to compare.
"""

from __future__ import annotations

import contextlib
import io
import statistics
import time
import warnings

import numpy as np
import scipy.signal

from hvaclab.ident import ArxModel, order_search, select_structure

HOURS = 48.0
OUTPUTS = ("temp_in", "power_elec", "power_cond", "power_cool", "power_house")
BUDGET_SECONDS = 1.0  # docs/DESIGN performance budget for the grid search


def synthetic(n_samples: int, seed: int = 0) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Step-excited speed, a daily outdoor-temperature wave, five second-order outputs."""
    rng = np.random.default_rng(seed)
    dt = HOURS * 3600.0 / n_samples
    hold = max(1, round(1800.0 / dt))  # a new speed level every 30 min
    speed = np.repeat(rng.choice([0.0, 0.23, 0.6, 1.0], n_samples // hold + 1), hold)
    speed = speed[:n_samples]
    hours = np.arange(n_samples) * dt / 3600.0
    temp_out = 31.0 + 7.0 * np.sin(2 * np.pi * (hours - 9.0) / 24.0)
    temp_out = temp_out + 0.2 * rng.standard_normal(n_samples)
    u = np.column_stack([speed, temp_out])
    pole = np.exp(-dt / 3600.0)  # about an hour's time constant
    outputs = {}
    for i, name in enumerate(OUTPUTS):
        a = [1.0, -(pole + 0.5), 0.5 * pole]
        gain = [(-3.0, 0.5), (2000.0, 30.0), (9000.0, 60.0), (7000.0, 40.0), (500.0, 300.0)][i]
        y = scipy.signal.lfilter([0.0, gain[0]], a, speed) * (1 - pole)
        y += scipy.signal.lfilter([0.0, gain[1]], a, temp_out) * (1 - pole)
        outputs[name] = y + 0.01 * np.std(y) * rng.standard_normal(n_samples)
    return outputs, u


def time_it(func, repeats: int) -> float:
    """Median wall time of ``repeats`` calls. [s]"""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        func()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def bench_grid() -> None:
    print("Order search, 5 outputs x 48 structures (na 1-4, nb 1-4, nk 0-2), 70/30 split")
    print(f"{'sampling':>10} {'N':>6} {'median s':>10} {'ms per row':>11}  selected")
    for dt in (600.0, 60.0):
        n = round(HOURS * 3600.0 / dt)
        outputs, u = synthetic(n)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            seconds = time_it(lambda o=outputs, u=u: order_search(o, u), repeats=7)
            table = order_search(outputs, u)
        label = select_structure(table)["selected"].label
        per_fit = seconds / len(table) * 1e3
        print(f"{dt:>8.0f} s {n:>6} {seconds:>10.3f} {per_fit:>11.2f}  {label}")
        status = "within" if seconds <= BUDGET_SECONDS else "OVER"
        print(f"{'':>18}{status} the {BUDGET_SECONDS:g} s budget")


def bench_peers() -> None:
    n = 2880
    outputs, u = synthetic(n)
    y = outputs["temp_in"]
    na, nb, nk = 2, 2, 1
    print(f"\nOne MISO ARX({na},{nb},{nk}) fit, 2 inputs, N = {n} (median of 20)")
    ours = time_it(lambda: ArxModel(na=na, nb=nb, nk=nk).fit(y, u), repeats=20)
    model = ArxModel(na=na, nb=nb, nk=nk).fit(y, u)
    print(f"  {'hvaclab ArxModel.fit (QR)':<46} {ours * 1e3:9.3f} ms")

    try:
        from sippy_unipi import system_identification
        from sippy_unipi.arxMIMO import ARX_MISO_id
    except ImportError:
        print("  SIPPY (sippy-unipi): not installed, not measured")
    else:
        theta = nk - 1  # SIPPY's delay counts from u(t-1): theta = nk - 1

        def sippy_core():
            return ARX_MISO_id(y.copy(), u.T.copy(), na, [nb, nb], [theta, theta])

        def sippy_public():
            with contextlib.redirect_stdout(io.StringIO()):
                return system_identification(
                    y, u.T, "ARX", ARX_orders=[[na], [[nb, nb]], [[theta, theta]]]
                )

        core = time_it(sippy_core, repeats=20)
        public = time_it(sippy_public, repeats=5)
        den, num, *_ = sippy_core()
        diff = max(
            np.max(np.abs(den[0, 1 : na + 1] - model.a_)),
            *(np.max(np.abs(num[j, :nb] - model.b_[j])) for j in range(2)),
        )
        print(f"  {'SIPPY ARX_MISO_id (loop-built Phi, pinv)':<46} {core * 1e3:9.3f} ms")
        print(f"  {'SIPPY system_identification(ARX)':<46} {public * 1e3:9.3f} ms")
        print(f"  {'':<4}same coefficients as hvaclab to {diff:.1e}")

    try:
        from sysidentpy.basis_function import Polynomial
        from sysidentpy.model_structure_selection import FROLS
        from sysidentpy.parameter_estimation import LeastSquares
    except ImportError:
        print("  SysIdentPy: not installed, not measured")
    else:
        if nk < 1:
            print("  SysIdentPy: no direct feedthrough (xlag >= 1), not measured for nk = 0")
            return

        def sysidentpy_fit():
            frols = FROLS(
                order_selection=False,
                n_terms=na + 2 * nb + 1,  # its degree-1 basis includes a constant term
                ylag=na,
                xlag=[list(range(nk, nk + nb))] * 2,
                estimator=LeastSquares(),
                basis_function=Polynomial(degree=1),
            )
            frols.fit(X=u, y=y[:, None])
            return frols

        peer = time_it(sysidentpy_fit, repeats=5)
        print(f"  {'SysIdentPy FROLS, 7 fixed terms (ERR ranking)':<46} {peer * 1e3:9.3f} ms")


if __name__ == "__main__":
    bench_grid()
    bench_peers()
