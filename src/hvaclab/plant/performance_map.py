r"""
Performance map of the heat pump: the steady cycle solved once on a grid, then interpolated.

The time-stepping plant needs the cycle's steady state at every step (17 280 steps per 48 h at
10 s). Solving the cycle there would cost milliseconds a step; instead the cycle is solved by
:func:`~hvaclab.plant.heat_pump.solve_cycle` on a regular grid of (compressor speed, room air
temperature, outdoor temperature, room humidity ratio), about 85 000 points, and in heating by
:func:`~hvaclab.plant.heating.solve_heating_cycle` on a grid of (speed, room air temperature,
outdoor temperature, outdoor relative humidity), twice (a clean and a frosted outdoor coil), and
stored on disk (:func:`~hvaclab.plant.refrigerant.cache_dir`) keyed by a hash of the parameters
the cycle solver reads (:class:`~hvaclab.plant.heat_pump.CycleParams`): units that differ only
in their fans, controls, ramp or time constants share one map. Stepping then costs one
quadrilinear interpolation (about 6 us in pure Python).

A map is solved at its site's barometric pressure (the weather's mean), not interpolated
between pressures. At Denver's 83.4 kPa a sea-level map would be off by up to 7 % of the unit's
full-speed sensible capacity and 44 % of its latent one; interpolating linearly between maps
solved 10 kPa apart, by up to 0.7 % and 2.2 % (99th percentiles 0.3 % and 1.1 %: the dry-wet
switch of the coil moves with pressure), as far as the map's own interpolation in its four axes
is at sea level (0.6 % and 2.2 %), and a grid of pressures would cost a first run several
solves (``benchmarks/bench_map_pressure.py``). One solve takes about 2.6 s of CPU time for the
cooling map and 0.45 s for each heating map, split by speed among forked workers on the
machine's cores (:func:`hvaclab.parallel.fork_map`): a new site costs a second or two.

Grid nodes above saturation (humidity ratios that cannot occur at that air temperature) carry
the values at saturation. Queries outside the grid are clamped to its edge; the plant reports
how many steps left the grid.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import threading
from dataclasses import dataclass
from importlib import metadata

import numpy as np

from hvaclab import progress
from hvaclab.errors import ConfigError
from hvaclab.parallel import fork_map, workers_available
from hvaclab.plant.heat_pump import CycleParams, HeatPumpParams, solve_cycle
from hvaclab.plant.heating import solve_heating_cycle
from hvaclab.plant.refrigerant import cache_dir, cycle_properties, source_digest
from hvaclab.psychro import P_STANDARD, hum_ratio_sat

#: Map axes in cooling: (first value, step, number of points).
AXES: dict[str, tuple[float, float, int] | None] = {
    "speed": None,  # from the unit's speed range, 10 intervals
    "temp_in": (10.0, 2.0, 16),  # 10..40 °C
    "temp_out": (-5.0, 2.5, 23),  # -5..50 °C
    "hum_in": (0.002, 0.001, 23),  # 2..24 g/kg
}
#: Map axes in heating; the fourth is the outdoor relative humidity (over liquid water), which
#: sets the outdoor coil's latent duty and frost.
HEATING_AXES: dict[str, tuple[float, float, int] | None] = {
    "speed": None,
    "temp_in": (6.0, 2.0, 13),  # 6..30 °C: a house heated up from cold
    "temp_out": (-20.0, 2.5, 18),  # -20..22.5 °C
    "rel_hum_out": (0.1, 0.1, 10),  # 10..100 %
}
#: Quantities stored at every node of a cooling map, in this order.
QUANTITIES = (
    "power_sens",
    "power_lat",
    "cond_rate",
    "power_comp",
    "fan_out_fraction",
    "temp_evap",
    "temp_cond",
    "mass_flow",
)
#: Quantities of a heating map: the same places, the third being the frost deposition on the
#: outdoor coil (the indoor coil is dry in heating, so the latent duty is 0) and the sensible
#: one signed as in cooling (negative: heat to the room).
HEATING_QUANTITIES = (
    "power_sens",
    "power_lat",
    "frost_rate",
    "power_comp",
    "fan_out_fraction",
    "temp_evap",
    "temp_cond",
    "mass_flow",
)
#: The maps a unit has: cooling, heating with a clean outdoor coil, heating with the coil
#: frosted as when a defrost starts.
MODES = ("cool", "heat", "heat-frosted")
#: How many of QUANTITIES the time loop interpolates (the rest are derived after the loop).
N_LOOP_QUANTITIES = 5
_SPEED_POINTS = 10
#: Modules whose code determines the map's numbers (their source is part of the cache key).
_PHYSICS_SOURCES = (
    "psychro.py",
    "plant/refrigerant.py",
    "plant/compressor.py",
    "plant/heat_exchanger.py",
    "plant/heat_pump.py",
    "plant/heating.py",
    "plant/newton.py",
    "plant/performance_map.py",
)
#: Version of the cache key's format: 3 adds the mode (2 hashed the cycle's parameters only, 1
#: every HeatPumpParams field). It is part of the hashed key, so another version's files are
#: never read.
_SCHEMA = 3


@dataclass(frozen=True)
class PerformanceMap:
    """
    Steady cycle of one unit on a regular 4-D grid, with fast interpolation.

    Build it with :func:`performance_map`; do not construct it by hand.
    """

    params: CycleParams
    """The cycle parameters the map was solved for (shared by every unit that has them)."""
    mode: str
    """Which cycle: ``"cool"``, ``"heat"`` or ``"heat-frosted"`` (:data:`MODES`)."""
    pressure: float
    """Barometric pressure the map was solved at. [Pa]"""
    lower: tuple[float, float, float, float]
    """First node of each axis (speed [rps], temp_in [°C], temp_out [°C], and the room's
    humidity ratio [kg/kg] in cooling or the outdoor relative humidity [-] in heating)."""
    step: tuple[float, float, float, float]
    """Node spacing of each axis, in the same units."""
    shape: tuple[int, int, int, int]
    """Number of nodes of each axis."""
    values: np.ndarray
    """Node values, shape ``shape + (len(QUANTITIES),)``."""
    _flat: list = dataclasses.field(repr=False, compare=False)

    def axis(self, i: int) -> np.ndarray:
        """Node coordinates of axis ``i``."""
        return self.lower[i] + self.step[i] * np.arange(self.shape[i])

    @property
    def quantities(self) -> tuple[str, ...]:
        """The quantities stored at each node, in order.

        :data:`QUANTITIES` in cooling, :data:`HEATING_QUANTITIES` in heating.
        """
        return QUANTITIES if self.mode == "cool" else HEATING_QUANTITIES

    def interpolate(
        self, speed, temp_in, temp_out, hum_in, quantities: tuple[str, ...] | None = None
    ) -> dict[str, np.ndarray]:
        """
        Interpolate every stored quantity at many points (vectorised, clamped to the grid).

        Parameters
        ----------
        speed : array
            Compressor speed. [rps]
        temp_in : array
            Room air temperature. [°C]
        temp_out : array
            Outdoor temperature. [°C]
        hum_in : array
            The fourth axis: room humidity ratio [kg/kg] in cooling, outdoor relative
            humidity [-] in heating.
        quantities : tuple of str, optional
            The names to interpolate (default: all of :attr:`quantities`).

        Returns
        -------
        dict of arrays
            One entry per name asked for.
        """
        stored = self.quantities
        names = stored if quantities is None else tuple(quantities)
        unknown = sorted(set(names) - set(stored))
        if unknown:
            raise ConfigError(f"unknown map quantities {unknown}; expected some of {stored}")
        values = self.values
        if quantities is not None:
            values = values[..., [stored.index(n) for n in names]]
        coords = np.broadcast_arrays(
            *(np.asarray(v, dtype=float) for v in (speed, temp_in, temp_out, hum_in))
        )
        index, frac = [], []
        for i, x in enumerate(coords):
            f = np.clip((x - self.lower[i]) / self.step[i], 0.0, self.shape[i] - 1.0)
            k = np.minimum(f.astype(int), self.shape[i] - 2)
            index.append(k)
            frac.append(f - k)
        result = np.zeros((*coords[0].shape, len(names)))
        for corner in range(16):
            weight = np.ones(coords[0].shape)
            idx = []
            for i in range(4):
                bit = (corner >> (3 - i)) & 1
                weight = weight * (frac[i] if bit else 1.0 - frac[i])
                idx.append(index[i] + bit)
            result += weight[..., None] * values[tuple(idx)]
        return {name: result[..., j] for j, name in enumerate(names)}

    def loop_interpolator(self):
        """
        A scalar interpolator for time loops (clamped to the grid).

        ``f(speed, temp_in, temp_out, hum_in)`` returns
        ``(power_sens, power_lat, cond_rate, power_comp, fan_out_fraction)`` as floats.

        Pure Python on a flat list of tuples: about 6 us a call, against about 60 us for a
        numpy or scipy call on a single point.
        """
        lo0, lo1, lo2, lo3 = self.lower
        st0, st1, st2, st3 = self.step
        n0, n1, n2, n3 = self.shape
        s0, s1, s2 = n1 * n2 * n3, n2 * n3, n3
        m0, m1, m2, m3 = n0 - 1.0, n1 - 1.0, n2 - 1.0, n3 - 1.0
        flat = self._flat

        def interp(speed, temp_in, temp_out, hum_in):
            f0 = min(max((speed - lo0) / st0, 0.0), m0)
            f1 = min(max((temp_in - lo1) / st1, 0.0), m1)
            f2 = min(max((temp_out - lo2) / st2, 0.0), m2)
            f3 = min(max((hum_in - lo3) / st3, 0.0), m3)
            i0 = min(int(f0), n0 - 2)
            i1 = min(int(f1), n1 - 2)
            i2 = min(int(f2), n2 - 2)
            i3 = min(int(f3), n3 - 2)
            f0 -= i0
            f1 -= i1
            f2 -= i2
            f3 -= i3
            base = i0 * s0 + i1 * s1 + i2 * s2 + i3
            g3 = 1.0 - f3
            a = b = c = d = e = 0.0
            for off0, w0 in ((0, 1.0 - f0), (s0, f0)):
                for off1, w1 in ((0, 1.0 - f1), (s1, f1)):
                    w01 = w0 * w1
                    for off2, w2 in ((0, 1.0 - f2), (s2, f2)):
                        k = base + off0 + off1 + off2
                        p, q = flat[k], flat[k + 1]
                        wp = w01 * w2 * g3
                        wq = w01 * w2 * f3
                        a += wp * p[0] + wq * q[0]
                        b += wp * p[1] + wq * q[1]
                        c += wp * p[2] + wq * q[2]
                        d += wp * p[3] + wq * q[3]
                        e += wp * p[4] + wq * q[4]
            return a, b, c, d, e

        return interp


def _grid(params: CycleParams, mode: str = "cool"):
    speed_step = (params.speed_max - params.speed_min) / (_SPEED_POINTS - 1)
    axes = AXES if mode == "cool" else HEATING_AXES
    t, o, h = (a for a in list(axes.values())[1:] if a is not None)
    lower = (float(params.speed_min), t[0], o[0], h[0])
    step = (float(speed_step), t[1], o[1], h[1])
    shape = (_SPEED_POINTS, t[2], o[2], h[2])
    return lower, step, shape


def _solve_grid(params: CycleParams, pressure: float, mode: str = "cool") -> np.ndarray:
    """The map's node values, its speeds shared among forked workers on the machine's cores.

    Every node is solved on its own (the iteration is elementwise), so the split changes no
    value; where ``fork`` is missing the speeds are solved here, in one piece.
    """
    # The refrigerant tables first, here: the workers inherit them (each would build its own).
    cycle_properties(params.refrigerant, params.superheat, params.subcooling)
    speeds = _grid(params, mode)[2][0]
    workers = min(workers_available(), speeds)
    chunks = [rows for rows in np.array_split(np.arange(speeds), workers) if rows.size]
    parts = fork_map(lambda rows: _solve_speeds(params, pressure, mode, rows), chunks)
    return np.concatenate(parts, axis=0)


def _solve_speeds(params: CycleParams, pressure: float, mode: str, rows: np.ndarray) -> np.ndarray:
    """Node values at the speeds ``rows`` (indices on the speed axis) of a map."""
    lower, step, shape = _grid(params, mode)
    axes = [lo + st * np.arange(n) for lo, st, n in zip(lower, step, shape, strict=True)]
    axes[0] = axes[0][rows]
    speed, temp_in, temp_out, fourth = np.meshgrid(*axes, indexing="ij")
    if mode == "cool":
        hum_in = np.minimum(fourth, hum_ratio_sat(temp_in, pressure))
        cycle = solve_cycle(params, speed, temp_in, hum_in, temp_out, pressure)
        names = QUANTITIES
    else:
        cycle = solve_heating_cycle(
            params, speed, temp_in, temp_out, fourth, pressure, frosted=mode == "heat-frosted"
        )
        names = HEATING_QUANTITIES
    return np.stack([cycle[name] for name in names], axis=-1)


def _cache_key(params: CycleParams, pressure: float, mode: str = "cool") -> str:
    try:
        coolprop = metadata.version("CoolProp")
    except metadata.PackageNotFoundError:  # pragma: no cover
        coolprop = "unknown"
    payload = {
        "cycle": dataclasses.asdict(params),
        "mode": mode,
        "pressure": round(float(pressure), 3),
        "grid": _grid(params, mode),
        "quantities": QUANTITIES if mode == "cool" else HEATING_QUANTITIES,
        "schema": _SCHEMA,
        "coolprop": coolprop,
        "code": source_digest(*_PHYSICS_SOURCES),
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:20]


_MEMORY: dict[str, PerformanceMap] = {}


def performance_map(
    params: HeatPumpParams | CycleParams | None = None,
    pressure: float = P_STANDARD,
    *,
    mode: str = "cool",
    use_cache: bool = True,
) -> PerformanceMap:
    """
    The performance map of a unit: from memory, from the disk cache, or solved now.

    Parameters
    ----------
    params : HeatPumpParams or CycleParams, optional
        The unit, or its cycle's parameters (default: the default unit). The map is built
        from and cached by :class:`~hvaclab.plant.heat_pump.CycleParams` alone: units that
        differ only in other fields get the same map.
    pressure : float, default 101325
        Barometric pressure at the site. [Pa]
    mode : {"cool", "heat", "heat-frosted"}, default "cool"
        Which cycle: cooling, heating with a clean outdoor coil, or heating with the coil as
        frosted as when a defrost starts.
    use_cache : bool, default True
        Read and write the disk cache. ``False`` always solves (used by tests).

    Returns
    -------
    PerformanceMap
    """
    if params is None:
        params = HeatPumpParams()
    if isinstance(params, HeatPumpParams):
        params = params.cycle
    if not isinstance(params, CycleParams):
        raise ConfigError(
            f"a performance map needs HeatPumpParams or CycleParams, got {type(params).__name__}"
        )
    if mode not in MODES:
        raise ConfigError(f"performance map mode {mode!r} is unknown; expected one of {MODES}")
    key = _cache_key(params, pressure, mode)
    if use_cache and key in _MEMORY:
        return _MEMORY[key]
    path = cache_dir() / f"map-{key}.npy"
    values = None
    if use_cache:
        try:
            values = np.load(path)
        except (OSError, ValueError, EOFError):
            values = None
    lower, step, shape = _grid(params, mode)
    if values is None or values.shape != (*shape, len(QUANTITIES)):
        label = f"performance map: the {mode} cycle at {pressure / 1000:.1f} kPa, once"
        with progress.task(label):
            values = _solve_grid(params, pressure, mode)
        if use_cache:
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                tmp = path.with_name(f"{path.stem}.{os.getpid()}.{threading.get_ident()}.tmp.npy")
                np.save(tmp, values)
                os.replace(tmp, path)
            except OSError:
                pass  # an unwritable cache only costs a rebuild next time
    flat = [
        tuple(row)
        for row in values[..., :N_LOOP_QUANTITIES].reshape(-1, N_LOOP_QUANTITIES).tolist()
    ]
    result = PerformanceMap(
        params=params,
        mode=mode,
        pressure=float(pressure),
        lower=lower,
        step=step,
        shape=shape,
        values=values,
        _flat=flat,
    )
    if use_cache:
        _MEMORY[key] = result
    return result
