"""
From virtual to real (docs/hardware.md): a Modbus device, register maps, a runtime and its log.

The virtual plant as a Modbus TCP device (:mod:`~hvaclab.hardware.emulator`), register maps
(:mod:`~hvaclab.hardware.registers`), any registered controller driving a unit
(:mod:`~hvaclab.hardware.runtime`), its SQLite log (:mod:`~hvaclab.hardware.log`) and the log's
KPIs and A/B comparison (:mod:`~hvaclab.hardware.analysis`). pymodbus is imported only where a
socket is opened (``pip install 'hvaclab[hardware]'``).
"""
