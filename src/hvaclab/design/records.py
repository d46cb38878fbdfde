"""
Design records: the designs a controller spec can name, and :class:`Design`.

A :class:`Design` is a design's result with the plant it was designed on. A run that heats
designs per mode on the plant's season windows (:func:`~hvaclab.design.seasons.season_plant`),
or, for a controller that chooses the mode itself, once over both (:data:`JOINT_DESIGNS`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hvaclab.control.economic import EconomicModels
from hvaclab.control.registry import spec
from hvaclab.design.models import economic_models, mpc_model
from hvaclab.design.seasons import season_plant
from hvaclab.errors import ConfigError
from hvaclab.plant.fingerprint import plant_fingerprint
from hvaclab.plant.plant import Plant

#: The designs a controller spec can name, by name.
DESIGNS: dict[str, Callable[..., Any]] = {
    "mpc_model": mpc_model,
    "economic_models": economic_models,
}


#: Designs over both modes at once, by the name of the per-mode design they stand for: the
#: controllers built from them choose the mode themselves. Filled by the modules that define
#: them (:mod:`hvaclab.design.year_models`).
JOINT_DESIGNS: dict[str, Callable[..., Any]] = {}


def design_key(name: str, modes: tuple[str, ...] | None) -> str:
    """A design's name with its modes (``"mpc_model[heat]"``; the name alone without)."""
    return name if modes is None else f"{name}[{','.join(modes)}]"


def register_design(name: str, function: Callable[..., Any]) -> None:
    """
    Make a design available to controller specs by name (``ControllerSpec(design=name)``).

    Parameters
    ----------
    name : str
        The name a spec's ``design`` uses.
    function : callable
        ``function(plant, **options)`` returning what the controller is built from.
    """
    if not isinstance(name, str) or not name or not callable(function):
        raise ConfigError("register_design needs a name and a function(plant, **options)")
    DESIGNS[name] = function


@dataclass(frozen=True)
class Design:
    """A design's result and the plant it was designed on."""

    name: str
    """The design function's name in :data:`DESIGNS` (a model file stands in for one: its
    :attr:`source` is then the file)."""
    result: Any
    """What the controller is built from (a StateSpaceModel, EconomicModels, ...)."""
    plant: dict[str, Any]
    """:func:`plant_fingerprint` of the plant it was designed on."""
    wall_time_s: float = 0.0
    """Time the design took. [s]"""
    source: str = "designed"
    """``"designed"`` (on a plant, by this run) or the path of the model file it came from."""
    modes: tuple[str, ...] | None = None
    """The modes it was designed for: None, on the plant as it is (its first days, its
    mode: a run that only cools); one mode, on the plant over that mode's season window; both,
    one design over both windows (:data:`JOINT_DESIGNS`). A per-mode controller's design
    holds one result per mode (a dict by mode)."""
    stored: str | None = None
    """The file of the design store it was read from (:mod:`hvaclab.design.store`: made by an
    earlier command on a plant with the same fingerprint, by the same code); None: made by
    this process. Its :attr:`wall_time_s` is then the time it took when it was made."""

    @property
    def key(self) -> str:
        """The name, with the modes where there are some (``"mpc_model[heat]"``)."""
        return design_key(self.name, self.modes)

    def provenance(self, simulated: Plant | None = None) -> dict[str, Any]:
        """What ``summary.json`` and ``kpis.json`` record of it.

        It also says whether ``simulated`` is the plant it was designed on.
        """
        out: dict[str, Any] = {"design": self.name, "source": self.source,
                               "designed_on": self.plant}  # fmt: skip
        if self.modes is not None:
            out["modes"] = list(self.modes)
        if self.stored is not None:
            out["stored"] = self.stored
        if isinstance(self.result, EconomicModels):
            out["fit_test_pct"] = self.result.fit_test_pct
        if simulated is not None:
            target = plant_fingerprint(simulated)["hash"]
            out["designed_on_simulated_plant"] = self.plant.get("hash") == target
        return out


def design(
    name: str, plant: Plant, *, modes: tuple[str, ...] | None = None, **options: Any
) -> Design:
    """
    Run the design ``name`` of :data:`DESIGNS` on a plant.

    Parameters
    ----------
    name : str
        A design of :data:`DESIGNS`.
    plant : Plant
        The plant the controller will run on (the record's fingerprint is its).
    modes : tuple of str, optional
        None: on the plant as it is (a run that only cools). One mode: on the plant over that
        mode's season window, the unit in that mode (:func:`season_plant`). Both: the joint
        design of :data:`JOINT_DESIGNS` (a controller that chooses the mode).
    **options
        For the design function.
    """
    if name not in DESIGNS:
        raise ConfigError(f"unknown design {name!r}; expected one of {', '.join(DESIGNS)}")
    start = time.perf_counter()
    if modes is None:
        result = DESIGNS[name](plant, **options)
    elif len(modes) == 1:
        result = DESIGNS[name](season_plant(plant, modes[0]), **options)
    elif name in JOINT_DESIGNS:
        result = JOINT_DESIGNS[name](plant, **options)
    else:
        raise ConfigError(f"design {name!r} has no joint design over {modes}; design per mode")
    return Design(name, result, plant_fingerprint(plant), time.perf_counter() - start,
                  modes=tuple(modes) if modes is not None else None)  # fmt: skip


def model_file_design(path, controller_id: str) -> Design:
    """
    A ``model.json`` as the design of a model-based controller (``--model FILE``).

    It comes with the plant it records it was designed on.

    Raises
    ------
    ConfigError
        If the controller is model-free, or built from a design a model file does not hold.
    """
    from hvaclab.model import load_model

    name = spec(controller_id).design
    if name is None:
        raise ConfigError(f"--model: controller {controller_id!r} is model-free")
    if name != "mpc_model":
        raise ConfigError(
            f"--model: controller {controller_id!r} is built from hvaclab.design.{name}, "
            "which a model file does not hold; leave --model out to design it on the plant"
        )
    system, info = load_model(path)
    designed_on = info.get("meta", {}).get("designed_on", {})
    return Design(name, system, designed_on if isinstance(designed_on, dict) else {},
                  source=str(path))  # fmt: skip
