"""The live runner behind ``granvid watch`` (book §7.5.4: a Raspberry Pi camera that lights an
LED when a probable event is seen).

Two threads. The *capture* thread reads the source — a camera, an RTSP/HTTP stream, or a file
replayed at its own frame rate (× ``speed``) — and keeps only the newest frame; the
*processing* loop conceptualizes whatever frame is newest, so it never falls behind the
camera: frames it had no time for are dropped and counted. A camera or stream that stops is
opened — at start-up too — and reopened with doubling back-off (``retry_delay`` s doubling up to
``retry_max_delay``; ``reconnect`` attempts in a row, default forever, as Frigate and Motion
do); a file ends the run. The processing is :func:`granvid.run.run_frames`, the loop of every
verb, with the alerts as its output. Events go
to every sink (:mod:`granvid.iot.sinks`) with the annotated frame as a JPEG snapshot on new
events. ``stop()`` (SIGINT/SIGTERM in the CLI) ends the loop; open events are ended, sinks
flushed and closed, and the run's numbers returned: frames read / processed / dropped, events,
CPU share and the capture-to-alert latency (p50 / p95).
"""

from __future__ import annotations

import logging
import secrets
import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from granvid.concept import OBJECT, Conceptualizer
from granvid.errors import GranvidError, ParameterError, SourceError
from granvid.io import open_source
from granvid.iot.sinks import Sink
from granvid.types import Event, Frame

__all__ = ["WatchConfig", "LiveRunner", "event_message", "load_config", "is_live"]

log = logging.getLogger("granvid.iot")

#: how many of the latest latency samples and event frames the runner keeps (memory stays flat)
WINDOW = 10_000


def is_live(spec: str | int) -> bool:
    """A camera index or a network stream (as opposed to a file or folder)."""
    s = str(spec)
    return s.isdigit() or s.split("://", 1)[0].lower() in ("rtsp", "rtsps", "http", "https", "rtmp")


@dataclass
class WatchConfig:
    """Settings of the live runner (defaults from SPEC §7.2: 320×240, 15 fps, BCM pin 18)."""

    source: str
    height: int | None = 240
    fps: float = 15.0  # the rate a camera is read at (files keep their own rate)
    speed: float = 1.0  # replay speed of a file (1 = real time)
    #: attempts in a row to (re)open a camera or stream before giving up; None: forever
    reconnect: int | None = None
    retry_delay: float = 1.0  # first back-off (s); doubles per attempt ...
    retry_max_delay: float = 10.0  # ... up to this
    #: ``False`` (default): the newest frame wins — frames the processing had no time for are
    #: dropped and counted, so a live camera is never fallen behind. ``True``: every frame is
    #: processed — the capture waits until the previous frame was taken, so a file replays
    #: slower than ``speed`` when the machine cannot keep up, and its events are exactly those
    #: of the offline run whatever the machine's load.
    every_frame: bool = False
    P_max: int = 6
    concept: dict[str, Any] = field(default_factory=dict)
    #: drop the objects (and their events) the ch. 6 recognizer classes as clutter or
    #: background (:class:`granvid.recognize.clutter.ConceptClutterFilter`; the dl extra)
    drop_clutter: bool = False
    #: the camera's name in MQTT topics, Home Assistant and the event database (default: the
    #: source's file stem, ``camera0`` for index 0, the stream's host)
    camera: str | None = None

    def __post_init__(self) -> None:
        from granvid.iot.sinks import camera_slug

        self.camera = camera_slug(self.camera or default_camera_name(self.source))
        if not self.speed > 0 or not self.fps > 0:
            raise ParameterError("speed and fps must be > 0")
        if self.reconnect is not None and self.reconnect < 0:
            raise ParameterError("reconnect must be >= 0 (or None: forever)")
        if not 0 < self.retry_delay <= self.retry_max_delay:
            raise ParameterError("retry delays must satisfy 0 < retry_delay <= retry_max_delay")


def default_camera_name(source: str | int) -> str:
    """``camera0`` for a camera index, the host of a stream URL, a file's or folder's stem.

    >>> default_camera_name("0"), default_camera_name("rtsp://cam.local:554/s1")
    ('camera0', 'cam.local')
    >>> default_camera_name("videos/porch.mp4")
    'porch'
    """
    s = str(source)
    if s.isdigit():
        return f"camera{s}"
    if "://" in s:
        from urllib.parse import urlsplit

        return urlsplit(s).hostname or "stream"
    return Path(s.rstrip("/")).stem or "camera"


def event_message(e: Event, run_id: str, captured_at: float) -> dict[str, Any]:
    """The message every sink gets: Frigate-like ``type`` new / update / end and a stable
    ``id`` (``run_id``-``event_id``) shared by the three."""
    b = e.box
    return {
        "type": e.type,
        "id": f"{run_id}-{e.info['event_id']}",
        "label": e.info["label"],
        "object_id": e.object_id,
        "class": e.info["class"],
        "ME": None if e.score is None else round(float(e.score), 4),
        "box": None if b is None else [round(b.x, 1), round(b.y, 1), round(b.w, 1), round(b.h, 1)],
        "frame": e.frame,
        "change_frame": e.info["change_frame"],
        "start_frame": e.info["start_frame"],
        "cause": e.info.get("cause"),
        "video_time": None if e.timestamp is None or not np.isfinite(e.timestamp) else e.timestamp,
        "captured_at": captured_at,
        "sent_at": time.time(),
    }


def load_config(path: str | Path) -> dict[str, Any]:
    """Read a YAML settings file with Frigate-style names::

        mqtt: {host: broker.local, port: 1883, user: granvid, topic_prefix: granvid,
               client_id: porch,          # password from $GRANVID_MQTT_PASSWORD
               discovery_prefix: homeassistant}   # false: no Home Assistant discovery
        gpio: {pin: 18, led_ms: 500}
        webhook: {url: "http://hass.local:8123/api/webhook/granvid"}
        jsonl: {path: events.jsonl}
        database: {path: events.db, max_age_days: 30, max_mb: 500}   # granvid.store
        detect: {height: 240, fps: 15, objects: tracks, tracker: nrft, preset: granular}
        cameras: {porch: {path: "rtsp://cam.local/stream1"}}   # one camera

    Returns the flat option names of ``granvid watch`` (command-line flags win over it).
    """
    try:
        import yaml
    except ImportError as e:  # pragma: no cover - the iot extra is missing
        raise ParameterError("--config needs PyYAML: pip install 'granvid[iot]'") from e
    p = Path(path)
    if not p.is_file():
        raise SourceError(f"{p}: no such config file")
    try:
        doc = yaml.safe_load(p.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as e:
        raise ParameterError(f"{p}: not valid YAML ({str(e).splitlines()[0]})") from None
    if not isinstance(doc, dict):
        raise ParameterError(f"{p}: expected a mapping at the top level")
    fields = {  # each section's keys (cameras: a name -> {path})
        "mqtt": {
            "host",
            "port",
            "user",
            "topic_prefix",
            "client_id",
            "password",
            "discovery_prefix",
        },
        "gpio": {"pin", "led_ms"},
        "webhook": {"url"},
        "jsonl": {"path"},
        "database": {"path", "max_age_days", "max_mb"},
        "detect": {"height", "fps", "objects", "tracker", "preset"},
    }
    known = {*fields, "cameras"}
    unknown = set(doc) - known
    if unknown:
        raise ParameterError(f"{p}: unknown section(s) {sorted(unknown)}; known: {sorted(known)}")
    out: dict[str, Any] = {}
    for name, keys in fields.items():  # every section a mapping of known keys
        sec = doc.get(name)
        if sec is None:
            continue
        if not isinstance(sec, dict):
            raise ParameterError(f"{p}: {name}: expected a mapping of {sorted(keys)}, got {sec!r}")
        if bad := set(sec) - keys:
            raise ParameterError(
                f"{p}: {name}: unknown key(s) {sorted(bad)}; known: {sorted(keys)}"
            )

    def num(section: str, key: str, kind: type, default: Any = None) -> Any:
        v = doc[section].get(key, default)
        try:
            if isinstance(v, bool) or v is None:
                raise ValueError
            return kind(v)
        except (TypeError, ValueError):
            raise ParameterError(f"{p}: {section}.{key} must be a number, got {v!r}") from None

    def text(section: str, key: str) -> str:
        v = doc[section].get(key)
        if not isinstance(v, str) or not v:
            raise ParameterError(f"{p}: {section}.{key} must be a non-empty string, got {v!r}")
        return v

    if m := doc.get("mqtt"):
        who = f"{m['user']}@" if m.get("user") else ""
        port = num("mqtt", "port", int, 1883)
        out["mqtt"] = f"mqtt://{who}{m.get('host', 'localhost')}:{port}/" + str(
            m.get("topic_prefix", "granvid")
        )
        if m.get("password"):
            raise ParameterError(f"{p}: put the MQTT password in $GRANVID_MQTT_PASSWORD")
        if m.get("client_id"):
            out["mqtt_client_id"] = str(m["client_id"])
        if "discovery_prefix" in m:
            d = m["discovery_prefix"]
            if d is not False and (not isinstance(d, str) or not d):
                raise ParameterError(f"{p}: mqtt.discovery_prefix must be a topic or false")
            out["mqtt_discovery"] = d or None
    if doc.get("gpio"):
        out["gpio_pin"] = num("gpio", "pin", int, 18)
        out["led_ms"] = num("gpio", "led_ms", int, 500)
    if doc.get("webhook"):
        out["webhook"] = text("webhook", "url")
    if doc.get("jsonl"):
        out["jsonl"] = text("jsonl", "path")
    if doc.get("database"):
        out["db"] = text("database", "path")
        for key, flat in (("max_age_days", "db_max_age"), ("max_mb", "db_max_mb")):
            if key in doc["database"]:
                out[flat] = num("database", key, float)
    if d := doc.get("detect"):
        if "height" in d:
            out["height"] = num("detect", "height", int)
        if "fps" in d:
            out["fps"] = num("detect", "fps", float)
        if "objects" in d:
            if d["objects"] not in ("motion", "tracks"):
                raise ParameterError(f"{p}: detect.objects must be motion or tracks, got "
                                     f"{d['objects']!r}")  # fmt: skip
            out["objects"] = d["objects"]
        if "tracker" in d:
            out["tracker"] = text("detect", "tracker")
        if "preset" in d:
            out["preset"] = text("detect", "preset")
    if (c := doc.get("cameras")) is not None:
        if not isinstance(c, dict) or not c:
            raise ParameterError(f"{p}: cameras: expected a mapping name -> {{path: ...}}")
        if len(c) != 1:
            raise ParameterError(f"{p}: granvid watch runs one camera; {len(c)} are configured")
        ((cam_name, cam),) = c.items()
        if not isinstance(cam, dict) or not isinstance(cam.get("path"), str | int):
            raise ParameterError(f"{p}: cameras.{cam_name} needs a path (file, index or URL)")
        if bad := set(cam) - {"path"}:
            raise ParameterError(f"{p}: cameras.{cam_name}: unknown key(s) {sorted(bad)}")
        out["source"] = str(cam["path"])
        out["camera"] = str(cam_name)
    return out


class LiveRunner:
    """See the module docstring. ``run()`` blocks until the source ends or :meth:`stop`."""

    def __init__(self, config: WatchConfig, sinks: Sequence[Sink] = ()) -> None:
        self.config = config
        self.sinks = list(sinks)
        self.conceptualizer: Any = Conceptualizer(P_max=config.P_max, **config.concept)
        if config.drop_clutter:
            from granvid.recognize.clutter import ConceptClutterFilter

            self.conceptualizer = ConceptClutterFilter(self.conceptualizer)
        # unique across runs and cameras (the event database keys events by their id)
        self.run_id = f"{time.strftime('%Y%m%dT%H%M%S')}-{secrets.token_hex(3)}"
        self._stop = threading.Event()
        self._cond = threading.Condition()
        self._latest: tuple[Frame, float] | None = None
        self._ended = False
        self._error: GranvidError | None = None
        self.read = self.processed = self.dropped = 0
        self.reconnects = 0
        # memory stays flat over days: the latency percentiles are over the last WINDOW
        # samples, the events are counted, and only the last WINDOW event frames are kept
        self.latencies: deque[float] = deque(maxlen=WINDOW)  # capture -> alert, new events (s)
        self.frame_latencies: deque[float] = deque(maxlen=WINDOW)  # capture -> result (s)
        self.new_events = 0  # sudden-change events
        self.object_events: dict[str, int] = {}  # the objects' new / end events (tracks)
        self.sink_failures: dict[str, int] = {}  # sink name -> messages it failed to take
        self.event_frames: deque[int] = deque(maxlen=WINDOW)
        self.size: tuple[int, int] = (0, 0)
        self.source_fps: float | None = None
        self._t_cap = 0.0  # capture time of the frame being processed (time.monotonic)

    def stop(self) -> None:
        self._stop.set()
        with self._cond:
            self._cond.notify_all()

    # -- capture thread --------------------------------------------------------------------------
    def _open(self):
        c = self.config
        return open_source(c.source, height=c.height, fps=c.fps if is_live(c.source) else None)

    def _backoff(self, attempts: int, why: object) -> bool:
        """After a failed (re)open: False when ``reconnect`` attempts are spent; else wait the
        back-off (True; :meth:`stop` cuts it short)."""
        c = self.config
        if c.reconnect is not None and attempts >= c.reconnect:
            return False
        delay = min(c.retry_delay * 2.0**attempts, c.retry_max_delay)
        self.reconnects += 1
        log.warning("%s; retrying in %.1f s (attempt %d)", why, delay, attempts + 1)
        self._stop.wait(delay)
        return True

    def _open_at_start(self):  # noqa: ANN202 - VideoSource | None
        """Open the source; a camera or stream that is not there yet is retried with the
        back-off (a file is not: a missing file is a mistake). None when stopped meanwhile."""
        attempts = 0
        while True:
            try:
                return self._open()
            except SourceError as e:
                if not is_live(self.config.source):
                    raise
                if not self._backoff(attempts, e):
                    raise SourceError(f"{e} (gave up after {attempts} retries)") from None
                attempts += 1
                if self._stop.is_set():
                    return None

    def _capture(self, src) -> None:
        c = self.config
        live = is_live(c.source)
        attempts = 0
        try:
            while not self._stop.is_set():
                try:
                    t_start = time.monotonic()
                    first_ts: float | None = None
                    for f in src:
                        if self._stop.is_set():
                            return
                        if not live:  # replay at the file's own rate
                            first_ts = f.timestamp if first_ts is None else first_ts
                            due = t_start + (f.timestamp - first_ts) / c.speed
                            if (wait := due - time.monotonic()) > 0 and self._stop.wait(wait):
                                return
                        attempts = 0
                        with self._cond:
                            while c.every_frame and self._latest is not None:
                                if self._stop.is_set():
                                    return
                                self._cond.wait(0.5)
                            if self._latest is not None:
                                self.dropped += 1
                            self._latest = (f, time.monotonic())
                            self.read += 1
                            self._cond.notify_all()
                    if not live:
                        return
                    raise SourceError(f"{src.description}: stream ended")
                except SourceError as e:
                    src.close()
                    if not live:
                        self._error = e
                        return
                    if not self._backoff(attempts, e):
                        self._error = SourceError(f"{e} (gave up after {attempts} reconnects)")
                        return
                    attempts += 1
                    if self._stop.is_set():
                        return
                    try:
                        src = self._open()
                    except SourceError as e2:
                        log.warning("%s", e2)
                        src = _Broken(str(e2))
        finally:
            src.close()
            with self._cond:
                self._ended = True
                self._cond.notify_all()

    # -- processing loop -------------------------------------------------------------------------
    def _dispatch(self, e: Event, t_cap: float, snapshot: bytes | None) -> None:
        msg = event_message(e, self.run_id, time.time() - (time.monotonic() - t_cap))
        for s in self.sinks:
            try:
                s.send(msg, snapshot)
            except (GranvidError, OSError) as err:  # a sink's failure never stops the runner:
                # a JSON-lines file on a full disk must not silence the LED and MQTT alerts
                self.sink_failures[s.name] = self.sink_failures.get(s.name, 0) + 1
                log.warning("%s sink: %s", s.name, err)
        if e.label == OBJECT:
            self.object_events[e.type] = self.object_events.get(e.type, 0) + 1
        elif e.type == "new":
            self.new_events += 1
            self.event_frames.append(int(e.info["change_frame"]))
        if e.type == "new":
            self.latencies.append(time.monotonic() - t_cap)

    def _warm_up(self) -> None:
        """Compile the kernels on a few synthetic frames of the source's size, so the first
        real frames are not dropped while numba compiles (or loads its cache)."""
        w, h = self.size
        rng = np.random.default_rng(0)
        cz = Conceptualizer(P_max=self.config.P_max, **self.config.concept)
        img = rng.integers(0, 255, (h, w, 3), dtype=np.uint8)
        for k in range(self.config.P_max + 2):
            cz.update(np.roll(img, 3 * k, axis=1))

    def _frames(self):  # noqa: ANN202 - Iterator[Frame]
        """The newest frame each time the processing asks (the capture slot), until the source
        ends or :meth:`stop`; its capture time is kept for the latencies."""
        while True:
            with self._cond:
                while self._latest is None and not self._ended and not self._stop.is_set():
                    self._cond.wait(0.5)
                if self._latest is None:
                    return
                frame, self._t_cap = self._latest
                self._latest = None
                self._cond.notify_all()  # the capture may wait for the slot (every_frame)
            yield frame

    def run(self) -> dict[str, Any]:
        from granvid.run import run_frames

        src = self._open_at_start()  # a missing file fails here, before any thread
        if src is None:  # stopped while waiting for the camera
            return self.summary(0.0, 0.0)
        self.size, self.source_fps = src.size, src.fps
        self._warm_up()
        for s in self.sinks:
            if hasattr(s, "attach"):  # the run id, camera and size (the event database)
                s.attach(self)
            s.open()
        cap = threading.Thread(
            target=self._capture, args=(src,), name="granvid-capture", daemon=True
        )
        wall0, cpu0 = time.monotonic(), time.process_time()
        cap.start()
        try:  # the one loop of every verb: the frames from the capture, alerts as the output
            run_frames(self._frames(), self.conceptualizer.update, [_Alerts(self)], desc="watch")
        finally:
            self.stop()
            cap.join(5.0)
        wall = time.monotonic() - wall0
        cpu = time.process_time() - cpu0
        result = self.summary(wall, cpu)
        for s in self.sinks:
            if hasattr(s, "finish"):
                try:
                    s.finish(result)
                except GranvidError as err:
                    log.warning("%s sink: %s", s.name, err)
        if self._error is not None and self.processed == 0:
            raise self._error
        return result

    def summary_json(self, result: dict[str, Any], *, seconds: float, files: dict) -> dict:
        """``summary.json`` of a watch run (README, "summary.json") from :meth:`run`'s result."""
        keys = tuple(
            "frames fps events event_frames object_events dropped sink_failures sink_dropped "
            "cpu_share latency_ms".split()
        )
        return {
            "command": "watch",
            "source": str(self.config.source),
            "camera": self.config.camera,
            **{k: result[k] for k in keys},
            "seconds": round(seconds, 3),
            "size": list(self.size),
            "source_fps": self.source_fps,
            "files": files,
        }

    def summary(self, wall: float, cpu: float) -> dict[str, Any]:
        lat = np.array(self.latencies) * 1000
        flat = np.array(self.frame_latencies) * 1000
        return {
            "frames": self.processed,
            "read": self.read,
            "dropped": self.dropped,
            "events": self.new_events,
            "event_frames": sorted(self.event_frames),
            "object_events": (
                {"new": self.object_events.get("new", 0), "end": self.object_events.get("end", 0)}
                if self.conceptualizer.config.lifecycle
                else None
            ),
            "fps": round(self.processed / wall, 2) if wall > 0 else None,
            "cpu_share": round(cpu / wall, 3) if wall > 0 else None,
            "latency_ms": {
                "alert_p50": round(float(np.percentile(lat, 50)), 2) if lat.size else None,
                "alert_p95": round(float(np.percentile(lat, 95)), 2) if lat.size else None,
                "frame_p50": round(float(np.percentile(flat, 50)), 2) if flat.size else None,
                "frame_p95": round(float(np.percentile(flat, 95)), 2) if flat.size else None,
            },
            "reconnects": self.reconnects,
            "sink_failures": dict(self.sink_failures),
            # messages a sink took but could not deliver (queue full, still queued at exit)
            "sink_dropped": {s.name: s.dropped for s in self.sinks if getattr(s, "dropped", 0)},
            "error": None if self._error is None else str(self._error),
        }


class _Alerts:
    """The live runner's output: every event to every sink (a JPEG snapshot of the annotated
    frame with new events), the latencies; at the end the open events' ``end`` messages, then
    every sink closed."""

    def __init__(self, runner: LiveRunner) -> None:
        self.r = runner
        self.last: Frame | None = None

    def write(self, step: Any) -> None:
        from granvid.io.writers import annotate

        r, fc, frame = self.r, step.result, step.frame
        r.processed += 1
        for s in r.sinks:  # a sink that can never work (the broker refused our password) ends
            if getattr(s, "fatal", None) and r._error is None:  # the run, saying why
                r._error = GranvidError(f"{s.name} sink: {s.fatal}")
                r.stop()
        self.last = frame
        r.frame_latencies.append(time.monotonic() - r._t_cap)
        jpegs: dict[bool, bytes | None] = {}

        def jpeg(event: bool = False) -> bytes | None:  # the annotated frame, made once
            if event not in jpegs:
                shown = annotate(frame.image, fc.objects, frame_index=frame.index,
                                 color_by="class", label="EVENT" if event else None)  # fmt: skip
                ok, buf = cv2.imencode(".jpg", cv2.cvtColor(shown, cv2.COLOR_RGB2BGR))
                jpegs[event] = buf.tobytes() if ok else None
            return jpegs[event]

        snapshot = jpeg(True) if any(e.type == "new" for e in fc.events) else None
        for e in fc.events:
            r._dispatch(e, r._t_cap, snapshot if e.type == "new" else None)
        objects = [object_record(o) for o in fc.objects]
        for s in r.sinks:
            if hasattr(s, "observe"):
                try:
                    s.observe(frame.index, objects, jpeg)
                except (GranvidError, OSError) as err:
                    r.sink_failures[s.name] = r.sink_failures.get(s.name, 0) + 1
                    log.warning("%s sink: %s", s.name, err)

    def close(self) -> dict[str, Any]:
        r = self.r
        try:
            if self.last is not None:
                for e in r.conceptualizer.close(self.last.index, self.last.timestamp):
                    r._dispatch(e, time.monotonic(), None)
        finally:
            for s in r.sinks:
                try:
                    s.close()
                except Exception as err:  # noqa: BLE001 - closing must reach every sink
                    log.warning("%s sink: %s", s.name, err)
        return {}


def object_record(o: Any) -> dict[str, Any]:
    """One object of a frame as the sinks and the dashboard show it: id, motion class, ME,
    box (x, y, w, h in processing pixels)."""
    b = o.box
    me = o.motion_entropy
    return {"id": int(o.id), "class": o.motion_class,
            "ME": None if me is None else round(float(me), 4),
            "box": [round(b.x, 1), round(b.y, 1), round(b.w, 1), round(b.h, 1)]}  # fmt: skip


class _Broken:
    """Stands in for a source that could not be reopened: iterating raises at once."""

    description = "source"

    def __init__(self, why: str) -> None:
        self.why = why

    def __iter__(self):
        raise SourceError(self.why)

    def close(self) -> None:
        pass
