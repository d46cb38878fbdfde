"""
The results store of a sweep: one SQLite database in WAL mode, one row per case.

It is written only by the driver process as results arrive, each batch in one transaction.

Layout of the output folder::

    results.sqlite        the store (plus -wal and -shm files while it is open)
    timeseries/<id>.parquet   optional: the plant time series of each finished case
    summary.json          {"done": n, "failed": n, "skipped": n} of the last run
    .sweep.lock           held (flock) by the one process writing the store

Durability: a row is committed (``synchronous = FULL``: the WAL is on disk when COMMIT
returns) or absent, never half-written, so killing the sweep at any moment loses at most the
cases in flight. A case's Parquet file is renamed into place before its row is committed: a
``done`` row always has its time series when the campaign keeps them.

Rows are keyed by case id. A ``done`` row is never overwritten; a ``failed`` row is replaced
when the case is run again (a rerun retries failures), so every case appears exactly once.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import sqlite3
from pathlib import Path
from typing import IO

from hvaclab.bench.kpis import KPI_UNITS
from hvaclab.errors import ConfigError
from hvaclab.home.meter import HOME_KPI_UNITS

#: File name of the store inside the output folder.
STORE_NAME = "results.sqlite"
#: Folder of the Parquet time series inside the output folder.
TIMESERIES_DIR = "timeseries"
#: Lock file held by the writing process.
LOCK_NAME = ".sweep.lock"
#: Version of the table layout (stored in the ``meta`` table).
STORE_SCHEMA = 1
#: The KPI columns (REAL): the run's, then the home's (NaN for a case without a home; their
#: ``currency`` is the case's tariff's).
STORE_KPIS = {**KPI_UNITS, **HOME_KPI_UNITS}
#: Columns describing a case, besides the KPIs (one column per key of STORE_KPIS, REAL).
CASE_COLUMNS = {
    "case_id": "TEXT PRIMARY KEY",
    "status": "TEXT NOT NULL CHECK (status IN ('done', 'failed'))",
    "campaign": "TEXT",
    "weather": "TEXT",
    "house": "TEXT",
    "unit_scale": "REAL",
    "controller": "TEXT",
    "forecast_rmse": "REAL",
    "seed": "INTEGER",
    "modes": "TEXT",
    "tariff": "TEXT",
    "pv": "TEXT",
    "battery": "TEXT",
    "plant_key": "TEXT",
    "settings": "TEXT NOT NULL",
    "error": "TEXT",
    "wall_time_s": "REAL",
    "worker": "TEXT",
    "hvaclab_version": "TEXT",
    "finished_at": "TEXT",
}


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


class ResultStore:
    """
    The SQLite store of one output folder.

    Parameters
    ----------
    folder : path-like
        Output folder (created if missing).
    writer : bool, default True
        Take the folder's lock: one writing process at a time (a second one gets a
        :class:`ConfigError`). Readers (the report) pass ``False``.

    Notes
    -----
    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, folder, *, writer: bool = True):
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise ConfigError(f"--out {self.folder} exists and is not a folder")
        self.path = self.folder / STORE_NAME
        self._lock: IO[str] | None = None
        if writer:
            self.folder.mkdir(parents=True, exist_ok=True)
            self._take_lock()
        elif not self.path.is_file():
            raise ConfigError(f"no sweep results in {self.folder} (no {STORE_NAME})")
        self.db = sqlite3.connect(self.path, isolation_level=None, timeout=30.0)
        try:
            if writer:
                self.db.execute("PRAGMA journal_mode = WAL")
                self.db.execute("PRAGMA synchronous = FULL")
                self._create()
            self._check_schema()
        except sqlite3.DatabaseError as exc:
            self.close()
            raise ConfigError(f"{self.path} is not a sweep results store ({exc})") from None

    # -- set-up ---------------------------------------------------------------------------

    def _take_lock(self) -> None:
        import fcntl

        handle = open(self.folder / LOCK_NAME, "a+")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            raise ConfigError(
                f"another sweep is writing to {self.folder} (its lock {LOCK_NAME} is held)"
            ) from None
        self._lock = handle

    def _create(self) -> None:
        columns = [f"{name} {kind}" for name, kind in CASE_COLUMNS.items()]
        columns += [f'"{name}" REAL' for name in STORE_KPIS]
        self.db.execute("BEGIN IMMEDIATE")
        self.db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
        self.db.execute(
            "INSERT OR IGNORE INTO meta (key, value) VALUES ('schema', ?), ('units', ?)",
            (str(STORE_SCHEMA), json.dumps(STORE_KPIS, ensure_ascii=False)),
        )
        self.db.execute(f"CREATE TABLE IF NOT EXISTS cases ({', '.join(columns)})")
        # A newer hvaclab may compute more KPIs or describe cases by more columns (the home's):
        # add them to an older store.
        present = {row[1] for row in self.db.execute("PRAGMA table_info(cases)")}
        added = {**{n: "TEXT" for n in ("modes", "tariff", "pv", "battery")},
                 **dict.fromkeys(STORE_KPIS, "REAL")}  # fmt: skip
        for name, kind in added.items():
            if name not in present:
                self.db.execute(f'ALTER TABLE cases ADD COLUMN "{name}" {kind}')
        self.db.execute("COMMIT")

    def _check_schema(self) -> None:
        try:
            row = self.db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
        except sqlite3.DatabaseError as exc:
            raise ConfigError(f"{self.path} is not a sweep store ({exc})") from None
        if row is None or row[0] != str(STORE_SCHEMA):
            raise ConfigError(
                f"{self.path} has store schema {row[0] if row else None!r}; "
                f"this hvaclab writes schema {STORE_SCHEMA}"
            )

    # -- reading --------------------------------------------------------------------------

    def done_ids(self) -> set[str]:
        """Ids of the finished cases."""
        return {r[0] for r in self.db.execute("SELECT case_id FROM cases WHERE status = 'done'")}

    def count(self) -> dict[str, int]:
        """Rows per status."""
        rows = self.db.execute("SELECT status, COUNT(*) FROM cases GROUP BY status")
        return {"done": 0, "failed": 0, **dict(rows.fetchall())}

    def frame(self, status: str | None = None):
        """
        The rows as a DataFrame, indexed by case id (NULL KPIs read as NaN).

        Parameters
        ----------
        status : str, optional
            ``"done"`` or ``"failed"`` to keep those rows only.
        """
        import pandas as pd

        query = "SELECT * FROM cases"
        params: tuple = ()
        if status is not None:
            query += " WHERE status = ?"
            params = (status,)
        frame = pd.read_sql_query(query + " ORDER BY case_id", self.db, params=params)
        for name in STORE_KPIS:
            if name in frame:
                frame[name] = pd.to_numeric(frame[name], errors="coerce").astype(float)
        return frame.set_index("case_id")

    # -- writing --------------------------------------------------------------------------

    def record(self, rows: list[dict]) -> None:
        """
        Commit finished or failed cases in one transaction.

        Parameters
        ----------
        rows : list of dict
            Each with the keys of :data:`CASE_COLUMNS` (``settings`` a dict) and, for a done
            case, ``kpis`` (a dict of :data:`STORE_KPIS` values).

        Notes
        -----
        Upsert on the case id that never replaces a ``done`` row.
        """
        names = [*CASE_COLUMNS, *STORE_KPIS]
        quoted = ", ".join(f'"{n}"' for n in names)
        marks = ", ".join("?" for _ in names)
        updates = ", ".join(f'"{n}" = excluded."{n}"' for n in names[1:])
        sql = (
            f"INSERT INTO cases ({quoted}) VALUES ({marks}) ON CONFLICT(case_id) DO UPDATE "
            f"SET {updates} WHERE cases.status <> 'done'"
        )
        values = []
        for row in rows:
            kpis = row.get("kpis") or {}
            record = {**row, "settings": json.dumps(row["settings"], sort_keys=True)}
            record.setdefault("finished_at", _now())
            values.append(
                [record.get(n) for n in CASE_COLUMNS] + [_real(kpis.get(n)) for n in STORE_KPIS]
            )
        self.db.execute("BEGIN IMMEDIATE")
        try:
            self.db.executemany(sql, values)
            self.db.execute("COMMIT")
        except BaseException:
            self.db.execute("ROLLBACK")
            raise

    def write_timeseries(self, case_id: str, frame) -> Path:
        """Write a case's time series as Parquet, by rename (readers never see half a file)."""
        folder = self.folder / TIMESERIES_DIR
        folder.mkdir(exist_ok=True)
        path = folder / f"{case_id}.parquet"
        tmp = folder / f".{case_id}.{os.getpid()}.tmp"
        try:
            frame.to_parquet(tmp, engine="pyarrow")
            with open(tmp, "rb") as handle:  # on disk before the row that promises it
                os.fsync(handle.fileno())
            os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return path

    # -- closing --------------------------------------------------------------------------

    def close(self) -> None:
        """Close the database and release the lock."""
        self.db.close()
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _real(value):
    """KPI value for SQLite (which stores NaN as NULL anyway: say so explicitly)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None
