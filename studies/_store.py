"""The campaign run store: one SQLite file per study directory (`DIR/campaign.sqlite`).

Every finished design point is committed in one transaction, so a killed campaign loses nothing it
had finished. The database runs in WAL mode: a reader (`screwdoe status`) may open it while the
runner writes.

Tables
------
meta       named values: the schema version, a multi-fidelity study's high-point selection
study      the spec text and hash, package versions, creation time (one row)
points     one row per design point: key (hash of everything that determines its result), design
           index, coded and natural values (JSON), seed, status, attempts, host, start, end,
           wall time, error, and the full result record (JSON)
responses  one row per (point, response): value and standard error
"""

from __future__ import annotations

import contextlib
import json
import sqlite3
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

STORE_FILENAME = "campaign.sqlite"
SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (
    name  TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS study (
    id         INTEGER PRIMARY KEY CHECK (id = 1),
    name       TEXT NOT NULL,
    spec_text  TEXT NOT NULL,
    spec_hash  TEXT NOT NULL,
    versions   TEXT NOT NULL,
    created    REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS points (
    key         TEXT PRIMARY KEY,
    design_index INTEGER NOT NULL,
    role        TEXT NOT NULL,
    run_order   INTEGER,
    point_type  TEXT,
    coded       TEXT NOT NULL,
    natural     TEXT NOT NULL,
    seed        INTEGER NOT NULL,
    status      TEXT NOT NULL CHECK (status IN ('pending', 'running', 'done', 'failed')),
    attempts    INTEGER NOT NULL DEFAULT 0,
    host        TEXT,
    started     REAL,
    finished    REAL,
    wall_time   REAL,
    error       TEXT,
    result      TEXT,
    UNIQUE (role, design_index)
);
CREATE TABLE IF NOT EXISTS responses (
    key     TEXT NOT NULL REFERENCES points(key),
    name    TEXT NOT NULL,
    value   REAL,
    stderr  REAL,
    PRIMARY KEY (key, name)
);
"""

STATUSES = ("pending", "running", "done", "failed")


@dataclass(frozen=True)
class PlannedPoint:
    """A design point to be run.

    Attributes
    ----------
    key : str
        Hash of everything that determines the point's result (see `screwdoe.studies._hashing`).
    design_index : int
        Row of the design (0-based, standard order) or of the confirmation list.
    role : str
        "design" for design points, "high" for the design points a multi-fidelity study also
        runs at its high fidelity (design_index: the design point's), "confirmation" for
        confirmation runs.
    coded, natural : dict
        Factor values in coded and natural units.
    seed : int
        Packing seed of the simulation.
    run_order, point_type : optional design bookkeeping.
    """

    key: str
    design_index: int
    role: str
    coded: Mapping[str, float]
    natural: Mapping[str, float]
    seed: int
    run_order: int | None = None
    point_type: str | None = None


@dataclass(frozen=True)
class StoreProgress:
    """Counts of points by status."""

    pending: int
    running: int
    done: int
    failed: int

    @property
    def total(self) -> int:
        return self.pending + self.running + self.done + self.failed

    def to_dict(self) -> dict:
        return {
            "pending": self.pending,
            "running": self.running,
            "done": self.done,
            "failed": self.failed,
            "total": self.total,
        }


class SpecMismatchError(ValueError):
    """The directory holds a different study than the one being run."""


class RunStore:
    """SQLite store of one campaign.

    Parameters
    ----------
    path : str or Path
        The database file, or a directory (then `DIR/campaign.sqlite`).
    readonly : bool
        Open for reading only (the file must exist and hold the tables: FileNotFoundError
        otherwise, also while the runner is still creating it).
    """

    def __init__(self, path: str | Path, *, readonly: bool = False):
        path = Path(path)
        if path.is_dir() or path.suffix == "":
            path = path / STORE_FILENAME
        self.path = path
        if readonly:
            if not path.exists():
                raise FileNotFoundError(2, "no campaign store", str(path))
            uri = f"file:{path}?mode=ro"
            self._db = sqlite3.connect(uri, uri=True, timeout=30.0)
            # a reader racing the runner's first moments finds the file before its tables
            tables = self._db.execute(
                "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = 'points'"
            ).fetchone()[0]
            if not tables:
                self._db.close()
                raise FileNotFoundError(2, "campaign store not initialised yet", str(path))
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._db = sqlite3.connect(path, timeout=30.0)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._db.executescript(_SCHEMA)
            with self._db:
                self._db.execute(
                    "INSERT OR IGNORE INTO meta (name, value) VALUES ('schema_version', ?)",
                    (str(SCHEMA_VERSION),),
                )
        self._db.row_factory = sqlite3.Row

    # -- lifecycle -------------------------------------------------------------------------
    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- study -----------------------------------------------------------------------------
    def study(self) -> dict | None:
        """The stored study row as a dict, or None for a new store."""
        row = self._db.execute("SELECT * FROM study WHERE id = 1").fetchone()
        if row is None:
            return None
        out = dict(row)
        out["versions"] = json.loads(out["versions"])
        return out

    def bind_study(
        self, name: str, spec_text: str, spec_hash: str, versions: Mapping[str, str]
    ) -> bool:
        """Record the study, or check that the store already holds this same study.

        Returns True when the store was new, False when it already held this study.

        Raises
        ------
        SpecMismatchError
            When the store holds a study with another spec hash.
        """
        existing = self.study()
        if existing is not None:
            if existing["spec_hash"] != spec_hash:
                raise SpecMismatchError(
                    f"output directory {self.path.parent} holds study {existing['name']!r} "
                    f"with spec hash {existing['spec_hash'][:12]}, not {spec_hash[:12]}; "
                    "use another --out directory"
                )
            return False
        with self._db:
            self._db.execute(
                "INSERT INTO study (id, name, spec_text, spec_hash, versions, created) "
                "VALUES (1, ?, ?, ?, ?, ?)",
                (
                    name,
                    spec_text,
                    spec_hash,
                    json.dumps(dict(versions), sort_keys=True),
                    time.time(),
                ),
            )
        return True

    # -- meta ------------------------------------------------------------------------------
    def meta(self, name: str) -> str | None:
        """The stored value of `name` in the meta table, or None."""
        row = self._db.execute("SELECT value FROM meta WHERE name = ?", (name,)).fetchone()
        return None if row is None else row["value"]

    def set_meta(self, name: str, value: str) -> None:
        """Store `value` under `name` (replacing an earlier one), in one transaction."""
        with self._db:
            self._db.execute(
                "INSERT OR REPLACE INTO meta (name, value) VALUES (?, ?)", (name, str(value))
            )

    # -- points ----------------------------------------------------------------------------
    def plan(self, points: Iterable[PlannedPoint]) -> None:
        """Insert planned points that are not in the store yet (existing rows are kept)."""
        rows = [
            (
                p.key,
                p.design_index,
                p.role,
                p.run_order,
                p.point_type,
                json.dumps(dict(p.coded), sort_keys=True),
                json.dumps(dict(p.natural), sort_keys=True),
                int(p.seed),
            )
            for p in points
        ]
        with self._db:
            self._db.executemany(
                "INSERT OR IGNORE INTO points (key, design_index, role, run_order, point_type, "
                "coded, natural, seed, status) VALUES (?, ?, ?, ?, ?, ?, ?, ?, 'pending')",
                rows,
            )

    def recover_interrupted(self) -> int:
        """Return points left 'running' by a killed runner to 'pending'; returns their count."""
        with self._db:
            cursor = self._db.execute(
                "UPDATE points SET status = 'pending', started = NULL, host = NULL "
                "WHERE status = 'running'"
            )
        return cursor.rowcount

    def keys(self, status: str | None = None, role: str | None = None) -> list[str]:
        """Point keys in design order, optionally filtered by status and role."""
        if status is not None:
            _check_status(status)
        query, args = _points_query("key", status=status, role=role)
        return [row["key"] for row in self._db.execute(query, args)]

    def point(self, key: str) -> dict:
        """One point row with JSON fields decoded."""
        row = self._db.execute("SELECT * FROM points WHERE key = ?", (key,)).fetchone()
        if row is None:
            raise KeyError(key)
        return _decode_point(row)

    def mark_running(self, key: str, host: str) -> None:
        with self._db:
            self._db.execute(
                "UPDATE points SET status = 'running', host = ?, started = ?, "
                "attempts = attempts + 1 WHERE key = ?",
                (host, time.time(), key),
            )

    def record_success(
        self,
        key: str,
        responses: Mapping[str, tuple[float, float | None]],
        result: Mapping,
        *,
        host: str,
        started: float,
        finished: float,
    ) -> None:
        """Commit a finished point and its responses in one transaction.

        `responses` maps a response name to (value, standard error or None).
        """
        with self._db:
            self._db.execute(
                "UPDATE points SET status = 'done', host = ?, started = ?, finished = ?, "
                "wall_time = ?, error = NULL, result = ? WHERE key = ?",
                (
                    host,
                    started,
                    finished,
                    finished - started,
                    json.dumps(_jsonable(result), sort_keys=True),
                    key,
                ),
            )
            self._db.execute("DELETE FROM responses WHERE key = ?", (key,))
            self._db.executemany(
                "INSERT INTO responses (key, name, value, stderr) VALUES (?, ?, ?, ?)",
                [
                    (key, name, _float_or_none(v), _float_or_none(se))
                    for name, (v, se) in responses.items()
                ],
            )

    def record_failure(
        self, key: str, error: str, *, final: bool, host: str, started: float, finished: float
    ) -> None:
        """Record a failed attempt: 'failed' when final, else back to 'pending' for a retry."""
        status = "failed" if final else "pending"
        with self._db:
            self._db.execute(
                "UPDATE points SET status = ?, host = ?, started = ?, finished = ?, "
                "wall_time = ?, error = ? WHERE key = ?",
                (status, host, started, finished, finished - started, error, key),
            )

    def progress(self) -> StoreProgress:
        counts = dict.fromkeys(STATUSES, 0)
        for row in self._db.execute("SELECT status, COUNT(*) AS n FROM points GROUP BY status"):
            counts[row["status"]] = row["n"]
        return StoreProgress(**counts)

    # -- tables ----------------------------------------------------------------------------
    def points_frame(self, role: str | None = "design") -> pd.DataFrame:
        """One row per point: bookkeeping columns, natural factor values and response values
        (`<name>` and `<name>_stderr`), read from one consistent snapshot. ``cpu_time`` (s) is
        the worker process's CPU time for the point as the runner measured it (None for
        results stored before it did)."""
        query, args = _points_query("*", role=role)
        with self._snapshot():
            point_rows = self._db.execute(query, args).fetchall()
            response_rows = self._db.execute(
                "SELECT key, name, value, stderr FROM responses"
            ).fetchall()
        responses: dict[str, dict] = {}
        for r in response_rows:
            responses.setdefault(r["key"], {}).update(
                {r["name"]: r["value"], f"{r['name']}_stderr": r["stderr"]}
            )
        records = []
        for row in point_rows:
            point = _decode_point(row)
            record = {
                k: point[k]
                for k in (
                    "key",
                    "role",
                    "design_index",
                    "run_order",
                    "point_type",
                    "seed",
                    "status",
                    "attempts",
                    "host",
                    "started",
                    "wall_time",
                    "error",
                )
            }
            result = point["result"] or {}
            record["steady"] = result.get("steady")
            record["cpu_time"] = result.get("cpu_time")
            record["warnings"] = "; ".join(result.get("warnings", []))
            record.update(point["natural"])
            record.update(responses.get(point["key"], {}))
            records.append(record)
        return pd.DataFrame.from_records(records)

    def wall_regions_frame(self, role: str | None = "design") -> pd.DataFrame:
        """The screw's loads per pitch and surface class of every finished point, one row per
        (point, pitch, surface): ``key``, ``role``, ``design_index`` and the columns of
        `solver._wall_regions.region_table` (area m2, torque N m, shear_power W, shear_intensity
        W/m2, ...). Empty when no stored result carries them (e.g. a non-DEM evaluator)."""
        query, args = _points_query("key, role, design_index, result", status="done", role=role)
        rows = []
        for row in self._db.execute(query, args):
            result = json.loads(row["result"]) if row["result"] else {}
            cells = (result.get("details") or {}).get("wall_regions") or []
            ids = {"key": row["key"], "role": row["role"], "design_index": row["design_index"]}
            rows.extend({**ids, **cell} for cell in cells)
        return pd.DataFrame.from_records(rows)

    @contextlib.contextmanager
    def _snapshot(self):
        """A read transaction: every SELECT inside sees the same committed state."""
        self._db.execute("BEGIN")
        try:
            yield
        finally:
            self._db.execute("COMMIT")


def _check_status(status: str) -> None:
    if status not in STATUSES:
        raise ValueError(f"status must be one of {', '.join(STATUSES)}, got {status!r}")


def _points_query(columns: str, *, status: str | None = None, role: str | None = None):
    """SELECT `columns` FROM points, filtered by status and role where given, in design
    order; returns (query, parameters)."""
    clauses, args = [], []
    for name, value in (("status", status), ("role", role)):
        if value is not None:
            clauses.append(f"{name} = ?")
            args.append(value)
    where = " WHERE " + " AND ".join(clauses) if clauses else ""
    return f"SELECT {columns} FROM points{where} ORDER BY role, design_index", tuple(args)


def _decode_point(row: sqlite3.Row) -> dict:
    out = dict(row)
    out["coded"] = json.loads(out["coded"])
    out["natural"] = json.loads(out["natural"])
    out["result"] = json.loads(out["result"]) if out["result"] else None
    return out


def _float_or_none(value) -> float | None:
    return None if value is None else float(value)


def _jsonable(value):
    """Convert numpy scalars/arrays and nested containers to JSON-safe values."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    return value
