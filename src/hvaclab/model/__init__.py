"""
Neutral model objects shared by identification, design and control.

The state-space model and its JSON file format. This package imports nothing from the plant,
identification or control.
"""

from __future__ import annotations

from hvaclab.model.files import SCHEMA_VERSION, load_model, save_model
from hvaclab.model.statespace import StateSpaceModel

__all__ = ["SCHEMA_VERSION", "StateSpaceModel", "load_model", "save_model"]
