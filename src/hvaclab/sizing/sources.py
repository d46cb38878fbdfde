r"""
Independent variable-speed performance data: published units at several speeds, normalised.

The plant's part-load efficiency is where neither ASHPC (which shares its cycle) nor the
EnergyPlus reference (COP 4.0 at every speed) can check it. This module loads the measured
performance of real variable-speed residential heat pumps at minimum, rated and maximum speed,
cooling and heating, from data files bundled with hvaclab (``sizing/source_data/*.toml``, each
with its citation), and evaluates them on one basis: each unit's capacity, power and COP over
those of its own rated point, so units of different sizes compare. It imports only the standard
library, numpy and :mod:`hvaclab.errors`: nothing of the plant.

Sources
-------
``hpxml_neep.toml``
    NREL/OpenStudio-HPXML, the detailed-performance sample files (Midea ductless 3 ton, AHRI
    207683365; York HMH7 ducted 3 ton, AHRI 206921308), data from the NEEP cold-climate heat
    pump list; the commit and path of each file are in the data file.
``resdx_neep.toml``
    bigladder/resdx, ``examples/neep-examples.py`` at commit
    01ce88a11e1a7e5527dc807679e3b907b9a34bb1: four Mitsubishi Electric units (1.2 to 3 ton,
    ductless and ducted) from the same NEEP list.

Both are NEEP (AHRI 210/240) data: net capacity (indoor-fan heat removed) over the whole unit's
power. Cooling is rated at 95 °F (35 °C) outdoors and 80 °F / 67 °F wet bulb indoors, heating at
47 °F (8.3 °C) outdoors and 70 °F indoors.

Normalisation
-------------
For a unit and a mode (cooling or heating), the rated point is its ``rated`` speed at the rating
temperature (or the speed its file names in ``rated_speed`` where the source gives no nominal
point). At every point,

.. math::

    \tilde Q = Q / Q_{rated}, \qquad \tilde P = P / P_{rated}, \qquad
    \widetilde{COP} = COP / COP_{rated} = \tilde Q / \tilde P .

File format
-----------
A TOML file with a ``[source]`` table (``id``, ``name``, ``repository``, ``temperature_unit``
``"F"`` or ``"C"``, ``capacity_unit`` ``"Btu/h"``, ``"W"`` or ``"kW"``, optional
``power_unit``) and ``[[unit]]`` tables (``id``, ``name``, ``path``, ``commit``, optional
``type`` and ``rated_speed``, and arrays ``cooling`` / ``heating`` of points ``{temp_out,
speed, capacity, cop}`` or ``{temp_out, speed, capacity, power}``, ``speed`` one of
``minimum``, ``rated``, ``maximum``).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hvaclab.errors import ConfigError

#: Folder of the bundled source files.
DATA_DIR = Path(__file__).with_name("source_data")
#: The two operating modes a source may give.
MODES = ("cooling", "heating")
#: Speed labels, lowest first.
SPEEDS = ("minimum", "rated", "maximum")
#: Rating temperature per mode: outdoor dry bulb. [°C]
RATING_TEMP = {"cooling": 35.0, "heating": (47.0 - 32.0) / 1.8}
#: One British thermal unit per hour. [W]
BTU_PER_HOUR = 0.29307107
_POWER_UNITS = {"W": 1.0, "kW": 1000.0, "Btu/h": BTU_PER_HOUR}
_TEMP_UNITS = ("F", "C")


@dataclass(frozen=True)
class SourcePoint:
    """One published operating point of a unit."""

    mode: str
    """``"cooling"`` or ``"heating"``."""
    temp_out: float
    """Outdoor dry bulb. [°C]"""
    speed: str
    """``"minimum"``, ``"rated"`` or ``"maximum"``."""
    capacity: float
    """Net capacity (cooling or heating). [W]"""
    power: float
    """Electrical power of the whole unit. [W]"""

    @property
    def cop(self) -> float:
        """The capacity over the power [-]."""
        return self.capacity / self.power


@dataclass(frozen=True)
class SourceUnit:
    """A published unit: its points and where they come from."""

    id: str
    name: str
    points: tuple[SourcePoint, ...]
    citation: dict
    """``repository``, ``path``, ``commit``, ``source`` (the source's id and name), ``file``."""
    rated_speed: str = "rated"
    """The speed standing for the rated point. [-]"""

    def mode_points(self, mode: str) -> list[SourcePoint]:
        """The unit's points in one mode, coldest first, then by speed."""
        return sorted(
            (p for p in self.points if p.mode == mode),
            key=lambda p: (p.temp_out, SPEEDS.index(p.speed)),
        )

    def point(self, mode: str, temp_out: float, speed: str) -> SourcePoint | None:
        """The point at a mode, outdoor temperature [°C] and speed, or None."""
        for p in self.points:
            if p.mode == mode and p.speed == speed and abs(p.temp_out - temp_out) < 1e-6:
                return p
        return None

    def rated(self, mode: str) -> SourcePoint | None:
        """The rated point of a mode (None when the unit has no point there)."""
        return self.point(mode, RATING_TEMP[mode], self.rated_speed)


def _number(value, what: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where}: {what} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(f"{where}: {what} must be finite, got {value!r}")
    return x


def _temp_c(value: float, unit: str) -> float:
    return (value - 32.0) / 1.8 if unit == "F" else value


def _parse_point(raw, mode: str, units: tuple[str, float, float], where: str) -> SourcePoint:
    temp_unit, cap_factor, power_factor = units
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: a point must be a table, got {raw!r}")
    unknown = set(raw) - {"temp_out", "speed", "capacity", "cop", "power"}
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}")
    for key in ("temp_out", "speed", "capacity"):
        if key not in raw:
            raise ConfigError(f"{where}: missing {key!r}")
    speed = raw["speed"]
    if speed not in SPEEDS:
        raise ConfigError(f"{where}: speed {speed!r} is not one of {list(SPEEDS)}")
    capacity = _number(raw["capacity"], "capacity", where) * cap_factor
    if capacity <= 0.0:
        raise ConfigError(f"{where}: capacity must be positive, got {raw['capacity']!r}")
    if ("cop" in raw) == ("power" in raw):
        raise ConfigError(f"{where}: give exactly one of 'cop' and 'power'")
    if "cop" in raw:
        cop = _number(raw["cop"], "cop", where)
        if cop <= 0.0:
            raise ConfigError(f"{where}: cop must be positive, got {raw['cop']!r}")
        power = capacity / cop
    else:
        power = _number(raw["power"], "power", where) * power_factor
        if power <= 0.0:
            raise ConfigError(f"{where}: power must be positive, got {raw['power']!r}")
    temp = _temp_c(_number(raw["temp_out"], "temp_out", where), temp_unit)
    return SourcePoint(mode, temp, speed, capacity, power)


def _parse_units(source: dict, where: str) -> tuple[str, float, float]:
    temp_unit = source.get("temperature_unit", "C")
    if temp_unit not in _TEMP_UNITS:
        raise ConfigError(f"{where}: temperature_unit {temp_unit!r} is not one of {_TEMP_UNITS}")
    factors = []
    for key, default in (("capacity_unit", "W"), ("power_unit", "W")):
        name = source.get(key, default)
        if name not in _POWER_UNITS:
            raise ConfigError(f"{where}: {key} {name!r} is not one of {sorted(_POWER_UNITS)}")
        factors.append(_POWER_UNITS[name])
    return temp_unit, factors[0], factors[1]


def load_source(path) -> list[SourceUnit]:
    """
    The units of one source file.

    Parameters
    ----------
    path : str or Path
        A TOML source file (format in the module's documentation).

    Returns
    -------
    list of SourceUnit
        In the file's order.

    Raises
    ------
    ConfigError
        Naming the file and the problem: unreadable, not TOML, a missing or unknown field, a
        unit without points, a non-positive capacity or power, a duplicated point.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"source file {path}: cannot be read ({exc.strerror or exc})") from exc
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"source file {path}: not valid TOML ({exc})") from exc
    source = data.get("source")
    if not isinstance(source, dict):
        raise ConfigError(f"source file {path}: missing the [source] table")
    for key in ("id", "name", "repository"):
        if not isinstance(source.get(key), str) or not source[key]:
            raise ConfigError(f"source file {path}: [source] needs a text {key!r}")
    units_spec = _parse_units(source, f"source file {path}")
    raw_units = data.get("unit")
    if not isinstance(raw_units, list) or not raw_units:
        raise ConfigError(f"source file {path}: no [[unit]] tables")
    units = []
    for n, raw in enumerate(raw_units, start=1):
        units.append(_parse_unit(raw, source, units_spec, path, n))
    ids = [u.id for u in units]
    if len(set(ids)) != len(ids):
        raise ConfigError(f"source file {path}: unit ids repeat: {ids}")
    return units


def _parse_unit(raw, source, units_spec, path: Path, n: int) -> SourceUnit:
    where = f"source file {path}, unit {n}"
    for key in ("id", "name", "path", "commit"):
        if not isinstance(raw.get(key), str) or not raw[key]:
            raise ConfigError(f"{where}: needs a text {key!r}")
    where = f"source file {path}, unit {raw['id']!r}"
    rated_speed = raw.get("rated_speed", "rated")
    if rated_speed not in SPEEDS:
        raise ConfigError(f"{where}: rated_speed {rated_speed!r} is not one of {list(SPEEDS)}")
    points = []
    for mode in MODES:
        entries = raw.get(mode, [])
        if not isinstance(entries, list):
            raise ConfigError(f"{where}: {mode} must be an array of points")
        for k, entry in enumerate(entries, start=1):
            points.append(_parse_point(entry, mode, units_spec, f"{where}, {mode} point {k}"))
    if not points:
        raise ConfigError(f"{where}: no cooling or heating points")
    keys = [(p.mode, round(p.temp_out, 6), p.speed) for p in points]
    if len(set(keys)) != len(keys):
        raise ConfigError(f"{where}: a mode, temperature and speed appear twice")
    citation = {
        "source": source["id"],
        "source_name": source["name"],
        "repository": source["repository"],
        "path": raw["path"],
        "commit": raw["commit"],
        "file": path.name,
        "basis": source.get("basis", ""),
    }
    return SourceUnit(raw["id"], raw["name"], tuple(points), citation, rated_speed)


def bundled_files() -> list[Path]:
    """The source files bundled with hvaclab, sorted by name."""
    return sorted(DATA_DIR.glob("*.toml"))


def load_sources(paths: Iterable | None = None) -> list[SourceUnit]:
    """
    The units of several source files (default: every bundled one).

    Raises
    ------
    ConfigError
        For a bad file (see :func:`load_source`) or a unit id found in two files.
    """
    units: list[SourceUnit] = []
    for path in bundled_files() if paths is None else paths:
        units.extend(load_source(path))
    ids = [u.id for u in units]
    if len(set(ids)) != len(ids):
        raise ConfigError(f"source units repeat an id across files: {ids}")
    return units


def normalised(unit: SourceUnit, mode: str) -> list[dict]:
    """
    A unit's points in one mode over its rated point.

    Returns
    -------
    list of dict
        Per point: ``unit``, ``mode``, ``temp_out`` [°C], ``speed``, ``capacity`` and ``power``
        [W], ``cop`` [-], and ``capacity_ratio``, ``power_ratio``, ``cop_ratio`` over the rated
        point [-]. Empty when the unit has no rated point in that mode.
    """
    rated = unit.rated(mode)
    if rated is None:
        return []
    rows = []
    for p in unit.mode_points(mode):
        rows.append(
            {
                "unit": unit.id,
                "mode": mode,
                "temp_out": p.temp_out,
                "speed": p.speed,
                "capacity": p.capacity,
                "power": p.power,
                "cop": p.cop,
                "capacity_ratio": p.capacity / rated.capacity,
                "power_ratio": p.power / rated.power,
                "cop_ratio": p.cop / rated.cop,
            }
        )
    return rows


def normalised_table(units: Sequence[SourceUnit], modes: Sequence[str] = MODES) -> list[dict]:
    """Every unit's normalised points (:func:`normalised`), mode by mode."""
    return [row for unit in units for mode in modes for row in normalised(unit, mode)]


def speed_cop_ratio(
    unit: SourceUnit, mode: str, temp_out: float, speed: str, over: str = "rated"
) -> float | None:
    """
    A unit's COP at one speed over its COP at another, at the same outdoor temperature.

    Parameters
    ----------
    unit : SourceUnit
    mode : str
    temp_out : float
        Outdoor dry bulb of both points. [°C]
    speed, over : str
        The two speeds (``over`` defaults to ``"rated"``; the unit's ``rated_speed`` stands for
        it where the unit has no rated point).

    Returns
    -------
    float or None
        :math:`COP_{speed} / COP_{over}` [-]; None when either point is missing.
    """
    if over == "rated":
        over = unit.rated_speed
    a = unit.point(mode, temp_out, speed)
    b = unit.point(mode, temp_out, over)
    return None if a is None or b is None else a.cop / b.cop


def spread(rows: Sequence[dict], mode: str, temp_out: float, speed: str, key: str) -> tuple:
    """
    The range of one normalised quantity across units at a mode, temperature and speed.

    Returns
    -------
    tuple
        ``(minimum, maximum, count)``; ``(nan, nan, 0)`` when no unit has the point.
    """
    values = [
        r[key]
        for r in rows
        if r["mode"] == mode and r["speed"] == speed and abs(r["temp_out"] - temp_out) < 1e-6
    ]
    if not values:
        return float("nan"), float("nan"), 0
    return min(values), max(values), len(values)


def heating_unit(unit: SourceUnit) -> Callable[[float], tuple[float, Callable, float]]:
    r"""
    A unit's heating as the SCOP calculation takes it (:func:`hvaclab.sizing.scop.scop`).

    Between the published temperatures the minimum- and maximum-speed capacity and COP are
    interpolated linearly in the outdoor temperature, and beyond them extrapolated along the end
    segments. At one temperature the COP at a capacity between the two speeds is interpolated
    linearly in the capacity through the points the unit has there (minimum, rated, maximum),
    the usual reading of such a table (resdx and OpenStudio-HPXML interpolate it likewise).

    Returns
    -------
    callable
        ``unit(temp_out [°C]) -> (capacity_max [W], cop_at(capacity [W]) -> COP [-],
        capacity_min [W])``.

    Raises
    ------
    ConfigError
        If the unit has heating points at fewer than two temperatures, or a temperature lacks
        its minimum or maximum speed.
    """
    pts = unit.mode_points("heating")
    temps = sorted({round(p.temp_out, 9) for p in pts})
    if len(temps) < 2:
        raise ConfigError(f"source unit {unit.id!r}: heating needs at least two temperatures")
    table = []  # per temperature: (capacities, cops) by speed
    for t in temps:
        at = {p.speed: p for p in pts if abs(p.temp_out - t) < 1e-6}
        if "minimum" not in at or "maximum" not in at:
            raise ConfigError(
                f"source unit {unit.id!r}: heating at {t:.1f} °C needs minimum and maximum speed"
            )
        table.append(at)
    t_arr = np.asarray(temps)

    def along(speed: str, field: str, temp: float) -> float:
        values = np.array([getattr(at[speed], field) for at in table])
        return float(_linear_extrapolating(temp, t_arr, values))

    def model(temp_out: float):
        q_min = along("minimum", "capacity", temp_out)
        q_max = along("maximum", "capacity", temp_out)
        c_min, c_max = along("minimum", "cop", temp_out), along("maximum", "cop", temp_out)
        caps, cops = [q_min], [c_min]
        if all("rated" in at for at in table):
            q_r, c_r = along("rated", "capacity", temp_out), along("rated", "cop", temp_out)
            if q_min < q_r < q_max:
                caps.append(q_r)
                cops.append(c_r)
        caps.append(q_max)
        cops.append(c_max)

        def cop_at(capacity: float) -> float:
            return float(np.interp(capacity, caps, cops))

        return max(q_max, 0.0), cop_at, max(q_min, 0.0)

    return model


def _linear_extrapolating(x: float, xs: np.ndarray, ys: np.ndarray) -> float:
    """``np.interp`` inside ``xs``, the end segments' lines beyond."""
    if x < xs[0]:
        return float(ys[0] + (ys[1] - ys[0]) * (x - xs[0]) / (xs[1] - xs[0]))
    if x > xs[-1]:
        return float(ys[-1] + (ys[-1] - ys[-2]) * (x - xs[-1]) / (xs[-1] - xs[-2]))
    return float(np.interp(x, xs, ys))
