"""The baseline people use today: OpenCV MOG2 foreground → connected components → Norfair.

``MOG2NorfairTracker`` has NRFT's interface (``update(frame) -> list[Track]``) so both run through
the same CLI, writers and metrics. Norfair (``pip install norfair``; a test/benchmark dependency)
tracks box centroids with its Kalman filter; a track's box is its last matched detection's box
moved to Norfair's estimated centroid.
"""

from __future__ import annotations

import cv2
import numpy as np

from granvid.errors import GranvidError, ParameterError
from granvid.segment.temporal import as_image
from granvid.types import Box, Frame, Track, TrackState

__all__ = ["MOG2NorfairTracker"]


class MOG2NorfairTracker:
    """MOG2 (shadows off) + morphology + connected components (``min_area``) + Norfair."""

    def __init__(
        self,
        *,
        min_area: int = 100,
        distance_threshold: float = 40.0,
        hit_counter_max: int = 15,
        initialization_delay: int = 3,
    ) -> None:
        try:
            from norfair import Tracker
        except ImportError:
            raise GranvidError(
                "the mog2-norfair baseline needs Norfair: pip install norfair"
            ) from None
        if min_area < 1:
            raise ParameterError(f"min_area must be >= 1, got {min_area}")
        self._bs = cv2.createBackgroundSubtractorMOG2(detectShadows=False)
        self._tracker = Tracker(
            distance_function="euclidean",
            distance_threshold=distance_threshold,
            hit_counter_max=hit_counter_max,
            initialization_delay=initialization_delay,
        )
        self.min_area = min_area
        self._kernel = np.ones((3, 3), np.uint8)
        #: boxes (k × 4, x y w h) of the foreground regions of the last frame (Norfair's input)
        self.detections = np.zeros((0, 4))

    def update(self, frame: Frame | np.ndarray) -> list[Track]:
        from norfair import Detection

        img = as_image(frame)
        fg = (self._bs.apply(img) == 255).astype(np.uint8)
        fg = cv2.morphologyEx(fg, cv2.MORPH_OPEN, self._kernel)
        fg = cv2.morphologyEx(fg, cv2.MORPH_CLOSE, self._kernel, iterations=2)
        n, _, stats, cents = cv2.connectedComponentsWithStats(fg, connectivity=8)
        dets = []
        for k in range(1, n):
            if stats[k, cv2.CC_STAT_AREA] >= self.min_area:
                x, y, w, h = (float(v) for v in stats[k, :4])
                dets.append(Detection(points=cents[k][None, :].astype(float), data=(x, y, w, h)))
        self.detections = np.array([d.data for d in dets], float).reshape(-1, 4)
        out = []
        for t in self._tracker.update(detections=dets):
            det = t.last_detection
            x, y, w, h = det.data
            cx, cy = t.estimate[0]
            live = t.hit_counter_is_positive and t.last_detection is not None
            state = TrackState.MOVING if live else TrackState.LOST
            out.append(Track(int(t.id), Box(cx - w / 2, cy - h / 2, w, h), state))
        return out
