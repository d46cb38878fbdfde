"""
Design records: the designs a controller spec can name, and :class:`Design`.

A :class:`Design` is a design's result with the plant it was designed on.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hvaclab.control.economic import EconomicModels
from hvaclab.control.registry import spec
from hvaclab.design.models import economic_models, mpc_model
from hvaclab.errors import ConfigError
from hvaclab.plant.fingerprint import plant_fingerprint
from hvaclab.plant.plant import Plant

#: The designs a controller spec can name, by name.
DESIGNS: dict[str, Callable[..., Any]] = {
    "mpc_model": mpc_model,
    "economic_models": economic_models,
}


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

    def provenance(self, simulated: Plant | None = None) -> dict[str, Any]:
        """What ``summary.json`` and ``kpis.json`` record of it.

        It also says whether ``simulated`` is the plant it was designed on.
        """
        out: dict[str, Any] = {"design": self.name, "source": self.source,
                               "designed_on": self.plant}  # fmt: skip
        if isinstance(self.result, EconomicModels):
            out["fit_test_pct"] = self.result.fit_test_pct
        if simulated is not None:
            target = plant_fingerprint(simulated)["hash"]
            out["designed_on_simulated_plant"] = self.plant.get("hash") == target
        return out


def design(name: str, plant: Plant, **options: Any) -> Design:
    """Run the design ``name`` of :data:`DESIGNS` on a plant."""
    if name not in DESIGNS:
        raise ConfigError(f"unknown design {name!r}; expected one of {', '.join(DESIGNS)}")
    start = time.perf_counter()
    result = DESIGNS[name](plant, **options)
    return Design(name, result, plant_fingerprint(plant), time.perf_counter() - start)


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
