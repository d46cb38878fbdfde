"""
The one way a registered controller is built for the plant it will run on.

``build(controller_id, plant, settings)`` runs the design the controller's spec names (once per
plant: designs are cached by the plant's fingerprint), and builds the controller from it with
the run's comfort band and the unit's smallest running command. The benchmark, sweeps,
``hvaclab simulate``, the BOPTEST service, the Gymnasium environment and the hardware runtime
all build their controllers here.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Mapping
from typing import Any, Protocol

from hvaclab import progress
from hvaclab.comfort import ComfortBand
from hvaclab.control.base import Controller
from hvaclab.control.registry import check_settings, make, spec
from hvaclab.design.records import Design, design
from hvaclab.errors import ConfigError
from hvaclab.home.objective import Objective
from hvaclab.plant.fingerprint import plant_fingerprint
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.plant import Plant
from hvaclab.units import SECONDS_PER_HOUR

__all__ = ["DESIGN_CACHE_SIZE", "build", "cached_design", "clear_design_cache"]

#: Designs kept per process (least recently used dropped first): a sweep's worker meets a
#: few plants at a time, a benchmark one.
DESIGN_CACHE_SIZE = 16


class HasUnit(Protocol):
    """What a model-free controller reads of its plant: the unit.

    For example a BOPTEST test case's data, which serves many plants.
    """

    heat_pump: HeatPumpParams


_CACHE: OrderedDict[tuple[str, str], Design] = OrderedDict()
_LOCK = threading.Lock()


def cached_design(name: str, plant: Plant) -> Design:
    """
    The design ``name`` on ``plant``, from this process's cache or run now and kept.

    It comes from the cache when a plant with the same fingerprint (house, unit, weather data and
    period, step) was designed on before.

    Parameters
    ----------
    name : str
        A design of :data:`hvaclab.design.DESIGNS`.
    plant : Plant
        The plant the controller will run on.

    Returns
    -------
    Design
    """
    key = (name, plant_fingerprint(plant)["hash"])
    with _LOCK:
        found = _CACHE.get(key)
        if found is not None:
            _CACHE.move_to_end(key)
            return found
    hours = plant.weather.duration / SECONDS_PER_HOUR
    with progress.task(f"designing {name} on the plant ({hours:g} h of weather)"):
        made = design(name, plant)  # outside the lock: a design takes seconds
    remember(made)
    return made


def remember(made: Design) -> None:
    """Keep a design made elsewhere (a forked worker's) in this process's cache."""
    key = (made.name, str(made.plant.get("hash")))
    with _LOCK:
        _CACHE[key] = made
        _CACHE.move_to_end(key)
        while len(_CACHE) > DESIGN_CACHE_SIZE:
            _CACHE.popitem(last=False)


def clear_design_cache() -> None:
    """Forget every cached design (benchmarks time a cold start with it)."""
    with _LOCK:
        _CACHE.clear()


def build(
    controller_id: str,
    plant: Plant | HasUnit,
    settings: Mapping[str, Any] | None = None,
    *,
    band: ComfortBand | None = None,
    design: Design | None = None,
    objective: Objective | None = None,
) -> tuple[Controller, Design | None]:
    """
    A registered controller built for ``plant``, and the design it was built from.

    Parameters
    ----------
    controller_id : str
        A registered id (:func:`hvaclab.control.registered`).
    plant : Plant
        The plant the controller will run on: its design is made on it (or found in the
        cache), and its unit's smallest running command is the controller's. A model-free
        controller reads only the unit: anything with a ``heat_pump`` serves.
    settings : mapping, optional
        The controller's own settings (``spec.settings``).
    band : ComfortBand, optional
        The run's comfort band, for controllers that use one.
    design : Design, optional
        A design made elsewhere (a model file, :func:`hvaclab.design.model_file_design`) to
        build from instead of designing on ``plant``.
    objective : Objective, optional
        What the home minimises, for the controllers that plan on the home's signals.

    Returns
    -------
    controller : Controller
    design : Design or None
        None for a model-free controller.

    Raises
    ------
    ConfigError
        For an unknown id or setting, or a design of another kind than the spec names.
    """
    s = spec(controller_id)
    own = dict(settings or {})
    check_settings(controller_id, own)  # before any design runs
    used: Design | None = None
    if s.design is not None:
        if design is not None and design.name != s.design:
            raise ConfigError(
                f"controller {controller_id!r} is built from hvaclab.design.{s.design}; "
                f"got a {design.name} design"
            )
        if design is not None:
            used = design
        elif isinstance(plant, Plant):
            used = cached_design(s.design, plant)
        else:
            raise ConfigError(
                f"controller {controller_id!r} is designed on the plant it will run on; "
                f"got a {type(plant).__name__}, not a Plant"
            )
    elif design is not None:
        raise ConfigError(f"controller {controller_id!r} is model-free; it takes no design")
    controller = make(
        controller_id,
        design=None if used is None else used.result,
        band=band,
        command_min=plant.heat_pump.command_min,
        objective=objective,
        **own,
    )
    return controller, used
