r"""
Ten-coefficient compressor maps (AHRI 540 and EN 12900) with superheat and speed corrections.

A manufacturer describes a compressor by two bicubic polynomials in the saturated suction
(dew) temperature :math:`S` and saturated discharge (dew) temperature :math:`D`:

.. math::

    X = C_1 + C_2 S + C_3 D + C_4 S^2 + C_5 S D + C_6 D^2
        + C_7 S^3 + C_8 D S^2 + C_9 S D^2 + C_{10} D^3

one for the refrigerant mass flow, one for the electrical input, at a rating superheat and a
rating speed. AHRI 540 writes them in IP units (°F, lbm/h, W), EN 12900 in SI units (°C, kg/s
or kg/h, W or kW). Away from the rating superheat the mass flow is corrected with the suction
density (Dabiri and Rice); away from the rating speed both scale with a power law of the
speed ratio.

References
----------
.. [1] AHRI Standard 540-2020, Performance Rating of Positive Displacement Refrigerant
   Compressors.
.. [2] EN 12900:2013, Refrigerant compressors - Rating conditions, tolerances and
   presentation of manufacturer's performance data.
.. [3] A. E. Dabiri, C. K. Rice, "A compressor simulation model with corrections for the level
   of suction gas superheat", ASHRAE Transactions 87(2) (1981) 771-782.
.. [4] I. H. Bell et al., ACHP (Air Conditioning Heat Pump) project: a 3-ton R410A scroll
   compressor's AHRI 540 coefficients.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hvaclab.errors import ConfigError

#: Pounds (mass) per hour in kilograms per second. [kg/s per lbm/h]
LBM_PER_H_TO_KG_PER_S = 0.000125998
#: Degrees Fahrenheit per kelvin.
F_PER_K = 1.8
#: Superheat basis of AHRI 540 ratings: 20 °F. [K]
AHRI_SUPERHEAT = 20.0 / F_PER_K
#: Dabiri-Rice superheat correction factor. [-]
SUPERHEAT_CORRECTION_F = 0.75
#: How far beyond its validated envelope a map may be evaluated at all. [K]
ENVELOPE_MARGIN = 15.0

_UNITS = {
    # name: (temperature unit, mass-flow factor to kg/s, power factor to W)
    "IP": ("F", LBM_PER_H_TO_KG_PER_S, 1.0),  # AHRI 540: °F, lbm/h, W
    "SI": ("C", 1.0, 1.0),  # EN 12900 in base SI: °C, kg/s, W
    "SI-kgh-kW": ("C", 1.0 / 3600.0, 1000.0),  # EN 12900 as often printed: kg/h, kW
}


def polynomial10(coeffs, suction, discharge):
    """
    The ten-term bicubic of AHRI 540 / EN 12900.

    Parameters
    ----------
    coeffs : sequence of 10 floats
        C1..C10.
    suction, discharge : float or array
        Saturated suction and discharge dew temperatures, in the map's unit. [°F or °C]

    Returns
    -------
    float or array
        The polynomial, in the map's unit.
    """
    c = coeffs
    s = np.asarray(suction, dtype=float)
    d = np.asarray(discharge, dtype=float)
    return (
        c[0]
        + c[1] * s
        + c[2] * d
        + c[3] * s**2
        + c[4] * s * d
        + c[5] * d**2
        + c[6] * s**3
        + c[7] * d * s**2
        + c[8] * s * d**2
        + c[9] * d**3
    )


@dataclass(frozen=True)
class CompressorMap:
    """
    A manufacturer's compressor map: mass-flow and power polynomials and their basis.

    All temperatures given to methods are °C; the map converts to its own unit internally.
    """

    mass_coeffs: tuple[float, ...]
    """Ten coefficients of the mass-flow polynomial (map units)."""
    power_coeffs: tuple[float, ...]
    """Ten coefficients of the electrical-power polynomial (map units)."""
    units: str = "IP"
    """``"IP"`` (AHRI 540: °F, lbm/h, W), ``"SI"`` (°C, kg/s, W) or ``"SI-kgh-kW"``
    (°C, kg/h, kW)."""
    rating_superheat: float = AHRI_SUPERHEAT
    """Suction superheat the map was rated at. [K]"""
    rating_speed: float = 120.0
    """Compressor speed the map describes. [rps]"""
    scale: float = 1.0
    """Factor on mass flow and power (a geometrically scaled compressor). [-]"""
    speed_exponent_mass: float = 0.92
    """Mass flow scales with (speed / rating_speed) to this power [-]. 1 would mean a
    volumetric efficiency independent of speed; a rotary compressor's rises by about 12 %
    from 120 to 30 rps (0.82 to 0.92, REFERENCE section 4), i.e. (1/4)^(k-1) = 1.12, k = 0.92."""
    speed_exponent_power: float = 0.92
    """Power scales with (speed / rating_speed) to this power [-]. Equal to the mass exponent:
    the work per kilogram and the overall efficiency are taken as independent of speed."""
    envelope: tuple[float, float, float, float] = (-10.0, 15.0, 25.0, 65.0)
    """Validated envelope: suction dew min, max, discharge dew min, max [°C]. The default is
    a typical application envelope of an R410A air-conditioning compressor (assumed: the
    published coefficients come without one)."""
    name: str = ""
    """Where the coefficients come from."""

    def __post_init__(self):
        for field_name in ("mass_coeffs", "power_coeffs"):
            coeffs = getattr(self, field_name)
            try:
                values = np.asarray(coeffs, dtype=float)
            except (TypeError, ValueError):
                raise ConfigError(f"compressor map {field_name} must be numbers") from None
            if values.shape != (10,) or not np.all(np.isfinite(values)):
                raise ConfigError(
                    f"compressor map {field_name} needs exactly 10 finite coefficients "
                    f"(C1..C10 of AHRI 540 / EN 12900), got {values.size}"
                )
            object.__setattr__(self, field_name, tuple(float(v) for v in values))
        if self.units not in _UNITS:
            raise ConfigError(
                f"compressor map units {self.units!r} unknown; expected one of {sorted(_UNITS)}"
            )
        for name in ("rating_speed", "scale"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"compressor map {name} must be positive")
        if not 0.0 <= self.rating_superheat <= 30.0:
            raise ConfigError("compressor map rating_superheat must be within 0..30 K")
        te_lo, te_hi, tc_lo, tc_hi = self.envelope
        if not (te_lo < te_hi < tc_lo < tc_hi):
            raise ConfigError(f"compressor map envelope {self.envelope} is not ordered")

    def _to_map_temperature(self, temp):
        temp = np.asarray(temp, dtype=float)
        return temp * F_PER_K + 32.0 if _UNITS[self.units][0] == "F" else temp

    def in_envelope(self, temp_suction, temp_discharge):
        """True where (suction, discharge) dew temperatures [°C] lie in the validated envelope."""
        te_lo, te_hi, tc_lo, tc_hi = self.envelope
        s = np.asarray(temp_suction, dtype=float)
        d = np.asarray(temp_discharge, dtype=float)
        return (s >= te_lo) & (s <= te_hi) & (d >= tc_lo) & (d <= tc_hi)

    def _check_range(self, temp_suction, temp_discharge):
        te_lo, te_hi, tc_lo, tc_hi = self.envelope
        m = ENVELOPE_MARGIN
        s = np.asarray(temp_suction, dtype=float)
        d = np.asarray(temp_discharge, dtype=float)
        bad = ~((s >= te_lo - m) & (s <= te_hi + m) & (d >= tc_lo - m) & (d <= tc_hi + m))
        bad |= ~(np.isfinite(s) & np.isfinite(d))
        if np.any(bad):
            i = np.flatnonzero(np.broadcast_to(bad, np.broadcast(s, d).shape).ravel())[0]
            s_i = np.broadcast_to(s, bad.shape).ravel()[i]
            d_i = np.broadcast_to(d, bad.shape).ravel()[i]
            raise ConfigError(
                f"compressor map evaluated at suction {s_i:.1f} °C / discharge {d_i:.1f} °C, "
                f"more than {m:g} K outside its envelope (suction {te_lo}..{te_hi} °C, "
                f"discharge {tc_lo}..{tc_hi} °C)"
            )

    def clip(self, temp_suction, temp_discharge):
        """Temperatures [°C] clipped to the evaluable range (envelope plus the margin)."""
        te_lo, te_hi, tc_lo, tc_hi = self.envelope
        m = ENVELOPE_MARGIN
        return (
            np.clip(temp_suction, te_lo - m, te_hi + m),
            np.clip(temp_discharge, tc_lo - m, tc_hi + m),
        )

    def rated(self, temp_suction, temp_discharge):
        """
        Mass flow and power at the rating superheat and speed (the polynomials as printed).

        Parameters
        ----------
        temp_suction, temp_discharge : float or array
            Saturated suction and discharge dew temperatures. [°C]

        Returns
        -------
        mass_flow : float or array
            [kg/s], times ``scale``.
        power : float or array
            [W], times ``scale``.

        Raises
        ------
        ConfigError
            For temperatures more than :data:`ENVELOPE_MARGIN` outside the envelope.
        """
        self._check_range(temp_suction, temp_discharge)
        s = self._to_map_temperature(temp_suction)
        d = self._to_map_temperature(temp_discharge)
        _, mass_factor, power_factor = _UNITS[self.units]
        flow = polynomial10(self.mass_coeffs, s, d) * mass_factor * self.scale
        power = polynomial10(self.power_coeffs, s, d) * power_factor * self.scale
        return flow, power

    def evaluate(
        self, speed, temp_suction, temp_discharge, density_rated=None, density_actual=None
    ):
        r"""
        Mass flow and power at a speed and an actual suction density.

        Parameters
        ----------
        speed : float or array
            Compressor speed (must be positive). [rps]
        temp_suction, temp_discharge : float or array
            Saturated suction and discharge dew temperatures. [°C]
        density_rated, density_actual : float or array, optional
            Suction density at the rating superheat and at the actual superheat [kg/m3]; if
            both are given, the Dabiri-Rice correction is applied to the mass flow.

        Returns
        -------
        mass_flow : float or array
            [kg/s]
        power : float or array
            [W]

        Notes
        -----
        :math:`\dot m = [1 + F(\rho_{act}/\rho_{map} - 1)]\,\dot m_{map}\,r^{k_m}`,
        :math:`P = P_{map}\,r^{k_p}`, :math:`r = N/N_{rating}`, F = 0.75. (Dabiri-Rice write
        the correction with specific volumes, :math:`v_{map}/v_{act} = \rho_{act}/\rho_{map}`.)
        The power is left at its rated value per unit speed: at fixed suction and discharge
        pressures the isentropic work per kilogram hardly changes with superheat.
        """
        speed = np.asarray(speed, dtype=float)
        if np.any(~(speed > 0.0)):
            raise ConfigError(f"compressor speed must be positive, got {np.min(speed)} rps")
        flow, power = self.rated(temp_suction, temp_discharge)
        if density_rated is not None and density_actual is not None:
            ratio = np.asarray(density_actual) / np.asarray(density_rated)
            flow = flow * (1.0 + SUPERHEAT_CORRECTION_F * (ratio - 1.0))
        r = speed / self.rating_speed
        return flow * r**self.speed_exponent_mass, power * r**self.speed_exponent_power


#: The published 3-ton (10.5 kW) R410A scroll compressor of the ACHP project, AHRI 540 IP
#: coefficients (REFERENCE section 4): 57.9 g/s and 3.07 kW at 45/130 °F, 20 °F superheat.
ACHP_3TON_R410A_MASS = (
    217.3163128,
    5.094492028,
    -0.593170311,
    4.38e-2,
    -2.14e-2,
    1.04e-2,
    7.90e-5,
    -5.73e-5,
    1.79e-4,
    -8.08e-5,
)
ACHP_3TON_R410A_POWER = (
    -561.3615705,
    -15.62601841,
    46.92506685,
    -0.217949552,
    0.435062616,
    -0.442400826,
    2.25e-4,
    2.37e-3,
    -3.32e-3,
    2.50e-3,
)
#: Scale of the 3-ton map to hvaclab's default unit: 0.75 gives 7.75 kW of cooling, 2.02 kW of
#: input and 9.76 kW rejected at 10 °C evaporating / 50 °C condensing (REFERENCE section 4),
#: the study's size, taken as the default compressor at its maximum speed (120 rps).
DEFAULT_MAP_SCALE = 0.75


def default_compressor_map() -> CompressorMap:
    """The ACHP 3-ton R410A map scaled by 0.75 to the default unit, rated at 120 rps."""
    return CompressorMap(
        mass_coeffs=ACHP_3TON_R410A_MASS,
        power_coeffs=ACHP_3TON_R410A_POWER,
        units="IP",
        rating_superheat=AHRI_SUPERHEAT,
        rating_speed=120.0,
        scale=DEFAULT_MAP_SCALE,
        name="ACHP 3-ton R410A scroll (AHRI 540), scaled 0.75",
    )
