"""Labelled crops to train and test the recognizer on (issue "Chapter 6", SPEC §6.1-6.2).

No pretrained weights can be downloaded, so the network learns from crops with exact or real
labels, each tagged with the sequence it comes from (to split by sequence, not by frame):

* **synthetic** scenes (:mod:`granvid.synth`): ``person`` and ``car`` objects (vehicle) at
  ≥ ``min_visibility``, the jittering ``distractor`` squares as ``clutter``;
* **real** dev data in ``../shared/data``: TUD-Campus's person boxes, the vehicles of CDnet
  highway dev (the 8-connected components of its moving-object masks, label 255, of at least
  ``min_area`` px) as two sources, frames 470-699 and 760-900 (the only vehicle sequence, so
  that a later stretch can be held back), OTB Crossing's walker;
* **background** crops of every frame used: random boxes, sized like that frame's objects,
  that touch no ground-truth box (any kind).

Each crop is the box padded by ``pad`` of its size on every side, clipped to the frame and
resized to ``size × size`` (``cv2.INTER_AREA``), which loses the box's shape; each crop also
keeps its box's :func:`aspect` (``log(h / w)``), which the network can take beside the pixels
(``GrNet(aspect=True)``, ``granvid train --aspect``).
Each crop also keeps its box's HOG people score (:func:`~granvid.recognize.people.people_score`,
``people``), the evidence the shipped network weighs beside the pixels.
Frames are read at 240 px height, as the trackers process them.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from granvid.errors import ParameterError, SourceError

__all__ = ["CLASSES", "Crops", "aspect", "crop", "synthetic_crops", "real_crops"]

#: the recognizer's classes, in output order
CLASSES = ("background", "person", "vehicle", "clutter")
_KIND = {"person": 1, "car": 2, "distractor": 3}
#: the first CDnet highway frame of its later stretch (module docstring)
HIGHWAY_SPLIT = 760


@dataclass
class Crops:
    """``x``: ``N × size × size × 3`` uint8 RGB; ``y``: class index (:data:`CLASSES`);
    ``source``: the sequence (or synthetic scene and seed) each crop comes from;
    ``augmented``: the crop is one of the ``augment`` extras (never tested on); ``aspect``:
    each crop's box :func:`aspect` (0, a square, when not given); ``people``: its box's HOG
    people score (:func:`~granvid.recognize.people.people_score`; NaN when not scored)."""

    x: np.ndarray
    y: np.ndarray
    source: np.ndarray
    augmented: np.ndarray | None = None
    aspect: np.ndarray | None = None
    people: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.augmented is None:
            self.augmented = np.zeros(len(self.y), bool)
        if self.aspect is None:
            self.aspect = np.zeros(len(self.y), np.float32)
        if self.people is None:
            self.people = np.full(len(self.y), np.nan, np.float32)
        self.aspect = np.asarray(self.aspect, np.float32)
        self.people = np.asarray(self.people, np.float32)
        for name in ("aspect", "people"):
            if len(getattr(self, name)) != len(self.y):
                raise ParameterError(f"{len(getattr(self, name))} {name} values for "
                                     f"{len(self.y)} crops")  # fmt: skip

    def __len__(self) -> int:
        return len(self.y)

    def select(self, mask: np.ndarray) -> Crops:
        return Crops(self.x[mask], self.y[mask], self.source[mask], self.augmented[mask],
                     self.aspect[mask], self.people[mask])  # fmt: skip

    def counts(self) -> dict[str, int]:
        return {c: int((self.y == k).sum()) for k, c in enumerate(CLASSES)}

    @staticmethod
    def concat(parts: Iterable[Crops]) -> Crops:
        ps = [p for p in parts if len(p)]
        if not ps:
            raise ParameterError("no crops to train or test on")
        fields = ("x", "y", "source", "augmented", "aspect", "people")
        return Crops(*(np.concatenate([getattr(p, f) for p in ps]) for f in fields))


def crop(img: np.ndarray, box: Sequence[float], size: int = 32, pad: float = 0.1) -> np.ndarray:
    """The ``x y w h`` box of ``img`` padded by ``pad`` × its size, clipped, resized."""
    H, W = img.shape[:2]
    x, y, w, h = (float(v) for v in box)
    x0, y0 = int(max(0, np.floor(x - pad * w))), int(max(0, np.floor(y - pad * h)))
    x1, y1 = int(min(W, np.ceil(x + w + pad * w))), int(min(H, np.ceil(y + h + pad * h)))
    if x1 - x0 < 2 or y1 - y0 < 2:
        raise ParameterError(f"box {tuple(box)} has no pixels in a {W}×{H} frame")
    return cv2.resize(np.ascontiguousarray(img[y0:y1, x0:x1]), (size, size),
                      interpolation=cv2.INTER_AREA)  # fmt: skip


def aspect(box: Sequence[float]) -> float:
    """``log(h / w)`` of an ``x y w h`` box (sides below one pixel count as one): 0 for a
    square, > 0 tall (a person), < 0 wide (a car seen from the side)."""
    return float(np.log(max(float(box[3]), 1.0) / max(float(box[2]), 1.0)))


def _backgrounds(rng, boxes: np.ndarray, W: int, H: int, k: int) -> list[np.ndarray]:
    """Up to ``k`` boxes sized like ``boxes`` (or 24 × 48 when none) touching none of them."""
    out: list[np.ndarray] = []
    sizes = boxes[:, 2:] if len(boxes) else np.array([[24.0, 48.0]])
    for _ in range(20 * k):
        if len(out) == k:
            break
        w, h = sizes[rng.integers(len(sizes))]
        if w >= W or h >= H:
            continue
        b = np.array([rng.uniform(0, W - w), rng.uniform(0, H - h), w, h])
        if len(boxes) and np.any(
            (b[0] < boxes[:, 0] + boxes[:, 2]) & (boxes[:, 0] < b[0] + w)
            & (b[1] < boxes[:, 1] + boxes[:, 3]) & (boxes[:, 1] < b[1] + h)
        ):  # fmt: skip
            continue
        out.append(b)
    return out


def _jittered(rng, box: np.ndarray, W: int, H: int) -> np.ndarray:
    """``box`` moved by up to 15 % of its size and each side scaled by 0.8-1.25, clipped."""
    x, y, w, h = (float(v) for v in box)
    w2, h2 = w * np.exp(rng.uniform(-0.22, 0.22)), h * np.exp(rng.uniform(-0.22, 0.22))
    cx = x + w / 2 + rng.uniform(-0.15, 0.15) * w
    cy = y + h / 2 + rng.uniform(-0.15, 0.15) * h
    x0, y0 = max(0.0, cx - w2 / 2), max(0.0, cy - h2 / 2)
    return np.array([x0, y0, min(W - x0, w2), min(H - y0, h2)])


def _from_frames(frames, size, seed, source, min_side, augment=0) -> Crops:
    """Crops of ``(image, [(box, class)], all_boxes)`` frames plus one background each; with
    ``augment`` k, each object also gives k crops of jittered boxes (:func:`_jittered`, half
    of them mirrored) and each frame k more backgrounds."""
    from granvid.recognize.people import people_score

    rng = np.random.default_rng(seed)
    xs, ys, aug, asp, ppl = [], [], [], [], []
    for img, objects, every in frames:
        H, W = img.shape[:2]

        def add(c: np.ndarray, cls: int, box, extra: bool, img=img) -> None:  # noqa: ANN001
            xs.append(c)
            ys.append(cls)
            aug.append(extra)
            asp.append(aspect(box))
            ppl.append(people_score(img, box))

        for box, cls in objects:
            if min(box[2], box[3]) >= min_side:
                add(crop(img, box, size), cls, box, False)
                for k in range(augment):
                    b = _jittered(rng, np.asarray(box, float), W, H)
                    if min(b[2], b[3]) < 2:
                        continue
                    c = crop(img, b, size)
                    # (a mirrored crop keeps its box's score: people are seen from either side)
                    add(c[:, ::-1] if k % 2 == 0 else c, cls, b, True)
        bgs = _backgrounds(rng, np.asarray(every, float).reshape(-1, 4), W, H, 1 + augment)
        for k, b in enumerate(bgs):
            add(crop(img, b, size, pad=0.0), 0, b, k > 0)
    n = len(ys)
    x = np.stack(xs) if xs else np.zeros((0, size, size, 3), np.uint8)
    return Crops(x, np.asarray(ys, np.int64), np.full(n, source, dtype=object),
                 np.asarray(aug, bool), np.asarray(asp, np.float32),
                 np.asarray(ppl, np.float32))  # fmt: skip


def synthetic_crops(
    scenes: Sequence[str] = ("multi", "random-motion", "appear", "overlap"),
    seeds: Sequence[int] = (0, 1, 2, 3),
    *,
    frames: int = 150,
    step: int = 5,
    size: int = 32,
    min_visibility: float = 0.8,
    min_side: int = 6,
    augment: int = 0,
) -> Crops:
    """Crops of the synthetic scenes, every ``step``-th frame (module docstring); the source
    of a crop is ``"synthetic SCENE/SEED"``; ``augment`` as :func:`real_crops`."""
    from granvid.synth import make_scene

    parts = []
    for sc in scenes:
        for seed in seeds:
            s = make_scene(sc, frames=frames, seed=seed)

            def gen(s=s):
                for t in range(0, frames, step):
                    recs = s.records[t]
                    keep = [r for r in recs if r["visibility"] >= min_visibility]
                    objs = [(r["visible"], _KIND[r["kind"]]) for r in keep if r["kind"] in _KIND]
                    yield s.render(t)[0], objs, [r["amodal"] for r in recs]

            parts.append(_from_frames(gen(), size, seed, f"synthetic {sc}/{seed}", min_side,
                                      augment))  # fmt: skip
    return Crops.concat(parts)


def real_crops(
    root: str | Path,
    *,
    step: int = 2,
    size: int = 32,
    min_area: int = 100,
    min_side: int = 8,
    augment: int = 0,
) -> Crops:
    """Crops of the real dev data under ``root`` (``../shared/data``), every ``step``-th
    frame; sources ``"TUD-Campus"``, ``"CDnet highway 470-699"``, ``"CDnet highway 760-900"``
    and ``"OTB Crossing"``. A sequence that is not there is left out; none there is an error.
    ``augment`` k adds, per object, k crops of its box moved and rescaled (as a tracker's
    boxes are; half mirrored) and, per frame, k more backgrounds."""
    from granvid.io import open_source
    from granvid.io.groundtruth import CDnetGroundTruth, read_mot, read_otb, scale_boxes

    root = Path(root)
    parts = []
    tud = root / "mot" / "TUD-Campus"
    if (tud / "img1").is_dir():
        with open_source(tud / "img1", height=240, step=step) as src:
            fr = list(src)
            scale = src.scale
        gt = read_mot(tud / "gt" / "gt.txt", zero_based=True)
        gt = gt.select(gt.conf != 0).scaled(*scale)

        def tud_frames():
            for f in fr:
                _, boxes = gt.at(f.index + 1)
                yield f.image, [(b, 1) for b in boxes], boxes

        parts.append(_from_frames(tud_frames(), size, 0, "TUD-Campus", min_side, augment))
    hw = root / "cdnet_highway_dev"
    if (hw / "input").is_dir():
        cd = CDnetGroundTruth(hw)
        a, b = cd.temporal_roi
        with open_source(hw / "input", height=240, start=a - 1, stop=b, step=step) as src:
            fr = list(src)

        def hw_frames(lo, hi):
            for f in fr:
                if lo <= f.index + 1 <= hi:
                    boxes = cd.boxes(f.index + 1, size=f.image.shape[1::-1], min_area=min_area)
                    yield f.image, [(b, 2) for b in boxes], boxes

        # two stretches 60 frames apart, so that one can be held back (the only vehicle
        # sequence: a split by time, not by camera)
        for lo, hi in ((a, HIGHWAY_SPLIT - 61), (HIGHWAY_SPLIT, b)):
            parts.append(_from_frames(hw_frames(lo, hi), size, 1, f"CDnet highway {lo}-{hi}",
                                      min_side, augment))  # fmt: skip
    cr = root / "otb" / "data" / "Crossing"
    if (cr / "img").is_dir():
        with open_source(cr / "img", height=240, step=step) as src:
            fr = list(src)
            scale = src.scale
        gt = scale_boxes(read_otb(cr / "groundtruth_rect.txt", zero_based=True), *scale)

        def cr_frames():
            for f in fr:
                if f.index < len(gt):
                    yield f.image, [(gt[f.index], 1)], gt[f.index : f.index + 1]

        parts.append(_from_frames(cr_frames(), size, 2, "OTB Crossing", min_side, augment))
    if not parts:
        raise SourceError(f"{root}: none of TUD-Campus, CDnet highway dev, OTB Crossing is there")
    return Crops.concat(parts)
