"""``granvid watch SOURCE``: conceptualize a live camera, an RTSP stream or a file replayed at
its real frame rate, and raise alerts (book §7.5.4's LED, plus MQTT, webhook, JSON lines).

Sinks combine freely: ``--gpio-pin 18 [--led-ms 500]``, ``--mqtt mqtt://user@host:1883/prefix``
(password from ``$GRANVID_MQTT_PASSWORD``; Home Assistant discovery on, ``--mqtt-discovery``),
``--webhook URL``, ``--jsonl PATH``, ``--db FILE`` (the SQLite event database of
:mod:`granvid.store`, with ``--db-max-age DAYS`` / ``--db-max-mb MB`` retention); or a YAML
file with Frigate-style names (``--config``; flags win). ``--serve`` runs the web dashboard of
``granvid serve`` in the same process (``--serve-host``, ``--serve-port``, ``--serve-token``).
The moving objects are NRFT's tracks (``--objects tracks``, the default here as in ``granvid
analyze``: sudden changes and the objects' ``new`` / ``end``; ``--tracker`` another method) or
the book's motion granules (``--objects motion``, the default of ``LiveRunner`` and
``granvid conceptualize``). The runner drops frames rather than fall behind, reconnects a
camera/stream that drops, and on SIGINT/SIGTERM ends open events, flushes and closes every
sink. With ``-o OUT`` it writes
``summary.json`` (``frames``, ``events``, ``event_frames``, ``dropped``, ``fps``,
``cpu_share``, ``latency_ms``, ``camera``).
"""

from __future__ import annotations

import argparse
import time

from granvid.cli import command

_DEFAULTS = {"height": 240, "fps": 15.0, "gpio_pin": None, "led_ms": 500}


@command("watch", "live events from a camera, stream or real-time file replay (LED, MQTT, ...)")
def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", nargs="?", help="camera index, rtsp:// URL or a video file/folder")
    p.add_argument("--config", help="YAML settings (mqtt, gpio, webhook, jsonl, detect, cameras)")
    p.add_argument("--height", type=int, default=None, help="processing height (default 240)")
    p.add_argument("--fps", type=float, default=None, help="camera read rate (default 15)")
    p.add_argument("--speed", type=float, default=1.0, help="file replay speed (1 = real time)")
    p.add_argument(
        "--every-frame",
        action="store_true",
        help="process every frame of a file (no drops; the replay slows down when processing "
        "cannot keep up); default: the newest frame wins and skipped frames are counted",
    )
    p.add_argument("--duration", type=float, help="stop after this many seconds (> 0)")
    p.add_argument(
        "--reconnect-max", type=int, default=None, metavar="N",
        help="a camera or stream that is not there or drops is retried with back-off (1 s "
        "doubling to 10 s), at start-up too; give up after N attempts in a row (default: "
        "never give up)",
    )  # fmt: skip
    from granvid.commands._common import add_clutter_arg

    add_clutter_arg(p)
    p.add_argument("--gpio-pin", type=int, default=None, help="BCM pin of the LED (e.g. 18)")
    p.add_argument("--led-ms", type=int, default=None, help="LED on-time per event (ms)")
    p.add_argument("--mqtt", help="mqtt://[user@]host[:port]/prefix")
    p.add_argument("--mqtt-password-env", default="GRANVID_MQTT_PASSWORD",
                   help="environment variable holding the MQTT password")  # fmt: skip
    p.add_argument("--mqtt-client-id", help="MQTT client id (default granvid-PID)")
    p.add_argument("--webhook", help="http(s):// URL to POST each event to")
    p.add_argument("--jsonl", help="append each event to this JSON-lines file")
    p.add_argument("--camera", help="camera name in MQTT topics, Home Assistant and the database "
                   "(default: the source's name)")  # fmt: skip
    p.add_argument("--mqtt-discovery", metavar="PREFIX", default=None,
                   help="Home Assistant discovery prefix (default homeassistant; 'off' sends "
                   "none)")  # fmt: skip
    p.add_argument("--objects", choices=("motion", "tracks"), default=None,
                   help="the moving objects: the tracks of --tracker (default) or the book's "
                   "motion granules (granvid conceptualize --objects)")  # fmt: skip
    p.add_argument(
        "--tracker",
        default=None,
        metavar="METHOD",
        help="with --objects tracks: a granvid track method without a box (nrft)",
    )
    p.add_argument(
        "--preset",
        default=None,
        help="with --objects tracks: the tracker's preset (default: its own, granular for "
        "nrft; book: the book's reading), as granvid track --preset",
    )
    p.add_argument("--db", help="SQLite event database: events, snapshots, live frames")
    p.add_argument("--db-max-age", type=float, metavar="DAYS", help="delete older events")
    p.add_argument("--db-max-mb", type=float, metavar="MB", help="keep the database this small")
    p.add_argument(
        "--serve",
        action="store_true",
        help="run the web dashboard (granvid serve) in this process; needs --db",
    )
    from granvid.commands.serve import add_bind_args

    add_bind_args(p, "serve-")
    p.add_argument(
        "-o",
        "--output",
        metavar="DIR",
        help="folder for summary.json (checked before the camera is opened)",
    )


def _settings(args: argparse.Namespace) -> dict:
    from granvid.errors import ParameterError
    from granvid.iot import load_config

    s = dict(_DEFAULTS)
    if args.config:
        s.update(load_config(args.config))
    for k in ("source", "height", "fps", "gpio_pin", "led_ms", "mqtt", "mqtt_client_id",
              "webhook", "jsonl", "camera", "db", "db_max_age", "db_max_mb", "objects",
              "tracker", "preset"):  # fmt: skip
        v = getattr(args, k, None)
        if v is not None:
            s[k] = v
    if args.mqtt_discovery is not None:
        s["mqtt_discovery"] = None if args.mqtt_discovery.lower() == "off" else args.mqtt_discovery
    if not s.get("source"):
        raise ParameterError("granvid watch needs a SOURCE (or cameras: in --config)")
    return s


def _concept(s: dict) -> dict:
    """The conceptualizer's settings (``ConceptConfig`` fields) from ``--objects`` /
    ``--tracker`` / ``--preset`` or the YAML ``detect`` section."""
    from granvid.errors import ParameterError

    # **[decision]** tracked objects by default, as ``granvid analyze``: their new / end events,
    # and no false sudden change on CDnet highway (motion granules: 5.6 per 1000 frames)
    out = {"objects": s.get("objects") or "tracks"}
    if s.get("tracker"):
        if out["objects"] != "tracks":
            raise ParameterError("--tracker (detect.tracker) needs --objects tracks")
        out["tracker"] = s["tracker"]
    if s.get("preset"):
        if out["objects"] != "tracks":
            raise ParameterError("--preset (detect.preset) needs --objects tracks")
        out["tracker_preset"] = s["preset"]
    return out


def run(args: argparse.Namespace) -> int:
    import logging
    import signal
    import sys
    import threading

    from granvid.io.writers import write_summary
    from granvid.iot import LiveRunner, WatchConfig, make_sinks

    logging.basicConfig(format="granvid watch: %(message)s", level=logging.INFO, stream=sys.stderr)
    from granvid.errors import ParameterError
    from granvid.run import prepare_output

    t0 = time.perf_counter()
    s = _settings(args)
    if args.duration is not None and not args.duration > 0:
        raise ParameterError(f"--duration must be > 0 seconds, got {args.duration}")
    if args.reconnect_max is not None and args.reconnect_max < 0:
        raise ParameterError(f"--reconnect-max must be >= 0, got {args.reconnect_max}")
    out = prepare_output(args.output, reuse=True) if args.output else None
    if args.serve and not s.get("db"):
        raise ParameterError("watch --serve needs --db FILE (the dashboard reads the database)")
    config = WatchConfig(str(s["source"]), camera=s.get("camera"))
    s["camera"] = config.camera
    server = None
    if args.serve:
        from granvid.commands.serve import ensure_db
        from granvid.serve import BackgroundServer

        ensure_db(s["db"])
        server = BackgroundServer(s["db"], host=args.serve_host, port=args.serve_port,
                                  token=args.serve_token).start()  # fmt: skip
        print(f"watch: dashboard on {server.url}", flush=True)
    sinks = make_sinks(s, password_env=args.mqtt_password_env)
    runner = LiveRunner(
        WatchConfig(
            str(s["source"]),
            camera=config.camera,
            height=s["height"],
            fps=float(s["fps"]),
            speed=args.speed,
            every_frame=args.every_frame,
            reconnect=args.reconnect_max,
            drop_clutter=args.drop_clutter,
            concept=_concept(s),
        ),
        sinks,
    )
    timer = None
    if args.duration:
        timer = threading.Timer(args.duration, runner.stop)
        timer.daemon = True
        timer.start()

    def on_signal(signum, frame):  # noqa: ANN001, ARG001
        runner.stop()

    old = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        result = runner.run()
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        if timer is not None:
            timer.cancel()
        if server is not None:
            server.stop()
    if out is not None:
        files = {k: s[k] for k in ("jsonl", "db") if s.get(k)}
        summary = runner.summary_json(result, seconds=time.perf_counter() - t0, files=files)
        write_summary(out, summary)
    if result["error"]:
        print(f"granvid watch: {result['error']}", file=sys.stderr)
    print(
        f"watch: {result['frames']} frames processed, {result['dropped']} dropped, "
        f"{result['events']} events, CPU {100 * (result['cpu_share'] or 0):.0f} %"
    )
    return 1 if result["error"] else 0  # a stream that could not be brought back, a bad file
