"""Errors hvaclab raises on purpose.

Every intended error is an :class:`HvaclabError` and also subclasses the builtin that matches
its meaning, so ``except ValueError`` keeps working for callers who do not know hvaclab. The
message names the bad value and says what was expected; the command line prints it as one
line ``error: ...`` and exits with status 2.
"""

from __future__ import annotations


class HvaclabError(Exception):
    """Base of every error hvaclab raises on purpose."""


class ConfigError(HvaclabError, ValueError):
    """A setting is missing, unknown or out of its valid range."""


class WeatherError(HvaclabError, ValueError):
    """A weather file or series cannot be used (missing column, gap, implausible value)."""


class InputFileError(HvaclabError, OSError):
    """A file the user named is missing, unreadable or not in the expected format."""


class CommandError(HvaclabError, ValueError):
    """A compressor command (or command series) is not a finite value in [0, 1]."""


class SolverError(HvaclabError, RuntimeError):
    """An optimisation or equation solve did not converge."""


class DataError(HvaclabError, ValueError):
    """Data given to an estimator cannot be used (NaN, too few samples, no excitation)."""


class ModelFileError(HvaclabError, ValueError):
    """A saved model file is malformed, of an unknown schema, or inconsistent."""
