"""Live runner and alert sinks (book ch. 7 IoT): GPIO LED, MQTT (with Home Assistant
discovery), webhook, JSON lines, the event database."""

from granvid.iot.runner import LiveRunner, WatchConfig, event_message, is_live, load_config
from granvid.iot.sinks import (
    DBSink,
    JSONLSink,
    LEDSink,
    MQTTSink,
    WebhookSink,
    make_sinks,
    parse_mqtt_url,
)

__all__ = [
    "LiveRunner",
    "WatchConfig",
    "event_message",
    "is_live",
    "load_config",
    "LEDSink",
    "MQTTSink",
    "WebhookSink",
    "JSONLSink",
    "DBSink",
    "make_sinks",
    "parse_mqtt_url",
]
