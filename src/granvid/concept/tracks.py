"""Motion patterns of *tracked* objects (``ConceptConfig(objects="tracks")``).

Frame differencing fragments a real object into granules whose set changes from pair to pair,
and a far car moving 1-2 px per frame at 240 px moves by no more than its fragments jitter: on
CDnet highway 96 % of the motion-granule objects on vehicles are ``RndMov``. With
``objects="tracks"`` the conceptualizer classes the objects a tracker follows instead
(``tracker``, any ``granvid track --method`` without a box; NRFT by default), with the Eq. 7.4
displacements taken between the track's boxes:

* **reference point**: the box centre; a shift between two boxes whose areas differ by more than
  ``1 / stable`` (a blob that merged with or split from a neighbour moves its centre without
  the object moving) is replaced by the median of the window's other shifts (**[decision]**;
  ``stable=0`` keeps every shift);
* **coasted boxes** (``bridge``, **[decision]**): while the tracker coasts a track
  (``occluded`` / ``lost``) its boxes are the tracker's predictions. Once it is seen again, the
  prediction's miss — the seen box against the last coasted box moved on by its last step — is
  spread over the coasted boxes when it is small (at most ``jitter / 2`` px per frame on the
  centre, and the area within ``stable`` of the last box's), so that the correction is not read
  as one backward shift (the demo scene's car stops behind the pillar while NRFT coasts it and
  is seen 3 px behind the prediction). A larger miss is the box jumping to another blob: it
  stays one shift (spread, it would read as consistent motion);
* **sampling** (the book's adaptive P, applied to the spacing of the ``P`` displacements): the
  boxes are taken every ``s`` frames, ``s`` the smallest of :data:`STRIDES` at which the track's
  speed *while it moved* spans ``jitter`` px, so that a slow object's shifts exceed the jitter
  of its box. The speed is the median per-frame shift of the centre over the last ``2P``
  frames, each shift measured by the larger of its two components (``speed="axis"``,
  **[decision]**: a far car driving down at 1 px/frame whose box wobbles a pixel sideways has
  a Manhattan shift of about 2 px, which sampled it every frame, where its one-pixel steps read
  as random; ``"manhattan"``, their sum, is the earlier reading) — a box stepping one pixel
  every other frame moves 0.5 px/frame — taken while
  it is above 0 and frozen while the object stands (its centre moved by less than half a pixel
  over its last spacing), so that its stop and its start are seen at the same spacing and a
  stop is not found again at a longer one. A track younger than ``P·s + 1`` frames has no
  class yet (``young="wait"``, **[decision]**: on CDnet highway the far cars that NRFT
  confirms early, moving 0.3–0.5 px/frame, were read at a spacing of 1–2 and classed
  ``RndMov``); ``young="shorter"``, the earlier reading, uses the longest spacing its history
  allows;
* **the point** whose shifts are read (``point="free"``, **[decision]**): on each axis the
  mean of the box's sides that the frame's edge does not hold over the window — a car coming
  in at the top has its box's top at ``y = 0`` while its bottom side moves with it — or the
  box's centre (``"centre"``, the earlier reading), which moves at half the car's speed.

``docs/results/ch7.md`` ("Objects from tracks") measures it against the motion granules.
"""

from __future__ import annotations

import numpy as np

from granvid.types import Track, TrackState

__all__ = ["STRIDES", "TrackMotion"]

#: frame spacings the displacements may be sampled at
STRIDES = (1, 2, 3, 4, 6)


class TrackMotion:
    """Per track id, its recent boxes and speed; :meth:`shifts` gives the displacements of
    Eq. 7.4 (``P × 2``, ``(dy, dx)``, most recent first) and their spacing. Memory is bounded:
    ``P · max(STRIDES) + 1`` boxes per track, and tracks unseen for that many frames are
    forgotten."""

    def __init__(
        self,
        P: int,
        jitter: float,
        stable: float,
        bridge: bool = True,
        speed: str = "axis",
        point: str = "free",
        young: str = "wait",
    ) -> None:
        self.P, self.jitter, self.stable, self.bridge = P, float(jitter), float(stable), bridge
        self.speed, self.point, self.young = speed, point, young
        self.size: tuple[int, int] | None = None  # the frame's (W, H), for point="free"
        self._coasted: dict[int, int] = {}  # per track: the boxes it coasted on since last seen
        self.keep = P * max(STRIDES) + 1
        self._boxes: dict[int, list[tuple[float, float, float, float]]] = {}
        self._seen: dict[int, int] = {}
        self._speed: dict[int, float] = {}
        self._spacing: dict[int, int] = {}

    def add(self, index: int, tracks: list[Track], size: tuple[int, int] | None = None) -> None:
        """Record the frame's boxes (``y0, x0, y1, x1``; ``size``, the frame's ``(W, H)``, for
        ``point="free"``). With ``bridge``, a track seen again after coasting has the boxes it
        coasted on corrected by the prediction's miss (:meth:`_bridge`, module docstring)."""
        if size is not None:
            self.size = size
        for t in tracks:
            b = t.box
            h = self._boxes.setdefault(t.id, [])
            h.append((b.y, b.x, b.y + b.h, b.x + b.w))
            if t.state in (TrackState.MOVING, TrackState.STOPPED):
                gap = self._coasted.pop(t.id, 0)
                if self.bridge and 0 < gap and len(h) >= 3:
                    self._bridge(h, gap)
            elif t.id in self._coasted or len(h) > 1:  # predicted, not seen
                self._coasted[t.id] = self._coasted.get(t.id, 0) + 1
            del h[: max(0, len(h) - self.keep)]
            self._seen[t.id] = index
        for tid in [k for k, v in self._seen.items() if index - v > self.keep]:
            del self._boxes[tid], self._seen[tid]
            self._speed.pop(tid, None)
            self._spacing.pop(tid, None)
            self._coasted.pop(tid, None)

    def _bridge(self, h: list, gap: int) -> None:
        """``h[-1]`` is seen after ``gap`` coasted boxes: the tracker's prediction for this frame
        (the last coasted box moved on by its last step) was off by a correction ``r``, which
        is spread over the coasted boxes (the ``k``-th of ``gap`` moved by ``r · k / (gap +
        1)``), when it is small — at most half of ``jitter`` px per frame on the centre, and
        the box's area within ``stable`` of the last one's. A larger correction is the box
        jumping to another blob, not a motion: it stays one shift, as before."""
        z, c = np.array(h[-1]), np.array(h[-2])
        v = c - np.array(h[-3])
        r = z - (c + v)
        centre = np.abs((r[:2] + r[2:]) / 2).max()
        area = ((z[2] - z[0]) * (z[3] - z[1])) / max((c[2] - c[0]) * (c[3] - c[1]), 1.0)
        resized = self.stable > 0 and not self.stable <= area <= 1 / self.stable
        if centre > self.jitter / 2 * (gap + 1) or resized:
            return
        n = min(gap, len(h) - 2)
        for k in range(1, n + 1):
            i = len(h) - 2 - n + k
            h[i] = tuple((np.array(h[i]) + r * (gap - n + k) / (gap + 1)).tolist())

    def points(self, boxes: np.ndarray) -> np.ndarray:
        """The reference point ``(y, x)`` of each box (``k × 4``, ``y0, x0, y1, x1``): the
        centre, or with ``point="free"`` (**[decision]**) on each axis the mean of the sides
        that no box of ``boxes`` has on the frame's edge — a far car coming in at the top has
        its box's top held at ``y = 0`` while its bottom moves: its centre moves at half its
        speed and its sideways wobble reads as random, its bottom side moves with the car
        (as NRFT's ``straight_on="free"`` measures its path). Both sides held, or none: the
        centre."""
        yc, xc = (boxes[:, 0] + boxes[:, 2]) / 2, (boxes[:, 1] + boxes[:, 3]) / 2
        if self.point != "free" or self.size is None or not len(boxes):
            return np.stack([yc, xc], axis=1)
        W, H = self.size
        held = (
            bool((boxes[:, 0] <= 0.5).any()),  # top
            bool((boxes[:, 1] <= 0.5).any()),  # left
            bool((boxes[:, 2] >= H - 0.5).any()),  # bottom
            bool((boxes[:, 3] >= W - 0.5).any()),  # right
        )

        def side(lo: np.ndarray, hi: np.ndarray, mid: np.ndarray, lo_held: bool, hi_held: bool):
            return hi if lo_held and not hi_held else lo if hi_held and not lo_held else mid

        y = side(boxes[:, 0], boxes[:, 2], yc, held[0], held[2])
        x = side(boxes[:, 1], boxes[:, 3], xc, held[1], held[3])
        return np.stack([y, x], axis=1)

    def _stride(self, tid: int) -> int:
        h = self._boxes.get(tid, [])[-2 * self.P - 1 :]
        last = self._spacing.get(tid, STRIDES[0])
        if len(h) > last:
            c = self.points(np.array(h, float))
            standing = np.abs(c[-1] - c[-1 - last]).sum() < 0.5  # over its last spacing
            step = np.abs(np.diff(c, axis=0))
            m = float(np.median(step.max(axis=1) if self.speed == "axis" else step.sum(axis=1)))
            if m > 0 and not standing:  # it moves: its speed; standing, the last one stays
                self._speed[tid] = m
        v = self._speed.get(tid)
        s = STRIDES[0] if v is None else next(
            (q for q in STRIDES if v * q >= self.jitter), STRIDES[-1])  # fmt: skip
        self._spacing[tid] = s
        return s

    def shifts(self, tid: int) -> tuple[np.ndarray | None, int]:
        """The track's displacements and their spacing ``s`` in frames; ``None`` for a track
        seen in fewer than ``P·s + 1`` frames (``young="wait"``, **[decision]**: a young slow
        track's motion cannot yet outgrow its box's jitter, and read at a shorter spacing it
        is random) — with ``young="shorter"`` it is read at the longest spacing its history
        allows, ``(None, 1)`` below ``P + 1`` frames."""
        h = self._boxes.get(tid, [])
        s = self._stride(tid)
        if len(h) < self.P * s + 1:
            if self.young == "wait":  # its motion cannot outgrow the jitter yet
                return None, s
            s = max((q for q in STRIDES if len(h) >= self.P * q + 1), default=0)
            if not s:
                return None, 1
        bx = np.array([h[-1 - k * s] for k in range(self.P + 1)], float)
        c = self.points(bx)
        d = c[:-1] - c[1:]  # the reference point's shifts
        if self.stable > 0:
            area = (bx[:, 2] - bx[:, 0]) * (bx[:, 3] - bx[:, 1])
            r = area[:-1] / np.maximum(area[1:], 1.0)
            bad = (r < self.stable) | (r > 1 / self.stable)
            if bad.all():
                d[:] = 0.0
            elif bad.any():
                d[bad] = np.median(d[~bad], axis=0)
        return d, s
