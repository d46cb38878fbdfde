"""Small shims for third-party behaviour that varies between versions."""

from __future__ import annotations

import contextlib
import warnings


@contextlib.contextmanager
def quiet_pvlib():
    """Silence pvlib's use of ``DatetimeIndex.dayofyear``, deprecated by pandas 3 (harmless)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*dayofyear.*")
        yield
