"""granvid serve: a real uvicorn on a free loopback port, driven by a real headless Chromium
(Debian ``chromium`` + ``chromium-driver``, installed by ``make test``) through Selenium; the
JSON API, the token, the CLI's bad input."""

import json
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import cv2
import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.iot import DBSink, LiveRunner, WatchConfig
from granvid.serve import BackgroundServer, check_bind
from granvid.store import EventStore
from granvid.synth import make_scene

ROOT = Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT / "out" / "test-artifacts"


def _jpeg(color):
    img = np.zeros((120, 160, 3), np.uint8)
    img[:] = color
    return cv2.imencode(".jpg", img)[1].tobytes()


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """A replayed sudden-change scene (camera ``porch``, through the live runner and the
    database sink), a second camera ``yard`` with two events, a results folder with an
    analysis; the dashboard on a background uvicorn."""
    from granvid.synth.overlay import write_videos

    d = tmp_path_factory.mktemp("dash")
    scene = make_scene("sudden-change", frames=120, seed=0)
    scene.write(d / "scene")
    write_videos(scene, d / "scene")
    db = d / "events.db"
    cfg = WatchConfig(str(d / "scene" / "video.mp4"), speed=4.0, every_frame=True, camera="porch")
    res = LiveRunner(cfg, [DBSink(db, camera="porch", live_interval=0.0)]).run()
    s = EventStore(db)
    s.start_run("yard-run", camera="yard", command="watch", source="rtsp://yard/1")
    t = time.time()
    for i in range(2):
        m = {"type": "new", "id": f"yard-run-{i}", "label": "sudden-change", "object_id": i,
             "class": "SuddChng", "ME": 0.95, "box": [10, 10, 20, 20], "frame": 5 + i,
             "change_frame": 4 + i, "start_frame": 5 + i, "video_time": None,
             "captured_at": t + i}  # fmt: skip
        s.event(m, camera="yard", run_id="yard-run", jpeg=_jpeg((0, 120, 0)))
    s.live("yard", frame=7, jpeg=_jpeg((0, 0, 200)), objects=[{"id": 1, "class": "RndMov"}])
    results = d / "results"
    (results / "a").mkdir(parents=True)
    (results / "a" / "summary.json").write_text(json.dumps(
        {"command": "analyze", "source": "a.mp4", "frames": 10, "tracks": 2, "events": 1,
         "files": {"report": "report.html"}}))  # fmt: skip
    (results / "a" / "report.html").write_text("<html><body>the report</body></html>")
    server = BackgroundServer(db, results, port=0).start()
    yield {"url": server.url, "db": db, "store": s, "porch_events": res["events"]}
    server.stop()
    s.close()


def _get(url, headers=None):
    req = urllib.request.Request(url, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, r.headers.get("content-type"), r.read(), r.headers
    except urllib.error.HTTPError as e:
        return e.code, e.headers.get("content-type"), e.read(), e.headers


@pytest.fixture(scope="module")
def browser():
    chromium, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if not (chromium and driver):
        pytest.skip("Debian chromium + chromium-driver are not installed (make test installs them)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1280,900"):  # fmt: skip
        opts.add_argument(a)
    b = webdriver.Chrome(service=Service(driver), options=opts)
    yield b
    b.quit()


def _until(cond, timeout=30.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            v = cond()
            if v:
                return v
        except Exception:  # noqa: BLE001 - an element not rendered yet
            pass
        time.sleep(0.05)
    raise AssertionError("the page did not get there in time")


def test_the_dashboard_in_a_real_browser(served, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    b, url, store = browser, served["url"], served["store"]
    total = served["porch_events"] + 2
    assert served["porch_events"] >= 1
    b.get(url + "#events")
    rows = lambda: b.find_elements(By.CSS_SELECTOR, "#events tbody tr")  # noqa: E731
    _until(lambda: len(rows()) == total)
    ids = {r.get_attribute("data-id") for r in rows()}
    assert ids == {e["id"] for e in store.events()}
    # a snapshot image loads
    _until(lambda: b.execute_script(
        "const i = document.querySelector('#events tbody img'); return i && i.complete && "
        "i.naturalWidth > 0"))  # fmt: skip
    # the camera filter works
    _until(lambda: "yard" in [o.text for o in Select(b.find_element(By.ID, "f-camera")).options])
    Select(b.find_element(By.ID, "f-camera")).select_by_value("yard")
    _until(
        lambda: len(rows()) == 2 and {r.get_attribute("data-camera") for r in rows()} == {"yard"}
    )
    Select(b.find_element(By.ID, "f-camera")).select_by_value("")
    _until(lambda: len(rows()) == total)
    # an event's frames
    porch_row = next(r for r in rows() if r.get_attribute("data-camera") == "porch")
    porch_row.click()
    _until(lambda: b.execute_script(
        "const i = document.querySelector('#event-detail img'); return i && i.complete && "
        "i.naturalWidth > 0"))  # fmt: skip
    assert "sudden-change" in b.find_element(By.ID, "event-detail").text
    # a new event shows up on the open page without a reload
    store.event({"type": "new", "id": "yard-run-9", "label": "sudden-change", "object_id": 9,
                 "class": "SuddChng", "ME": 0.9, "box": [1, 1, 5, 5], "frame": 50,
                 "change_frame": 49, "start_frame": 50, "captured_at": time.time()},
                camera="yard", run_id="yard-run", jpeg=_jpeg((200, 0, 0)))  # fmt: skip
    _until(lambda: "yard-run-9" in {r.get_attribute("data-id") for r in rows()})
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    shot = ARTIFACTS / "dashboard-events.png"
    assert b.save_screenshot(str(shot)) and shot.read_bytes()[:4] == b"\x89PNG"
    # cameras: both, with their latest frame and current objects
    b.get(url + "#cameras")
    for cam in ("porch", "yard"):
        _until(lambda cam=cam: b.execute_script(
            f"const i = document.querySelector('.camera[data-camera=\"{cam}\"] img.live');"
            " return i && i.complete && i.naturalWidth > 0"))  # fmt: skip
    yard = b.find_element(By.CSS_SELECTOR, '.camera[data-camera="yard"]').text
    assert "RndMov" in yard and "online" in yard
    b.save_screenshot(str(ARTIFACTS / "dashboard-cameras.png"))
    # results: the analysis with its report
    b.get(url + "#results")
    link = _until(lambda: b.find_element(By.CSS_SELECTOR, "#results-table a[href$='report.html']"))
    link.click()
    b.switch_to.window(b.window_handles[-1])
    _until(lambda: "the report" in b.page_source)
    b.close()
    b.switch_to.window(b.window_handles[0])


def test_the_json_api_and_its_errors(served):
    url = served["url"]
    code, kind, body, _ = _get(url + "api/events?camera=yard")
    assert code == 200 and kind == "application/json"
    assert {e["camera"] for e in json.loads(body)} == {"yard"}
    code, _, body, _ = _get(url + "api/cameras")
    assert {c["name"] for c in json.loads(body)} == {"porch", "yard"}
    for path, needle in (("api/cameras/nope", "no camera 'nope'"),
                         ("api/cameras/nope/latest.jpg", "no camera 'nope'"),
                         ("api/events/nope", "no event 'nope'"),
                         ("api/events/nope/snapshot.jpg", "no event 'nope'"),
                         ("api/frames/999999.jpg", "no frame 999999")):  # fmt: skip
        code, kind, body, _ = _get(url + path)
        assert code == 404 and kind == "application/json" and needle in json.loads(body)["detail"]
    code, kind, body, _ = _get(url + "api/events?limit=0")
    assert code == 422 and kind == "application/json" and b"Traceback" not in body
    code, kind, body, _ = _get(url + "api/cameras/yard/latest.jpg")
    assert code == 200 and kind == "image/jpeg" and body[:2] == b"\xff\xd8"
    code, _, body, _ = _get(url + "api/results")
    assert [r["folder"] for r in json.loads(body)["results"]] == ["a"]
    code, _, _, _ = _get(url + "results/../../etc/passwd")
    assert code == 404


def test_mjpeg_stream_sends_jpeg_parts(served):
    with urllib.request.urlopen(served["url"] + "api/cameras/yard/stream.mjpeg", timeout=10) as r:
        assert r.headers["content-type"].startswith("multipart/x-mixed-replace")
        head = r.read(200)
    assert head.startswith(b"--frame\r\nContent-Type: image/jpeg") and b"\xff\xd8" in head


def test_a_token_guards_every_request(tmp_path):
    EventStore(tmp_path / "e.db").close()
    with pytest.raises(ParameterError, match="opens the dashboard to the network"):
        check_bind("0.0.0.0", 8000, None)
    with pytest.raises(ParameterError, match="at least 8"):
        check_bind("127.0.0.1", 8000, "short")
    assert check_bind("::1", 8000, None) is None
    server = BackgroundServer(tmp_path / "e.db", port=0, token="s3cret-token").start()
    try:
        code, kind, body, _ = _get(server.url + "api/events")
        assert code == 401 and "token" in json.loads(body)["detail"]
        assert _get(server.url + "api/events", {"Authorization": "Bearer nope-nope"})[0] == 401
        code, _, body, _ = _get(server.url + "api/events",
                                {"Authorization": "Bearer s3cret-token"})  # fmt: skip
        assert code == 200 and json.loads(body) == []
        code, _, _, headers = _get(server.url + "?token=s3cret-token")
        assert code == 200 and "granvid_token=s3cret-token" in headers["set-cookie"]
        cookie = {"Cookie": "granvid_token=s3cret-token"}
        assert _get(server.url + "api/cameras", cookie)[0] == 200
    finally:
        server.stop()


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_serve_cli_starts_stops_and_refuses_bad_input(tmp_path):
    cli = [sys.executable, "-m", "granvid", "serve"]
    r = subprocess.run(cli, capture_output=True, text=True)
    assert r.returncode == 2 and "needs --db FILE and/or --results DIR" in r.stderr
    r = subprocess.run([*cli, "--db", str(tmp_path / "e.db"), "--host", "0.0.0.0"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and "token" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([*cli, "--db", str(tmp_path / "no" / "e.db")], capture_output=True,
                       text=True)  # fmt: skip
    assert r.returncode == 1 and "does not exist" in r.stderr
    (tmp_path / "junk.db").write_bytes(b"not sqlite" * 200)
    r = subprocess.run([*cli, "--db", str(tmp_path / "junk.db")], capture_output=True, text=True)
    assert r.returncode == 1 and "not a granvid event database" in r.stderr
    port = _free_port()
    p = subprocess.Popen([*cli, "--db", str(tmp_path / "e.db"), "--port", str(port)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        _until(lambda: _get(f"http://127.0.0.1:{port}/api/health")[0] == 200, 60)
        assert (tmp_path / "e.db").is_file()  # created empty so the page works before watch
        busy = subprocess.run([*cli, "--db", str(tmp_path / "e.db"), "--port", str(port)],
                              capture_output=True, text=True)  # fmt: skip
        assert busy.returncode == 1 and f"cannot listen on 127.0.0.1:{port}" in busy.stderr
    finally:
        p.send_signal(signal.SIGTERM)
        out, err = p.communicate(timeout=30)
    assert p.returncode == 0 and "Traceback" not in err


def test_watch_serve_and_analyze_db_share_one_database(served, tmp_path):
    """``granvid watch --db F --serve`` shows its camera live on its own dashboard while it
    runs; ``granvid analyze --db F`` adds an archive run (events, snapshots, tracks) to the
    same file."""
    video = Path(served["db"]).parent / "scene" / "video.mp4"
    db = tmp_path / "ev.db"
    port = _free_port()
    p = subprocess.Popen(
        [sys.executable, "-m", "granvid", "watch", str(video), "--db", str(db), "--camera",
         "porch", "--serve", "--serve-port", str(port), "--speed", "1", "--every-frame"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:

        def live():
            code, _, body, _ = _get(f"http://127.0.0.1:{port}/api/cameras/porch")
            return code == 200 and json.loads(body)["status"] == "online" and json.loads(
                body)["has_frame"]  # fmt: skip

        _until(live, 120)
        code, kind, body, _ = _get(f"http://127.0.0.1:{port}/api/cameras/porch/latest.jpg")
        assert code == 200 and body[:2] == b"\xff\xd8"
        out, err = p.communicate(timeout=300)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, err
    assert f"dashboard on http://127.0.0.1:{port}/" in out
    r = subprocess.run([sys.executable, "-m", "granvid", "analyze", str(video), "--db", str(db),
                        "--camera", "archive", "--no-video", "-o", str(tmp_path / "a")],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    s = EventStore(db, readonly=True)
    runs = {x["camera"]: x for x in s.runs()}
    assert set(runs) == {"porch", "archive"}
    assert runs["archive"]["command"] == "analyze" and runs["archive"]["summary"]["frames"] == 120
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["files"]["db"] == str(db) and summary["db_run"] == runs["archive"]["id"]
    archive = s.events(camera="archive")
    labels = [e["label"] for e in archive]  # analyze classes its tracks: objects come and go
    assert labels.count("sudden-change") == summary["events"] >= 1
    assert labels.count("object") == summary["object_events"]["new"] >= 1  # one row per object
    assert all(s.snapshot(e["id"])[:2] == b"\xff\xd8" for e in archive)
    tracks = s.track_rows(runs["archive"]["id"])
    assert len(tracks) == summary["tracks"] and all(t["frames"] > 0 for t in tracks)
    s.close()


def test_a_database_that_breaks_while_served_is_a_503_not_a_traceback(tmp_path):
    import sqlite3

    EventStore(tmp_path / "e.db").close()
    server = BackgroundServer(tmp_path / "e.db", port=0).start()
    try:
        assert _get(server.url + "api/events")[0] == 200
        con = sqlite3.connect(tmp_path / "e.db")
        con.execute("DROP TABLE frames")
        con.execute("DROP TABLE events")
        con.commit()
        con.close()
        code, kind, body, _ = _get(server.url + "api/events")
        assert code == 503 and kind == "application/json"
        detail = json.loads(body)["detail"]
        assert "e.db: cannot be read" in detail and "\n" not in detail
    finally:
        server.stop()
