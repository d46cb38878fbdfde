"""hvaclab: a virtual lab for residential HVAC control.

Model a house and its variable-speed air conditioner, simulate it fast and honestly, and (in
later modules) identify control models, design controllers and benchmark them on the same
weather.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("hvaclab")
except PackageNotFoundError:  # running from a source tree without an install
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
