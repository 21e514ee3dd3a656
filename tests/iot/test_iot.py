import json
import os
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, HTTPServer
from pathlib import Path

import numpy as np
import pytest

from granvid.concept import Conceptualizer
from granvid.errors import ParameterError, SourceError
from granvid.io import open_source
from granvid.iot import (
    JSONLSink,
    LEDSink,
    LiveRunner,
    MQTTSink,
    WatchConfig,
    WebhookSink,
    load_config,
    parse_mqtt_url,
)
from granvid.synth import make_scene


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    """A synthetic sudden-change scene (a car stops, a walker turns) as an MP4 at 15 fps."""
    from granvid.synth.overlay import write_videos

    d = tmp_path_factory.mktemp("scene")
    scene = make_scene("sudden-change", frames=120, seed=0)
    scene.write(d)
    write_videos(scene, d)
    return d / "video.mp4"


def _offline_change_frames(path):
    cz = Conceptualizer()
    out = []
    with open_source(path, height=240) as src:
        for f in src:
            out += [e.info["change_frame"] for e in cz.update(f).events if e.type == "new"]
    return out


def _run(video, sinks, speed=2.0, every_frame=True, **kw):
    """Replay ``video`` through the live runner. Every frame is processed by default, so the
    events do not depend on how fast this machine is (a loaded CI runner drops frames in
    real-time mode, and the conceptualizer then sees another video)."""
    cfg = WatchConfig(str(video), speed=speed, every_frame=every_frame, **kw)
    return LiveRunner(cfg, sinks).run()


def _wait_for(cond, timeout=60.0, step=0.05):
    """Poll ``cond()`` until it holds (True) or ``timeout`` seconds pass (False): tests wait
    for what they need instead of sleeping a time that a loaded machine may not honour."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(step)
    return bool(cond())


def test_realtime_replay_agrees_with_offline(video, tmp_path):
    """Book Table 7.6 analogue: live and offline event frames agree within 2 frames."""
    offline = _offline_change_frames(video)
    jl = JSONLSink(tmp_path / "events.jsonl")
    res = _run(video, [jl])
    assert res["dropped"] == 0 and res["frames"] == 120
    assert offline and len(res["event_frames"]) == len(offline)
    for a, b in zip(sorted(offline), res["event_frames"]):
        assert abs(a - b) <= 2
    msgs = [json.loads(line) for line in (tmp_path / "events.jsonl").read_text().splitlines()]
    news = {m["id"] for m in msgs if m["type"] == "new"}
    ends = {m["id"] for m in msgs if m["type"] == "end"}
    assert news and news == ends  # every event ends, under the same stable id
    assert res["latency_ms"]["alert_p50"] is not None and res["cpu_share"] > 0


def test_led_lights_on_each_event(video):
    from gpiozero.pins.mock import MockFactory

    led = LEDSink(18, led_ms=30, pin_factory=MockFactory())
    res = _run(video, [led])
    assert _wait_for(lambda: led.pin.states[-1].state is False, timeout=10)
    states = [s.state for s in led.pin.states]
    ons = sum(1 for a, b in zip(states, states[1:]) if not a and b)
    assert res["events"] >= 1 and ons == res["events"] == led.lit
    assert states[-1] is False  # off again after led_ms and on close


def test_object_events_neither_light_the_led_nor_turn_sudden_change_on():
    """An object's new / end (tracked objects) is published like any event, but the LED (the
    book's alert) and Home Assistant's sudden_change state follow the sudden changes only."""
    from gpiozero.pins.mock import MockFactory

    obj = {"type": "new", "id": "r-1", "label": "object"}
    sc = {"type": "new", "id": "r-2", "label": "sudden-change"}
    led = LEDSink(18, led_ms=30, pin_factory=MockFactory())
    led.open()
    led.send(obj, None)
    assert led.lit == 0
    led.send(sc, None)
    assert led.lit == 1
    led.close()
    sink = MQTTSink("mqtt://127.0.0.1:1/granvid", camera="c")  # not opened: messages queue
    state = sink.topics["sudden_change"]
    sink.send(obj, None)
    assert state not in sink._states and len(sink.queue) == 1
    sink.send(sc, None)
    assert sink._states[state] == "ON"
    sink.send({**obj, "type": "end"}, None)
    assert sink._states[state] == "ON"
    sink.send({**sc, "type": "end"}, None)
    assert sink._states[state] == "OFF"


class _Hook(BaseHTTPRequestHandler):
    fail_first = 0
    received: list = []

    def do_POST(self):  # noqa: N802
        body = self.rfile.read(int(self.headers["Content-Length"]))
        if type(self).fail_first > 0:
            type(self).fail_first -= 1
            self.send_response(500)
        else:
            type(self).received.append(json.loads(body))
            self.send_response(200)
        self.end_headers()

    def log_message(self, *a):  # quiet
        pass


def _serve(handler):
    srv = HTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    return srv


def test_webhook_retries_after_500_and_survives_a_dead_one(video):
    _Hook.fail_first, _Hook.received = 2, []
    srv = _serve(_Hook)
    hook = WebhookSink(f"http://127.0.0.1:{srv.server_port}/hook", backoff=0.05)
    dead = WebhookSink("http://127.0.0.1:9/nothing", retries=1, backoff=0.01, timeout=0.2)
    res = _run(video, [hook, dead])
    srv.shutdown()
    assert res["events"] >= 1
    assert hook.sent == len(_Hook.received) == len(res and _Hook.received) > 0
    assert {m["type"] for m in _Hook.received} >= {"new", "end"}
    assert dead.sent == 0 and dead.failed > 0  # logged, not raised


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Broker:
    """A real Mosquitto on a free loopback port (Debian ``mosquitto``; make test installs it)."""

    def __init__(self, tmp: Path) -> None:
        exe = shutil.which("mosquitto") or (
            "/usr/sbin/mosquitto" if Path("/usr/sbin/mosquitto").exists() else None
        )
        if exe is None:
            pytest.skip("mosquitto is not installed (make test installs it with apt-get)")
        self.exe, self.port = exe, _free_port()
        self.conf = tmp / "mosquitto.conf"
        self.conf.write_text(f"listener {self.port} 127.0.0.1\nallow_anonymous true\n")
        self.proc = None

    def start(self):
        self.proc = subprocess.Popen([self.exe, "-c", str(self.conf)], stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)  # fmt: skip
        for _ in range(100):
            try:
                socket.create_connection(("127.0.0.1", self.port), 0.1).close()
                return
            except OSError:
                time.sleep(0.05)
        raise RuntimeError("mosquitto did not start")

    def stop(self):
        if self.proc is not None:
            self.proc.terminate()
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:  # a loaded machine; the tests are done with it
                self.proc.kill()
                self.proc.wait()
            self.proc = None


@pytest.fixture
def broker(tmp_path):
    b = Broker(tmp_path)
    b.start()
    yield b
    b.stop()


def _subscribe(port, topic="granvid/#"):
    import paho.mqtt.client as mqtt

    got: list = []
    ready = threading.Event()
    c = mqtt.Client(callback_api_version=mqtt.CallbackAPIVersion.VERSION2)

    def on_connect(client, userdata, flags, reason, props):
        client.subscribe(topic, qos=1)

    c.on_connect = on_connect
    c.on_subscribe = lambda *a: ready.set()
    c.on_message = lambda client, userdata, msg: got.append((msg.topic, msg.payload, msg.retain))
    c.connect("127.0.0.1", port)
    c.loop_start()
    assert ready.wait(5)
    return c, got


def test_mqtt_availability_events_and_snapshot(video, broker):
    sub, got = _subscribe(broker.port)
    sink = MQTTSink(f"mqtt://127.0.0.1:{broker.port}/granvid")
    res = _run(video, [sink])
    _wait_for(lambda: [p for t, p, _ in got if t == "granvid/available"][-1:] == [b"offline"], 10)
    sub.loop_stop()
    topics = [t for t, _, _ in got]
    avail = [p.decode() for t, p, _ in got if t == "granvid/available"]
    assert avail[0] == "online" and avail[-1] == "offline"
    events = [json.loads(p) for t, p, _ in got if t == "granvid/events"]
    assert {"new", "end"} <= {e["type"] for e in events}
    assert sum(e["type"] == "new" for e in events) == res["events"]
    for e in events:
        assert {"id", "box", "class", "ME", "frame", "captured_at", "sent_at"} <= set(e)
    snaps = [p for t, p, _ in got if t == "granvid/snapshot"]
    assert snaps and snaps[0][:2] == b"\xff\xd8"  # JPEG
    assert "granvid/events" in topics and sink.dropped == 0


@pytest.mark.slow
def test_mqtt_queues_while_the_broker_is_down(video, broker):
    """The broker dies before the first event and comes back later: the events queued in the
    meantime are delivered when it is back."""
    sink = MQTTSink(f"mqtt://127.0.0.1:{broker.port}/granvid", max_backoff=1)
    runner = LiveRunner(WatchConfig(str(video), speed=1.0, every_frame=True), [sink])
    out: dict = {}
    th = threading.Thread(target=lambda: out.update(runner.run()))
    th.start()
    assert sink.connected.wait(60)
    broker.stop()  # first event is at ~3.5 s of video
    # wait for what the test needs (an event queued while the broker is down), not a time
    assert _wait_for(lambda: len(sink.queue) >= 1 or not th.is_alive())
    queued = len(sink.queue)
    broker.start()
    sub, got = _subscribe(broker.port)  # subscribe before the sink's reconnect back-off ends
    th.join(60)
    _wait_for(lambda: any(t == "granvid/events" for t, _, _ in got), timeout=10)
    sub.loop_stop()
    events = [json.loads(p) for t, p, _ in got if t == "granvid/events"]
    assert queued >= 1  # an event was waiting while the broker was down
    assert any(e["type"] == "new" for e in events)
    assert out["events"] >= 1 and not sink.queue


def test_refused_broker_and_bad_sources_do_not_crash(video, tmp_path):
    port = _free_port()  # nothing listens there
    sink = MQTTSink(f"mqtt://127.0.0.1:{port}/granvid", max_backoff=1)
    res = _run(video, [sink], speed=8.0)
    assert res["frames"] > 0 and res["events"] >= 1 and len(sink.queue) >= 1
    with pytest.raises(SourceError, match="gave up after 2 retries"):  # no such camera
        LiveRunner(WatchConfig("7", reconnect=2, retry_delay=0.01)).run()
    with pytest.raises(SourceError):
        LiveRunner(WatchConfig(str(tmp_path / "missing.mp4"))).run()


def test_single_frame_and_still_videos(tmp_path):
    import cv2

    still = tmp_path / "still"
    still.mkdir()
    img = np.full((120, 160, 3), 128, np.uint8)
    for i in range(12):
        cv2.imwrite(str(still / f"{i:04d}.png"), img)
    # real-time mode, faster than it can process: frames may be dropped, and are counted
    res = _run(still, [], speed=50, every_frame=False)
    assert res["read"] == 12 == res["frames"] + res["dropped"] and res["events"] == 0
    res = _run(still, [], speed=50)  # every frame: none dropped, however fast the replay
    assert res["read"] == 12 == res["frames"] and res["dropped"] == 0
    one = tmp_path / "one"
    one.mkdir()
    cv2.imwrite(str(one / "0000.png"), img)
    assert _run(one, [], speed=50)["frames"] == 1


def test_mqtt_url_and_yaml_config(tmp_path):
    t = parse_mqtt_url("mqtt://cam@broker.local/home/porch")
    assert (t.host, t.port, t.prefix, t.user) == ("broker.local", 1883, "home/porch", "cam")
    assert "secret" not in str(t)
    with pytest.raises(ParameterError):
        parse_mqtt_url("mqtt://cam:secret@broker.local")
    with pytest.raises(ParameterError):
        parse_mqtt_url("http://broker.local")
    cfg = tmp_path / "c.yml"
    cfg.write_text(
        "mqtt: {host: b.local, port: 1884, user: u, topic_prefix: x, client_id: porch}\n"
        "gpio: {pin: 17, led_ms: 250}\nwebhook: {url: 'http://h/x'}\ndetect: {height: 180}\n"
        "cameras: {porch: {path: 'rtsp://cam/1'}}\n"
    )
    c = load_config(cfg)
    assert c == {
        "mqtt": "mqtt://u@b.local:1884/x",
        "mqtt_client_id": "porch",
        "gpio_pin": 17,
        "led_ms": 250,
        "webhook": "http://h/x",
        "height": 180,
        "source": "rtsp://cam/1",
        "camera": "porch",
    }
    cfg.write_text(
        "database: {path: ev.db, max_age_days: 7, max_mb: 50}\n"
        "mqtt: {host: b, discovery_prefix: ha}\n"
    )
    c = load_config(cfg)
    assert (c["db"], c["db_max_age"], c["db_max_mb"]) == ("ev.db", 7.0, 50.0)
    assert c["mqtt_discovery"] == "ha"
    cfg.write_text("mqtt: {host: b, discovery_prefix: false}\n")
    assert load_config(cfg)["mqtt_discovery"] is None
    cfg.write_text("mqtt: {host: b, password: hunter2}\n")
    with pytest.raises(ParameterError):
        load_config(cfg)
    cfg.write_text("frigate: {}\n")
    with pytest.raises(ParameterError):
        load_config(cfg)
    cfg.write_text("detect: {objects: tracks, tracker: granular-norfair}\n")
    assert load_config(cfg) == {"objects": "tracks", "tracker": "granular-norfair"}
    cfg.write_text("detect: {tracker: nrft, preset: book}\n")
    assert load_config(cfg) == {"tracker": "nrft", "preset": "book"}
    cfg.write_text("detect: {objects: pixels}\n")
    with pytest.raises(ParameterError, match="detect.objects"):
        load_config(cfg)


class _FlakySource:
    """A 'camera' that breaks after a few frames (the runner must reopen it)."""

    def __init__(self, frames, break_after):
        self.frames, self.break_after = frames, break_after
        self.size, self.fps, self.description = (160, 120), 15.0, "flaky camera"

    def __iter__(self):
        for k, f in enumerate(self.frames):
            if k == self.break_after:
                raise SourceError("flaky camera: read failed")
            yield f

    def close(self):
        pass


def test_a_camera_not_there_at_start_is_waited_for(monkeypatch):
    """Frigate's habit: a camera that is not up yet when watch starts is retried with
    back-off (forever by default) instead of ending the run; stop() ends the wait."""
    from granvid.iot import runner as R
    from granvid.types import Frame

    img = np.full((120, 160, 3), 90, np.uint8)
    tries = []

    def fake_open(self):
        tries.append(1)
        if len(tries) <= 3:
            raise SourceError("camera 0: cannot open")
        return _FlakySource([Frame(i, i / 15, img) for i in range(5)], break_after=5)

    monkeypatch.setattr(R.LiveRunner, "_open", fake_open)
    monkeypatch.setattr(R, "is_live", lambda spec: True)
    runner = LiveRunner(WatchConfig("0", reconnect=None, retry_delay=0.01, retry_max_delay=0.02))
    stopper = threading.Thread(target=lambda: (_wait_for(lambda: runner.read >= 5), runner.stop()))
    stopper.start()
    res = runner.run()
    stopper.join()
    assert len(tries) >= 4 and res["reconnects"] >= 3 and res["read"] >= 5
    # never there, stopped while waiting: an empty run, not an error
    monkeypatch.setattr(R.LiveRunner, "_open", lambda self: (_ for _ in ()).throw(
        SourceError("camera 0: cannot open")))  # fmt: skip
    waiting = LiveRunner(WatchConfig("0", retry_delay=0.01, retry_max_delay=0.02))
    threading.Timer(0.3, waiting.stop).start()
    res = waiting.run()
    assert res["frames"] == 0 and res["reconnects"] >= 3 and res["error"] is None


def test_a_refused_mqtt_password_ends_watch_with_one_line(video, tmp_path):
    """A broker that refuses the credentials cannot be fixed by retrying: watch stops and
    exits 1 with one line naming the broker, instead of queueing alerts forever."""
    b = Broker(tmp_path)
    b.conf.write_text(f"listener {b.port} 127.0.0.1\nallow_anonymous false\n")
    b.start()
    try:
        env = {**os.environ, "GRANVID_MQTT_PASSWORD": "wrong"}
        p = subprocess.run(
            [sys.executable, "-m", "granvid", "watch", str(video), "--mqtt",
             f"mqtt://cam@127.0.0.1:{b.port}/granvid", "--every-frame", "--speed", "4",
             "-o", str(tmp_path / "o")],
            capture_output=True, text=True, env=env, timeout=120,
        )  # fmt: skip
    finally:
        b.stop()
    assert p.returncode == 1, p.stderr
    last = p.stderr.strip().splitlines()[-1]
    assert "refused the connection" in last and "GRANVID_MQTT_PASSWORD" in last
    assert "Traceback" not in p.stderr
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["frames"] >= 1


@pytest.mark.slow
def test_live_source_that_drops_is_reopened(monkeypatch):
    from granvid.iot import runner as R
    from granvid.types import Frame

    img = np.full((120, 160, 3), 90, np.uint8)
    frames = [Frame(i, i / 15, img) for i in range(6)]
    opened = []

    def fake_open(self):
        opened.append(1)
        return _FlakySource(frames, break_after=4)  # every connection breaks after 4 frames

    monkeypatch.setattr(R.LiveRunner, "_open", fake_open)
    monkeypatch.setattr(R, "is_live", lambda spec: True)
    runner = LiveRunner(WatchConfig("0", reconnect=5))
    # stop once it has reconnected twice (back-off 1 s then 2 s), however slow the machine
    stopper = threading.Thread(
        target=lambda: (_wait_for(lambda: len(opened) >= 3 and runner.read >= 12), runner.stop())
    )
    stopper.start()
    res = runner.run()
    stopper.join()
    assert res["reconnects"] >= 2 and len(opened) >= 3  # reopened with back-off, 1 s then 2 s
    assert res["read"] >= 3 * 4 and res["error"] is None


@pytest.mark.slow
def test_sigterm_flushes_and_writes_the_summary(video, tmp_path):
    import signal
    import sys

    jl = tmp_path / "ev.jsonl"
    p = subprocess.Popen(
        [sys.executable, "-m", "granvid", "watch", str(video), "--jsonl", str(jl), "-o",
         str(tmp_path / "o"), "--speed", "1", "--every-frame"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    # past the first event (~3.5 s of video): wait for it in the file, not for a time
    assert _wait_for(lambda: jl.exists() and '"new"' in jl.read_text(), timeout=120)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0, err.decode()
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert 0 < s["frames"] < 120  # stopped early, numbers kept
    msgs = [json.loads(x) for x in jl.read_text().splitlines()]
    news = {m["id"] for m in msgs if m["type"] == "new"}
    assert news and news == {m["id"] for m in msgs if m["type"] == "end"}  # open events ended


def test_the_runner_keeps_bounded_windows(tmp_path, monkeypatch):
    """Days of frames do not grow the runner's memory: latencies and event frames are kept
    over the last ``WINDOW`` samples, events are counted."""
    import cv2

    from granvid.iot import runner as R

    monkeypatch.setattr(R, "WINDOW", 5)
    still = tmp_path / "still"
    still.mkdir()
    img = np.full((120, 160, 3), 128, np.uint8)
    for i in range(12):
        cv2.imwrite(str(still / f"{i:04d}.png"), img)
    runner = LiveRunner(WatchConfig(str(still), speed=50, every_frame=True))
    res = runner.run()
    assert res["frames"] == 12 and len(runner.frame_latencies) == 5
    assert res["latency_ms"]["frame_p50"] is not None and res["events"] == runner.new_events == 0


class _FullDisk(JSONLSink):
    """A JSON-lines sink whose disk is full: every write raises OSError (ENOSPC)."""

    def send(self, message, snapshot):
        raise OSError(28, "No space left on device")


def test_a_failing_sink_does_not_stop_the_others(video, tmp_path):
    from gpiozero.pins.mock import MockFactory

    full = _FullDisk(tmp_path / "full.jsonl")
    led = LEDSink(18, led_ms=30, pin_factory=MockFactory())
    good = JSONLSink(tmp_path / "ok.jsonl")
    res = _run(video, [full, led, good])
    sent = (tmp_path / "ok.jsonl").read_text().splitlines()
    assert res["events"] >= 1 and led.lit == res["events"]
    assert res["sink_failures"] == {"jsonl": len(sent)} and len(sent) >= 2 * res["events"] - 1


@pytest.mark.parametrize(
    ("yaml_text", "needle"),
    [
        ("cameras: {a: {}}\n", "cameras.a needs a path"),
        ("gpio: {pin: abc}\n", "gpio.pin must be a number"),
        ("mqtt: 5\n", "mqtt: expected a mapping"),
        ("detect: {heigth: 180}\n", "unknown key(s) ['heigth']"),
        ("webhook: {url: 7}\n", "webhook.url must be a non-empty string"),
        ("cameras: [a]\n", "cameras: expected a mapping"),
    ],
)
def test_yaml_mistakes_are_named_in_one_line(tmp_path, capsys, yaml_text, needle):
    from granvid.cli import main

    cfg = tmp_path / "c.yml"
    cfg.write_text(yaml_text)
    with pytest.raises(ParameterError, match=re.escape(needle)):
        load_config(cfg)
    assert main(["watch", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err


class _Gate(BaseHTTPRequestHandler):
    """A receiver that holds every POST until the test opens the gate; counts in-flight."""

    gate = threading.Event()
    lock = threading.Lock()
    inflight = 0
    peak = 0
    got: list = []

    def do_POST(self):  # noqa: N802
        cls = type(self)
        body = self.rfile.read(int(self.headers["Content-Length"]))
        with cls.lock:
            cls.inflight += 1
            cls.peak = max(cls.peak, cls.inflight)
        cls.gate.wait(30)
        with cls.lock:
            cls.inflight -= 1
            cls.got.append(json.loads(body))
        self.send_response(200)
        self.end_headers()

    def log_message(self, *a):
        pass


def test_webhook_posts_concurrently_and_counts_what_it_drops_at_exit(caplog):
    from http.server import ThreadingHTTPServer

    _Gate.gate.clear()
    _Gate.inflight = _Gate.peak = 0
    _Gate.got = []
    srv = ThreadingHTTPServer(("127.0.0.1", 0), _Gate)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    hook = WebhookSink(f"http://127.0.0.1:{srv.server_port}/h", workers=4, timeout=30)
    hook.open()
    for k in range(6):
        hook.send({"type": "new", "id": f"e{k}"}, None)
    assert _wait_for(lambda: _Gate.inflight == 4, timeout=30)  # four at once, not one
    with caplog.at_level("WARNING", logger="granvid.iot"):
        hook.close(timeout=0.2)  # the receiver still holds four: two never left the queue
    assert hook.dropped == 2
    assert sum("still queued at exit" in r.getMessage() for r in caplog.records) == 2
    _Gate.gate.set()
    assert _wait_for(lambda: hook.sent == 4, timeout=30) and _Gate.peak == 4
    srv.shutdown()


def test_home_assistant_discovery_and_entity_states(video, broker):
    """MQTT discovery against the real broker: Home Assistant's retained config messages (two
    binary sensors and an object-count sensor for the camera, one device), and the states
    behind them follow the replay: motion ON while objects are seen, sudden_change ON while an
    event is open and OFF once the run ends."""
    sink = MQTTSink(f"mqtt://127.0.0.1:{broker.port}/granvid", camera="porch")
    res = _run(video, [sink], camera="porch")
    # a late subscriber gets the retained configs and the last states (as Home Assistant does
    # when it starts after granvid)
    sub, got = _subscribe(broker.port, "#")
    assert _wait_for(lambda: sum(t.endswith("/config") for t, _, _ in got) >= 3, 10)
    sub.loop_stop()
    retained = {t: p for t, p, r in got if r}
    configs = {t: json.loads(p) for t, p in retained.items() if t.startswith("homeassistant/")}
    assert set(configs) == {
        "homeassistant/binary_sensor/granvid_porch/motion/config",
        "homeassistant/binary_sensor/granvid_porch/sudden_change/config",
        "homeassistant/sensor/granvid_porch/objects/config",
    }
    for c in configs.values():
        assert c["availability_topic"] == "granvid/available"
        assert c["device"]["identifiers"] == ["granvid_porch"]
        assert c["unique_id"].startswith("granvid_porch_") and c["state_topic"] in retained
    assert configs["homeassistant/binary_sensor/granvid_porch/motion/config"]["device_class"] == (
        "motion"
    )
    assert retained["granvid/porch/sudden_change"] == b"OFF"  # ended with the run
    assert retained["granvid/available"] == b"offline"
    assert retained["granvid/porch/objects"].isdigit()
    assert set(json.loads(retained["granvid/porch/objects/attributes"])) <= {
        "ContMov", "RndMov", "SuddChng"}  # fmt: skip
    assert res["events"] >= 1


def test_home_assistant_states_while_running(video, broker):
    """While the replay runs, sudden_change goes ON with the first new event (before its end)
    and motion ON when objects are seen; discovery off sends no config."""
    sub, got = _subscribe(broker.port, "#")
    sink = MQTTSink(f"mqtt://127.0.0.1:{broker.port}/granvid", camera="yard",
                    discovery_prefix=None)  # fmt: skip
    _run(video, [sink], camera="yard")
    _wait_for(lambda: [p for t, p, _ in got if t == "granvid/available"][-1:] == [b"offline"], 10)
    sub.loop_stop()
    seq = [(t, p) for t, p, _ in got if t in ("granvid/events", "granvid/yard/sudden_change")]
    first_on = seq.index(("granvid/yard/sudden_change", b"ON"))
    first_new = next(i for i, (t, p) in enumerate(seq)
                     if t == "granvid/events" and json.loads(p)["type"] == "new")  # fmt: skip
    assert first_new < first_on  # the state follows the event message
    assert b"ON" in [p for t, p, _ in got if t == "granvid/yard/motion"]
    assert not any(t.startswith("homeassistant/") for t, _, _ in got)


def test_the_event_database_gets_what_the_other_sinks_get(video, tmp_path):
    """watch --db: one row per event with the same ids as the JSON lines, each with its
    snapshot, the camera's live frame and objects while it ran, the run's summary at the end."""
    from granvid.iot import DBSink
    from granvid.store import EventStore

    jl = JSONLSink(tmp_path / "events.jsonl")
    db = DBSink(tmp_path / "events.db", camera="porch", live_interval=0.0)
    res = _run(video, [jl, db], camera="porch")
    msgs = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    s = EventStore(tmp_path / "events.db", readonly=True)
    rows = {e["id"]: e for e in s.events()}
    assert set(rows) == {m["id"] for m in msgs if m["type"] == "new"} and len(rows) == res["events"]
    for m in msgs:
        e = rows[m["id"]]
        if m["type"] == "new":
            assert (e["start_frame"], e["change_frame"], e["box"]) == (
                m["start_frame"], m["change_frame"], m["box"])  # fmt: skip
            assert s.snapshot(m["id"])[:2] == b"\xff\xd8"
        if m["type"] == "end":
            assert e["end_frame"] == m["frame"] and e["state"] == "ended"
    (cam,) = s.cameras()
    assert (cam["name"], cam["status"], cam["has_frame"]) == ("porch", "offline", True)
    assert cam["frame"] == 119  # the live frame was refreshed to the last processed frame
    (run,) = s.runs()
    assert run["summary"]["events"] == res["events"] and run["ended_at"] is not None
    s.close()


def test_watch_cli_with_a_bad_database_path_fails_before_reading(video, tmp_path):
    bad = str(tmp_path / "no" / "ev.db")
    r = subprocess.run([sys.executable, "-m", "granvid", "watch", str(video), "--db", bad],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 1 and "folder" in r.stderr and "does not exist" in r.stderr
    assert "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "granvid", "watch", str(video), "--serve"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2 and "--serve needs --db" in r.stderr
