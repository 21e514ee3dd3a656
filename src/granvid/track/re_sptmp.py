"""RE-SpTmp: rough-entropy spatial + three-point temporal segmentation tracking (book ch. 2).

Partially supervised: :meth:`RESpTmpTracker.init` takes the first frame and a box around the
target; :meth:`RESpTmpTracker.update` then follows SPEC §2.3 step by step on every frame:

1. gray conversion (``Y = 0.3R + 0.59G + 0.11B``);
2. spatial segmentation: RE-UnEqGr (quadtree granules decomposed on the first frame, T* searched
   within ±16 of the previous T*, :class:`~granvid.segment.spatial.RESegmenter`); the object side
   (``> T*`` or ``≤ T*``) is the one the target's pixels fall on in the first box
   (**[decision]**);
3. temporal segmentation: three-point estimation over the previous ``n = 3`` frames
   (:class:`~granvid.segment.temporal.TPESegmenter`); **[decision]** (``temporal=
   "tpe+background"``, default) a pixel is temporal foreground only when it also leaves the
   long-horizon three-point background (:class:`~granvid.segment.granular.ThreePointModel`,
   ch. 2's TPE over the whole stream, not updated around the target): three frames flag both
   where the target is and where it was a frame or two ago, and only the first differs from
   the background. Where the background was never seen — the first box, until the target
   leaves it — the model starts from the first frame inpainted there (``unseen="inpaint"``,
   OpenCV's Telea inpainting from the surrounding background; ``unseen="tpe"``: the
   three-frame TPE decides alone there) and restarts from the first value seen outside the
   target's box. ``temporal="tpe"`` is the book's step;
4. the search box moves and grows in the direction of motion: with the box centre's
   displacement ``(dx, dy)`` over the last frame and step ``s = max(|dx|, |dy|, s_min)``, if
   ``dx > 0`` the right edge moves by ``+1.25 s`` and the left by ``−0.75 s``, else right
   ``+0.75 s`` and left ``−1.25 s``; the same for y. **[decision]** The box grown is the last
   reported one (``search_from="reported"``, see ``unbias``), with ``s_min = 3``;
   ``search_from="trimmed"`` grows the trimmed box with ``s_min = 2`` (the earlier default);
5. inside the box the pixels in **both** segmentations give the RGB mean and the maximum absolute
   deviation per channel; **[decision]** (``motion="flow"``, default) only pixels that move
   with the target count in steps 5–7 — their optical flow within ``flow_tol`` px/frame of the
   target's (see :meth:`RESpTmpTracker._flow_agree`) —, so another object passing behind it
   (a car, as dark as the pedestrian's jacket) is not object however its colour and motion
   mask read; ``motion="none"`` is the book's step;
6. every pixel of the box in **either** segmentation lying within that deviation of the mean on
   all three channels is object;
7. the box is refit to the object pixels: **[decision]** to the certain ones (the lower
   approximation, see :class:`RESpTmpConfig`), within the connected components of the object
   mask that meet the previous box moved by the last displacement, so far-off specks of the same
   colour do not stretch it. **[decision]** (``parts="temporal"``, default) the moving pixels
   of the *other* side of the gray threshold — temporal foreground that moves with the target
   but is not in the spatial segment, within those components: the skin-coloured head of a
   dark-clad walker, filled out to the spatio-color granules they lie in — join the object's
   upper approximation, and (unfilled) the box given out and the next search box; the
   tracker's own state (its velocity, the expected box and the motion test's reference) stays
   on the certain pixels, so a passing object that slipped into them cannot drag the track.
   ``parts="none"`` keeps only the book's single-side object.

The TPE history is primed with ``n`` copies of the first frame (**[decision]**), so motion is
seen from the second frame on instead of after ``n`` frames (a fast target would leave the
search box meanwhile). When the intersection of step 5 is empty the colour model of the previous
frame is used; when no object pixel is found the box keeps moving with the
last displacement (``occluded``) and the track is reported ``lost`` after ``max_lost`` such
frames. **[decision]** A target is also ``lost`` at once when its coasting box leaves the frame
(less than half of it inside) or its evidence collapses (the box found is under ``collapse`` of
the first box's area: the last pixels of a target walking out of view); a lost track stops
extrapolating — its box stays where the target was last seen, inside the frame — and its search
box widens by half the box's size each frame (without step 5's motion test: the target's motion
is unknown then), so it is re-acquired (``moving`` again) when
pixels in both segmentations of at least ``collapse`` of the first box's area show up near
there. Every box given out is clipped to the frame.
Each :class:`~granvid.types.Track` carries the object mask as a rough approximation: the lower
approximation = object pixels in both segmentations, the upper = all object pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from granvid.errors import ParameterError, check_choice
from granvid.segment.granular import ThreePointModel
from granvid.segment.spatial import RESegmenter
from granvid.segment.temporal import TPESegmenter
from granvid.types import Approximation, Box, Frame, Track, TrackState, as_image

__all__ = ["RESpTmpConfig", "RESpTmpTracker"]


def _count_quantiles(counts: np.ndarray, qs: tuple[float, ...]) -> list[float]:
    """``np.quantile`` (linear method) of the coordinates ``0 … len(counts) − 1``, coordinate
    ``i`` taken ``counts[i]`` times — a mask's row or column quantiles without listing its
    pixels."""
    ends = np.cumsum(counts)
    out = []
    for q in qs:
        h = (ends[-1] - 1) * q
        k = int(np.floor(h))
        lo, hi = np.searchsorted(ends, [k, min(k + 1, ends[-1] - 1)], side="right")
        out.append(float(lo + (h - k) * (hi - lo)))
    return out


def _median_rows(a: np.ndarray) -> np.ndarray:
    """``np.median(a, axis=0)`` of an ``n × k`` array by one partition (n ≥ 1)."""
    n = a.shape[0]
    k = n // 2
    if n % 2:
        return np.partition(a, k, axis=0)[k]
    p = np.partition(a, (k - 1, k), axis=0)
    return (p[k - 1] + p[k]) / 2


def _levels(gray: np.ndarray) -> np.ndarray:
    """Gray values rounded to the 8-bit levels 0…255 (as float32)."""
    return np.clip(np.rint(gray), 0, 255).astype(np.float32)


def _gray8(rgb: np.ndarray) -> np.ndarray:
    """8-bit gray (the book's weights, :func:`~granvid.types.to_gray`) of an RGB crop."""
    from granvid.types import to_gray

    return _levels(to_gray(rgb)).astype(np.uint8)


@dataclass(frozen=True)
class RESpTmpConfig:
    """Parameters of RE-SpTmp with the book's defaults.

    ``tpe_frames`` (N ≥ 3), ``E`` and ``sigma_min`` configure TPE (Eq. 2.2–2.9); ``search`` is the
    ±window of the T* search; ``grow_lead``/``grow_trail`` the 1.25/0.75 factors of step 4;
    ``step_min`` the smallest step s; ``max_lost`` frames without object pixels before ``lost``;
    ``collapse`` the share of the first box's area under which a box found is no evidence
    (module docstring);
    ``dev_margin`` gray levels added to the maximum deviation of step 6 (0 = the book's rule).

    ``spatial_scope``: ``"global"`` thresholds the whole frame with one T* (the book's wording);
    ``"local"`` (**[decision]**, default) computes T* from the first frame's quadtree granules that
    meet the search box enlarged by ``context`` × its size on each side — one global threshold
    cannot separate a target from a large background region of its own gray side (a pedestrian in
    a shadow), while the granules around the target can. ``refit``: step 7 refits the box to
    the ``"lower"`` approximation (**[decision]**, default: object pixels in both segmentations)
    or to all object pixels (``"upper"``, the literal reading), which floods whenever the spatial
    segment covers the background around the target. ``trim``: **[decision]** the refit box
    spans the ``trim``…``1 − trim`` quantiles of those pixels' coordinates (0 = their full
    extent); on OTB *Crossing* 0.05 lifts the mean IoU from 0.16 to 0.56 by ignoring a car that
    passes behind the pedestrian, at the price of a shrinking bias (boxes ≈ 0.84 of the true
    area). ``unbias``: **[decision]** the reported box is the trimmed one grown about its centre
    by ``1/(1 − 2·trim)`` (the span of those quantiles on an evenly filled extent); the tracker
    keeps the trimmed box as its state. With the literal TPE, reporting it unbiased gives
    Crossing 0.569 (from 0.56) and the synthetic walker 0.62–0.63 (from 0.55).
    ``keep_aspect``: report boxes with the first box's aspect ratio (same area); Crossing 0.609
    but the synthetic walker 0.53, so off by default.
    ``clip_to_box``: the Track's lower/upper approximations are cut to the reported box (the
    reconstruction outside it is TPE's trail): pixel F on the synthetic walker 0.70–0.72 →
    0.76–0.77 (precision 0.61–0.67 → 0.71–0.76); the tracking itself is unchanged.
    ``temporal`` (step 3) and ``search_from`` (step 4), with ``bg_freeze`` the size, relative
    to the target's box, of the region the background model does not learn: with
    ``"tpe+background"`` the trail is gone, so the search box can start from the reported
    (full-size) box without flooding. Crossing 0.569 → 0.607, pixel precision on the synthetic
    walker 0.71–0.76 → 0.99 (F 0.76–0.77 → 0.86–0.90); ``temporal="tpe"`` with
    ``search_from="trimmed"`` and ``step_min=2`` gives the previous behaviour (searching from
    the reported box with the literal TPE and ``step_min=2`` floods: Crossing 0.33), and
    ``"tpe+background"`` with the trimmed search box cuts the head and legs (0.585).
    ``unseen``: how the background hidden by the first box is modelled until it is seen
    (``"inpaint"``, default, or ``"tpe"``; step 3): on Crossing 0.607 → 0.618, the first
    frames' boxes no longer take in the road the first box hid. ``motion``, ``flow_tol``,
    ``flow_margin``: the motion test of step 5 (``"flow"``, default, or ``"none"``), its
    tolerance in px/frame and the margin around the search box the flow is computed over.
    With ``step_min = 3`` it lifts Crossing 0.618 → 0.685: the box no longer swells over the
    car passing behind the pedestrian (frames 28–51); the larger least step lets the search
    box regain a part the flow test cut a frame earlier (a leg that swung). Over
    ``flow_tol`` 2.5–4, ``flow_margin`` 16–24 and ``step_min`` 3–4 Crossing stays at
    0.669–0.685; with ``step_min = 2`` it falls to 0.60 (docs/results/ch2.md).
    ``parts`` (step 7): ``"temporal"`` (default) or ``"none"``; on the synthetic walker seeds
    0 / 1 / 2 the minimum IoU 0.59 / 0.60 / 0.53 → 0.78 / 0.75 / 0.70; Crossing 0.685 →
    0.692. ``part_fill``: the inclusion degree from which a spatio-color granule holding a
    part pixel fills it (:meth:`RESpTmpTracker._fill_parts`; 0: no fill): pixel recall on
    seeds 0–6 0.69–0.91 → 0.86–0.96 (0.5 and 0.9 give the same), the boxes unchanged.
    """

    tpe_frames: int = 3
    E: float = 3.0
    sigma_min: float = 2.0
    search: int = 16
    base: float = 10.0
    grow_lead: float = 1.25
    grow_trail: float = 0.75
    step_min: float = 3.0
    max_lost: int = 10
    collapse: float = 0.1
    dev_margin: float = 0.0
    spatial_scope: str = "local"
    context: float = 1.0
    refit: str = "lower"
    trim: float = 0.05
    unbias: bool = True
    clip_to_box: bool = True
    keep_aspect: bool = False
    temporal: str = "tpe+background"
    search_from: str = "reported"
    bg_freeze: float = 1.2
    unseen: str = "inpaint"
    motion: str = "flow"
    flow_tol: float = 3.0
    flow_margin: int = 20
    parts: str = "temporal"
    part_fill: float = 0.5

    @classmethod
    def literal(cls, **overrides) -> RESpTmpConfig:
        """SPEC §2.3's steps as the book prints them, none of the decisions above: one global
        RE threshold, TPE alone, the box grown from the last refit (``s_min = 2``) and refit to
        every object pixel, no trim, no motion test. On Crossing mean IoU 0.067, on the
        synthetic walker 0.06–0.09 (step 6 floods the search box): for reproducing and
        comparing the book's method, not for use."""
        base = {
            "spatial_scope": "global",
            "refit": "upper",
            "trim": 0.0,
            "unbias": False,
            "clip_to_box": False,
            "temporal": "tpe",
            "search_from": "trimmed",
            "step_min": 2.0,
            "motion": "none",
            "unseen": "tpe",
            "parts": "none",
        }
        return cls(**{**base, **overrides})


class RESpTmpTracker:
    """Track one object from a box on the first frame (book ch. 2); see the module docstring."""

    def __init__(self, config: RESpTmpConfig | None = None, *, track_id: int = 1) -> None:
        self.config = config or RESpTmpConfig()
        c = self.config
        check_choice("spatial_scope", c.spatial_scope, ("local", "global"))
        check_choice("refit", c.refit, ("lower", "upper"))
        check_choice("temporal", c.temporal, ("tpe", "tpe+background"))
        check_choice("search_from", c.search_from, ("reported", "trimmed"))
        check_choice("unseen", c.unseen, ("inpaint", "tpe"))
        check_choice("parts", c.parts, ("temporal", "none"))
        if not 0 <= c.part_fill <= 1:
            raise ParameterError(f"part_fill must be in [0, 1] (0: no fill), got {c.part_fill}")
        check_choice("motion", c.motion, ("flow", "none"))
        if not (c.flow_tol > 0 and c.flow_margin >= 0):
            raise ParameterError(
                f"need flow_tol > 0 and flow_margin >= 0, got {c.flow_tol}, {c.flow_margin}"
            )
        if not c.bg_freeze >= 1:
            raise ParameterError(f"bg_freeze must be >= 1, got {c.bg_freeze}")
        self.track_id = track_id
        self._box: Box | None = None
        self.threshold: int | None = None

    # -- spatial segmentation (step 2) -----------------------------------------------------------
    def _context(self, box: Box, W: int, H: int) -> Box:
        k = self.config.context
        return Box(
            box.x - k * box.w, box.y - k * box.h, box.w * (1 + 2 * k), box.h * (1 + 2 * k)
        ).clip(W, H)

    def _spatial(self, gray: np.ndarray, region: Box, rows: slice, cols: slice) -> np.ndarray:
        """Object side of the RE threshold in the window ``gray[rows, cols]``: T* from the whole
        frame (global) or from the granules meeting ``region`` (local); searched around the
        previous T* after the first frame. Gray levels are rounded to 8 bits (the granules'
        extremes after the min/max: rounding is monotone, so they are the same)."""
        c = self.config
        if c.spatial_scope == "global":
            mask = self._re.apply(_levels(gray))
            self.threshold = self._re.threshold
            return mask[rows, cols]
        bb = self._qt.bbox
        x0, y0, x1, y1 = region.as_xyxy()
        sel = (bb[:, 2] > x0) & (bb[:, 0] < x1) & (bb[:, 3] > y0) & (bb[:, 1] < y1)
        if not sel.any():
            sel[:] = True
        # the granules selected lie inside their joint bounding box: read only that window
        span = bb[sel]
        win_r = slice(int(span[:, 1].min()), int(span[:, 3].max()))
        win_c = slice(int(span[:, 0].min()), int(span[:, 2].max()))
        lo, hi = (_levels(v) for v in self._qt.minmax(gray, win_r, win_c))
        window = (
            None
            if self.threshold is None
            else (self.threshold - c.search, self.threshold + c.search)
        )
        from granvid.rough.entropy import optimal_threshold

        r = optimal_threshold(
            lo[sel].astype(np.int64),
            hi[sel].astype(np.int64),
            self._qt.size[sel],
            base=c.base,
            window=window,
        )
        win = _levels(gray[rows, cols])
        if not np.any(r.entropy > 0):  # a uniform region: no threshold separates anything
            return np.zeros(win.shape, bool)
        self.threshold = r.threshold
        mask = win > r.threshold
        return mask if self._polarity == "bright" else ~mask

    def _color_model(self, pix: np.ndarray) -> None:
        self._mean = pix.mean(axis=0)
        self._dev = np.abs(pix - self._mean).max(axis=0)

    def init(
        self, frame: Frame | np.ndarray, box: Box | tuple[float, float, float, float]
    ) -> Track:
        """Start tracking the object inside ``box`` (x, y, w, h) of ``frame``."""
        from granvid.granules import Quadtree
        from granvid.types import to_gray

        img = as_image(frame)
        if img.ndim != 3:
            raise ParameterError("RE-SpTmp needs RGB frames (H×W×3); got a gray image")
        b = box if isinstance(box, Box) else Box(*map(float, box))
        H, W = img.shape[:2]
        if b.w <= 0 or b.h <= 0:
            raise ParameterError(f"initial box must have a positive size, got {b}")
        inside = b.clip(W, H)
        if inside.area < 1:
            raise ParameterError(f"initial box {b} lies outside the {W}x{H} frame")
        c = self.config
        g = to_gray(img)
        self._qt = Quadtree()(_levels(g))
        self._re = RESegmenter("quadtree", search=c.search, base=c.base)
        self._re.granulation = self._qt  # global scope reuses the one decomposition
        self._temporal = TPESegmenter(c.tpe_frames, E=c.E, sigma_min=c.sigma_min)
        for _ in range(c.tpe_frames):  # prime the history with the first frame (see above)
            self._temporal.apply(img)
        self._bg: ThreePointModel | None = None
        if c.temporal == "tpe+background":
            self._bg = ThreePointModel(warmup=0)
            self._unseen: np.ndarray | None = self._frozen(inside, W, H)  # not seen there yet
            first = img
            if c.unseen == "inpaint":  # the background hidden by the box, filled from around it
                hidden = self._unseen.astype(np.uint8)
                first = cv2.inpaint(np.ascontiguousarray(img), hidden, 3, cv2.INPAINT_TELEA)
            self._bg.update(self._pixels(first), np.zeros(H * W, bool))
        self._polarity = "bright"
        self.threshold = None
        rs, cs = inside.pixel_slices(W, H)
        spatial = self._spatial(g, self._context(inside, W, H), rs, cs)
        if self.threshold is not None and float(np.median(g[rs, cs])) <= self.threshold:
            self._polarity = "dark"
            self._re.polarity = "dark"
            spatial = ~spatial
        sel = np.zeros((H, W), bool)
        sel[rs, cs] = spatial
        pix = img[sel] if sel.any() else img[rs, cs].reshape(-1, 3)
        self._color_model(pix.astype(np.float32))
        self._box = inside
        self._aspect = inside.w / max(inside.h, 1e-9)
        self._velocity = (0.0, 0.0)
        self._motion = np.zeros(2, np.float32)  # the target's flow, px/frame (step 5)
        self._prev_image = img.copy()
        self._lost = 0
        self._gone = False  # lost: no extrapolation, a widening search (module docstring)
        self._area0 = inside.area
        self._shown: Box | None = None
        return Track(
            self.track_id,
            inside,
            TrackState.MOVING,
            Approximation(sel, sel),
            diagnostics={"threshold": self.threshold},
        )

    @staticmethod
    def _pixels(img: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(img).reshape(-1, img.shape[2])

    def _frozen(self, box: Box, W: int, H: int) -> np.ndarray:
        """The region the background model does not learn: ``box`` grown ``bg_freeze``×."""
        rs, cs = box.grown(self.config.bg_freeze).pixel_slices(W, H)
        out = np.zeros((H, W), bool)
        out[rs, cs] = True
        return out

    def _temporal_mask(self, img: np.ndarray, gray: np.ndarray, search: Box) -> np.ndarray:
        """Step 3 (see the module docstring) inside ``search``, the only place steps 5–7 look
        at: TPE, and with ``"tpe+background"`` also off the long-horizon background where that
        has been seen. Masks of the search box's shape: the temporal segment and the pixels off
        the background (None without the background model)."""
        H, W = gray.shape
        rs, cs = search.pixel_slices(W, H)
        tpe = self._temporal.apply_window(gray, rs, cs)
        if self._bg is None:
            return tpe, None
        assert self._box is not None
        x = self._pixels(img)
        off = self._bg.changed_window(img, rs, cs)
        frozen = self._frozen(self._box, W, H)
        if self._unseen is None:
            out = tpe & off
        else:
            hidden = self._unseen[rs, cs] if self.config.unseen == "tpe" else False
            out = tpe & (off | hidden)
            fresh = self._unseen & ~frozen  # the target has left: its first background view
            if fresh.any():
                self._bg.restart(x, fresh.ravel())
                self._unseen &= frozen
                if not self._unseen.any():
                    self._unseen = None  # the whole background has been seen
        self._bg.update(x, frozen.ravel())
        return out, off

    def _search_box(self, W: int, H: int) -> Box:
        assert self._box is not None
        c = self.config
        dx, dy = self._velocity
        s = max(abs(dx), abs(dy), c.step_min)
        if c.search_from == "trimmed":
            start = self._box
        else:  # the last box given out (with the other side's parts); while coasting, the state
            start = self._reported(self._box) if self._shown is None else self._shown
        if self._gone:  # widen the search around where the target was last seen
            start = start.padded(
                0.5 * min(self._lost, 2 * self.config.max_lost) * max(start.w, start.h)
            )
        x0, y0, x1, y1 = start.as_xyxy()
        if dx > 0:
            x1, x0 = x1 + c.grow_lead * s, x0 - c.grow_trail * s
        else:
            x1, x0 = x1 + c.grow_trail * s, x0 - c.grow_lead * s
        if dy > 0:
            y1, y0 = y1 + c.grow_lead * s, y0 - c.grow_trail * s
        else:
            y1, y0 = y1 + c.grow_trail * s, y0 - c.grow_lead * s
        return Box.from_xyxy(x0, y0, x1, y1).clip(W, H)

    def update(self, frame: Frame | np.ndarray) -> Track:
        """Track the object into ``frame``; returns its :class:`Track`."""
        from granvid.types import to_gray

        if self._box is None:
            raise ParameterError("call init(frame, box) before update(frame)")
        img = as_image(frame)
        if img.ndim != 3:
            raise ParameterError("RE-SpTmp needs RGB frames (H×W×3); got a gray image")
        H, W = img.shape[:2]
        if (H, W) != self._qt.shape:
            raise ParameterError(f"frame size changed from {self._qt.shape} to {(H, W)}")
        g = to_gray(img)  # step 1
        search = self._search_box(W, H)  # step 4 (the region steps 2, 5-7 work in)
        rs, cs = search.pixel_slices(W, H)
        sp = self._spatial(g, self._context(search, W, H), rs, cs)  # step 2
        tp, off = self._temporal_mask(img, g, search)  # step 3
        sub = img[rs, cs].astype(np.float32)
        # **[decision]** no motion test while lost: the target's motion is unknown then (its
        # held box's median flow is the background's), and the flow over the widened search
        # box cost 4× the rest of the frame
        if self._gone:
            agree = None
            np.copyto(self._prev_image, img)  # the next frame's flow starts from this one
        else:
            agree = self._flow_agree(img, search)
        if agree is not None:
            sp, tp = sp & agree, tp & agree
        both = sp & tp
        if both.any():  # step 5
            self._color_model(sub[both])
        within = np.all(np.abs(sub - self._mean) <= self._dev + self.config.dev_margin, axis=2)
        obj = self._keep_near((sp | tp) & within, search)  # step 6 (+ step 7's components)
        low = obj & both
        part = None  # moving parts of the other gray side (the head of a dark-clad walker)
        if self.config.parts == "temporal":
            part = self._keep_near(tp & ~sp, search)
            obj = obj | self._fill_parts(img[rs, cs], part, sp, off)
        mask = np.zeros((H, W), bool)
        mask[rs, cs] = obj
        lower = np.zeros((H, W), bool)
        lower[rs, cs] = low
        prev = self._box
        if self._gone:  # re-acquired only on pixels in both segmentations (module docstring)
            fit = self._fit(low) if low.any() else None
        else:
            fit = self._fit(low if self.config.refit == "lower" and low.any() else obj)
        found = shown = None  # the state's box and the box given out, frame coordinates
        if fit is not None and fit.area >= self.config.collapse * self._area0:
            found = fit.shifted(cs.start, rs.start)
            with_parts = self._fit(low | part) if part is not None and part.any() else None
            shown = found if with_parts is None else with_parts.shifted(cs.start, rs.start)
        if found is None:
            self._lost += 1
            dx, dy = (0.0, 0.0) if self._gone else self._velocity
            moved = prev.shifted(dx, dy)
            left = moved.clip(W, H).area < 0.5 * moved.area
            if left or self._lost > self.config.max_lost:
                self._gone, self._velocity = True, (0.0, 0.0)
                moved = prev if left else moved  # held where it was last seen
            self._box = moved
            state = TrackState.LOST if self._gone else TrackState.OCCLUDED
        else:
            self._lost, self._gone = 0, False
            self._box = found
            (cx0, cy0), (cx1, cy1) = prev.centroid, found.centroid
            self._velocity = (cx1 - cx0, cy1 - cy0)
            state = TrackState.MOVING if np.hypot(*self._velocity) > 0.5 else TrackState.STOPPED
        box = self._reported(shown) if shown is not None else self._box
        inside = box.clip(W, H)
        if inside.w >= 1 and inside.h >= 1:  # boxes given out lie in the frame
            box = inside
        self._shown = box if shown is not None else None
        if self.config.clip_to_box and found is not None:
            # **[decision]** the object's approximations stop at its box: what step 6 keeps
            # outside it is mostly TPE's trail (where the object was), which the refit left out
            inbox = np.zeros((H, W), bool)
            brs, bcs = box.pixel_slices(W, H)
            inbox[brs, bcs] = True
            mask, lower = mask & inbox, lower & inbox
        return Track(
            self.track_id,
            box,
            state,
            Approximation(lower, mask),
            predicted_box=search,
            diagnostics={"threshold": self.threshold, "object_pixels": int(mask.sum())},
        )

    def _flow_agree(self, image: np.ndarray, search: Box) -> np.ndarray | None:
        """Step 5's motion test (``motion="flow"``, see :class:`RESpTmpConfig`): which pixels of
        ``search`` move with the target. Dense optical flow from this frame back to the
        previous one (OpenCV's Farnebäck) over ``search`` plus ``flow_margin`` px, so a
        uniform region moving through the box still sees its edges; the target's own motion is
        the median flow of the pixels in the expected box (the previous box moved by its last
        displacement) within ``flow_tol`` of the previous estimate — two mode-seeking steps,
        so static background (flow ≈ 0) and a passing car cannot pull it far in one frame.
        Pixels whose flow is within ``flow_tol`` px/frame of it agree. None when the test is
        off."""
        c = self.config
        if c.motion == "none":
            return None
        assert self._box is not None
        H, W = image.shape[:2]
        rs, cs = search.padded(c.flow_margin).clip(W, H).pixel_slices(W, H)
        now, before = _gray8(image[rs, cs]), _gray8(self._prev_image[rs, cs])
        np.copyto(self._prev_image, image)  # a copy: the caller may reuse its frame buffer
        # Farnebäck: pyramid 0.5 × 2 levels, 15 px window, 2 iterations, 5-pixel polynomials
        back = cv2.calcOpticalFlowFarneback(now, before, None, 0.5, 2, 15, 2, 5, 1.1, 0)
        srs, scs = search.pixel_slices(W, H)
        y0, x0 = srs.start - rs.start, scs.start - cs.start
        flow = -back[y0 : y0 + srs.stop - srs.start, x0 : x0 + scs.stop - scs.start]
        ers, ecs = self._expected(search).pixel_slices(flow.shape[1], flow.shape[0])
        core = flow[ers, ecs].reshape(-1, 2)
        v = self._motion
        for _ in range(2):
            near = np.hypot(*(core - v).T) <= c.flow_tol
            if near.sum() >= 10:
                v = _median_rows(core[near])
        self._motion = v.astype(np.float32)
        return np.hypot(flow[..., 0] - v[0], flow[..., 1] - v[1]) <= c.flow_tol

    def _fill_parts(
        self, sub: np.ndarray, part: np.ndarray, sp: np.ndarray, off: np.ndarray | None
    ) -> np.ndarray:
        """The other-side parts for the upper approximation (step 7, ``parts="temporal"``):
        TPE sees a uniform part only at its leading and trailing edges, so **[decision]** the
        spatio-color granules (Eq. 3.1, ``Thr = 30``) of the search box that hold a part pixel
        decide as units: a granule whose pixels are off the background with inclusion degree
        ``κ ≥ part_fill`` adds its off-background pixels of the other gray side (a
        variable-precision lower approximation of the background-different set, as in
        :class:`~granvid.segment.granular.GranularSegmenter`). ``part_fill = 1`` keeps only
        granules wholly off the background, ``0`` turns the fill off; without the background
        model the parts stay as they are. The box is fitted to the unfilled parts."""
        if off is None or not part.any() or self.config.part_fill <= 0:
            return part
        from granvid.granules import spatio_color

        g = spatio_color(np.ascontiguousarray(sub), 30.0)
        lab = g.labels.reshape(part.shape).ravel()
        size = np.bincount(lab, minlength=g.n)
        kappa = np.bincount(lab, weights=off.ravel(), minlength=g.n) / np.maximum(size, 1)
        hit = np.bincount(lab, weights=part.ravel(), minlength=g.n) > 0
        chosen = (hit & (kappa >= self.config.part_fill))[lab].reshape(part.shape)
        return part | (chosen & ~sp & off)

    def _reported(self, box: Box) -> Box:
        """The box given out: with ``unbias`` the trimmed box grown about its centre by
        ``1 / (1 − 2·trim)`` — the ``trim``…``1 − trim`` quantiles of an evenly filled extent
        span ``1 − 2·trim`` of it. The tracker itself keeps the trimmed box as its state (step 4
        grows this reported one with ``search_from="reported"``)."""
        t = self.config.trim
        cx, cy = box.centroid
        if self.config.unbias and t > 0:
            box = box.grown(1.0 / (1.0 - 2.0 * t))
        if self.config.keep_aspect:
            area = box.w * box.h
            w = float(np.sqrt(area * self._aspect))
            h = area / max(w, 1e-9)
            box = Box(cx - w / 2, cy - h / 2, w, h)
        return box

    def _fit(self, mask: np.ndarray) -> Box | None:
        """Box of the mask's pixels; with ``trim > 0`` from the ``trim`` and ``1 − trim`` quantiles
        of their coordinates, so a few pixels at the edge — a car passing behind the target — do
        not stretch the box."""
        t = self.config.trim
        if t <= 0:
            return Box.from_mask(mask)
        cols = np.count_nonzero(mask, axis=0)
        if not cols.any():
            return None
        x0, x1 = _count_quantiles(cols, (t, 1 - t))
        y0, y1 = _count_quantiles(np.count_nonzero(mask, axis=1), (t, 1 - t))
        return Box.from_xyxy(np.floor(x0), np.floor(y0), np.floor(x1) + 1, np.floor(y1) + 1)

    def _expected(self, search: Box) -> Box:
        """The previous box moved by the last displacement, in ``search``'s coordinates."""
        assert self._box is not None
        dx, dy = self._velocity
        return self._box.shifted(dx - search.x, dy - search.y)

    def _keep_near(self, obj: np.ndarray, search: Box) -> np.ndarray:
        """Connected components of ``obj`` (search-box coordinates) meeting the previous box
        moved by the last displacement."""
        if not obj.any():
            return obj
        assert self._box is not None
        n, lab = cv2.connectedComponents(obj.astype(np.uint8), connectivity=8)
        if n <= 2:
            return obj
        rs, cs = self._expected(search).pixel_slices(obj.shape[1], obj.shape[0])
        keep = np.unique(lab[rs, cs])
        keep = keep[keep > 0]
        if keep.size == 0:
            return obj
        return np.isin(lab, keep)
