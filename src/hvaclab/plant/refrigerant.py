r"""
Refrigerant properties along the vapour-compression cycle, from CoolProp.

CoolProp's high-level ``PropsSI`` costs 55-160 us a call, far too slow for a time loop. We call
CoolProp only here, through its low-level ``AbstractState`` with the full Helmholtz equation of
state (``HEOS``), to fill one-dimensional tables along the saturation lines (0.5 K apart) and
one two-dimensional table of the isentropic discharge enthalpy: about 17 000 states, 1-2 s,
once per fluid, superheat and subcooling, then stored on disk (:func:`cache_dir`). Everything
downstream (the cycle solver, the performance map) evaluates cubic splines of those tables on
numpy arrays, so after the first run CoolProp is not even imported.

Why not CoolProp's tabular backends (``BICUBIC&HEOS``, 0.5 us a call)? Their tables are fast
and accurate away from saturation, but states within a few kelvin of it come out wrong (a
suction density 25 times too high at 1 K superheat, a liquid enthalpy 66 % off at 0.5 K
subcooling: found by hvaclab's tests against ``PropsSI``). A cycle lives next to saturation,
and the tables here are built once, so the exact equation of state costs nothing that matters.

References
----------
.. [1] I. H. Bell, J. Wronski, S. Quoilin, V. Lemort, "Pure and Pseudo-pure Fluid
   Thermophysical Property Evaluation and the Open-Source Thermophysical Property Library
   CoolProp", Ind. Eng. Chem. Res. 53 (2014) 2498-2508.
"""

from __future__ import annotations

import functools
import hashlib
import multiprocessing
import os
import signal
import threading
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline, RectBivariateSpline

from hvaclab import progress
from hvaclab.errors import ConfigError
from hvaclab.parallel import workers_available
from hvaclab.psychro import ZERO_CELSIUS

#: Refrigerants hvaclab knows, with CoolProp's name for each. R410A is CoolProp's pseudo-pure
#: fluid (a fitted equation of state for the blend), which has no glide: bubble and dew
#: temperatures coincide, as they nearly do for the real near-azeotrope (glide < 0.2 K).
REFRIGERANTS = {"R410A": "R410A", "R32": "R32"}

#: Saturation temperatures covered by the evaporator tables. [°C]
TEMP_EVAP_RANGE = (-30.0, 30.0)
#: Saturation temperatures covered by the condenser tables. [°C]
TEMP_COND_RANGE = (0.0, 68.0)
#: Table spacing. [K]
TABLE_STEP = 0.5
_TABLE_SCHEMA = 2


@dataclass(frozen=True)
class CycleProperties:
    """
    Splines of the refrigerant properties a single-stage cycle needs.

    Built by :func:`cycle_properties` for one fluid, superheat and subcooling. Every method
    takes saturation temperatures in °C (floats or arrays) and returns SI values.
    """

    fluid: str
    """CoolProp fluid name, e.g. ``"R410A"``."""
    superheat: float
    """Superheat at the compressor suction above the dew temperature. [K]"""
    subcooling: float
    """Subcooling at the condenser outlet below the bubble temperature. [K]"""
    temp_critical: float
    """Critical temperature of the fluid. [°C]"""
    temp_cond_max: float
    """Highest condensing temperature in the tables (3 K below critical at most). [°C]"""
    _p_sat: CubicSpline
    _t_sat: CubicSpline
    _h_suction: CubicSpline
    _rho_suction: CubicSpline
    _h_liquid: CubicSpline
    _h_discharge_is: RectBivariateSpline

    def pressure_sat(self, temp_sat):
        """Saturation pressure at a saturation temperature [°C]; returns [Pa]."""
        return np.exp(self._p_sat(temp_sat))

    def temp_sat(self, pressure):
        """Saturation (dew) temperature [°C] at a pressure [Pa]."""
        return self._t_sat(np.log(pressure))

    def enthalpy_suction(self, temp_evap):
        """Enthalpy of the superheated suction gas [J/kg] at evaporating temperature [°C]."""
        return self._h_suction(temp_evap)

    def density_suction(self, temp_evap):
        """Density of the superheated suction gas [kg/m3] at evaporating temperature [°C]."""
        return self._rho_suction(temp_evap)

    def enthalpy_liquid(self, temp_cond):
        """Specific enthalpy of the subcooled liquid [J/kg] at condensing temperature [°C]."""
        return self._h_liquid(temp_cond)

    def enthalpy_discharge_isentropic(self, temp_evap, temp_cond):
        """
        Specific enthalpy after isentropic compression from suction to condensing pressure.

        Parameters
        ----------
        temp_evap : float or array
            Evaporating (dew) temperature. [°C]
        temp_cond : float or array
            Condensing (dew) temperature. [°C]

        Returns
        -------
        float or array
            Enthalpy at condensing pressure and suction entropy. [J/kg]
        """
        return self._h_discharge_is(temp_evap, temp_cond, grid=False)


def cache_dir() -> Path:
    """
    Folder where hvaclab keeps tables it computed once.

    ``$HVACLAB_CACHE_DIR`` if set, else ``~/.cache/hvaclab``. Deleting it is always safe: the
    tables are rebuilt on demand.
    """
    env = os.environ.get("HVACLAB_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "hvaclab"


def source_digest(*modules: str) -> str:
    """
    A short hash of the source of some hvaclab modules, for cache keys.

    A change to the physics code then invalidates what was computed with the old code.

    Parameters
    ----------
    *modules : str
        Module file names relative to the package, e.g. ``"plant/heat_pump.py"``.
    """
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for name in modules:
        try:
            digest.update((root / name).read_bytes())
        except OSError:  # pragma: no cover - an installed package always has its sources
            digest.update(name.encode())
    return digest.hexdigest()[:16]


def _coolprop_version() -> str:
    try:
        return metadata.version("CoolProp")
    except metadata.PackageNotFoundError:  # pragma: no cover - CoolProp is a dependency
        return "unknown"


def _tabulate(fluid: str, superheat: float, subcooling: float) -> dict[str, np.ndarray]:
    """Evaluate the states on the table grids with CoolProp's full equation of state."""
    from CoolProp import CoolProp as CP  # noqa: N817 - CoolProp's own idiom

    state = CP.AbstractState("HEOS", fluid)
    temp_critical = state.T_critical() - ZERO_CELSIUS

    def grid(lo, hi):
        return np.linspace(lo, hi, round((hi - lo) / TABLE_STEP) + 1)

    temps_e = grid(*TEMP_EVAP_RANGE)
    temps_c = grid(TEMP_COND_RANGE[0], min(TEMP_COND_RANGE[1], temp_critical - 3.0))
    temps_all = np.union1d(temps_e, temps_c)

    def saturation(temp, quality):
        state.update(CP.QT_INPUTS, quality, temp + ZERO_CELSIUS)
        return state.p()

    p_dew = np.array([saturation(t, 1.0) for t in temps_all])

    suction = np.empty((temps_e.size, 3))
    for i, t in enumerate(temps_e):
        if superheat > 0.0:
            state.update(CP.PT_INPUTS, saturation(t, 1.0), t + superheat + ZERO_CELSIUS)
        else:  # saturated vapour: (p, T) does not fix a state on the saturation line
            state.update(CP.QT_INPUTS, 1.0, t + ZERO_CELSIUS)
        suction[i] = state.hmass(), state.rhomass(), state.smass()

    h_liq = np.empty_like(temps_c)
    for i, t in enumerate(temps_c):
        p_bubble = saturation(t, 0.0)
        if subcooling > 0.0:
            state.update(CP.PT_INPUTS, p_bubble, t - subcooling + ZERO_CELSIUS)
        h_liq[i] = state.hmass()

    # The compressor discharges at the condenser's dew pressure (no glide for R410A, R32).
    p_cond = np.array([saturation(t, 1.0) for t in temps_c])
    h_dis = np.empty((temps_e.size, temps_c.size))
    for j, p in enumerate(p_cond):
        for i, s in enumerate(suction[:, 2]):
            state.update(CP.PSmass_INPUTS, p, s)
            h_dis[i, j] = state.hmass()

    return {
        "temp_critical": np.array(temp_critical),
        "temps_e": temps_e,
        "temps_c": temps_c,
        "temps_all": temps_all,
        "p_dew": p_dew,
        "suction": suction,
        "h_liq": h_liq,
        "h_dis": h_dis,
    }


def _table_path(fluid: str, superheat: float, subcooling: float) -> Path:
    key = f"{fluid}|{superheat:.6g}|{subcooling:.6g}|{TABLE_STEP}|{TEMP_EVAP_RANGE}|"
    key += f"{TEMP_COND_RANGE}|{_coolprop_version()}|{_TABLE_SCHEMA}|"
    key += source_digest("plant/refrigerant.py")
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    return cache_dir() / f"refrigerant-{fluid}-{digest}.npz"


#: Table builds started by :func:`prefetch`, by cache file: the forked process building it and
#: the id of the process that started it (the only one that may wait for it).
_PREFETCH: dict[Path, tuple[multiprocessing.process.BaseProcess, int]] = {}


def prefetch(refrigerant: str = "R410A", superheat: float = 5.0, subcooling: float = 5.0) -> bool:
    """
    Start building a refrigerant's tables in a forked process, if they are not on disk yet.

    CoolProp's start (it reads every fluid, about 4 s, holding the interpreter's lock) and the
    tabulation then run on another core while this process imports and reads its inputs;
    :func:`cycle_properties` waits for that process instead of building the tables again. A
    command calls it first thing, for the unit it will most likely simulate; where ``fork`` is
    missing, with one core, or with the tables already cached, it does nothing.

    Parameters
    ----------
    refrigerant : {"R410A", "R32"}
    superheat, subcooling : float
        As for :func:`cycle_properties`. [K]

    Returns
    -------
    bool
        Whether a build was started.
    """
    if refrigerant not in REFRIGERANTS or "fork" not in multiprocessing.get_all_start_methods():
        return False
    if workers_available() < 2:
        return False
    fluid = REFRIGERANTS[refrigerant]
    path = _table_path(fluid, float(superheat), float(subcooling))
    if path.exists() or path in _PREFETCH:
        return False
    process = multiprocessing.get_context("fork").Process(
        target=_build_ahead, args=(fluid, float(superheat), float(subcooling)), daemon=True
    )
    process.start()
    _PREFETCH[path] = (process, os.getpid())
    return True


def _build_ahead(fluid: str, superheat: float, subcooling: float) -> None:
    """:func:`prefetch`'s process: the tables built and stored, Ctrl-C left to the command."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the command exits; it ends this process
    _load_or_tabulate(fluid, superheat, subcooling)


def _load_or_tabulate(fluid: str, superheat: float, subcooling: float) -> dict[str, np.ndarray]:
    path = _table_path(fluid, superheat, subcooling)
    started = _PREFETCH.pop(path, None)
    if started is not None and started[1] == os.getpid():  # not in a forked worker: its own
        with progress.task(f"refrigerant tables: {fluid} from CoolProp, once"):
            started[0].join()  # the prefetch builds this file: wait for it, then read it
    try:
        with np.load(path) as stored:
            return {name: stored[name] for name in stored.files}
    except (OSError, ValueError, KeyError, EOFError):
        pass  # absent or unreadable: rebuild it
    with progress.task(f"refrigerant tables: {fluid} from CoolProp, once"):
        tables = _tabulate(fluid, superheat, subcooling)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.{threading.get_ident()}.tmp.npz")
        np.savez(tmp, **tables)  # type: ignore[arg-type]  # numpy's stub types allow_pickle
        os.replace(tmp, path)  # atomic: a concurrent reader never sees half a file
    except OSError:
        pass  # a read-only home only costs the rebuild next time
    return tables


@functools.lru_cache(maxsize=8)
def cycle_properties(
    refrigerant: str = "R410A", superheat: float = 5.0, subcooling: float = 5.0
) -> CycleProperties:
    """
    Tabulate a refrigerant's cycle properties once and return them as splines.

    Parameters
    ----------
    refrigerant : {"R410A", "R32"}
        Refrigerant name.
    superheat : float
        Suction superheat above the dew temperature. [K]
    subcooling : float
        Liquid subcooling below the bubble temperature at the condenser outlet. [K]

    Returns
    -------
    CycleProperties
        Splines over :data:`TEMP_EVAP_RANGE` and :data:`TEMP_COND_RANGE`, spaced
        :data:`TABLE_STEP`; cached per argument set in the process and on disk
        (:func:`cache_dir`), so CoolProp is imported only the first time.

    Notes
    -----
    The suction state is (p_sat,dew(T_e), T_e + superheat); the liquid state is
    (p_sat,bubble(T_c), T_c - subcooling); the isentropic discharge state is
    (p_sat,dew(T_c), s_suction(T_e)). Cubic splines through states 0.5 K apart reproduce
    CoolProp between the nodes to better than 1e-5 relative (checked in the tests).
    """
    if refrigerant not in REFRIGERANTS:
        raise ConfigError(
            f"unknown refrigerant {refrigerant!r}; expected one of {sorted(REFRIGERANTS)}"
        )
    if not 0.0 <= superheat <= 20.0:
        raise ConfigError(f"superheat {superheat} K is outside 0..20 K")
    if not 0.0 <= subcooling <= 20.0:
        raise ConfigError(f"subcooling {subcooling} K is outside 0..20 K")
    fluid = REFRIGERANTS[refrigerant]
    t = _load_or_tabulate(fluid, float(superheat), float(subcooling))
    return CycleProperties(
        fluid=fluid,
        superheat=float(superheat),
        subcooling=float(subcooling),
        temp_critical=float(t["temp_critical"]),
        temp_cond_max=float(t["temps_c"][-1]),
        _p_sat=CubicSpline(t["temps_all"], np.log(t["p_dew"])),
        _t_sat=CubicSpline(np.log(t["p_dew"]), t["temps_all"]),
        _h_suction=CubicSpline(t["temps_e"], t["suction"][:, 0]),
        _rho_suction=CubicSpline(t["temps_e"], t["suction"][:, 1]),
        _h_liquid=CubicSpline(t["temps_c"], t["h_liq"]),
        _h_discharge_is=RectBivariateSpline(t["temps_e"], t["temps_c"], t["h_dis"], kx=3, ky=3),
    )
