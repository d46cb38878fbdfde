"""
The ``hvaclab`` command line: parses arguments, calls the public API, writes files, prints.

One module per command (:mod:`~hvaclab.cli.simulate`, :mod:`~hvaclab.cli.benchmark`,
:mod:`~hvaclab.cli.sweep`, :mod:`~hvaclab.cli.serve`, :mod:`~hvaclab.cli.validate`,
:mod:`~hvaclab.cli.identify`, and the hardware commands :mod:`~hvaclab.cli.emulate`,
:mod:`~hvaclab.cli.run`, :mod:`~hvaclab.cli.analyze`); what they share (the app, the exit
contract, the output folder, the console) in :mod:`~hvaclab.cli.common`. A command imports
what it runs when it runs, so that ``hvaclab --help`` does not load SciPy or CoolProp.

Every command that writes files takes ``--out DIR`` (default ``results/<command>``). Exit
statuses, the same for every command: 0 success; 1 the run completed but some of its work
failed (named in the summary: a sweep's failed cases, a benchmark's failed controllers); 2 bad
input (one line ``error: ...``, before any work, nothing written, nothing sent to a unit); 130
interrupted (``interrupted`` on stderr; the output folder as it was before the run). A command
writes its files into a private staging folder in ``--out`` and moves them into place at the
end, replacing the files of its previous run there (listed in the folder's manifest) and no
others.
"""

from hvaclab.cli import (
    analyze,
    benchmark,
    emulate,
    identify,
    run,
    serve,
    simulate,
    sweep,
    validate,
)
from hvaclab.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_FAILURES,
    EXIT_INTERRUPTED,
    EXIT_OK,
    app,
    console,
    main,
)

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_FAILURES",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "app",
    "console",
    "main",
]

# In the order of `hvaclab --help`; emulate, run, analyze: the virtual plant as a Modbus
# device, controllers on units, their logs.
for _command in (
    simulate.simulate,
    benchmark.benchmark,
    sweep.sweep,
    serve.serve,
    validate.validate,
    identify.identify,
    emulate.emulate,
    run.run,
    analyze.analyze,
):
    app.command()(_command)
