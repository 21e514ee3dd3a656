"""The trackers people use today, beside the book's, with the same interface.

Unsupervised (``update(frame) -> list[Track]``, as NRFT), each *detections → Norfair*:

* ``mog2-norfair`` — OpenCV MOG2 foreground (shadows off) + morphology + connected components;
* ``granular-norfair`` — the project's granular segmenter
  (:class:`~granvid.segment.granular.GranularSegmenter`, ch. 2/3 granules over a long-horizon
  three-point background) + the same components: it separates "better foreground" from
  "better tracking";
* ``hog-norfair`` — OpenCV's built-in HOG people detector
  (``cv2.HOGDescriptor_getDefaultPeopleDetector``, Dalal & Triggs): a real pretrained detector
  that ships inside OpenCV, for pedestrians.

Norfair (``pip install norfair``; a test/benchmark dependency) tracks box centroids with its
Kalman filter; a track's box is its last matched detection's box moved to Norfair's estimated
centroid. One target from a box (``init(frame, box)`` then ``update(frame) -> Track``, as
RE-SpTmp): OpenCV's ``csrt`` and ``kcf`` (:class:`OpenCVSingleTracker`).
"""

from __future__ import annotations

import abc
from collections import deque
from collections.abc import Sequence

import cv2
import numpy as np

from granvid.errors import GranvidError, ParameterError, check_choice
from granvid.segment.granular import regions
from granvid.types import Box, Frame, Track, TrackState, as_image

__all__ = [
    "NorfairTracker",
    "MOG2NorfairTracker",
    "GranularNorfairTracker",
    "HOGNorfairTracker",
    "OpenCVSingleTracker",
]


class NorfairTracker(abc.ABC):
    """Boxes of a detector, linked by Norfair: the subclasses say where the boxes come from
    (:meth:`detect`, ``k × 4`` x y w h in the frame's pixels)."""

    def __init__(
        self,
        *,
        distance_threshold: float = 40.0,
        hit_counter_max: int = 15,
        initialization_delay: int = 3,
    ) -> None:
        try:
            from norfair import Tracker
        except ImportError:
            raise GranvidError(
                f"the {type(self).__name__} baseline needs Norfair: pip install norfair"
            ) from None
        if not distance_threshold > 0 or hit_counter_max < 1 or initialization_delay < 0:
            raise ParameterError(
                "need distance_threshold > 0, hit_counter_max >= 1, initialization_delay >= 0"
            )
        self._tracker = Tracker(
            distance_function="euclidean",
            distance_threshold=distance_threshold,
            hit_counter_max=hit_counter_max,
            initialization_delay=initialization_delay,
        )
        #: boxes (k × 4, x y w h) of the last frame's detections (Norfair's input)
        self.detections = np.zeros((0, 4))
        self._index = -1
        #: the indices of the frames given, latest last: Norfair counts a track's age (and its
        #: detections') in updates, which are not frames when frames are skipped (``--step``)
        self._seen: deque[int] = deque(maxlen=4 * (hit_counter_max + initialization_delay) + 8)
        self._born: dict[int, int] = {}  # id → the frame it was created in

    @abc.abstractmethod
    def detect(self, img: np.ndarray) -> np.ndarray:
        """The frame's detections, ``k × 4`` boxes (x y w h)."""

    def _frame_at(self, k: int) -> int:
        """The index of the frame given ``k`` updates before this one."""
        k = int(k)
        return (
            self._seen[-1 - k] if k < len(self._seen) else self._seen[0] - (k - len(self._seen) + 1)
        )

    def update(self, frame: Frame | np.ndarray) -> list[Track]:
        from norfair import Detection

        boxes = np.asarray(self.detect(as_image(frame)), float).reshape(-1, 4)
        self.detections = boxes
        dets = [Detection(points=(b[:2] + b[2:] / 2)[None, :], data=tuple(b)) for b in boxes]
        self._index = frame.index if isinstance(frame, Frame) else self._index + 1
        self._seen.append(self._index)
        out = []
        now = {id(d) for d in dets}
        for t in self._tracker.update(detections=dets):
            x, y, w, h = t.last_detection.data
            cx, cy = t.estimate[0]
            # matched in this frame; otherwise Norfair coasts it until its hit counter runs out
            state = TrackState.MOVING if id(t.last_detection) in now else TrackState.LOST
            first = {}
            if t.id not in self._born:  # first reported: where it was seen while initializing
                at = self._frame_at  # the frame of the update ``k`` updates ago
                self._born[t.id] = at(t.age)
                first["tentative"] = [(at(t.age - d.age), Box(*d.data)) for d in t.past_detections
                                      if d.age < t.age]  # fmt: skip
            first["first_frame"] = self._born[t.id]  # before its initialization delay
            out.append(Track(int(t.id), Box(cx - w / 2, cy - h / 2, w, h), state,
                             diagnostics=first))  # fmt: skip
        return out


def component_boxes(fg: np.ndarray, min_area: int) -> np.ndarray:
    """Boxes (k × 4, x y w h) of the 8-connected components of ``fg`` of at least
    ``min_area`` pixels."""
    _, _, stats = regions(fg)
    keep = stats[1:, cv2.CC_STAT_AREA] >= min_area
    return stats[1:, :4][keep].astype(float)


class _ForegroundNorfair(NorfairTracker):
    """A foreground mask (:meth:`foreground`) + opening/closing + components ≥ ``min_area``."""

    def __init__(self, *, min_area: int = 100, **norfair: float) -> None:
        if min_area < 1:
            raise ParameterError(f"min_area must be >= 1, got {min_area}")
        super().__init__(**norfair)
        self.min_area = min_area

    @abc.abstractmethod
    def foreground(self, img: np.ndarray) -> np.ndarray:
        """The frame's foreground mask (H × W, bool)."""

    def detect(self, img: np.ndarray) -> np.ndarray:
        from granvid.segment.granular import open_close

        return component_boxes(open_close(self.foreground(img)), self.min_area)


class MOG2NorfairTracker(_ForegroundNorfair):
    """MOG2 (shadows off) + morphology + connected components (``min_area``) + Norfair."""

    def __init__(self, **kw: float) -> None:
        from granvid.segment.temporal import OpenCVSubtractor

        super().__init__(**kw)
        self._bs = OpenCVSubtractor("mog2")

    def foreground(self, img: np.ndarray) -> np.ndarray:
        return self._bs.apply(img)

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """MOG2 starts from the median of ``images`` (:meth:`~granvid.segment.temporal.
        OpenCVSubtractor.prime`), as the granular models do: the same start for every
        background baseline."""
        return self._bs.prime(images)


class GranularNorfairTracker(_ForegroundNorfair):
    """The granular segmenter's decision (its lower approximation, ``segment --method
    granular``) + the same morphology, components and Norfair as ``mog2-norfair``."""

    def __init__(self, **kw: float) -> None:
        from granvid.segment.granular import GranularSegmenter

        super().__init__(**kw)
        self._seg = GranularSegmenter()

    def foreground(self, img: np.ndarray) -> np.ndarray:
        return self._seg.apply(img)

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """The segmenter's background starts at the median of ``images`` (the first frames of
        a file; :meth:`~granvid.segment.granular.GranularSegmenter.prime`)."""
        self._seg.prime(images)
        return True


class HOGNorfairTracker(NorfairTracker):
    """OpenCV's default HOG people detector (64×128 window, linear SVM) → Norfair.

    ``detect_height``: the frame is resized to this height before detection (whatever the
    processing size), so people down to ``128 · H / detect_height`` px tall in a frame of
    height H are found (the window's height); ``min_weight``: the SVM score a detection
    needs."""

    def __init__(
        self,
        *,
        detect_height: int = 480,
        min_weight: float = 0.3,
        win_stride: int = 8,
        scale: float = 1.05,
        **norfair: float,
    ) -> None:
        if detect_height < 128 or not scale > 1 or win_stride < 1:
            raise ParameterError("need detect_height >= 128, scale > 1 and win_stride >= 1")
        super().__init__(**norfair)
        self._hog = cv2.HOGDescriptor()
        self._hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
        self.detect_height, self.min_weight = int(detect_height), float(min_weight)
        self.win_stride, self.scale = int(win_stride), float(scale)

    def detect(self, img: np.ndarray) -> np.ndarray:
        u = self.detect_height / img.shape[0]
        big = img if u == 1 else cv2.resize(img, None, fx=u, fy=u, interpolation=cv2.INTER_LINEAR)
        s = self.win_stride
        rects, weights = self._hog.detectMultiScale(
            big, winStride=(s, s), padding=(8, 8), scale=self.scale
        )
        if len(rects) == 0:
            return np.zeros((0, 4))
        keep = np.asarray(weights).ravel() >= self.min_weight
        return np.asarray(rects, float).reshape(-1, 4)[keep] / u


class OpenCVSingleTracker:
    """OpenCV's single-target trackers from a first box, with RE-SpTmp's interface:
    ``init(frame, box) -> Track`` then ``update(frame) -> Track`` (``lost`` when OpenCV
    reports a failure; the box is then the last one)."""

    KINDS = ("csrt", "kcf")

    def __init__(self, kind: str = "csrt") -> None:
        check_choice("kind", kind, self.KINDS)
        self.kind = kind
        self._tr = None
        self._box: Box | None = None

    def init(self, frame: Frame | np.ndarray, box: Box) -> Track:
        img = cv2.cvtColor(as_image(frame), cv2.COLOR_RGB2BGR)
        H, W = img.shape[:2]
        box = box.clip(W, H)
        if box.w < 1 or box.h < 1:
            raise ParameterError(f"the initial box {box} is not inside the {W}x{H} frame")
        self._tr = cv2.TrackerCSRT_create() if self.kind == "csrt" else cv2.TrackerKCF_create()
        self._tr.init(img, tuple(int(round(v)) for v in box.as_array()))
        self._box = box
        return Track(1, box, TrackState.MOVING)

    def update(self, frame: Frame | np.ndarray) -> Track:
        if self._tr is None or self._box is None:
            raise ParameterError(f"{self.kind}: call init(frame, box) first")
        img = cv2.cvtColor(as_image(frame), cv2.COLOR_RGB2BGR)
        ok, r = self._tr.update(img)
        if ok:
            self._box = Box(*(float(v) for v in r)).clip(img.shape[1], img.shape[0])
            return Track(1, self._box, TrackState.MOVING)
        return Track(1, self._box, TrackState.LOST)
