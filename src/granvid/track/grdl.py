"""GrDLODT: granulated deep-learning object detection and tracking (book ch. 6, SPEC §6.1).

Per frame ``f_t`` (with ``f_{t−1}``):

1. **Granules and change.** ``δ_t = |f_t − f_{t−1}|`` (gray), and the granules of ``f_t``:
   equal 3×3 windows, the quadtree or arbitrary spatio-color granules (Eq. 3.1, ``Thr`` 30) —
   ``granules``.
2. **Threshold of minimum roughness** ``T_O`` on the granulated ``δ_t``: with per-granule
   ``(min δ, max δ, size)`` the roughness curves ``RO_T``, ``RB_T`` of SPEC §1.3
   (:func:`granvid.rough.entropy.roughness_curves`). **[reconstruction]** "start at T = 30 and
   lower it by 5 while the object set is empty": the candidates are ``T = t_start, t_start −
   t_step, …, t_step``; a candidate is admissible when its object set (the upper object
   approximation, granules with ``max δ > T``) is not empty; ``T_O`` is the admissible one of
   least ``RO_T + RB_T``, the higher ``T`` on ties (:func:`minimum_roughness_threshold`).
   ``threshold="max-entropy"`` takes the ch. 2 threshold ``argmax RE_T`` instead (SPEC §1.3,
   with the noise rule). No admissible candidate: no change this frame.
3. **Object model** ``Ob_t`` (``evidence="difference"``, the book's): the granules of ``f_t``
   with changed pixels at ``T_O`` — **[decision]** ``beta`` (default 0.1) asks that more than
   that share of a granule's pixels changed (variable precision, Ziarko 1993; ``beta=0`` is
   the upper object approximation as SPEC states it) — less the granules larger than
   ``max_granule`` of the frame (a road or sky granule touched by a moving edge is not an
   object). The spatio-color granules fill an object whose edges moved out to its colour
   boundaries. ``evidence="granular"`` **[decision, the default]** takes ``Ob_t`` from the
   project's granular foreground instead
   (:class:`~granvid.segment.granular.GranularSegmenter`: spatio-color granules over a
   long-horizon three-point background, so ``granules``, ``beta`` and ``max_granule`` do not
   apply): on the three real dev sequences it is ahead of the frame difference on CDnet highway
   (MOTA 0.551 vs 0.321 unprimed, 0.621 primed) and OTB Crossing, and level on TUD-Campus,
   where every tracker here fails (``docs/results/ch6.md``). Its background starts from the
   median of a file's first frames when they are read ahead (:meth:`GrDLTracker.prime`,
   ``granvid track --prime``, as every background model of the project). ``Ob_t`` is cleaned
   (3×3 opening, closing) and split into its 8-connected objects of at least ``min_area``
   pixels.
4. **Background model** ``Bg`` **computed once** (``hold_static``): the pixels of granules that
   do not change (``max δ ≤ T_O``), each taken from the first frame in which it is still; after
   ``bg_frames`` frames the pixels still unseen take that frame's values and ``Bg`` is frozen.
   **[reconstruction]** It tells static from moving: a confirmed track that finds no moving
   object, whose box differs from ``Bg`` (mean gray ``|f_t − Bg| > T_O``) and still shows what
   it showed when last matched, is a *static* object (state ``stopped``) and is held. Off by
   default: on every real dev sequence the hold lowered MOTA (it holds people whose blobs
   merely broke up).
5. **Recognition** (:class:`granvid.recognize.clutter.TrackLabels`): each track's region is
   cropped (32 × 32) and recognized by the granulated network of
   :mod:`granvid.recognize.network` (the shipped weights, or a ``weights`` file of
   ``granvid train``) on the track's first frame and every ``recognize_every`` frames after;
   the class probabilities are averaged over the track's life; its label (``background``,
   ``person``, ``vehicle``, ``clutter``) is their argmax. ``weights="none"`` tracks without
   recognition (and without PyTorch). ``--drop-clutter``
   (:class:`~granvid.recognize.clutter.ClutterFilter`) drops the tracks labelled clutter or
   background with these labels.
6. **Association** **[reconstruction]** (SPEC: "nearest centroid / overlap"): objects and
   tracks are matched one to one by the Hungarian algorithm on ``1 − IoU`` among pairs that
   overlap or whose centroids are within ``max_distance`` × the track's larger side; a track is
   reported from its ``min_hits``-th consecutive match on (its ``tentative`` diagnostic then
   lists the frames and boxes of the matches before, which the track file backfills:
   :func:`granvid.outputs.tracks.tentative_boxes`), and dropped after ``max_missed`` frames
   without a moving or static match.

Each :class:`~granvid.types.Track` carries ``label``, ``label_score`` (the recognizer's mean
probability of the label, also the track's ``score``) and ``static`` in its diagnostics, which
``granvid describe`` turns into Z-numbers (:mod:`granvid.outputs.describe`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from granvid.errors import ParameterError, check_choice
from granvid.granules import Quadtree, SpatioColor, windows
from granvid.recognize.clutter import TrackLabels, default_model
from granvid.rough.entropy import optimal_threshold, roughness_curves
from granvid.segment.granular import open_close, regions
from granvid.types import Box, Frame, Track, TrackState, as_image, iou_matrix, to_uint8

__all__ = ["GrDLConfig", "GrDLTracker", "minimum_roughness_threshold"]

GRANULATIONS = ("windows", "quadtree", "spatio-color")


@dataclass(frozen=True)
class GrDLConfig:
    """GrDLODT's parameters (module docstring)."""

    granules: str = "spatio-color"
    thr: float = 30.0
    threshold: str = "min-roughness"
    t_start: int = 30
    t_step: int = 5
    evidence: str = "granular"
    max_granule: float = 0.02
    beta: float = 0.1
    min_area: int = 40
    bg_frames: int = 25
    hold_static: bool = False
    max_distance: float = 1.0
    min_hits: int = 3
    max_missed: int = 10
    weights: str = "shipped"
    recognize_every: int = 5

    def __post_init__(self) -> None:
        check_choice("granules", self.granules, GRANULATIONS)
        check_choice("threshold", self.threshold, ("min-roughness", "max-entropy"))
        check_choice("evidence", self.evidence, ("difference", "granular"))
        if not (0 < self.t_step <= self.t_start < 256):
            raise ParameterError("need 0 < t_step <= t_start < 256")
        if not 0 <= self.beta < 1:
            raise ParameterError(f"beta must be in [0, 1), got {self.beta}")
        if not 0 < self.max_granule <= 1:
            raise ParameterError(f"max_granule must be in (0, 1], got {self.max_granule}")
        if self.min_area < 1 or self.bg_frames < 1 or self.min_hits < 1 or self.max_missed < 0:
            raise ParameterError("need min_area, bg_frames, min_hits >= 1 and max_missed >= 0")
        if not self.max_distance >= 0 or self.recognize_every < 1 or not self.thr > 0:
            raise ParameterError("need max_distance >= 0, recognize_every >= 1 and thr > 0")


def minimum_roughness_threshold(
    dmin: np.ndarray, dmax: np.ndarray, size: np.ndarray, t_start: int = 30, t_step: int = 5
) -> int | None:
    """``T_O`` of step 2 (module docstring) from per-granule ``min δ``, ``max δ`` and sizes;
    ``None`` when no candidate has a non-empty object set.

    >>> minimum_roughness_threshold(np.array([0, 0, 40]), np.array([2, 50, 60]), np.ones(3))
    30
    >>> minimum_roughness_threshold(np.array([0, 0]), np.array([3, 4]), np.ones(2)) is None
    True
    """
    dmax = np.asarray(dmax)
    ro, rb = roughness_curves(dmin, dmax, size)
    top = int(dmax.max(initial=0))
    best, best_r = None, np.inf
    for t in range(t_start, 0, -t_step):
        if top > t and ro[t] + rb[t] < best_r:  # object set not empty; the higher T on ties
            best, best_r = t, ro[t] + rb[t]
    return best


@dataclass
class _Track:
    id: int
    box: Box
    hits: int = 1
    missed: int = 0
    static: bool = False
    confirmed: bool = False
    patch: np.ndarray | None = None
    tentative: list | None = None  # (frame, box) matched before confirmed


class GrDLTracker:
    """GrDLODT (module docstring): ``update(frame) -> list[Track]``."""

    def __init__(self, config: GrDLConfig | None = None, *, model: Any = None) -> None:
        self.config = c = config or GrDLConfig()
        if c.granules == "spatio-color":
            self._granulate = SpatioColor(c.thr)
        elif c.granules == "quadtree":
            self._granulate = Quadtree()
        self._seg = None
        if c.evidence == "granular":
            from granvid.segment.granular import GranularSegmenter

            self._seg = GranularSegmenter(thr=c.thr)
        if model is None and c.weights != "none":
            model = default_model(None if c.weights == "shipped" else c.weights)
        self.labels = None if model is None else TrackLabels(model, c.recognize_every)
        self._prev: np.ndarray | None = None
        self._windows: Any = None
        self._bg: np.ndarray | None = None
        self._bg_known: np.ndarray | None = None
        self._bg_seen = 0
        self._tracks: list[_Track] = []
        self._next_id = 1
        self._index = 0
        #: boxes (k × 4, x y w h) of the frame's moving objects (step 3)
        self.detections = np.zeros((0, 4))
        #: the frame's threshold ``T_O`` (``None``: nothing changed)
        self.threshold: int | None = None
        #: the frame's object model ``Ob_t`` (H × W bool)
        self.object_mask: np.ndarray | None = None

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """With the granular evidence (the default), its segmenter's background starts at the
        median of ``images`` — the first frames of a file, as ``granvid track --prime`` reads
        them ahead (:meth:`~granvid.segment.granular.GranularSegmenter.prime`) — before the
        first :meth:`update`; the book's frame-difference evidence has no background to
        prime (False). ``Bg`` (step 4, ``hold_static``) is still computed once from the frames
        as they come."""
        if self._seg is None:
            return False
        if self._prev is not None:
            raise ParameterError("prime GrDLODT before its first frame")
        return self._seg.prime(images)

    # -- steps 1-3 ----------------------------------------------------------------------------
    def _granulation(self, img: np.ndarray, gray: np.ndarray) -> Any:
        c = self.config
        if c.granules == "windows":  # the same 3×3 windows every frame
            if self._windows is None or self._windows.shape != gray.shape:
                self._windows = windows(gray.shape, 3)
            return self._windows
        if c.granules == "quadtree":
            return self._granulate(gray)
        return self._granulate(img)

    def _objects(self, img: np.ndarray, gray: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``Ob_t`` (step 3) and, through the granules, ``T_O`` and the still pixels for Bg."""
        c = self.config
        H, W = gray.shape
        if self._seg is not None:
            ob = self._seg.apply(img)
            g = self._seg.granulation
        else:
            g = self._granulation(img, gray)
            ob = np.zeros((H, W), bool)
        if self._prev is None or (self._seg is not None and not c.hold_static):
            self.threshold = None  # granular evidence needs δ_t only for Bg's static test
            return ob, np.ones((H, W), bool)
        delta = cv2.absdiff(gray, self._prev)
        lo, hi = g.minmax(delta)
        size = g.size
        if c.threshold == "min-roughness":
            t = minimum_roughness_threshold(lo, hi, size, c.t_start, c.t_step)
        else:
            t = optimal_threshold(lo.astype(np.int64), hi.astype(np.int64), size).threshold
        self.threshold = t
        if t is None:
            return ob, np.ones((H, W), bool)
        changed_g = hi > t
        still = ~np.take(changed_g, g.labels)
        if self._seg is None:
            obj = changed_g & (size <= c.max_granule * H * W)
            if c.beta > 0:  # variable precision: the share of the granule's pixels that changed
                hit = np.bincount(g.labels.ravel(), weights=(delta > t).ravel(), minlength=g.n)
                obj &= hit > c.beta * size
            ob = np.take(obj, g.labels)
        return ob, still

    def _background(self, img_gray: np.ndarray, still: np.ndarray) -> None:
        """Step 4: Bg computed once."""
        if self._bg is None:
            self._bg = img_gray.astype(np.float32)
            self._bg_known = still.copy()
        elif self._bg_seen < self.config.bg_frames:
            new = still & ~self._bg_known
            self._bg[new] = img_gray[new]
            self._bg_known |= new
        self._bg_seen += 1
        if self._bg_seen == self.config.bg_frames:
            rest = ~self._bg_known
            self._bg[rest] = img_gray[rest]
            self._bg_known[:] = True

    def _still_there(self, gray: np.ndarray, t: _Track) -> bool:
        """Step 4: the track's box differs from Bg and still shows what it showed when the
        object was last seen moving (the object stopped; it did not leave)."""
        if self._bg is None or t.patch is None:
            return False
        H, W = gray.shape
        rs, cs = t.box.pixel_slices(W, H)
        patch = gray[rs, cs].astype(np.float32)
        if patch.shape != t.patch.shape or patch.size == 0:
            return False
        thr = self.threshold if self.threshold is not None else self.config.t_start
        off_bg = float(np.abs(patch - self._bg[rs, cs]).mean())
        return off_bg > thr and float(np.abs(patch - t.patch).mean()) < off_bg / 2

    # -- step 6 -------------------------------------------------------------------------------
    def _associate(self, boxes: np.ndarray) -> tuple[list[tuple[int, int]], set[int]]:
        tracks = self._tracks
        if not tracks or not len(boxes):
            return [], set(range(len(boxes)))
        tb = np.array([t.box.as_array() for t in tracks])
        iou = iou_matrix(tb, boxes)
        tc = tb[:, :2] + tb[:, 2:] / 2
        dc = boxes[:, :2] + boxes[:, 2:] / 2
        dist = np.linalg.norm(tc[:, None, :] - dc[None, :, :], axis=2)
        reach = self.config.max_distance * np.maximum(tb[:, 2], tb[:, 3])[:, None]
        ok = (iou > 0) | (dist <= reach)
        cost = np.where(ok, 1.0 - iou + 1e-3 * dist, 1e6)
        r, k = linear_sum_assignment(cost)
        pairs = [(int(a), int(b)) for a, b in zip(r, k) if ok[a, b]]
        return pairs, set(range(len(boxes))) - {b for _, b in pairs}

    def update(self, frame: Frame | np.ndarray) -> list[Track]:
        c = self.config
        img = as_image(frame)
        if img.ndim != 3 or img.shape[2] != 3:
            raise ParameterError(f"GrDLODT needs RGB frames (H×W×3), got shape {img.shape}")
        if img.size == 0:
            raise ParameterError("empty frame")
        img = to_uint8(img)
        gray = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
        if self._prev is not None and gray.shape != self._prev.shape:
            raise ParameterError(f"frame size changed from {self._prev.shape} to {gray.shape}")
        ob, still = self._objects(img, gray)
        if c.hold_static:
            self._background(gray, still)
        self._prev = gray
        ob = open_close(ob).astype(bool)
        self.object_mask = ob
        _, _, stats = regions(ob)
        keep = stats[1:, cv2.CC_STAT_AREA] >= c.min_area
        boxes = stats[1:, :4][keep].astype(float)
        self.detections = boxes
        index = frame.index if isinstance(frame, Frame) else self._index
        self._index += 1
        pairs, fresh = self._associate(boxes)
        matched = set()
        for ti, bi in pairs:
            t = self._tracks[ti]
            t.box, t.hits, t.missed, t.static = Box(*boxes[bi]), t.hits + 1, 0, False
            if not t.confirmed:
                t.tentative.append((index, t.box))
            t.confirmed |= t.hits >= c.min_hits
            rs, cs = t.box.pixel_slices(gray.shape[1], gray.shape[0])
            t.patch = gray[rs, cs].astype(np.float32)
            matched.add(ti)
        for ti, t in enumerate(self._tracks):
            if ti in matched:
                continue
            if t.confirmed and c.hold_static and self._still_there(gray, t):
                t.static, t.missed = True, 0
            else:
                t.static, t.missed = False, t.missed + 1
        # a tentative track must match on consecutive frames; a confirmed one may miss a few
        gone = [t for t in self._tracks
                if t.missed > c.max_missed or (not t.confirmed and t.missed)]  # fmt: skip
        for t in gone:
            if self.labels is not None:
                self.labels.forget(t.id)
        self._tracks = [t for t in self._tracks if t not in gone]
        for bi in sorted(fresh):
            box = Box(*boxes[bi])
            self._tracks.append(_Track(self._next_id, box, confirmed=c.min_hits <= 1,
                                       tentative=[(index, box)]))  # fmt: skip
            self._next_id += 1
        live = [t for t in self._tracks if t.missed == 0]
        if self.labels is not None:
            self.labels.update(img, [(t.id, t.box) for t in live], index)
        out = []
        for t in live:
            if not t.confirmed:
                continue
            lab = self.labels.label(t.id) if self.labels is not None else None
            label, score = lab if lab is not None else (None, None)
            state = TrackState.STOPPED if t.static else TrackState.MOVING
            diag = {"label": label, "label_score": score, "static": t.static}
            if t.tentative is not None:  # first reported: where it was seen before
                diag["tentative"], t.tentative = t.tentative, None
            out.append(Track(t.id, t.box, state, score=score, diagnostics=diag))
        return out
