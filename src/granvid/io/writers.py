"""Writers that flush as they go, so an interrupted run keeps what it produced.

* :class:`VideoWriter` — H.264 MP4 (PyAV/FFmpeg) written as *fragmented* MP4, so the file is
  playable up to the last fragment even when the process is killed;
* :func:`annotate` — draws tracks on a frame: boxes with ids, the lower approximation filled
  translucent, the upper approximation outlined, a colour per state or class, a frame counter;
* :class:`MaskWriter` — PNG mask sequences (``%06d.png``);
* :class:`MOTWriter` — MOTChallenge ``frame,id,x,y,w,h,conf,-1,-1,-1`` text (1-based frames);
* :class:`JSONLinesWriter` and :class:`CSVWriter` — one record per line, flushed per record;
* :func:`write_summary` — ``OUT/summary.json`` with the shared key names (README, "summary.json").
"""

from __future__ import annotations

import csv
import json
import math
import os
import zlib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

import cv2
import numpy as np

from granvid.errors import ParameterError, SourceError
from granvid.types import Box, Track, TrackState

__all__ = [
    "VideoWriter",
    "MaskWriter",
    "MOTWriter",
    "JSONLinesWriter",
    "CSVWriter",
    "annotate",
    "stamp",
    "color_for",
    "write_summary",
    "SUMMARY_KEYS",
]

# RGB colours. States first; classes (ch. 7 colours of book Fig. 7.7) next.
STATE_COLORS: dict[str, tuple[int, int, int]] = {
    TrackState.MOVING.value: (255, 60, 60),
    TrackState.STOPPED.value: (255, 200, 0),
    TrackState.OCCLUDED.value: (0, 180, 255),
    TrackState.LOST.value: (160, 160, 160),
    "ContMov": (230, 30, 30),
    "RndMov": (160, 50, 200),
    "SuddChng": (30, 200, 60),
}


def color_for(key: str | int) -> tuple[int, int, int]:
    """Stable RGB colour for a state/class name or an integer id."""
    if isinstance(key, str) and key in STATE_COLORS:
        return STATE_COLORS[key]
    # crc32, not hash(): str hashes are salted per process and colours must be stable
    h = (zlib.crc32(key.encode()) if isinstance(key, str) else int(key)) * 2654435761 % 2**32
    hue = (h % 180) / 180.0
    rgb = cv2.cvtColor(np.uint8([[[int(hue * 179), 200, 255]]]), cv2.COLOR_HSV2RGB)[0, 0]
    return int(rgb[0]), int(rgb[1]), int(rgb[2])


def annotate(
    image: np.ndarray,
    tracks: Sequence[Track] = (),
    *,
    frame_index: int | None = None,
    color_by: str = "state",
    alpha: float = 0.35,
    label: str | None = None,
) -> np.ndarray:
    """Draw tracks on a copy of an RGB image.

    Parameters
    ----------
    image : ndarray, uint8, H × W × 3
    tracks : sequence of Track
        Each is drawn as its box with ``#id`` (and its motion class and recognized ``label``
        when it has them); its ``approx`` (if any) as the lower approximation
        filled translucent and the upper approximation's outline.
    frame_index : int, optional
        Printed in the top-left corner.
    color_by : {"state", "class", "id"}
        Colour per track state, per ``motion_class`` (book Fig. 7.7 colours) or per id.
    """
    out = image.copy()
    h, w = out.shape[:2]
    overlay = out.copy()

    def colour(t: Track) -> tuple[int, int, int]:
        if color_by == "class" and t.motion_class:
            return color_for(t.motion_class)
        if color_by == "id":
            return color_for(t.id)
        return color_for(t.state.value if isinstance(t.state, TrackState) else str(t.state))

    cols = [colour(t) for t in tracks]
    for t, col in zip(tracks, cols):
        if t.approx is not None:
            overlay[t.approx.lower] = col
            cnts, _ = cv2.findContours(
                t.approx.upper.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE
            )
            cv2.drawContours(out, cnts, -1, col, 1)
    if any(t.approx is not None for t in tracks):
        cv2.addWeighted(overlay, alpha, out, 1 - alpha, 0, dst=out)
    for t, col in zip(tracks, cols):
        b = t.box.clip(w, h)
        p0 = (int(round(b.x)), int(round(b.y)))
        p1 = (int(round(b.x1)) - 1, int(round(b.y1)) - 1)
        if t.state == TrackState.OCCLUDED:
            _dashed_rect(out, p0, p1, col)
        else:
            cv2.rectangle(out, p0, p1, col, 2)
        text = f"#{t.id}" + (f" {t.motion_class}" if t.motion_class else "")
        if t.diagnostics.get("label"):  # the ch. 6 recognizer's
            text += f" {t.diagnostics['label']}"
        _tag(out, text, (p0[0], p0[1]), col, above=True)
    caption = " ".join(
        s for s in ((f"frame {frame_index}" if frame_index is not None else None), label) if s
    )
    if caption:
        _tag(out, caption, (0, 0), (0, 0, 0), scale=0.4)
    return out


def _tag(
    img: np.ndarray,
    text: str,
    at: tuple[int, int],
    bg: tuple[int, int, int],
    *,
    scale: float = 0.35,
    above: bool = False,
) -> None:
    """Draw ``text`` on a filled ``bg`` box whose top-left corner is ``at`` (``above``: whose
    bottom-left corner is ``at``, moved inside the image), in black or white, whichever
    contrasts with ``bg`` (ITU-R BT.601 luma): legible on any background."""
    h, w = img.shape[:2]
    (tw, th), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    bw, bh = tw + 4, th + base + 3
    x = min(max(int(at[0]), 0), max(w - bw, 0))
    y = int(at[1]) - bh if above else int(at[1])
    y = min(max(y, 0), max(h - bh, 0))
    cv2.rectangle(img, (x, y), (x + bw - 1, y + bh - 1), bg, -1)
    luma = 0.299 * bg[0] + 0.587 * bg[1] + 0.114 * bg[2]
    fg = (0, 0, 0) if luma > 128 else (255, 255, 255)
    cv2.putText(img, text, (x + 2, y + th + 1), cv2.FONT_HERSHEY_SIMPLEX, scale, fg, 1,
                cv2.LINE_AA)  # fmt: skip


def stamp(image: np.ndarray, text: str) -> np.ndarray:
    """A copy of ``image`` with ``text`` (a timecode, say) on a dark box in its bottom-left
    corner, legible on light and dark frames."""
    out = np.ascontiguousarray(image).copy()
    _tag(out, text, (0, out.shape[0]), (0, 0, 0), scale=0.4, above=True)
    return out


def _dashed_rect(
    img: np.ndarray,
    p0: tuple[int, int],
    p1: tuple[int, int],
    col: tuple[int, int, int],
    dash: int = 4,
) -> None:
    (x0, y0), (x1, y1) = p0, p1
    for a, b, fixed, horizontal in (
        (x0, x1, y0, True),
        (x0, x1, y1, True),
        (y0, y1, x0, False),
        (y0, y1, x1, False),
    ):
        for s in range(a, b + 1, 2 * dash):
            e = min(s + dash, b)
            if horizontal:
                cv2.line(img, (s, fixed), (e, fixed), col, 1)
            else:
                cv2.line(img, (fixed, s), (fixed, e), col, 1)


class VideoWriter:
    """Write RGB frames to an MP4 file (H.264 when available, MPEG-4 Part 2 otherwise).

    The file is fragmented (``movflags=frag_keyframe+empty_moov``), so it stays playable up to
    the last written fragment when a run is interrupted. Odd frame sizes are padded by one pixel
    (H.264 with 4:2:0 chroma needs even sizes).
    """

    def __init__(self, path: str | os.PathLike[str], fps: float, size: tuple[int, int]) -> None:
        import av

        if not fps > 0:
            raise ParameterError(f"video fps must be > 0, got {fps}")
        w, h = size
        if w <= 0 or h <= 0:
            raise ParameterError(f"video size must be positive, got {w}x{h}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.size = (int(w), int(h))
        self._pad = (w % 2, h % 2)
        self._container = av.open(
            str(self.path),
            mode="w",
            options={
                "movflags": "frag_keyframe+empty_moov+default_base_moof",
                "flush_packets": "1",
            },
        )
        from fractions import Fraction

        rate = Fraction(fps).limit_denominator(1001)
        codec = "libx264" if "libx264" in av.codecs_available else "mpeg4"
        self._stream = self._container.add_stream(codec, rate=rate)
        self._stream.width, self._stream.height = w + self._pad[0], h + self._pad[1]
        self._stream.pix_fmt = "yuv420p"
        if codec == "libx264":
            self._stream.options = {"crf": "20", "preset": "veryfast", "g": str(max(1, int(fps)))}
        self._av = av
        self.frames = 0

    def write(self, image: np.ndarray) -> None:
        """Append one RGB uint8 frame of the writer's size."""
        if image.shape[1] != self.size[0] or image.shape[0] != self.size[1]:
            raise ParameterError(
                f"{self.path}: frame size {image.shape[1]}x{image.shape[0]} differs from the "
                f"video's {self.size[0]}x{self.size[1]}"
            )
        if any(self._pad):
            image = np.pad(image, ((0, self._pad[1]), (0, self._pad[0]), (0, 0)), mode="edge")
        frame = self._av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format="rgb24")
        for packet in self._stream.encode(frame):
            self._container.mux(packet)
        self.frames += 1

    def close(self) -> None:
        if self._container is not None:
            for packet in self._stream.encode():
                self._container.mux(packet)
            self._container.close()
            self._container = None

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class MaskWriter:
    """Write masks as ``folder/<prefix>%06d.png`` (boolean → 0/255; integer labels kept)."""

    def __init__(
        self, folder: str | os.PathLike[str], *, prefix: str = "", digits: int = 6
    ) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.prefix, self.digits = prefix, digits

    def path_for(self, index: int) -> Path:
        return self.folder / f"{self.prefix}{index:0{self.digits}d}.png"

    def write(self, index: int, mask: np.ndarray) -> Path:
        if mask.dtype == bool:
            data = mask.astype(np.uint8) * 255
        elif mask.dtype in (np.uint8, np.uint16):
            data = mask
        elif np.issubdtype(mask.dtype, np.integer):
            if mask.min() < 0 or mask.max() > 65535:
                raise ParameterError("integer masks must lie in 0..65535 to be written as PNG")
            data = mask.astype(np.uint16)
        else:
            raise ParameterError(f"cannot write a mask of dtype {mask.dtype} as PNG")
        p = self.path_for(index)
        if not cv2.imwrite(str(p), data):
            raise SourceError(f"{p}: cannot write PNG")
        return p

    def close(self) -> None:
        """Nothing to flush: each mask is a file of its own."""

    def __enter__(self) -> MaskWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _LineWriter:
    def __init__(self, path: str | os.PathLike[str], *, append: bool = False) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        mode = "a" if append else "w"
        self._fh: TextIO | None = open(self.path, mode, encoding="utf-8", newline="")  # noqa: SIM115

    def _line(self, text: str) -> None:
        assert self._fh is not None, "writer is closed"
        self._fh.write(text)
        self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self):  # noqa: ANN204
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class MOTWriter(_LineWriter):
    """MOTChallenge result file: ``frame,id,x,y,w,h,conf,-1,-1,-1`` with 1-based frames.

    ``write(frame_index, tracks)`` takes the 0-based granvid frame index.
    """

    def write(self, frame_index: int, tracks: Iterable[Track | tuple[int, Box, float]]) -> None:
        rows = []
        for t in tracks:
            if isinstance(t, Track):
                tid, box, conf = t.id, t.box, (1.0 if t.score is None else t.score)
            else:
                tid, box, conf = t
            rows.append(
                f"{frame_index + 1},{tid},{box.x:.2f},{box.y:.2f},{box.w:.2f},{box.h:.2f},"
                f"{conf:.4g},-1,-1,-1\n"
            )
        if rows:
            self._line("".join(rows))


class JSONLinesWriter(_LineWriter):
    """One JSON object per line, flushed per record (``append=True``: add to an existing
    file, as ``watch --jsonl`` does across runs). Boxes as ``[x, y, w, h]``, numpy values as
    numbers."""

    def write(self, record: Mapping[str, Any]) -> None:
        self._line(json.dumps(record, default=_json_default, separators=(",", ":")) + "\n")


class CSVWriter(_LineWriter):
    """CSV table with a fixed header; each ``write(row)`` is flushed."""

    def __init__(self, path: str | os.PathLike[str], fieldnames: Sequence[str]) -> None:
        super().__init__(path)
        assert self._fh is not None
        self._csv = csv.DictWriter(self._fh, fieldnames=list(fieldnames), extrasaction="raise")
        self._csv.writeheader()
        self._fh.flush()

    def write(self, row: Mapping[str, Any]) -> None:
        assert self._fh is not None, "writer is closed"
        self._csv.writerow({k: _csv_value(v) for k, v in row.items()})
        self._fh.flush()


def _csv_value(v: Any) -> Any:
    if isinstance(v, float | np.floating):
        return "" if not math.isfinite(float(v)) else f"{float(v):.6g}"
    return v


def _finite(o: Any) -> Any:
    """``o`` with every NaN or infinite float (Python or NumPy) replaced by None, so the file
    is strict JSON (``null``) that every reader takes."""
    if isinstance(o, (float, np.floating)):
        return float(o) if np.isfinite(o) else None
    if isinstance(o, Mapping):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if isinstance(o, np.ndarray):
        return _finite(o.tolist())
    return o


def _json_default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Box):
        return [o.x, o.y, o.w, o.h]
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"cannot serialise {type(o).__name__} to JSON")


# Documented once in README.md ("summary.json"); commands may add keys, none renames one.
SUMMARY_KEYS: dict[str, str] = {
    "command": "the granvid verb that wrote the file",
    "version": "granvid version",
    "source": "what was read (path, camera, URL)",
    "output": "the output folder",
    "frames": "number of frames processed",
    "fps": "frames per second of the run's frame loop, wall clock (reading, processing and "
    "writing), the first frame left out (first_frame_s)",
    "method_fps": "frames per second of the method alone (its own seconds per frame)",
    "first_frame_s": "seconds of the first frame: numba's one-off compile or cache load",
    "source_fps": "frame rate of the source",
    "seconds": "wall-clock seconds of the whole run",
    "size": "[width, height] of the processed frames",
    "objects": "number of objects (synthetic ground truth)",
    "tracks": "number of distinct track ids produced",
    "backfilled": "track-file rows for frames before a track's confirmation (--backfill)",
    "method": "the tracker used (granvid track, analyze)",
    "camera_motion_frames": "frames (0-based) where the camera moved (granvid track, analyze)",
    "coverage": "mean share of a frame's granules (ngrrb, ru, nrbfg) or pixels (prb) that a rule "
    "of the rule base covers (granvid track, book ch. 3)",
    "updates": "rule-base updates after the first learning: every frame for ru, Algorithm 1's "
    "for nrbfg (granvid track)",
    "stabilized": "frames were registered onto the first before tracking (--stabilize)",
    "config": "the tracker's configuration, every field (granvid track, analyze)",
    "events": "number of events (sudden changes: their new messages)",
    "event_frames": "frames (0-based) with events (the sudden changes' change frames)",
    "object_events": "the tracked objects' new / end counts (conceptualize, watch with --objects "
    "tracks; null otherwise)",
    "object_event_frames": "the frames (0-based) the objects appeared (new) and were last seen "
    "(end)",
    "highlights": "number of highlight frames",
    "flagged_frames": "frames (0-based) the trust indices flag as mis-tracked",
    "reduction": "share of frames needing no further processing",
    "F": "F-measure (pixels, CDnet rules)",
    "Re": "recall",
    "Pr": "precision",
    "PWC": "percentage of wrong classifications",
    "mean_iou": "mean IoU over frames (OTB one-pass evaluation)",
    "success_auc": "area under the OTB success curve",
    "precision_20": "share of frames with centre error <= 20 px",
    "MOTA": "multi-object tracking accuracy",
    "IDF1": "identity F1",
    "IDSW": "identity switches",
    "HOTA": "higher-order tracking accuracy",
    "metrics": "every measure computed, under its usual name (granvid evaluate)",
    "files": "paths of the main output files, by role",
    "benchmarks": "benchmark rows (granvid bench)",
    "scenario": "synthetic scenario name",
    "seed": "random seed",
    "truncated": "the source gave fewer frames than its container announces (corrupt file)",
    "frames_expected": "the frames the source's container announces (with truncated)",
    "primed_frames": "the first frames of a file read ahead to start the background models "
    "(--prime; 0: none was primed)",
    "interrupted": "true when the run stopped early (partial results)",
    "error": "the error that ended the run, one line (partial results kept)",
    "evaluated_frames": "frames with a ground-truth box that were evaluated (OTB)",
    "dropped": "frames dropped to keep up with a live source (granvid watch)",
    "sink_failures": "messages each alert sink failed to take, by sink (granvid watch)",
    "sink_dropped": "messages a sink took but could not deliver (queue full, at exit), by sink",
    "cpu_share": "process CPU time / wall time of the run (granvid watch)",
    "latency_ms": "capture-to-alert (new events) and capture-to-result latency, p50/p95 (ms)",
    "clutter_dropped": "track ids dropped as clutter or background (--drop-clutter)",
    "verb": "the verb granvid batch ran on each source",
    "sources": "sources in the batch (granvid batch)",
    "ok": "sources whose run ended well (granvid batch)",
    "failed": "sources whose run failed, each with its one-line error in batch.csv",
    "skipped": "sources skipped by --resume: their results were complete (granvid batch)",
    "scheduler": "the Dask scheduler's address, or LocalCluster (granvid batch)",
    "described_frames": "frames with at least one Z-number sentence (granvid describe)",
    "scenes": "frames per described scene, e.g. street, outdoor (granvid describe)",
    "granules": "the recognizer's first-layer granulation (granvid train)",
    "arch": "the recognizer's network: small or alexnet (granvid train)",
    "aspect": "the recognizer also takes each crop's box shape log(h/w) (granvid train)",
    "people": "the recognizer also weighs OpenCV's HOG people score of each box (granvid train)",
    "epochs": "training epochs (granvid train)",
    "epochs_done": "whole epochs whose weights were saved before an interrupt (granvid train)",
    "augment": "extra crops per object from moved, rescaled boxes (granvid train --augment)",
    "train_crops": "crops trained on (granvid train)",
    "test_crops": "held-back crops, from sequences never trained on (granvid train)",
    "accuracy": "share of held-back crops recognized right (granvid train)",
    "recall": "per class, the share of its held-back crops recognized (granvid train)",
    "camera": "the camera's name in MQTT topics, Home Assistant and the event database (watch)",
    "db_run": "the run's id in the event database (--db)",
    "labelled_events": "the labelled sudden-change frames of --gt-events (0-based)",
    "labelled_found": "labelled changes with an event within ±2 frames (--gt-events)",
}


def write_summary(out_dir: str | os.PathLike[str], data: Mapping[str, Any]) -> Path:
    """Write ``out_dir/summary.json``.

    Keys must be documented in :data:`SUMMARY_KEYS` (README "summary.json"), so names stay
    shared and stable across commands.
    """
    unknown = sorted(set(data) - set(SUMMARY_KEYS))
    if unknown:
        raise ParameterError(f"summary.json keys not documented in SUMMARY_KEYS: {unknown}")
    from granvid import __version__

    data = _finite({"version": __version__, **data})
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "summary.json"
    tmp = path.with_suffix(".json.tmp")
    text = json.dumps(data, indent=2, default=_json_default, allow_nan=False)
    tmp.write_text(text + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return path
