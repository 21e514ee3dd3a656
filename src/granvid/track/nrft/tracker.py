"""Steps 4–7 of NRFT: objects from the object map, their corner granules, the location's
roughness, the entropy step for ambiguous granules, identities through occlusion
(:mod:`granvid.track.nrft` states every reading)."""

from __future__ import annotations

import math
import statistics
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np
from numba import njit
from scipy.optimize import linear_sum_assignment

from granvid.errors import ParameterError
from granvid.granules import _kernels as K
from granvid.segment.granular import ThreePointModel, open_close, prime_frames, regions
from granvid.track.nrft.config import NRFTConfig
from granvid.track.nrft.entropy import granule_entropies
from granvid.track.nrft.filter import NRSFilter
from granvid.track.nrft.motion import (
    ALL_CORNERS,
    coast_velocity,
    free_corners,
    free_path,
    goes_somewhere,
    granule_shift,
    reach,
    trend_strength,
)
from granvid.types import (
    Approximation,
    Box,
    Frame,
    Track,
    TrackState,
    as_image,
    iou_matrix,
    to_uint8,
)

__all__ = ["NRFTTracker", "stacked_groups"]

#: ``lineage``: frames given after a tentative track's end within which a successor inherits its
#: first frame, and the IoU of the boxes that makes it a successor
LINEAGE_GAP, LINEAGE_IOU = 3, 0.3
#: the ``missing`` count that ends a tentative track whose region a confirmed track took
TAKEN = 99


def stacked_groups(
    stats: np.ndarray,
    overlap: float,
    gap: float,
    *,
    fill_gap: float = 0.0,
    filled: Callable[[slice, slice], bool] | None = None,
) -> np.ndarray:
    """Join regions that are pieces of one upright object: two regions are one when the
    narrower one's columns lie at least ``overlap`` inside the other's and the rows between
    them are at most ``gap`` × the taller one's height — or at most ``fill_gap`` × that height
    and ``filled(rows, cols)`` says the gap between them (those rows, the shared columns) is
    the object's too. ``stats`` is ``n × 5`` (x, y, w, h, area; a zero area is no region);
    returns each label's group label (``n``, the smallest label of its group), joined
    transitively on the grown boxes.

    Greedy, in label order: the first pair ``(a, b)`` (``a < b`` among the regions still
    apart) that is one object is joined into ``a``'s grown box, and the search starts again
    (compiled, :func:`_stack_scan`). ``filled`` is asked at most once per pair of boxes: its
    answer depends on them alone."""
    n = len(stats)
    root = np.arange(n, dtype=np.int64)
    box = np.array(stats[:, :4], np.float64)  # grown in place: the caller's stats stay
    alive = np.flatnonzero(stats[:, 4] > 0).astype(np.int64)
    alive = alive[alive > 0]
    m = len(alive)
    # ``filled``'s answers per pair of regions (by their rank in ``alive``): −1 not asked
    # since either box last grew
    rank = np.zeros(n, np.int64)
    rank[alive] = np.arange(m)
    answer = np.full((m, m) if filled is not None else (1, 1), -1, np.int8)
    ask = np.zeros(6, np.int64)
    while True:
        m = _stack_scan(box, alive, m, root, float(overlap), float(gap), float(fill_gap),
                        filled is not None, rank, answer, ask)  # fmt: skip
        if ask[0] < 0:
            return root
        i, j, r0, r1, c0, c1 = (int(v) for v in ask)
        answer[rank[i], rank[j]] = bool(filled(slice(r0, r1), slice(c0, c1)))  # type: ignore[misc]


@njit(cache=True)
def _stack_scan(
    box, alive, m, root, overlap, gap, fill_gap, fill, rank, answer, ask
):  # pragma: no cover - compiled
    """The greedy joins of :func:`stacked_groups` on ``alive[:m]`` (labels, in order) until
    no pair joins (``ask[0] = −1``) or a pair needs ``filled``'s answer, not yet in ``answer``
    (``ask`` = its labels, rows and columns); returns the new ``m``."""
    while True:
        joined = False
        for a in range(m):
            i = alive[a]
            x1, y1, w1, h1 = box[i, 0], box[i, 1], box[i, 2], box[i, 3]
            for b in range(a + 1, m):
                j = alive[b]
                x2, y2, w2, h2 = box[j, 0], box[j, 1], box[j, 2], box[j, 3]
                c0, c1 = max(x1, x2), min(x1 + w1, x2 + w2)
                if c1 - c0 < overlap * min(w1, w2):
                    continue
                r0, r1 = min(y1 + h1, y2 + h2), max(y1, y2)  # the rows between them
                if r1 - r0 > gap * max(h1, h2):
                    if not fill or r1 - r0 > fill_gap * max(h1, h2):
                        continue
                    ans = answer[rank[i], rank[j]]
                    if ans < 0:
                        ask[0], ask[1] = i, j
                        ask[2], ask[3], ask[4], ask[5] = int(r0), int(r1), int(c0), int(c1)
                        return m
                    if ans == 0:
                        continue
                X, Y = min(x1, x2), min(y1, y2)
                box[i, 0], box[i, 1] = X, Y
                box[i, 2], box[i, 3] = max(x1 + w1, x2 + w2) - X, max(y1 + h1, y2 + h2) - Y
                for k in range(root.size):
                    if root[k] == j:
                        root[k] = i
                for k in range(b, m - 1):
                    alive[k] = alive[k + 1]
                m -= 1
                if fill:  # the grown box's answers are stale
                    answer[rank[i], :] = -1
                    answer[:, rank[i]] = -1
                joined = True
                break
            if joined:
                break
        if not joined:
            ask[0] = -1
            return m


@dataclass
class _Track:
    id: int
    box: Box
    mask: np.ndarray | None
    corners: deque = field(default_factory=deque)
    models: deque = field(default_factory=deque)
    areas: deque = field(default_factory=deque)  # pixel counts of ``models``
    colors: tuple[np.ndarray, np.ndarray] | None = None  # model's colour granules, counts
    model_px: np.ndarray | None = None  # the model's pixels (colour_granules="eq3.5")
    hits: int = 1
    born: int = 0  # frame it was spawned (a tentative track; confirmed later)
    first_box: Box | None = None  # its box then
    missing: int = 0
    confirmed: bool = False
    state: TrackState = TrackState.MOVING
    predicted: Box | None = None
    visible: np.ndarray | None = None
    odd: int = 0
    last_noise: int = -(10**9)  # ``hits`` at the last noise shift (|ℵ_V| = 1)
    held: tuple[int, Box] | None = None  # (update, box) where a coasting track looked stopped
    last_stop: int = -(10**9)  # update (frame given) of the last stop
    stop_pred: Box | None = None  # the box predicted at that stop, if it was a lone one
    diag: dict = field(default_factory=dict)
    seen_ro: deque = field(default_factory=lambda: deque(maxlen=8))  # RÕ where it was seen
    # (frame, box) where it was seen while tentative: its path (``straight``) and, once it is
    # confirmed, the first report's ``tentative`` (then None)
    tentative: list | None = field(default_factory=list)
    seen_at: deque = field(default_factory=deque)  # (update, cx, cy) seen (``coast_fit``)


def colour_roughness(model_px: np.ndarray, region_px: np.ndarray, thr_c: float = 5.0) -> float:
    """``RÕ`` of Eq. 4.13 over Eq. 3.5's colour neighborhood granules
    (:func:`granvid.granules.methods.color_granules`, ``thr_c`` per channel) of the model's and
    the predicted region's pixels together: the share of the model's pixels whose granule does
    not occur in the region (each model granule weighted by its pixels, as the grid reading).

    >>> m = np.array([[9, 9, 9]] * 4, np.uint8)
    >>> colour_roughness(m, np.array([[11, 11, 11]], np.uint8))  # 9 and 11: one granule
    0.0
    >>> colour_roughness(m, np.array([[90, 11, 11]], np.uint8))
    1.0
    """
    from granvid.granules.methods import color_granules

    if not len(model_px):
        return 0.0
    if not len(region_px):
        return 1.0
    lab = color_granules(np.concatenate([model_px, region_px]), thr_c).labels
    lm, lr = lab[: len(model_px)], lab[len(model_px) :]
    return float(1.0 - np.count_nonzero(np.isin(lm, lr)) / len(lm))


class NRFTTracker:
    """Unsupervised multi-object tracker; ``tracks = tracker.update(frame)`` per frame."""

    def __init__(self, config: NRFTConfig | None = None) -> None:
        self.config = config or NRFTConfig()
        c = self.config
        # steps 1-3; the granular object map takes every granule's band share (step 2 below)
        self.filter = NRSFilter(c, every_share=c.object_map == "granular")
        self._bg_pending: tuple[np.ndarray, np.ndarray] | None = None
        self._frames: deque[np.ndarray] = deque(maxlen=c.P_max + 1)
        step = max(1, int(c.thr_c))  # colour-granule bins (Eq. 3.5) and their scratch
        self._codes = K.colour_code_table(step)
        self._table = np.zeros((255 // step + 1) ** 3, np.int64)
        self._seen = np.zeros_like(self._table)  # cover test marks, by call number
        self._calls = 0
        self._tracks: list[_Track] = []
        # tentative tracks that ended lately, with the frame they ended (``lineage``)
        self._gone: deque[tuple[int, _Track]] = deque(maxlen=64)
        self._next_id = 1
        self.log: list[dict] = []
        self.frame_index = -1
        # frames given: the clock of every "the frame before" and "within k frames" here (frame
        # indices skip when frames are, ``--step``), and of the coasting fit
        self._updates = 0
        #: boxes (k × 4, x y w h) of the object map's regions in the last frame (step 4's input)
        self.detections = np.zeros((0, 4))

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """Start the three-point background (the filter's ``bg``: the granular object map's
        and the book's background) at the per-pixel median of ``images`` — the first frames
        of a file, RGB, the size the tracker will see — instead of the first frame's values
        (:mod:`granvid.segment.granular`, step 4), when ``config.prime`` (the granular preset;
        False, nothing primed, otherwise). Before the first :meth:`update`."""
        if not self.config.prime:
            return False
        if self._frames:
            raise ParameterError("prime NRFT before its first frame")
        stack = to_uint8(prime_frames(images))  # as update() takes a frame
        self.filter.bg.prime(stack.reshape(len(stack), -1, 3))
        return True

    @property
    def P(self) -> int:
        """The filter's current ``P`` (Algorithm 2 adapts it)."""
        return self.filter.P

    @property
    def T1(self) -> float:
        return self.filter.T1

    @property
    def T2(self) -> float:
        return self.filter.T2

    @property
    def _gran(self):  # noqa: ANN202 - the last frame's Granulation
        return self.filter.gran

    @property
    def _bg(self) -> ThreePointModel:
        return self.filter.bg

    @property
    def filter_maps(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The NRS filter's ``P`` outputs ``(low(O_c), upp(O_c))``, ``c = 1..P``, of the last
        frame (Eq. 4.3–4.6)."""
        return self.filter.maps

    # -- step 4: velocity and acceleration granules ---------------------------------------------
    def _motion(self, t: _Track, *, acceleration: bool = True) -> tuple[np.ndarray, int]:
        """Predicted corner shift (4 × 2) and the ``|ℵ_V|`` that ``corners`` of the corners that
        count reach (all four by default: the smallest corner's)."""
        shift, counts, free = self._granules(t, acceleration)
        return shift, self._reach(counts[free])

    def _reach(self, counts: np.ndarray) -> int:
        return reach(counts, self.config.corners)

    def _granules(
        self, t: _Track, acceleration: bool, ThV: float | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Predicted corner shift (4 × 2), the four corners' ``|ℵ_V|`` and which corners count
        (:meth:`_free_corners`)."""
        free = self._free_corners(t)
        if len(t.corners) < 2:
            return np.zeros((4, 2)), np.ones(4, np.int64), free
        cs = np.array(t.corners, np.float64)  # k × 4 × 2
        c = self.config
        shift, counts = granule_shift(
            cs, c.ThV if ThV is None else ThV, c.ThA, acceleration, c.accel_min
        )
        return shift, counts, free

    def _free_corners(self, t: _Track) -> np.ndarray:
        """Which of the four corners carry the object's motion (``border="free"``:
        :func:`~granvid.track.nrft.motion.free_corners`); else all four."""
        if self.config.border != "free" or not t.corners or not self._frames:
            return ALL_CORNERS
        H, W = self._frames[-1].shape[:2]
        return free_corners(t.corners, W, H)

    def _predict(self, t: _Track, W: int, H: int) -> Box:
        """Eq. 4.12 per corner; **[decision]** the four corner moves are averaged into one
        translation of the last box (a partly hidden object keeps its size), and while the track
        coasts (occluded) the acceleration term is left out (constant velocity), so repeated
        predictions do not compound it — and with **[switch]** ``coast_fit`` the velocity is
        the least-squares line of its last observed centres when that line agrees with its
        recent ones (:func:`~granvid.track.nrft.motion.coast_velocity`). With
        ``border="free"`` only the corners the frame's edge did not hold are averaged (a held
        corner's zero shift is the frame's, not the object's)."""
        k = self.config.coast_fit
        v = None
        if k and t.state == TrackState.OCCLUDED:
            v = coast_velocity(t.seen_at, max(self.P + 1, 4))
        if v is not None:
            dx, dy = float(v[0]), float(v[1])
        else:
            shift, _, free = self._granules(t, t.state != TrackState.OCCLUDED)
            # averaged in Python: a NumPy mean over four rows costs more than the rest
            moves = [m for m, f in zip(shift.tolist(), free.tolist()) if f]
            dx = sum(m[0] for m in moves) / len(moves)
            dy = sum(m[1] for m in moves) / len(moves)
        b = t.box
        if not (self.config.edge_hold and self.config.border == "free"):
            return b.shifted(dx, dy)
        # **[switch]** ``edge_hold``: an object coming in through the frame's edge (a side of
        # its box on the edge, the free corners moving away from it) grows in view: that side
        # stays on the edge while the others move (Eq. 4.12 predicts each corner; a held
        # corner's place is the edge's). While it coasts nothing says how much of it came in:
        # along that axis its box stays. One going out through the edge keeps its size and
        # slides out, as a ground truth of the whole object does.
        hx0, hx1 = b.x <= 0.5 and dx > 0, b.x1 >= W - 0.5 and dx < 0
        hy0, hy1 = b.y <= 0.5 and dy > 0, b.y1 >= H - 0.5 and dy < 0
        if t.state == TrackState.OCCLUDED:
            return b.shifted(0.0 if hx0 or hx1 else dx, 0.0 if hy0 or hy1 else dy)
        x0, x1 = (b.x if hx0 else b.x + dx), (b.x1 if hx1 else b.x1 + dx)
        y0, y1 = (b.y if hy0 else b.y + dy), (b.y1 if hy1 else b.y1 + dy)
        return Box.from_xyxy(x0, y0, max(x1, x0 + 1.0), max(y1, y0 + 1.0))

    # -- step 5: roughness of the location estimate --------------------------------------------
    def _colorgran(
        self, img: np.ndarray, mask: np.ndarray, box: Box
    ) -> tuple[np.ndarray, np.ndarray]:
        """Colour granules (Eq. 3.5, bins of ``thr_c`` per channel) of the masked pixels, as
        sorted codes, with their pixel counts; ``box`` is the mask's tight box (only the
        pixels inside it are read)."""
        H, W = mask.shape
        rs, cs = box.pixel_slices(W, H)
        win = np.ascontiguousarray(img[rs, cs]).reshape(-1, 3)
        return K.color_granule_counts(win, mask[rs, cs].ravel(), self._codes, self._table)

    def _roughness(self, img: np.ndarray, t: _Track, pred: Box) -> float:
        """Eq. 4.13, ``RÕ = 1 − |colorgran(L̃) ∩ colorgran(O_m)| / |colorgran(O_m)|``, with
        **[decision]** each model granule weighted by its pixels (textured objects have many
        rare colour granules that come and go with noise). ``colour_granules="grid"``: fixed
        bins of ``thr_c`` per channel (compiled, the default); ``"eq3.5"``:
        :func:`colour_roughness`."""
        H, W = img.shape[:2]
        if self.config.colour_granules == "eq3.5":
            rs, cs = pred.pixel_slices(W, H)
            if t.model_px is None or not len(t.model_px):
                return 0.0
            return colour_roughness(t.model_px, img[rs, cs].reshape(-1, 3), self.config.thr_c)
        if t.colors is None or not t.colors[1].sum():
            return 0.0
        keys, counts = t.colors
        rs, cs = pred.pixel_slices(W, H)
        self._calls += 1
        w = K.color_granules_cover(
            img,
            rs.start,
            rs.stop,
            cs.start,
            cs.stop,
            self._codes,
            keys,
            counts,
            self._seen,
            self._calls,
        )
        return 1.0 - w / int(counts.sum())

    # -- the per-frame algorithm ------------------------------------------------------------------
    def update(self, frame: Frame | np.ndarray) -> list[Track]:
        """Process one frame; returns the confirmed tracks (moving, stopped or occluded)."""
        img = as_image(frame)
        if img.ndim != 3 or img.shape[2] != 3:
            raise ParameterError(f"NRFT needs RGB frames (H×W×3), got shape {img.shape}")
        if img.dtype != np.uint8:  # 8-bit colour granules (Eq. 3.5) and masks
            img = to_uint8(img)
        else:  # the last P frames are kept: a copy, the caller may reuse its frame buffer
            img = img.copy()
        H, W = img.shape[:2]
        if self._frames and self._frames[-1].shape != img.shape:
            raise ParameterError(
                f"frame size changed from {self._frames[-1].shape[1::-1]} to {(W, H)}"
            )
        self.frame_index = frame.index if isinstance(frame, Frame) else self.frame_index + 1
        self._updates += 1
        self._frames.append(img)
        if len(self._frames) < 2:
            self.log.append({"frame": self.frame_index, "note": "first frame: no motion yet"})
            return []
        if self._bg_pending is not None:
            prev, fg = self._bg_pending
            self._bg.update(np.ascontiguousarray(prev).reshape(-1, 3), fg)
            self._bg_pending = None
        low, upp, info = self.filter(img, self._frames, self.frame_index)
        gfg = None
        if self.config.object_map == "granular":
            # the granular segmenter's decision (segment/granular.py) on this frame's granules:
            # the variable-precision lower approximation of the pixels off the background
            # (κ, each granule's share off the background: the filter's band shares, taken
            # once for every granule; the same decision as approximating the changed pixels)
            kappa = self.filter.off_background()
            if kappa is not None:
                # np.take: the same gather as indexing, 2.7× faster on a frame of labels
                gfg = np.take(kappa >= self.config.beta, self._gran.labels)
            else:
                X = self._bg.changed(np.ascontiguousarray(img).reshape(-1, 3)).reshape(H, W)
                gfg = self._gran.approximate(X, beta=self.config.beta)[0].lower
            self._bg_pending = (img, gfg)  # selective update, as the segmenter's
            gfg = open_close(gfg) > 0
        elif self.config.background:
            # freeze only where something changes now (the lower approximation, dilated): a
            # region that differs from the background but does not move — the ghost of an object
            # that was there when the model started — is absorbed into the background
            fg = cv2.dilate(low.astype(np.uint8), np.ones((9, 9), np.uint8)) > 0
            # applied when the next frame arrives: all of this frame's filter maps (also those
            # asked for later, :attr:`filter_maps`) see the background they were computed with
            self._bg_pending = (img, fg)
        # split the object map into objects: **[decision]** regions closer than ``join`` pixels
        # are one object (a car's wheels, windows and body granules change separately)
        k = self.config.join
        omap = upp if self.config.object_map == "upper" else (low if gfg is None else gfg)
        grouped = (
            cv2.dilate(omap.astype(np.uint8), np.ones((k, k), np.uint8))
            if k > 1
            else omap.astype(np.uint8)
        )
        n, lab, stats = regions(grouped)
        # each region's pixels, tight box and size are the object map's own, not the dilated
        # grouping's (its boxes were 3 px larger on every side and ``min_area`` counted the
        # dilation)
        stats = K.masked_label_stats(lab, omap, n)
        c = self.config
        fill = c.fill_gap > 0 and n > 2 and (c.background or c.object_map == "granular")
        if c.stack_gap > 0 or fill:
            # **[switch]** the pieces of one upright object (a walker's head, jacket and
            # trousers, apart where their colours match the background) are one object:
            # ``stack_gap`` whatever lies between them; ``fill_gap`` when what lies between
            # them is off the background too (the torso whose granule is the wall's)
            def filled(rows: slice, cols: slice) -> bool:
                off = self._bg.changed_window(img, rows, cols)
                return off.size > 0 and float(off.mean()) >= c.fill_share

            root = stacked_groups(stats, c.stack_overlap, c.stack_gap, fill_gap=c.fill_gap,
                                  filled=filled if fill else None)  # fmt: skip
            if (root != np.arange(n)).any():
                lab = np.take(root.astype(lab.dtype), lab)
                stats = K.masked_label_stats(lab, omap, n)
        dets = [k for k in range(1, n) if stats[k, cv2.CC_STAT_AREA] >= self.config.min_area]
        dboxes = np.array(
            [[stats[k, 0], stats[k, 1], stats[k, 2], stats[k, 3]] for k in dets], float
        ).reshape(-1, 4)
        self.detections = dboxes
        preds = [self._predict(t, W, H) for t in self._tracks]
        for t, p in zip(self._tracks, preds):
            t.predicted = p
        claim: dict[int, list[int]] = {}
        matched_t: set[int] = set()
        if self._tracks and dets:
            pb = np.array([p.as_array() for p in preds])
            iou = iou_matrix(pb, dboxes)
            # an occluded track is re-acquired by a region near its prediction (its centre
            # within one box size), since the prediction drifts while nothing is seen
            pc = pb[:, :2] + pb[:, 2:] / 2
            dc = dboxes[:, :2] + dboxes[:, 2:] / 2
            dist = np.abs(pc[:, None, :] - dc[None, :, :]).max(axis=2)
            reach = np.maximum(pb[:, 2], pb[:, 3])[:, None]
            occl = np.array([t.state == TrackState.OCCLUDED and t.confirmed for t in self._tracks])[
                :, None
            ]
            score = np.where(
                iou >= self.config.match_iou, iou, np.where(occl & (dist <= reach), 0.05, 0.0)
            )
            conf = np.array([t.confirmed for t in self._tracks])
            score = score + conf[:, None] * (score > 0)  # confirmed tracks first
            r, c = linear_sum_assignment(-score)
            for i, j in zip(r, c):
                if score[i, j] > 0:
                    claim.setdefault(j, []).append(i)
                    matched_t.add(i)
            # several confirmed tracks predicted into one region: overlap
            for i in range(len(self._tracks)):
                if i in matched_t or not self._tracks[i].confirmed:
                    continue
                j = int(np.argmax(score[i]))
                if score[i, j] > 0:
                    claim.setdefault(j, []).append(i)
                    matched_t.add(i)
            # a region claimed by a confirmed track is no new object: drop tentative claimants
            for idxs in claim.values():
                if any(self._tracks[i].confirmed for i in idxs):
                    for i in [i for i in idxs if not self._tracks[i].confirmed]:
                        idxs.remove(i)
                        self._tracks[i].missing = TAKEN
        used_d = set(claim)
        for j, idxs in claim.items():
            region = lab == dets[j]
            if len(idxs) == 1:
                self._assign(img, self._tracks[idxs[0]], region)
            else:
                self._resolve([self._tracks[i] for i in idxs], region)
        for i, t in enumerate(self._tracks):
            if i not in matched_t:
                self._unseen(img, t)
        for j, k in enumerate(dets):
            if j not in used_d:
                self._spawn(lab == k)
        kept = []
        for t in self._tracks:
            if self._alive(t):
                kept.append(t)
            elif self.config.lineage and not t.confirmed and t.missing != TAKEN:
                # a tentative track that ended (not taken by a confirmed one): a successor
                # spawned where it was is the same object (:meth:`_spawn`)
                self._gone.append((self._updates, t))
        self._tracks = kept
        self._drop_fragments()
        info["tracks"] = sum(t.confirmed for t in self._tracks)
        self.log.append(info)
        snr = info["snr"] if math.isfinite(info["snr"]) else None
        return [self._public(t, low, snr) for t in self._tracks if t.confirmed]

    def _remember(self, t: _Track, mask: np.ndarray, img: np.ndarray) -> None:
        box = Box.from_mask(mask)
        if box is None:
            return
        if t.state == TrackState.OCCLUDED and len(t.corners) >= 2:
            # re-acquired after an occlusion: **[decision]** re-anchor the corner history at the
            # observed box so the coasting velocity carries on instead of a jump
            v = np.asarray(t.corners[-1]) - np.asarray(t.corners[-2])
            off = box.corners - v - np.asarray(t.corners[-1])
            t.corners = deque(np.asarray(c) + off for c in t.corners)
        t.box, t.mask = box, mask
        t.seen_at.append((self._updates, box.x + box.w / 2, box.y + box.h / 2))
        if not t.confirmed:
            t.tentative.append((self.frame_index, box))
        t.corners.append(box.corners)
        t.models.append(mask)
        t.areas.append(int(np.count_nonzero(mask)))
        while len(t.corners) > self.P + 1:
            t.corners.popleft()
        while len(t.models) > self.P:
            t.models.popleft()
            t.areas.popleft()
        t.colors = self._colorgran(img, mask, box)
        if self.config.colour_granules == "eq3.5":
            t.model_px = img[mask]

    def _assign(self, img: np.ndarray, t: _Track, region: np.ndarray) -> None:
        """One region for one track. Step 5: when the predicted location's colour granules do
        not match the model (``RÕ > Th_O``) or the region lost part of the model's area, an
        occlusion is suspected: step 6 resolves the region's granules and the object's location
        is the prediction (so a partly hidden object keeps its full box); else the region is the
        object. A size change — and with ``new_look`` a colour change — that lasts ``P``
        frames is the object's new state, no occlusion."""
        pred = t.predicted or t.box
        ro = self._roughness(img, t, pred)
        t.diag = {"roughness": ro}
        area = np.count_nonzero(region)
        # reference size: the median of the last P models (one bad frame does not redefine it)
        model_area = int(statistics.median(t.areas)) if t.areas else area
        partial = area < self.config.partial * model_area
        grown = area > model_area / self.config.partial
        if grown:
            # **[switch]** a grown region whose box still overlaps the prediction at
            # ``grown_iou`` is the object grown (a car that approaches grows by more than 5 %
            # a frame), not a merge with a neighbour, whose box reaches well beyond
            rb = Box.from_mask(region)
            grown = rb is None or rb.iou(pred) < self.config.grown_iou
        t.hits += 1
        t.missing = 0
        if ro > self.config.Th_O and not (partial or grown) and self.config.drift:
            # **[decision]** ``drift``: the test made again at the region's own box; a region
            # of the model's size and colours is the object, the prediction slid off it
            rb = Box.from_mask(region)
            at = self._roughness(img, t, rb) if rb is not None else 1.0
            if at <= self.config.Th_O:
                t.diag["drifted"] = ro  # the prediction's RÕ; the region's is kept below
                ro = t.diag["roughness"] = at
        if partial or grown or (self.config.new_look and ro > self.config.Th_O):
            t.odd += 1
        else:
            t.odd = 0
        # a size change that lasts P frames is the object's new size, not an occlusion
        if t.confirmed and t.odd <= self.P and (ro > self.config.Th_O or partial or grown):
            vis = self._entropy_mask([t], region)[0]
            t.diag.update(
                {
                    "suspected": "occlusion" if partial else ("merge" if grown else "roughness"),
                    "visible": np.count_nonzero(vis),
                }
            )
            va = np.count_nonzero(vis)
            if grown and self.config.partial * model_area <= va <= model_area / self.config.partial:
                region = vis  # the granules that belong to the object
            else:
                self._coast(t, seen=True)
                t.visible = vis
                return
        self._remember(t, region, img)
        t.seen_ro.append(ro)
        t.visible = region
        prev = np.array(t.corners)[-2] if len(t.corners) >= 2 else None
        moved = prev is not None and np.abs(t.corners[-1] - prev).max() > 0.5
        t.state = TrackState.MOVING if moved else TrackState.STOPPED
        self._confirm(t)

    def _resolve(self, ts: list[_Track], region: np.ndarray) -> None:
        """Overlap: split the region's granules between the claiming tracks (step 6)."""
        for t in ts:
            t.diag = {}
        masks = self._entropy_mask(ts, region)
        for t, m in zip(ts, masks):
            t.diag.update({"overlap": True, "pixels": np.count_nonzero(m)})
            # **[decision]** while objects overlap, each keeps its predicted box (its size and
            # velocity from before the overlap) and only its visible granules are reported; the
            # models are not relearnt from a merged region, so identities survive the crossing
            self._coast(t, seen=np.count_nonzero(m) >= self.config.min_area // 2)
            t.visible = m if m.any() else None
            t.hits += 1

    def _entropy_mask(self, ts: list[_Track], region: np.ndarray) -> list[np.ndarray]:
        """Assign each granule of ``region`` to the track whose ``EI_B − EI_O`` is largest and
        positive (else to the background)."""
        H, W = region.shape
        ri = np.flatnonzero(region)
        out = [np.zeros(H * W, bool) for _ in ts]
        if ri.size == 0:
            return [o.reshape(H, W) for o in out]
        # the region's granules (ascending), each pixel's index among them and their sizes in
        # the region: ``np.unique(..., return_inverse, return_counts)`` by table, not by sort
        gl = self._gran.labels.ravel()[ri]
        present = np.zeros(self._gran.n + 1, np.int64)  # present[g + 1]: granule g is there
        present[gl + 1] = 1
        gids = np.flatnonzero(present[1:])
        inv = np.cumsum(present)[gl]  # how many present granules have a smaller label
        size = np.bincount(inv, minlength=gids.size)
        card = self.config.cardinality
        csr = self._gran.csr() if card == "overlapping" else None
        scores = np.empty((len(ts), size.size))
        for k, t in enumerate(ts):
            nm = np.count_nonzero(t.mask) if t.mask is not None else 0
            ei_o, ei_b = granule_entropies(
                t.mask, list(t.models), ri, inv, size, W, t.predicted or t.box,
                self._motion(t)[0], nm, self.config.complement,
                cardinality=card, csr=csr, gids=gids,
            )  # fmt: skip
            scores[k] = ei_b - ei_o
            t.diag["ei_o"], t.diag["ei_b"] = float(ei_o.mean()), float(ei_b.mean())
        best = np.argmax(scores, axis=0)  # the first of equal scores, as a loop would keep
        best[scores[best, np.arange(size.size)] <= 0] = -1
        owner = best[inv]
        for k, t in enumerate(ts):
            out[k][ri[owner == k]] = True
            # the entropy step's outcome: granules resolved, and how many joined this object
            t.diag["ei_granules"] = int(size.size)
            t.diag["ei_object"] = int(np.count_nonzero(best == k))
        return [o.reshape(H, W) for o in out]

    def _coast(self, t: _Track, *, seen: bool = False) -> None:
        """Move the track to its predicted location (occlusion); ``seen`` when part of it is
        still visible (then it is not counted as missing)."""
        self._undo_stop(t)
        pred = t.predicted or t.box
        t.box = pred
        t.corners.append(pred.corners)
        while len(t.corners) > self.P + 1:
            t.corners.popleft()
        if not seen:
            t.missing += 1
            t.visible = None
        t.state = TrackState.OCCLUDED

    def _unseen(self, img: np.ndarray, t: _Track) -> None:
        """No region for this track. **[decision]** If its last location still looks like its
        model (``RÕ`` at most :meth:`_alike` there, and no worse than at the prediction —
        strictly better for a track that was moving) the object has stopped: it stays put (a
        motion-based filter does not see still objects). Otherwise it is hidden and coasts
        along its prediction (``occluded``). A track already coasting must pass that test on
        two frames in a row at the same place, and then stops there: half behind an occluder
        its last box still looks like the model for one frame, and a stop there slowed the
        coasting box (occlusion seed 2 drifted 10 px), while an object that stops as it is
        hidden stays alike frame after frame."""
        if not t.confirmed:
            t.missing += 1
            return
        held, t.held = t.held, None
        if t.state == TrackState.OCCLUDED and held and held[0] == self._updates - 1:
            r = self._roughness(img, t, held[1])
            if r <= self._alike(t) and self._still_there(img, t, held[1]):  # stopped there
                self._retake_step(t, held[1])  # not the coasting step
                self._stop(t, r)
                return
        stay = self._roughness(img, t, t.box)
        moved = self._roughness(img, t, t.predicted or t.box)
        # a moving track needs its last place to match strictly better than the predicted one: a
        # tie (both windows hold the model's colours) is no evidence that it stopped
        better = stay < moved if t.state == TrackState.MOVING else stay <= moved
        if stay <= self._alike(t) and better and self._still_there(img, t, t.box):
            if t.state != TrackState.OCCLUDED:
                self._stop(t, stay)
                return
            t.held = (self._updates, t.box)
        self._coast(t)

    def _still_there(self, img: np.ndarray, t: _Track, box: Box) -> bool:
        """**[switch]** (``stop_off``) a stop at ``box`` needs the object's last pixels (its
        region where it was last seen, inside ``box``) still off the three-point background: at
        least ``stop_off`` of them. The colour test alone cannot tell an object that stands from
        the background it left when its model's colour granules cover the background's too:
        a sliver of a walker entering at the frame's edge (H.264 ``occlusion`` seed 1) and a
        piece of a car (``sudden-change`` seed 3) "stopped" on the empty place and stayed
        there as false tracks. ``stop_off`` 0 is the colour test alone."""
        c = self.config
        if c.stop_off <= 0 or t.mask is None:
            return True
        H, W = img.shape[:2]
        rows, cols = box.pixel_slices(W, H)
        m = t.mask[rows, cols]
        if not m.any():
            return False
        off = self._bg.changed_window(img, rows, cols)
        return float(np.count_nonzero(off & m)) >= c.stop_off * float(np.count_nonzero(m))

    def _alike(self, t: _Track) -> float:
        """The ``RÕ`` up to which a place still looks like the track's model (``alike``):
        ``Th_O / 2``, or with ``"own"`` the largest ``RÕ`` the track had where it was seen in
        its last ``P`` frames when that is larger (up to ``Th_O``)."""
        lim = self.config.Th_O / 2
        if self.config.alike == "own" and t.seen_ro:
            lim = min(self.config.Th_O, max(lim, max(list(t.seen_ro)[-self.P :])))
        return lim

    def _undo_stop(self, t: _Track) -> None:
        """**[decision]** A moving track that stopped on the last frame and now coasts (hidden,
        or only partly seen) did not stop: its last region was missed as it went behind
        something. The stop's zero step in the corner history becomes the step predicted at the
        stop, and the prediction is made again, so the track coasts at the speed it had (demo
        scene seed 0: the second walker coasted behind the pillar at 1.4 px/frame instead of 2
        and was lost). Only for a lone stop (none in the ``P`` frames before it): an object
        found every other frame has a history of stops and double steps, whose velocity granule
        holds only the double steps — coasting on it would go twice as fast."""
        sp, t.stop_pred = t.stop_pred, None
        if t.state != TrackState.STOPPED or sp is None or t.last_stop != self._updates - 1:
            return
        self._retake_step(t, sp)  # the predicted step, not the stop
        H, W = self._frames[-1].shape[:2]
        t.predicted = self._predict(t, W, H)

    @staticmethod
    def _retake_step(t: _Track, box: Box) -> None:
        """Revise the last frame's step once this frame says what it was: the track was at
        ``box`` then (a coast that was a stop, :meth:`_unseen`; a stop that was a coast,
        :meth:`_undo_stop`)."""
        t.corners[-1] = box.corners
        t.box = box

    def _stop(self, t: _Track, roughness: float) -> None:
        """The object stands still at ``t.box``: a zero shift in its corner history."""
        lone = self._updates - t.last_stop > self.P
        # undone (:meth:`_undo_stop`) if the track coasts on the next frame
        t.stop_pred = t.predicted if t.state == TrackState.MOVING and lone else None
        t.last_stop = self._updates
        t.corners.append(t.box.corners)
        while len(t.corners) > self.P + 1:
            t.corners.popleft()
        t.state = TrackState.STOPPED
        t.missing = 0
        t.diag = {"roughness": roughness, "stopped": True}

    def _spawn(self, region: np.ndarray) -> None:
        box = Box.from_mask(region)
        if box is None:
            return
        t = _Track(
            self._next_id,
            box,
            region,
            born=self.frame_index,
            first_box=box,
            seen_at=deque(maxlen=self.config.coast_fit),
        )  # the fit's window only
        self._next_id += 1
        if self.config.lineage:
            self._inherit(t)
        t.corners.append(box.corners)
        t.tentative.append((self.frame_index, box))
        t.seen_at.append((self._updates, box.x + box.w / 2, box.y + box.h / 2))
        t.models.append(region)
        t.areas.append(int(np.count_nonzero(region)))
        t.colors = self._colorgran(self._frames[-1], region, box)
        if self.config.colour_granules == "eq3.5":
            t.model_px = self._frames[-1][region]
        self._tracks.append(t)

    def _inherit(self, t: _Track) -> None:
        """**[switch]** ``lineage``: a tentative track spawned where another ended at most
        :data:`LINEAGE_GAP` frames before (its last box overlapping the new one at IoU ≥
        :data:`LINEAGE_IOU`) is the same object seen again: it takes that one's first frame
        and box (the ``first_frame`` / ``first_box`` it reports once confirmed), the earliest
        of the lineage — and, when that one ended because its region was missed twice (a
        flicker, not its ``2P`` hits), its path and its hits too, so the path test sees the
        whole path and the lineage's life stays bounded by the same ``2P`` hits (a noise
        mover is still dropped after them). Its velocity granules start afresh."""
        while self._gone and self._updates - self._gone[0][0] > LINEAGE_GAP:
            self._gone.popleft()
        best = None
        for k, (_, old) in enumerate(self._gone):
            if old.box.iou(t.box) >= LINEAGE_IOU and (
                best is None or old.born < self._gone[best][1].born
            ):
                best = k
        if best is None:
            return
        old = self._gone[best][1]
        del self._gone[best]
        t.born, t.first_box = old.born, old.first_box
        if old.missing > 1 and old.hits < 2 * self.P:  # it flickered out
            t.tentative = old.tentative + t.tentative
            t.hits = old.hits + 1
            t.last_noise = old.last_noise

    def _confirm(self, t: _Track) -> None:
        """A region becomes a track after ``P`` frames when ``|ℵ_V| > P/2`` (consistent
        shifts; **[switch]** the granule width is ``max(ThV, ThV_rel · h)`` for a box ``h`` px
        tall: a walker's box jitters with its stride, in proportion to its size), no noise
        shift (``|ℵ_V| = 1`` on every corner: the box's latest move agrees with none of its
        earlier ones) was seen in its last ``noise_window · P`` frames, and **[decision]** the
        region is displaced: its corners' net move over the history is at least ``pace · ThV``
        px/frame, and (**[switch]**, :meth:`NRFTConfig.granular`) its centre's net move over
        its last ``2P`` frames is at least ``straight`` × the length of the path it took
        there — or (**[switch]** ``trend``) that path's least-squares slope is at least
        ``trend`` standard errors. A jittering distractor's shifts may agree by chance but
        cancel out, so its path goes nowhere however long it is, while a mover's goes
        somewhere at any speed and size (a far car at 1 px/frame, whose box jitters by as
        much; at 0.3 px/frame its drift is still sure). With ``border="free"``
        the corners held by the frame's edge do not count (module docstring, step 4)."""
        if t.confirmed:
            return
        c = self.config
        thv = max(c.ThV, c.ThV_rel * t.box.h)
        _, counts, free = self._granules(t, acceleration=False, ThV=thv)
        nv = self._reach(counts[free])
        if counts[free].max() == 1 and len(t.corners) >= 3:  # |ℵ_V| = 1 everywhere: noise
            t.last_noise = t.hits
        if t.hits < self.P or t.hits - t.last_noise < self.config.noise_window * self.P:
            return
        cs = np.array(t.corners, np.float64)
        pace = (cs[-1] - cs[0])[free].mean(axis=0) / (len(cs) - 1)  # net px/frame
        if c.straight > 0:  # the path over the last 2P frames goes somewhere
            k = 2 * self.P + 1
            path = np.array([b.corners for _, b in t.tentative[-k:]])
            if c.straight_on == "free" and c.border == "free" and self._frames:
                H, W = self._frames[-1].shape[:2]
                pts = free_path(path, W, H)
            else:  # the box centre: the mean of its four corners
                pts = path.mean(axis=1)
            if len(pts) < self.P + 1:
                return
            if not goes_somewhere(pts, c.straight) and not (
                c.trend > 0 and trend_strength(pts) >= c.trend
            ):
                return
        if nv > self.P / 2 and np.abs(pace).max() >= c.ThV * c.pace:
            t.confirmed = True

    def _drop_fragments(self) -> None:
        """**[decision]** A stopped track whose box lies (≥ 90 %) inside the box of a confirmed
        track at least twice its size ends: it is a piece of that object (a car's wheel found
        before its body), and its "stop" only says that the object's colours are still there.
        A truly still object that something larger passes in front of is hidden, not alike,
        so it coasts as ``occluded`` and is kept (``sudden-change`` seed 3: the wheel of the
        stopped car stayed as a second, stopped track for 100 frames once tracks coasted for
        20 frames)."""
        conf = [t for t in self._tracks if t.confirmed]
        pieces = {
            id(t)
            for t in conf
            if t.state == TrackState.STOPPED
            and any(
                u is not t
                and u.box.area >= 2 * t.box.area
                and u.box.overlap(t.box) >= 0.9 * t.box.area
                for u in conf
            )
        }
        if pieces:
            self._tracks = [t for t in self._tracks if id(t) not in pieces]

    def _alive(self, t: _Track) -> bool:
        if not t.confirmed:
            if t.missing > 1:
                return False
            if t.hits >= 2 * self.P:  # never moved consistently: a random (noise) mover
                return False
            return True
        if t.missing > self.config.max_missing:
            return False
        H, W = self._frames[-1].shape[:2]
        inside = t.box.clip(W, H).area / max(t.box.area, 1e-9)
        return t.missing == 0 or inside > 0.5  # a coasting track that leaves the frame ends

    def _public(self, t: _Track, low: np.ndarray, snr: float | None) -> Track:
        """The Track given out; its diagnostics: the frame's filter SNR (Eq. 4.7), the location
        roughness RÕ (Eq. 4.13) and, when step 6 ran, the mean ``EI_O``/``EI_B`` over the
        region's granules and how many of them joined the object; ``first_frame`` and
        ``first_box``, the frame it was spawned (before it was confirmed) and its box there;
        on the first frame it is reported, ``tentative``: the ``(frame, box)`` pairs where it
        was seen before (:func:`granvid.outputs.tracks.tentative_boxes`)."""
        v = t.visible
        ap = Approximation(v & low, v) if v is not None and v.any() else None
        diag = {"snr": snr, **t.diag, "first_frame": t.born, "first_box": t.first_box}
        if t.tentative is not None:  # the first frame it is reported in
            if t.tentative:
                diag["tentative"] = t.tentative
            t.tentative = None
        return Track(t.id, t.box, t.state, ap, predicted_box=t.predicted, diagnostics=diag)
