"""The SQLite event database (granvid.store): schema versions, WAL, a concurrent writer and
readers, retention by age and size, and every bad path in one line with nothing lost."""

import multiprocessing as mp
import os
import sqlite3
import threading
import time

import pytest

from granvid.store import FRAMES_PER_EVENT, SCHEMA_VERSION, EventStore, StoreError


def _msg(i, kind="new", t=None, **kw):
    return {"type": kind, "id": f"r-{i}", "label": "sudden-change", "object_id": i,
            "class": "SuddChng", "ME": 0.5 + (i % 5) / 10, "box": [i, 2, 30, 40], "frame": 10 * i,
            "change_frame": 10 * i - 1, "start_frame": 10 * i, "video_time": i / 15,
            "captured_at": time.time() if t is None else t, **kw}  # fmt: skip


@pytest.fixture
def store(tmp_path):
    s = EventStore(tmp_path / "events.db")
    s.start_run("r", camera="porch", command="watch", source="0", size=(320, 240), fps=15.0)
    yield s
    s.close()


def test_schema_is_versioned_in_wal_mode(tmp_path, store):
    con = sqlite3.connect(tmp_path / "events.db")
    assert con.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert con.execute("PRAGMA auto_vacuum").fetchone()[0] == 2  # incremental
    con.close()
    store.close()
    EventStore(tmp_path / "events.db").close()  # reopening the same version changes nothing
    con = sqlite3.connect(tmp_path / "events.db")
    con.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    con.commit()
    con.close()
    with pytest.raises(StoreError, match="newer than this granvid"):
        EventStore(tmp_path / "events.db")
    with pytest.raises(StoreError, match="newer than this granvid"):
        EventStore(tmp_path / "events.db", readonly=True)


def test_one_row_per_event_new_update_end_and_its_frames(store):
    store.event(_msg(1), camera="porch", run_id="r", jpeg=b"snap")
    for k in range(12):  # more update frames than are kept
        store.event(_msg(1, "update", ME=0.9 if k == 3 else 0.6, frame=11 + k), camera="porch",
                    run_id="r", jpeg=b"u%d" % k)  # fmt: skip
    store.event(_msg(1, "end", frame=30), camera="porch", run_id="r")
    (e,) = store.events()
    assert (e["state"], e["end_frame"], e["start_frame"], e["top_me"]) == ("ended", 30, 10, 0.9)
    assert e["frames"] == FRAMES_PER_EVENT
    d = store.event_by_id("r-1")
    assert [f["kind"] for f in d["frame_ids"]][:2] == ["snapshot", "update"]
    assert store.snapshot("r-1") == b"snap"
    assert store.frame_jpeg(d["frame_ids"][1]["id"]) == b"u0"
    assert store.event_by_id("nope") is None and store.frame_jpeg(10**6) is None


def test_filters_and_run_end(store):
    t0 = time.time()
    for i in range(6):
        store.event(_msg(i, t=t0 + i, **({"class": "ContMov"} if i % 2 else {})),
                    camera="porch" if i < 4 else "yard", run_id="r")  # fmt: skip
    assert len(store.events()) == 6
    assert {e["id"] for e in store.events(camera="yard")} == {"r-4", "r-5"}
    assert {e["id"] for e in store.events(cls="ContMov")} == {"r-1", "r-3", "r-5"}
    assert [e["id"] for e in store.events(after=t0 + 3.5)] == ["r-5", "r-4"]  # newest first
    assert [e["id"] for e in store.events(before=t0 + 1)] == ["r-0"]
    assert store.events(label="nothing") == []
    store.live("porch", frame=99, jpeg=b"live", objects=[{"id": 1, "class": "ContMov"}])
    (cam,) = store.cameras()
    assert (cam["status"], cam["frame"], cam["has_frame"], cam["events"]) == ("online", 99, True, 4)
    assert store.camera_jpeg("porch")[0] == b"live" and store.camera_jpeg("nope") is None
    store.end_run("r", camera="porch", summary={"frames": 100}, at_frame=100)
    assert all(e["state"] == "ended" for e in store.events())
    assert store.cameras()[0]["status"] == "offline"
    assert store.runs()[0]["summary"] == {"frames": 100}


def _reader(path, stop_at, q):
    s = EventStore(path, readonly=True)
    seen, bad = 0, 0
    while True:
        rows = s.events(limit=10_000)
        for e in rows:  # a reader never sees an event without the snapshot written with it
            bad += e["frames"] != 1 or s.snapshot(e["id"]) is None
        seen = max(seen, len(rows))
        if seen >= stop_at:
            break
    q.put((seen, bad))
    s.close()


def test_a_concurrent_writer_and_readers(tmp_path):
    path = tmp_path / "events.db"
    w = EventStore(path)
    w.start_run("r", camera="porch", command="watch", source="0")
    n = 300
    q = mp.get_context("spawn").Queue()
    readers = [mp.get_context("spawn").Process(target=_reader, args=(path, n, q))
               for _ in range(2)]  # fmt: skip
    for p in readers:
        p.start()
    in_thread = []

    def thread_reader():
        r = EventStore(path, readonly=True)
        while r.count() < n:
            in_thread.append(r.count())
        r.close()

    t = threading.Thread(target=thread_reader)
    t.start()
    for i in range(n):
        w.event(_msg(i), camera="porch", run_id="r", jpeg=b"\xff\xd8jpeg%d" % i)
    t.join(60)
    results = [q.get(timeout=60) for _ in readers]
    for p in readers:
        p.join(30)
    assert results == [(n, 0), (n, 0)]
    assert in_thread == sorted(in_thread)  # counts only grow: no half-written transaction
    assert w.count() == n
    w.close()


def test_retention_by_age_and_by_size(tmp_path):
    path = tmp_path / "events.db"
    s = EventStore(path)
    s.start_run("r", camera="porch", command="watch", source="0")
    old = time.time() - 10 * 86400
    for i in range(40):
        s.event(_msg(i, t=old if i < 10 else None), camera="porch", run_id="r",
                jpeg=os.urandom(20_000))  # fmt: skip
        if i != 39:  # the last stays open: an open event is never pruned
            s.event(_msg(i, "end"), camera="porch", run_id="r")
    assert s.prune(max_age=5 * 86400) == 10
    assert s.count() == 30 and min(int(e["id"][2:]) for e in s.events()) == 10
    before = path.stat().st_size + (tmp_path / "events.db-wal").stat().st_size
    gone = s.prune(max_bytes=300_000)
    assert gone >= 15 and s.live_bytes() <= 300_000
    assert "r-39" in {e["id"] for e in s.events()}  # the newest (open) event kept
    after = path.stat().st_size + (tmp_path / "events.db-wal").stat().st_size
    assert after < before / 2  # the file gives its pages back
    s.close()
    with pytest.raises(Exception, match="max-age"):
        EventStore(path, max_age=0)


def test_bad_paths_fail_in_one_line_and_keep_what_is_stored(tmp_path, store):
    with pytest.raises(StoreError, match="does not exist"):
        EventStore(tmp_path / "no" / "events.db")
    junk = tmp_path / "junk.db"
    junk.write_bytes(b"this is not a database" * 100)
    with pytest.raises(StoreError, match="not a granvid event database"):
        EventStore(junk)
    with pytest.raises(StoreError, match="no such event database"):
        EventStore(tmp_path / "missing.db", readonly=True)
    # a full disk: cap the file at its current size, then write a big frame
    store.event(_msg(1), camera="porch", run_id="r", jpeg=b"kept")
    pages = store.con.execute("PRAGMA page_count").fetchone()[0]
    store.con.execute(f"PRAGMA max_page_count = {pages + 1}")
    with pytest.raises(StoreError, match="full") as e:
        store.event(_msg(2), camera="porch", run_id="r", jpeg=os.urandom(200_000))
    assert "\n" not in str(e.value)
    assert [x["id"] for x in store.events()] == ["r-1"] and store.snapshot("r-1") == b"kept"


def test_a_read_only_file_is_named(tmp_path, store):
    """SQLite's own read-only refusal (a file or folder without write permission, a read-only
    mount; as root, where permissions do not bind, the connection's query_only switch stands
    in) becomes one line naming the file, and the stored events stay."""
    store.event(_msg(1), camera="porch", run_id="r")
    store.con.execute("PRAGMA query_only = ON")
    with pytest.raises(StoreError, match="events.db: write failed: the file or its folder is read"):
        store.event(_msg(2), camera="porch", run_id="r")
    store.con.execute("PRAGMA query_only = OFF")
    assert [e["id"] for e in store.events()] == ["r-1"]


def test_a_read_only_connection_cannot_write(tmp_path, store):
    r = EventStore(tmp_path / "events.db", readonly=True)
    with pytest.raises(StoreError, match="read-only"):
        r.event(_msg(1), camera="porch", run_id="r")
    r.close()


def test_two_writers_take_turns(tmp_path):
    """Two watch processes on one file (two cameras): every write lands, none fails busy."""
    path = tmp_path / "events.db"
    stores = [EventStore(path) for _ in range(2)]
    for k, s in enumerate(stores):
        s.start_run(f"r{k}", camera=f"cam{k}", command="watch", source=str(k))
    errors = []

    def write(k):
        try:
            for i in range(200):
                m = _msg(i)
                m["id"] = f"r{k}-{i}"
                stores[k].event(m, camera=f"cam{k}", run_id=f"r{k}", jpeg=b"j")
        except Exception as e:  # noqa: BLE001 - recorded for the assertion
            errors.append(e)

    threads = [threading.Thread(target=write, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert errors == []
    assert stores[0].count() == 400
    assert {c["name"]: c["events"] for c in stores[0].cameras()} == {"cam0": 200, "cam1": 200}
    for s in stores:
        s.close()


def test_the_writer_applies_its_retention_by_itself(tmp_path, monkeypatch):
    import granvid.store as st

    s = EventStore(tmp_path / "events.db", max_age=3600.0)
    s.start_run("r", camera="porch", command="watch", source="0")
    for i in range(3):
        s.event(_msg(i, t=time.time() - 7200), camera="porch", run_id="r")
        s.event(_msg(i, "end"), camera="porch", run_id="r")
    assert s.count() == 3  # not yet: a pass runs at most once a minute
    monkeypatch.setattr(st, "PRUNE_EVERY", 0.0)
    s.event(_msg(9), camera="porch", run_id="r")
    assert [e["id"] for e in s.events()] == ["r-9"] and s.pruned == 3
    s.close()


def test_writers_opening_a_new_file_together_migrate_it_once(tmp_path):
    """``watch --db`` and ``serve --db`` started together on a file that does not exist yet:
    the second writer finds the schema made by the first inside its write lock."""
    path = tmp_path / "events.db"
    errors, stores = [], []
    barrier = threading.Barrier(4)

    def open_one():
        try:
            barrier.wait(10)
            stores.append(EventStore(path))
        except Exception as e:  # noqa: BLE001 - recorded for the assertion
            errors.append(e)

    threads = [threading.Thread(target=open_one) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    assert errors == [] and len(stores) == 4
    con = sqlite3.connect(path)
    assert con.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    con.close()
    for s in stores:
        s.close()
