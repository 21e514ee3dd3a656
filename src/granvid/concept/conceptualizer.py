"""Video conceptualization, streaming (book §7.4, Algorithms 5 and 6; SPEC §7).

Per frame: two-layer motion granules (:mod:`granvid.granules.motion`); Algorithm 5 — granules
largest first, a granule nested in or near (``near`` px) an already placed group joins it, so
spatially near granules become one moving object (**[decision]** nested granules are absorbed
into their container rather than discarded, so their pixels still count in its slices); per
object the displacements of its slice centroids (Eq. 7.4), its rough-set memberships (Eq. 7.5),
motion entropy (Eqs. 7.6–7.9) and Algorithm 6's class. Objects keep an id from frame to frame
(greedy IoU matching of their granule boxes), so a sudden change becomes one *event* with a
stable id: ``new`` when an object is first classified ``SuddChng``, ``update`` while it stays
so, ``end`` after ``event_hold`` frames without (or when the object vanishes). With tracked
objects (``objects="tracks"``) every object also has a life-cycle event (``label`` ``"object"``,
``lifecycle``): ``new`` on the first frame its tracker reports it, dated at the frame the tracker
first saw it (its ``first_frame``, before the tracker confirmed it; ``cause`` ``entered`` when
its box there — NRFT's ``first_box`` — or its first reported box is at the frame's border, else
``appeared``), ``end`` when the tracker drops it for good, dated at the last
frame it was seen (``left`` / ``disappeared``; ``stream ended`` at :meth:`Conceptualizer.close`).
The two kinds share one event-id counter. Highlight frames
are those with an object of ``ME > 0.9``; the frames that need no further processing are the
others (book Table 7.4).

Memory is bounded: the granulator holds ``P_max + 1`` frames, the conceptualizer one frame of
objects and the open events.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
from numba import njit

from granvid.concept.entropy import (
    CONT_MOV,
    RND_MOV,
    SUDD_CHNG,
    change_offset,
    continuous_but_one,
    decide,
    membership,
    motion_entropy,
    reversal,
    static_transition,
)
from granvid.concept.tracks import STRIDES, TrackMotion
from granvid.errors import ParameterError, check_choice
from granvid.granules.motion import MotionGranulator, MotionGranules, displacements
from granvid.types import Approximation, Box, Event, Frame, Track, TrackState, iou_matrix

__all__ = ["ConceptConfig", "FrameConcept", "Conceptualizer", "SUDDEN_CHANGE", "OBJECT"]

#: the ``label`` of a sudden-change event (``new`` / ``update`` / ``end``, Algorithm 6)
SUDDEN_CHANGE = "sudden-change"
#: the ``label`` of an object's life-cycle event (``new`` when it appears, ``end`` when gone)
OBJECT = "object"
#: the states of a track the tracker coasts (its box a prediction, not seen)
COASTING = (TrackState.OCCLUDED.value, TrackState.LOST.value)


@dataclass(frozen=True)
class ConceptConfig:
    """Parameters (book §7.5.1 and SPEC §7; ``th``, ``near``, ``min_object``, ``event_hold`` and
    ``match_iou`` are not in the book and are named here).

    ``P_max``, ``th``, ``thr_factor`` (0.3), ``thr_source``, ``pairs``, ``min_size``: the motion
    granules (:class:`~granvid.granules.motion.MotionGranulator`). ``near``: gap in pixels under
    which granules group into one object, and ``near_scale``: **[decision]** also granules aligned
    on one axis (overlapping by half their extent) whose gap on the other is at most
    ``near_scale`` × that extent — frame differencing sees a uniform object's leading and
    trailing edges, not its inside, and Algorithm 5's "spatial nearness" must join them;
    ``min_object``: pixels (all slices) below which a
    group is dropped as sensor noise. ``reference``: the slice reference point of Eq. 7.4 —
    **[decision]** ``"bbox"`` (default) is the centre of the bounding box of the pair's changed
    pixels (``τ_p``) inside the object's tube; ``"centroid"`` the centroid of the motion-granule
    slice (SPEC's literal reading). The first-layer granules of a textured object are fragments
    whose set changes from pair to pair, so their centroid jitters by several pixels; the
    extent of what changed is set by the object's leading and trailing edges and moves with it
    (on the synthetic walker the bbox reading gives the exact 2 px/frame in ~80 % of
    displacements). ``me_mode``, ``rel_tol``, ``sc_deadzone``: Eq. 7.7 (see
    :func:`~granvid.concept.entropy.motion_entropy`); ``reversals``, ``strict``, ``cont_max``
    (0.2), ``sudden_min`` (0.9): Algorithm 6 (see :func:`~granvid.concept.entropy.decide`).
    ``sign_tol``: **[decision]** on an object's minor axis of motion (the axis of smaller mean
    |d|), displacement components of at most this many pixels are rounding noise and set to 0
    before Eqs. 7.5–7.9 — one pixel of vertical jitter on a car driving right must not read as
    a change of direction (0 = literal). ``consistent``: a sudden change by ME needs a
    static↔moving window (**[decision]**: a
    ``"start"`` — at least two agreeing moving shifts after zeros — or a ``"stop"`` of an
    object that was a continuous mover, in ``low(O_t)``, within the last ``P_max`` frames; a
    reversal also needs that history); ``border``: an
    object whose granules come within this many pixels of the frame edge is entering or
    leaving the view — its extent is clipped, which mimics a stop — and is never ``SuddChng``
    (**[decision]**; the book's ``RndMov`` covers "newly appeared"); ``shrink``: likewise a
    "stop" whose changed extent shrank below ``shrink`` × its largest before stopping (going
    behind an occluder) or a "start" whose extent grew (coming out) is no sudden change
    (**[decision]**; the book assumes no occlusion in ch. 7, §7.5.1); ``adaptive_P``: use the
    book's P rule instead of ``P_max`` (see :mod:`granvid.granules.motion` for why it is off).
    ``masks``: attach each object's lower (current pair) / upper (all pairs) pixels to its
    Track (costs a pass per object).
    ``sets``: what the rough sets of Eq. 7.5 are formed over. **[decision]** ``"objects"``
    (default): each moving object's displacements (from ``reference``) place the object in
    ``low(O_t)``, ``upp(O_t)``, ``low(B_t)``, ``upp(B_t)``; ``FrameConcept.sets`` lists object
    ids. ``"granules"`` (SPEC §7.2 read literally: "for each motion granule M"): every motion
    granule is placed by the displacements of its own slice centroids (Eq. 7.4), ``sets`` lists
    granule indices (``0..len(granules)−1``, the frame's :class:`MotionGranules` order), and an
    object — Algorithm 5's group, formed around its largest granule — takes that granule's
    membership in Algorithm 6 (ME stays the object's). The granule centroids of a textured
    object jitter (``reference``), so the literal reading places fewer granules in
    ``low(O_t)``; ``docs/results/ch7.md`` measures both.
    ``reversal_run``: shifts each side of a reversal (:func:`~granvid.concept.entropy.reversal`);
    ``None`` (default): 2 with motion granules, 3 with tracks. ``reversal_axis``: how that
    function picks the axis of motion (``"median"`` |component|, default, or ``"sum"``).
    ``objects``: what the moving objects are. ``"motion"`` (default): Algorithm 5's groups of
    motion granules. ``"tracks"`` (**[decision]**, :meth:`tracks` is the preset): the tracks of
    ``tracker`` (any ``granvid track --method`` that needs no box) with ``tracker_preset``
    (``None``: the method's default, ``granular`` for nrft), their displacements taken
    between the track's boxes, sampled at a spacing at which the track's speed spans ``jitter``
    px, a shift between boxes whose areas differ by more than ``1 / stable`` replaced by the
    window's median (:mod:`granvid.concept.tracks`); ``masks`` is ignored there, and the
    shrink rule is the tracker's own occlusion handling. ``bridge`` (tracks, **[decision]**,
    default on): once a track is seen again, the boxes it coasted on (``occluded`` / ``lost``:
    the tracker's predictions) take a small miss of the prediction spread over them, so the
    correction is not read as one backward shift (:mod:`granvid.concept.tracks`). With tracks,
    a sudden change is raised only from a track seen in that frame. ``speed`` (tracks,
    **[decision]**): the track speed that sets the spacing, each per-frame shift of the centre
    measured by the larger of its two components (``"axis"``, default) or by their sum
    (``"manhattan"``, a sideways wobble counted as speed). ``point`` (tracks,
    **[decision]**): the point whose shifts are read, on each axis the box's sides that the
    frame's edge does not hold (``"free"``, default) or its centre (``"centre"``); ``young``
    (tracks, **[decision]**): a track with fewer boxes than its spacing's window has no class
    yet (``"wait"``, default) or is read at a shorter spacing (``"shorter"``;
    :mod:`granvid.concept.tracks`). ``outlier_boxes``: **[decision,
    beyond Algorithm 6]** ``1``: an object that would be in ``low(O_t)`` but for one of its
    ``P + 1`` positions is ``ContMov`` rather than ``RndMov`` (a tracker's box taking in a
    neighbour for one frame spoils two displacements; :func:`~granvid.concept.entropy.
    continuous_but_one`; never changes a ``SuddChng`` or an event); ``0``: Algorithm 6 alone;
    ``None`` (default): 1 with tracks, 0 with motion granules (a granule tube's extent has no
    such one-frame outliers, and on the highway 1 would class 13 % of the trees ``ContMov``).
    ``class_coasted`` (tracks): **[decision]** ``False`` (default): a track the tracker coasts
    (``occluded`` / ``lost``) is an object of the frame without a class (``motion_class`` and
    ``motion_entropy`` None, ``diagnostics["coasted"]``; what its predicted boxes would have
    given is ``diagnostics["coasted_class"]``): its box is the tracker's prediction, so its
    "motion" is the tracker's motion model — constant velocity, ``ContMov`` by construction,
    also for a prediction that has drifted off its car — not an observation. Its boxes still
    enter its history (``bridge``), and whether it moved continuously before a stop is still
    judged over them. ``True`` classes the predicted boxes (the reading before).
    ``lifecycle``: the objects' ``new`` / ``end`` events (label :data:`OBJECT`); ``None``
    (default): on with tracks, off with motion granules. **[decision]** They need tracks: a
    motion-granule object exists only while its pixels change, so it would "end" whenever its
    object stands still (``True`` with ``objects="motion"`` is refused). A track is *seen* in a
    frame unless its state is ``occluded`` or ``lost`` (the tracker coasting it); its ``end``
    is raised when the tracker stops reporting it, with ``change_frame`` its last seen frame.
    """

    P_max: int = 6
    th: float = 15.0
    thr_factor: float = 0.3
    thr_source: str = "changed"
    pairs: str = "consecutive"
    min_size: int = 15
    near: int = 4
    near_scale: float = 2.0
    min_object: int = 40
    reference: str = "bbox"
    me_mode: str = "magnitude"
    rel_tol: float = 0.5
    sc_deadzone: float = 1.0
    sign_tol: float = 1.0
    reversals: bool = True
    consistent: bool = True
    border: int = 1
    shrink: float = 0.7
    adaptive_P: bool = False
    strict: bool = True
    cont_max: float = 0.2
    sudden_min: float = 0.9
    event_hold: int = 3
    match_iou: float = 0.1
    masks: bool = False
    sets: str = "objects"
    reversal_run: int | None = None
    objects: str = "motion"
    tracker: str = "nrft"
    tracker_preset: str | None = None
    jitter: float = 2.0
    stable: float = 0.75
    lifecycle: bool | None = None
    reversal_axis: str = "median"
    bridge: bool = True
    speed: str = "axis"
    outlier_boxes: int | None = None
    class_coasted: bool = False
    point: str = "free"
    young: str = "wait"

    @classmethod
    def tracks(cls, **overrides: Any) -> ConceptConfig:
        """The objects of a tracker instead of motion granules (``objects="tracks"``,
        :mod:`granvid.concept.tracks`); its reversals need three shifts each way (the default
        ``reversal_run`` there: a track's box jitters more than a granule tube's extent)."""
        return cls(**{"objects": "tracks", **overrides})


@dataclass
class FrameConcept:
    """What the conceptualizer found in one frame."""

    index: int
    timestamp: float
    objects: list[Track] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    P: int = 0
    P_rule: int = 0
    thr_t: float = float("nan")
    sets: dict[str, list[int]] = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def highlight(self) -> bool:
        """A frame with an object of ME above the sudden-change level (book: ME > 0.9) or
        classed ``SuddChng`` (a reversal, whose ME stays lower)."""
        return any(
            o.diagnostics.get("highlight", False) or o.motion_class == SUDD_CHNG
            for o in self.objects
        )

    @property
    def max_me(self) -> float:
        return max((o.motion_entropy or 0.0 for o in self.objects), default=0.0)

    def counts(self) -> dict[str, int]:
        out = {CONT_MOV: 0, RND_MOV: 0, SUDD_CHNG: 0}
        for o in self.objects:
            if o.motion_class is not None:  # a coasted track has none
                out[o.motion_class] += 1
        return out


class Conceptualizer:
    """``concept.update(frame) -> FrameConcept``; see the module docstring."""

    def __init__(
        self, config: ConceptConfig | None = None, *, tracks_from: Any = None, **overrides: Any
    ) -> None:
        c = config or ConceptConfig()
        if overrides:
            c = ConceptConfig(**{**asdict(c), **overrides})
        if c.near < 0 or c.min_object < 1 or c.event_hold < 0:
            raise ParameterError("near and event_hold must be >= 0, min_object >= 1")
        if c.reference not in ("bbox", "centroid"):
            raise ParameterError(f"reference must be 'bbox' or 'centroid', got {c.reference!r}")
        if not 0 <= c.cont_max < c.sudden_min <= 1:
            raise ParameterError("need 0 <= cont_max < sudden_min <= 1")
        if c.sets not in ("objects", "granules"):
            raise ParameterError(f"sets must be 'objects' or 'granules', got {c.sets!r}")
        if c.objects not in ("motion", "tracks"):
            raise ParameterError(f"objects must be 'motion' or 'tracks', got {c.objects!r}")
        if c.reversal_run is None:
            c = replace(c, reversal_run=3 if c.objects == "tracks" else 2)
        if c.outlier_boxes is None:
            c = replace(c, outlier_boxes=int(c.objects == "tracks"))
        check_choice("outlier_boxes", c.outlier_boxes, (0, 1))
        if c.lifecycle is None:
            c = replace(c, lifecycle=c.objects == "tracks")
        elif c.lifecycle and c.objects != "tracks":
            raise ParameterError(
                "object new/end events (lifecycle) need objects='tracks': a motion-granule "
                "object vanishes whenever it stands still"
            )
        check_choice("reversal_axis", c.reversal_axis, ("median", "sum"))
        check_choice("speed", c.speed, ("axis", "manhattan"))
        check_choice("point", c.point, ("centre", "free"))
        check_choice("young", c.young, ("wait", "shorter"))
        if c.reversal_run < 1 or c.jitter <= 0 or not 0 <= c.stable < 1:
            raise ParameterError("need reversal_run >= 1, jitter > 0 and 0 <= stable < 1")
        self._tracker = self._motion = None
        self._own_tracker = False
        if tracks_from is not None and c.objects != "tracks":
            raise ParameterError("tracks_from is given but objects is not 'tracks'")
        if c.objects == "tracks":
            from granvid.track.registry import FROM_BOX, make_tracker

            if tracks_from is None and c.tracker in FROM_BOX:
                raise ParameterError(f"tracker {c.tracker!r} needs a first box; pick one of "
                                     "the unsupervised trackers")  # fmt: skip
            # the main job's tracker (its tracks come to update()), or one of our own
            self._tracker = (tracks_from if tracks_from is not None
                             else make_tracker(c.tracker, c.tracker_preset))  # fmt: skip
            self._own_tracker = tracks_from is None
            self._motion = TrackMotion(
                c.P_max, c.jitter, c.stable, c.bridge, c.speed, c.point, c.young
            )
        self.config = c
        # the motion granules (objects="tracks" has none)
        self.granulator = (
            None
            if self._tracker is not None
            else MotionGranulator(
                P_max=c.P_max,
                th=c.th,
                thr_factor=c.thr_factor,
                thr_source=c.thr_source,
                pairs=c.pairs,
                min_size=c.min_size,
                adaptive_P=c.adaptive_P,
            )
        )
        self._prev: dict[int, np.ndarray] = {}  # id -> xyxy granule box of the last frame
        self._next_id = 1
        self._next_event = 1
        self._open: dict[int, dict[str, Any]] = {}  # object id -> open event
        self._life: dict[int, dict[str, Any]] = {}  # track id -> its open life-cycle event
        self._continuous: dict[int, int] = {}  # object id -> last frame it was in low(O_t)
        self._index = -1

    # -- Algorithm 5 -----------------------------------------------------------------------------
    def _groups(self, g: MotionGranules, axes: np.ndarray) -> list[np.ndarray]:
        """Algorithm 5: granules, largest first, join every group they are near (nested
        granules are near by definition) until no two groups are near — the transitive closure
        of :func:`_near` over the growing group boxes (compiled, :func:`_group_boxes`). A
        group's axis of motion is its largest granule's."""
        if len(g) == 0:
            return []
        order = np.argsort(-g.size, kind="stable")
        label = _group_boxes(
            g.extents[order].astype(np.float64), axes[order].astype(np.int64),
            float(self.config.near), float(self.config.near_scale),
        )  # fmt: skip
        return [order[label == k] for k in range(int(label.max()) + 1)]

    def _join_by_history(
        self, g: MotionGranules, groups: list[np.ndarray], axis: np.ndarray
    ) -> list[np.ndarray]:
        """Groups lying mostly (≥ half their box) inside the same previous object's tube, moving
        along the same axis and aligned across it (overlapping by half the smaller extent) are
        one object: when a uniform object slows down its interior stops changing and only its
        leading and trailing edges remain, farther apart than ``near``."""
        if len(groups) < 2 or not self._prev:
            return groups
        prev = np.array(list(self._prev.values()), float)  # xyxy
        owner = []
        for gr in groups:
            bb = g.extents[gr]
            b = np.r_[bb[:, :2].min(0), bb[:, 2:].max(0)].astype(float)
            iw = np.clip(np.minimum(b[2], prev[:, 2]) - np.maximum(b[0], prev[:, 0]), 0, None)
            ih = np.clip(np.minimum(b[3], prev[:, 3]) - np.maximum(b[1], prev[:, 1]), 0, None)
            share = iw * ih / max((b[2] - b[0]) * (b[3] - b[1]), 1.0)
            k = int(np.argmax(share))
            owner.append(k if share[k] >= 0.5 else -1 - len(owner))
        merged: dict[int, list[tuple[list[np.ndarray], np.ndarray, int]]] = {}
        for k, gr in zip(owner, groups):
            bb = g.extents[gr]
            b = np.r_[bb[:, :2].min(0), bb[:, 2:].max(0)]
            ax = int(axis[gr[np.argmax(g.size[gr])]])
            for members in merged.setdefault(k, []):
                if _near(members[1], b, 0, np.inf, _common_axis(members[2], ax)):
                    members[0].append(gr)
                    members[1][:] = np.r_[
                        np.minimum(members[1][:2], b[:2]), np.maximum(members[1][2:], b[2:])
                    ]
                    break
            else:
                merged[k].append(([gr], b.copy(), ax))
        return [np.concatenate(m[0]) for v in merged.values() for m in v]

    def _match(self, boxes: list[np.ndarray]) -> list[int]:
        ids = [-1] * len(boxes)
        if boxes and self._prev:
            pid = list(self._prev)
            a = np.array([[b[0], b[1], b[2] - b[0], b[3] - b[1]] for b in boxes], float)
            pb = np.array([self._prev[i] for i in pid], float)
            p = np.c_[pb[:, :2], pb[:, 2:] - pb[:, :2]]
            iou = iou_matrix(a, p)
            for flat in np.argsort(-iou, axis=None):
                r, c = divmod(int(flat), len(pid))
                if iou[r, c] < self.config.match_iou:
                    break
                if ids[r] < 0 and pid[c] not in ids:
                    ids[r] = pid[c]
        for k in range(len(ids)):
            if ids[k] < 0:
                ids[k] = self._next_id
                self._next_id += 1
        return ids

    # -- per frame -------------------------------------------------------------------------------
    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """With tracks from its own tracker, that tracker's background starts from ``images``
        (the first frames of a file; :func:`granvid.run.prime`); the motion granules and a
        tracker given (``tracks_from``, primed by its owner) have nothing to prime here."""
        if self._tracker is None or not self._own_tracker:
            return False
        from granvid.run import prime

        return prime(self._tracker, images)

    def update(self, frame: Frame | np.ndarray, tracks: list[Track] | None = None) -> FrameConcept:
        """Conceptualize the next frame (RGB or gray, or a :class:`Frame`). ``tracks``
        (``objects="tracks"``): the frame's tracks, already computed by the tracker given
        to the constructor as ``tracks_from`` (the main job's); without them the
        conceptualizer runs its tracker itself."""
        t0 = time.perf_counter()
        if isinstance(frame, Frame):
            index, ts, image = frame.index, frame.timestamp, frame.image
        else:
            index, ts, image = self._index + 1, float("nan"), frame
        self._index = index
        c = self.config
        if self._tracker is not None:
            return self._update_tracks(frame, index, ts, image, t0, tracks)
        if tracks is not None:
            raise ParameterError("tracks are given but the objects are motion granules")
        g = self.granulator.update(image)
        fc = FrameConcept(index, ts)
        if g is None:
            fc.seconds = time.perf_counter() - t0
            return fc
        fc.P, fc.thr_t, fc.P_rule = g.P, g.thr_t, g.P_rule
        axes = _motion_axes(g)
        groups = self._join_by_history(g, self._groups(g, axes), axes)
        groups = [gr for gr in groups if g.size[gr].sum() >= c.min_object]
        all_boxes, now_boxes, parts = [], [], []
        for gr in groups:
            cnt = g.count[gr]  # members × P
            bb = g.extents[gr]
            all_boxes.append(np.r_[bb[:, :2].min(0), bb[:, 2:].max(0)])
            ext = np.full((g.P, 2), np.nan)
            cen = None
            if g.tau is not None:
                cen, ext = _extent_centres(g.tau, all_boxes[-1], c.near)
            if c.reference == "centroid" or cen is None:
                tot = cnt.sum(axis=0)
                with np.errstate(invalid="ignore", divide="ignore"):
                    cen = (np.nan_to_num(g.centroid[gr]) * cnt[..., None]).sum(0) / tot[:, None]
                cen[tot == 0] = np.nan
            cur = g.slice_extents[gr][cnt[:, 0] > 0, 0]
            now_boxes.append(
                np.r_[cur[:, :2].min(0), cur[:, 2:].max(0)] if cur.size else all_boxes[-1]
            )
            parts.append((cen, ext))
        ids = self._match(all_boxes)
        sets: dict[str, list[int]] = {
            k: [] for k in ("lower_object", "upper_object", "lower_background", "upper_background")
        }
        granule_mem = None
        if c.sets == "granules":  # Eq. 7.5 per motion granule, from its own slice centroids
            granule_mem = [
                membership(_minor_axis_quiet(displacements(g.centroid[j]), c.sign_tol))
                for j in range(len(g))
            ]
            for j, m in enumerate(granule_mem):
                for k in sets:
                    if getattr(m, k):
                        sets[k].append(j)
        H, W = g.labels.shape[1:]
        for gr, i, ab, nb, (cen, ext) in zip(groups, ids, all_boxes, now_boxes, parts):
            d = _minor_axis_quiet(displacements(cen), c.sign_tol)
            mem = None  # the group's largest granule's (Algorithm 5 places it first)
            if granule_mem is not None:
                mem = granule_mem[int(gr[np.argmax(g.size[gr])])]
            cls, me, mem, info = self._classify(i, d, index, ab, (H, W), ext=ext, mem=mem)
            for k in sets if granule_mem is None else ():
                if getattr(mem, k):
                    sets[k].append(i)
            box = Box(float(nb[0]), float(nb[1]), float(nb[2] - nb[0]), float(nb[3] - nb[1]))
            approx = None
            if c.masks:
                approx = Approximation(g.mask(gr, 0), g.mask(gr))
            moving = bool(np.abs(d[0]).sum() > 0) if d.shape[0] else False
            fc.objects.append(
                Track(
                    i,
                    box,
                    TrackState.MOVING if moving else TrackState.STOPPED,
                    approx,
                    motion_class=cls,
                    motion_entropy=me,
                    diagnostics={
                        **info,
                        "displacements": d.tolist(),
                        "highlight": me > c.sudden_min,
                        "granules": int(gr.size),
                        "pixels": int(g.size[gr].sum()),
                        "trail": [float(v) for v in ab],
                    },
                )
            )
        fc.sets = sets
        self._prev = {o.id: np.asarray(o.diagnostics["trail"]) for o in fc.objects}
        self._continuous = {
            k: v for k, v in self._continuous.items() if index - v <= c.P_max
        }  # bounded memory
        fc.events = self._events(fc)
        fc.seconds = time.perf_counter() - t0
        return fc

    def _update_tracks(self, frame, index, ts, image, t0, tracks) -> FrameConcept:  # noqa: ANN001
        """``objects="tracks"``: the tracker's tracks classed from their boxes' motion."""
        c = self.config
        fc = FrameConcept(index, ts, P=c.P_max, P_rule=c.P_max)
        if tracks is None:
            f = frame if isinstance(frame, Frame) else Frame(index, ts, image)
            tracks = self._tracker.update(f)
        H, W = np.asarray(image).shape[:2]
        self._motion.add(index, tracks, (W, H))
        sets: dict[str, list[int]] = {
            k: [] for k in ("lower_object", "upper_object", "lower_background", "upper_background")
        }
        for t in tracks:
            d, spacing = self._motion.shifts(t.id)
            if d is None:  # too young to have P displacements
                continue
            d = _minor_axis_quiet(np.round(d), c.sign_tol)
            b = t.box
            xyxy = (b.x, b.y, b.x + b.w, b.y + b.h)
            cls, me, mem, info = self._classify(t.id, d, index, xyxy, (H, W), spacing=spacing)
            diag = {**info, "displacements": d.tolist(), "spacing": spacing,
                    "highlight": me > c.sudden_min, "track_state": t.state.value}  # fmt: skip
            if t.state.value in COASTING and not c.class_coasted:
                # its box is the tracker's prediction: its history goes on (the window above
                # keeps the object's continuity for a later stop), but it has no class
                diag.update(coasted=True, highlight=False, coasted_class=cls)
                cls, me = None, None
            else:
                for k in sets:
                    if getattr(mem, k):
                        sets[k].append(t.id)
            fc.objects.append(Track(t.id, b, t.state, t.approx, motion_class=cls,
                                    motion_entropy=me, diagnostics=diag))  # fmt: skip
        fc.sets = sets
        keep = c.P_max * max(STRIDES)
        self._continuous = {k: v for k, v in self._continuous.items() if index - v <= keep}
        fc.events = self._events(fc)
        if c.lifecycle:
            new, end = self._lifecycle(fc, tracks, (H, W))
            fc.events = new + fc.events + end
        fc.seconds = time.perf_counter() - t0
        return fc

    def _lifecycle(self, fc: FrameConcept, tracks: list[Track], size: tuple[int, int]):  # noqa: ANN202
        """The tracks' ``new`` (first reported) and ``end`` (no longer reported) events."""
        new, end = [], []
        for t in tracks:
            seen = t.state in (TrackState.MOVING, TrackState.STOPPED)
            life = self._life.get(t.id)
            if life is None and seen:
                born = min(int(t.diagnostics.get("first_frame", fc.index)), fc.index)
                life = self._life[t.id] = {
                    "event_id": self._next_event, "label": OBJECT, "start": fc.index,
                    "change_frame": born, "last": fc.index, "box": t.box, "me": None,
                }  # fmt: skip
                self._next_event += 1
                # where the tracker first saw it (NRFT's first_box: before it was confirmed,
                # a walker coming in is at the edge), else where it is reported first
                first = t.diagnostics.get("first_box")
                at = self._at_border(t.box, size) or (
                    isinstance(first, Box) and self._at_border(first, size)
                )
                life["cause"] = "entered" if at else "appeared"
                new.append(self._event(fc, t.id, life, "new", None))
            elif life is not None and seen:
                life["last"], life["box"] = fc.index, t.box
        live = {t.id for t in tracks}
        for tid in [k for k in self._life if k not in live]:
            life = self._life.pop(tid)
            life["change_frame"] = life["last"]
            life["cause"] = "left" if self._at_border(life["box"], size) else "disappeared"
            end.append(self._event(fc, tid, life, "end", None))
        return new, end

    def _at_border(self, box: Box, size: tuple[int, int]) -> bool:
        """For an object's ``cause``: the box comes within ``border`` pixels, or 5 % of the
        frame's larger side, of the frame's edge (a tracker reports an entering object once
        part of it is in view)."""
        m = max(self.config.border, 0.05 * max(size))
        return _near_edge(box.as_xyxy(), size, m)

    def _classify(self, i, d, index, box, size, *, ext=None, mem=None, spacing=1):  # noqa: ANN001
        """Eqs. 7.5-7.9 and Algorithm 6 for object ``i`` with displacements ``d`` (sampled
        every ``spacing`` frames) at frame ``index``: its class, ME, memberships and
        diagnostics. ``box`` (``x0, y0, x1, y1``) in a frame of ``size`` (H, W) decides the
        border rule; ``ext``, the changed extents per pair, the shrink rule (none for
        tracks); ``mem``, memberships given from elsewhere (``sets="granules"``)."""
        c = self.config
        me, info = motion_entropy(d, mode=c.me_mode, rel_tol=c.rel_tol, sc_deadzone=c.sc_deadzone)
        if mem is None:
            mem = membership(d)
        if mem.lower_object:
            self._continuous[i] = index
        was_continuous = index - self._continuous.get(i, -(10**9)) <= c.P_max * spacing
        kind = static_transition(d)
        if kind is not None and ext is not None and _hidden_or_emerging(kind, ext, d, c.shrink):
            kind = None
        turned = (
            c.reversals and was_continuous and reversal(d, run=c.reversal_run, axis=c.reversal_axis)
        )
        consistent = kind == "start" or (kind == "stop" and was_continuous)
        cls = decide(
            mem, me, cont_max=c.cont_max, sudden_min=c.sudden_min, strict=c.strict,
            consistent=consistent or not c.consistent, turned=turned,
            steady=c.outlier_boxes == 1 and not mem.lower_object and continuous_but_one(d),
        )  # fmt: skip
        at_border = _near_edge(box, size, c.border)
        if at_border and cls == SUDD_CHNG:
            cls = RND_MOV  # entering or leaving the view: "newly appeared" (Algorithm 6)
        info["at_border"] = bool(at_border)
        info["reversal"] = turned
        info["change_frame"] = index - change_offset(d) * spacing + 1
        return cls, me, mem, info

    def _events(self, fc: FrameConcept) -> list[Event]:
        """Open, update and end events. An object that turns ``SuddChng`` next to an event
        opened in the last ``event_hold`` frames (aligned and within ``near_scale`` × its
        extent, :func:`_near`) joins it: a uniform object that starts moving shows its two
        edges as two objects first."""
        c = self.config
        out: list[Event] = []
        updated: set[int] = set()
        for o in fc.objects:
            if o.motion_class != SUDD_CHNG:
                continue
            ev = self._open.get(o.id)
            if ev is None:
                b = np.asarray(o.box.as_xyxy())
                for other in self._open.values():
                    ob = np.asarray(other["box"].as_xyxy())
                    if fc.index - other["start"] <= c.event_hold and (
                        _near(b, ob, c.near, c.near_scale, 0)
                        or _near(b, ob, c.near, c.near_scale, 1)
                    ):
                        ev = self._open[o.id] = other
                        break
            if ev is None and o.diagnostics.get("track_state") in COASTING:
                continue  # a sudden change is raised from seen boxes, not from predicted ones
            phase = "update" if ev is not None else "new"
            if ev is None:
                ev = self._open[o.id] = {
                    "event_id": self._next_event,
                    "label": SUDDEN_CHANGE,
                    "start": fc.index,
                    "change_frame": o.diagnostics["change_frame"],
                }
                self._next_event += 1
            ev["last"] = fc.index
            ev["box"], ev["me"] = o.box, o.motion_entropy
            if ev["event_id"] in updated:
                continue  # one message per event and frame
            updated.add(ev["event_id"])
            out.append(self._event(fc, o.id, ev, phase, o.motion_class))
        ended: set[int] = set()
        for oid in list(self._open):
            ev = self._open[oid]
            if fc.index - ev["last"] > c.event_hold:
                if ev["event_id"] not in ended:
                    ended.add(ev["event_id"])
                    out.append(self._event(fc, oid, ev, "end", None))
                del self._open[oid]
        return out

    @staticmethod
    def _event(
        fc: FrameConcept, oid: int, ev: dict[str, Any], phase: str, cls: str | None
    ) -> Event:
        return Event(
            fc.index,
            phase,
            oid,
            fc.timestamp,
            ev["box"],
            ev["me"],
            {"event_id": ev["event_id"], "label": ev["label"], "start_frame": ev["start"],
             "change_frame": ev["change_frame"], "class": cls, "cause": ev.get("cause")},
        )  # fmt: skip

    def close(self, index: int | None = None, timestamp: float = float("nan")) -> list[Event]:
        """End every open event (end of stream): the sudden changes', then the objects' (their
        ``cause`` ``stream ended``, dated at their last seen frame); returns the ``end``
        events."""
        fc = FrameConcept(self._index if index is None else index, timestamp)
        out, seen = [], set()
        for oid, ev in self._open.items():
            if ev["event_id"] not in seen:
                seen.add(ev["event_id"])
                out.append(self._event(fc, oid, ev, "end", None))
        for tid, life in self._life.items():
            life["change_frame"], life["cause"] = life["last"], "stream ended"
            out.append(self._event(fc, tid, life, "end", None))
        self._open.clear()
        self._life.clear()
        return out


def _near_edge(box, size: tuple[int, int], margin: float) -> bool:  # noqa: ANN001
    """The box (``x0, y0, x1, y1``) comes within ``margin`` pixels of the edge of a frame of
    ``size`` (H, W)."""
    H, W = size
    return bool(
        box[0] <= margin or box[1] <= margin or box[2] >= W - margin or box[3] >= H - margin
    )


def _hidden_or_emerging(kind: str, ext: np.ndarray, d: np.ndarray, shrink: float) -> bool:
    """A "stop" whose changed extent (along the axis of motion) shrank before it stopped, or a
    "start" whose extent grew after it started, is an object going behind / coming out from
    an occluder, not a static↔moving change: the youngest (stop) or oldest (start) non-empty
    pair is under ``shrink`` × the largest one."""
    if shrink <= 0 or d.shape[0] == 0:
        return False
    axis = int(np.argmax(np.abs(d).mean(axis=0)))
    e = ext[:, axis]
    e = e[np.isfinite(e)]
    if e.size < 2 or e.max() <= 0:
        return False
    edge = e[0] if kind == "stop" else e[-1]
    return bool(edge < shrink * e.max())


def _extent_centres(tau: np.ndarray, box: np.ndarray, margin: int) -> tuple[np.ndarray, np.ndarray]:
    """Per pair, the centre ``(y, x)`` and the size ``(h, w)`` of the bounding box of ``τ_p``
    inside ``box`` (``x0, y0, x1, y1``) grown by ``margin`` (thin changes at the leading edge
    may fall in granules too small to keep); NaN for a pair with no change there."""
    H, W = tau.shape[1:]
    x0, y0 = max(int(box[0]) - margin, 0), max(int(box[1]) - margin, 0)
    x1, y1 = min(int(box[2]) + margin, W), min(int(box[3]) + margin, H)
    sub = tau[:, y0:y1, x0:x1]
    rows, cols = sub.any(axis=2), sub.any(axis=1)
    h, w = rows.shape[1], cols.shape[1]
    has = rows.any(axis=1)
    ymin, ymax = rows.argmax(1), h - 1 - rows[:, ::-1].argmax(1)
    xmin, xmax = cols.argmax(1), w - 1 - cols[:, ::-1].argmax(1)
    out = np.stack([(ymin + ymax) / 2.0 + y0, (xmin + xmax) / 2.0 + x0], axis=1)
    size = np.stack([ymax - ymin + 1.0, xmax - xmin + 1.0], axis=1)
    out[~has] = np.nan
    size[~has] = np.nan
    return out, size


def _minor_axis_quiet(d: np.ndarray, tol: float) -> np.ndarray:
    """Zero the components of at most ``tol`` pixels on the axis of smaller mean |d|."""
    if tol <= 0 or d.shape[0] == 0:
        return d
    minor = int(np.argmin(np.abs(d).mean(axis=0)))
    d = d.copy()
    d[np.abs(d[:, minor]) <= tol, minor] = 0
    return d


@njit(cache=True)
def _near(a, b, near, scale, axis):  # pragma: no cover - compiled
    """Boxes (``x0, y0, x1, y1``) within ``near`` px of each other; or, for two groups moving
    along the same ``axis`` (1 = x, 0 = y; −1 = none shared), aligned across it — overlapping
    by at least half the smaller extent — with a gap along it of at most ``scale`` × that
    extent (the leading and trailing edges of one uniform object)."""
    gx = max(a[0], b[0]) - min(a[2], b[2])  # gap in x (negative: overlap)
    gy = max(a[1], b[1]) - min(a[3], b[3])
    if gx <= near and gy <= near:
        return True
    if axis == 1:
        hy = min(a[3] - a[1], b[3] - b[1])
        return gy <= -0.5 * hy and gx <= scale * hy
    if axis == 0:
        wx = min(a[2] - a[0], b[2] - b[0])
        return gx <= -0.5 * wx and gy <= scale * wx
    return False


def _motion_axes(g: MotionGranules) -> np.ndarray:
    """Per motion granule, its axis of motion (1 = x, 0 = y; −1 when it barely moves) from its
    slice centroids."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # granules with one non-empty slice
        mean_d = np.nan_to_num(np.nanmean(g.centroid[:, :-1] - g.centroid[:, 1:], axis=1))
    axis = np.where(np.abs(mean_d[:, 1]) >= np.abs(mean_d[:, 0]), 1, 0)
    axis[np.abs(mean_d).max(axis=1) < 0.5] = -1  # (nearly) static: no axis of its own
    return axis


@njit(cache=True)
def _common_axis(a, b):  # pragma: no cover - compiled
    """The axis two groups share (−1: none); a group without an axis takes the other's."""
    if a == -1:
        return b
    return a if b == a or b == -1 else -1


@njit(cache=True)
def _group_boxes(boxes, axes, near, scale):  # pragma: no cover - compiled
    """Group labels (0..k−1, in order of first member) of ``n × 4`` boxes given largest
    first: each box joins every group it is near (:func:`_near` on the group's box and axis),
    then groups are merged while any two are near."""
    n = boxes.shape[0]
    gb = np.empty((n, 4))
    gax = np.empty(n, np.int64)
    owner = np.empty(n, np.int64)  # group of each box
    alive = np.zeros(n, np.bool_)
    k = 0
    for i in range(n):
        b = boxes[i]
        hit = -1
        for j in range(k):
            if not alive[j]:
                continue
            if _near(gb[j], b, near, scale, _common_axis(gax[j], axes[i])):
                if hit == -1:
                    hit = j
                    gb[j, 0] = min(gb[j, 0], b[0])
                    gb[j, 1] = min(gb[j, 1], b[1])
                    gb[j, 2] = max(gb[j, 2], b[2])
                    gb[j, 3] = max(gb[j, 3], b[3])
                else:  # merge group j into the first group hit
                    alive[j] = False
                    for q in range(4):
                        gb[hit, q] = (
                            min(gb[hit, q], gb[j, q]) if q < 2 else max(gb[hit, q], gb[j, q])
                        )
                    for r in range(i):
                        if owner[r] == j:
                            owner[r] = hit
        if hit == -1:
            gb[k] = b
            gax[k] = axes[i]
            alive[k] = True
            hit = k
            k += 1
        owner[i] = hit
    changed = True
    while changed:
        changed = False
        for i in range(k):
            if not alive[i]:
                continue
            for j in range(i + 1, k):
                if not alive[j]:
                    continue
                if _near(gb[i], gb[j], near, scale, _common_axis(gax[i], gax[j])):  # fmt: skip
                    alive[j] = False
                    for q in range(4):
                        gb[i, q] = min(gb[i, q], gb[j, q]) if q < 2 else max(gb[i, q], gb[j, q])
                    for r in range(n):
                        if owner[r] == j:
                            owner[r] = i
                    changed = True
    relabel = np.full(k, -1, np.int64)
    m = 0
    out = np.empty(n, np.int64)
    for i in range(n):
        o = owner[i]
        if relabel[o] == -1:
            relabel[o] = m
            m += 1
        out[i] = relabel[o]
    return out
