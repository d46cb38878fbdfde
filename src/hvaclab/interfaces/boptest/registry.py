"""
The tests of one BOPTEST service: select, look up, stop; idle tests expire.

Their number is capped. The paths are BOPTEST's service paths
(``POST /testcases/residential_cooling/select`` then ``/<op>/{testid}``), plus the one implicit
test of the v0.x single-test paths.
"""

from __future__ import annotations

import time
import uuid

from hvaclab.errors import ConfigError, HvaclabError
from hvaclab.interfaces.boptest.bodies import read_number
from hvaclab.interfaces.boptest.case import ResidentialCoolingCase
from hvaclab.interfaces.boptest.data import TestCaseData, default_data
from hvaclab.interfaces.boptest.points import TESTCASE_ALIASES, TESTCASE_NAME

#: Default cap on concurrent tests (service paths) and idle time before a test expires. [s]
MAX_TESTS = 64
IDLE_TIMEOUT = 3600.0


class CapacityError(HvaclabError, RuntimeError):
    """The service already runs its maximum number of tests (HTTP 429)."""


class NotFoundError(HvaclabError, LookupError):
    """An unknown test case (HTTP 404, as BOPTEST's ``select``)."""


class UnknownTestError(ConfigError):
    """A testid that was never selected, was stopped or expired (HTTP 400, as BOPTEST)."""

    def __init__(self, testid: str):
        super().__init__(f"Invalid testid: {testid} (never selected, stopped or expired).")
        self.testid = testid


class TestRegistry:
    """
    The tests of one service: select, look up, stop; idle tests expire, their number is capped.

    Parameters
    ----------
    max_tests : int, default 64
        Most concurrent tests on the service paths (the v0.x default test is not counted).
    idle_timeout : float, default 3600
        A test not used for this long is removed. [s]
    data : TestCaseData, optional
        The test case's data (default: :func:`~.data.default_data`, the synthetic Tirana year).
    """

    __test__ = False  # not a pytest test class

    def __init__(
        self,
        max_tests: int = MAX_TESTS,
        idle_timeout: float = IDLE_TIMEOUT,
        data: TestCaseData | None = None,
    ):
        if isinstance(max_tests, bool) or not isinstance(max_tests, int) or max_tests < 1:
            raise ConfigError(f"max_tests = {max_tests!r} must be a positive integer")
        timeout = read_number(idle_timeout, "idle_timeout")
        self.data = data if data is not None else default_data()
        if timeout <= 0.0:
            raise ConfigError(f"idle_timeout = {idle_timeout!r} s must be positive")
        self.max_tests = max_tests
        self.idle_timeout = timeout
        self.tests: dict[str, ResidentialCoolingCase] = {}
        self._default: ResidentialCoolingCase | None = None

    def _new_case(self) -> ResidentialCoolingCase:
        # Each test's plant is a shallow copy of a cached template of its window
        # (TestCaseData.plant); the load test checks there is no cross-talk.
        return ResidentialCoolingCase(self.data)

    def purge(self) -> None:
        """Remove the tests idle for longer than ``idle_timeout``."""
        now = time.monotonic()
        for testid in [t for t, c in self.tests.items() if now - c.last_used > self.idle_timeout]:
            self.tests.pop(testid, None)

    def select(self, name: str) -> str:
        """A new test of ``name``; returns its id."""
        if name != TESTCASE_NAME and name not in TESTCASE_ALIASES:
            raise NotFoundError(
                f"Unknown test case {name!r}; this service runs {TESTCASE_NAME!r}."
            )
        self.purge()
        if len(self.tests) >= self.max_tests:
            raise CapacityError(
                f"the service already runs {self.max_tests} tests; stop one with "
                "PUT /stop/{testid} or wait for idle tests to expire"
            )
        testid = str(uuid.uuid4())
        self.tests[testid] = self._new_case()
        return testid

    def get(self, testid: str | None) -> ResidentialCoolingCase:
        """The test ``testid`` (None: the v0.x single test), marked as used."""
        if testid is None:
            if self._default is None:
                self._default = self._new_case()
            case = self._default
        else:
            found = self.tests.get(testid)
            if found is None:
                raise UnknownTestError(testid)
            case = found
        case.last_used = time.monotonic()
        return case

    def stop(self, testid: str) -> None:
        """Remove a test."""
        if self.tests.pop(testid, None) is None:
            raise UnknownTestError(testid)
