"""
The plant's compiled time loop compiled ahead, on a stand-in map, before the real map exists.

A first run (numba's cache empty) compiles the plant's kernel, about 3 s, when it first runs a
plant: right after the performance map is solved, on the command's critical path. Its machine
code depends only on the types of the kernel's inputs, not on the map's numbers, so a command
compiles it while it waits for the refrigerant tables (:func:`hvaclab.plant.refrigerant.prefetch`
builds them on another core): on a plant of the bundled weather whose map is a constant stand-in,
never stored. numba's cache then holds the kernel for every plant after it.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

from hvaclab.plant import kernel
from hvaclab.plant import performance_map as pm
from hvaclab.plant import plant as plant_module
from hvaclab.plant.heat_pump import CycleParams, HeatPumpParams
from hvaclab.plant.house import HouseParams
from hvaclab.psychro import P_STANDARD

#: The stand-in map's value of each of :data:`~hvaclab.plant.performance_map.QUANTITIES`: a
#: unit at part load (no zero that a division in the loop could meet).
_STAND_IN = (3000.0, 500.0, 2e-4, 800.0, 1.0, 10.0, 45.0, 0.03)


def kernel_cached() -> bool:
    """
    Whether numba's cache holds the plant's kernel (False: a first run, or numba missing).

    True where it cannot tell (another numba): nothing is then compiled ahead.
    """
    if not kernel.AVAILABLE:
        return False
    try:  # numba's index of the kernel's compiled versions: absent on a first run
        index = kernel.run_steps._cache._cache_file._index_path  # type: ignore[attr-defined]
    except AttributeError:  # pragma: no cover - another numba
        return True
    return Path(index).exists()


def _stand_in_map(
    params: HeatPumpParams | CycleParams | None = None,
    pressure: float = P_STANDARD,
    *,
    mode: str = "cool",
    use_cache: bool = True,
) -> pm.PerformanceMap:
    """A map of the grid of ``params`` with the same value at every node (never cached)."""
    params = params.cycle if isinstance(params, HeatPumpParams) else params
    assert isinstance(params, CycleParams)  # the plant passes its unit's cycle
    lower, step, shape = pm._grid(params, mode)
    values = np.broadcast_to(np.array(_STAND_IN), (*shape, len(_STAND_IN))).copy()
    flat = [_STAND_IN[: pm.N_LOOP_QUANTITIES]] * int(np.prod(shape))
    return pm.PerformanceMap(params=params, mode=mode, pressure=float(pressure), lower=lower,
                             step=step, shape=shape, values=values, _flat=flat)  # fmt: skip


def compile_kernel(
    heat_pump: HeatPumpParams | None = None, house: HouseParams | None = None, dt: float = 10.0
) -> bool:
    """
    Compile the plant's kernel now, if numba's cache lacks it, without solving a map.

    Parameters
    ----------
    heat_pump : HeatPumpParams, optional
        The unit the command will simulate (default: the default unit).
    house : HouseParams, optional
        Its house (default: the default house).
    dt : float, default 10
        Its time step. [s]

    Returns
    -------
    bool
        Whether it compiled (False with the kernel cached or numba missing).
    """
    if not kernel.AVAILABLE or kernel_cached():
        return False
    original = plant_module.performance_map
    plant_module.performance_map = _stand_in_map  # this process only, for this plant
    try:
        stand_in = plant_module.Plant(house, heat_pump, dt=dt)
    finally:
        plant_module.performance_map = original
    with contextlib.suppress(Exception):  # compiled before it ran; its numbers are dropped
        stand_in.run(0.5)
    return True
