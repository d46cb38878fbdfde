"""
``POST /submit``: BOPTEST's posting of a test's results to its dashboard, without a dashboard.

As BOPTEST answers it (github.com/ibpsa/project1-boptest at commit
0f8a467cb1823f005b6512937e9333c65e1e483e: ``testcase.py``, ``post_results_to_dashboard`` and
``_get_test_results``; ``service/worker/jobs/boptest_run_test/job.py``,
``post_results_to_dashboard``, which reads the body) in a deployment whose
``BOPTEST_DASHBOARD_SERVER`` is empty, as its docker-compose file leaves it unless one is set:

- no ``api_key`` in the body: 400 (the worker's ``KeyError``);
- the test not run to its end: **500**, BOPTEST's own status for it (its API test
  ``test_invalid_submit`` expects it), with its message;
- ``api_key`` not a string, more than 10 tags, a tag that is not a string: 400;
- ``unit_test`` equal to the string ``"True"``: 200, ``/submit API run in unit test mode``,
  the payload that would be posted (``{"dash_url": "/api/results", "payload": {"results":
  [...]}}``);
- otherwise there is no dashboard to post to: 400 (BOPTEST's ``requests.post`` to the URL
  ``/api/results`` fails, and the worker answers 400).

Every key whose name contains ``tag`` is a tag, in the body's order, as BOPTEST's worker reads
them.
"""

from __future__ import annotations

import datetime
import uuid

from hvaclab.errors import ConfigError, HvaclabError
from hvaclab.interfaces.boptest.points import TESTCASE_NAME

#: The dashboard server configured (BOPTEST's ``BOPTEST_DASHBOARD_SERVER``): none.
DASHBOARD_SERVER = ""
#: Most tags a submission may carry (BOPTEST's limit).
MAX_TAGS = 10


class NotEndedError(HvaclabError, RuntimeError):
    """A submission before the test has run to its end (BOPTEST answers it with a 500)."""


def camel_case(name: str) -> str:
    """``time_period`` -> ``timePeriod`` (BOPTEST's ``to_camel_case``)."""
    head, *rest = name.split("_")
    return head + "".join(part.title() for part in rest)


def submit(case, body: dict, version: str) -> tuple[str, dict]:
    """
    The answer to ``POST /submit`` (see the module's docstring).

    Parameters
    ----------
    case : ResidentialCoolingCase
        The test.
    body : dict
        The request's parameters.
    version : str
        The BOPTEST API version served (``boptestVersion``).

    Returns
    -------
    message, payload

    Raises
    ------
    NotEndedError
        If the test has not run to its end.
    ConfigError
        For a missing or invalid ``api_key`` or tag, or (not in unit-test mode) because no
        dashboard is configured.
    """
    if "api_key" not in body:
        raise ConfigError("Bad Request: the parameter api_key is missing.")
    api_key = body["api_key"]
    tags = [v for k, v in body.items() if "tag" in k and v is not None]
    unit_test = body.get("unit_test") == "True"
    if not case.ended:
        raise NotEndedError(
            "Formal test scenario, including time period, has not been completed.  Initialize "
            "a test scenario using the PUT /scenario API and run it to completion before "
            "submitting results to dashboard."
        )
    if not isinstance(api_key, str):
        raise ConfigError(
            f"Invalid type for input api_key. It must be a string, but is a {type(api_key)}."
        )
    if len(tags) > MAX_TAGS:
        raise ConfigError(
            f"Invalid number of tags. The limit is {MAX_TAGS}, but there are {len(tags)}."
        )
    for tag in tags:
        if not isinstance(tag, str):
            raise ConfigError(
                "Invalid type for one of the tag inputs. They must be strings, but one is a "
                f"{type(tag)}."
            )
    dash_url = f"{DASHBOARD_SERVER}/api/results"
    if not unit_test:
        raise ConfigError(
            "Bad Request: no dashboard server is configured (BOPTEST_DASHBOARD_SERVER is "
            f'empty), so the results cannot be posted to {dash_url}; send unit_test = "True" '
            "for the payload that would be posted."
        )
    scenario = {
        camel_case(k): "none" if v is None else v for k, v in case.get_scenario()[1].items()
    }
    results = {
        "dateRun": str(datetime.datetime.now(tz=datetime.UTC)),
        "boptestVersion": version,
        "controlStep": str(float(case.get_step()[1])),
        "kpis": case.get_kpis()[1],
        "scenario": scenario,
        "buildingType": {"uid": TESTCASE_NAME},
        "uid": str(uuid.uuid4()),
        "isShared": True,
        "account": {"apiKey": api_key},
        "tags": tags,
    }
    return "/submit API run in unit test mode", {
        "dash_url": dash_url,
        "payload": {"results": [results]},
    }
