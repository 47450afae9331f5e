"""The result store: one SQLite file (standard library), safe against crashes and concurrent use.

- WAL journal and a busy timeout, so several ``rsm run`` processes can share one store.
- One ``BEGIN IMMEDIATE`` transaction per finished run: a run is either fully recorded or not
  at all, whatever happens to the process afterwards.
- ``runs``: one row per run key with its inputs, parameters, fidelity, solver version, status,
  reason, responses, wall time, counters (``attempts``: finished attempts; ``solves``: attempts
  that ended in a reusable result, 1 in a healthy store) and the force-time history.
- ``attempts``: one row per finished attempt (who, when, status): the audit trail.
- ``claims``: which process is solving which run right now, so two processes on one store do
  not solve the same run twice. A claim is stale when its lease has expired or, on the same
  host, when its process is gone (after a crash a rerun does not have to wait for the lease).
- ``PRAGMA user_version`` holds the schema version. Version 2 added ``runs.outcome`` (what became
  of the pick: detached, stalk_broken, no_separation, or '' when unknown), version 3
  ``runs.outputs_json`` (the solver's outputs by the names it declares; ``force_N`` and ``time_s``
  keep their own columns too); an older store is upgraded in place on opening (the columns are
  added; its old rows read outcome '' and their outputs from ``force_N`` and ``time_s``).
- An existing file is first inspected read-only (``check_store_file``): only an empty database or
  a store of a schema version this code can write (the current one, or version 1, which it upgrades) is opened for writing, so a file that is refused (another
  program's database, a newer store, not SQLite at all) is left exactly as it was, journal mode
  and user_version included (a -wal/-shm pair the read-only look created is removed again).
"""
from __future__ import annotations

import json
import os
import socket
import sqlite3
import time
import uuid
import zlib
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path

from ..errors import RsmInputError

SCHEMA_VERSION = 3
UPGRADABLE_VERSIONS = (1, 2, SCHEMA_VERSION)  # versions opened for writing (older ones are upgraded in place)
# columns added since version 1, with their declarations, and (old version, table) -> what its upgrade adds
_ADDED_COLUMNS = {"outcome": "TEXT NOT NULL DEFAULT ''", "outputs_json": "TEXT"}
_ADDED_SINCE = {(1, "runs"): {"outcome", "outputs_json"}, (2, "runs"): {"outputs_json"}}
_LEGACY_OUTPUTS = ("force_N", "time_s")  # the outputs of a row written before outputs_json existed
REUSABLE = ("ok", "no_separation", "no_load")  # deterministic outcomes: never solved again
RETRYABLE = ("failed", "timeout")               # attempted again by --retries and by a rerun
LEASE_S = 60.0

_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    run_key        TEXT PRIMARY KEY,
    inputs_json    TEXT NOT NULL,
    params_json    TEXT NOT NULL,
    fidelity       TEXT NOT NULL,
    solver         TEXT NOT NULL,
    solver_version TEXT NOT NULL,
    status         TEXT NOT NULL,
    reason         TEXT NOT NULL DEFAULT '',
    outcome        TEXT NOT NULL DEFAULT '',
    force_N        REAL,
    time_s         REAL,
    outputs_json   TEXT,
    wall_s         REAL,
    attempts       INTEGER NOT NULL DEFAULT 0,
    solves         INTEGER NOT NULL DEFAULT 0,
    history        BLOB,
    energies_json  TEXT,
    info_json      TEXT,
    worker         TEXT,
    created_at     REAL NOT NULL,
    updated_at     REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS attempts (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    run_key     TEXT NOT NULL,
    status      TEXT NOT NULL,
    reason      TEXT NOT NULL DEFAULT '',
    wall_s      REAL,
    owner       TEXT NOT NULL,
    worker      TEXT,
    finished_at REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS attempts_by_key ON attempts(run_key);
CREATE TABLE IF NOT EXISTS claims (
    run_key    TEXT PRIMARY KEY,
    owner      TEXT NOT NULL,
    host       TEXT NOT NULL,
    pid        INTEGER NOT NULL,
    expires_at REAL NOT NULL
);
"""

_COLUMNS = ("run_key", "inputs_json", "params_json", "fidelity", "solver", "solver_version", "status",
            "reason", "outcome", "force_N", "time_s", "outputs_json", "wall_s", "attempts", "solves", "worker", "created_at", "updated_at")


@dataclass(frozen=True)
class RunMeta:
    """What identifies a run (all but the key are stored for people reading the store)."""

    run_key: str
    inputs_json: str
    params_json: str
    fidelity: str
    solver: str
    solver_version: str


def encode_history(result: dict) -> bytes | None:
    hist = {k: result.get(k) or [] for k in ("t_s", "force_history_N", "torque_history_Nmm")}
    if not any(hist.values()):
        return None
    return zlib.compress(json.dumps(hist, separators=(",", ":")).encode())


def decode_history(blob: bytes | None) -> dict:
    """``{"t_s": [...], "force_history_N": [...], "torque_history_Nmm": [...]}`` (empty lists if none)."""
    if not blob:
        return {"t_s": [], "force_history_N": [], "torque_history_Nmm": []}
    return json.loads(zlib.decompress(blob))


SQLITE_MAGIC = b"SQLite format 3\x00"
_OPEN_HERE: dict[str, int] = {}  # real path -> stores this process has open on it (any thread)


def _expected_columns() -> dict[str, set[str]]:
    """Table -> columns of this schema version, from the schema itself (never out of step)."""
    db = sqlite3.connect(":memory:")
    try:
        db.executescript(_SCHEMA)
        tables = [r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table' "
                                           "AND name NOT LIKE 'sqlite_%'")]
        return {t: {r[1] for r in db.execute(f"PRAGMA table_info({t})")} for t in tables}
    finally:
        db.close()


def check_store_file(path: str | Path) -> None:
    """Raise a one-line RsmInputError unless ``path`` is absent, empty, an empty SQLite database or
    a run store of a version in UPGRADABLE_VERSIONS. Reads only: nothing of a refused file is changed."""
    path = Path(path)
    if path.is_dir():
        raise RsmInputError(f"store {path} is a folder, not a file")
    if not path.exists():
        return
    try:
        with path.open("rb") as fh:
            head = fh.read(len(SQLITE_MAGIC))
    except OSError as exc:
        raise RsmInputError(f"cannot read store {path}: {exc.strerror or exc}") from None
    if not head:
        return
    if head != SQLITE_MAGIC:
        raise RsmInputError(f"cannot open store {path}: it is not an SQLite file, so not an rsm run "
                            f"store; give --store another path")
    # Read-only, not immutable: an immutable connection takes no locks, and closing it would drop the
    # POSIX locks this process's other connections hold on the file. A read-only connection to a WAL
    # database creates its -wal and -shm files; those we created are removed again if we refuse it.
    sidecars = [path.with_name(path.name + suffix) for suffix in ("-wal", "-shm")]
    existed = {p: p.exists() for p in sidecars}
    try:
        _refuse_unless_ours(path)
    except RsmInputError:
        for p, was in existed.items():
            if not was and p.exists():
                with suppress(OSError):
                    p.unlink()
        raise


def _refuse_unless_ours(path: Path) -> None:
    from urllib.parse import quote
    try:
        db = sqlite3.connect(f"file:{quote(str(path.resolve()))}?mode=ro", uri=True, timeout=60)
        try:
            version = db.execute("PRAGMA user_version").fetchone()[0]
            tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table' "
                                                "AND name NOT LIKE 'sqlite_%'")}
            objects = db.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
            columns = {t: {r[1] for r in db.execute(f"PRAGMA table_info({_quote_name(t)})")} for t in tables}
        finally:
            db.close()
    except sqlite3.DatabaseError as exc:
        raise RsmInputError(f"cannot open store {path}: {str(exc).splitlines()[0]}") from None
    if version > SCHEMA_VERSION:
        raise RsmInputError(f"store {path} has schema version {version}; this rsm knows {SCHEMA_VERSION} "
                            f"(upgrade rsm)")
    if version == 0 and objects == 0:
        return  # an empty database: ours to set up
    if version not in UPGRADABLE_VERSIONS:
        shown = ", ".join(sorted(tables)[:5]) or "no tables"
        raise RsmInputError(f"store {path} is not an rsm run store (SQLite schema version {version}, "
                            f"tables: {shown}); give --store another path")
    for table, wanted in _expected_columns().items():
        if table not in columns:
            raise RsmInputError(f"store {path} is not an rsm run store: it has no table {table}")
        missing = sorted(wanted - columns[table] - _ADDED_SINCE.get((version, table), set()))
        if missing:
            raise RsmInputError(f"store {path} is not an rsm run store: table {table} lacks "
                                f"column{'s' if len(missing) > 1 else ''} {', '.join(missing)}")


def _quote_name(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class RunStore:
    """An open store. Use from one thread; open another ``RunStore`` for another thread."""

    def __init__(self, path: str | Path, timeout_s: float = 60.0):
        self.path = Path(path)
        self._key = os.path.realpath(self.path)
        if not _OPEN_HERE.get(self._key):
            # Read-only look first: a refused file stays exactly as it was. Not when this process has
            # the store open already: closing that look would release this process's POSIX locks on
            # the file (they are per process), and SQLite would then delete the WAL under the open one.
            check_store_file(self.path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._db = sqlite3.connect(str(self.path), timeout=timeout_s, isolation_level=None)
            self._db.row_factory = sqlite3.Row
            self._db.execute(f"PRAGMA busy_timeout = {int(timeout_s * 1000)}")
            mode = self._db.execute("PRAGMA journal_mode = WAL").fetchone()[0]
            self._db.execute("PRAGMA synchronous = FULL")  # a recorded run survives a power cut
            with self._write():
                version = self._db.execute("PRAGMA user_version").fetchone()[0]
                if version > SCHEMA_VERSION:
                    raise RsmInputError(f"store {self.path} has schema version {version}; this rsm "
                                        f"knows {SCHEMA_VERSION} (upgrade rsm)")
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        self._db.execute(statement)
                columns = {r["name"] for r in self._db.execute("PRAGMA table_info(runs)")}
                for name, declaration in _ADDED_COLUMNS.items():  # an older store: same rows
                    if name not in columns:
                        self._db.execute(f"ALTER TABLE runs ADD COLUMN {name} {declaration}")
                if version < SCHEMA_VERSION:
                    self._db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        except sqlite3.DatabaseError as exc:
            raise RsmInputError(f"cannot open store {self.path}: {exc}") from None
        except OSError as exc:
            raise RsmInputError(f"cannot open store {self.path}: {exc.strerror or exc}") from None
        if str(mode).lower() != "wal":
            self._db.close()
            raise RsmInputError(f"store {self.path}: the file system does not support SQLite's WAL mode")
        _OPEN_HERE[self._key] = _OPEN_HERE.get(self._key, 0) + 1
        self._open = True
        self.owner = f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:8]}"

    def close(self) -> None:
        if getattr(self, "_open", False):
            self._open = False
            _OPEN_HERE[self._key] -= 1
        self._db.close()

    @contextmanager
    def _write(self):
        """One write transaction, taken immediately so concurrent writers queue instead of deadlocking."""
        try:  # BEGIN and COMMIT inside: a Ctrl-C can land in either, and must not leave it open
            self._db.execute("BEGIN IMMEDIATE")
            yield
            self._db.execute("COMMIT")
        except BaseException:
            if self._db.in_transaction:
                self._db.execute("ROLLBACK")
            raise

    # ---------------------------------------------------------------- reading
    @staticmethod
    def _row(row) -> dict:
        """A runs row as a dict, with ``outputs`` (output name -> value) decoded."""
        out = dict(row)
        text = out.pop("outputs_json")
        out["outputs"] = json.loads(text) if text else {n: out[n] for n in _LEGACY_OUTPUTS if out[n] is not None}
        return out

    def get(self, run_key: str) -> dict | None:
        row = self._db.execute(f"SELECT {', '.join(_COLUMNS)} FROM runs WHERE run_key = ?", (run_key,)).fetchone()
        return self._row(row) if row else None

    def get_many(self, keys) -> dict:
        keys = list(dict.fromkeys(keys))
        out = {}
        for i in range(0, len(keys), 500):
            chunk = keys[i:i + 500]
            rows = self._db.execute(f"SELECT {', '.join(_COLUMNS)} FROM runs WHERE run_key IN "
                                    f"({','.join('?' * len(chunk))})", chunk).fetchall()
            out.update({r["run_key"]: self._row(r) for r in rows})
        return out

    def history(self, run_key: str) -> dict:
        row = self._db.execute("SELECT history FROM runs WHERE run_key = ?", (run_key,)).fetchone()
        return decode_history(row["history"] if row else None)

    def info(self, run_key: str) -> dict:
        """The solver's ``info`` of a run (steps, peak time, displacements, ...); {} if none."""
        row = self._db.execute("SELECT info_json FROM runs WHERE run_key = ?", (run_key,)).fetchone()
        return json.loads(row["info_json"]) if row and row["info_json"] else {}

    def attempts(self, run_key: str | None = None) -> list[dict]:
        sql, args = "SELECT * FROM attempts", ()
        if run_key is not None:
            sql, args = sql + " WHERE run_key = ?", (run_key,)
        return [dict(r) for r in self._db.execute(sql + " ORDER BY id", args).fetchall()]

    def all_runs(self) -> list[dict]:
        return [self._row(r) for r in self._db.execute(f"SELECT {', '.join(_COLUMNS)} FROM runs ORDER BY created_at")]

    # ---------------------------------------------------------------- claims
    def _claim_is_live(self, claim) -> bool:
        if claim["owner"] == self.owner:
            return True
        if claim["host"] == socket.gethostname() and not _pid_alive(int(claim["pid"])):
            return False
        return claim["expires_at"] > time.time()

    def claim(self, run_key: str, lease_s: float = LEASE_S) -> str:
        """Try to take ``run_key``: ``"claimed"``, ``"done"`` (someone recorded a reusable result)
        or ``"busy"`` (another live process is solving it)."""
        with self._write():
            row = self._db.execute("SELECT status FROM runs WHERE run_key = ?", (run_key,)).fetchone()
            if row is not None and row["status"] in REUSABLE:
                return "done"
            claim = self._db.execute("SELECT * FROM claims WHERE run_key = ?", (run_key,)).fetchone()
            if claim is not None and self._claim_is_live(claim) and claim["owner"] != self.owner:
                return "busy"
            self._db.execute("INSERT OR REPLACE INTO claims (run_key, owner, host, pid, expires_at) "
                             "VALUES (?, ?, ?, ?, ?)",
                             (run_key, self.owner, socket.gethostname(), os.getpid(), time.time() + lease_s))
            return "claimed"

    def claim_is_free(self, run_key: str) -> bool:
        claim = self._db.execute("SELECT * FROM claims WHERE run_key = ?", (run_key,)).fetchone()
        return claim is None or not self._claim_is_live(claim)

    def heartbeat(self, lease_s: float = LEASE_S) -> None:
        with self._write():
            self._db.execute("UPDATE claims SET expires_at = ? WHERE owner = ?", (time.time() + lease_s, self.owner))

    def release(self, owner: str | None = None) -> None:
        with self._write():
            self._db.execute("DELETE FROM claims WHERE owner = ?", (owner or self.owner,))

    # ---------------------------------------------------------------- writing
    def record(self, meta: RunMeta, result: dict, keep_claim: bool = False) -> dict:
        """Record one finished attempt in one transaction and return the run's row.

        A reusable result already in the store is never replaced: a second reusable result
        only counts as another solve, and a failure is only logged as an attempt.
        """
        now = time.time()
        status = result["status"]
        reusable = status in REUSABLE
        with self._write():
            old = self._db.execute("SELECT status, created_at FROM runs WHERE run_key = ?",
                                   (meta.run_key,)).fetchone()
            self._db.execute(
                "INSERT INTO attempts (run_key, status, reason, wall_s, owner, worker, finished_at) "
                "VALUES (?, ?, ?, ?, ?, ?, ?)",
                (meta.run_key, status, result.get("reason", ""), result.get("wall_s"), self.owner,
                 result.get("worker"), now))
            if old is not None and old["status"] in REUSABLE:
                self._db.execute("UPDATE runs SET attempts = attempts + 1, solves = solves + ? WHERE run_key = ?",
                                 (int(reusable), meta.run_key))
            else:
                outputs = dict(result.get("outputs") or {})
                values = (meta.run_key, meta.inputs_json, meta.params_json, meta.fidelity, meta.solver,
                          meta.solver_version, status, result.get("reason", ""), result.get("outcome") or "",
                          outputs.get("force_N"), outputs.get("time_s"), json.dumps(outputs),
                          result.get("wall_s"), int(reusable), encode_history(result),
                          json.dumps(result.get("energies_Nmm") or {}), json.dumps(result.get("info") or {}),
                          result.get("worker"), now, now)
                self._db.execute(
                    "INSERT INTO runs (run_key, inputs_json, params_json, fidelity, solver, solver_version, "
                    "status, reason, outcome, force_N, time_s, outputs_json, wall_s, attempts, solves, history, "
                    "energies_json, info_json, worker, created_at, updated_at) "
                    "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 1, ?, ?, ?, ?, ?, ?, ?) "
                    "ON CONFLICT(run_key) DO UPDATE SET status = excluded.status, reason = excluded.reason, "
                    "outcome = excluded.outcome, "
                    "force_N = excluded.force_N, time_s = excluded.time_s, outputs_json = excluded.outputs_json, "
                    "wall_s = excluded.wall_s, "
                    "attempts = runs.attempts + 1, solves = runs.solves + excluded.solves, "
                    "history = excluded.history, energies_json = excluded.energies_json, "
                    "info_json = excluded.info_json, worker = excluded.worker, updated_at = excluded.updated_at",
                    values)
            if not keep_claim:
                self._db.execute("DELETE FROM claims WHERE run_key = ? AND owner = ?", (meta.run_key, self.owner))
        return self.get(meta.run_key)
