"""``python -m hvaclab.cli``: the ``hvaclab`` command line (:func:`hvaclab.cli.main`)."""

import sys

from hvaclab.cli import main

if __name__ == "__main__":  # not when a documentation build imports every module
    sys.exit(main())
