"""
Request bodies of the BOPTEST service: parsing (JSON or form-encoded) and validation.

The validation of their values uses BOPTEST's message wording. Every refusal is a
:class:`~hvaclab.errors.ConfigError` (HTTP 400).
"""

from __future__ import annotations

import contextlib
import json
import math
from urllib.parse import parse_qsl

from hvaclab.errors import ConfigError


def read_number(value, name: str, what: str = "parameter", *, finite: bool = True) -> float:
    """
    A number from JSON (int, float or a numeric string, as BOPTEST's ``float()``).

    Parameters
    ----------
    value : object
        The value sent.
    name : str
        Its field name (for the message).
    what : str, default "parameter"
        ``parameter`` or ``input`` (for the message).
    finite : bool, default True
        Refuse infinities too (NaN is always refused).
    """
    where = f"{what} {name}"
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ConfigError(
            f"Invalid value {value!r} for {where}. Value must be a float, integer, or string "
            f"able to be converted to a float, but is {type(value).__name__}."
        )
    try:
        number = float(value)
    except OverflowError:  # an integer beyond any float: as the infinity of its sign
        number = math.inf if isinstance(value, int) and value > 0 else -math.inf
    except ValueError:
        raise ConfigError(
            f"Invalid value {value!r} for {where}. Value must be a float, integer, or string "
            f"able to be converted to a float, but is {type(value).__name__}."
        ) from None
    if math.isnan(number) or (finite and math.isinf(number)):
        raise ConfigError(f"Invalid value {value!r} for {where}. Value must be a finite number.")
    return number


def read_non_negative(value, name: str) -> float:
    """A finite, non-negative number parameter (:func:`read_number`)."""
    number = read_number(value, name)
    if number < 0.0:
        raise ConfigError(
            f"Invalid value {value!r} for parameter {name}. Value must not be negative."
        )
    return number


def read_flag(value, name: str) -> bool:
    """A 0/1 activation flag (also true/false), as BOPTEST's overwrite activation."""
    if value is None:
        return False
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip().lower() in ("true", "false"):
        return value.strip().lower() == "true"
    number = None
    if isinstance(value, int | float | str):
        with contextlib.suppress(ValueError, OverflowError):
            number = float(value)
    if number not in (0.0, 1.0):
        raise ConfigError(
            f"Invalid value {value!r} and/or type {type(value).__name__} for input {name}. "
            "Input must be a boolean, float, integer, string, or unicode able to be converted "
            "to a 1 or 0 (or 'T[t]rue' or 'F[f]alse')."
        )
    return number == 1.0


def check_fields(body: dict, allowed: tuple[str, ...], where: str) -> None:
    """Refuse the fields of ``body`` that are not ``allowed`` (``where`` names the call)."""
    unknown = sorted(set(body) - set(allowed))
    if unknown:
        raise ConfigError(
            f"Unexpected field(s) {', '.join(map(repr, unknown))} for {where}; "
            f"expected {', '.join(allowed)}."
        )


def read_point_names(body: dict, known, what: str) -> list[str]:
    """
    The ``point_names`` of a body (v0.x sent one ``point_name``), each one of ``known``.

    Parameters
    ----------
    body : dict
    known : collection of str
        The names that may be asked for.
    what : str
        What they are (for the message: ``forecast points``, ...).
    """
    names = body.get("point_names", body.get("point_name"))
    if isinstance(names, str):
        names = [names]
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ConfigError(
            f"Invalid value {names!r} for parameter point_names. Value must be a non-empty "
            "list of point names."
        )
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ConfigError(
            f"Invalid point name(s) {unknown} in parameter point_names.  Check list of "
            f"available {what}."
        )
    return names


def parse_form(text: str) -> dict:
    """
    A form-encoded body or query string, as BOPTEST's web server reads it.

    Its server parses forms with express's ``urlencoded({extended: true})`` (``qs``): a key
    given more than once, or as ``key[]`` / ``key[0]``, collects its values in a list (VOLTTRON
    sends ``point_names`` so); ``key[name]`` is a nested table (refused later as the wrong
    type). One level of brackets is read; a key used both ways is a ConfigError.
    """
    try:
        pairs = parse_qsl(text, keep_blank_values=True, strict_parsing=True)
    except ValueError as exc:
        raise ConfigError(f"Invalid form body ({exc}).") from None
    out: dict = {}
    for key, value in pairs:
        name, bracket, rest = key.partition("[")
        sub = rest[:-1] if bracket and rest.endswith("]") else None
        if bracket and sub is None:
            name, sub = key, None  # an unclosed bracket is part of the name
        if sub is None or sub == "" or sub.isdigit():
            kind: type = list if sub is not None else str
            old = out.get(name)
            if old is None:
                out[name] = [value] if kind is list else value
            elif isinstance(old, dict):
                raise ConfigError(f"Invalid form body: {name!r} is given as a table and a value.")
            else:
                out[name] = [*(old if isinstance(old, list) else [old]), value]
        else:
            old = out.setdefault(name, {})
            if not isinstance(old, dict):
                raise ConfigError(f"Invalid form body: {name!r} is given as a table and a value.")
            old[sub] = value
    return out


def parse_body(raw: bytes, content_type: str = "", query: str = "") -> dict:
    """
    A request's parameters as a dict: its body, JSON or form-encoded, and its query string.

    ``Infinity`` and ``-Infinity`` literals are read as infinities (BOPTEST's web server
    accepts them: an input is then clipped to its range, a parameter refused); ``NaN`` is
    refused. Query-string parameters (:func:`parse_form`) join the body's; a name in both is
    refused.

    Parameters
    ----------
    raw : bytes
        The body as received.
    content_type : str, optional
        Its ``Content-Type`` header.
    query : str, optional
        The URL's query string.

    Raises
    ------
    ConfigError
        For malformed JSON or form data, ``NaN``, a JSON body nested too deep to read, a body
        that is not an object, or a name in both the query string and the body.
    """
    body = _parse_content(raw, content_type)
    if query:
        extra = parse_form(query)
        both = sorted(set(extra) & set(body))
        if both:
            raise ConfigError(
                f"Parameter(s) {', '.join(map(repr, both))} given in both the query string and "
                "the body."
            )
        body = {**extra, **body}
    return body


def _parse_content(raw: bytes, content_type: str) -> dict:
    if not raw.strip():
        return {}
    if content_type.startswith("application/x-www-form-urlencoded"):
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ConfigError(f"Invalid form body ({exc}).") from None
        return parse_form(text)

    def constant(name):
        if name == "NaN":
            raise ValueError("NaN is not a number")
        return math.inf if name == "Infinity" else -math.inf

    try:
        body = json.loads(raw, parse_constant=constant)
    except (UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(f"Invalid JSON body ({exc}).") from None
    except RecursionError:
        raise ConfigError("Invalid JSON body: nested too deep.") from None
    if not isinstance(body, dict):
        raise ConfigError(f"Invalid JSON body: must be an object, got {type(body).__name__}.")
    return body
