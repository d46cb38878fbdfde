"""Tests of hvaclab.plant.house: geometry, the RC network, its discretisation, solar gains."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
from scipy import signal

from hvaclab.errors import ConfigError, HvaclabError
from hvaclab.plant.house import HouseParams, house_network, solar_gains
from hvaclab.weather import tirana_2023_07

HOUSE = HouseParams()
NET = house_network(HOUSE)
HOUR = 3600.0


def _nodal_rhs(net, x, d):
    """The three-node network written out from its conductances (an independent derivation):
    returns d[temp_air, temp_mass]/dt for x = [T_a, T_m], d = [T_o, T_g, phi_a, phi_s, phi_m]."""
    t_a, t_m = x
    t_o, t_g, phi_a, phi_s, phi_m = d
    # Surface node is massless: its heat balance fixes its temperature.
    t_s = (net.h_is * t_a + net.h_win * t_o + net.h_ms * t_m + phi_s) / (
        net.h_is + net.h_win + net.h_ms
    )
    q_a = net.h_ve * (t_o - t_a) + net.h_is * (t_s - t_a) + phi_a
    q_m = net.h_em * (t_o - t_m) + net.h_eg * (t_g - t_m) + net.h_ms * (t_s - t_m) + phi_m
    return np.array([q_a / net.cap_air, q_m / net.cap_mass])


def _kirchhoff_ua(net):
    """Steady conductance air -> outside by solving the 3-node conductance matrix."""
    # Nodes air, surface, mass; all outside temperatures 0; 1 W injected at the air node.
    g = np.array(
        [
            [net.h_ve + net.h_is, -net.h_is, 0.0],
            [-net.h_is, net.h_is + net.h_win + net.h_ms, -net.h_ms],
            [0.0, -net.h_ms, net.h_ms + net.h_em + net.h_eg],
        ]
    )
    temps = np.linalg.solve(g, [1.0, 0.0, 0.0])
    return 1.0 / temps[0]


# --- parameters and the network -------------------------------------------------------------


def test_default_house_ua_and_time_constant_in_reference_ranges():
    # Reference design: about 370 W/K with ventilation and about 15 h (acceptance ranges).
    assert 340.0 <= NET.ua <= 400.0
    assert 12.0 <= NET.time_constant / HOUR <= 18.0
    # The series-parallel reduction agrees with a direct Kirchhoff solve (rounding, 1e-12).
    assert NET.ua == pytest.approx(_kirchhoff_ua(NET), rel=1e-12)
    assert NET.time_constant == pytest.approx(NET.cap_mass / NET.ua, rel=1e-12)


def test_network_uses_iso_13790_split():
    # ISO 13790 12.2.2: H_em in series with H_ms = H_op; H_ms = 9.1 A_m; H_is = 3.45 A_t.
    a_m, a_t = 2.5 * HOUSE.floor_area, 4.5 * HOUSE.floor_area  # medium class, A_t = 4.5 A_f
    assert NET.h_ms == pytest.approx(9.1 * a_m, rel=1e-12)
    assert NET.h_is == pytest.approx(3.45 * a_t, rel=1e-12)
    h_op = 1.0 / (1.0 / (NET.h_em + NET.h_eg) + 1.0 / NET.h_ms)
    h_op_ground = HOUSE.u_floor * HOUSE.footprint
    assert NET.h_eg / (NET.h_em + NET.h_eg) == pytest.approx(h_op_ground / h_op, rel=1e-12)
    assert NET.h_win == pytest.approx(HOUSE.u_window * 19.0, rel=1e-12)  # 7 + 4 + 4 + 4 m2
    assert NET.cap_mass == pytest.approx(165e3 * HOUSE.floor_area, rel=1e-12)
    # Ventilation: 0.8 air changes of 324 m3 at about 1.16 kg/m3 (25 °C): ~84 W/K, 0.5 %.
    assert NET.h_ve == pytest.approx(0.8 * 324.0 * 1.165 * 1006.0 / HOUR, rel=5e-3)


@pytest.mark.parametrize(
    ("changes", "word"),
    [
        ({"floor_area": -10.0}, "floor_area"),
        ({"window_area_south": -1.0}, "window_area_south"),
        ({"u_wall": 0.0}, "u_wall"),
        ({"storey_height": float("nan")}, "storey_height"),
        ({"mass_class": "concrete"}, "concrete"),
        ({"window_area_south": 200.0}, "window"),
        ({"air_changes": "0.5"}, "air_changes"),
    ],
)
def test_bad_geometry_raises_config_error(changes, word):
    with pytest.raises(ConfigError, match=word) as info:
        HouseParams(**changes)
    assert isinstance(info.value, ValueError) and isinstance(info.value, HvaclabError)


def test_geometry_properties():
    # 120 m2, aspect 1.25: 12.247 m x 9.798 m; facades 2.7 m high.
    assert HOUSE.footprint == 120.0
    assert HOUSE.volume == pytest.approx(324.0, rel=1e-12)
    lengths = HOUSE.facade_lengths
    assert lengths["south"] * lengths["east"] == pytest.approx(120.0, rel=1e-12)
    assert lengths["south"] / lengths["east"] == pytest.approx(1.25, rel=1e-12)
    perimeter = 2 * (np.sqrt(120 * 1.25) + np.sqrt(120 / 1.25))
    assert HOUSE.wall_area_gross == pytest.approx(perimeter * 2.7, rel=1e-12)
    assert HouseParams(roof_tilt=60.0).roof_area == pytest.approx(240.0, rel=1e-12)


# --- continuous and discrete models ---------------------------------------------------------


def test_continuous_matrices_match_the_nodal_equations():
    a, b, _ = NET.continuous()
    # The nodal equations are linear: their columns are the responses to unit vectors.
    a_ref = np.column_stack([_nodal_rhs(NET, e, np.zeros(5)) for e in np.eye(2)])
    b_ref = np.column_stack([_nodal_rhs(NET, np.zeros(2), e) for e in np.eye(5)])
    # 1e-12: same algebra arranged differently (rounding only).
    np.testing.assert_allclose(a, a_ref, rtol=1e-12, atol=0)
    np.testing.assert_allclose(b, b_ref, rtol=1e-12, atol=0)


def test_steady_state_equals_ua_balance():
    a, b, _ = NET.continuous()
    # No gains, outdoor = ground: the house sits at the outdoor temperature.
    x = -np.linalg.solve(a, b @ [30.0, 30.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(x, [30.0, 30.0], rtol=1e-12)
    # 1 kW into the air: it warms by phi / UA (UA from the Kirchhoff solve).
    x = -np.linalg.solve(a, b @ [30.0, 30.0, 1000.0, 0.0, 0.0])
    assert x[0] == pytest.approx(30.0 + 1000.0 / _kirchhoff_ua(NET), rel=1e-12)
    # Discrete fixed point is the same (ZOH preserves steady states), 1e-10 (expm rounding).
    ad, bd, _, _ = NET.discretise(300.0)
    d = np.array([35.0, 18.0, 240.0, 900.0, 700.0])
    x_c = -np.linalg.solve(a, b @ d)
    x_d = np.linalg.solve(np.eye(2) - ad, bd @ d)
    np.testing.assert_allclose(x_d, x_c, rtol=1e-10)


@pytest.mark.parametrize("dt", [5.0, 10.0, 60.0, 600.0])
def test_discretise_matches_scipy_zoh(dt):
    a, b, _ = NET.continuous()
    ad, bd, _, _ = NET.discretise(dt)
    ad_ref, bd_ref, *_ = signal.cont2discrete(
        (a, b, np.eye(2), np.zeros((2, 5))), dt, method="zoh"
    )
    # 1e-10: both are matrix exponentials (expm) of the same matrices; rounding is ~1e-15.
    np.testing.assert_allclose(ad, ad_ref, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(bd, bd_ref, rtol=1e-10, atol=1e-20)


@pytest.mark.parametrize("dt", [10.0, 600.0])
def test_step_average_matrices_match_fine_integration(dt):
    a, b, _ = NET.continuous()
    _, _, am, bm = NET.discretise(dt)
    x0 = np.array([24.0, 28.0])
    d = np.array([36.0, 18.0, 240.0 - 3000.0, 900.0, 700.0])
    # Exact trajectory at 1000 sub-steps (scipy's ZOH at each sub-time), trapezoid average.
    times = np.linspace(0.0, dt, 1001)
    traj = []
    for s in times:
        if s == 0.0:
            traj.append(x0)
            continue
        ad_s, bd_s, *_ = signal.cont2discrete((a, b, np.eye(2), np.zeros((2, 5))), s, "zoh")
        traj.append(ad_s @ x0 + bd_s @ d)
    mean_ref = scipy.integrate.trapezoid(np.array(traj), times, axis=0) / dt
    # 1e-6 K: the trapezoid rule errs by (h^2/12) |x'(dt) - x'(0)| / dt < 1e-9 K here; the
    # trajectory moves by up to 5 K over 600 s, so a wrong matrix (e.g. Gamma_1 for Gamma_2)
    # is off by ~1 K.
    np.testing.assert_allclose(am @ x0 + bm @ d, mean_ref, rtol=0, atol=1e-6)
    # Taylor series (independent of the block-matrix trick): Gamma_1 = sum A^k dt^(k+1)/(k+1)!,
    # Gamma_2 = sum A^k dt^(k+2)/(k+2)!; |A| dt < 1 here, so 40 terms reach rounding.
    # 1e-10 relative: rounding in expm and in the sums.
    g1, g2, term = np.zeros((2, 2)), np.zeros((2, 2)), np.eye(2)
    for k in range(40):
        g1 += term * dt ** (k + 1) / math.factorial(k + 1)
        g2 += term * dt ** (k + 2) / math.factorial(k + 2)
        term = term @ a
    np.testing.assert_allclose(am, g1 / dt, rtol=1e-10)
    np.testing.assert_allclose(bm, g2 @ b / dt, rtol=1e-10)


# --- solar gains ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tirana():
    return tirana_2023_07()


def test_solar_gains_zero_at_night_positive_at_noon(tirana):
    # The profile starts at local midnight, 15 July (Europe/Tirane): 01:00, 02:00 and 23:30
    # are night; 12:30 on both days is close to solar noon (about 12:40 CEST at 19.8° E).
    night = np.array([1.0, 2.0, 23.5]) * HOUR
    noon = np.array([12.5, 36.5]) * HOUR
    g_night = solar_gains(HOUSE, tirana, night)
    g_noon = solar_gains(HOUSE, tirana, noon)
    np.testing.assert_array_equal(g_night["solar_windows"], 0.0)
    assert np.all(g_noon["solar_windows"] > 100.0)
    # At night the opaque term is only the long-wave loss to the sky (ISO 13790 11.3.4):
    # -R_se U A h_r dT_er, with F_r 0.5 for walls and 1 for the flat roof. Written out here.
    wall_opaque = HOUSE.wall_area_gross - HOUSE.window_area
    sky = 0.04 * 4.5 * 11.0 * (0.5 * HOUSE.u_wall * wall_opaque + HOUSE.u_roof * 120.0)
    np.testing.assert_allclose(g_night["solar_opaque"], -sky, rtol=1e-12)
    assert np.all(g_noon["solar_opaque"] > 0.0)
    # An upper bound: all glazing facing a 1000 W/m2 beam with g = 0.6 and no frame.
    assert np.all(g_noon["solar_windows"] < HOUSE.window_area * 0.6 * 1000.0)


def test_solar_gains_follow_window_area_and_shading(tirana):
    noon = np.array([12.5]) * HOUR
    base = solar_gains(HOUSE, tirana, noon)["solar_windows"]
    none = HOUSE.replace(shading_factor=0.0)
    assert solar_gains(none, tirana, noon)["solar_windows"][0] == 0.0
    half = HOUSE.replace(shading_factor=HOUSE.shading_factor / 2)
    # Linear in the shading factor (rounding only).
    assert solar_gains(half, tirana, noon)["solar_windows"][0] == pytest.approx(
        base[0] / 2, rel=1e-12
    )


def test_operative_temperature_is_iso_13790_c12_of_air_and_star_node():
    # ISO 13790 eq. C.12: theta_op = 0.3 theta_air + 0.7 theta_s, with the star node from its
    # own balance h_is (Ta - Ts) + h_win (To - Ts) + h_ms (Tm - Ts) + phi_s = 0 (eq. C.10 form),
    # phi_s the surface share of half the internal gains plus the solar gains (annex C.2).
    # Computed here from the time series' columns and the network's conductances.
    from hvaclab.plant.house import house_network
    from hvaclab.plant.plant import Plant

    plant = Plant()
    ts = plant.run(0.6).timeseries
    net = house_network(plant.house)
    phi_s = net.frac_surface * (0.5 * ts["power_internal"] + ts["power_solar"])
    star = (
        net.h_is * ts["temp_in"] + net.h_win * ts["temp_out"] + net.h_ms * ts["temp_mass"] + phi_s
    ) / (net.h_is + net.h_win + net.h_ms)
    expected = 0.3 * ts["temp_in"] + 0.7 * star
    # 1e-9 K: the same sums in another order.
    np.testing.assert_allclose(ts["temp_op"], expected, rtol=0, atol=1e-9)
    # The surface is warmer than the air on a cooled July afternoon: operative above air.
    assert (ts["temp_op"] - ts["temp_in"]).max() > 0.5


def test_window_gains_follow_the_glazings_angular_transmittance(monkeypatch):
    # With no pane (IAM = 1 everywhere) the gains are the facade irradiance times the glazed
    # area, (1 - frame) g_n and the shading factor; with the default double glazing, each
    # beam is weighted by pvlib's physical IAM per pane and the diffuse by its hemispherical
    # average. Over two July days on vertical facades that keeps 80-90 % (measured 85 %).
    import hvaclab.plant.house as house

    weather = tirana_2023_07()
    t = np.arange(0.0, weather.duration, 600.0)
    params = HouseParams()
    angular = solar_gains(params, weather, t)["solar_windows"]
    monkeypatch.setattr(house, "GLAZING_PANES", 0)
    flat = solar_gains(params, weather, t)["solar_windows"]
    ratio = angular.sum() / flat.sum()
    assert 0.80 < ratio < 0.90
    assert np.all(angular <= flat + 1e-9)  # an IAM never exceeds 1
    # At night both are zero; at noon the south window's near-normal beam keeps most.
    assert angular.min() == 0.0


def test_solar_gains_on_the_60_s_grid_match_the_direct_computation():
    """Gains at 10 s midpoints, interpolated from the 60 s grid, against pvlib at every one."""
    from hvaclab.plant.house import _solar_gains_at

    weather = tirana_2023_07()
    seconds = (np.arange(17280) + 0.5) * 10.0
    grid, direct = (
        solar_gains(HouseParams(), weather, seconds),
        _solar_gains_at(HouseParams(), weather, seconds),
    )
    for name in ("solar_windows", "solar_opaque"):
        peak = np.abs(direct[name]).max()
        assert peak > 1000.0  # a sunny period: the comparison has something to compare
        # 0.2 % of the peak: the kinks at sunrise and sunset, where the clipped irradiance
        # turns on, are the largest interpolation error (about 2 W of 1.8 kW).
        assert np.abs(grid[name] - direct[name]).max() < 2e-3 * peak
        # 1e-6: over the two days the interpolation errors cancel (2e-7 measured).
        assert grid[name].sum() == pytest.approx(direct[name].sum(), rel=1e-6)
