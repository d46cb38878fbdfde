"""
Interfaces to the ecosystem: a Gymnasium environment, a BOPTEST service and a BOPTEST client.

The plant as a Gymnasium environment and as a BOPTEST-compatible HTTP service, and a client that
drives any hvaclab controller against a BOPTEST server.

- :mod:`hvaclab.interfaces.gym`: ``hvaclab/ResidentialCooling-v0`` (needs ``hvaclab[gym]``);
- :mod:`hvaclab.interfaces.boptest`: the ``residential_cooling`` test case behind BOPTEST's
  REST API, ``hvaclab serve`` (needs ``hvaclab[serve]``), and
  :func:`~hvaclab.interfaces.boptest.client.run`, a client adapter (standard library only).

Importing this package imports no optional dependency; each module imports its own when it is
imported (``gym``) or called (``boptest.app``, ``boptest.serve``).
"""
