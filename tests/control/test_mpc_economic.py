"""mpc-economic: the mixed-integer QP against brute force, the power model, closed loop, and
the fast step against the reference."""

from __future__ import annotations

import copy
import itertools
import pickle

import numpy as np
import pytest

from hvaclab import design
from hvaclab.control import check_controller, make
from hvaclab.control.economic import (
    COMPILED,
    EconomicModels,
    EconomicMPC,
    EconomicSettings,
    PowerModel,
    make_economic,
)
from hvaclab.errors import ConfigError
from hvaclab.plant.plant import Plant
from hvaclab.sim import Forecast, run_closed_loop

cp = pytest.importorskip("cvxpy")


@pytest.fixture(scope="module")
def models(default_economic_models):
    return default_economic_models


def test_power_model_fit_recovers_a_convex_law_and_never_goes_concave():
    rng = np.random.default_rng(0)
    u = np.concatenate([np.zeros(20), rng.uniform(0.23, 1.0, 200)])
    temp = rng.uniform(20, 40, u.size)
    true = PowerModel(p0=120.0, p1=1500.0, p2=600.0, p3=12.0, standby=8.0)
    fit = PowerModel.fit(u, temp, true(u, u > 0, temp))
    for name in ("p0", "p1", "p2", "p3", "standby"):
        assert getattr(fit, name) == pytest.approx(getattr(true, name), rel=1e-9, abs=1e-6)
    concave = PowerModel(p0=0.0, p1=3000.0, p2=-800.0, p3=0.0)
    refit = PowerModel.fit(u, temp, concave(u, u > 0, temp))
    assert refit.p2 == 0.0  # the convex fit's boundary


class _BruteForce:
    """Enumerate every on/off pattern of the binary blocks; solve each relaxed QP in cvxpy.

    The QP of each pattern is written once, its data (free response, linear cost, pattern) as
    cvxpy Parameters, and re-solved for each state: the same problems as writing them anew,
    without canonicalising 16 of them per state."""

    def __init__(self, mpc):
        h, nz = mpc._hessian, mpc._nz
        s = mpc.settings
        nb = len(s.blocks)
        self.mpc, self.n_binary = mpc, s.binary_blocks
        self.free = cp.Parameter(mpc._su.shape[0])
        self.f = cp.Parameter(nz)
        self.pattern = cp.Parameter(s.binary_blocks)
        self.z = z = cp.Variable(nz)
        u, delta, slack = z[:nb], z[nb : 2 * nb], z[2 * nb :]
        y = self.free + mpc._su @ z[: 2 * nb]
        slack_of_step = slack[mpc._block_of]  # one slack per block, shared by its steps
        cons = [
            u <= delta,
            u >= s.command_min * delta,
            delta >= 0,
            delta <= 1,
            slack >= 0,
            y - slack_of_step <= s.band.upper - s.margin,
            y + slack_of_step >= s.band.lower + s.margin,
            delta[: s.binary_blocks] == self.pattern,
        ]
        objective = 0.5 * cp.quad_form(z, cp.psd_wrap(h)) + self.f @ z
        self.problem = cp.Problem(cp.Minimize(objective), cons)

    def __call__(self, xa, d, u_prev):
        mpc, n = self.mpc, self.mpc._n
        self.free.value = mpc._sx @ xa[:n] + mpc._sd @ d + xa[n]
        self.f.value = _linear(mpc, xa, d, u_prev)
        best = (np.inf, None)
        for pattern in itertools.product([0.0, 1.0], repeat=self.n_binary):
            self.pattern.value = np.array(pattern)
            self.problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10,
                               tol_feas=1e-10)  # fmt: skip
            if self.problem.status == "optimal" and self.problem.value < best[0]:
                best = (self.problem.value, self.z.value.copy())
        return best


def test_branch_and_bound_finds_the_brute_force_optimum(models):
    # 40 random states and forecasts: the MIQP optimum (cost) from DAQP's branch and bound
    # equals the best of the 2^4 enumerated QPs (1e-6 relative on the cost: both exact up to
    # solver tolerances), and the on/off pattern of the first block agrees.
    mpc = EconomicMPC(models.model, models.power)
    rng = np.random.default_rng(5)
    p = mpc.settings.horizon
    nb = len(mpc.settings.blocks)
    brute_force = _BruteForce(mpc)
    seen_on = seen_off = 0
    for _ in range(40):
        temp_out = rng.uniform(22.0, 40.0)
        xa = mpc._estimator.steady_state(rng.uniform(24.5, 27.5), [0.5, 1.0], temp_out)
        d = temp_out + np.cumsum(rng.normal(0, 0.4, p + 1))
        u_prev = float(rng.choice([0.0, rng.uniform(0.23, 1.0)]))
        z, status, _ = mpc.optimal_moves(xa, d, u_prev)
        assert status >= 1
        cost_bb = 0.5 * z @ mpc._hessian @ z + _linear(mpc, xa, d, u_prev) @ z
        cost_bf, z_bf = brute_force(xa, d, u_prev)
        assert cost_bb == pytest.approx(cost_bf, rel=1e-6, abs=1e-9)
        assert round(z[nb]) == round(z_bf[nb])
        seen_on += z[nb] > 0.5
        seen_off += z[nb] < 0.5
    assert seen_on and seen_off


def _linear(mpc, xa, d, u_prev):
    return mpc.linear_cost(d, u_prev)


def test_objective_equals_energy_discomfort_and_rate_of_a_plan(models):
    # The QP's objective, for any plan z, is the plan's energy by the power model [kWh] plus
    # the priced discomfort and the rate penalty, up to terms that do not depend on z
    # (w u_prev^2). Checked on random feasible-looking plans (1e-9 relative).
    power = models.power
    mpc = EconomicMPC(models.model, power)
    s = mpc.settings
    nb, p = len(s.blocks), s.horizon
    hours = s.sample_time / 3600.0
    rng = np.random.default_rng(9)
    for _ in range(20):
        d = rng.uniform(22, 40) + np.cumsum(rng.normal(0, 0.5, p + 1))
        u_prev = rng.uniform(0, 1)
        on = rng.integers(0, 2, nb).astype(float)
        u = on * rng.uniform(0.23, 1.0, nb)
        slack = rng.uniform(0, 0.5, nb)  # one per block: the block's largest violation
        z = np.concatenate([u, on, slack])
        objective = 0.5 * z @ mpc._hessian @ z + mpc.linear_cost(d, u_prev) @ z
        steps = mpc._block_of
        energy = np.sum(power(u[steps], on[steps], d[:p]) - power.standby) * hours / 1e3
        lengths = np.asarray(s.blocks)
        discomfort = np.sum(
            lengths * (s.discomfort_price * slack + s.discomfort_price_quadratic * slack**2)
        )
        moves = np.concatenate([[u_prev], u])
        rate = s.weight_rate * np.sum(np.diff(moves) ** 2) - s.weight_rate * u_prev**2
        proximal = 0.5e-6 * np.sum(on**2)
        expected = energy + discomfort * hours + rate + proximal
        assert objective == pytest.approx(expected, rel=1e-9)


def test_commands_are_semi_continuous_and_the_contract_holds(models):
    check_controller(make_economic(models))


@pytest.mark.skipif(not COMPILED, reason="numba is not installed")
def test_the_fast_step_equals_the_reference_over_a_closed_loop(models, lockstep):
    # 48 h on the default plant, both fed the same observations and forecasts, then a short
    # forecast. Commands, QP status, nodes, prediction and discomfort agree to 1e-9; the plan's
    # energy, which includes the far relaxed blocks where the reused DAQP workspace's other
    # iteration path shows (module notes), to 1e-8 relative (6.8e-10 measured).
    fast = EconomicMPC(models.model, models.power)
    reference = EconomicMPC(models.model, models.power, fast=False)
    assert fast.fast and not reference.fast
    twin = lockstep(fast, reference)
    run_closed_loop(twin)
    assert len(twin.steps) == 288
    temp_out = np.linspace(31.0, 24.0, 20)
    twin.step({"temp_in": 26.9, "command": 0.4}, Forecast(0.0, 600.0, temp_out, 0 * temp_out))
    commands = np.array([(a, b) for a, _, b, _ in twin.steps])
    np.testing.assert_allclose(commands[:, 0], commands[:, 1], rtol=1e-9, atol=1e-9)
    assert all(type(a) is float for a, _, _, _ in twin.steps)
    assert np.any(commands == 0.0) and len(np.unique(commands)) > 20
    for _, info_fast, _, info_ref in twin.steps:
        assert info_fast.keys() == info_ref.keys()
        for key in info_ref.keys() - {"solve_us", "energy_kwh"}:
            assert info_fast[key] == pytest.approx(info_ref[key], rel=1e-9, abs=1e-9), key
        assert info_fast["energy_kwh"] == pytest.approx(info_ref["energy_kwh"], rel=1e-8)
        assert info_fast["qp_status"] >= 1
    assert (fast._sense == reference._sense).all()  # DAQP left the flags as set up
    # A copy (the web server deep-copies its baseline mid-run; workers unpickle) gets its own
    # DAQP workspace and steps on as the original.
    # Both copies are taken before the original steps: each then steps from the same state.
    obs = {"temp_in": 26.5, "command": 0.3}
    fc = Forecast(0.0, 600.0, temp_out, 0 * temp_out)
    copies = (copy.deepcopy(fast), pickle.loads(pickle.dumps(fast)))
    want = fast.step(obs, fc)
    for other in copies:
        assert other.fast and other._solver is not fast._solver
        assert other.step(obs, fc) == pytest.approx(want, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize(
    "fast", [False, pytest.param(True, marks=pytest.mark.skipif(not COMPILED, reason="numba"))]
)
def test_solver_failure_holds_the_applied_command(models, monkeypatch, fast):
    mpc = EconomicMPC(models.model, models.power, fast=fast)
    temp_out = np.full(mpc.horizon + 1, 33.0)
    fc = Forecast(0.0, 600.0, temp_out, 0 * temp_out)
    mpc.step({"temp_in": 27.0, "command": 0.0}, fc)
    assert mpc.info()["qp_status"] >= 1

    def broken(*args, **kwargs):
        return np.full(mpc._nz, np.nan), np.nan, -1, {}

    import daqp

    monkeypatch.setattr(daqp, "solve", broken)  # the reference's solver

    class BrokenWorkspace:  # the fast path's (a daqp.Model set up once)
        def update(self, **data):
            pass

        solve = staticmethod(broken)

    if fast:
        monkeypatch.setattr(mpc, "_solver", BrokenWorkspace())
    assert mpc.step({"temp_in": 27.0, "command": 0.55}, fc) == 0.55
    info = mpc.info()
    assert info["qp_status"] == -1.0
    assert info["energy_kwh"] == 0.0 and info["discomfort_kh"] == 0.0


def test_the_smallest_command_is_the_temperature_models_unless_set(models):
    import dataclasses

    unit_min = Plant().heat_pump.command_min
    assert models.model.input_min == (unit_min, 1.0)  # the command's, the running flag's
    assert make_economic(models).settings.command_min == unit_min
    assert make_economic(models, command_min=0.3).settings.command_min == 0.3  # it wins
    assert make("mpc-economic", design=models, command_min=0.35).settings.command_min == 0.35
    bare = dataclasses.replace(models.model, input_min=None)
    unrecorded = dataclasses.replace(models, model=bare)
    with pytest.raises(ConfigError, match=r"command_min=.*hvaclab\.design\.build"):
        make_economic(unrecorded)
    assert make_economic(unrecorded, command_min=0.3).settings.command_min == 0.3


def test_without_models_it_is_a_config_error_naming_the_design():
    # No silent fallback to models identified on another plant.
    with pytest.raises(ConfigError, match=r"hvaclab\.design\.economic_models"):
        make("mpc-economic")
    with pytest.raises(ConfigError, match=r"hvaclab\.design\.economic_models"):
        make_economic(None)


def test_closed_loop_keeps_comfort_and_beats_pi_on_energy(models):
    eco = run_closed_loop(make_economic(models))
    plant = Plant()
    pi = run_closed_loop(design.build("pi-hysteresis", plant)[0], plant)
    ts = eco.plant.timeseries
    discomfort = ((ts["temp_in"] - 27).clip(lower=0) + (24 - ts["temp_in"]).clip(lower=0)).sum()
    assert discomfort * 10 / 3600 < 0.1  # K h over 48 h
    assert eco.plant.summary()["energy_elec"] < 0.9 * pi.plant.summary()["energy_elec"]
    commands = eco.controller_log["command"].to_numpy()
    assert np.any(commands == 0.0) and np.any(commands > 0.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"blocks": ()}, "blocks"),
        ({"blocks": (1, 0)}, "blocks"),
        ({"binary_blocks": 14}, "binary_blocks"),
        ({"discomfort_price": 0.0, "discomfort_price_quadratic": 0.0}, "discomfort price"),
        ({"margin": 2.0}, "margin"),
        ({"weight_rate": -1.0}, "weight_rate"),
    ],
)
def test_bad_settings(models, kwargs, match):
    with pytest.raises(ConfigError, match=match):
        EconomicSettings(**kwargs)
    with pytest.raises(ConfigError, match="unknown"):
        make_economic(models, horizon=3)
    with pytest.raises(ConfigError, match="unknown setting"):
        make("mpc-economic", design=models, horizon=3)


@pytest.mark.parametrize(("speed", "temp_out"), [(0.23, 26.0), (0.6, 32.0), (1.0, 38.0)])
def test_identified_power_model_matches_the_units_steady_power(models, speed, temp_out):
    # Fitted to interval means it predicts the steady power; fitted to each sample's first
    # plant step it lagged every command change (25 % high at minimum speed).
    from hvaclab.plant.steady import steady_state

    power = models.power
    real = steady_state(speed, 26.5, temp_out, 0.0105)["power_elec"]
    assert float(power(speed, 1.0, temp_out)) == pytest.approx(real, rel=0.08)


def test_identified_temperature_model_keeps_the_mass_memory(models):
    # A 3 h minimum-speed pulse at dawn still lowers the noon temperature on the plant by
    # about 0.7 K; the model must keep most of that (ARX on short holds kept under half).
    from hvaclab.plant.plant import Plant

    model = models.model
    base = np.zeros(288)
    pulse = base.copy()
    pulse[30:48] = 0.23  # 05:00 to 08:00
    plant_t, model_t = [], []
    for commands in (base, pulse):
        ts = Plant().run(np.repeat(commands, 60)).timeseries
        plant_t.append(ts["temp_in"].to_numpy()[::60])
        temp_out = ts["temp_out"].to_numpy()[::60]
        u = np.column_stack([commands, (commands > 0).astype(float)])
        model_t.append(model.simulate(u, temp_out[:, None])[:, 0])
    noon = 12 * 6
    plant_effect = plant_t[1][noon] - plant_t[0][noon]
    model_effect = model_t[1][noon] - model_t[0][noon]
    assert plant_effect < -0.3
    assert model_effect == pytest.approx(plant_effect, rel=0.3)


@pytest.mark.parametrize("hours", [16, 24])
def test_short_records_still_give_a_model_that_keeps_comfort(hours):
    # Short records get proportionally shorter holds, and four experiments: output error on
    # one 16 h experiment overfitted its few transients (7.4 K h in closed loop).
    from hvaclab.control.base import ComfortBand
    from hvaclab.plant.plant import Plant
    from hvaclab.weather import tirana_2023_07

    plant = Plant(weather=tirana_2023_07().select(hours=hours))
    models = design.economic_models(plant)
    assert isinstance(models, EconomicModels)
    run = run_closed_loop(make_economic(models), plant)
    ts = run.plant.timeseries
    band = ComfortBand()
    temp = ts["temp_in"]
    outside = (temp - band.upper).clip(lower=0) + (band.lower - temp).clip(lower=0)
    assert outside.sum() * plant.dt / 3600 < 0.2  # K h
    assert ts["power_elec"].mean() > 100.0  # it does cool
