"""Helpers shared by the CLI verbs: common flags, progress bars, parsing of small values."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Iterator, Mapping
from typing import TYPE_CHECKING, TypeVar

from granvid.errors import ParameterError

if TYPE_CHECKING:
    from granvid.types import Track

T = TypeVar("T")


def progress(it: Iterable[T], *, total: int | None = None, desc: str = "") -> Iterator[T]:
    """tqdm progress bar on a terminal, silent when stderr is piped."""
    from tqdm import tqdm

    return iter(
        tqdm(it, total=total, desc=desc, unit="frame", disable=not sys.stderr.isatty(), leave=False)
    )


def parse_size(text: str) -> tuple[int, int]:
    """``"320x240"`` → ``(320, 240)``."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ParameterError(
            f"size must look like WIDTHxHEIGHT (e.g. 320x240), got {text!r}"
        ) from None
    if w <= 0 or h <= 0:
        raise ParameterError(f"size must be positive, got {text!r}")
    return w, h


def parse_frames(text: str | None) -> tuple[int, int | None]:
    """``--frames A:B`` (0-based, B exclusive; either side may be empty) → ``(start, stop)``."""
    if not text:
        return 0, None
    a, sep, b = text.partition(":")
    try:
        start = int(a) if a else 0
        stop = int(b) if b else None
    except ValueError:
        raise ParameterError(f"--frames must look like A:B, got {text!r}") from None
    if not sep:
        raise ParameterError(f"--frames must look like A:B, got {text!r}")
    return start, stop


def parse_params(config: type | Mapping[str, object], items: Iterable[str] | None) -> dict:
    """``--param KEY=VALUE`` items → keyword arguments for ``config`` (a config dataclass, or
    a mapping of parameter names to their defaults, :func:`granvid.track.registry.
    param_defaults`), each value converted to the type of the default."""
    import dataclasses

    if isinstance(config, Mapping):
        defaults = dict(config)
    else:
        defaults = {f.name: f.default for f in dataclasses.fields(config)}
    out: dict = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or key not in defaults:
            names = ", ".join(sorted(defaults))
            raise ParameterError(f"--param must be KEY=VALUE with KEY one of {names}; got {item!r}")
        kind = type(defaults[key])
        try:
            if kind is bool:
                if text.lower() not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError
                value = text.lower() in ("true", "1", "yes")
            else:
                value = kind(text)
        except ValueError:
            raise ParameterError(f"--param {key} needs a {kind.__name__}, got {text!r}") from None
        out[key] = value
    return out


def mot_rows(tracks: Iterable[Track], scale: tuple[float, float]) -> list:
    """``(id, box, conf)`` rows for :class:`~granvid.io.writers.MOTWriter`: MOTChallenge's
    1-based pixels, in the source's coordinates (:func:`granvid.io.sources.to_source`)."""
    from granvid.io.sources import to_source
    from granvid.types import Box

    rows = []
    for t in tracks:
        b = to_source(t.box, scale)
        rows.append((t.id, Box(b.x + 1, b.y + 1, b.w, b.h), 1.0))
    return rows


def add_source_args(p: argparse.ArgumentParser, *, height: int | None = None) -> None:
    """SOURCE plus the frame-selection flags every reading verb shares. ``height``: the verb's
    default processing height (None: the source's own); ``--height 0`` asks for the source's
    own size."""
    p.add_argument("source", help="video file, frame folder, camera index or rtsp:// URL")
    p.add_argument("--frames", metavar="A:B", help="frame range (0-based, B exclusive)")
    p.add_argument("--step", type=int, default=1, help="use every STEP-th frame")
    if height is None:
        p.add_argument("--height", type=int, help="processing height in pixels (keeps aspect)")
    else:  # Frigate's "detect" size habit: the methods' pixel parameters are set for it
        p.add_argument(
            "--height",
            type=int,
            default=height,
            help=f"processing height in pixels, keeping the aspect (default {height}: the "
            "methods' pixel parameters are set for it, so any input size gives the same result; "
            "0 = the source's own size); files are written in the source's pixels",
        )


def add_tracker_args(p: argparse.ArgumentParser) -> None:
    """``--preset`` and ``--param``, the same for every verb that tracks
    (:func:`granvid.track.registry.make_tracker`)."""
    p.add_argument(
        "--param",
        action="append",
        metavar="KEY=VALUE",
        help="set one parameter of the method (a field of NRFTConfig / RESpTmpConfig, or a "
        "baseline's keyword such as min_area); repeatable",
    )
    from granvid.track.registry import PRESETS

    p.add_argument(
        "--preset",
        choices=sorted({name for names in PRESETS.values() for name in names}),
        default="book",
        help="book (default): every method's defaults (the book's method with the documented "
        "decisions); crowd: nrft's setting for pedestrian crowds (NRFTConfig.crowd, chosen on "
        "TUD-Campus); literal: re-sptmp's steps as printed (RESpTmpConfig.literal)",
    )


def parse_box(text: str):
    """``--init-box x,y,w,h`` → :class:`~granvid.types.Box` (source pixels)."""
    from granvid.types import Box

    try:
        vals = [float(v) for v in text.replace(" ", "").split(",")]
    except ValueError:
        raise ParameterError(f"--init-box must be x,y,w,h numbers, got {text!r}") from None
    if len(vals) != 4:
        raise ParameterError(f"--init-box must have 4 numbers x,y,w,h, got {len(vals)}")
    return Box(*vals)


def init_box(args: argparse.Namespace, scale: tuple[float, float], start: int = 0):
    """The first box of a from-box tracker, at the processing size: ``--init-gt`` (an OTB file;
    its box for frame ``start``) or ``--init-box``; None when neither is given."""
    from granvid.types import Box

    if args.init_box and args.init_gt:
        raise ParameterError("give exactly one of --init-box or --init-gt")
    if args.init_gt:
        from granvid.io.groundtruth import read_otb, scale_boxes

        first = scale_boxes(read_otb(args.init_gt, zero_based=True), *scale)
        if start >= len(first):
            raise ParameterError(f"{args.init_gt} has {len(first)} boxes; none for frame {start}")
        return Box(*first[start])
    return parse_box(args.init_box).scale(*scale) if args.init_box else None


def tracker_summary(tracker, method: str) -> dict:
    """The ``summary.json`` keys of a verb that tracks: ``method``, ``config`` (every field of
    the tracker's config dataclass) and ``camera_motion_frames`` (a
    :class:`~granvid.segment.camera.Stabilized` tracker's)."""
    import dataclasses

    out: dict = {"method": method}
    config = getattr(tracker, "config", None)
    if dataclasses.is_dataclass(config):
        out["config"] = dataclasses.asdict(config)
    out["camera_motion_frames"] = list(getattr(tracker, "camera_motion_frames", []))
    return out


def camera_note(verb: str, moved: list[int], frames: int, advice: str) -> None:
    """The stderr note of a run whose camera moved (the book's methods assume it does not)."""
    if moved:
        print(
            f"granvid {verb}: note: the camera moves in {len(moved)} of {frames} frames (from "
            f"frame {moved[0]}); every method here assumes a static camera, so what was found "
            f"there is not to be trusted: {advice}",
            file=sys.stderr,
        )


def base_summary(
    command: str,
    source: str,
    frames: int,
    seconds: float,
    t0: float,
    size: tuple[int, int],
    files: dict,
    interrupted: bool,
    expected: int | None = None,
) -> dict:
    """The ``summary.json`` keys every frame-processing verb writes (README, "summary.json"):
    ``frames``, ``fps`` (processing rate, wall clock of the method alone), ``seconds`` (whole
    run), ``size``, ``files``, and ``interrupted`` when the run stopped early. ``expected``:
    the frames the source announced (``VideoSource.frame_count``); a run that was not
    interrupted yet got fewer — a video truncated or corrupt mid-file — is marked
    ``truncated`` with ``frames_expected``, and a warning names both counts on stderr."""
    import time

    out: dict = {
        "command": command,
        "source": str(source),
        "frames": frames,
        "fps": round(frames / seconds, 2) if seconds > 0 else None,
        "seconds": round(time.perf_counter() - t0, 3),
        "size": list(size),
        "files": files,
    }
    if interrupted:
        out["interrupted"] = True
    elif expected and frames < expected and sys.exc_info()[1] is None:  # an error says why
        out["truncated"], out["frames_expected"] = True, int(expected)
        print(
            f"granvid {command}: warning: {source}: {frames} of the {expected} frames its "
            "container announces could be read (truncated or corrupt); the results cover those",
            file=sys.stderr,
        )
    return out
