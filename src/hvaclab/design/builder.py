"""
The one way a registered controller is built for the plant it will run on.

``build(controller_id, plant, settings)`` runs the design the controller's spec names (once per
plant: designs are cached by the plant's fingerprint), and builds the controller from it with
the run's comfort band and the unit's smallest running command. The benchmark, sweeps,
``hvaclab simulate``, the BOPTEST service, the Gymnasium environment and the hardware runtime
all build their controllers here.
"""

from __future__ import annotations

import dataclasses
import threading
from collections import OrderedDict
from collections.abc import Mapping
from typing import Any, Protocol

from hvaclab import progress
from hvaclab.comfort import ComfortBand, SeasonalComfort
from hvaclab.control.base import Controller
from hvaclab.control.changeover import (
    Changeover,
    ChangeoverSettings,
    ScheduleChangeover,
    check_modes,
)
from hvaclab.control.registry import check_settings, make, spec
from hvaclab.control.yearround import YearRound
from hvaclab.design import store
from hvaclab.design.records import DESIGNS, JOINT_DESIGNS, Design, design, design_key
from hvaclab.errors import ConfigError
from hvaclab.home.objective import Objective
from hvaclab.plant.fingerprint import plant_fingerprint
from hvaclab.plant.heat_pump import HeatPumpParams
from hvaclab.plant.plant import Plant
from hvaclab.units import SECONDS_PER_HOUR

__all__ = ["DESIGN_CACHE_SIZE", "build", "cached_design", "clear_design_cache", "design_jobs"]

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


def cached_design(name: str, plant: Plant, *, modes: tuple[str, ...] | None = None) -> Design:
    """
    The design ``name`` on ``plant``, from this process's cache or run now and kept.

    It comes from the cache when a plant with the same fingerprint (house, unit, weather data,
    site and period, step) was designed on before, for the same modes: in this process, or by an
    earlier command while a design store is in use (:func:`hvaclab.design.store.using`; the
    design's :attr:`~hvaclab.design.records.Design.stored` then names its file).

    Parameters
    ----------
    name : str
        A design of :data:`hvaclab.design.DESIGNS`.
    plant : Plant
        The plant the controller will run on.
    modes : tuple of str, optional
        The modes it is designed for (:func:`hvaclab.design.records.design`); None: on the
        plant as it is (a run that only cools).

    Returns
    -------
    Design
    """
    key = (design_key(name, modes), plant_fingerprint(plant)["hash"])
    with _LOCK:
        found = _CACHE.get(key)
        if found is not None:
            _CACHE.move_to_end(key)
            return found
    # An earlier command's (design.store), for hvaclab's own designs only: the store's code
    # digest covers hvaclab's sources, not a plugin's.
    own = _own_design(name, modes)
    kept = store.fetch("design", key[0], key[1]) if own else None
    if kept is not None:
        made = dataclasses.replace(kept[0], stored=str(kept[1]))
        remember(made)
        return made
    hours = plant.weather.duration / SECONDS_PER_HOUR
    with progress.task(f"designing {name} on the plant ({hours:g} h of weather)"):
        made = design(name, plant, modes=modes)  # outside the lock: a design takes seconds
    if own:
        store.keep("design", key[0], key[1], made)
    remember(made)
    return made


def _own_design(name: str, modes: tuple[str, ...] | None) -> bool:
    """Whether the design ``name`` (for ``modes``) runs hvaclab's code alone, not a plugin's."""
    functions = [DESIGNS.get(name)]
    if modes is not None and len(modes) > 1:
        functions.append(JOINT_DESIGNS.get(name))
    return all(
        f is not None and getattr(f, "__module__", "").startswith("hvaclab.") for f in functions
    )


def remember(made: Design) -> None:
    """Keep a design made elsewhere (a forked worker's) in this process's cache."""
    key = (made.key, str(made.plant.get("hash")))
    with _LOCK:
        _CACHE[key] = made
        _CACHE.move_to_end(key)
        while len(_CACHE) > DESIGN_CACHE_SIZE:
            _CACHE.popitem(last=False)


def clear_design_cache() -> None:
    """Forget every cached design (benchmarks time a cold start with it)."""
    with _LOCK:
        _CACHE.clear()


def is_year_round(modes: tuple[str, ...] | None) -> bool:
    """Whether a run of these modes heats (None and ``("cool",)``: it cools only)."""
    return modes is not None and tuple(modes) != ("cool",)


def design_jobs(controller_id: str, modes: tuple[str, ...] | None = None):
    """
    The designs :func:`build` needs for a controller in a run of ``modes``.

    Returns
    -------
    list of (str, tuple of str or None)
        Design names and the modes of each (:func:`cached_design`); empty for a model-free
        controller.
    """
    name = spec(controller_id).design
    if name is None:
        return []
    if not is_year_round(modes):
        return [(name, None)]
    modes = check_modes(modes)
    if len(modes) == 2 and name in JOINT_DESIGNS:
        return [(name, modes)]
    return [(name, (m,)) for m in modes]


def build(
    controller_id: str,
    plant: Plant | HasUnit,
    settings: Mapping[str, Any] | None = None,
    *,
    band: ComfortBand | None = None,
    design: Design | None = None,
    objective: Objective | None = None,
    modes: tuple[str, ...] | None = None,
    heating_band: ComfortBand | None = None,
    changeover: ChangeoverSettings | None = None,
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
        build from instead of designing on ``plant`` (a run that only cools).
    objective : Objective, optional
        What the home minimises, for the controllers that plan on the home's signals.
    modes : tuple of str, optional
        The modes the unit runs in (default: cooling only, as before). A run that heats builds
        one controller per mode, each for its band and on its mode's design, with a
        changeover between them (:class:`~hvaclab.control.yearround.YearRound`), or, for a
        controller whose design has a joint one over both modes (the economic MPC), one
        controller that chooses the mode itself.
    heating_band : ComfortBand, optional
        The heating-season band (``band`` is then the cooling season's); required with
        heating.
    changeover : ChangeoverSettings, optional
        Deadband and minimum time of the changeover (default :class:`ChangeoverSettings`).

    Returns
    -------
    controller : Controller
    design : Design or None
        None for a model-free controller. For one controller per mode, one design holding
        each mode's result (a dict by mode).

    Raises
    ------
    ConfigError
        For an unknown id or setting, a design of another kind than the spec names, or a
        controller that cannot heat in a run that does.
    """
    s = spec(controller_id)
    own = dict(settings or {})
    check_settings(controller_id, own)  # before any design runs
    if is_year_round(modes):
        return _build_year_round(controller_id, plant, own, band=band, design=design,
                                 modes=check_modes(modes), heating_band=heating_band,
                                 changeover=changeover, objective=objective)  # fmt: skip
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


def _designed(name: str, plant: Plant | HasUnit, modes: tuple[str, ...], cid: str) -> Design:
    if not isinstance(plant, Plant):
        raise ConfigError(
            f"controller {cid!r} is designed on the plant it will run on; "
            f"got a {type(plant).__name__}, not a Plant"
        )
    return cached_design(name, plant, modes=modes)


def _build_year_round(
    controller_id: str,
    plant: Plant | HasUnit,
    own: dict[str, Any],
    *,
    band: ComfortBand | None,
    design: Design | None,
    modes: tuple[str, ...],
    heating_band: ComfortBand | None,
    changeover: ChangeoverSettings | None,
    objective: Objective | None = None,
) -> tuple[Controller, Design | None]:
    """:func:`build` for a run that heats (see there)."""
    s = spec(controller_id)
    if design is not None:
        raise ConfigError(
            f"controller {controller_id!r}: a model file serves a run that only cools; a run "
            "that heats designs each mode's models on its plant"
        )
    if heating_band is None:
        raise ConfigError(f"controller {controller_id!r} heats: it needs a heating band")
    cooling = band if band is not None else ComfortBand()
    bands = {"heat": heating_band, "cool": cooling}
    # Both modes: the two bands must go together (a ConfigError otherwise).
    seasons = SeasonalComfort(heating_band, cooling) if len(modes) == 2 else None
    command_min = plant.heat_pump.command_min
    jobs = design_jobs(controller_id, modes)
    if seasons is not None and jobs and jobs[0][1] == modes:  # one design; it picks the mode
        joint = _designed(jobs[0][0], plant, modes, controller_id)
        built = make(controller_id, design=joint.result, band=seasons.year,
                     command_min=command_min, objective=objective, **own)  # fmt: skip
        return built, joint
    if "mode" not in s.uses and s.design is None:
        raise ConfigError(
            f"controller {controller_id!r} cannot heat: its build function takes no mode "
            "(a run that heats needs controllers that do, or --modes cool)"
        )
    results: dict[str, Any] = {}
    parts: list[Design] = []
    controllers: dict[str, Controller] = {}
    for mode in modes:
        result = None
        if s.design is not None:
            made = _designed(s.design, plant, (mode,), controller_id)
            parts.append(made)
            result = results[mode] = made.result
        controllers[mode] = make(controller_id, design=result, band=bands[mode],
                                 command_min=command_min, mode=mode, objective=objective,
                                 **own)  # fmt: skip
    if len(modes) == 2:
        rule: Changeover | ScheduleChangeover = Changeover(
            heating_band, cooling, changeover or ChangeoverSettings()
        )
    else:
        rule = ScheduleChangeover([(0.0, modes[0])])
    used = None
    if parts:
        used = Design(parts[0].name, results, parts[0].plant,
                      sum(p.wall_time_s for p in parts), modes=modes)  # fmt: skip
    # A model-based controller's estimator follows the house while its mode waits.
    return YearRound(controllers, rule, track_inactive=s.design is not None), used
