r"""
The house: ISO 13790 five-resistance, one-capacitance network with an air node.

The network is built from geometry, with its solar and internal gains.

ISO 13790's simple hourly method (5R1C) has one thermal capacitance, the building mass, and
treats the indoor air and the central surface node as massless. A cooling loop that reacts
in minutes needs the air to have a capacity of its own, so the air node here carries the air
and the furniture (about 0.6 kWh/K for the default house); the surface node stays algebraic.
The floor's conduction goes to the ground at ``temp_ground`` rather than to the outdoor air
(in summer the ground is a heat sink, the outdoor air a source).

State: air temperature and mass temperature (°C), plus the room humidity ratio (kg/kg) in a
separate moisture balance. Inputs: outdoor and ground temperatures, heat flows to the air,
surface and mass nodes. The network is linear, so it is discretised exactly (zero-order hold,
inputs held over a step) once per time step size.

References
----------
.. [1] ISO 13790:2008, Energy performance of buildings - Calculation of energy use for space
   heating and cooling, section 12.2 and annex C.
.. [2] ISO 13370:2017, Thermal performance of buildings - Heat transfer via the ground.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from hvaclab._compat import quiet_pvlib
from hvaclab.errors import ConfigError
from hvaclab.psychro import CP_DRY_AIR, density_dry_air
from hvaclab.units import SECONDS_PER_HOUR

#: Heat-transfer coefficient between the internal surfaces and the air node (ISO 13790). [W/(m2 K)]
H_IS = 3.45
#: Heat-transfer coefficient between the mass and the surface node (ISO 13790). [W/(m2 K)]
H_MS = 9.1
#: Ratio of the total internal surface area to the floor area (ISO 13790, 7.2.2.2). [-]
AREA_RATIO_TOTAL = 4.5
#: Effective mass area and internal heat capacity per floor area by class (ISO 13790, table 12).
MASS_CLASSES = {
    "very-light": (2.5, 80e3),
    "light": (2.5, 110e3),
    "medium": (2.5, 165e3),
    "heavy": (3.0, 260e3),
    "very-heavy": (3.5, 370e3),
}
#: External surface resistance (ISO 6946). [m2 K/W]
R_SE = 0.04
#: Radiative coefficient to the sky, 5 times an emissivity of 0.9 (ISO 13790, 11.4.6). [W/(m2 K)]
H_R_SKY = 4.5
#: Mean difference between the outdoor air and the apparent sky temperature (ISO 13790). [K]
DELTA_T_SKY = 11.0
#: Facade azimuths, degrees clockwise from north, before the house's rotation.
FACADE_AZIMUTH = {"north": 0.0, "east": 90.0, "south": 180.0, "west": 270.0}
#: Seconds in an hour.


@dataclass(frozen=True)
class HouseParams:
    """
    Geometry and construction of a single-zone dwelling.

    The defaults describe a 120 m2 single-storey house of 1990-2010 construction (masonry,
    modest insulation, double glazing in aluminium frames), medium mass: overall conductance
    about 370 W/K including ventilation, mass capacity 5.5 kWh/K (time constant about 15 h),
    and a design cooling load of about 8 kW on a 37-40 °C day with clear sky.
    """

    floor_area: float = 120.0
    """Conditioned floor area. [m2]"""
    storeys: int = 1
    """Number of storeys (the footprint is floor_area / storeys). [-]"""
    storey_height: float = 2.7
    """Clear height of a storey. [m]"""
    aspect_ratio: float = 1.25
    """Footprint length over width; the long facades face north and south. [-]"""
    window_area_south: float = 7.0
    """Glazed area (with frames) on the south facade. [m2]"""
    window_area_east: float = 4.0
    """Glazed area on the east facade. [m2]"""
    window_area_west: float = 4.0
    """Glazed area on the west facade. [m2]"""
    window_area_north: float = 4.0
    """Glazed area on the north facade. [m2]"""
    rotation: float = 0.0
    """Rotation of the house, clockwise from the "south facade faces south" position. [deg]"""
    u_wall: float = 1.2
    """Thermal transmittance of the opaque walls. [W/(m2 K)]"""
    u_roof: float = 0.75
    """Thermal transmittance of the roof. [W/(m2 K)]"""
    u_floor: float = 0.45
    """Effective transmittance of the ground floor to the ground (ISO 13370). [W/(m2 K)]"""
    u_window: float = 2.8
    """Thermal transmittance of the windows, frames included. [W/(m2 K)]"""
    thermal_bridges: float = 0.05
    """Extra transmittance spread over the envelope area for thermal bridges. [W/(m2 K)]"""
    g_window: float = 0.6
    """Total solar energy transmittance of the glazing at normal incidence. [-]"""
    frame_fraction: float = 0.25
    """Frame share of the window area. [-]"""
    shading_factor: float = 0.85
    """Remaining share of the solar gain after shading by surroundings and curtains. [-]"""
    absorptance_wall: float = 0.5
    """Solar absorptance of the wall's outer surface. [-]"""
    absorptance_roof: float = 0.65
    """Solar absorptance of the roof's outer surface. [-]"""
    roof_tilt: float = 0.0
    """Roof slope (0 = flat). [deg]"""
    mass_class: str = "medium"
    """ISO 13790 mass class: very-light, light, medium, heavy or very-heavy."""
    air_changes: float = 0.8
    """Ventilation and infiltration air changes. [1/h]"""
    furniture_capacity: float = 15e3
    """Capacity of furniture and light partitions lumped with the air, per floor area.
    [J/(m2 K)]"""
    internal_gains: float = 4.0
    """Sensible internal gains (occupants, appliances, lighting), per floor area. [W/m2]"""
    moisture_gains: float = 0.25
    """Moisture released indoors (occupants, cooking, washing). [kg/h]"""
    moisture_capacity: float = 4.0
    """Moisture capacity of the room air and furnishings, as a multiple of the air's. [-]"""
    temp_ground: float = 18.0
    """Temperature of the ground under the floor (a mid-summer value). [°C]"""

    def __post_init__(self):
        ranges = {
            "floor_area": (10.0, 5000.0),
            "storeys": (1, 10),
            "storey_height": (2.0, 6.0),
            "aspect_ratio": (0.1, 10.0),
            "window_area_south": (0.0, 1000.0),
            "window_area_east": (0.0, 1000.0),
            "window_area_west": (0.0, 1000.0),
            "window_area_north": (0.0, 1000.0),
            "rotation": (-360.0, 360.0),
            "u_wall": (0.05, 5.0),
            "u_roof": (0.05, 5.0),
            "u_floor": (0.0, 5.0),
            "u_window": (0.3, 7.0),
            "thermal_bridges": (0.0, 1.0),
            "g_window": (0.0, 1.0),
            "frame_fraction": (0.0, 0.9),
            "shading_factor": (0.0, 1.0),
            "absorptance_wall": (0.0, 1.0),
            "absorptance_roof": (0.0, 1.0),
            "roof_tilt": (0.0, 60.0),
            "air_changes": (0.05, 10.0),
            "furniture_capacity": (0.0, 200e3),
            "internal_gains": (0.0, 50.0),
            "moisture_gains": (0.0, 10.0),
            "moisture_capacity": (1.0, 50.0),
            "temp_ground": (-10.0, 35.0),
        }
        for name, (lo, hi) in ranges.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"house.{name} must be a number, got {value!r}")
            if not np.isfinite(value) or not lo <= value <= hi:
                raise ConfigError(f"house.{name} = {value} is outside {lo}..{hi}")
        if self.mass_class not in MASS_CLASSES:
            raise ConfigError(
                f"house.mass_class {self.mass_class!r} is unknown; "
                f"expected one of {sorted(MASS_CLASSES)}"
            )
        if self.window_area > 0.8 * self.wall_area_gross:
            raise ConfigError(
                f"house window areas ({self.window_area:.1f} m2) exceed 80 % of the gross wall "
                f"area ({self.wall_area_gross:.1f} m2)"
            )

    def replace(self, **changes) -> HouseParams:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @property
    def footprint(self) -> float:
        """Ground-floor area, also the roof's plan area [m2]."""
        return self.floor_area / self.storeys

    @property
    def volume(self) -> float:
        """Conditioned air volume [m3]."""
        return self.floor_area * self.storey_height

    @property
    def facade_lengths(self) -> dict[str, float]:
        """Length of each facade [m]."""
        width = np.sqrt(self.footprint / self.aspect_ratio)
        length = self.aspect_ratio * width
        return {"north": length, "south": length, "east": width, "west": width}

    @property
    def wall_area_gross(self) -> float:
        """Facade area including windows [m2]."""
        return sum(self.facade_lengths.values()) * self.storey_height * self.storeys

    @property
    def window_areas(self) -> dict[str, float]:
        """Glazed area of each facade [m2]."""
        return {
            "north": self.window_area_north,
            "east": self.window_area_east,
            "south": self.window_area_south,
            "west": self.window_area_west,
        }

    @property
    def window_area(self) -> float:
        """Total glazed area [m2]."""
        return sum(self.window_areas.values())

    @property
    def roof_area(self) -> float:
        """Roof surface area (the footprint over the cosine of the slope) [m2]."""
        return self.footprint / np.cos(np.radians(self.roof_tilt))


#: Panes of the glazing whose angular transmittance the window gains follow (the default
#: house's double glazing). [-]
GLAZING_PANES = 2
#: Fields :func:`resized` scales with the floor area: the glazing (so the window-to-floor ratio,
#: 16 % in the default house, is kept) and the moisture released indoors (occupants). Every
#: other field is per floor area or per element (transmittances, air changes, gains per m2,
#: absorptances), so the house's physics per m2 stays the default's.
SIZE_FIELDS = (
    "window_area_south", "window_area_east", "window_area_west", "window_area_north",
    "moisture_gains",
)  # fmt: skip
#: Floor area of the ``study-load`` preset (:func:`hvaclab.bench.study_load.calibrate` on the
#: default plant, 2026-12-24; the test suite re-runs the calibration). [m2]
STUDY_LOAD_FLOOR_AREA = 27.75


def resized(floor_area: float, base: HouseParams | None = None) -> dict[str, Any]:
    """
    The changes that make a house of another size with the same construction.

    Parameters
    ----------
    floor_area : float
        The new floor area. [m2]
    base : HouseParams, optional
        The house resized (default: the default house).

    Returns
    -------
    dict
        ``floor_area`` and each of :data:`SIZE_FIELDS` scaled by ``floor_area`` over the base's.
    """
    house = base or HouseParams()
    factor = float(floor_area) / house.floor_area
    return {"floor_area": float(floor_area)} | {
        name: getattr(house, name) * factor for name in SIZE_FIELDS
    }


#: Built-in house presets, as changes to :class:`~hvaclab.plant.house.HouseParams`:
#:
#: - ``default``: the default 120 m2 single-storey house of 1990-2010 masonry, medium mass;
#: - ``insulated``: the same house to a post-2015 envelope (walls 0.35, roof 0.25, low-e
#:   double glazing 1.4 W/(m2 K) with g = 0.5, tighter: 0.5 air changes per hour);
#: - ``light``: the default envelope with ISO 13790 light mass (timber frame);
#: - ``heavy``: the default envelope with ISO 13790 heavy mass (solid masonry, concrete slabs);
#: - ``study-load``: the default house's construction on a smaller floor,
#:   :data:`STUDY_LOAD_FLOOR_AREA` (:func:`resized`: windows and moisture gains scaled with
#:   it, every per-m2 value the default's), chosen so that PI + hysteresis delivers the study's
#:   mean cooling, 0.91 kW (its Table 4), on the bundled 48 h with the default unit
#:   (:func:`hvaclab.bench.study_load.calibrate`). It matches an input condition the study
#:   reports (its load), not the results compared. The 8 kW-class unit is then as oversized
#:   for this house as the study's 7-9 kW unit (its Table 1) is for its load.
HOUSE_PRESETS: dict[str, dict] = {
    "default": {},
    "insulated": {
        "u_wall": 0.35,
        "u_roof": 0.25,
        "u_window": 1.4,
        "g_window": 0.5,
        "air_changes": 0.5,
    },
    "light": {"mass_class": "light"},
    "heavy": {"mass_class": "heavy"},
    "study-load": resized(STUDY_LOAD_FLOOR_AREA),
}


def house_preset(name: str) -> HouseParams:
    """
    A built-in house (:data:`HOUSE_PRESETS`).

    Raises
    ------
    ConfigError
        For an unknown name; the message lists the known ones.
    """
    if name not in HOUSE_PRESETS:
        raise ConfigError(
            f"unknown house preset {name!r}; expected one of {', '.join(HOUSE_PRESETS)}"
        )
    return dataclasses.replace(HouseParams(), **HOUSE_PRESETS[name])


@dataclass(frozen=True)
class HouseNetwork:
    """Conductances and capacitances of the house's RC network (derived, never set by hand)."""

    h_ve: float
    """Ventilation: air node to outdoor air. [W/K]"""
    h_is: float
    """Air node to surface node. [W/K]"""
    h_win: float
    """Surface node to outdoor air, through the windows. [W/K]"""
    h_ms: float
    """Surface node to mass node. [W/K]"""
    h_em: float
    """Mass node to outdoor air (walls and roof, in series with h_ms). [W/K]"""
    h_eg: float
    """Mass node to the ground (floor, in series with h_ms). [W/K]"""
    cap_air: float
    """Air node capacity: air and furniture. [J/K]"""
    cap_mass: float
    """Building mass capacity. [J/K]"""
    frac_surface: float
    """Share of the solar and radiant internal gains that reaches the surface node. [-]"""
    frac_mass: float
    """Share that reaches the mass node. [-]"""
    air_mass: float
    """Mass of dry air in the zone. [kg]"""
    flow_ve: float
    """Ventilation dry-air mass flow. [kg/s]"""

    @property
    def ua(self) -> float:
        """Steady-state conductance from the indoor air to outdoor air and ground [W/K]."""
        # Eliminate the surface and mass nodes: series/parallel reduction.
        h_mass_out = self.h_em + self.h_eg
        h_surface_out = self.h_win + 1.0 / (1.0 / self.h_ms + 1.0 / h_mass_out)
        return self.h_ve + 1.0 / (1.0 / self.h_is + 1.0 / h_surface_out)

    @property
    def time_constant(self) -> float:
        """Mass capacity over the overall conductance, ISO 13790's building time constant [s]."""
        return self.cap_mass / self.ua

    def continuous(self):
        """
        Continuous-time state-space matrices.

        Returns
        -------
        a : ndarray, shape (2, 2)
            State matrix for x = [temp_air, temp_mass]. [1/s]
        b : ndarray, shape (2, 5)
            Input matrix for d = [temp_out, temp_ground, phi_air, phi_surface, phi_mass]
            (°C, °C, W, W, W). [1/s] and [K/J]
        c_surface : ndarray, shape (7,)
            Surface temperature as a combination of [x, d] (algebraic node).
        """
        h_sum = self.h_is + self.h_win + self.h_ms
        # temp_surface = (h_is Ta + h_win To + h_ms Tm + phi_s) / h_sum
        c_s = np.array([self.h_is, self.h_ms, self.h_win, 0.0, 0.0, 1.0, 0.0]) / h_sum
        ca, cm = self.cap_air, self.cap_mass
        # Air: h_ve (To - Ta) + h_is (Ts - Ta) + phi_a
        row_a = np.array([-self.h_ve - self.h_is, 0.0, self.h_ve, 0.0, 1.0, 0.0, 0.0])
        row_a = row_a + self.h_is * c_s
        # Mass: h_em (To - Tm) + h_eg (Tg - Tm) + h_ms (Ts - Tm) + phi_m
        row_m = np.array(
            [0.0, -self.h_em - self.h_eg - self.h_ms, self.h_em, self.h_eg, 0.0, 0.0, 1.0]
        )
        row_m = row_m + self.h_ms * c_s
        a = np.array([row_a[:2] / ca, row_m[:2] / cm])
        b = np.array([row_a[2:] / ca, row_m[2:] / cm])
        return a, b, c_s

    def discretise(self, dt: float):
        r"""
        Exact zero-order-hold discretisation, with the matrices of the step averages.

        Parameters
        ----------
        dt : float
            Step length. [s]

        Returns
        -------
        ad, bd : ndarray
            x[k+1] = ad x[k] + bd d[k].
        am, bm : ndarray
            Mean of x over the step: am x[k] + bm d[k] (exact, for energy accounting).

        Notes
        -----
        With :math:`M = [[A, I, 0], [0, 0, I], [0, 0, 0]]`, :math:`e^{M \Delta t}` holds
        :math:`e^{A\Delta t}`, :math:`\Gamma_1 = \int_0^{\Delta t} e^{As} ds` and
        :math:`\Gamma_2 = \int_0^{\Delta t}\int_0^\tau e^{As} ds\, d\tau`; then
        ``bd`` = Γ1 B, ``am`` = Γ1/Δt, ``bm`` = Γ2 B/Δt.
        """
        a, b, _ = self.continuous()
        n = a.shape[0]
        m = np.zeros((3 * n, 3 * n))
        m[:n, :n] = a
        m[:n, n : 2 * n] = np.eye(n)
        m[n : 2 * n, 2 * n :] = np.eye(n)
        e = scipy.linalg.expm(m * dt)
        ad, g1, g2 = e[:n, :n], e[:n, n : 2 * n], e[:n, 2 * n :]
        return ad, g1 @ b, g1 / dt, g2 @ b / dt


def house_network(params: HouseParams) -> HouseNetwork:
    """
    Derive the RC network of a house from its geometry (ISO 13790, section 12.2).

    Parameters
    ----------
    params : HouseParams
        The house.

    Returns
    -------
    HouseNetwork
    """
    a_m_ratio, c_m_area = MASS_CLASSES[params.mass_class]
    area_mass = a_m_ratio * params.floor_area
    area_total = AREA_RATIO_TOTAL * params.floor_area
    wall_opaque = params.wall_area_gross - params.window_area
    envelope = wall_opaque + params.roof_area + params.footprint + params.window_area
    h_bridges = params.thermal_bridges * envelope
    h_walls_roof = params.u_wall * wall_opaque + params.u_roof * params.roof_area + h_bridges
    h_ground = params.u_floor * params.footprint
    h_win = params.u_window * params.window_area
    h_ms = H_MS * area_mass
    h_op = h_walls_roof + h_ground
    # ISO 13790 (12.2.2): the opaque conductance is split into h_em in series with h_ms.
    h_em_total = 1.0 / (1.0 / h_op - 1.0 / h_ms)
    rho = float(density_dry_air(25.0, 0.010))
    air_mass = rho * params.volume
    flow_ve = air_mass * params.air_changes / SECONDS_PER_HOUR
    frac_mass = area_mass / area_total
    frac_surface = 1.0 - frac_mass - h_win / (H_MS * area_total)
    return HouseNetwork(
        h_ve=flow_ve * CP_DRY_AIR,
        h_is=H_IS * area_total,
        h_win=h_win,
        h_ms=h_ms,
        h_em=h_em_total * h_walls_roof / h_op,
        h_eg=h_em_total * h_ground / h_op,
        cap_air=air_mass * CP_DRY_AIR + params.furniture_capacity * params.floor_area,
        cap_mass=c_m_area * params.floor_area,
        frac_surface=frac_surface,
        frac_mass=frac_mass,
        air_mass=air_mass,
        flow_ve=flow_ve,
    )


def solar_gains(params: HouseParams, weather, seconds) -> dict[str, np.ndarray]:
    r"""
    Solar heat gains through the windows and on the opaque envelope.

    Parameters
    ----------
    params : HouseParams
        Geometry and surface properties.
    weather : hvaclab.weather.Weather
        Irradiance and the site's location.
    seconds : array
        Times from the start of the weather period. [s]

    Returns
    -------
    dict of arrays
        ``solar_windows`` and ``solar_opaque`` [W] (the latter includes the loss by
        long-wave radiation to the sky, so it is negative at night).

    Notes
    -----
    Facade and roof irradiance from pvlib's isotropic-sky transposition with ground albedo
    0.2. Windows: :math:`\Phi = \sum A_w (1 - F_F) g_n F_{sh} (I_b K_b + I_s K_s + I_g K_g)`
    with the beam's incidence angle modifier :math:`K_b` (pvlib ``iam.physical`` of a glass
    pane, n = 1.526, per pane of :data:`GLAZING_PANES`) and its sky and ground diffuse
    averages :math:`K_s, K_g` (``iam.marion_diffuse``); opaque elements
    (ISO 13790, 11.3.4): :math:`\Phi = \sum \alpha R_{se} U A I - F_r R_{se} U A h_r
    \Delta\theta_{er}` with :math:`F_r` = 1 for the roof and 0.5 for walls.

    Times closer together than :data:`SOLAR_GRID` are computed on that grid and interpolated
    linearly (the sun moves 0.25 degrees a minute; the weather's irradiance is hourly or
    quarter-hourly data interpolated linearly, which a 60 s grid reproduces): a season at
    10 s steps needs the sun's position at a million instants otherwise, about 6 s of pvlib.
    """
    seconds = np.asarray(seconds, dtype=float)
    if seconds.size > 2 and float(np.min(np.diff(seconds))) < SOLAR_GRID:
        first, last = float(seconds.min()), float(seconds.max())
        grid = np.append(np.arange(first, last, SOLAR_GRID), last)
        on_grid = _solar_gains_at(params, weather, grid)
        return {name: np.interp(seconds, grid, values) for name, values in on_grid.items()}
    return _solar_gains_at(params, weather, seconds)


#: Spacing of the times the sun's position and the gains are computed at. [s]
SOLAR_GRID = 60.0


def _solar_gains_at(params: HouseParams, weather, seconds: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`solar_gains` computed at every one of ``seconds``."""
    import pvlib

    sample = weather.sample(seconds)
    times = weather.times(seconds)
    with quiet_pvlib():
        position = pvlib.solarposition.get_solarposition(
            times, weather.latitude, weather.longitude, altitude=weather.altitude
        )
        dni_extra = pvlib.irradiance.get_extra_radiation(times).to_numpy()
    zenith = position["apparent_zenith"].to_numpy()
    azimuth = position["azimuth"].to_numpy()

    def components(tilt, surface_azimuth):
        poa = pvlib.irradiance.get_total_irradiance(
            tilt,
            surface_azimuth,
            zenith,
            azimuth,
            sample["dni"],
            sample["ghi"],
            sample["dhi"],
            dni_extra=dni_extra,
            albedo=0.2,
            model="isotropic",
        )
        return {
            k: np.nan_to_num(np.asarray(poa[k], dtype=float)).clip(min=0.0)
            for k in ("poa_global", "poa_direct", "poa_sky_diffuse", "poa_ground_diffuse")
        }

    def irradiance(tilt, surface_azimuth):
        return components(tilt, surface_azimuth)["poa_global"]

    # Windows: g at normal incidence times the glazing's relative transmittance at the beam's
    # angle of incidence (pvlib's physical IAM of a pane, Fresnel and absorption, once per
    # pane) and its hemispherical averages for the sky and ground diffuse (Marion 2017).
    glass = (1.0 - params.frame_fraction) * params.g_window * params.shading_factor
    with quiet_pvlib():
        diffuse = pvlib.iam.marion_diffuse("physical", surface_tilt=90.0)
    iam_sky = float(diffuse["sky"]) ** GLAZING_PANES
    iam_ground = float(diffuse["ground"]) ** GLAZING_PANES
    windows = np.zeros_like(seconds)
    opaque = np.zeros_like(seconds)
    for facade, azimuth0 in FACADE_AZIMUTH.items():
        surface_azimuth = (azimuth0 + params.rotation) % 360.0
        poa = components(90.0, surface_azimuth)
        on_facade = poa["poa_global"]
        aoi = np.asarray(pvlib.irradiance.aoi(90.0, surface_azimuth, zenith, azimuth))
        iam_beam = np.nan_to_num(np.asarray(pvlib.iam.physical(aoi), dtype=float)) ** (
            GLAZING_PANES
        )
        transmitted = (
            poa["poa_direct"] * iam_beam
            + poa["poa_sky_diffuse"] * iam_sky
            + poa["poa_ground_diffuse"] * iam_ground
        )
        windows += glass * params.window_areas[facade] * transmitted
        wall_opaque = params.facade_lengths[facade] * params.storey_height * params.storeys
        wall_opaque -= params.window_areas[facade]
        ua_wall = params.u_wall * max(wall_opaque, 0.0)
        opaque += (
            R_SE * ua_wall * (params.absorptance_wall * on_facade - 0.5 * H_R_SKY * DELTA_T_SKY)
        )
    on_roof = irradiance(params.roof_tilt, (180.0 + params.rotation) % 360.0)
    ua_roof = params.u_roof * params.roof_area
    opaque += R_SE * ua_roof * (params.absorptance_roof * on_roof - H_R_SKY * DELTA_T_SKY)
    return {"solar_windows": windows, "solar_opaque": opaque}
