"""Core value types shared by every stage.

Coordinates follow the image convention: ``x`` grows to the right, ``y`` downwards, the origin is
the top-left corner of the top-left pixel, and a box ``(x, y, w, h)`` covers ``[x, x + w) × [y,
y + h)``. Images are RGB ``uint8`` arrays of shape ``H × W × 3`` (converted from OpenCV's BGR once,
at the source).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granvid.errors import ParameterError

__all__ = [
    "Frame",
    "as_image",
    "to_uint8",
    "Box",
    "Approximation",
    "TrackState",
    "Track",
    "Event",
    "FrameResult",
    "iou_matrix",
]


@dataclass(slots=True)
class Frame:
    """One video frame.

    Attributes
    ----------
    index : int
        0-based position in the source (after ``start``/``step`` are applied it is still the
        source's own index, so results line up with ground truth).
    timestamp : float
        Seconds from the start of the source.
    image : ndarray, uint8, H × W × 3
        RGB pixels.
    depth : ndarray, H × W, optional
        Paired depth map (Kinect convention by default: nearer = smaller).
    """

    index: int
    timestamp: float
    image: np.ndarray
    depth: np.ndarray | None = None

    def __post_init__(self) -> None:
        img = self.image
        if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
            raise ParameterError(
                f"Frame.image must be an H×W×3 uint8 RGB array, got shape {img.shape} "
                f"dtype {img.dtype}"
            )
        if img.shape[0] == 0 or img.shape[1] == 0:
            raise ParameterError(f"Frame.image is empty (shape {img.shape})")
        if self.depth is not None and self.depth.shape[:2] != img.shape[:2]:
            raise ParameterError(
                f"Frame.depth shape {self.depth.shape[:2]} differs from image {img.shape[:2]}"
            )

    @property
    def size(self) -> tuple[int, int]:
        """``(width, height)`` in pixels."""
        return self.image.shape[1], self.image.shape[0]

    @property
    def gray(self) -> np.ndarray:
        """Gray image ``Y = 0.3 R + 0.59 G + 0.11 B`` (book ch. 2), float32."""
        return to_gray(self.image)


def as_image(frame: Frame | np.ndarray) -> np.ndarray:
    """The RGB (or gray) array of a :class:`Frame` or an array; an empty or wrongly shaped one
    raises :class:`~granvid.errors.ParameterError`."""
    img = frame.image if isinstance(frame, Frame) else np.asarray(frame)
    if img.ndim not in (2, 3) or img.size == 0:
        from granvid.errors import ParameterError

        raise ParameterError(f"expected an H×W or H×W×3 image, got shape {img.shape}")
    return img


def to_uint8(image: np.ndarray) -> np.ndarray:
    """``image`` as 8-bit values: rounded and clipped to 0..255 when it is of another type,
    itself (not a copy) when it is ``uint8`` already.

    >>> to_uint8(np.array([-3.0, 7.6, 300.0])).tolist()
    [0, 8, 255]
    """
    if image.dtype == np.uint8:
        return image
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def to_gray(image: np.ndarray) -> np.ndarray:
    """RGB → gray with the book's weights ``Y = 0.3R + 0.59G + 0.11B`` (ch. 2), as float32.

    8-bit RGB frames (the per-frame case) go through one compiled pass with the same float32
    operations in the same order, so the values are identical to the array expression."""
    if image.ndim == 2:
        return image.astype(np.float32, copy=False)
    if image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3:
        from granvid._compiled import gray_u8

        out = np.empty(image.shape[:2], np.float32)
        gray_u8(image, out)
        return out
    img = image.astype(np.float32, copy=False)
    return img[..., 0] * 0.3 + img[..., 1] * 0.59 + img[..., 2] * 0.11


@dataclass(frozen=True, slots=True)
class Box:
    """Axis-aligned box ``(x, y, w, h)`` in pixels, top-left origin, floats."""

    x: float
    y: float
    w: float
    h: float

    @classmethod
    def from_xyxy(cls, x0: float, y0: float, x1: float, y1: float) -> Box:
        """Box from its top-left ``(x0, y0)`` and bottom-right ``(x1, y1)`` corners."""
        return cls(float(x0), float(y0), float(x1 - x0), float(y1 - y0))

    @classmethod
    def from_mask(cls, mask: np.ndarray) -> Box | None:
        """Tight box around the ``True`` pixels of ``mask``; ``None`` when the mask is empty."""
        rows = np.flatnonzero(mask.any(axis=1))
        if rows.size == 0:
            return None
        cols = np.flatnonzero(mask.any(axis=0))
        return cls.from_xyxy(cols[0], rows[0], cols[-1] + 1, rows[-1] + 1)

    @property
    def x1(self) -> float:
        return self.x + self.w

    @property
    def y1(self) -> float:
        return self.y + self.h

    @property
    def area(self) -> float:
        return max(self.w, 0.0) * max(self.h, 0.0)

    @property
    def centroid(self) -> tuple[float, float]:
        """Centre ``(cx, cy)``."""
        return self.x + self.w / 2.0, self.y + self.h / 2.0

    @property
    def corners(self) -> np.ndarray:
        """The four corners as a ``4 × 2`` array: top-left, top-right, bottom-right, bottom-left
        (the corner order of book ch. 4, Eq. 4.8)."""
        return np.array(
            [[self.x, self.y], [self.x1, self.y], [self.x1, self.y1], [self.x, self.y1]],
            dtype=np.float64,
        )

    def as_xyxy(self) -> tuple[float, float, float, float]:
        return self.x, self.y, self.x1, self.y1

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.w, self.h], dtype=np.float64)

    def overlap(self, other: Box) -> float:
        """Area of the intersection with ``other``."""
        iw = min(self.x1, other.x1) - max(self.x, other.x)
        ih = min(self.y1, other.y1) - max(self.y, other.y)
        return max(iw, 0.0) * max(ih, 0.0)

    def iou(self, other: Box) -> float:
        """Intersection over union (0 when both are empty)."""
        inter = self.overlap(other)
        union = self.area + other.area - inter
        return inter / union if union > 0 else 0.0

    def clip(self, width: float, height: float) -> Box:
        """The part of the box inside a ``width × height`` image (may be empty)."""
        x0, y0 = min(max(self.x, 0.0), width), min(max(self.y, 0.0), height)
        x1, y1 = min(max(self.x1, 0.0), width), min(max(self.y1, 0.0), height)
        return Box.from_xyxy(x0, y0, x1, y1)

    def scale(self, sx: float, sy: float | None = None) -> Box:
        """Box in an image resized by ``sx`` horizontally and ``sy`` (default ``sx``) vertically."""
        sy = sx if sy is None else sy
        return Box(self.x * sx, self.y * sy, self.w * sx, self.h * sy)

    def grown(self, k: float) -> Box:
        """The box scaled by ``k`` about its centre."""
        cx, cy = self.centroid
        return Box(cx - k * self.w / 2, cy - k * self.h / 2, k * self.w, k * self.h)

    def shifted(self, dx: float, dy: float) -> Box:
        """The box moved by ``(dx, dy)``."""
        return Box(self.x + dx, self.y + dy, self.w, self.h)

    def padded(self, m: float) -> Box:
        """The box with ``m`` pixels added on every side."""
        return Box(self.x - m, self.y - m, self.w + 2 * m, self.h + 2 * m)

    def pixel_slices(self, width: int, height: int) -> tuple[slice, slice]:
        """Row and column slices of the pixels whose centres lie inside the clipped box."""
        c = self.clip(width, height)
        r0, r1 = int(np.floor(c.y + 0.5)), int(np.floor(c.y1 + 0.5))
        c0, c1 = int(np.floor(c.x + 0.5)), int(np.floor(c.x1 + 0.5))
        return slice(r0, max(r1, r0)), slice(c0, max(c1, c0))


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise IoU of boxes ``a`` (N × 4) and ``b`` (M × 4), both ``(x, y, w, h)``: the
    overlap's width and height and each box's sides clipped at 0, 0 where the union is not
    positive (compiled: a NumPy expression of a dozen small arrays cost ≈ 100 µs per call,
    and trackers and metrics call it every frame)."""
    from granvid._compiled import iou_xywh

    a = np.ascontiguousarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.ascontiguousarray(b, dtype=np.float64).reshape(-1, 4)
    out = np.empty((len(a), len(b)))
    iou_xywh(a, b, out)
    return out


@dataclass(slots=True)
class Approximation:
    """Rough approximation of a set of pixels: ``lower ⊆ set ⊆ upper`` (book §1.1).

    Both masks are boolean arrays of one shape.
    """

    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        self.lower = np.asarray(self.lower, dtype=bool)
        self.upper = np.asarray(self.upper, dtype=bool)
        if self.lower.shape != self.upper.shape:
            raise ParameterError(
                f"lower {self.lower.shape} and upper {self.upper.shape} masks differ in shape"
            )
        if (self.lower > self.upper).any():  # lower ∧ ¬upper somewhere, in one pass
            raise ParameterError("lower approximation must be contained in the upper one")

    @property
    def boundary(self) -> np.ndarray:
        """``upper − lower``."""
        return self.upper & ~self.lower

    @property
    def roughness(self) -> float:
        """``1 − |lower| / |upper|``, 0 when the upper approximation is empty."""
        nu = int(np.count_nonzero(self.upper))
        return 0.0 if nu == 0 else 1.0 - np.count_nonzero(self.lower) / nu


class TrackState(str, enum.Enum):
    """Life-cycle state of a track."""

    MOVING = "moving"
    STOPPED = "stopped"
    OCCLUDED = "occluded"
    LOST = "lost"


@dataclass(slots=True)
class Track:
    """One object's state in one frame."""

    id: int
    box: Box
    state: TrackState = TrackState.MOVING
    approx: Approximation | None = None
    score: float | None = None
    predicted_box: Box | None = None
    motion_class: str | None = None
    motion_entropy: float | None = None
    diagnostics: dict[str, Any] = field(default_factory=dict)


@dataclass(slots=True)
class Event:
    """Something that happened to an object at a frame (e.g. a sudden change, book ch. 7)."""

    frame: int
    type: str
    object_id: int | None = None
    timestamp: float | None = None
    box: Box | None = None
    score: float | None = None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str | None:
        """What the event is about (``info["label"]``: ``sudden-change``, ``object``, ...)."""
        return self.info.get("label")

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"frame": self.frame, "type": self.type, "object_id": self.object_id}
        if self.timestamp is not None:
            d["timestamp"] = round(self.timestamp, 6)
        if self.box is not None:
            d["box"] = [round(v, 3) for v in self.box.as_array().tolist()]
        if self.score is not None:
            d["score"] = self.score
        d.update(self.info)
        return d


@dataclass(slots=True)
class FrameResult:
    """Everything a method produced for one frame."""

    index: int
    timestamp: float
    tracks: list[Track] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
