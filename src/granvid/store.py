"""The event database: events, their frames, track summaries and live camera frames in one
embedded SQLite file (``watch --db``, ``analyze --db``; read by ``granvid serve``).

Frigate's habits: **one row per event**, created by its ``new`` message, updated by ``update``
(box, class, ME, latest frame) and closed by ``end`` (``end_frame``, ``end_time``); the
snapshot and up to :data:`FRAMES_PER_EVENT` annotated frames per event (its "clip") are JPEG
blobs in ``frames``. ``cameras`` holds one row per camera: its source, state and — for the
dashboard — the latest annotated frame and the objects on it. ``runs`` holds each ``watch`` /
``analyze`` run with its ``summary.json``; ``tracks`` each run's track summaries.

* **Versioned schema**: ``PRAGMA user_version`` is :data:`SCHEMA_VERSION`; an older file is
  migrated in place (:data:`_MIGRATIONS`), a file of a newer granvid is refused in one line.
* **Concurrency**: WAL journal, so readers (the dashboard, ``sqlite3`` in a shell) never block
  the writer nor see a half-written event; every write is one short transaction; a
  ``busy_timeout`` makes a second writer wait instead of failing. :meth:`EventStore.reader`
  opens a read-only connection (``mode=ro``), one per thread.
* **Retention**: :meth:`EventStore.prune` deletes the oldest ended events (with their frames)
  older than ``max_age`` seconds and/or until the live data fit in ``max_bytes``; the file gives
  the pages back (``auto_vacuum=INCREMENTAL``). The writer prunes by itself every
  :data:`PRUNE_EVERY` seconds when a retention is set.
* **Bad paths**: a missing folder, a read-only file or folder, a full disk, a file that is not
  a database: :class:`StoreError` with one line naming the file; a failed write rolls back that
  write only — what is stored stays.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from granvid.errors import GranvidError, ParameterError

__all__ = ["EventStore", "StoreError", "SCHEMA_VERSION"]

#: the schema this granvid writes (``PRAGMA user_version``)
SCHEMA_VERSION = 1
#: annotated frames kept per event: the snapshot (``new``) and the frames of its updates
FRAMES_PER_EVENT = 8
#: seconds between two automatic retention passes of a writer
PRUNE_EVERY = 60.0

_SCHEMA_V1 = """
CREATE TABLE runs(
  id TEXT PRIMARY KEY, camera TEXT NOT NULL, command TEXT NOT NULL, source TEXT,
  started_at REAL NOT NULL, ended_at REAL, summary TEXT);
CREATE TABLE cameras(
  name TEXT PRIMARY KEY, source TEXT, run_id TEXT, status TEXT NOT NULL,
  width INTEGER, height INTEGER, fps REAL, updated_at REAL, frame INTEGER,
  objects TEXT, jpeg BLOB);
CREATE TABLE events(
  id TEXT PRIMARY KEY, run_id TEXT NOT NULL, camera TEXT NOT NULL, label TEXT NOT NULL,
  object_id INTEGER, class TEXT, me REAL, top_me REAL, box TEXT,
  start_frame INTEGER, change_frame INTEGER, frame INTEGER, end_frame INTEGER,
  video_time REAL, start_time REAL NOT NULL, end_time REAL, updated_at REAL NOT NULL,
  frames INTEGER NOT NULL DEFAULT 0);
CREATE INDEX events_by_time ON events(start_time);
CREATE INDEX events_by_camera ON events(camera, start_time);
CREATE TABLE frames(
  id INTEGER PRIMARY KEY, event_id TEXT NOT NULL REFERENCES events(id) ON DELETE CASCADE,
  frame INTEGER, kind TEXT NOT NULL, created_at REAL NOT NULL, jpeg BLOB NOT NULL);
CREATE INDEX frames_by_event ON frames(event_id);
CREATE TABLE tracks(
  run_id TEXT NOT NULL, camera TEXT NOT NULL, track_id INTEGER NOT NULL,
  first_frame INTEGER, last_frame INTEGER, frames INTEGER, class TEXT, mean_k REAL,
  PRIMARY KEY(run_id, track_id));
"""

#: schema version -> the script that brings a file from the version before it to this one
_MIGRATIONS: dict[int, str] = {1: _SCHEMA_V1}


class StoreError(GranvidError):
    """The event database cannot be opened, read or written (names the file and why)."""


def _why(e: sqlite3.Error) -> str:
    text = str(e)
    if "readonly" in text or "read-only" in text:
        return "the file or its folder is read-only"
    if "disk is full" in text or "disk I/O" in text:
        return f"{text} (is the disk full?)"
    if "not a database" in text:
        return "not a granvid event database (not SQLite)"
    return text


def _connect(uri: str, *, timeout: float) -> sqlite3.Connection:
    con = sqlite3.connect(uri, uri=True, timeout=timeout, check_same_thread=False,
                          isolation_level=None)  # fmt: skip
    con.row_factory = sqlite3.Row
    con.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
    return con


def _wal(con: sqlite3.Connection, timeout: float) -> str:
    """Switch ``con``'s file to WAL and return the journal mode. The switch needs the file to
    itself, and SQLite answers "locked" at once (no busy handler) while another connection
    opening the same new file holds it: retried until ``timeout``."""
    import time

    deadline = time.monotonic() + timeout
    while True:
        try:
            return con.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        except sqlite3.OperationalError as e:
            if "locked" not in str(e) or time.monotonic() > deadline:
                raise
            time.sleep(0.02)


class EventStore:
    """One writer (or reader, ``readonly``) of the event database at ``path``; see the module
    docstring. ``max_age`` (s) / ``max_bytes``: the retention the writer applies by itself.

    >>> import tempfile, os
    >>> s = EventStore(os.path.join(tempfile.mkdtemp(), "events.db"))
    >>> s.start_run("r1", camera="porch", command="watch", source="0")
    >>> s.event({"type": "new", "id": "r1-0", "label": "sudden-change", "object_id": 3,
    ...          "class": "SuddChng", "ME": 0.8, "box": [1, 2, 3, 4], "frame": 7,
    ...          "change_frame": 6, "start_frame": 7, "video_time": 0.5, "captured_at": 10.0},
    ...         camera="porch", run_id="r1", jpeg=b"\\xff\\xd8")
    >>> [(e["id"], e["camera"], e["frames"], e["end_frame"]) for e in s.events()]
    [('r1-0', 'porch', 1, None)]
    >>> s.close()
    """

    def __init__(
        self,
        path: str | Path,
        *,
        readonly: bool = False,
        max_age: float | None = None,
        max_bytes: int | None = None,
        timeout: float = 5.0,
    ) -> None:
        if max_age is not None and not max_age > 0:
            raise ParameterError(f"--db-max-age must be > 0 days, got {max_age}")
        if max_bytes is not None and not max_bytes > 0:
            raise ParameterError(f"--db-max-mb must be > 0, got {max_bytes}")
        self.path = Path(path)
        self.readonly, self.max_age, self.max_bytes = readonly, max_age, max_bytes
        self.timeout = timeout
        self._lock = threading.Lock()
        self._local = threading.local()
        self._last_prune = time.monotonic()
        self._pruning = False
        self.pruned = 0
        if readonly:
            if not self.path.is_file():
                raise StoreError(f"{self.path}: no such event database")
            self.con = self._open_ro()
            self._check_version(self.con, upgrade=False)
            return
        if not self.path.parent.is_dir():
            raise StoreError(f"{self.path}: folder {self.path.parent} does not exist")
        try:
            self.con = _connect(f"file:{self.path}?mode=rwc", timeout=timeout)
            self.con.execute("PRAGMA foreign_keys = ON")
            self._check_version(self.con, upgrade=True)
            mode = _wal(self.con, timeout)
            if mode.lower() != "wal":
                raise sqlite3.OperationalError(f"cannot use WAL journal here ({mode})")
            self.con.execute("PRAGMA synchronous = NORMAL")
        except sqlite3.Error as e:
            raise StoreError(f"{self.path}: cannot open the event database: {_why(e)}") from None

    # -- connections ---------------------------------------------------------------------------
    def _open_ro(self) -> sqlite3.Connection:
        try:
            return _connect(f"file:{self.path}?mode=ro", timeout=self.timeout)
        except sqlite3.Error as e:
            raise StoreError(f"{self.path}: cannot read the event database: {_why(e)}") from None

    def reader(self) -> sqlite3.Connection:
        """A read-only connection for the calling thread (made once per thread)."""
        con = getattr(self._local, "con", None)
        if con is None:
            con = self._local.con = self._open_ro()
        return con

    def _check_version(self, con: sqlite3.Connection, *, upgrade: bool) -> None:
        try:
            v = con.execute("PRAGMA user_version").fetchone()[0]
            if v > SCHEMA_VERSION:
                raise StoreError(
                    f"{self.path}: event database schema {v} is newer than this granvid's "
                    f"({SCHEMA_VERSION}); upgrade granvid"
                )
            if v < SCHEMA_VERSION and not upgrade:
                raise StoreError(
                    f"{self.path}: event database schema {v} is older than "
                    f"{SCHEMA_VERSION}; open it once with a writer (watch/analyze --db)"
                )
            if v == SCHEMA_VERSION or not upgrade:
                return
            with self._lock:
                if v == 0 and not con.execute("SELECT 1 FROM sqlite_master").fetchone():
                    con.execute("PRAGMA auto_vacuum = INCREMENTAL")  # only before any table
                con.execute("BEGIN IMMEDIATE")
                try:
                    # again inside the write lock: another writer may have migrated meanwhile
                    v = con.execute("PRAGMA user_version").fetchone()[0]
                    for version in range(v + 1, SCHEMA_VERSION + 1):
                        for stmt in _MIGRATIONS[version].split(";"):  # one transaction
                            if stmt.strip():
                                con.execute(stmt)
                    con.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
                    con.execute("COMMIT")
                except BaseException:
                    con.execute("ROLLBACK")
                    raise
        except sqlite3.Error as e:
            raise StoreError(f"{self.path}: {_why(e)}") from None

    def _write(self, sql: str | Iterable[tuple[str, tuple]], params: tuple = ()) -> None:
        """One transaction (a statement, or a list of (sql, params)); rolled back on failure."""
        if self.readonly:
            raise StoreError(f"{self.path}: opened read-only")
        stmts = [(sql, params)] if isinstance(sql, str) else list(sql)
        with self._lock:
            try:
                self.con.execute("BEGIN IMMEDIATE")
                try:
                    for s, p in stmts:
                        self.con.execute(s, p)
                    self.con.execute("COMMIT")
                except BaseException:
                    if self.con.in_transaction:
                        self.con.execute("ROLLBACK")
                    raise
            except sqlite3.Error as e:
                raise StoreError(f"{self.path}: write failed: {_why(e)}") from None
        due = time.monotonic() - self._last_prune > PRUNE_EVERY
        if (self.max_age or self.max_bytes) and due and not self._pruning:
            self.prune()

    # -- writing -------------------------------------------------------------------------------
    def start_run(
        self,
        run_id: str,
        *,
        camera: str,
        command: str,
        source: str,
        size: tuple[int, int] | None = None,
        fps: float | None = None,
    ) -> None:
        """Record a run and put its camera online."""
        now = time.time()
        w, h = size or (None, None)
        self._write([
            ("INSERT OR REPLACE INTO runs(id, camera, command, source, started_at) "
             "VALUES (?, ?, ?, ?, ?)", (run_id, camera, command, source, now)),
            ("INSERT INTO cameras(name, source, run_id, status, width, height, fps, updated_at) "
             "VALUES (?, ?, ?, 'online', ?, ?, ?, ?) ON CONFLICT(name) DO UPDATE SET "
             "source=excluded.source, run_id=excluded.run_id, status='online', "
             "width=excluded.width, height=excluded.height, fps=excluded.fps, "
             "updated_at=excluded.updated_at",
             (camera, source, run_id, w, h, fps, now)),
        ])  # fmt: skip

    def end_run(self, run_id: str, *, camera: str, summary: Mapping[str, Any] | None = None,
                at_frame: int | None = None) -> None:  # fmt: skip
        """Close a run: its summary stored, its events still open ended at ``at_frame``, its
        camera offline."""
        now = time.time()
        self._write([
            ("UPDATE runs SET ended_at=?, summary=? WHERE id=?",
             (now, None if summary is None else json.dumps(summary, default=str), run_id)),
            ("UPDATE events SET end_time=?, end_frame=COALESCE(?, frame), updated_at=? "
             "WHERE run_id=? AND end_time IS NULL", (now, at_frame, now, run_id)),
            ("UPDATE cameras SET status='offline', updated_at=? WHERE name=? AND run_id=?",
             (now, camera, run_id)),
        ])  # fmt: skip

    def event(self, m: Mapping[str, Any], *, camera: str, run_id: str,
              jpeg: bytes | None = None) -> None:  # fmt: skip
        """Store one event message (:func:`granvid.iot.runner.event_message`'s keys): ``new``
        inserts the event, ``update`` refreshes it, ``end`` closes it; ``jpeg`` is kept as one
        of the event's frames (at most :data:`FRAMES_PER_EVENT`)."""
        now = time.time()
        at = float(m.get("captured_at") or now)
        box = None if m.get("box") is None else json.dumps(m["box"])
        me = m.get("ME")
        kind = m["type"]
        if kind not in ("new", "update", "end"):
            raise ParameterError(f"event type must be new, update or end, got {kind!r}")
        stmts: list[tuple[str, tuple]] = []
        if kind == "new":
            stmts.append((
                "INSERT OR IGNORE INTO events(id, run_id, camera, label, object_id, class, me, "
                "top_me, box, start_frame, change_frame, frame, video_time, start_time, "
                "updated_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (m["id"], run_id, camera, m.get("label") or "event", m.get("object_id"),
                 m.get("class"), me, me, box, m.get("start_frame"), m.get("change_frame"),
                 m.get("frame"), m.get("video_time"), at, now),
            ))  # fmt: skip
        elif kind == "update":
            stmts.append((
                "UPDATE events SET class=COALESCE(?, class), me=COALESCE(?, me), "
                "top_me=MAX(COALESCE(top_me, 0), COALESCE(?, 0)), box=COALESCE(?, box), "
                "frame=?, updated_at=? WHERE id=?",
                (m.get("class"), me, me, box, m.get("frame"), now, m["id"]),
            ))  # fmt: skip
        else:
            stmts.append((
                "UPDATE events SET end_frame=?, end_time=?, frame=?, updated_at=? WHERE id=?",
                (m.get("frame"), at, m.get("frame"), now, m["id"]),
            ))  # fmt: skip
        if jpeg is not None:
            stmts += self._frame_stmts(m["id"], m.get("frame"), "snapshot" if kind == "new"
                                       else kind, jpeg)  # fmt: skip
        self._write(stmts)

    @staticmethod
    def _frame_stmts(event_id: str, frame: int | None, kind: str, jpeg: bytes) -> list:
        return [
            ("INSERT INTO frames(event_id, frame, kind, created_at, jpeg) "
             "SELECT ?, ?, ?, ?, ? WHERE (SELECT frames FROM events WHERE id=?) < ?",
             (event_id, frame, kind, time.time(), jpeg, event_id, FRAMES_PER_EVENT)),
            ("UPDATE events SET frames=(SELECT COUNT(*) FROM frames WHERE event_id=?) "
             "WHERE id=?", (event_id, event_id)),
        ]  # fmt: skip

    def add_frame(self, event_id: str, frame: int | None, jpeg: bytes, kind: str = "clip") -> None:
        """Keep one more annotated frame of an event (its clip; at most
        :data:`FRAMES_PER_EVENT` in all, the rest ignored)."""
        self._write(self._frame_stmts(event_id, frame, kind, jpeg))

    def live(self, camera: str, *, frame: int, jpeg: bytes | None, objects: list[dict]) -> None:
        """The camera's latest annotated frame and the objects on it (the dashboard's view)."""
        self._write(
            "UPDATE cameras SET frame=?, jpeg=COALESCE(?, jpeg), objects=?, updated_at=? "
            "WHERE name=?",
            (frame, jpeg, json.dumps(objects, default=float), time.time(), camera),
        )

    def tracks(self, run_id: str, camera: str, rows: Iterable[Mapping[str, Any]]) -> None:
        """Store a run's track summaries (``track_id``, ``first_frame``, ``last_frame``,
        ``frames``, ``class``, ``mean_k``)."""
        self._write([
            ("INSERT OR REPLACE INTO tracks(run_id, camera, track_id, first_frame, last_frame, "
             "frames, class, mean_k) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
             (run_id, camera, r["track_id"], r.get("first_frame"), r.get("last_frame"),
              r.get("frames"), r.get("class"), r.get("mean_k")))
            for r in rows
        ])  # fmt: skip

    def prune(self, *, max_age: float | None = None, max_bytes: int | None = None) -> int:
        """Apply the retention (the store's own unless given): delete ended events started more
        than ``max_age`` seconds ago, then the oldest ended events (and runs' finished tracks
        of no camera left) until the live pages fit ``max_bytes``. Returns the events deleted."""
        max_age = self.max_age if max_age is None else max_age
        max_bytes = self.max_bytes if max_bytes is None else max_bytes
        self._pruning = True
        try:
            gone = self._prune(max_age, max_bytes)
        finally:
            self._pruning = False
            self._last_prune = time.monotonic()
        self.pruned += gone
        return gone

    def _prune(self, max_age: float | None, max_bytes: int | None) -> int:
        gone = 0
        if max_age:
            before = self.count()
            self._write("DELETE FROM events WHERE end_time IS NOT NULL AND start_time < ?",
                        (time.time() - max_age,))  # fmt: skip
            gone += before - self.count()
        if max_bytes:
            while self.live_bytes() > max_bytes:
                ids = [r[0] for r in self.con.execute(
                    "SELECT id FROM events WHERE end_time IS NOT NULL ORDER BY start_time "
                    "LIMIT 16")]  # fmt: skip
                if not ids:
                    break
                marks = ",".join("?" * len(ids))
                self._write(f"DELETE FROM events WHERE id IN ({marks})", tuple(ids))
                gone += len(ids)
        if gone:
            with self._lock:
                try:
                    # executescript steps the pragma to its end (execute frees one page)
                    self.con.executescript("PRAGMA incremental_vacuum;")
                    self.con.execute("PRAGMA wal_checkpoint(TRUNCATE)")
                except sqlite3.Error as e:
                    raise StoreError(f"{self.path}: {_why(e)}") from None
        return gone

    # -- reading -------------------------------------------------------------------------------
    def live_bytes(self) -> int:
        """Bytes of the pages in use (the file less its free pages)."""
        c = self.con
        page = c.execute("PRAGMA page_size").fetchone()[0]
        used = (
            c.execute("PRAGMA page_count").fetchone()[0]
            - c.execute("PRAGMA freelist_count").fetchone()[0]
        )
        return int(page * used)

    def count(self) -> int:
        return int(self.reader().execute("SELECT COUNT(*) FROM events").fetchone()[0])

    def events(
        self,
        *,
        camera: str | None = None,
        label: str | None = None,
        cls: str | None = None,
        after: float | None = None,
        before: float | None = None,
        updated_after: float | None = None,
        limit: int = 100,
    ) -> list[dict[str, Any]]:
        """Events, newest first, filtered by camera, label, class and start time."""
        where, args = [], []
        for col, v in (("camera", camera), ("label", label), ("class", cls)):
            if v:
                where.append(f"{col} = ?")
                args.append(v)
        for col, op, v in (("start_time", ">=", after), ("start_time", "<", before),
                           ("updated_at", ">", updated_after)):  # fmt: skip
            if v is not None:
                where.append(f"{col} {op} ?")
                args.append(float(v))
        sql = "SELECT * FROM events" + (" WHERE " + " AND ".join(where) if where else "")
        rows = self.reader().execute(sql + " ORDER BY start_time DESC, id DESC LIMIT ?",
                                   (*args, int(limit))).fetchall()  # fmt: skip
        return [_event_row(r) for r in rows]

    def event_by_id(self, event_id: str) -> dict[str, Any] | None:
        r = self.reader().execute("SELECT * FROM events WHERE id=?", (event_id,)).fetchone()
        if r is None:
            return None
        e = _event_row(r)
        e["frame_ids"] = [
            dict(x) for x in self.reader().execute(
                "SELECT id, frame, kind, created_at FROM frames WHERE event_id=? ORDER BY id",
                (event_id,))
        ]  # fmt: skip
        return e

    def frame_jpeg(self, frame_id: int) -> bytes | None:
        r = self.reader().execute("SELECT jpeg FROM frames WHERE id=?", (frame_id,)).fetchone()
        return None if r is None else bytes(r[0])

    def snapshot(self, event_id: str) -> bytes | None:
        r = self.reader().execute("SELECT jpeg FROM frames WHERE event_id=? ORDER BY id LIMIT 1",
                                (event_id,)).fetchone()  # fmt: skip
        return None if r is None else bytes(r[0])

    def cameras(self) -> list[dict[str, Any]]:
        rows = (
            self.reader()
            .execute(
                "SELECT name, source, run_id, status, width, height, fps, updated_at, frame, "
                "objects, jpeg IS NOT NULL AS has_frame, "
                "(SELECT COUNT(*) FROM events e WHERE e.camera = c.name) AS events "
                "FROM cameras c ORDER BY name"
            )
            .fetchall()
        )
        out = []
        for r in rows:
            d = dict(r)
            d["objects"] = json.loads(d["objects"]) if d["objects"] else []
            d["has_frame"] = bool(d["has_frame"])
            out.append(d)
        return out

    def camera_jpeg(self, camera: str) -> tuple[bytes | None, float | None] | None:
        """(latest annotated JPEG, when) of ``camera``; None for an unknown camera."""
        r = self.reader().execute("SELECT jpeg, updated_at FROM cameras WHERE name=?",
                                (camera,)).fetchone()  # fmt: skip
        if r is None:
            return None
        return (None if r[0] is None else bytes(r[0])), r[1]

    def runs(self, limit: int = 100) -> list[dict[str, Any]]:
        rows = self.reader().execute("SELECT * FROM runs ORDER BY started_at DESC LIMIT ?",
                                   (int(limit),)).fetchall()  # fmt: skip
        out = []
        for r in rows:
            d = dict(r)
            d["summary"] = json.loads(d["summary"]) if d["summary"] else None
            out.append(d)
        return out

    def track_rows(self, run_id: str) -> list[dict[str, Any]]:
        return [dict(r) for r in self.reader().execute(
            "SELECT * FROM tracks WHERE run_id=? ORDER BY track_id", (run_id,))]  # fmt: skip

    def close(self) -> None:
        with self._lock:
            if self.con is not None:
                self.con.close()
                self.con = None  # type: ignore[assignment]
        con = getattr(self._local, "con", None)
        if con is not None:
            con.close()
            self._local.con = None


def _event_row(r: sqlite3.Row) -> dict[str, Any]:
    d = dict(r)
    d["box"] = json.loads(d["box"]) if d["box"] else None
    d["state"] = "ended" if d["end_time"] is not None else "open"
    return d
