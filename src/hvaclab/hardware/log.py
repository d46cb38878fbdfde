"""
The runtime's log: an SQLite file in WAL mode, one row per second of the unit's clock.

Tables (docs/hardware.md):

- ``readings``: ``time`` (the unit's clock, whole seconds, PRIMARY KEY) and what was read and
  sent at that second: the map's inputs under their names, ``command_sent`` (what the runtime
  last wrote), ``controller``, ``mode`` (``control`` or ``failsafe``), ``fault`` (the active
  causes), ``session``, ``wall`` (Unix time);
- ``calls``: one row per controller call: ``time``, ``controller``, ``command``,
  ``solve_time_us``, ``info`` (its signals, JSON);
- ``chamber``: one row per set-point written to a climatic chamber (``hvaclab run
  --chamber``): ``time``, ``setpoint``, ``temp_air`` (its reading, if the map has one), ``wall``;
- ``events``: alarms, recoveries, starts and stops: ``time``, ``wall``, ``kind``, ``message``;
- ``sessions``: one row per start of the runtime.

Rows are committed in small transactions (every second of wall time, and at each event), with
``synchronous = FULL``: a crash or ``kill -9`` loses at most the rows of the last second, and
never a committed one. A restart appends to the same file; a row whose time is not after the
last one stored is skipped (the primary key forbids duplicates), and the first skip is an event.
"""

from __future__ import annotations

import json
import math
import sqlite3
import time as _time
from pathlib import Path
from typing import Any

import pandas as pd

from hvaclab.errors import InputFileError
from hvaclab.hardware.registers import INPUT

#: Columns of ``readings`` besides its key, in order.
READING_COLUMNS = (
    "wall", "session", "controller", "mode", "fault", *INPUT, "command_sent",
)  # fmt: skip
_TEXT = ("controller", "mode", "fault")
#: How often pending rows are committed. [s of wall time]
COMMIT_EVERY = 1.0
#: Pending rows that force a commit.
MAX_PENDING = 1000

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS sessions (
    id INTEGER PRIMARY KEY, started REAL, info TEXT);
CREATE TABLE IF NOT EXISTS readings (
    time INTEGER PRIMARY KEY,
    {", ".join(f"{c} {'TEXT' if c in _TEXT else 'REAL'}" for c in READING_COLUMNS)});
CREATE TABLE IF NOT EXISTS calls (
    time INTEGER PRIMARY KEY, controller TEXT, command REAL, solve_time_us REAL, info TEXT);
CREATE TABLE IF NOT EXISTS chamber (
    time INTEGER PRIMARY KEY, setpoint REAL, temp_air REAL, wall REAL);
CREATE TABLE IF NOT EXISTS events (
    id INTEGER PRIMARY KEY AUTOINCREMENT, time REAL, wall REAL, session INTEGER, kind TEXT,
    message TEXT);
"""


def _value(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


class LogStore:
    """
    The runtime's SQLite log (see the module's docstring).

    Parameters
    ----------
    path : path-like
        The file (created with its folder if missing; appended to if it exists).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            # One thread at a time uses it, not always the one that opened it.
            self._db = sqlite3.connect(
                self.path, isolation_level=None, timeout=30.0, check_same_thread=False
            )
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")
            # Every table in one transaction: a reader sees the whole schema or none of it
            # (in autocommit mode each statement of a script would commit on its own).
            self._db.executescript(f"BEGIN;\n{_SCHEMA}COMMIT;")
        except (sqlite3.Error, OSError) as exc:
            raise InputFileError(f"log {self.path} cannot be opened: {exc}") from None
        row = self._db.execute("SELECT MAX(time) FROM readings").fetchone()
        self.last_time: int | None = None if row[0] is None else int(row[0])
        row = self._db.execute("SELECT MAX(time) FROM calls").fetchone()
        self._last_call: int | None = None if row[0] is None else int(row[0])
        row = self._db.execute("SELECT MIN(started) FROM sessions").fetchone()
        self.first_started: float | None = None if row[0] is None else float(row[0])
        """Unix time of the log's first session (the wall-clock origin of its time axis)."""
        self.session = 0
        self.skipped = 0
        self._pending = 0
        self._last_commit = _time.monotonic()
        self._db.execute("BEGIN")
        insert = ", ".join("?" * (1 + len(READING_COLUMNS)))
        self._insert = (
            f"INSERT INTO readings (time, {', '.join(READING_COLUMNS)}) VALUES ({insert})"
        )

    def start_session(self, info: dict[str, Any]) -> int:
        """Record a start of the runtime; returns the session number."""
        started = _time.time()
        cur = self._db.execute(
            "INSERT INTO sessions (started, info) VALUES (?, ?)",
            (started, json.dumps(info, default=str)),
        )
        if self.first_started is None:
            self.first_started = started
        self.session = int(cur.lastrowid or 0)
        self.commit()
        return self.session

    def add_reading(self, time: int, row: dict[str, Any]) -> bool:
        """
        Queue one second's row (committed within :data:`COMMIT_EVERY`).

        Returns
        -------
        bool
            False if skipped: its time is not after the last row stored.
        """
        if self.last_time is not None and time <= self.last_time:
            self.skipped += 1
            if self.skipped == 1:
                self.event(
                    time, "skipped",
                    f"the unit's clock ({time} s) is not after the log's last row "
                    f"({self.last_time} s): rows are skipped until it is",
                )  # fmt: skip
            return False
        full = {"wall": _time.time(), "session": self.session, **row}
        self._db.execute(self._insert, (time, *(_value(full.get(c)) for c in READING_COLUMNS)))
        self.last_time = time
        self._pending += 1
        self.maybe_commit()
        return True

    def add_call(
        self, time: int, controller: str, command: float, solve_time_us: float, info: dict
    ) -> None:
        """Queue one controller call."""
        if self._last_call is not None and time <= self._last_call:
            return
        self._db.execute(
            "INSERT INTO calls VALUES (?, ?, ?, ?, ?)",
            (time, controller, _value(command), solve_time_us, json.dumps(info, default=str)),
        )
        self._last_call = time
        self._pending += 1

    def add_chamber(self, time: int, setpoint: float, temp_air: float) -> None:
        """Queue one chamber set-point (and the chamber's reading)."""
        self._db.execute(
            "INSERT OR IGNORE INTO chamber VALUES (?, ?, ?, ?)",
            (time, _value(setpoint), _value(temp_air), _time.time()),
        )
        self._pending += 1

    def event(self, time: float, kind: str, message: str) -> None:
        """Record an event (an alarm, a recovery, a start or a stop) and commit."""
        self._db.execute(
            "INSERT INTO events (time, wall, session, kind, message) VALUES (?, ?, ?, ?, ?)",
            (_value(float(time)), _time.time(), self.session, kind, message),
        )
        self._pending += 1
        self.commit()

    def maybe_commit(self) -> None:
        """Commit if a second has passed since the last commit or many rows are pending."""
        if self._pending and (
            self._pending >= MAX_PENDING or _time.monotonic() - self._last_commit >= COMMIT_EVERY
        ):
            self.commit()

    def commit(self) -> None:
        """Commit the pending rows now."""
        self._db.execute("COMMIT")
        self._db.execute("BEGIN")
        self._pending = 0
        self._last_commit = _time.monotonic()

    def close(self) -> None:
        """Commit and close."""
        if self._db is not None:
            self._db.execute("COMMIT")
            self._db.close()
            self._db = None  # type: ignore[assignment]


def _connect(path: str | Path) -> sqlite3.Connection:
    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"log not found: {path}")
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=30.0)
        db.execute("SELECT 1 FROM readings LIMIT 1")
    except sqlite3.Error as exc:
        raise InputFileError(f"{path} is not an hvaclab log: {exc}") from None
    return db


def read_log(path: str | Path) -> dict[str, pd.DataFrame]:
    """
    The committed content of a log (it may be written to meanwhile).

    Returns
    -------
    dict
        ``readings`` (index ``time`` [s]), ``calls`` (index ``time``), ``events``, ``sessions``,
        ``chamber`` (index ``time``; empty without a chamber).
    """
    db = _connect(path)
    try:
        db.execute("BEGIN")  # one read transaction: every table from the same commit
        out = {
            "readings": pd.read_sql_query("SELECT * FROM readings ORDER BY time", db),
            "calls": pd.read_sql_query("SELECT * FROM calls ORDER BY time", db),
            "events": pd.read_sql_query("SELECT * FROM events ORDER BY id", db),
            "sessions": pd.read_sql_query("SELECT * FROM sessions ORDER BY id", db),
        }
        tables = {row[0] for row in db.execute("SELECT name FROM sqlite_master")}
        out["chamber"] = (
            pd.read_sql_query("SELECT * FROM chamber ORDER BY time", db)
            if "chamber" in tables
            else pd.DataFrame(columns=["time", "setpoint", "temp_air", "wall"])
        )
    finally:
        db.close()
    for name in ("readings", "calls", "chamber"):
        out[name] = out[name].set_index("time")
    return out
