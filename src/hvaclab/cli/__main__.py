"""``python -m hvaclab.cli``: the ``hvaclab`` command line (:func:`hvaclab.cli.console`)."""

from hvaclab.cli import console

if __name__ == "__main__":  # not when a documentation build imports every module
    console()
