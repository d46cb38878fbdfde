"""
Controllers: the protocol, the registry of specs, the study's six, and hvaclab's own.

The names below are imported on first use (as :mod:`hvaclab`'s), so that importing the
package, or only its registry, loads no numpy: ``hvaclab simulate --list`` answers at once. The
registry registers the built-in controllers, then those of installed packages (entry points of
the ``hvaclab.controllers`` group), when it is first asked (:func:`registered`, :func:`spec`,
:func:`make`, ...), whatever was imported before.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hvaclab.control.base import ComfortBand, Controller
    from hvaclab.control.checks import CHECKS, check_controller
    from hvaclab.control.classical import PI, GradientShutdown, OnOff
    from hvaclab.control.registry import (
        ControllerSpec,
        make,
        reference_id,
        register,
        registered,
        role_id,
        spec,
        specs,
        study_ids,
        unregister,
    )

#: Public name -> the module that defines it.
_PUBLIC = {
    "CHECKS": "hvaclab.control.checks",
    "PI": "hvaclab.control.classical",
    "ComfortBand": "hvaclab.control.base",
    "Controller": "hvaclab.control.base",
    "ControllerSpec": "hvaclab.control.registry",
    "GradientShutdown": "hvaclab.control.classical",
    "OnOff": "hvaclab.control.classical",
    "check_controller": "hvaclab.control.checks",
    "make": "hvaclab.control.registry",
    "reference_id": "hvaclab.control.registry",
    "register": "hvaclab.control.registry",
    "registered": "hvaclab.control.registry",
    "role_id": "hvaclab.control.registry",
    "spec": "hvaclab.control.registry",
    "specs": "hvaclab.control.registry",
    "study_ids": "hvaclab.control.registry",
    "unregister": "hvaclab.control.registry",
}

__all__ = [
    "CHECKS",
    "PI",
    "ComfortBand",
    "Controller",
    "ControllerSpec",
    "GradientShutdown",
    "OnOff",
    "check_controller",
    "make",
    "reference_id",
    "register",
    "registered",
    "role_id",
    "spec",
    "specs",
    "study_ids",
    "unregister",
]


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'hvaclab.control' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once imported, a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
