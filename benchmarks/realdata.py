"""The real dev sequences of ``../shared/data`` as multi-object tracking benchmarks.

Each loader returns a :class:`Sequence`: the frames at a processing height (``None``: native),
and ``gt_at(index) -> (ids, boxes)`` in those pixels for the frames that are scored (``None``
for a frame that is not). Nothing derived here is written to disk.

* **TUD-Campus** (``mot/TUD-Campus``): MOTChallenge ``gt.txt``, every frame scored.
* **CDnet highway dev** (``cdnet_highway_dev``): CDnet has per-pixel masks, no identities. A MOT
  ground truth is derived (:func:`cdnet_mot`): each scored frame's objects are the 8-connected
  components of label 255 (≥ ``min_area`` px at the processing size), and a component takes
  the id of the previous frame's component it overlaps most (one to one, maximum total overlap,
  Hungarian); any other gets a new id. Frames 470–900 (``temporalROI.txt``) are scored; the
  trackers see every frame from 1 so their background models warm up. **Limits:** two cars
  whose masks touch are one object until they part (then one of them gets a new id, an
  identity switch a tracker is charged with); a car that enters with a few pixels is an object
  from its first ``min_area`` pixels; shadows (label 50) are background, as CDnet says; the
  ``unknown`` (170) rims are not objects, so a tracker box that covers a car with its rim still
  matches at IoU 0.5 only if the rim is thin.
* **OTB Crossing** (``otb/data/Crossing``): one annotated walker among several people and cars,
  so only that walker can be scored: :func:`covering` gives the share of frames where a track
  covers him at IoU ≥ 0.5, the mean IoU of the best track, and how many ids did.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from granvid.io import open_source
from granvid.types import Frame, iou_matrix

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"

GtAt = Callable[[int], "tuple[list[int], np.ndarray] | None"]


@dataclass
class Sequence:
    name: str
    frames: list[Frame]
    gt_at: GtAt
    scale: tuple[float, float]  # processing pixels per source pixel (x, y)

    @property
    def size(self) -> tuple[int, int]:
        return self.frames[0].image.shape[1::-1]


def _frames(path: Path, height: int | None) -> tuple[list[Frame], tuple[float, float]]:
    with open_source(path, height=height) as src:
        return list(src), src.scale


def tud(height: int | None = 240) -> Sequence | None:
    from granvid.io.groundtruth import read_mot

    root = DATA / "mot" / "TUD-Campus"
    if not (root / "img1").is_dir():
        return None
    frames, scale = _frames(root / "img1", height)
    gt = read_mot(root / "gt" / "gt.txt", zero_based=True)
    gt = gt.select(gt.conf != 0).scaled(*scale)
    return Sequence("TUD-Campus", frames, lambda i: gt.at(i + 1), scale)


def cdnet_mot(root: Path, size: tuple[int, int], min_area: int = 50) -> dict[int, tuple]:
    """The derived MOT ground truth of a CDnet sequence (module docstring): 0-based frame index
    → ``(ids, boxes)`` for every frame of the temporal ROI, in a frame of ``size``."""
    from granvid.io.groundtruth import CDnetGroundTruth

    cd = CDnetGroundTruth(root)
    out: dict[int, tuple] = {}
    prev_lab, prev_ids, next_id = None, np.zeros(0, int), 1
    for f in cd.evaluable_frames():
        m = (cd.labels(f) == 255).astype(np.uint8)
        if tuple(size) != m.shape[::-1]:
            m = cv2.resize(m, tuple(size), interpolation=cv2.INTER_NEAREST)
        n, lab, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
        keep = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] >= min_area)
        keep = keep[keep > 0]
        ids = np.zeros(n, int)
        if prev_lab is not None and keep.size:
            # overlap[i, j]: pixels of the previous frame's component i under component j now
            pair = prev_lab.ravel().astype(np.int64) * n + lab.ravel()
            ov = np.bincount(pair, minlength=(prev_ids.size) * n).reshape(prev_ids.size, n)
            ov[0, :] = 0
            ov[:, 0] = 0
            ov[prev_ids == 0, :] = 0
            ov = ov[:, keep]
            r, c = linear_sum_assignment(-ov)
            for i, j in zip(r, c):
                if ov[i, j] > 0:
                    ids[keep[j]] = prev_ids[i]
        for k in keep:
            if ids[k] == 0:
                ids[k], next_id = next_id, next_id + 1
        out[f - 1] = ([int(ids[k]) for k in keep], stats[keep, :4].astype(float))
        prev_lab, prev_ids = lab, ids
    return out


def cdnet(height: int | None = 240) -> Sequence | None:
    root = DATA / "cdnet_highway_dev"
    if not (root / "input").is_dir():
        return None
    frames, scale = _frames(root / "input", height)
    gt = cdnet_mot(root, frames[0].image.shape[1::-1])
    return Sequence("CDnet highway", frames, gt.get, scale)


def crossing(height: int | None = 240) -> Sequence | None:
    from granvid.io.groundtruth import read_otb, scale_boxes

    root = DATA / "otb" / "data" / "Crossing"
    if not (root / "img").is_dir():
        return None
    frames, scale = _frames(root / "img", height)
    gt = scale_boxes(read_otb(root / "groundtruth_rect.txt", zero_based=True), *scale)
    return Sequence(
        "OTB Crossing", frames, lambda i: ([1], gt[i : i + 1]) if i < len(gt) else None, scale
    )


def primed(obj, frames: list[Frame], k: int | None = None):  # noqa: ANN001, ANN201
    """``obj`` (a tracker, conceptualizer or segmenter) with its background started from the
    first ``k`` frames (default: the CLI's ``--prime``, :data:`granvid.run.PRIME_FRAMES`), as
    ``granvid track`` / ``analyze`` on a file start it; ``k = 0`` leaves it as it is."""
    from granvid.run import PRIME_FRAMES, prime

    k = PRIME_FRAMES if k is None else k
    if k > 0 and frames:
        prime(obj, [f.image for f in frames[:k]])
    return obj


def primed_from(obj, source, height: int | None = None, k: int | None = None):  # noqa: ANN001, ANN201
    """``obj`` primed (:func:`primed`) by the first ``k`` frames of the file or folder
    ``source`` read at ``height``, for a loop that reads the source as it goes."""
    from granvid.run import PRIME_FRAMES

    k = PRIME_FRAMES if k is None else k
    if k > 0:
        with open_source(source, height=height, stop=k) as src:
            primed(obj, list(src), k)
    return obj


def covering(per_frame: list[tuple[np.ndarray, list[int], np.ndarray]]) -> dict:
    """OTB Crossing's score from ``(gt_box, track_ids, track_boxes)`` per frame: ``found`` the
    share of frames a track covers the walker at IoU ≥ 0.5, ``iou`` the mean IoU of the best
    track (0 where none), ``ids`` how many track ids covered him."""
    found, ious, ids = 0, [], set()
    for g, tid, tb in per_frame:
        best = 0.0
        if len(tb):
            io = iou_matrix(g.reshape(1, 4), np.asarray(tb).reshape(-1, 4))[0]
            k = int(np.argmax(io))
            best = float(io[k])
            if best >= 0.5:
                found += 1
                ids.add(tid[k])
        ious.append(best)
    n = max(len(per_frame), 1)
    return {"found": found / n, "iou": float(np.mean(ious)) if ious else 0.0, "ids": len(ids)}
