"""Alert sinks of the live runner: an LED on a GPIO pin, MQTT, a webhook, a JSON-lines file.

Every sink has ``open()``, ``send(message, snapshot)`` and ``close()``; ``message`` is the
event dict of :func:`granvid.iot.runner.event_message` (``type`` new / update / end, a stable
``id``, ``box``, ``class``, ``ME``, frame numbers and timestamps) and ``snapshot`` the JPEG bytes
of the annotated frame (new and update events). A sink may also have ``attach(runner)``
(called before ``open``: the run id, camera name, source and size), ``observe(index, objects,
jpeg)`` (every processed frame: the objects on it and a function returning the annotated frame
as JPEG, called only by a sink that wants the picture) and ``finish(summary)`` (after the run,
with its numbers). A sink never raises into the processing loop for a
network problem: it logs one line and retries in the background. The book's IoT set-up is the
LED (Raspberry Pi 3B+, §7.5.4); MQTT follows Frigate's habits (availability topic with a last
will, an events topic, a snapshot topic) and announces its sensors to Home Assistant by MQTT
discovery; :class:`DBSink` keeps everything in the event database (:mod:`granvid.store`).
"""

from __future__ import annotations

import json
import logging
import os
import queue
import re
import threading
import time
import urllib.error
import urllib.request
import warnings
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol
from urllib.parse import urlsplit

from granvid.concept.conceptualizer import SUDDEN_CHANGE
from granvid.errors import GranvidError, ParameterError, SourceError
from granvid.io.writers import JSONLinesWriter

__all__ = [
    "Sink",
    "DBSink",
    "LEDSink",
    "MQTTSink",
    "MQTTTarget",
    "WebhookSink",
    "JSONLSink",
    "parse_mqtt_url",
]

log = logging.getLogger("granvid.iot")


class Sink(Protocol):
    name: str

    def open(self) -> None: ...

    def send(self, message: dict[str, Any], snapshot: bytes | None) -> None: ...

    def close(self) -> None: ...


def _dumps(message: dict[str, Any]) -> str:
    return json.dumps(message, separators=(",", ":"), default=float)


# -- GPIO LED ------------------------------------------------------------------------------------
class LEDSink:
    """Light an LED on BCM ``pin`` for ``led_ms`` after each new event whose label is one of
    ``labels`` (default: sudden changes, the book's alert, not objects coming and going)
    (gpiozero).

    ``pin_factory``: a gpiozero pin factory; ``None`` uses gpiozero's default (real pins on a
    Raspberry Pi) and falls back to its mock factory, with a warning, where there are no pins —
    the state changes are then visible on ``self.pin`` (a ``MockPin`` with ``.states``).
    """

    name = "gpio"

    def __init__(
        self,
        pin: int = 18,
        led_ms: int = 500,
        *,
        pin_factory: Any = None,
        labels: tuple[str, ...] = (SUDDEN_CHANGE,),
    ) -> None:
        if not 0 <= pin <= 27:
            raise ParameterError(f"--gpio-pin must be a BCM pin 0..27, got {pin}")
        if led_ms <= 0:
            raise ParameterError(f"--led-ms must be > 0, got {led_ms}")
        self.pin_no, self.led_ms, self.pin_factory = pin, led_ms, pin_factory
        self.labels = tuple(labels)
        self.led: Any = None
        self.pin: Any = None
        self.lit = 0

    def open(self) -> None:
        try:
            from gpiozero import LED
        except ImportError as e:  # pragma: no cover - the iot extra is missing
            raise ParameterError("--gpio-pin needs gpiozero: pip install 'granvid[iot]'") from e
        factory = self.pin_factory
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # gpiozero's PinFactoryFallback chain
                self.led = LED(self.pin_no, pin_factory=factory)
        except Exception as e:  # noqa: BLE001 - gpiozero raises many kinds when no pins exist
            if factory is not None:
                raise SourceError(f"GPIO pin {self.pin_no}: {e}") from None
            from gpiozero.pins.mock import MockFactory

            log.warning("no GPIO pins here (%s); using gpiozero's mock pins", type(e).__name__)
            factory = self.pin_factory = MockFactory()
            self.led = LED(self.pin_no, pin_factory=factory)
        self.pin = factory.pin(self.pin_no) if hasattr(factory, "pin") else None

    def send(self, message: dict[str, Any], snapshot: bytes | None) -> None:
        label = message.get("label", SUDDEN_CHANGE)
        if message["type"] != "new" or label not in self.labels or self.led is None:
            return
        self.lit += 1
        self.led.blink(on_time=self.led_ms / 1000.0, off_time=0.001, n=1, background=True)

    def close(self) -> None:
        if self.led is not None:
            self.led.off()
            self.led.close()
            self.led = None


# -- MQTT ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MQTTTarget:
    host: str
    port: int
    prefix: str
    user: str | None
    tls: bool

    def __str__(self) -> str:  # never shows a password (there is none in it)
        who = f"{self.user}@" if self.user else ""
        return f"{'mqtts' if self.tls else 'mqtt'}://{who}{self.host}:{self.port}/{self.prefix}"


def parse_mqtt_url(url: str) -> MQTTTarget:
    """``mqtt://[user@]host[:port][/prefix]`` (``mqtts://`` for TLS, default port 8883).

    A password in the URL is refused: it would end up in shell history and process lists; put
    it in the environment variable named by ``--mqtt-password-env``.
    """
    u = urlsplit(url)
    if u.scheme not in ("mqtt", "mqtts") or not u.hostname:
        raise ParameterError(f"--mqtt must look like mqtt://[user@]host[:port]/prefix, got {url!r}")
    if u.password is not None:
        raise ParameterError("no password in the --mqtt URL: set it in GRANVID_MQTT_PASSWORD")
    try:
        port = u.port or (8883 if u.scheme == "mqtts" else 1883)
    except ValueError:
        raise ParameterError(f"bad port in --mqtt URL {url!r}") from None
    prefix = u.path.strip("/") or "granvid"
    if any(c in prefix for c in "#+"):
        raise ParameterError(f"MQTT topic prefix may not contain '#' or '+': {prefix!r}")
    return MQTTTarget(u.hostname, port, prefix, u.username, u.scheme == "mqtts")


class MQTTSink:
    """Publish to an MQTT broker (paho-mqtt), Frigate-style topics under ``prefix``:

    * ``prefix/available``: ``online`` (retained) once connected, ``offline`` as the last will
      and on a clean exit;
    * ``prefix/events``: the event messages (JSON, QoS 1);
    * ``prefix/snapshot``: the JPEG of the latest new event (retained);
    * per camera, the states behind Home Assistant's entities (retained):
      ``prefix/CAMERA/motion`` and ``prefix/CAMERA/sudden_change`` (``ON``/``OFF``: an object is
      seen / a sudden-change event is open), ``prefix/CAMERA/objects`` (how many objects) with
      ``prefix/CAMERA/objects/attributes`` (their count per motion class, JSON).

    **Home Assistant MQTT discovery** (``discovery_prefix``, default ``homeassistant``; None
    turns it off): once connected it publishes, retained, one config message per entity —
    ``DISCOVERY/binary_sensor/granvid_CAMERA/motion/config``, ``.../sudden_change/config`` and
    ``DISCOVERY/sensor/granvid_CAMERA/objects/config`` — each with a ``unique_id``, the
    availability topic and one ``device`` per camera, so Home Assistant creates a "granvid
    CAMERA" device with two binary sensors and an object-count sensor, beside the Frigate-style
    topics above.

    Connection is asynchronous with paho's reconnect backoff (1 → ``max_backoff`` s); while the
    broker is unreachable messages wait in a queue of at most ``queue_max`` (oldest dropped,
    counted in :attr:`dropped`) and go out, in order, when it comes back.
    """

    name = "mqtt"

    def __init__(
        self,
        target: MQTTTarget | str,
        *,
        password_env: str = "GRANVID_MQTT_PASSWORD",
        client_id: str | None = None,
        queue_max: int = 1000,
        max_backoff: float = 30.0,
        camera: str = "camera",
        discovery_prefix: str | None = "homeassistant",
    ) -> None:
        self.target = parse_mqtt_url(target) if isinstance(target, str) else target
        self.camera = camera_slug(camera)
        if discovery_prefix is not None and (
            not discovery_prefix or any(c in discovery_prefix for c in "#+")
        ):
            raise ParameterError(f"bad MQTT discovery prefix {discovery_prefix!r}")
        self.discovery_prefix = discovery_prefix
        self._states: dict[str, str] = {}  # state topic -> last payload (publish on change)
        self._open_events: set[str] = set()
        self.password_env = password_env
        self.client_id = client_id or f"granvid-{os.getpid()}"
        self.queue: deque[tuple[str, bytes | str, int, bool]] = deque(maxlen=queue_max)
        self.max_backoff = max_backoff
        self.dropped = 0
        self.sent = 0
        self.connected = threading.Event()
        self._lock = threading.Lock()
        self._client: Any = None
        self._last_error: str | None = None
        #: set when the broker refuses our credentials: the runner stops with this line
        self.fatal: str | None = None

    @property
    def topics(self) -> dict[str, str]:
        p, cam = self.target.prefix, f"{self.target.prefix}/{self.camera}"
        return {"available": f"{p}/available", "events": f"{p}/events", "snapshot": f"{p}/snapshot",
                "motion": f"{cam}/motion", "sudden_change": f"{cam}/sudden_change",
                "objects": f"{cam}/objects", "attributes": f"{cam}/objects/attributes"}  # fmt: skip

    def discovery(self) -> dict[str, dict[str, Any]]:
        """Home Assistant discovery topic -> config payload, one per entity of this camera."""
        if self.discovery_prefix is None:
            return {}
        from granvid import __version__

        t, cam, node = self.topics, self.camera, f"granvid_{self.camera}"
        device = {"identifiers": [node], "name": f"granvid {cam}", "manufacturer": "granvid",
                  "model": "granvid watch", "sw_version": __version__}  # fmt: skip
        common = {"availability_topic": t["available"], "payload_available": "online",
                  "payload_not_available": "offline", "device": device}  # fmt: skip
        d = self.discovery_prefix
        return {
            f"{d}/binary_sensor/{node}/motion/config": {
                "name": "motion", "unique_id": f"{node}_motion", "device_class": "motion",
                "state_topic": t["motion"], "payload_on": "ON", "payload_off": "OFF", **common,
            },
            f"{d}/binary_sensor/{node}/sudden_change/config": {
                "name": "sudden change", "unique_id": f"{node}_sudden_change",
                "state_topic": t["sudden_change"], "payload_on": "ON", "payload_off": "OFF",
                "icon": "mdi:alert-decagram", **common,
            },
            f"{d}/sensor/{node}/objects/config": {
                "name": "objects", "unique_id": f"{node}_objects", "state_topic": t["objects"],
                "json_attributes_topic": t["attributes"], "state_class": "measurement",
                "icon": "mdi:motion-sensor", **common,
            },
        }  # fmt: skip

    def open(self) -> None:
        try:
            import paho.mqtt.client as mqtt
        except ImportError as e:  # pragma: no cover - the iot extra is missing
            raise ParameterError("--mqtt needs paho-mqtt: pip install 'granvid[iot]'") from e
        c = mqtt.Client(
            callback_api_version=mqtt.CallbackAPIVersion.VERSION2, client_id=self.client_id
        )
        if self.target.user:
            c.username_pw_set(self.target.user, os.environ.get(self.password_env))
        if self.target.tls:
            c.tls_set()
        c.will_set(self.topics["available"], "offline", qos=1, retain=True)
        c.reconnect_delay_set(min_delay=1, max_delay=int(self.max_backoff))
        c.on_connect = self._on_connect
        c.on_disconnect = self._on_disconnect
        self._client = c
        c.connect_async(self.target.host, self.target.port, keepalive=30)
        c.loop_start()

    def _on_connect(self, client: Any, userdata: Any, flags: Any, reason: Any, props: Any) -> None:
        if getattr(reason, "is_failure", False):
            msg = f"MQTT broker {self.target} refused the connection: {reason}"
            if _refuses_credentials(reason):  # no retry can fix a wrong user or password
                self.fatal = f"{msg} (check the user and ${self.password_env})"
                client.disconnect()
            if msg != self._last_error:
                log.warning(msg)
                self._last_error = msg
            return
        self._last_error = None
        log.info("MQTT connected to %s", self.target)
        client.publish(self.topics["available"], "online", qos=1, retain=True)
        for topic, config in self.discovery().items():  # again on every (re)connect, as HA
            client.publish(topic, _dumps(config), qos=1, retain=True)  # integrations do
        self.connected.set()
        self._flush()

    def _on_disconnect(
        self, client: Any, userdata: Any, flags: Any, reason: Any, props: Any
    ) -> None:
        if self.connected.is_set():
            log.warning("MQTT broker %s went away (%s); queueing events", self.target, reason)
        self.connected.clear()

    def _flush(self) -> None:
        with self._lock:
            while self.queue and self.connected.is_set():
                topic, payload, qos, retain = self.queue[0]
                info = self._client.publish(topic, payload, qos=qos, retain=retain)
                if info.rc != 0:
                    break
                self.queue.popleft()
                self.sent += 1

    def _put(self, topic: str, payload: bytes | str, qos: int, retain: bool) -> None:
        with self._lock:
            if len(self.queue) == self.queue.maxlen:
                self.dropped += 1
            self.queue.append((topic, payload, qos, retain))
        self._flush()

    def _state(self, key: str, payload: str) -> None:
        topic = self.topics[key]
        if self._states.get(topic) != payload:
            self._states[topic] = payload
            self._put(topic, payload, 1, True)

    def send(self, message: dict[str, Any], snapshot: bytes | None) -> None:
        self._put(self.topics["events"], _dumps(message), 1, False)
        if snapshot is not None and message["type"] == "new":
            self._put(self.topics["snapshot"], snapshot, 0, True)
        if message.get("label", SUDDEN_CHANGE) != SUDDEN_CHANGE:
            return  # an object's new / end: no alarm state
        if message["type"] == "end":
            self._open_events.discard(message["id"])
        else:
            self._open_events.add(message["id"])
        self._state("sudden_change", "ON" if self._open_events else "OFF")

    def observe(self, index: int, objects: list[dict[str, Any]], jpeg: Any) -> None:
        """The entities' states from this frame's objects (published when they change)."""
        counts: dict[str, int] = {}
        for o in objects:
            counts[str(o.get("class"))] = counts.get(str(o.get("class")), 0) + 1
        self._state("motion", "ON" if objects else "OFF")
        self._state("attributes", _dumps(dict(sorted(counts.items()))))
        self._state("objects", str(len(objects)))

    def close(self, *, timeout: float = 2.0) -> None:
        if self._client is None:
            return
        end = time.monotonic() + timeout
        while self.queue and self.connected.is_set() and time.monotonic() < end:
            self._flush()
            time.sleep(0.02)
        if self.connected.is_set():
            for key in ("motion", "sudden_change"):  # nothing is seen once we are gone
                self._client.publish(self.topics[key], "OFF", qos=1, retain=True)
            self._client.publish(
                self.topics["available"], "offline", qos=1, retain=True
            ).wait_for_publish(1.0)
        if self.queue:
            log.warning("MQTT: %d message(s) not delivered (broker unreachable)", len(self.queue))
        self._client.disconnect()
        self._client.loop_stop()
        self._client = None


def _refuses_credentials(reason: Any) -> bool:
    """A CONNACK that no retry fixes: bad user name or password, not authorized (MQTT 3.1.1
    codes 4 and 5, which paho maps to MQTT 5's 134 and 135)."""
    value = getattr(reason, "value", reason)
    return value in (4, 5, 134, 135)


# -- webhook -------------------------------------------------------------------------------------
class WebhookSink:
    """POST each message as JSON to ``url`` from ``workers`` background threads (bounded
    concurrency: a slow receiver delays the next POSTs by its time over ``workers``, not over
    one); a failed POST (network error or HTTP ≥ 400) is retried ``retries`` times with
    doubling delay, then given up with one logged line (``failed``). The queue holds at most
    ``queue_max`` messages; a message that finds it full, or is still queued when
    :meth:`close`'s timeout ends, is dropped with one logged line each (``dropped``)."""

    name = "webhook"

    def __init__(
        self, url: str, *, retries: int = 3, timeout: float = 2.0, backoff: float = 0.5,
        queue_max: int = 1000, workers: int = 4,
    ) -> None:  # fmt: skip
        u = urlsplit(url)
        if u.scheme not in ("http", "https") or not u.netloc:
            raise ParameterError(f"--webhook must be an http(s):// URL, got {url!r}")
        if workers < 1 or retries < 0 or queue_max < 1:
            raise ParameterError("webhook: need workers >= 1, retries >= 0 and queue_max >= 1")
        self.url, self.retries, self.timeout, self.backoff = url, retries, timeout, backoff
        self.workers = workers
        self._q: queue.Queue[dict[str, Any] | None] = queue.Queue(maxsize=queue_max)
        self._threads: list[threading.Thread] = []
        self._lock = threading.Lock()
        self.sent = 0
        self.failed = 0
        self.dropped = 0

    def open(self) -> None:
        self._threads = [
            threading.Thread(target=self._work, name=f"granvid-webhook-{k}", daemon=True)
            for k in range(self.workers)
        ]
        for t in self._threads:
            t.start()

    def _post(self, message: dict[str, Any]) -> None:
        req = urllib.request.Request(
            self.url,
            data=_dumps(message).encode(),
            headers={"Content-Type": "application/json"},
            method="POST",
        )
        with urllib.request.urlopen(req, timeout=self.timeout) as r:  # noqa: S310 - user's URL
            r.read()

    def _work(self) -> None:
        while (m := self._q.get()) is not None:
            delay = self.backoff
            for attempt in range(self.retries + 1):
                try:
                    self._post(m)
                    with self._lock:
                        self.sent += 1
                    break
                except (urllib.error.URLError, OSError, ValueError) as e:
                    if attempt == self.retries:
                        with self._lock:
                            self.failed += 1
                        log.warning(
                            "webhook %s: giving up on event %s (%s)", self.url, m.get("id"), e
                        )
                    else:
                        time.sleep(delay)
                        delay *= 2

    def _drop(self, message: dict[str, Any], why: str) -> None:
        with self._lock:
            self.dropped += 1
        log.warning("webhook %s: dropped %s of event %s (%s)", self.url, message.get("type"),
                    message.get("id"), why)  # fmt: skip

    def send(self, message: dict[str, Any], snapshot: bytes | None) -> None:
        try:
            self._q.put_nowait(message)
        except queue.Full:
            self._drop(message, "queue full")

    def close(self, *, timeout: float = 5.0) -> None:
        """Let the workers send what is queued for up to ``timeout`` seconds in all; what is
        still queued then is dropped (counted and logged)."""
        if not self._threads:
            return
        end = time.monotonic() + timeout
        for _ in self._threads:  # one stop mark per worker, after the queued messages
            try:
                self._q.put(None, timeout=max(end - time.monotonic(), 0.01))
            except queue.Full:
                break
        for t in self._threads:
            t.join(max(end - time.monotonic(), 0.0))
        while True:  # never taken by a worker in time
            try:
                m = self._q.get_nowait()
            except queue.Empty:
                break
            if m is not None:
                self._drop(m, "still queued at exit")
        self._threads = []


# -- JSON lines ----------------------------------------------------------------------------------
class JSONLSink:
    """Append each message to a JSON-lines file (flushed per line)."""

    name = "jsonl"

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._writer: JSONLinesWriter | None = None

    def open(self) -> None:
        self._writer = JSONLinesWriter(self.path, append=True)

    def send(self, message: dict[str, Any], snapshot: bytes | None) -> None:
        assert self._writer is not None, "JSONLSink.open() first"
        self._writer.write(message)

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None


# -- event database ------------------------------------------------------------------------------
def camera_slug(name: str) -> str:
    """A camera name usable in MQTT topics, ids and URLs: ``[A-Za-z0-9_-]``, the rest ``_``.

    >>> camera_slug("Front door (2)")
    'Front_door__2_'
    """
    slug = re.sub(r"[^A-Za-z0-9_-]", "_", str(name).strip())
    if not slug:
        raise ParameterError(f"camera name {name!r} has no usable character")
    return slug


class DBSink:
    """Keep the run in the event database (:class:`granvid.store.EventStore`): the run and its
    camera at :meth:`attach`, every event message with its snapshot / update frames, and every
    ``live_interval`` seconds the camera's latest annotated frame and objects (what ``granvid
    serve`` shows live); the open events ended at :meth:`close`, the run's summary at
    :meth:`finish`. ``store``: an open store or a path (opened by :meth:`attach`, so a bad path
    fails before the camera is read). An open event gets one more frame every ``clip_every``
    processed frames, up to :data:`granvid.store.FRAMES_PER_EVENT` (its clip)."""

    name = "db"

    def __init__(self, store: Any, *, camera: str = "camera", live_interval: float = 0.2,
                 clip_every: int = 2) -> None:  # fmt: skip
        from granvid.store import EventStore

        if not live_interval >= 0:
            raise ParameterError(f"live_interval must be >= 0 s, got {live_interval}")
        if clip_every < 1:
            raise ParameterError(f"clip_every must be >= 1 frame, got {clip_every}")
        self.store = store if isinstance(store, EventStore) else EventStore(store)
        self.camera = camera_slug(camera)
        self.live_interval, self.clip_every = live_interval, clip_every
        self._clips: dict[str, list[int]] = {}  # open event -> [frames kept, last frame index]
        self.run_id = ""
        self.written = 0
        self._last_live = -1e9
        self._last_index: int | None = None
        self._started = False

    def attach(self, runner: Any) -> None:
        self.run_id = runner.run_id
        self.store.start_run(self.run_id, camera=self.camera, command="watch",
                             source=str(runner.config.source), size=runner.size,
                             fps=runner.source_fps)  # fmt: skip
        self._started = True

    def open(self) -> None:
        if not self._started:
            raise GranvidError("DBSink.attach(runner) before open()")

    def send(self, message: dict[str, Any], snapshot: bytes | None) -> None:
        if message["type"] == "end":
            self._clips.pop(message["id"], None)
        elif message["type"] == "new":
            self._clips[message["id"]] = [int(snapshot is not None), int(message["frame"])]
        self.store.event(message, camera=self.camera, run_id=self.run_id, jpeg=snapshot)
        self.written += 1

    def observe(self, index: int, objects: list[dict[str, Any]], jpeg: Any) -> None:
        from granvid.store import FRAMES_PER_EVENT

        self._last_index = index
        for event_id, clip in self._clips.items():
            if index - clip[1] >= self.clip_every:
                self.store.add_frame(event_id, index, jpeg())
                clip[0] += 1
                clip[1] = index
        self._clips = {k: v for k, v in self._clips.items() if v[0] < FRAMES_PER_EVENT}
        now = time.monotonic()
        if now - self._last_live >= self.live_interval:
            self._last_live = now
            self.store.live(self.camera, frame=index, jpeg=jpeg(), objects=objects)

    def close(self) -> None:
        if self._started:
            self.store.end_run(self.run_id, camera=self.camera, at_frame=self._last_index)

    def finish(self, summary: dict[str, Any]) -> None:
        try:
            if self._started:
                self.store.end_run(self.run_id, camera=self.camera, summary=summary,
                                   at_frame=self._last_index)  # fmt: skip
        finally:
            self.store.close()


def make_sinks(settings: dict[str, Any], *, password_env: str = "GRANVID_MQTT_PASSWORD") -> list:
    """The sinks ``granvid watch``'s settings ask for (flags and YAML merged, the flat names of
    :func:`~granvid.iot.load_config`): ``gpio_pin`` (+ ``led_ms``), ``mqtt`` (+
    ``mqtt_client_id``, ``mqtt_discovery``; the password from ``password_env``), ``webhook``,
    ``jsonl``, ``db`` (+ ``db_max_age`` days, ``db_max_mb``); ``camera`` names the camera."""
    s = settings
    sinks: list = []
    camera = s.get("camera") or "camera"
    if s.get("db"):
        from granvid.store import EventStore

        age, mb = s.get("db_max_age"), s.get("db_max_mb")
        store = EventStore(s["db"], max_age=None if age is None else float(age) * 86400.0,
                           max_bytes=None if mb is None else int(float(mb) * 2**20))  # fmt: skip
        sinks.append(DBSink(store, camera=camera))
    if s.get("gpio_pin") is not None:
        sinks.append(LEDSink(int(s["gpio_pin"]), int(s.get("led_ms") or 500)))
    if s.get("mqtt"):
        sinks.append(
            MQTTSink(s["mqtt"], password_env=password_env, client_id=s.get("mqtt_client_id"),
                     camera=camera, discovery_prefix=s.get("mqtt_discovery", "homeassistant"))
        )  # fmt: skip
    if s.get("webhook"):
        sinks.append(WebhookSink(s["webhook"]))
    if s.get("jsonl"):
        sinks.append(JSONLSink(s["jsonl"]))
    return sinks
