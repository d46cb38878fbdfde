"""``python -m hvaclab.cli``: the ``hvaclab`` command line (:func:`hvaclab.cli.main`)."""

import sys

from hvaclab.cli import main

sys.exit(main())
