"""
Speed of the MPCs on the study's Table 3 problem (``MpcSettings()`` defaults: p = 5, m = 1,
weights 0.7 / 10 / 0.15, command in [0.23, 1], soft comfort band 24-27 °C, slack weight 1e5),
beside the same QP in CVXPY + Clarabel and the same MPC in do-mpc (CasADi + IPOPT), all
measured in the same run on realistic data: the (observation, forecast) pairs of a closed-loop
run on the default plant, replayed.

Rows:

1. hvaclab ``mpc``: a full ``step`` (Kalman update, QP build, DAQP solve) on the fast path (the
   default: numba kernels, a reused DAQP workspace) and on the numpy reference
   (``MPC(..., fast=False)``, the implementation before), their replays interleaved in the same
   run; and the QP alone (``optimal_moves`` at precomputed estimates, the reference's).
2. CVXPY + Clarabel: the same QP written from its definition (as
   ``tests/control/test_mpc.py``), with Parameters for the state-dependent data, built once
   and re-solved; its first move is checked against hvaclab's.
3. do-mpc: the same model and weights as closely as do-mpc allows (see the printed notes),
   ``make_step(x0)`` at hvaclab's estimates.
4. hvaclab ``mpc-economic``: a full step over the replay of its own closed-loop run, fast
   path and reference interleaved as in 1.

Run: ``python benchmarks/bench_mpc.py``. Prints the figures. The peers are not hvaclab
dependencies; install them by hand (``pip install cvxpy clarabel do-mpc``) to compare.
"""

from __future__ import annotations

import contextlib
import gc
import io
import os
import platform
import sys
import time
import warnings
from dataclasses import dataclass

import numpy as np

from hvaclab.control.base import Controller
from hvaclab.control.economic import EconomicMPC, make_economic
from hvaclab.control.mpc import MPC, MpcSettings
from hvaclab.design import economic_models, mpc_model
from hvaclab.plant.plant import Plant
from hvaclab.sim import run_closed_loop

EPISODES = 7  # 7 x 288 = 2016 timed steps
PEER_STEPS = 288  # one episode for do-mpc
WARMUP = 50
AGREEMENT_TOL = 1e-5


# -- recording and timing ------------------------------------------------------------------


class Recorder(Controller):
    """A controller wrapper that records what the closed loop hands to ``step``."""

    def __init__(self, controller):
        self.inner = controller
        self.id = controller.id
        self.sample_time = controller.sample_time
        self.horizon = controller.horizon
        self.calls: list[tuple[dict, object]] = []

    def reset(self, *, seed=None):
        self.calls.clear()
        self.inner.reset(seed=seed)

    def step(self, observation, forecast):
        self.calls.append((dict(observation), forecast))
        return self.inner.step(observation, forecast)

    def info(self):
        return self.inner.info()


def record_episode(controller) -> list[tuple[dict, object]]:
    """The (observation, forecast) pairs of one closed-loop run on the default plant."""
    recorder = Recorder(controller)
    run_closed_loop(recorder)
    return list(recorder.calls)


@contextlib.contextmanager
def gc_off():
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        gc.enable()


def time_replay(controller, episode, episodes: int) -> np.ndarray:
    """Wall time [us] of ``controller.step`` over ``episodes`` replays (reset between)."""
    controller.reset()
    for obs, fc in episode:  # warm-up episode, untimed
        controller.step(obs, fc)
    times = []
    clock = time.perf_counter
    with gc_off():
        for _ in range(episodes):
            controller.reset()
            for obs, fc in episode:
                start = clock()
                controller.step(obs, fc)
                times.append(clock() - start)
    return 1e6 * np.asarray(times)


def time_replays(
    controllers: dict, episode, episodes: int
) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """
    :func:`time_replay` for several controllers at once, their episodes interleaved (the
    order alternating from one episode to the next), so that the machine's load falls on all
    alike. Also the largest command difference from the first controller's, per controller.
    """
    names = list(controllers)
    for name in names:  # warm-up episode, untimed
        controllers[name].reset()
        for obs, fc in episode:
            controllers[name].step(obs, fc)
    times: dict[str, list[float]] = {name: [] for name in names}
    commands: dict[str, list[float]] = {name: [] for name in names}
    clock = time.perf_counter
    with gc_off():
        for k in range(episodes):
            for name in names if k % 2 == 0 else names[::-1]:
                controller, out, moves = controllers[name], times[name], commands[name]
                controller.reset()
                for obs, fc in episode:
                    start = clock()
                    u = controller.step(obs, fc)
                    out.append(clock() - start)
                    moves.append(u)
    first = np.asarray(commands[names[0]])
    diffs = {name: float(np.max(np.abs(np.asarray(commands[name]) - first))) for name in names}
    return {name: 1e6 * np.asarray(times[name]) for name in names}, diffs


def first_step_us(controller, observation, forecast) -> float:
    """Wall time [us] of a fresh controller's first ``step`` in this process (for the fast
    paths: numba loading its cached kernels, or compiling them if there is no cache)."""
    start = time.perf_counter()
    controller.step(observation, forecast)
    return 1e6 * (time.perf_counter() - start)


def time_calls(func, cases) -> np.ndarray:
    """Wall time [us] of ``func(*case)`` for each case, after ``WARMUP`` untimed calls."""
    for case in cases[:WARMUP]:
        func(*case)
    times = []
    clock = time.perf_counter
    with gc_off():
        for case in cases:
            start = clock()
            func(*case)
            times.append(clock() - start)
    return 1e6 * np.asarray(times)


def preview(forecast, p: int) -> np.ndarray:
    """Outdoor temperature at k..k+p (a short forecast holds its last value), as MPC.step."""
    d = np.asarray(forecast.temp_out[: p + 1], dtype=float)
    return np.concatenate([d, np.full(p + 1 - d.size, d[-1])]) if d.size < p + 1 else d


@dataclass
class QpCase:
    """The state-dependent data of one QP, and hvaclab's solution."""

    xa: np.ndarray
    d: np.ndarray
    reference: np.ndarray
    u_prev: float
    z: np.ndarray


def qp_cases(mpc: MPC, episode) -> list[QpCase]:
    """Replay an episode through the estimator; the QP data and DAQP's optimum at each step."""
    s = mpc.settings
    p = s.prediction_horizon
    mpc.reset()
    cases = []
    for obs, fc in episode:
        d = preview(fc, p)
        xa = mpc.estimate(obs, float(d[0])).copy()
        reference = np.full(p, s.setpoint)
        u_prev = float(obs["command"])
        z, status, _ = mpc.optimal_moves(xa, d, reference, u_prev)
        if status < 1:
            raise RuntimeError(f"DAQP failed (status {status}) at t = {obs['time']}")
        cases.append(QpCase(xa, d, reference, u_prev, z))
    return cases


# -- CVXPY + Clarabel ------------------------------------------------------------------------


class CvxpyMpc:
    """The Table 3 QP from its definition (explicit states), built once with Parameters."""

    def __init__(self, model, s: MpcSettings):
        import cvxpy as cp

        self.cp = cp
        p, m = s.prediction_horizon, s.control_horizon
        row = model.output_names.index("temp_in")
        a, b, e = np.asarray(model.A), np.asarray(model.B)[:, 0], np.asarray(model.E)[:, 0]
        c, du, dd = np.asarray(model.C)[row], model.D[row, 0], model.F[row, 0]
        n = a.shape[0]
        self.x0, self.w = cp.Parameter(n), cp.Parameter()
        self.d, self.ref = cp.Parameter(p + 1), cp.Parameter(p)
        self.u_prev = cp.Parameter()
        self.v, self.eps = cp.Variable(m), cp.Variable()
        u = [self.v[min(i, m - 1)] for i in range(p + 1)]
        x = [self.x0]
        for i in range(p):
            x.append(a @ x[-1] + b * u[i] + e * self.d[i])
        y = [c @ x[i] + du * u[i] + dd * self.d[i] + self.w for i in range(1, p + 1)]
        wy, wu, wdu = (s.weight_output / s.output_scale, s.weight_mv / s.mv_scale,
                       s.weight_mv_rate / s.mv_scale)  # fmt: skip
        cost = sum(cp.square(wy * (self.ref[i] - y[i])) for i in range(p))
        cost += sum(cp.square(wu * (u[i] - s.mv_target)) for i in range(p))
        cost += sum(cp.square(wdu * (u[i] - (self.u_prev if i == 0 else u[i - 1])))
                    for i in range(p))  # fmt: skip
        cost += s.slack_weight * cp.square(self.eps)
        cons = [self.v >= s.mv_min, self.v <= s.mv_max, self.eps >= 0]
        if s.band is not None:
            cons += [yi <= s.band.upper + self.eps for yi in y]
            cons += [yi >= s.band.lower - self.eps for yi in y]
        self.problem = cp.Problem(cp.Minimize(cost), cons)
        if not self.problem.is_dpp():
            raise RuntimeError("the CVXPY problem is not DPP: it would be rebuilt every solve")
        self.n = n
        self.solver_us: list[float] = []  # Clarabel's own solve time per call

    def solve(self, xa, d, reference, u_prev) -> float:
        self.x0.value, self.w.value = xa[: self.n], float(xa[self.n])
        self.d.value, self.ref.value, self.u_prev.value = d, reference, u_prev
        self.problem.solve(solver=self.cp.CLARABEL, warm_start=True)
        self.solver_us.append(1e6 * self.problem.solver_stats.solve_time)
        return float(self.v.value[0])


# -- do-mpc ----------------------------------------------------------------------------------

DOMPC_NOTES = (
    "do-mpc has no control horizon: n_horizon = 5 with all 5 moves free (Table 3: m = 1)",
    "do-mpc's soft constraints are priced linearly: 1e5 * eps (hvaclab: 1e5 * eps^2), one "
    "slack per constraint row for the horizon (nl_cons_single_slack; hvaclab: one slack)",
    "y(k+p) is bounded through a one-step-ahead expression at k+p-1 (no terminal nl_cons), "
    "so do-mpc has 4 slack entries (upper/lower of y(k+1..k+p-1) and of y(k+p))",
    "output tracking at k+1..k+p and the band at k+1..k+p are exact (tvp gates drop k); "
    "the feedthrough at k+p uses the held last move (an extra state u_last)",
    "x0 = hvaclab's Kalman estimate (do-mpc only solves); u0 = the applied command",
)


def temp_in_states(c_row, a) -> np.ndarray:
    """Indices of the states that reach the controlled output (the rest never affect it)."""
    keep = set(np.flatnonzero(c_row))
    while True:
        grown = keep | {j for i in keep for j in np.flatnonzero(a[i])}
        if grown == keep:
            return np.array(sorted(keep))
        keep = grown


class DoMpc:
    """The Table 3 MPC in do-mpc (discrete linear model, tvp preview, output integrator)."""

    def __init__(self, model, s: MpcSettings):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import casadi
            import do_mpc
        p = s.prediction_horizon
        row = model.output_names.index("temp_in")
        a_full = np.asarray(model.A)
        idx = temp_in_states(np.asarray(model.C)[row], a_full)
        # casadi matrices: numpy's matmul on a casadi symbol is deprecated in casadi 3.8.
        a = casadi.DM(a_full[np.ix_(idx, idx)])
        b, e = casadi.DM(np.asarray(model.B)[idx, 0:1]), casadi.DM(np.asarray(model.E)[idx, 0:1])
        c = casadi.DM(np.asarray(model.C)[row : row + 1, idx])
        du, dd = float(model.D[row, 0]), float(model.F[row, 0])
        self.idx, self.n_full, self.p = idx, a_full.shape[0], p

        mdl = do_mpc.model.Model("discrete")
        x = mdl.set_variable("_x", "x", shape=(len(idx), 1))
        w = mdl.set_variable("_x", "w")  # integrating output disturbance
        mdl.set_variable("_x", "u_last")  # the last move (feedthrough at k+p)
        u = mdl.set_variable("_u", "u")
        d = mdl.set_variable("_tvp", "d")
        mdl.set_variable("_tvp", "d_next")
        mdl.set_variable("_tvp", "at_k1")  # 1 for the stages k+1..k+p-1
        mdl.set_variable("_tvp", "at_last")  # 1 at stage k+p-1
        mdl.set_rhs("x", a @ x + b @ u + e @ d)
        mdl.set_rhs("w", w)
        mdl.set_rhs("u_last", u)
        mdl.setup()
        # The controller's expressions must use the model's symbols after setup.
        x, w, u_last, u = mdl.x["x"], mdl.x["w"], mdl.x["u_last"], mdl.u["u"]
        d, d_next = mdl.tvp["d"], mdl.tvp["d_next"]
        at_k1, at_last = mdl.tvp["at_k1"], mdl.tvp["at_last"]
        x_next = a @ x + b @ u + e @ d
        y = c @ x + du * u + dd * d + w
        y_next = c @ x_next + du * u + dd * d_next + w  # exact at stage p-1 (held move)
        y_end = c @ x + du * u_last + dd * d + w  # y(k+p) in the terminal cost

        wy2 = (s.weight_output / s.output_scale) ** 2
        wu2 = (s.weight_mv / s.mv_scale) ** 2
        wdu2 = (s.weight_mv_rate / s.mv_scale) ** 2
        mpc = do_mpc.controller.MPC(mdl)
        mpc.settings.n_horizon = p
        mpc.settings.t_step = s.sample_time
        mpc.settings.n_robust = 0
        mpc.settings.store_full_solution = False
        mpc.settings.nl_cons_single_slack = True
        mpc.settings.supress_ipopt_output()
        lterm = at_k1 * wy2 * (s.setpoint - y) ** 2 + wu2 * (u - s.mv_target) ** 2
        mterm = wy2 * (s.setpoint - y_end) ** 2
        mpc.set_objective(lterm=lterm, mterm=mterm)
        mpc.set_rterm(u=wdu2)
        mpc.bounds["lower", "_u", "u"] = s.mv_min
        mpc.bounds["upper", "_u", "u"] = s.mv_max
        band = s.band
        rows = casadi.vertcat(
            at_k1 * (y - band.upper), at_k1 * (band.lower - y),
            at_last * (y_next - band.upper), at_last * (band.lower - y_next),
        )  # fmt: skip
        # The single slack's cost is added at every stage: 1e5 / p per stage = 1e5 in all.
        mpc.set_nl_cons("band", rows, ub=0.0, soft_constraint=True,
                        penalty_term_cons=s.slack_weight / p)  # fmt: skip
        self._template = mpc.get_tvp_template()
        self._preview = np.zeros(p + 1)
        mpc.set_tvp_fun(self._tvp)
        with warnings.catch_warnings():  # do-mpc 5.1's own np.any on a casadi DM (casadi 3.8)
            warnings.simplefilter("ignore", FutureWarning)
            mpc.setup()
        self.mpc = mpc

    def _tvp(self, t_now):
        tpl, d, p = self._template, self._preview, self.p
        for k in range(p + 1):
            tpl["_tvp", k, "d"] = d[k]
            tpl["_tvp", k, "d_next"] = d[min(k + 1, p)]
            tpl["_tvp", k, "at_k1"] = 1.0 if k >= 1 else 0.0
            tpl["_tvp", k, "at_last"] = 1.0 if k == p - 1 else 0.0
        return tpl

    def x0(self, case: QpCase) -> np.ndarray:
        return np.concatenate([case.xa[self.idx], [case.xa[self.n_full], case.u_prev]])

    def prepare(self, case: QpCase) -> np.ndarray:
        """Load the case's preview and last move; returns x0 for ``make_step``."""
        self._preview[:] = case.d
        self.mpc.u0 = np.array([[case.u_prev]])
        return self.x0(case)

    def first_move(self, case: QpCase) -> float:
        return float(self.mpc.make_step(self.prepare(case))[0, 0])


def time_dompc(dompc: DoMpc, cases: list[QpCase]) -> tuple[np.ndarray, np.ndarray]:
    """Wall time [us] of ``make_step(x0)`` per case, and the first moves."""
    dompc.mpc.x0 = dompc.x0(cases[0])
    dompc.mpc.set_initial_guess()
    sink = io.StringIO()
    with contextlib.redirect_stdout(sink):
        for case in cases[:WARMUP]:
            dompc.first_move(case)
        times, moves = [], []
        clock = time.perf_counter
        with gc_off():
            for case in cases:
                x0 = dompc.prepare(case)
                start = clock()
                u0 = dompc.mpc.make_step(x0)
                times.append(clock() - start)
                moves.append(float(u0[0, 0]))
    return 1e6 * np.asarray(times), np.asarray(moves)


# -- report ----------------------------------------------------------------------------------


def stats(times_us: np.ndarray) -> tuple[float, float]:
    return float(np.median(times_us)), float(np.percentile(times_us, 99))


def print_machine() -> None:
    from importlib import metadata

    print(f"Machine: {platform.machine()}, os.cpu_count() = {os.cpu_count()}, "
          f"Python {platform.python_version()} ({platform.python_implementation()}), "
          f"{platform.system()} {platform.release()}")  # fmt: skip
    versions = []
    for name in ("numpy", "daqp", "cvxpy", "clarabel", "casadi", "do-mpc"):
        try:
            versions.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{name} missing")
    print("Versions: " + ", ".join(versions))


def print_table(rows, base_step: tuple[float, float], base_qp: tuple[float, float]) -> None:
    head = (f"{'':<52} {'calls':>6} {'median us':>10} {'p99 us':>9}"
            f" {'/hv step':>14} {'/hv QP':>14}")  # fmt: skip
    print(head)
    print("-" * len(head))
    for label, times in rows:
        if times is None:
            print(f"{label:<52} {'skipped':>6}")
            continue
        med, p99 = stats(times)
        r_step = f"{med / base_step[0]:.1f} / {p99 / base_step[1]:.1f}"
        r_qp = f"{med / base_qp[0]:.1f} / {p99 / base_qp[1]:.1f}"
        print(f"{label:<52} {len(times):>6} {med:>10.1f} {p99:>9.1f} {r_step:>14} {r_qp:>14}")
    print("Ratios: median / p99, peer (or row) over hvaclab mpc's fast step and QP-only rows.")


def main() -> None:
    print_machine()
    plant = Plant()
    settings = MpcSettings(mv_min=plant.heat_pump.command_min)  # Table 3 on the unit's range
    print(
        f"Problem: Table 3, p = {settings.prediction_horizon}, m = {settings.control_horizon}"
        f", weights {settings.weight_output} / {settings.weight_mv} / "
        f"{settings.weight_mv_rate}, MV in [{settings.mv_min}, {settings.mv_max}], soft band "
        f"{settings.band.lower}-{settings.band.upper} °C, slack weight {settings.slack_weight:g}"
    )
    model = mpc_model(plant)
    print(f"Model: {model.A.shape[0]} states, outputs {', '.join(model.output_names)}")
    notes = []

    # 1. hvaclab mpc: full step over replays of its own closed-loop run, the fast path and the
    # reference interleaved; the QP alone.
    episode = record_episode(MPC(model, settings, fast=False))
    first_us = first_step_us(MPC(model, settings), *episode[0])
    mpc = MPC(model, settings)
    steps, diffs = time_replays(
        {"fast": mpc, "reference": MPC(model, settings, fast=False)}, episode, EPISODES
    )
    step_times = steps["fast"]
    cases = qp_cases(MPC(model, settings, fast=False), episode) * EPISODES
    qp_times = time_calls(mpc.optimal_moves, [(c.xa, c.d, c.reference, c.u_prev) for c in cases])
    n_episode = len(episode)
    active = sum(c.z[-1] > 1e-6 for c in cases[:n_episode])
    print(
        f"Replay: {n_episode} steps per episode x {EPISODES}; the soft band is active "
        f"(slack > 1e-6) at {active} of {n_episode} steps"
    )
    rows = [("hvaclab mpc: step, fast path (default)", step_times),
            ("hvaclab mpc: step, reference (fast=False, before)", steps["reference"]),
            ("hvaclab mpc: QP only (optimal_moves, reference)", qp_times)]  # fmt: skip
    notes.append(
        f"hvaclab mpc fast path vs reference: max |du| = {diffs['reference']:.1e} over "
        f"{EPISODES * n_episode} replayed steps; a fresh MPC's first fast step in this process "
        f"(numba loading its cached kernels; compiling them, without a cache) took "
        f"{first_us / 1e3:.0f} ms"
    )

    # 2. CVXPY + Clarabel, the same QP re-solved with new Parameters.
    try:
        cvx = CvxpyMpc(model, settings)
    except ImportError as exc:
        notes.append(f"CVXPY + Clarabel skipped: {exc}")
        rows.append(("CVXPY + Clarabel: problem.solve (Parameters)", None))
    else:
        args = [(c.xa, c.d, c.reference, c.u_prev) for c in cases]
        rows.append(("CVXPY + Clarabel: problem.solve (Parameters)", time_calls(cvx.solve, args)))
        inner = stats(np.asarray(cvx.solver_us[-len(args) :]))
        notes.append(
            f"CVXPY + Clarabel: Clarabel's own solve time {inner[0]:.1f} / {inner[1]:.1f} us "
            "(median / p99); the rest of the wall time is CVXPY's parameter mapping and "
            "interface. warm_start=True reuses the Clarabel solver object where CVXPY allows; "
            "an interior-point method does not warm-start its iterates"
        )
        diff = max(
            abs(cvx.solve(*a) - c.z[0]) for a, c in zip(args[:n_episode], cases, strict=False)
        )
        verdict = "agrees" if diff <= AGREEMENT_TOL else "DISAGREES"
        notes.append(f"CVXPY + Clarabel first move vs hvaclab: max |du| = {diff:.2e} over "
                     f"{n_episode} QPs ({verdict} to {AGREEMENT_TOL:g})")  # fmt: skip

    # 3. do-mpc, make_step at hvaclab's estimates over one episode.
    try:
        dompc = DoMpc(model, settings)
    except Exception as exc:  # not installed, or failed to set up
        notes.append(f"do-mpc skipped: {type(exc).__name__}: {exc}")
        rows.append(("do-mpc (CasADi + IPOPT): make_step(x0)", None))
    else:
        dompc_times, moves = time_dompc(dompc, cases[:PEER_STEPS])
        rows.append(("do-mpc (CasADi + IPOPT): make_step(x0)", dompc_times))
        notes.extend(dompc_agreement(model, settings, cases[:PEER_STEPS], moves))
        notes.extend(f"do-mpc difference: {note}" for note in DOMPC_NOTES)
        notes.append(
            f"do-mpc model: the {len(dompc.idx)} of {dompc.n_full} states that reach temp_in "
            "(exact: the others never affect it) + w + u_last; hvaclab condenses the full "
            "model offline, so its per-step cost barely depends on the state count"
        )

    # 4. mpc-economic, over replays of its own closed-loop run, fast path and reference.
    economic = make_economic(economic_models(plant))
    eco_reference = EconomicMPC(economic.model, economic.power, economic.settings, fast=False)
    eco_episode = record_episode(eco_reference)
    eco_steps, eco_diffs = time_replays(
        {"fast": economic, "reference": eco_reference}, eco_episode, EPISODES
    )
    rows.append(("hvaclab mpc-economic: step (MIQP, DAQP B&B), fast", eco_steps["fast"]))
    rows.append(("hvaclab mpc-economic: step, reference (before)", eco_steps["reference"]))
    notes.append(
        f"hvaclab mpc-economic fast path vs reference: max |du| = {eco_diffs['reference']:.1e}"
        f" over {EPISODES * len(eco_episode)} replayed steps"
    )

    print()
    print_table(rows, stats(step_times), stats(qp_times))
    print()
    for note in notes:
        print(f"- {note}")


def dompc_agreement(model, settings: MpcSettings, cases: list[QpCase], moves) -> list[str]:
    """do-mpc's first moves against hvaclab's with the same free moves (m = p)."""
    import dataclasses

    free = MPC(model, dataclasses.replace(settings, control_horizon=settings.prediction_horizon))
    z = [free.optimal_moves(c.xa, c.d, c.reference, c.u_prev)[0] for c in cases]
    first = np.array([zi[0] for zi in z])
    inactive = np.array([zi[-1] <= 1e-6 for zi in z])
    diff = np.abs(moves - first)
    plain, soft = diff[inactive].max(initial=0.0), diff[~inactive].max(initial=0.0)
    table3 = np.abs(moves - np.array([c.z[0] for c in cases]))
    return [
        f"do-mpc first move vs hvaclab with m = p: max |du| = {plain:.2e} at the "
        f"{inactive.sum()} steps without slack, {soft:.2e} at the {(~inactive).sum()} with "
        "slack (linear vs quadratic penalty)",
        f"do-mpc first move vs hvaclab Table 3 (m = 1): max |du| = {table3.max():.2e}, "
        f"median {np.median(table3):.2e} (different problems: m = 5 vs m = 1)",
    ]


if __name__ == "__main__":
    sys.exit(main())
