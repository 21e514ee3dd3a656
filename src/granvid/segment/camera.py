"""Global (camera) motion: is the camera static, and if not, where is each frame in the first?

Every method of the book assumes a static camera. :class:`CameraMotion` estimates, per frame,
the similarity transform (translation, rotation, scale) that maps the frame onto a reference
frame — the first one — from sparse features: Shi–Tomasi corners on a key frame, tracked into
the frame by pyramidal Lucas–Kanade (starting from the last estimate, so a slow pan needs few
iterations), and a RANSAC fit of OpenCV's ``estimateAffinePartial2D`` (moving objects are its
outliers). When fewer than ``min_tracked`` of the key frame's corners are still found, the frame
becomes the new key frame, its transform to the reference chained on, so a long pan keeps its
reference. A frame is a *camera-motion* frame when its transform moves some corner of the frame
by more than ``moving`` pixels (per 240 px of frame height) from the transform ``window``
frames earlier: a slow pan adds up over the window, while the sub-pixel jitter of a static
camera on a mast (CDnet highway: ≤ 0.65 px from the first frame over 900 frames) does not.

:class:`Stabilized` wraps any tracker (``update(frame) -> list[Track]``): each frame is
registered onto the reference before the tracker sees it (``cv2.warpAffine``, replicated
borders) and the tracks' boxes are mapped back into the frame (the bounding box of the mapped
corners), so a panning camera's background stays put for the background models.
**[decision]** Every frame is first smoothed by a Gaussian of σ = ``blur`` px (0.8; 0 turns it
off): bilinear resampling at a sub-pixel phase that changes from frame to frame blurs fine
texture by a changing amount, which the temporal segmentations read as change everywhere —
on ``single+pan`` (90 frames, seed 1) RE-SpTmp's mean IoU is 0.04 without the smoothing and
0.75 with it.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from granvid.errors import ParameterError
from granvid.types import Box, Frame, Track, as_image

__all__ = ["CameraMotion", "CameraStep", "Stabilized", "map_box"]

_EYE = np.eye(3)


def _h(m: np.ndarray) -> np.ndarray:
    """A 2 × 3 affine as 3 × 3."""
    return np.vstack([m, [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class CameraStep:
    """One frame's global motion: ``to_reference`` (2 × 3, frame pixels → reference pixels),
    ``shift`` (px the frame's corners moved over the last ``window`` frames, at the frame's
    size),
    ``moving`` (``shift`` above the threshold), ``inliers`` (share of tracked corners RANSAC
    kept; 1 on the first frame)."""

    to_reference: np.ndarray
    shift: float
    moving: bool
    inliers: float
    offset: float = 0.0  # the largest displacement of a frame corner from the reference (px)

    @property
    def identity(self) -> bool:
        """The frame lies on the reference within 0.5 px everywhere (a static camera)."""
        return bool(self.offset < 0.5)


class CameraMotion:
    """Per-frame camera motion against the first frame (module docstring).

    Parameters
    ----------
    moving : float
        Pixels (per 240 px of frame height) a frame corner must move over ``window`` frames
        for the camera to count as moving.
    window : int
        Frames the motion is measured over.
    max_points, min_distance, quality : Shi–Tomasi corner detection on key frames.
    min_tracked : float
        Share of the key frame's corners that must still be tracked, else the frame becomes the
        new key frame.
    ransac_px : float
        RANSAC reprojection threshold (px).
    prior : float
        The last estimate is kept unless the new fit explains more than ``1 / prior`` times
        as many corners within ``ransac_px`` (a static camera whose corners are mostly on
        moving cars stays static).
    """

    def __init__(
        self,
        *,
        moving: float = 1.5,
        window: int = 5,
        max_points: int = 100,
        min_distance: int = 8,
        quality: float = 0.002,
        min_tracked: float = 0.5,
        ransac_px: float = 1.0,
        prior: float = 0.8,
    ) -> None:
        if not (moving > 0 and window >= 1 and max_points >= 4 and 0 < min_tracked <= 1):
            raise ParameterError(
                "need moving > 0, window >= 1, max_points >= 4, 0 < min_tracked <= 1"
            )
        if not (ransac_px > 0 and 0 < prior <= 1):
            raise ParameterError("need ransac_px > 0 and 0 < prior <= 1")
        self.moving, self.max_points, self.min_distance = (
            float(moving),
            int(max_points),
            int(min_distance),
        )
        self.quality, self.min_tracked, self.ransac_px = float(quality), min_tracked, ransac_px
        self.prior = float(prior)
        self._key: np.ndarray | None = None  # key frame (gray uint8)
        self._key_pts: np.ndarray | None = None  # its corners, k × 1 × 2 float32
        self._key_to_ref = _EYE.copy()  # key frame → reference (3 × 3)
        self._to_key = _EYE.copy()  # last frame → key frame (3 × 3)
        self._recent: deque[np.ndarray] = deque(maxlen=window)  # the last frames → reference
        self._size: tuple[int, int] | None = None

    def _detect(self, gray: np.ndarray) -> np.ndarray | None:
        pts = cv2.goodFeaturesToTrack(
            gray, self.max_points, self.quality, self.min_distance, blockSize=7
        )
        return None if pts is None or len(pts) < 4 else pts.astype(np.float32)

    def _new_key(self, gray: np.ndarray, to_ref: np.ndarray) -> None:
        self._key, self._key_pts = gray, self._detect(gray)
        self._key_to_ref, self._to_key = to_ref.copy(), _EYE.copy()

    def update(self, frame: Frame | np.ndarray) -> CameraStep:
        img = as_image(frame)
        gray = img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
        gray = np.ascontiguousarray(gray, np.uint8)
        H, W = gray.shape
        if self._size is not None and self._size != (W, H):
            raise ParameterError(f"frame size changed from {self._size} to {(W, H)}")
        if self._key is None:
            self._size = (W, H)
            self._new_key(gray, _EYE)
            return self._step(_EYE, 1.0)
        to_key, inliers, tracked = self._to_key, 0.0, 0.0
        if self._key_pts is not None:
            # where the key frame's corners should be now (the last estimate), then LK from there
            guess = cv2.transform(self._key_pts, np.linalg.inv(self._to_key)[:2])
            cur, st, _ = cv2.calcOpticalFlowPyrLK(
                self._key,
                gray,
                self._key_pts,
                guess.astype(np.float32),
                winSize=(11, 11),
                maxLevel=1,
                criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 10, 0.03),
                flags=cv2.OPTFLOW_USE_INITIAL_FLOW,
            )
            ok = st.ravel() == 1
            tracked = float(ok.sum()) / len(self._key_pts)
            if ok.sum() >= 4:
                src, dst = cur[ok], self._key_pts[ok]
                m, inl = cv2.estimateAffinePartial2D(
                    src, dst, method=cv2.RANSAC, ransacReprojThreshold=self.ransac_px,
                    maxIters=200,
                )  # fmt: skip
                if m is not None:
                    # a prior for the last estimate: kept unless the new fit explains clearly
                    # more corners to a quarter of the RANSAC threshold (corners on moving
                    # objects must not move a static camera)
                    tight = self.ransac_px / 4
                    n_prev, n_new = (
                        int((np.linalg.norm(cv2.transform(src, a) - dst, axis=2) < tight).sum())
                        for a in (to_key[:2], m)
                    )
                    if n_new > n_prev / self.prior:
                        to_key = _h(m)
                    inliers = float(inl.sum()) / int(ok.sum())
        to_ref = self._key_to_ref @ to_key
        step = self._step(to_ref, inliers)
        if self._key_pts is None or tracked < self.min_tracked or inliers < 0.25:
            self._new_key(gray, to_ref)  # chain on: the reference stays the first frame
        else:
            self._to_key = to_key
        return step

    def _step(self, to_ref: np.ndarray, inliers: float) -> CameraStep:
        W, H = self._size  # type: ignore[misc]
        corners = np.array([[0, 0, 1], [W, 0, 1], [W, H, 1], [0, H, 1]], float).T
        before = self._recent[0] if self._recent else to_ref
        now = (to_ref @ corners)[:2]
        shift = float(np.abs(now - (before @ corners)[:2]).max())
        self._recent.append(to_ref)
        offset = float(np.abs(now - corners[:2]).max())
        return CameraStep(
            to_ref[:2].copy(), shift, shift > self.moving * H / 240.0, inliers, offset
        )


class Stabilized:
    """A tracker that sees every frame registered onto the first (module docstring); its boxes
    are given back in the frame's own pixels. ``camera_motion_frames`` lists the frames whose
    camera moved. With ``register=False`` the camera motion is only measured (the frames go
    to the tracker as they are): how ``granvid track`` notices a moving camera."""

    def __init__(
        self,
        tracker: Any,
        camera: CameraMotion | None = None,
        *,
        register: bool = True,
        blur: float = 0.8,
    ) -> None:
        self.tracker, self.register = tracker, register
        self.blur = blur
        self.camera = camera or CameraMotion()
        self.camera_motion_frames: list[int] = []
        self._n = 0  # frames seen (the index of a bare array frame)

    @property
    def config(self) -> Any:
        return getattr(self.tracker, "config", None)

    @property
    def detections(self) -> Any:
        return getattr(self.tracker, "detections", ())

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """Priming (:func:`granvid.run.prime`) goes to the tracker when the frames are not
        registered; registered, the first frames would have to be registered first: none."""
        from granvid.run import prime

        return False if self.register else prime(self.tracker, images)

    def update(self, frame: Frame) -> list[Track]:
        img = as_image(frame)
        step = self.camera.update(img)
        index = frame.index if isinstance(frame, Frame) else self._n
        self._n += 1
        if step.moving:
            self.camera_motion_frames.append(index)
        if not self.register:
            return self.tracker.update(frame)
        H, W = img.shape[:2]
        if self.blur > 0:
            img = cv2.GaussianBlur(img, (0, 0), self.blur)
        warped = cv2.warpAffine(
            img, step.to_reference, (W, H), flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip
        if isinstance(frame, Frame):
            frame = Frame(frame.index, frame.timestamp, warped, frame.depth)
        else:
            frame = warped
        back = cv2.invertAffineTransform(step.to_reference)
        out = []
        for t in self.tracker.update(frame):
            t.box = map_box(t.box, back)
            if t.predicted_box is not None:
                t.predicted_box = map_box(t.predicted_box, back)
            t.approx = None  # the masks are in the registered frame's pixels
            out.append(t)
        return out


def map_box(box: Box, m: np.ndarray) -> Box:
    """The bounding box of ``box``'s corners mapped by the 2 × 3 affine ``m``."""
    pts = cv2.transform(box.corners[None], m)[0]
    (a, b), (c, d) = pts.min(axis=0), pts.max(axis=0)
    return Box.from_xyxy(float(a), float(b), float(c), float(d))
