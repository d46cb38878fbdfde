"""The EN 16798-1 comfort definitions checked against pythermalcomfort's PMV (ISO 7730).

EN 16798-1:2019 derives its default operative-temperature ranges for mechanically cooled
buildings from PMV limits (category I |PMV| <= 0.2, II <= 0.5, III <= 0.7; ISO 7730:2005
Annex A gives the same limits for its categories A-C) at summer clothing 0.5 clo, sedentary
activity 1.2 met, still air and air temperature equal to the mean radiant one, then rounds them
to 0.5 K. pythermalcomfort computes the PMV independently of hvaclab; at these conditions its
slope is about 0.3 per K, so the rounding moves a limit's PMV by up to about 0.15.
"""

import itertools

import pytest

from hvaclab.comfort import COMFORT_DEFINITIONS

pmv_ppd_iso = pytest.importorskip("pythermalcomfort.models").pmv_ppd_iso

#: PMV limit of each category (EN 16798-1:2019 Table B.1 / ISO 7730:2005 Table A.1).
PMV_LIMITS = {"en16798-1-i": 0.2, "en16798-1-ii": 0.5, "en16798-1-iii": 0.7}
#: The standard's summer design conditions for residential living spaces.
CLO, MET, AIR_SPEED, RH = 0.5, 1.2, 0.1, 50.0
#: The 0.5 K rounding of the published ranges, in PMV (0.3 per K at these conditions), plus a
#: margin for the standard's unspecified humidity.
ROUNDING = 0.2


def _pmv(temp):
    result = pmv_ppd_iso(
        tdb=temp,
        tr=temp,
        vr=AIR_SPEED,
        rh=RH,
        met=MET,
        clo=CLO,
        model="7730-2005",
        round_output=False,
    )
    return float(result.pmv)


@pytest.mark.parametrize("name", sorted(PMV_LIMITS))
def test_en_band_limits_sit_at_their_category_pmv(name):
    band = COMFORT_DEFINITIONS[name]
    assert band.basis == "operative"  # the standard's ranges are on operative temperature
    limit = PMV_LIMITS[name]
    # With air and mean radiant temperature equal, the operative temperature is either.
    assert _pmv(band.upper) == pytest.approx(limit, abs=ROUNDING)
    assert _pmv(band.lower) == pytest.approx(-limit, abs=ROUNDING)


def test_en_categories_nest_and_widen_with_their_pmv_limit():
    bands = [COMFORT_DEFINITIONS[n] for n in sorted(PMV_LIMITS, key=PMV_LIMITS.get)]
    for tighter, wider in itertools.pairwise(bands):
        assert wider.lower <= tighter.lower and tighter.upper <= wider.upper
        assert _pmv(wider.upper) > _pmv(tighter.upper)
