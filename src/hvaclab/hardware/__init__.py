"""
From virtual to real (docs/hardware.md): a Modbus device, register maps, a runtime and its log.

The virtual plant as a Modbus TCP device (:mod:`~hvaclab.hardware.emulator`, served by
:mod:`~hvaclab.hardware.modbus_server`), register maps (:mod:`~hvaclab.hardware.registers`),
any registered controller driving a unit (:mod:`~hvaclab.hardware.runtime`), its SQLite log
(:mod:`~hvaclab.hardware.log`), the log's KPIs and A/B comparison
(:mod:`~hvaclab.hardware.analysis`), and the unit as a Home Assistant climate entity over MQTT
(:mod:`~hvaclab.hardware.mqtt`). pymodbus (the runtime's client) and paho-mqtt are imported
only where a connection is opened (``pip install 'hvaclab[hardware]'``).
"""
