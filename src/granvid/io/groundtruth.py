"""Ground-truth readers: MOTChallenge, OTB, VOT, CDnet and granvid's synthetic scenes.

Coordinate conventions
----------------------
granvid boxes are ``(x, y, w, h)`` with the origin at the top-left corner of the top-left pixel
(0-based). MOTChallenge and OTB files are *1-based*: their top-left pixel is ``(1, 1)``. The
readers return the file's numbers unchanged by default (so metrics match the official devkits,
which compare files in their own convention) and convert to granvid's 0-based convention with
``zero_based=True`` (subtracting 1 from ``x`` and ``y``). Writers of granvid results
(:class:`granvid.io.writers.MOTWriter`) write the numbers they are given; the CLI converts.

CDnet label semantics (Goyette et al. 2012): 0 static, 50 hard shadow, 85 outside the region of
interest, 170 unknown motion (boundaries), 255 motion. ``temporalROI.txt`` holds the first and
last evaluated frame numbers (1-based, inclusive).
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from granvid.errors import FormatError, SourceError
from granvid.io.sources import read_image

__all__ = [
    "MOTTable",
    "read_mot",
    "read_otb",
    "read_vot",
    "CDnetGroundTruth",
    "read_temporal_roi",
    "CDNET_STATIC",
    "CDNET_SHADOW",
    "CDNET_OUTSIDE_ROI",
    "CDNET_UNKNOWN",
    "CDNET_MOTION",
    "SynthGroundTruth",
    "read_synth",
    "scale_boxes",
    "read_event_frames",
]

CDNET_STATIC, CDNET_SHADOW, CDNET_OUTSIDE_ROI, CDNET_UNKNOWN, CDNET_MOTION = 0, 50, 85, 170, 255

_SPLIT = re.compile(r"[,\s;]+")


def _require_file(path: str | os.PathLike[str]) -> Path:
    p = Path(path)
    if not p.exists():
        raise SourceError(f"{p}: no such file")
    if not p.is_file():
        raise SourceError(f"{p}: not a file")
    return p


def _read_text(path: Path) -> str:
    """The file as text; bytes that are not UTF-8 (a binary file given by mistake) are a
    :class:`FormatError` naming the file and the byte."""
    data = path.read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FormatError(
            f"{path}: not a text file (byte {exc.start} is not UTF-8); expected a ground-truth "
            "text file"
        ) from None


def _parse_numbers(path: Path, *, min_fields: int, what: str) -> list[tuple[int, list[float]]]:
    """Numbers of each non-empty line as ``(line_number, values)``; errors name the line."""
    rows: list[tuple[int, list[float]]] = []
    for lineno, line in enumerate(_read_text(path).splitlines(), 1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        parts = [t for t in _SPLIT.split(text) if t]
        try:
            vals = [float(t) for t in parts]
        except ValueError:
            raise FormatError(f"{path}:{lineno}: expected {what}, got {text[:60]!r}") from None
        if len(vals) < min_fields:
            raise FormatError(
                f"{path}:{lineno}: expected at least {min_fields} numbers ({what}), got {len(vals)}"
            )
        if not all(np.isfinite(vals)):
            raise FormatError(f"{path}:{lineno}: non-finite number in {text[:60]!r}")
        rows.append((lineno, vals))
    return rows


def _parse_table(path: Path, *, min_fields: int, what: str) -> tuple[np.ndarray, np.ndarray]:
    """``(line numbers, N × max_fields values)`` of a numeric text table, NaN-padded.

    Fast path for the usual file (comma-separated, the same number of fields on every line):
    one vectorized conversion. Anything else, or a conversion error, goes through
    :func:`_parse_numbers`, whose messages name the offending line.
    """
    text = _read_text(path)
    lines = text.splitlines()
    keep = [i for i, t in enumerate(lines) if t.strip() and not t.lstrip().startswith("#")]
    body = [lines[i].strip().rstrip(",") for i in keep]
    if body and " " not in text and "\t" not in text:
        n = body[0].count(",") + 1
        if n >= min_fields and all(b.count(",") == n - 1 for b in body):
            try:
                vals = np.array(",".join(body).split(","), dtype=np.float64).reshape(-1, n)
            except ValueError:
                vals = None
            if vals is not None and np.all(np.isfinite(vals)):
                return np.asarray(keep, np.int64) + 1, vals
    rows = _parse_numbers(path, min_fields=min_fields, what=what)
    width = max((len(v) for _, v in rows), default=min_fields)
    arr = np.full((len(rows), width), np.nan)
    for k, (_, v) in enumerate(rows):
        arr[k, : len(v)] = v
    return np.array([ln for ln, _ in rows], np.int64), arr


# ------------------------------------------------------------------------------------------------
@dataclass
class MOTTable:
    """A MOTChallenge ``gt.txt`` / ``det.txt`` / result file as column arrays.

    ``frame`` and ``id`` are the file's integers (frames 1-based); ``boxes`` is ``N × 4``
    ``(x, y, w, h)``; ``conf`` the 7th column (for ground truth: 1 = consider, 0 = ignore; -1 when
    absent); ``cls`` the 8th column (MOT16/17 class; -1 when absent); ``visibility`` the 9th
    (1.0 when absent).
    """

    frame: np.ndarray
    id: np.ndarray
    boxes: np.ndarray
    conf: np.ndarray
    cls: np.ndarray
    visibility: np.ndarray
    path: Path | None = None

    def __len__(self) -> int:
        return int(self.frame.size)

    @property
    def frames(self) -> np.ndarray:
        """Sorted unique frame numbers."""
        return np.unique(self.frame)

    @property
    def ids(self) -> np.ndarray:
        """Sorted unique ids."""
        return np.unique(self.id)

    def at(self, frame: int) -> tuple[np.ndarray, np.ndarray]:
        """``(ids, boxes)`` of one frame (file numbering)."""
        sel = self.frame == frame
        return self.id[sel], self.boxes[sel]

    def select(self, mask: np.ndarray) -> MOTTable:
        return MOTTable(
            self.frame[mask],
            self.id[mask],
            self.boxes[mask],
            self.conf[mask],
            self.cls[mask],
            self.visibility[mask],
            self.path,
        )

    def scaled(self, sx: float, sy: float | None = None) -> MOTTable:
        """Boxes scaled for a resized video (see :func:`scale_boxes`)."""
        return MOTTable(
            self.frame,
            self.id,
            scale_boxes(self.boxes, sx, sy),
            self.conf,
            self.cls,
            self.visibility,
            self.path,
        )


def read_mot(path: str | os.PathLike[str], *, zero_based: bool = False) -> MOTTable:
    """Read a MOTChallenge text file (``frame,id,x,y,w,h[,conf[,class[,visibility]]],...``).

    Raises :class:`FormatError` naming the line for a malformed row, a frame < 1 or a negative
    box size.
    """
    p = _require_file(path)
    linenos, vals = _parse_table(p, min_fields=6, what="frame,id,x,y,w,h[,conf,class,visibility]")
    arr = np.full((vals.shape[0], 9), np.nan)
    m = min(vals.shape[1], 9)
    arr[:, :m] = vals[:, :m]
    big = 2.0**31  # beyond int32: a corrupt number, not a frame or an id
    bad = np.flatnonzero((arr[:, 0] < 1) | (arr[:, 0] >= big) | (arr[:, 0] != np.floor(arr[:, 0])))
    if bad.size:
        k = bad[0]
        raise FormatError(
            f"{p}:{linenos[k]}: frame number must be an integer 1..{big:.0f}, got {arr[k, 0]:g}"
        )
    bad = np.flatnonzero((arr[:, 1] < -1) | (arr[:, 1] >= big) | (arr[:, 1] != np.floor(arr[:, 1])))
    if bad.size:
        k = bad[0]
        raise FormatError(
            f"{p}:{linenos[k]}: id must be an integer -1..{big:.0f}, got {arr[k, 1]:g}"
        )
    bad = np.flatnonzero(~np.isfinite(arr[:, 2:6]).all(axis=1))
    if bad.size:
        k = bad[0]
        raise FormatError(f"{p}:{linenos[k]}: box x,y,w,h must be finite numbers")
    ids = arr[:, :2].astype(np.int64)
    tracked = np.flatnonzero(ids[:, 1] >= 0)  # id -1: detections, which may repeat
    if tracked.size:
        _, first, counts = np.unique(ids[tracked], axis=0, return_index=True, return_counts=True)
        if (counts > 1).any():
            pair = ids[tracked][first[np.argmax(counts > 1)]]
            rows = tracked[(ids[tracked] == pair).all(axis=1)]
            raise FormatError(
                f"{p}:{linenos[rows[1]]}: id {pair[1]} appears twice in frame {pair[0]} "
                f"(first at line {linenos[rows[0]]})"
            )
    bad = np.flatnonzero((arr[:, 4] < 0) | (arr[:, 5] < 0))
    if bad.size:
        k = bad[0]
        raise FormatError(
            f"{p}:{linenos[k]}: box width/height must be >= 0, got {arr[k, 4]}x{arr[k, 5]}"
        )
    conf = np.where(np.isnan(arr[:, 6]), -1.0, arr[:, 6])
    cls = np.where(np.isnan(arr[:, 7]), -1, arr[:, 7]).astype(np.int64)
    vis = np.where(np.isnan(arr[:, 8]), 1.0, arr[:, 8])
    boxes = arr[:, 2:6].copy()
    if zero_based:
        boxes[:, :2] -= 1.0
    return MOTTable(
        arr[:, 0].astype(np.int64), arr[:, 1].astype(np.int64), boxes, conf, cls, vis, p
    )


def read_otb(path: str | os.PathLike[str], *, zero_based: bool = False) -> np.ndarray:
    """Read an OTB ``groundtruth_rect.txt`` (or a result file) as an ``N × 4`` array.

    Values may be separated by commas, tabs or spaces (OTB mixes them). OTB is 1-based: the
    top-left pixel is ``(1, 1)``; ``zero_based=True`` subtracts 1 from ``x`` and ``y``.
    """
    p = _require_file(path)
    rows = _parse_numbers(p, min_fields=4, what="x,y,w,h")
    for lineno, vals in rows:
        if len(vals) != 4:
            raise FormatError(f"{p}:{lineno}: expected exactly 4 numbers x,y,w,h, got {len(vals)}")
    out = np.array([v for _, v in rows], dtype=np.float64).reshape(-1, 4)
    if zero_based:
        out[:, :2] -= 1.0
    return out


def read_vot(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a VOT ``groundtruth.txt``: each line a rectangle ``x,y,w,h`` or a polygon
    ``x1,y1,...,x4,y4``; polygons become their axis-aligned bounding boxes. Returns ``N × 4``.
    """
    p = _require_file(path)
    rows = _parse_numbers(p, min_fields=4, what="x,y,w,h or a polygon x1,y1,...")
    out = np.empty((len(rows), 4))
    for k, (lineno, vals) in enumerate(rows):
        if len(vals) == 4:
            out[k] = vals
        elif len(vals) >= 6 and len(vals) % 2 == 0:
            xs, ys = np.array(vals[0::2]), np.array(vals[1::2])
            out[k] = (xs.min(), ys.min(), xs.max() - xs.min(), ys.max() - ys.min())
        else:
            raise FormatError(
                f"{p}:{lineno}: expected 4 numbers or an even number >= 6 "
                f"(polygon), got {len(vals)}"
            )
    return out


def scale_boxes(boxes: np.ndarray, sx: float, sy: float | None = None) -> np.ndarray:
    """Scale ``(x, y, w, h)`` boxes for a video resized by ``(sx, sy)``
    (:attr:`granvid.io.sources.VideoSource.scale`)."""
    sy = sx if sy is None else sy
    b = np.asarray(boxes, dtype=np.float64).copy()
    b[..., 0] *= sx
    b[..., 2] *= sx
    b[..., 1] *= sy
    b[..., 3] *= sy
    return b


# ------------------------------------------------------------------------------------------------
def read_temporal_roi(path: str | os.PathLike[str]) -> tuple[int, int]:
    """CDnet ``temporalROI.txt``: first and last evaluated frame (1-based, inclusive)."""
    p = _require_file(path)
    rows = _parse_numbers(p, min_fields=2, what="first last")
    if len(rows) != 1 or len(rows[0][1]) != 2:
        raise FormatError(f"{p}: expected one line 'first last'")
    a, b = (int(v) for v in rows[0][1])
    if not 1 <= a <= b:
        raise FormatError(f"{p}:{rows[0][0]}: need 1 <= first <= last, got {a} {b}")
    return a, b


class CDnetGroundTruth:
    """A CDnet sequence's ground truth: ``groundtruth/gt%06d.png``, ``temporalROI.txt`` and
    ``ROI.bmp``.

    Frame numbers are CDnet's (1-based). :meth:`labels` returns the raw label image;
    :meth:`evaluable_frames` the frames inside the temporal ROI that have a mask.
    """

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root)
        gt_dir = self.root / "groundtruth"
        if not gt_dir.is_dir():
            raise SourceError(f"{self.root}: no groundtruth/ folder (not a CDnet sequence)")
        self._masks: dict[int, Path] = {}
        for f in gt_dir.iterdir():
            m = re.fullmatch(r"gt(\d+)\.png", f.name)
            if m:
                self._masks[int(m.group(1))] = f
        if not self._masks:
            raise SourceError(f"{gt_dir}: no gt%06d.png masks")
        roi_txt = self.root / "temporalROI.txt"
        self.temporal_roi: tuple[int, int] = (
            read_temporal_roi(roi_txt)
            if roi_txt.is_file()
            else (min(self._masks), max(self._masks))
        )
        roi_bmp = self.root / "ROI.bmp"
        self.roi: np.ndarray | None = None
        if roi_bmp.is_file():
            img = read_image(roi_bmp, cv2.IMREAD_GRAYSCALE)
            if img is None:
                raise SourceError(f"{roi_bmp}: cannot read image")
            self.roi = img > 0

    def __len__(self) -> int:
        return len(self._masks)

    @property
    def frames(self) -> list[int]:
        return sorted(self._masks)

    def evaluable_frames(self) -> list[int]:
        a, b = self.temporal_roi
        return [f for f in self.frames if a <= f <= b]

    def labels(self, frame: int) -> np.ndarray:
        """Raw CDnet labels (uint8, values 0/50/85/170/255) of a 1-based frame number."""
        try:
            p = self._masks[frame]
        except KeyError:
            raise SourceError(f"{self.root}: no ground-truth mask for frame {frame}") from None
        img = read_image(p, cv2.IMREAD_GRAYSCALE)
        if img is None:
            raise SourceError(f"{p}: cannot read mask")
        return img

    def boxes(
        self, frame: int, *, size: tuple[int, int] | None = None, min_area: int = 50
    ) -> np.ndarray:
        """Boxes (``k × 4``, ``x y w h``) of the moving-object mask's (label 255) 8-connected
        components of at least ``min_area`` pixels, in a frame resized to ``size``
        (``(width, height)``, nearest neighbour) when given. CDnet has no identities, so these
        serve detection measures."""
        m = (self.labels(frame) == 255).astype(np.uint8)
        if size is not None and tuple(size) != m.shape[::-1]:
            m = cv2.resize(m, tuple(size), interpolation=cv2.INTER_NEAREST)
        _, _, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
        keep = stats[1:, cv2.CC_STAT_AREA] >= min_area
        return stats[1:, :4][keep].astype(np.float64)


# ------------------------------------------------------------------------------------------------
@dataclass
class SynthGroundTruth:
    """Ground truth of a scene written by :mod:`granvid.synth` (``gt.json`` + mask folders).

    ``records[i]`` is the list of per-object dicts of frame ``i`` (0-based): ``id``, ``kind``,
    ``amodal`` and ``visible`` boxes ``[x, y, w, h]`` (0-based pixels; ``visible`` is ``None``
    when nothing shows), ``visibility`` (visible / total shape pixels), ``occluded``,
    ``state``. ``events`` are dicts ``frame``, ``object_id``, ``type``.
    """

    root: Path
    meta: dict[str, Any]
    records: list[list[dict[str, Any]]]
    events: list[dict[str, Any]]
    objects: list[dict[str, Any]] = field(default_factory=list)

    @property
    def frame_count(self) -> int:
        return len(self.records)

    def instance_mask(self, index: int) -> np.ndarray:
        """Instance-id mask of frame ``index`` (0 = background, else object id)."""
        p = self.root / "instances" / f"{index + 1:06d}.png"
        img = read_image(p, cv2.IMREAD_UNCHANGED)
        if img is None:
            raise SourceError(f"{p}: cannot read instance mask")
        return img

    def boxes(self, index: int, *, kind: str = "visible") -> dict[int, np.ndarray]:
        """``{id: (x, y, w, h)}`` of frame ``index`` (``kind`` = ``"visible"`` or ``"amodal"``)."""
        out = {}
        for r in self.records[index]:
            if r[kind] is not None:
                out[int(r["id"])] = np.asarray(r[kind], dtype=np.float64)
        return out


def read_synth(root: str | os.PathLike[str]) -> SynthGroundTruth:
    """Read a synthetic scene folder written by ``granvid synth``."""
    r = Path(root)
    p = _require_file(r / "gt.json")
    try:
        data = json.loads(_read_text(p))
    except json.JSONDecodeError as exc:
        raise FormatError(f"{p}:{exc.lineno}: invalid JSON ({exc.msg})") from None
    try:
        return SynthGroundTruth(
            r, data["meta"], data["frames"], data["events"], data.get("objects", [])
        )
    except KeyError as exc:
        raise FormatError(f"{p}: missing key {exc.args[0]!r}") from None


def read_event_frames(path: str | os.PathLike[str]) -> list[int]:
    """The labelled sudden-change frames (0-based) of ``path``, sorted and unique: a granvid
    scene's ``gt.json`` (its ``events`` with ``"sudden": true``), a JSON list of frame numbers
    or of objects with a ``frame``, or a text file with one frame number per line (``#``
    comments). A malformed file is a :class:`FormatError` naming it."""
    import json

    p = _require_file(path)
    text = _read_text(p)
    if p.suffix.lower() == ".json":
        try:
            doc = json.loads(text)
        except ValueError as e:
            raise FormatError(f"{p}: not valid JSON ({e})") from None
        items = doc.get("events") if isinstance(doc, dict) else doc
        if not isinstance(items, list):
            raise FormatError(f"{p}: expected a list of frames or a scene's 'events' list")
        frames = []
        for k, it in enumerate(items):
            if isinstance(it, dict):
                if isinstance(doc, dict) and not it.get("sudden", False):
                    continue  # a scene's appear / leave events are not sudden changes
                it = it.get("frame")
            if isinstance(it, bool) or not isinstance(it, int | float) or it < 0:
                raise FormatError(f"{p}: item {k} is not a frame number ({it!r})")
            frames.append(int(it))
        return sorted(set(frames))
    frames = []
    for i, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        try:
            v = int(line)
        except ValueError:
            raise FormatError(f"{p}:{i}: expected one frame number, got {line!r}") from None
        if v < 0:
            raise FormatError(f"{p}:{i}: frame numbers are 0-based and >= 0, got {v}")
        frames.append(v)
    return sorted(set(frames))
