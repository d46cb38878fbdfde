"""The saving's split into delivered-less and better-COP parts."""

from __future__ import annotations

import math

import pytest

from hvaclab.bench.savings import saving_split


def test_the_split_adds_up_and_matches_a_hand_computation():
    reference = {"energy_elec": 40.0, "energy_cool": 160.0}  # COP 4
    candidate = {"energy_elec": 30.0, "energy_cool": 150.0}  # COP 5
    split = saving_split(reference, candidate)
    # Delivered 10 kWh less, worth 10 / 4 = 2.5 kWh at the reference's COP; the 150 kWh it did
    # deliver cost 150 / 5 = 30 instead of 150 / 4 = 37.5 kWh: 7.5 kWh at the better COP.
    assert split["delivered_less"] == pytest.approx(2.5)
    assert split["better_cop"] == pytest.approx(7.5)
    assert split["saving"] == pytest.approx(10.0)
    assert split["delivered_less_pct"] + split["better_cop_pct"] == pytest.approx(25.0)


def test_delivering_more_at_a_better_cop_is_a_negative_first_part():
    split = saving_split({"energy_elec": 40.0, "energy_cool": 160.0},
                         {"energy_elec": 38.0, "energy_cool": 171.0})  # fmt: skip
    assert split["delivered_less"] < 0.0 < split["better_cop"]
    assert split["delivered_less"] + split["better_cop"] == pytest.approx(2.0)


def test_no_energy_is_nan_not_a_crash():
    split = saving_split({"energy_elec": 0.0, "energy_cool": 0.0},
                         {"energy_elec": 1.0, "energy_cool": 3.0})  # fmt: skip
    assert all(math.isnan(v) for v in split.values())
