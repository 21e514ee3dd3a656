"""Helpers shared by the CLI verbs: common flags, parsing of small values, the notes a verb
prints when a result is empty (the loop itself is :mod:`granvid.run`)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path

from granvid.errors import ParameterError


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


def add_source_args(p: argparse.ArgumentParser, *, height: int | None = None) -> None:
    """SOURCE plus the frame-selection flags every reading verb shares. ``height``: the verb's
    default processing height (None: the source's own); ``--height 0`` asks for the source's
    own size."""
    p.add_argument("source", help="video file, frame folder, camera index or rtsp:// URL")
    p.add_argument(
        "--frames", metavar="A:B", help="frame range (0-based, B exclusive; either side may be "
        "empty: 100: from frame 100 on)"
    )  # fmt: skip
    p.add_argument("--step", type=int, default=1, help="use every STEP-th frame")
    add_prime_arg(p)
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


def add_prime_arg(p: argparse.ArgumentParser) -> None:
    """``--prime K``: the first K frames of a file start the background models
    (:func:`granvid.run.run`'s ``prime_frames``)."""
    from granvid.run import PRIME_FRAMES

    p.add_argument(
        "--prime", type=int, default=PRIME_FRAMES, metavar="K",
        help=f"a file's first K frames are read ahead and the background models start from "
        f"their median, not from the first frame (default {PRIME_FRAMES}, at most 512 MiB of "
        "frames; 0: from the first frame; cameras and streams never are)",
    )  # fmt: skip


def add_tracker_args(p: argparse.ArgumentParser, *, from_box: bool = False) -> None:
    """``--method``, ``--preset`` and ``--param``, the same for every verb that tracks
    (:func:`granvid.track.registry.make_tracker`); with ``from_box`` also the from-box methods
    and their ``--init-box`` / ``--init-gt``, ``--stabilize`` and ``--self-correct``."""
    from granvid.track.registry import FROM_BOX, METHODS, PRESETS, UNSUPERVISED

    if from_box:
        p.add_argument(
            "--method", choices=METHODS, default=None,
            help=f"unsupervised: {', '.join(UNSUPERVISED)}; from a box: {', '.join(FROM_BOX)} "
            "(default: re-sptmp when a box is given, else nrft)",
        )  # fmt: skip
        p.add_argument("--init-box", metavar="X,Y,W,H",
                       help="the target on the first frame (source pixels)")  # fmt: skip
        p.add_argument(
            "--init-gt",
            metavar="FILE",
            help="OTB ground truth whose box for the first frame starts the tracker",
        )
    else:
        p.add_argument("--method", choices=UNSUPERVISED, default="nrft", help="the tracker")
    p.add_argument(
        "--param", action="append", metavar="KEY=VALUE",
        help="set one parameter of the method (a field of NRFTConfig / RESpTmpConfig, or a "
        "baseline's keyword such as min_area); repeatable",
    )  # fmt: skip
    p.add_argument(
        "--preset",
        choices=sorted({name for names in PRESETS.values() for name in names}),
        default=None,
        help="default: granular for nrft, book for the others. granular: nrft's objects from "
        "the granular segmenter, for real video (NRFTConfig.granular, measured on every real "
        "dev sequence); book: the method's own settings (the book's method with the documented "
        "decisions; for nrft NRFTConfig(), the book-literal reading); crowd: nrft's setting for "
        "pedestrian crowds (NRFTConfig.crowd, chosen on TUD-Campus); literal: re-sptmp's steps "
        "as printed (RESpTmpConfig.literal)",
    )
    p.add_argument(
        "--backfill", action=argparse.BooleanOptionalAction, default=None,
        help="write a confirmed track from the first frame it was seen into the track file and "
        "the --gt measures, not only from its confirmation (the annotated video and the events "
        "show it from its confirmation); default: on for nrft, off for the others (measured, "
        "docs/results/ch4.md)",
    )  # fmt: skip
    add_clutter_arg(p)
    if not from_box:
        return
    p.add_argument(
        "--stabilize",
        action="store_true",
        help="register every frame onto the first (camera motion from sparse features + "
        "RANSAC) before tracking, boxes mapped back to the frame; without it a moving camera "
        "is only reported (camera_motion_frames in summary.json)",
    )
    p.add_argument(
        "--self-correct", type=float, metavar="T",
        help="re-sptmp: re-track frames whose b-index exceeds T (book Fig. 5.3); off by default: "
        "it helps on no real dev sequence (docs/results/ch5.md)",
    )  # fmt: skip
    p.add_argument(
        "--self-correct-index", choices=("b", "s"), default="b",
        help="what --self-correct flags and minimises: the book's b-index, or s (the box's "
        "support on the granular foreground; T is then the s below which a frame is re-tracked)",
    )  # fmt: skip


def add_clutter_arg(p: argparse.ArgumentParser) -> None:
    """``--drop-clutter``: the recognizer of book ch. 6 drops tracks (and events) it classes as
    clutter or background (:mod:`granvid.recognize.clutter`; needs the dl extra)."""
    p.add_argument(
        "--drop-clutter", action="store_true",
        help="drop the tracks and events whose regions the ch. 6 recognizer classes as clutter "
        "or background, likely or better (needs the dl extra; granvid.recognize.clutter)",
    )  # fmt: skip


def open_tracking(args: argparse.Namespace):  # noqa: ANN201 - (VideoSource, tracker, bool)
    """Open the source of a tracking verb and build its tracker from the flags of
    :func:`add_source_args` and :func:`add_tracker_args`: ``(source, tracker, from_box)``.
    The tracker is wrapped in :class:`~granvid.segment.camera.Stabilized`, which measures the
    camera's motion and, with ``--stabilize``, registers the frames."""
    from granvid.io import open_source
    from granvid.segment.camera import Stabilized
    from granvid.track.registry import (
        backfills,
        default_preset,
        make_tracker,
        needs_box,
        param_defaults,
    )

    box = getattr(args, "init_box", None) or getattr(args, "init_gt", None)
    if args.method is None:  # a box means one target from it; no box, every moving object
        args.method = "re-sptmp" if box else "nrft"
    # --backfill / --no-backfill, or the method's default (registry.BACKFILLED)
    args.backfill = backfills(args.method, getattr(args, "backfill", None))
    params = parse_params(param_defaults(args.method), args.param)
    if args.preset is None:  # summary.json and the notes name the preset that ran
        args.preset = default_preset(args.method)
    start, stop = parse_frames(args.frames)
    height = args.height or None  # 0: the source's own size
    depth = getattr(args, "depth", None)
    if depth and getattr(args, "stabilize", False):
        raise ParameterError("--depth and --stabilize do not go together (depth is not registered)")
    src = open_source(args.source, start=start, stop=stop, step=args.step, height=height,
                      depth=depth)  # fmt: skip
    try:
        init = init_box(args, src.scale, start) if box else None
        tracker = make_tracker(
            args.method, args.preset, params, init,
            self_correct=getattr(args, "self_correct", None),
            self_correct_index=getattr(args, "self_correct_index", "b"),
        )  # fmt: skip
        if getattr(args, "drop_clutter", False):
            from granvid.recognize.clutter import ClutterFilter

            tracker = ClutterFilter(tracker)
    except BaseException:
        src.close()
        raise
    return (
        src,
        Stabilized(tracker, register=getattr(args, "stabilize", False)),
        needs_box(args.method),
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


def camera_note(verb: str, moved: list[int], frames: int, advice: str) -> None:
    """The stderr note of a run whose camera moved (the book's methods assume it does not)."""
    if moved:
        print(
            f"granvid {verb}: note: the camera moves in {len(moved)} of {frames} frames (from "
            f"frame {moved[0]}); every method here assumes a static camera, so what was found "
            f"there is not to be trusted: {advice}",
            file=sys.stderr,
        )


def add_output_args(p: argparse.ArgumentParser, *, required: bool = True) -> None:
    """``-o/--output DIR`` and ``--force`` (replace another run's results there)."""
    p.add_argument(
        "-o", "--output", required=required, metavar="DIR",
        help="output folder (made if missing; summary.json and the files go there)",
    )  # fmt: skip
    p.add_argument(
        "--force",
        action="store_true",
        help="the output folder holds another run's results: remove them first (without it "
        "the run is refused, so stale files never mix with new ones)",
    )


def output_folder(args: argparse.Namespace) -> Path:
    """Check and make ``-o`` before any work (:func:`granvid.run.prepare_output`)."""
    from granvid.run import prepare_output

    return prepare_output(args.output, force=args.force)


def add_length_arg(p: argparse.ArgumentParser, default: int | None, what: str) -> None:
    """``--length N`` (a count of frames; ``--frames`` is always a range A:B). A ``--frames N``
    of older habits gets a one-line pointer to ``--length``."""
    p.add_argument("--length", type=int, default=default, metavar="N", help=what)
    p.add_argument("--frames", dest="_old_frames", help=argparse.SUPPRESS)


def check_length(args: argparse.Namespace) -> None:
    if getattr(args, "_old_frames", None) is not None:
        raise ParameterError(
            f"--frames is a frame range (A:B) in granvid; for a count use --length "
            f"{args._old_frames}"
        )
    if args.length is not None and args.length < 1:
        raise ParameterError(f"--length must be >= 1, got {args.length}")


def track_notes(method: str, preset: str, frames: int, ids: int, moving: int, need: int) -> None:
    """Say on stderr why an unsupervised run made no track (too few frames, nothing moves,
    things move but nrft confirmed nothing)."""
    if frames < need:
        note = (f"{frames} frame(s) read; {method} needs at least {need} to label an object, "
                "so no track could be made")  # fmt: skip
    elif method == "nrft" and not ids and moving:
        hint = {
            "book": "; on real video try --preset granular (the default)",
            "granular": "; for pedestrian crowds try --preset crowd",
        }.get(preset, "")
        note = (
            f"nrft saw moving regions in {moving} of {frames} frames but confirmed no track "
            f"(no region moved consistently for P frames: see docs/results/ch4.md)"
            f"{hint}"
        )
    elif not ids and not moving:
        note = (f"nothing moves in the {frames} frames ({method} found no moving region), so "
                "there is no track")  # fmt: skip
    else:
        return
    print(f"granvid track: note: {note}", file=sys.stderr)


def headline(prefix: str, summary: Mapping, keys: Iterable[str]) -> str:
    """``prefix`` and ``KEY=value`` for each of ``keys`` the summary has (the verb's last
    line on stdout)."""
    line = prefix
    for k in keys:
        v = summary.get(k)
        if v is not None:
            line += f"  {k}={v:.3f}" if isinstance(v, float) else f"  {k}={v}"
    return line


def add_events_gt_arg(p: argparse.ArgumentParser) -> None:
    """``--gt-events FILE``: labelled sudden-change frames to score the events against."""
    p.add_argument(
        "--gt-events", metavar="FILE",
        help="labelled sudden-change frames (a granvid scene's gt.json, a JSON list or one "
        "frame per line): the report and summary.json say how many events found them (±2)",
    )  # fmt: skip


def concept_files(args: argparse.Namespace, out: Path, src, conceptualizer, **kw):  # noqa: ANN001, ANN201
    """The verb's :class:`~granvid.outputs.ConceptFiles` with the thresholds its
    conceptualizer decides by (``cont_max``, ``sudden_min``), whether it raises the objects'
    ``new`` / ``end`` (``lifecycle``) and the ``--gt-events``."""
    from granvid import outputs as o
    from granvid.io.groundtruth import read_event_frames

    inner = getattr(conceptualizer, "inner", conceptualizer)  # a clutter filter wraps one
    c = inner.config
    labelled = read_event_frames(args.gt_events) if getattr(args, "gt_events", None) else None
    return o.ConceptFiles(out, scale=src.scale, thresholds=(c.cont_max, c.sudden_min),
                          labelled=labelled, lifecycle=c.lifecycle, **kw)  # fmt: skip
