"""ASHPC: compressor maps, the balance of powers, and the validation table."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hvaclab.errors import ConfigError, SolverError
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.sizing import ashpc_point, default_compressor_map, validation_table
from hvaclab.sizing.compressor_map import (
    ACHP_3TON_R410A_MASS,
    ACHP_3TON_R410A_POWER,
    LBM_PER_H_TO_KG_PER_S,
    CompressorMap,
)


def _by_hand(c, s, d):
    # The AHRI 540 ten-term polynomial written out term by term (independent of the code).
    return (
        c[0] + c[1] * s + c[2] * d + c[3] * s * s + c[4] * s * d + c[5] * d * d
        + c[6] * s**3 + c[7] * d * s * s + c[8] * s * d * d + c[9] * d**3
    )  # fmt: skip


def test_map_reproduces_the_published_set_at_its_rating_point():
    # 45 °F suction / 130 °F discharge, 20 °F superheat, unscaled: REFERENCE section 4 quotes
    # about 57.9 g/s and 3.07 kW. Tolerance 0.5 % (the issue's), against the hand evaluation.
    cmap = CompressorMap(ACHP_3TON_R410A_MASS, ACHP_3TON_R410A_POWER, units="IP")
    t_s, t_d = (45.0 - 32.0) / 1.8, (130.0 - 32.0) / 1.8
    flow, power = cmap.rated(t_s, t_d)
    assert flow == pytest.approx(
        _by_hand(ACHP_3TON_R410A_MASS, 45.0, 130.0) * LBM_PER_H_TO_KG_PER_S, rel=5e-3
    )
    assert power == pytest.approx(_by_hand(ACHP_3TON_R410A_POWER, 45.0, 130.0), rel=5e-3)
    assert flow == pytest.approx(0.0579, rel=5e-3)
    assert power == pytest.approx(3070.0, rel=5e-3)


def test_si_map_with_converted_coefficients_gives_the_same_compressor():
    # A cubic in °F is a cubic in °C: fit the SI coefficients on a grid (exact up to round-off)
    # and check both maps agree to 1e-9 relative anywhere in the envelope.
    ip = CompressorMap(ACHP_3TON_R410A_MASS, ACHP_3TON_R410A_POWER, units="IP")
    s, d = np.meshgrid(np.linspace(-10, 15, 7), np.linspace(25, 65, 7))
    s, d = s.ravel(), d.ravel()
    basis = np.stack(
        [np.ones_like(s), s, d, s**2, s * d, d**2, s**3, d * s**2, s * d**2, d**3], axis=1
    )
    flow_ip, power_ip = ip.rated(s, d)
    mass_si = np.linalg.lstsq(basis, flow_ip, rcond=None)[0]
    power_si = np.linalg.lstsq(basis, power_ip, rcond=None)[0]
    si = CompressorMap(tuple(mass_si), tuple(power_si), units="SI")
    flow_si, power_si_eval = si.rated(3.3, 47.1)
    flow_ref, power_ref = ip.rated(3.3, 47.1)
    assert flow_si == pytest.approx(flow_ref, rel=1e-9)
    assert power_si_eval == pytest.approx(power_ref, rel=1e-9)


def test_superheat_and_speed_corrections():
    cmap = default_compressor_map()
    flow, power = cmap.rated(10.0, 45.0)
    # Denser suction gas (less superheat) gives 0.75 of the density gain as extra mass flow.
    f2, p2 = cmap.evaluate(120.0, 10.0, 45.0, density_rated=40.0, density_actual=42.0)
    assert f2 == pytest.approx(flow * (1 + 0.75 * 0.05), rel=1e-12)
    assert p2 == pytest.approx(power, rel=1e-12)
    # Half speed: the documented power law.
    f3, p3 = cmap.evaluate(60.0, 10.0, 45.0)
    assert f3 == pytest.approx(flow * 0.5**cmap.speed_exponent_mass, rel=1e-12)
    assert p3 == pytest.approx(power * 0.5**cmap.speed_exponent_power, rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mass_coeffs": (1.0,) * 9}, "10"),
        ({"power_coeffs": (1.0,) * 11}, "10"),
        ({"mass_coeffs": (float("nan"),) * 10}, "finite"),
        ({"units": "imperial"}, "units"),
        ({"envelope": (10.0, 0.0, 25.0, 65.0)}, "envelope"),
    ],
)
def test_bad_map_definitions_are_rejected(kwargs, match):
    args = {"mass_coeffs": ACHP_3TON_R410A_MASS, "power_coeffs": ACHP_3TON_R410A_POWER}
    args.update(kwargs)
    with pytest.raises(ConfigError, match=match):
        CompressorMap(**args)


def test_map_refuses_temperatures_far_outside_its_envelope_and_negative_speed():
    cmap = default_compressor_map()
    with pytest.raises(ConfigError, match="envelope"):
        cmap.rated(-40.0, 45.0)
    with pytest.raises(ValueError, match="envelope"):
        cmap.rated(10.0, 95.0)
    with pytest.raises(ConfigError, match="positive"):
        cmap.evaluate(-30.0, 10.0, 45.0)
    with pytest.raises(ValueError, match="outside"):
        ashpc_point(-0.5, 27.0, 35.0, 0.011)


def test_no_balance_is_a_solver_error():
    # 75 °C outdoors would need condensing above R410A's critical point (71.3 °C).
    with pytest.raises(SolverError, match=r"steady state|beyond"):
        ashpc_point(1.0, 27.0, 75.0, 0.011)


@pytest.fixture(scope="module")
def table():
    return validation_table()


def test_both_models_close_their_energy_balance_at_every_point(table):
    # Condenser = evaporator + compressor within 0.1 % (the tolerance).
    for row in table:
        for model in ("ashpc", "plant"):
            m = row[model]
            assert m["power_cond"] == pytest.approx(m["power_cool"] + m["power_comp"], rel=1e-3)
            assert abs(row["balance_pct"][model]) < 0.1


def test_plant_and_ashpc_agree_within_the_study_tolerances(table):
    # Issue 3: within 25 % on cooling and compressor power, 10 % on condenser power.
    assert len(table) >= 5
    for row in table:
        err = row["error_pct"]
        assert abs(err["power_cool"]) < 25.0, row
        assert abs(err["power_comp"]) < 25.0, row
        assert abs(err["power_cond"]) < 10.0, row


def test_extrapolated_points_carry_a_warning(table):
    # At minimum speed the evaporator runs above 15 °C, outside the map's envelope.
    flagged = {(r["temp_out"], r["speed"]) for r in table if r["warning"]}
    for row in table:
        inside = default_compressor_map().in_envelope(
            row["ashpc"]["temp_evap"], row["ashpc"]["temp_cond"]
        )
        assert ((row["temp_out"], row["speed"]) in flagged) == (not inside)


def test_ashpc_follows_the_unit_it_is_given():
    # A bigger outdoor coil lowers the condensing temperature in both models.
    small = ashpc_point(1.0, 27.0, 35.0, 0.011)
    big = ashpc_point(1.0, 27.0, 35.0, 0.011, heat_pump=HeatPumpParams(ua_cond=2400.0))
    assert big["temp_cond"] < small["temp_cond"] - 0.5
    assert big["power_comp"] < small["power_comp"]


@pytest.mark.slow
@pytest.mark.xdist_group("validate_run")
def test_validate_command_writes_the_table(validate_run):
    tmp_path, _ = validate_run
    data = json.loads((tmp_path / "validation.json").read_text())
    point = data["points"][0]
    assert set(point) >= {"temp_out", "temp_in", "speed", "ashpc", "plant", "error_pct"}
    for part in ("ashpc", "plant"):
        assert set(point[part]) >= {"power_cond", "power_cool", "power_comp"}
    assert (tmp_path / "validation.csv").read_text().count("\n") == len(data["points"]) + 1
    assert (tmp_path / "validation.png").stat().st_size > 10_000
