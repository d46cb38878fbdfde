"""
Steady-state sizing (ASHPC) and the validation of the dynamic plant against it.

The sizing is the balance of powers on a manufacturer compressor map.
"""

from hvaclab.sizing.ashpc import ashpc_point, map_compressor
from hvaclab.sizing.compressor_map import CompressorMap, default_compressor_map
from hvaclab.sizing.cycling import DegradationResult, degradation_coefficient
from hvaclab.sizing.validation import DEFAULT_POINTS, sweep_outdoor, validation_table

__all__ = [
    "DEFAULT_POINTS",
    "CompressorMap",
    "DegradationResult",
    "ashpc_point",
    "default_compressor_map",
    "degradation_coefficient",
    "map_compressor",
    "sweep_outdoor",
    "validation_table",
]
