"""Alert sinks of the live runner: an LED on a GPIO pin, MQTT, a webhook, a JSON-lines file.

Every sink has ``open()``, ``send(message, snapshot)`` and ``close()``; ``message`` is the
event dict of :func:`granvid.iot.runner.event_message` (``type`` new / update / end, a stable
``id``, ``box``, ``class``, ``ME``, frame numbers and timestamps) and ``snapshot`` the JPEG bytes
of the annotated frame (new events only). A sink never raises into the processing loop for a
network problem: it logs one line and retries in the background. The book's IoT set-up is the
LED (Raspberry Pi 3B+, §7.5.4); MQTT follows Frigate's habits (availability topic with a last
will, an events topic, a snapshot topic) so Home Assistant and friends can use it.
"""

from __future__ import annotations

import json
import logging
import os
import queue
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

from granvid.errors import ParameterError, SourceError
from granvid.io.writers import JSONLinesWriter

__all__ = [
    "Sink",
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
    """Light an LED on BCM ``pin`` for ``led_ms`` after each new event (gpiozero).

    ``pin_factory``: a gpiozero pin factory; ``None`` uses gpiozero's default (real pins on a
    Raspberry Pi) and falls back to its mock factory, with a warning, where there are no pins —
    the state changes are then visible on ``self.pin`` (a ``MockPin`` with ``.states``).
    """

    name = "gpio"

    def __init__(self, pin: int = 18, led_ms: int = 500, *, pin_factory: Any = None) -> None:
        if not 0 <= pin <= 27:
            raise ParameterError(f"--gpio-pin must be a BCM pin 0..27, got {pin}")
        if led_ms <= 0:
            raise ParameterError(f"--led-ms must be > 0, got {led_ms}")
        self.pin_no, self.led_ms, self.pin_factory = pin, led_ms, pin_factory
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
        if message["type"] != "new" or self.led is None:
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
    * ``prefix/snapshot``: the JPEG of the latest new event (retained).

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
    ) -> None:
        self.target = parse_mqtt_url(target) if isinstance(target, str) else target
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
        p = self.target.prefix
        return {"available": f"{p}/available", "events": f"{p}/events", "snapshot": f"{p}/snapshot"}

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

    def send(self, message: dict[str, Any], snapshot: bytes | None) -> None:
        self._put(self.topics["events"], _dumps(message), 1, False)
        if snapshot is not None:
            self._put(self.topics["snapshot"], snapshot, 0, True)

    def close(self, *, timeout: float = 2.0) -> None:
        if self._client is None:
            return
        end = time.monotonic() + timeout
        while self.queue and self.connected.is_set() and time.monotonic() < end:
            self._flush()
            time.sleep(0.02)
        if self.connected.is_set():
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


def make_sinks(settings: dict[str, Any], *, password_env: str = "GRANVID_MQTT_PASSWORD") -> list:
    """The sinks ``granvid watch``'s settings ask for (flags and YAML merged, the flat names of
    :func:`~granvid.iot.load_config`): ``gpio_pin`` (+ ``led_ms``), ``mqtt`` (+
    ``mqtt_client_id``; the password from ``password_env``), ``webhook``, ``jsonl``."""
    s = settings
    sinks: list = []
    if s.get("gpio_pin") is not None:
        sinks.append(LEDSink(int(s["gpio_pin"]), int(s.get("led_ms") or 500)))
    if s.get("mqtt"):
        sinks.append(
            MQTTSink(s["mqtt"], password_env=password_env, client_id=s.get("mqtt_client_id"))
        )
    if s.get("webhook"):
        sinks.append(WebhookSink(s["webhook"]))
    if s.get("jsonl"):
        sinks.append(JSONLSink(s["jsonl"]))
    return sinks
