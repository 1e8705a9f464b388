"""The results database: every run and every design that beat the threshold (SQLite, WAL).

Writes are short transactions on a WAL database with a busy timeout, so several runs can write
one file at once. Designs are buffered in memory and committed at least every
``flush_every_s`` seconds and when the run ends, so a run killed with SIGKILL loses at most that
window and never anything already stored. A run is identified by its key (stage, template hash,
method, seed, budget); starting the same command again resumes the newest unfinished run with
that key: its stored designs become the optimizer's starting points and its used time and
evaluations count against the budget.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import sqlite3
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from ..errors import CadgenError
from ..outdir import pid_alive

SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY,
    run_key TEXT NOT NULL,
    stage TEXT NOT NULL,
    template_name TEXT NOT NULL,
    template_hash TEXT NOT NULL,
    method TEXT NOT NULL,
    seed INTEGER NOT NULL,
    budget_s REAL,
    max_evals INTEGER,
    versions TEXT NOT NULL,
    started_at TEXT NOT NULL,
    ended_at TEXT,
    status TEXT NOT NULL,
    pid INTEGER,
    heartbeat REAL,
    elapsed_s REAL NOT NULL DEFAULT 0,
    nfev INTEGER NOT NULL DEFAULT 0,
    best_value REAL
);
CREATE INDEX IF NOT EXISTS runs_key ON runs(run_key);
CREATE TABLE IF NOT EXISTS designs (
    id INTEGER PRIMARY KEY,
    run_id INTEGER NOT NULL REFERENCES runs(id),
    nfev INTEGER NOT NULL,
    wall_s REAL NOT NULL,
    value REAL NOT NULL,
    params TEXT NOT NULL,
    terms TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS designs_value ON designs(value);
CREATE INDEX IF NOT EXISTS designs_run ON designs(run_id, value);
"""


def versions() -> dict[str, str]:
    """Versions that produced a result (provenance)."""
    from importlib import metadata

    out = {"python": platform.python_version()}
    for pkg in ("cadgen", "numpy", "scipy"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "unknown"
    return out


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


@dataclass(frozen=True)
class StoredDesign:
    run_id: int
    value: float
    params: dict[str, float]
    terms: list[Any]
    nfev: int
    template_name: str
    method: str
    seed: int


class ResultsDB:
    """A connection to one results database file."""

    def __init__(self, path: str | Path, *, timeout_s: float = 30.0):
        self.path = Path(path)
        if self.path.is_dir():
            raise CadgenError(f"--db = {str(path)!r}: is a folder; name a database file")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise CadgenError(f"--db = {str(path)!r}: cannot create its folder ({exc.strerror or exc})") from None
        try:
            self.conn = sqlite3.connect(str(self.path), timeout=timeout_s, isolation_level=None)
            self.conn.execute("PRAGMA journal_mode=WAL")
            self.conn.execute("PRAGMA synchronous=NORMAL")
            self.conn.execute(f"PRAGMA busy_timeout={int(timeout_s * 1000)}")
            self.conn.executescript(SCHEMA)
        except sqlite3.DatabaseError as exc:
            raise CadgenError(f"--db = {str(path)!r}: not a usable results database ({exc})") from None

    def close(self) -> None:
        self.conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ---- runs ------------------------------------------------------------------------------
    @staticmethod
    def run_key(stage: str, template_hash: str, method: str, seed: int,
                budget_s: float | None, max_evals: int | None) -> str:
        text = json.dumps([stage, template_hash, method, seed, budget_s, max_evals])
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def open_run(self, *, stage: str, template_name: str, template_hash: str, method: str,
                 seed: int, budget_s: float | None, max_evals: int | None) -> tuple[int, bool]:
        """Resume the newest unfinished run with the same key (whose process is gone), or start one.

        Returns (run_id, resumed).
        """
        key = self.run_key(stage, template_hash, method, seed, budget_s, max_evals)
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            rows = self.conn.execute(
                "SELECT id, pid FROM runs WHERE run_key = ? AND status != 'done' ORDER BY id DESC",
                (key,)).fetchall()
            for run_id, pid in rows:
                if pid != os.getpid() and pid_alive(pid):
                    continue  # another live process owns that run
                self.conn.execute("UPDATE runs SET status='running', pid=?, heartbeat=? WHERE id=?",
                                  (os.getpid(), time.time(), run_id))
                self.conn.execute("COMMIT")
                return run_id, True
            cur = self.conn.execute(
                "INSERT INTO runs (run_key, stage, template_name, template_hash, method, seed, budget_s,"
                " max_evals, versions, started_at, status, pid, heartbeat)"
                " VALUES (?,?,?,?,?,?,?,?,?,?, 'running', ?, ?)",
                (key, stage, template_name, template_hash, method, seed, budget_s, max_evals,
                 json.dumps(versions(), sort_keys=True), _now(), os.getpid(), time.time()))
            self.conn.execute("COMMIT")
            return int(cur.lastrowid), False
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise

    def run_progress(self, run_id: int) -> tuple[float, int]:
        """(elapsed_s, nfev) already spent by a run."""
        row = self.conn.execute("SELECT elapsed_s, nfev FROM runs WHERE id=?", (run_id,)).fetchone()
        return float(row[0]), int(row[1])

    def update_run(self, run_id: int, *, elapsed_s: float, nfev: int, best_value: float | None,
                   status: str | None = None) -> None:
        sets = "elapsed_s=?, nfev=?, best_value=?, heartbeat=?"
        args: list[Any] = [elapsed_s, nfev, best_value, time.time()]
        if status is not None:
            sets += ", status=?"
            args.append(status)
            if status == "done":
                sets += ", ended_at=?"
                args.append(_now())
        self.conn.execute(f"UPDATE runs SET {sets} WHERE id=?", (*args, run_id))

    # ---- designs ---------------------------------------------------------------------------
    def add_designs(self, run_id: int, rows: list[tuple[int, float, float, dict, list]]) -> None:
        """Store (nfev, wall_s, value, params, terms) rows in one transaction."""
        if not rows:
            return
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            self.conn.executemany(
                "INSERT INTO designs (run_id, nfev, wall_s, value, params, terms) VALUES (?,?,?,?,?,?)",
                [(run_id, n, w, v, json.dumps(p), json.dumps(t)) for n, w, v, p, t in rows])
            self.conn.execute("COMMIT")
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise

    def designs(self, *, run_id: int | None = None, stage: str | None = None,
                limit: int = 10) -> list[StoredDesign]:
        """Best stored designs first (of one run, or of every run of a stage)."""
        sql = ("SELECT d.run_id, d.value, d.params, d.terms, d.nfev, r.template_name, r.method, r.seed"
               " FROM designs d JOIN runs r ON r.id = d.run_id")
        where, args = [], []
        if run_id is not None:
            where.append("d.run_id = ?")
            args.append(run_id)
        if stage is not None:
            where.append("r.stage = ?")
            args.append(stage)
        if where:
            sql += " WHERE " + " AND ".join(where)
        sql += " ORDER BY d.value ASC, d.id ASC LIMIT ?"
        args.append(limit)
        return [StoredDesign(r[0], r[1], json.loads(r[2]), json.loads(r[3]), r[4], r[5], r[6], r[7])
                for r in self.conn.execute(sql, args)]

    def count_designs(self, run_id: int | None = None) -> int:
        if run_id is None:
            return int(self.conn.execute("SELECT COUNT(*) FROM designs").fetchone()[0])
        return int(self.conn.execute("SELECT COUNT(*) FROM designs WHERE run_id=?", (run_id,)).fetchone()[0])


class RunRecorder:
    """Buffers a run's improving designs and commits them to the database in small batches."""

    def __init__(self, db: ResultsDB, run_id: int, describe, *, threshold: float = float("inf"),
                 flush_every_s: float = 0.5, offset_s: float = 0.0, offset_nfev: int = 0):
        self.db = db
        self.run_id = run_id
        self.describe = describe  # x -> (params dict, terms list)
        self.threshold = threshold
        self.flush_every_s = flush_every_s
        self.offset_s = offset_s
        self.offset_nfev = offset_nfev
        self.buffer: list[tuple[int, float, float, dict, list]] = []
        self.best: float | None = None
        self.nfev = 0
        self.wall_s = 0.0
        self._last_flush = time.perf_counter()

    def on_improve(self, x, value: float, nfev: int, elapsed_s: float) -> None:
        """Record a new best found after ``nfev`` evaluations and ``elapsed_s`` seconds of this
        session (the run's earlier sessions are added as offsets)."""
        self.nfev, self.wall_s = max(self.nfev, nfev), max(self.wall_s, elapsed_s)
        if value < self.threshold:
            params, terms = self.describe(x)
            self.buffer.append((self.offset_nfev + nfev, self.offset_s + elapsed_s,
                                float(value), params, terms))
        self.best = value if self.best is None else min(self.best, value)
        if time.perf_counter() - self._last_flush >= self.flush_every_s:
            self.flush()

    def on_progress(self, best: float, nfev: int, elapsed_s: float) -> None:
        self.nfev, self.wall_s = nfev, elapsed_s
        if time.perf_counter() - self._last_flush >= self.flush_every_s:
            self.flush()

    def flush(self, status: str | None = None) -> None:
        self.db.add_designs(self.run_id, self.buffer)
        self.buffer = []
        self.db.update_run(self.run_id, elapsed_s=self.offset_s + self.wall_s,
                           nfev=self.offset_nfev + self.nfev, best_value=self.best, status=status)
        self._last_flush = time.perf_counter()
