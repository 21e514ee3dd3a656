"""The ``granvid`` command line.

One verb per task. Each verb lives in its own module under :mod:`granvid.commands` and registers
itself with :func:`command`; adding a verb means adding a module, nothing else changes. Heavy
imports happen inside each verb's ``run`` so ``granvid --help`` stays fast.

Exit codes: 0 success, 1 runtime error, 2 usage error (a bad flag or an impossible parameter),
130 interrupted. A :class:`~granvid.errors.GranvidError` prints one line on stderr, never a
traceback (``GRANVID_DEBUG=1`` shows it).
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from granvid import __version__
from granvid.errors import GranvidError

__all__ = ["main", "command", "Command"]


@dataclass
class Command:
    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int | None]


_REGISTRY: dict[str, Command] = {}


def command(name: str, help: str):  # noqa: A002 - mirrors argparse
    """Register a verb: decorate a ``configure(parser)`` function whose module defines ``run``.

    Usage::

        @command("info", "show what a video source holds")
        def configure(p): p.add_argument("source")
        def run(args): ...
    """

    def deco(configure: Callable[[argparse.ArgumentParser], None]):
        mod = sys.modules[configure.__module__]
        _REGISTRY[name] = Command(name, help, configure, lambda a: mod.run(a))
        return configure

    return deco


def _load_commands() -> None:
    import granvid.commands as pkg

    for info in pkgutil.iter_modules(pkg.__path__):
        if not info.name.startswith("_"):
            importlib.import_module(f"{pkg.__name__}.{info.name}")


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C's KeyboardInterrupt would be (so every verb handles both;
    a verb that re-raises a plain KeyboardInterrupt after saving its results still exits as
    terminated: the signal is remembered)."""


_signalled: list[int] = []


def _terminate(signum, frame) -> None:  # noqa: ANN001, ARG001
    _signalled.append(signum)
    raise Terminated


class _Help(argparse.HelpFormatter):
    """Every option's default in its help (``(default: 240)``), unless the text already says
    it or there is none to show (no value, a flag that is off)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        d = action.default
        if d in (None, False, argparse.SUPPRESS) or "default" in text or not action.option_strings:
            return text
        return f"{text} (default: %(default)s)"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, as argparse does, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    _load_commands()
    parser = _Parser(prog="granvid", description="Granular video computing with rough sets.")
    parser.add_argument("--version", action="version", version=f"granvid {__version__}")
    sub = parser.add_subparsers(dest="verb", metavar="COMMAND", parser_class=_Parser)
    for name in sorted(_REGISTRY):
        c = _REGISTRY[name]
        p = sub.add_parser(name, help=c.help, description=c.help, formatter_class=_Help)
        c.configure(p)
    return parser


def _quiet_decoders() -> None:
    """OpenCV's and FFmpeg's own log lines (``[ERROR:0@1.2] global cap_ffmpeg_impl...``,
    ``moov atom not found``) would come before granvid's one-line error and bury it; they are
    silenced unless ``GRANVID_DEBUG`` is set (or the user set the variables). Must run before
    cv2 is imported."""
    if os.environ.get("GRANVID_DEBUG"):
        return
    os.environ.setdefault("OPENCV_LOG_LEVEL", "SILENT")
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")  # AV_LOG_QUIET
    if "cv2" in sys.modules:  # imported already (a test, an embedding program)
        log = sys.modules["cv2"].utils.logging
        log.setLogLevel(log.LOG_LEVEL_SILENT)


def main(argv: Sequence[str] | None = None) -> int:
    _quiet_decoders()
    parser = build_parser()
    args = parser.parse_args(argv)
    if not args.verb:
        parser.print_help(sys.stderr)
        return 2
    import signal
    import threading

    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread:
        # SIGTERM (a service manager, `kill`) ends a run as Ctrl-C does: the verbs keep their
        # partial results and write summary.json with "interrupted": true (watch installs its
        # own handler, which stops the live runner); the caller's handler comes back after
        previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return _run(args)
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)


def _run(args: argparse.Namespace) -> int:
    import signal

    _signalled.clear()
    try:
        rc = _REGISTRY[args.verb].run(args)
    except KeyboardInterrupt:
        if _signalled:
            print(f"granvid {args.verb}: terminated", file=sys.stderr)
            return 128 + signal.SIGTERM
        print(f"granvid {args.verb}: interrupted", file=sys.stderr)
        return 130
    except GranvidError as exc:
        if os.environ.get("GRANVID_DEBUG"):
            raise
        print(f"granvid {args.verb}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:
        return 0
    except OSError as exc:  # -o on a file, a full disk, a read-only place: one line, no traceback
        if os.environ.get("GRANVID_DEBUG"):
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"granvid {args.verb}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    return int(rc or 0)
