r"""
EN 14825 seasonal coefficient of performance (SCOP, SCOPon, SCOPnet) in heating.

The bin method of EN 14825 for the three reference heating seasons, for any unit given either as
a function of the outdoor temperature (the plant once it heats, the EnergyPlus heating coil of
:mod:`hvaclab.sizing.reference_heating`, a published unit of :mod:`hvaclab.sizing.sources`) or
as a table of declared points (Pdh, COPd at A-F, as manufacturers declare them). It imports
numpy, the standard library and :mod:`hvaclab.errors`: nothing of the plant.

Method (EN 14825:2018, clause 8 / Commission Regulation (EU) No 206/2012, Annex II)
------------------------------------------------------------------------------------
Indoor air at 20 °C. For a season with design temperature :math:`T_{designh}` (average -10 °C,
warmer +2 °C, colder -22 °C) and design load :math:`P_{designh}`, the heating load of bin
:math:`j` is :math:`P_h(T_j) = P_{designh}\,pl(T_j)`, :math:`pl(T_j) = (T_j - 16) /
(T_{designh} - 16)`, which gives the test points A (-7 °C), B (+2 °C), C (+7 °C), D (+12 °C),
E (the operation limit :math:`T_{OL}`), F (the bivalent temperature :math:`T_{biv}`) and, in
the colder season, G (-15 °C). At each bin the unit's capacity :math:`P_{dh}(T_j)` and COP
:math:`COP_d(T_j)` are those at the load where it can modulate to it, at its minimum capacity
where the load is smaller (then it cycles), at its full capacity where the load is larger (then
an electric back-up heater of COP 1 supplies :math:`elbu(T_j) = P_h - P_{dh}`); below
:math:`T_{OL}` the heat pump is off and the back-up heater gives all of :math:`P_h`. With the
capacity ratio :math:`CR = P_h / P_{dh}` (at most 1), air-to-air units degrade as
:math:`COP_{bin} = COP_d\,(1 - C_{dh}(1 - CR))`, :math:`C_{dh}` = 0.25 by default; water-side
units as :math:`COP_{bin} = COP_d\,CR / (C_{dh} CR + 1 - C_{dh})`, :math:`C_{dh}` = 0.9. Then

.. math::

    SCOP_{on} = \frac{\sum_j h_j P_h(T_j)}
    {\sum_j h_j \left[\frac{P_h(T_j) - elbu(T_j)}{COP_{bin}(T_j)} + elbu(T_j)\right]},
    \qquad
    SCOP_{net} = \frac{\sum_j h_j [P_h(T_j) - elbu(T_j)]}
    {\sum_j h_j \frac{P_h(T_j) - elbu(T_j)}{COP_{bin}(T_j)}},

.. math::

    SCOP = \frac{Q_H}{Q_H / SCOP_{on} + H_{TO} P_{TO} + H_{SB} P_{SB} + H_{CK} P_{CK}
    + H_{OFF} P_{OFF}}, \qquad Q_H = P_{designh}\,H_{HE}.

For a table of declared points, :math:`P_{dh}` and :math:`COP_d` are interpolated linearly
between the points' temperatures (and extrapolated along the end segments); for a unit given
as a function, they come from it at each bin.

Data
----
Bin hours :math:`h_j` of the three seasons (average -10..15 °C, 4910 h; warmer 2..15 °C,
3590 h; colder -22..15 °C, 6446 h): EN 14825:2018 Annex B (the same as Commission Regulation
(EU) No 206/2012, Annex II, Table 1); transcription checked against the public one in
SharodX/keymark-heat-pumps, ``scripts/analysis/calculate_scop_en14825.py`` at commit
b294ccce844bb5a193becb8cfc9fceb566411f5f. Hours per functional mode of air conditioners
(:math:`H_{HE}` 1400 / 1400 / 2100 h): Regulation (EU) No 206/2012, Annex II, Table 4 (see
:data:`MODE_HOURS` for what was checked).

The published worked example, EN 14825:2018 Annex H (a fixed-capacity air-to-water unit,
average season, :math:`C_{dh}` 0.9; SCOPon 3.61), is reproduced by the tests.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from hvaclab.errors import ConfigError

#: Indoor dry bulb of the heating rating. [°C]
TEMP_IN = 20.0
#: Default degradation coefficient of air-to-air units in heating, and of water-side units. [-]
CDH_DEFAULT = 0.25
CDH_WATER_DEFAULT = 0.9
#: Degradation forms: "air" (air-to-air units), "water" (water- or brine-side units).
DEGRADATIONS = ("air", "water")


@dataclass(frozen=True)
class Climate:
    """A reference heating season: design temperature, bins, test points."""

    name: str
    temp_design: float
    """Reference design temperature :math:`T_{designh}`. [°C]"""
    bin_temps: tuple[float, ...]
    """Bin outdoor temperatures, coldest first. [°C]"""
    bin_hours: tuple[float, ...]
    """Hours of each bin. [h]"""
    points: tuple[tuple[str, float], ...]
    """The named part-load test points (A-D, G) and their outdoor temperature. [°C]"""
    tbiv_max: float
    """Warmest bivalent temperature the standard allows. [°C]"""
    tbiv_default: float
    """The bivalent temperature hvaclab sizes a unit's design load for by default: a test
    point's (A in the average season, the design temperature in the warmer, G in the colder).
    [°C]"""

    def part_load_ratio(self, temp_out):
        """:math:`(T_j - 16) / (T_{designh} - 16)` at an outdoor temperature [°C]."""
        return (np.asarray(temp_out, dtype=float) - 16.0) / (self.temp_design - 16.0)


def _bins(first: int, hours: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    return tuple(float(first + k) for k in range(len(hours))), tuple(float(h) for h in hours)


_AVERAGE = _bins(
    -10,
    (1, 25, 23, 24, 27, 68, 91, 89, 165, 173, 240, 280, 320, 357, 356, 303, 330, 326, 348,
     335, 315, 215, 169, 151, 105, 74),
)  # fmt: skip
_WARMER = _bins(2, (3, 22, 63, 63, 175, 162, 259, 360, 428, 430, 503, 444, 384, 294))
_COLDER = _bins(
    -22,
    (1, 6, 13, 17, 19, 26, 39, 41, 35, 52, 37, 41, 43, 54, 90, 125, 169, 195, 278, 306, 454,
     385, 490, 533, 380, 228, 261, 279, 229, 269, 233, 230, 243, 191, 146, 150, 97, 61),
)  # fmt: skip

#: The three reference heating seasons (EN 14825:2018 Annex B; Regulation 206/2012 Annex II).
CLIMATES = {
    "average": Climate(
        "average",
        -10.0,
        *_AVERAGE,
        (("A", -7.0), ("B", 2.0), ("C", 7.0), ("D", 12.0)),
        2.0,
        -7.0,
    ),
    "warmer": Climate("warmer", 2.0, *_WARMER, (("B", 2.0), ("C", 7.0), ("D", 12.0)), 7.0, 2.0),
    "colder": Climate(
        "colder",
        -22.0,
        *_COLDER,
        (("A", -7.0), ("B", 2.0), ("C", 7.0), ("D", 12.0), ("G", -15.0)),
        -7.0,
        -15.0,
    ),
}

#: Hours per functional mode of air conditioners in each heating season: equivalent active
#: (HE), thermostat-off (TO), standby (SB), crankcase-heater (CK) and off (OFF) mode, from
#: Regulation (EU) No 206/2012, Annex II, Table 4. The heating-only rows (HHE, HTO, HSB, HOFF,
#: HCK) agree with two public transcriptions (their warmer and colder HCK are not HTO + HOFF;
#: kept as printed there); the reversible rows (no off mode, crankcase heater during
#: thermostat-off only) were not checked against a second copy. [h]
MODE_HOURS = {
    "reversible": {
        "average": {"HE": 1400.0, "TO": 179.0, "SB": 0.0, "CK": 179.0, "OFF": 0.0},
        "warmer": {"HE": 1400.0, "TO": 755.0, "SB": 0.0, "CK": 755.0, "OFF": 0.0},
        "colder": {"HE": 2100.0, "TO": 131.0, "SB": 0.0, "CK": 131.0, "OFF": 0.0},
    },
    "heating-only": {
        "average": {"HE": 1400.0, "TO": 179.0, "SB": 0.0, "CK": 3851.0, "OFF": 3672.0},
        "warmer": {"HE": 1400.0, "TO": 755.0, "SB": 0.0, "CK": 4476.0, "OFF": 4345.0},
        "colder": {"HE": 2100.0, "TO": 131.0, "SB": 0.0, "CK": 2944.0, "OFF": 2189.0},
    },
}


@dataclass(frozen=True)
class DeclaredPoint:
    """A declared heating point: capacity and COP at an outdoor temperature."""

    temp_out: float
    """Outdoor dry bulb :math:`T_j`. [°C]"""
    pdh: float
    """Declared capacity :math:`P_{dh}`. [W] (or kW, consistently with the design load)"""
    cop: float
    """Declared COP :math:`COP_d`. [-]"""


def _climate(name: str) -> Climate:
    if name not in CLIMATES:
        raise ConfigError(f"unknown heating season {name!r}; expected one of {sorted(CLIMATES)}")
    return CLIMATES[name]


def _check_positive(name: str, value, allow_zero: bool = False) -> float:
    x = float(value)
    if not math.isfinite(x) or x < 0.0 or (x == 0.0 and not allow_zero):
        raise ConfigError(f"{name} must be a {'non-negative' if allow_zero else 'positive'} "
                          f"number, got {value!r}")  # fmt: skip
    return x


def degraded_cop(cop: float, cr: float, cdh: float, degradation: str = "air") -> float:
    r"""
    The bin COP of a unit cycling at capacity ratio ``cr`` (EN 14825).

    Parameters
    ----------
    cop : float
        COP at the capacity the unit cycles at (:math:`COP_d`). [-]
    cr : float
        Capacity ratio, load over that capacity, in (0, 1]. [-]
    cdh : float
        Degradation coefficient. [-]
    degradation : str
        ``"air"``: :math:`COP_d (1 - C_{dh}(1 - CR))`; ``"water"``:
        :math:`COP_d\,CR / (C_{dh} CR + 1 - C_{dh})`.

    Returns
    -------
    float
        :math:`COP_{bin}`. [-]
    """
    if degradation == "air":
        return cop * (1.0 - cdh * (1.0 - cr))
    return cop * cr / (cdh * cr + 1.0 - cdh)


def scop(
    unit: Callable | Sequence[DeclaredPoint],
    climate: str = "average",
    *,
    pdesignh: float | None = None,
    tbiv: float | None = None,
    tol: float | None = None,
    cdh: float | None = None,
    degradation: str = "air",
    appliance: str = "reversible",
    power_to: float = 0.0,
    power_sb: float = 0.0,
    power_ck: float = 0.0,
    power_off: float = 0.0,
) -> dict:
    """
    EN 14825 SCOP, SCOPon and SCOPnet of a unit in one reference heating season.

    Parameters
    ----------
    unit : callable or sequence of DeclaredPoint
        Either ``unit(temp_out [°C]) -> (capacity_max, cop_at, capacity_min)`` (or the first
        two: ``capacity_min`` 0, a unit that modulates down to any load), ``cop_at(capacity) ->
        COP`` for a capacity between the two; or declared points (at least two temperatures).
        Capacities in W (or kW, like ``pdesignh``).
    climate : str
        ``"average"``, ``"warmer"`` or ``"colder"``.
    pdesignh : float, optional
        Design load at :math:`T_{designh}`. Default: the one that makes the unit's full
        capacity equal the load at ``tbiv``.
    tbiv : float, optional
        Bivalent temperature for the default ``pdesignh``, at most the season's warmest allowed
        (+2, +7, -7 °C). Default: -7, +2, -15 °C (:attr:`Climate.tbiv_default`), or for
        declared points the warmest point not warmer than the allowed limit. [°C]
    tol : float, optional
        Operation limit :math:`T_{OL}`: below it the heat pump is off. Default: for a function,
        the coldest bin where it still has capacity; for declared points the coldest point. [°C]
    cdh : float, optional
        Degradation coefficient. Default 0.25 (``"air"``) or 0.9 (``"water"``). [-]
    degradation : str
        ``"air"`` or ``"water"`` (:func:`degraded_cop`).
    appliance : str
        ``"reversible"`` or ``"heating-only"``: which :data:`MODE_HOURS` apply.
    power_to, power_sb, power_ck, power_off : float
        Power in thermostat-off, standby, crankcase-heater and off mode. [W] (or kW)

    Returns
    -------
    dict
        ``scop``, ``scop_on``, ``scop_net`` [-]; ``pdesignh``; ``tbiv`` (the coldest bin from
        which up the unit meets the load without back-up) and ``tol`` [°C]; ``q_h``
        (reference annual heating demand), ``q_he`` (annual electricity), ``q_backup`` (the
        back-up heater's share) in units of capacity times hours; ``climate``, ``cdh``,
        ``degradation``, ``appliance``, ``hours``; ``bins`` (per bin ``temp``, ``hours``,
        ``pl``, ``load``, ``pdh``, ``cop_d``, ``cr``, ``cop_bin``, ``elbu``, ``energy``) and
        ``points`` (the bins at the climate's test points and at E and F).

    Raises
    ------
    ConfigError
        For an unknown season, degradation or appliance, a non-positive design load, a negative
        power, a degradation coefficient outside [0, 1], a bivalent temperature above the
        season's limit, or a unit without capacity.
    """
    clim = _climate(climate)
    if degradation not in DEGRADATIONS:
        raise ConfigError(f"unknown degradation {degradation!r}; expected one of {DEGRADATIONS}")
    if appliance not in MODE_HOURS:
        raise ConfigError(f"unknown appliance {appliance!r}; expected one of {sorted(MODE_HOURS)}")
    cd = (CDH_DEFAULT if degradation == "air" else CDH_WATER_DEFAULT) if cdh is None else cdh
    if not (math.isfinite(float(cd)) and 0.0 <= float(cd) <= 1.0):
        raise ConfigError(f"degradation coefficient cdh = {cd} is outside 0..1")
    powers = {
        key: _check_positive(name, value, allow_zero=True)
        for key, name, value in (
            ("TO", "power_to", power_to),
            ("SB", "power_sb", power_sb),
            ("CK", "power_ck", power_ck),
            ("OFF", "power_off", power_off),
        )
    }
    at, tol_default = _unit_at(unit)
    temps = np.asarray(clim.bin_temps)
    if tol is None:
        tol = tol_default if tol_default is not None else _coldest_running(at, temps)
    tol = float(tol)
    if pdesignh is None:
        if tbiv is None:
            tbiv = _default_tbiv(unit, clim, tol)
        if not (math.isfinite(float(tbiv)) and float(tbiv) <= clim.tbiv_max):
            raise ConfigError(
                f"bivalent temperature {tbiv} °C is above the {clim.name} season's limit "
                f"{clim.tbiv_max} °C"
            )
        t_biv = max(float(tbiv), tol)
        q_full = at(t_biv)[0]
        pdesignh = q_full / float(clim.part_load_ratio(t_biv))
    p_design = _check_positive("pdesignh", pdesignh)
    bins = []
    for t, h in zip(clim.bin_temps, clim.bin_hours, strict=True):
        bins.append(_bin(at, t, h, p_design, clim, tol, float(cd), degradation))
    load = sum(b["hours"] * b["load"] for b in bins)
    energy = sum(b["energy"] for b in bins)
    backup = sum(b["hours"] * b["elbu"] for b in bins)
    hp_heat = load - backup
    hp_energy = energy - backup
    hours = MODE_HOURS[appliance][clim.name]
    q_h = p_design * hours["HE"]
    scop_on = load / energy
    q_he = q_h / scop_on + sum(hours[k] * powers[k] for k in powers)
    tbiv_found = max(tol, clim.bin_temps[0])
    for b in reversed(bins):
        if b["elbu"] > 1e-9 * p_design:
            tbiv_found = b["temp"] + 1.0
            break
    named = dict(clim.points) | {"E": tol, "F": tbiv_found}
    return {
        "scop": q_h / q_he,
        "scop_on": scop_on,
        "scop_net": hp_heat / hp_energy if hp_energy > 0.0 else float("nan"),
        "pdesignh": p_design,
        "tbiv": tbiv_found,
        "tol": tol,
        "q_h": q_h,
        "q_he": q_he,
        "q_backup": backup,
        "climate": clim.name,
        "cdh": float(cd),
        "degradation": degradation,
        "appliance": appliance,
        "hours": dict(hours),
        "bins": bins,
        "points": {
            name: next(b for b in bins if b["temp"] == max(round(t), clim.bin_temps[0]))
            for name, t in named.items()
        },
    }


def _bin(at, t, h, p_design, clim, tol, cd, degradation) -> dict:
    pl = float(clim.part_load_ratio(t))
    load = p_design * pl
    row = {"temp": t, "hours": h, "pl": pl, "load": load}
    if t < tol:
        row.update(pdh=0.0, cop_d=0.0, cr=0.0, cop_bin=0.0, elbu=load, energy=h * load)
        return row
    q_max, cop_at, q_min = at(t)
    q_run = min(max(load, q_min), q_max)
    cop_d = float(cop_at(q_run))
    cr = min(load / q_run, 1.0)
    cop_bin = degraded_cop(cop_d, cr, cd, degradation)
    elbu = max(load - q_max, 0.0)
    if cop_bin <= 0.0:
        raise ConfigError(f"the unit's COP at {t:.0f} °C is {cop_bin}; it must be positive")
    energy = h * ((load - elbu) / cop_bin + elbu)
    row.update(pdh=q_run, cop_d=cop_d, cr=cr, cop_bin=cop_bin, elbu=elbu, energy=energy)
    return row


def _unit_at(unit) -> tuple[Callable, float | None]:
    """The unit as ``at(temp) -> (q_max, cop_at, q_min)``, and a default operation limit."""
    if callable(unit):

        def at(temp):
            out = unit(temp)
            if len(out) == 2:
                return float(out[0]), out[1], 0.0
            return float(out[0]), out[1], float(out[2])

        return at, None
    points = sorted(unit, key=lambda p: p.temp_out)
    if len({p.temp_out for p in points}) < 2:
        raise ConfigError("declared points need at least two outdoor temperatures")
    for p in points:
        _check_positive("declared capacity pdh", p.pdh)
        _check_positive("declared COP", p.cop)
    xs = np.array([p.temp_out for p in points])
    pdh = np.array([p.pdh for p in points])
    cop = np.array([p.cop for p in points])

    def at_declared(temp):
        q = _interp_lines(temp, xs, pdh)
        c = _interp_lines(temp, xs, cop)
        # The declared capacity is the one it runs at: it modulates no further (min = max).
        return q, (lambda _q, c=c: c), q

    return at_declared, float(xs[0])


def _interp_lines(x: float, xs: np.ndarray, ys: np.ndarray) -> float:
    """Linear interpolation through points sharing a temperature (their mean), extrapolated."""
    ux = np.unique(xs)
    uy = np.array([ys[xs == v].mean() for v in ux])
    if x < ux[0]:
        return float(uy[0] + (uy[1] - uy[0]) * (x - ux[0]) / (ux[1] - ux[0]))
    if x > ux[-1]:
        return float(uy[-1] + (uy[-1] - uy[-2]) * (x - ux[-1]) / (ux[-1] - ux[-2]))
    return float(np.interp(x, ux, uy))


def _coldest_running(at, temps) -> float:
    for t in temps:
        if at(float(t))[0] > 0.0:
            return float(t)
    raise ConfigError("the unit has no heating capacity in any bin of the season")


def _default_tbiv(unit, clim: Climate, tol: float) -> float:
    if callable(unit):
        return clim.tbiv_default
    colder = [p.temp_out for p in unit if p.temp_out <= clim.tbiv_max]
    return max(colder) if colder else tol


def scop_all(unit, **kwargs) -> dict[str, dict]:
    """:func:`scop` in each of the three reference seasons (same keyword arguments)."""
    return {name: scop(unit, name, **kwargs) for name in CLIMATES}
