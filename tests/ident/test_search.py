"""Order search: table layout, criteria, FITs, selection rules and input checks."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import scipy.signal

from hvaclab.errors import ConfigError, DataError
from hvaclab.ident import metrics
from hvaclab.ident.arx import ArxModel
from hvaclab.ident.search import (
    TABLE_COLUMNS,
    ArxStructure,
    order_search,
    select_structure,
    summary_table,
)

TRUE = ArxStructure(na=2, nb=2, nk=1, nk_per_input=(1, 1))


def arx221(u, a, b1, b2, noise):
    """ARX(2,2,1) with two inputs: y = (B1 u1 + B2 u2 + e) / A, via lfilter."""
    a_poly = [1.0, *a]
    w = scipy.signal.lfilter([0.0, *b1], [1.0], u[:, 0])
    w += scipy.signal.lfilter([0.0, *b2], [1.0], u[:, 1])
    return scipy.signal.lfilter([1.0], a_poly, w + noise)


@pytest.fixture(scope="module")
def record():
    rng = np.random.default_rng(2024)
    n = 1500
    speed = np.repeat(rng.choice([0.23, 0.6, 1.0], size=n // 10 + 1), 10)[:n]
    temp_out = 30 + 6 * np.sin(2 * np.pi * np.arange(n) / 500) + rng.standard_normal(n)
    u = np.column_stack([speed, temp_out])
    outputs = {
        "temp_in": arx221(
            u, [-1.3, 0.42], [-1.0, -0.5], [0.05, 0.03], 0.01 * rng.standard_normal(n)
        ),
        "power_elec": arx221(
            u, [-0.9, 0.2], [800.0, 400.0], [5.0, 3.0], 2.0 * rng.standard_normal(n)
        ),
    }
    return outputs, u


@pytest.fixture(scope="module")
def table(record):
    outputs, u = record
    return order_search(outputs, u)


def test_table_layout(table):
    assert table.shape[0] == 2 * 48  # outputs x (4 na x 4 nb x 3 nk)
    assert tuple(table.columns[: len(TABLE_COLUMNS)]) == TABLE_COLUMNS
    assert list(table.columns[len(TABLE_COLUMNS) :]) == ["n_samples", "nk_speed", "nk_temp_out"]
    for col in ("na", "nb", "nk", "n_params", "n_samples", "nk_speed"):
        assert pd.api.types.is_integer_dtype(table[col]), col
    assert table.groupby("output").size().to_dict() == {"temp_in": 48, "power_elec": 48}
    assert (table["n_params"] == table["na"] + 2 * table["nb"]).all()
    assert table.attrs["n_train"] == 1050 and table.attrs["n_test"] == 450


def test_known_structure_is_found(table):
    summary = summary_table(table).set_index("structure")
    true_fit = summary.loc["(2,2,1)", "fit_sim_test"]

    # Structures that cannot represent the system (fewer poles, too few B terms, too much
    # delay) simulate clearly worse: over 20 seeds the margin was 0.2-0.36 points, against
    # 0-0.003 points between the truth and the best over-parameterised structure.
    def contains_truth(label):
        na, nb, nk = (int(v) for v in label.strip("()").split(","))
        return na >= 2 and nk <= 1 and nk + nb - 1 >= 2

    others = summary[[not contains_truth(s) for s in summary.index]]
    assert true_fit - others["fit_sim_test"].max() > 0.1
    # The exact rule picks a structure containing the truth, simulating as well (within 0.01).
    choice = select_structure(table)
    assert contains_truth(choice["selected"].label), choice
    assert summary.loc[choice["selected"].label, "fit_sim_test"] - true_fit < 0.01
    # The parsimony margin recovers the truth itself (20 of 20 seeds in the exploration).
    assert select_structure(table, fit_tolerance=0.1)["selected"] == TRUE
    # nAIC's penalty picks the truth here; FPE, dominated by the power output in W, need not.
    assert choice["naic_min"] == TRUE


def test_row_values_are_the_documented_quantities(record, table):
    outputs, u = record
    y = outputs["power_elec"]
    row = table.query("output == 'power_elec' and na == 3 and nb == 2 and nk == 0").iloc[0]
    n_train = 1050
    model = ArxModel(na=3, nb=2, nk=0).fit(y[:n_train], u[:n_train])
    n = model.n_lags_
    sim = model.simulate(
        u[n_train:], y_init=y[n_train - n : n_train], u_init=u[n_train - n : n_train]
    )
    one = model.predict(y[n_train - n :], u[n_train - n :], horizon=1)[n:]
    # Same computations in the same order: equal to rounding (1e-12).
    assert row["fit_sim_test"] == pytest.approx(metrics.fit_percent(y[n_train:], sim), abs=1e-9)
    assert row["fit_1step_test"] == pytest.approx(metrics.fit_percent(y[n_train:], one), abs=1e-9)
    assert row["loss"] == pytest.approx(model.loss_, rel=1e-12)
    m, d = model.n_samples_, model.n_params_
    assert row["n_samples"] == m == n_train - 3
    assert row["fpe"] == pytest.approx(metrics.fpe(model.loss_, m, d), rel=1e-12)
    assert row["naic"] == pytest.approx(metrics.naic(model.loss_, m, d), rel=1e-12)
    assert row["aic"] == pytest.approx(metrics.aic(model.loss_, m, d), rel=1e-12)
    assert row["aicc"] == pytest.approx(metrics.aicc(model.loss_, m, d), rel=1e-12)
    assert row["bic"] == pytest.approx(metrics.bic(model.loss_, m, d), rel=1e-12)
    # One-step FIT is the flattering one; the table keeps them apart.
    assert (table["fit_1step_test"] >= table["fit_sim_test"] - 1e-9).mean() > 0.9


def test_nk_min_per_input_is_respected(record):
    outputs, u = record
    table = order_search(outputs, u, na=[2], nb=[2], nk=range(3), nk_min_per_input=(1, 0))
    assert (table["nk_speed"] >= 1).all()
    assert (table["nk_speed"] == table["nk"].clip(lower=1)).all()
    assert (table["nk_temp_out"] == table["nk"]).all()
    assert len(table) == 2 * 3
    # Raising both minima makes nk = 0 and nk = 1 the same structure: kept once.
    both = order_search(outputs, u, na=[2], nb=[2], nk=range(3), nk_min_per_input=(1, 1))
    assert sorted(set(both["nk"])) == [1, 2]
    choice = select_structure(table)
    assert choice["selected"].nk_per_input[0] >= 1
    model = choice["selected"].model()
    assert model.nk[0] >= 1 and len(model.nb) == 2


def _table_rows():
    rows = []

    def add(na, nb, nk, fits, n_params, fpe, naic, stable=True):
        # fpe and naic are the structure's multi-output criteria; each output carries a third.
        for out, fit in fits.items():
            rows.append(
                dict(
                    output=out,
                    na=na,
                    nb=nb,
                    nk=nk,
                    n_params=n_params,
                    loss=1.0,
                    fpe=fpe,
                    naic=naic,
                    aic=0.0,
                    aicc=0.0,
                    bic=0.0,
                    fit_sim_test=fit,
                    fit_1step_test=99.0,
                    pole_max=0.9 if stable else 1.01,
                    stable=stable,
                    fpe_multi=fpe * len(fits),
                    naic_multi=naic * len(fits),
                    n_samples=100,
                    nk_speed=nk,
                    nk_temp_out=nk,
                )
            )

    return rows, add


def test_select_structure_priority_and_tie_breaks():
    rows, add = _table_rows()
    # (1,1,0) is best over all outputs but worse on the priority ones.
    add(1, 1, 0, {"temp_in": 80.0, "power_elec": 80.0, "power_cond": 99.0}, 3, 3.0, -1.0)
    # (2,2,0) and (3,3,0) tie on the priority outputs; (3,3,0) is better on the rest.
    add(2, 2, 0, {"temp_in": 90.0, "power_elec": 92.0, "power_cond": 50.0}, 6, 1.0, -1.0)
    add(3, 3, 0, {"temp_in": 92.0, "power_elec": 90.0, "power_cond": 60.0}, 9, 2.0, -5.0)
    # (2,3,0) ties with (3,3,0) on everything but has fewer parameters.
    add(2, 3, 0, {"temp_in": 92.0, "power_elec": 90.0, "power_cond": 60.0}, 8, 2.0, -1.0)
    table = pd.DataFrame(rows)
    choice = select_structure(table, priority=("temp_in", "power_elec"))
    assert choice["selected"] == ArxStructure(2, 3, 0, (0, 0))
    assert select_structure(table, priority=())["selected"] == ArxStructure(1, 1, 0, (0, 0))
    assert choice["fpe_min"] == ArxStructure(2, 2, 0, (0, 0))  # sum 3 against 6 and 9
    assert choice["naic_min"] == ArxStructure(3, 3, 0, (0, 0))  # sum -15 against -3
    # A margin of 11 points on the priority FIT (best 91) admits (1,1,0) at 80: fewest params.
    relaxed = select_structure(table, priority=("temp_in", "power_elec"), fit_tolerance=11.0)
    assert relaxed["selected"] == ArxStructure(1, 1, 0, (0, 0))
    narrow = select_structure(table, priority=("temp_in", "power_elec"), fit_tolerance=1.0)
    assert narrow["selected"] == ArxStructure(2, 2, 0, (0, 0))  # 6 params, all at 91
    summary = summary_table(table)
    assert list(summary["structure"]) == ["(1,1,0)", "(2,3,0)", "(3,3,0)", "(2,2,0)"]
    assert summary.loc[0, "fit_sim_test"] == pytest.approx(259 / 3, rel=1e-12)
    assert summary.loc[3, "fpe_multi"] == pytest.approx(3.0, rel=1e-12)
    assert "fpe" not in summary  # a mean of FPEs would mix °C² and W²
    with pytest.raises(ConfigError, match=r"\['temp_mass'\] are not in the table"):
        select_structure(table, priority=("temp_mass",))
    with pytest.raises(ConfigError, match="lacks column"):
        select_structure(table.drop(columns="fpe"))


def test_an_unstable_fit_is_never_chosen():
    rows, add = _table_rows()
    fits = {"temp_in": 95.0, "power_elec": 95.0}
    add(4, 4, 0, fits, 12, 1.0, -9.0, stable=False)  # the best FIT and criteria, one bad pole
    add(2, 2, 0, {"temp_in": 90.0, "power_elec": 90.0}, 6, 2.0, -5.0)
    table = pd.DataFrame(rows)
    table.loc[(table["na"] == 4) & (table["output"] == "temp_in"), ["stable", "pole_max"]] = (
        True,
        0.95,
    )  # only power_elec's model of (4,4,0) is unstable: the structure is out
    choice = select_structure(table)
    assert choice["selected"] == ArxStructure(2, 2, 0, (0, 0))
    # The criteria minima are reported as they are (the study's Table 2 names them).
    assert choice["fpe_min"] == ArxStructure(4, 4, 0, (0, 0))
    summary = summary_table(table).set_index("structure")
    assert not summary.loc["(4,4,0)", "stable"] and summary.loc["(2,2,0)", "stable"]
    table.loc[table["na"] == 2, "stable"] = False
    with pytest.raises(DataError, match="unstable"):
        select_structure(table)


def test_multi_output_criteria_equal_a_direct_computation(record):
    # MATLAB: V = det(E'E / N) over the outputs together, FPE = V (1 + d/N) / (1 - d/N),
    # nAIC = log V + 2 d / N, d the parameters of all outputs; powers in kW (the study's units).
    outputs, u = record
    table = order_search(outputs, u, na=[2], nb=[2], nk=[0])
    n_train = table.attrs["n_train"]
    residuals, poles = [], {}
    for name, y in outputs.items():
        model = ArxStructure(2, 2, 0, (0, 0)).model().fit(y[:n_train], u[:n_train])
        poles[name] = np.max(np.abs(np.roots(np.r_[1.0, model.a_])))
        pred = model.predict(y[:n_train], u[:n_train], horizon=1)[model.n_lags_ :]
        scale = 1e-3 if name.startswith("power_") else 1.0
        residuals.append((y[model.n_lags_ : n_train] - pred) * scale)
    e = np.column_stack(residuals)
    n, d = e.shape[0], len(outputs) * model.n_params_
    v = np.linalg.det(e.T @ e / n)
    row = table.iloc[0]
    # 1e-9 relative: the same determinant from the same residuals.
    assert row["fpe_multi"] == pytest.approx(v * (1 + d / n) / (1 - d / n), rel=1e-9)
    assert row["naic_multi"] == pytest.approx(np.log(v) + 2 * d / n, rel=1e-9)
    assert (table["fpe_multi"] == row["fpe_multi"]).all()  # one value per structure
    # Stability is reported per output from the poles of its A polynomial.
    for name, pole in poles.items():
        got = table.loc[table["output"] == name, "pole_max"].iloc[0]
        assert got == pytest.approx(pole, rel=1e-12)
        assert table.loc[table["output"] == name, "stable"].iloc[0] == (pole < 1.0)
    with pytest.raises(ConfigError, match="fit_tolerance"):
        select_structure(table, fit_tolerance=-1.0)


def test_failed_structures_get_nan_and_rank_last():
    # Noise-free ARX(1,1,1): every structure with na >= 2 and nb >= 2 has linearly dependent
    # regressors (any common factor can be added to A and B).
    rng = np.random.default_rng(0)
    n = 300
    u = np.column_stack([rng.standard_normal(n), rng.standard_normal(n)])
    y = arx221(u, [-0.5, 0.0], [1.0, 0.0], [0.2, 0.0], np.zeros(n))
    with pytest.warns(RuntimeWarning, match="fits failed"):
        table = order_search({"temp_in": y}, u, na=[1, 2], nb=[1, 2], nk=[1])
    failed = table[table["fit_sim_test"].isna()]
    assert set(zip(failed["na"], failed["nb"], strict=True)) == {(2, 2)}
    choice = select_structure(table, priority=("temp_in",))
    assert (choice["selected"].na, choice["selected"].nb) != (2, 2)
    assert summary_table(table)["structure"].iloc[-1] == "(2,2,1)"


def test_bad_inputs(record):
    outputs, u = record
    with pytest.raises(ConfigError, match="input_names"):
        order_search(outputs, u, input_names=("speed",))
    with pytest.raises(ConfigError, match="train_fraction"):
        order_search(outputs, u, train_fraction=1.0)
    with pytest.raises(ConfigError, match="nk_min_per_input has 1"):
        order_search(outputs, u, nk_min_per_input=(1,))
    with pytest.raises(ConfigError, match="nb values must be integers >= 1"):
        order_search(outputs, u, nb=[0, 1])
    bad = dict(outputs, temp_in=np.where(np.arange(1500) == 9, np.nan, outputs["temp_in"]))
    with pytest.raises(DataError, match="output 'temp_in' contains NaN at sample 9"):
        order_search(bad, u)
    with pytest.raises(DataError, match="1499 samples but inputs have 1500"):
        order_search({"temp_in": outputs["temp_in"][:-1]}, u)
    flat = u.copy()
    flat[:1050, 0] = 0.23  # constant over the estimation part only
    with pytest.raises(DataError, match=r"input 'speed' is constant .* estimation part"):
        order_search(outputs, flat)
    with pytest.raises(ConfigError, match="non-empty"):
        order_search({}, u)
