"""The event database's write rate and the dashboard's latency from an event to the page.

    .venv/bin/python benchmarks/dashboard_latency.py [--events 2000] [--page-events 30]

1. **Write rate** (``granvid.store.EventStore``, one writer, WAL, synchronous=NORMAL, a fresh
   file in a temporary folder): the ``new`` messages of ``--events`` events without a picture,
   then with a 320×240 annotated-frame JPEG as their snapshot (what ``watch --db`` stores), the
   ``update`` messages, and the live-frame refresh (``live``: a JPEG and the objects), each as
   operations per second and ms per operation; with a second process reading the events all
   the time, as the dashboard does.
2. **Event → page latency**: the dashboard served by a real uvicorn (``BackgroundServer``) and
   open in headless Chromium (Debian ``chromium`` + ``chromium-driver``); ``--page-events``
   events are written into the database one by one at random moments (0.3–1.2 s apart) and for
   each the time from the write (``time.time()`` just before it) to the moment the page shows
   its row (the page stamps every row with the ``Date.now()`` at which it first drew it; both
   clocks are this machine's). Prints p50 / p95 / max (goal < 1 s).

Run it on an idle machine; nothing here is asserted (``tests/serve`` tests the behaviour).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import random
import shutil
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from granvid.store import EventStore


def _jpeg(seed: int) -> bytes:
    """The JPEG of an annotated 320×240 frame of a synthetic scene (what watch stores)."""
    from granvid.io.writers import annotate
    from granvid.synth import make_scene

    img = make_scene("multi", frames=2, seed=seed).render(1)[0]
    img = annotate(img, [], frame_index=1, label="EVENT")
    return cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR))[1].tobytes()


def _msg(i: int, kind: str = "new") -> dict:
    return {"type": kind, "id": f"b-{i}", "label": "sudden-change", "object_id": i % 50,
            "class": "SuddChng", "ME": 0.9, "box": [10.0, 20.0, 30.0, 40.0], "frame": i,
            "change_frame": i - 1, "start_frame": i, "video_time": i / 15.0,
            "captured_at": time.time()}  # fmt: skip


def _reader(path: str, stop: mp.Event) -> None:
    s = EventStore(path, readonly=True)
    while not stop.is_set():
        s.events(limit=200)
        s.cameras()


def write_rate(n: int) -> None:
    jpeg = _jpeg(0)
    with tempfile.TemporaryDirectory() as tmp:
        path = str(Path(tmp) / "events.db")
        s = EventStore(path)
        s.start_run("b", camera="bench", command="bench", source="bench")
        stop = mp.Event()
        reader = mp.Process(target=_reader, args=(path, stop))
        reader.start()
        rows = []

        def timed(name: str, fn, count: int) -> None:  # noqa: ANN001
            t0 = time.perf_counter()
            for i in range(count):
                fn(i)
            dt = time.perf_counter() - t0
            rows.append((name, count / dt, 1000 * dt / count))

        timed("new event, no picture", lambda i: s.event(_msg(i), camera="bench", run_id="b"), n)
        timed("new event + 320×240 JPEG snapshot",
              lambda i: s.event(_msg(n + i), camera="bench", run_id="b", jpeg=jpeg), n)  # fmt: skip
        timed("update event", lambda i: s.event(_msg(i, "update"), camera="bench", run_id="b"), n)
        objs = [{"id": k, "class": "ContMov", "ME": 0.2, "box": [1, 2, 3, 4]} for k in range(5)]
        timed("live frame (JPEG + 5 objects)",
              lambda i: s.live("bench", frame=i, jpeg=jpeg, objects=objs), n)  # fmt: skip
        stop.set()
        reader.join()
        size = Path(path).stat().st_size + Path(path + "-wal").stat().st_size
        s.close()
    print(f"event database write rate ({n} operations each, JPEG {len(jpeg) / 1000:.1f} kB, "
          "a reader process polling beside it)\n")  # fmt: skip
    print("| operation | per second | ms each |")
    print("|---|---:|---:|")
    for name, rate, ms in rows:
        print(f"| {name} | {rate:,.0f} | {ms:.3f} |")
    print(f"\nfile + WAL after the run: {size / 2**20:.1f} MiB\n")


def page_latency(k: int) -> None:
    chromium, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if not (chromium and driver):
        print("latency: Debian chromium + chromium-driver are not installed; skipped")
        return
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    from granvid.serve import BackgroundServer

    jpeg = _jpeg(1)
    rng = random.Random(0)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "events.db"
        s = EventStore(path)
        s.start_run("b", camera="bench", command="bench", source="bench")
        server = BackgroundServer(path, port=0).start()
        opts = webdriver.ChromeOptions()
        opts.binary_location = chromium
        for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1280,900"):
            opts.add_argument(a)
        b = webdriver.Chrome(service=Service(driver), options=opts)
        try:
            b.get(server.url + "#events")
            time.sleep(1.0)
            written = {}
            for i in range(k):
                time.sleep(rng.uniform(0.3, 1.2))
                written[f"b-{i}"] = time.time()
                s.event(_msg(i), camera="bench", run_id="b", jpeg=jpeg)
            time.sleep(2.0)
            seen = b.execute_script(
                "return [...document.querySelectorAll('#events tbody tr')].map("
                "r => [r.dataset.id, Number(r.dataset.seenAt)])"
            )
        finally:
            b.quit()
            server.stop()
            s.close()
    lat = np.array([t - written[i] for i, t in seen if i in written])
    print(f"event -> page latency, {len(lat)} of {k} events seen (page polls every 0.5 s):")
    print(f"p50 {np.percentile(lat, 50) * 1000:.0f} ms, p95 {np.percentile(lat, 95) * 1000:.0f} "
          f"ms, max {lat.max() * 1000:.0f} ms (goal < 1000 ms)")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--events", type=int, default=2000)
    ap.add_argument("--page-events", type=int, default=30)
    args = ap.parse_args()
    write_rate(args.events)
    page_latency(args.page_events)


if __name__ == "__main__":
    main()
