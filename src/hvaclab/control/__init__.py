"""Controllers: the protocol, the study's six, and hvaclab's own."""

from hvaclab.control.base import (
    ComfortBand,
    Controller,
    check_controller,
    make,
    register,
    registered,
)
from hvaclab.control.classical import PI, GradientShutdown, OnOff

__all__ = [
    "PI",
    "ComfortBand",
    "Controller",
    "GradientShutdown",
    "OnOff",
    "check_controller",
    "make",
    "register",
    "registered",
]
