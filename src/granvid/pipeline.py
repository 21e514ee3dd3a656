"""The main job in one pass: unsupervised tracking (NRFT, ch. 4), conceptualization (ch. 7) and
the ground-truth-free trust indices (ch. 5) on every frame.

>>> import tempfile
>>> from granvid.synth import make_scene
>>> scene = make_scene("single", frames=30, seed=0).write(tempfile.mkdtemp())  # one walker
>>> results = list(analyze(scene, height=240))          # a video file, folder, camera, URL
>>> len(results), sorted({t.id for r in results for t in r.tracks})
(30, [1])

Each :class:`~granvid.types.FrameResult` holds the tracks — each with the motion class and
motion entropy of the conceptualized object it overlaps most (IoU ≥ ``class_iou``) and its
trust indices ``k``, ``f``, ``b`` in ``diagnostics`` from the second frame it is seen —, the
frame's events and per-stage timings (``track``, ``concept``, ``trust``, seconds). By default
the conceptualizer classes the tracker's own tracks (``ConceptConfig.tracks()``, their
``new`` / ``end`` events too); give ``conceptualizer=Conceptualizer()`` for the book's motion
granules.
:class:`Analyzer` keeps the three stages' states; ``analyze()`` iterates a source through it.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granvid.concept import ConceptConfig, Conceptualizer, FrameConcept
from granvid.metrics.trust import TrustScorer
from granvid.run import prime
from granvid.types import Frame, FrameResult, Track, iou_matrix

__all__ = ["Analyzer", "AnalysisFrame", "Scoring", "Tracking", "analyze"]


@dataclass
class AnalysisFrame(FrameResult):
    """A :class:`FrameResult` plus what the stages found: the conceptualized objects and the
    trust rows (``id``, ``k``, ``f``, ``b``, ``flagged``)."""

    concept: FrameConcept | None = None
    trust: list[dict[str, Any]] = field(default_factory=list)
    frame_values: dict[str, float] = field(default_factory=dict)  # a frame's own indices (ℵI)


class Tracking:
    """A tracker as a stage of :func:`granvid.run.run`: ``tracking(frame)`` gives an
    :class:`AnalysisFrame` with the tracks (their ``track`` seconds in ``timings``) and, with
    ``trust`` (a :class:`TrustScorer`), the trust rows of the visible tracks."""

    def __init__(self, tracker: Any, trust: TrustScorer | None = None) -> None:
        self.tracker, self.trust = tracker, trust

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """The tracker's background, and the trust scorer's support segmenter's when it has
        one, start from ``images`` (:func:`granvid.run.prime`)."""
        return prime(self.tracker, images, self.trust)

    def __call__(self, frame: Frame) -> AnalysisFrame:
        t0 = time.perf_counter()
        tracks: list[Track] = self.tracker.update(frame)
        timings = {"track": time.perf_counter() - t0}
        rows: list[dict[str, Any]] = []
        if self.trust is not None:
            visible = {t.id: t.box for t in tracks if t.state.value != "occluded"}
            rows = self.trust.update(frame.image, visible)
            timings["trust"] = time.perf_counter() - t0 - timings["track"]
        return AnalysisFrame(frame.index, frame.timestamp, tracks, [], timings, trust=rows)


class Scoring:
    """A stage of :func:`granvid.run.run` that scores given tracks (``granvid trust``): each
    frame's boxes from ``tracks`` (a :class:`~granvid.io.groundtruth.MOTTable`, 0-based, at the
    processing size) scored by ``scorer``; with ``depth`` (a depth convention, ``"kinect"`` or
    ``"ir"``; frames carry depth maps) every row also gets ED (Eq. 5.7–5.8, its box as the
    segment) and the frame ℵI (Eq. 5.9–5.11, the union of its boxes over the last three depth
    maps), NaN where a segment is degenerate. The result carries ``trust`` (the rows) and
    ``frame_values`` (``aleph_i``)."""

    def __init__(self, tracks: Any, scorer: TrustScorer, *, depth: str | None = None) -> None:
        self.tracks, self.scorer, self.depth = tracks, scorer, depth
        self.depths: list[np.ndarray] = []

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """The scorer's support segmenter starts from ``images`` (:meth:`TrustScorer.prime`)."""
        return prime(self.scorer, images)

    def __call__(self, frame: Frame) -> AnalysisFrame:
        from granvid.types import Box

        ids, boxes = self.tracks.at(frame.index + 1)
        bx = {int(i): Box(*b) for i, b in zip(ids, boxes)}
        rows = self.scorer.update(frame.image, bx)
        out = AnalysisFrame(frame.index, frame.timestamp, trust=rows)
        if self.depth is not None:  # every frame's depth map is kept, scored or not
            aleph = self._depth_indices(frame, bx, rows)
            out.frame_values = {"aleph_i": aleph} if rows else {}
        return out

    def _depth_indices(self, f: Frame, boxes: dict, rows: list[dict]) -> float:
        from granvid.errors import ParameterError
        from granvid.metrics.trust import aleph_i_index, ed_index

        d = np.asarray(f.depth, np.float64)
        self.depths.append(d)
        del self.depths[:-3]
        union = np.zeros(d.shape, bool)
        for r in rows:
            seg = np.zeros(d.shape, bool)
            rs, cs = boxes[r["id"]].pixel_slices(d.shape[1], d.shape[0])
            seg[rs, cs] = True
            union |= seg
            try:
                r["ed"] = ed_index(d, seg, convention=self.depth)
            except ParameterError:
                r["ed"] = float("nan")
        if len(self.depths) < 2 or not rows:
            return float("nan")
        try:
            return float(aleph_i_index(self.depths, union))
        except ParameterError:
            return float("nan")


class Analyzer:
    """NRFT + Conceptualizer + TrustScorer on the same frames (see the module docstring); the
    tracker is NRFT with its default preset (``make_tracker("nrft")``: ``granular``) unless
    one is given."""

    def __init__(
        self,
        *,
        tracker: Any = None,
        conceptualizer: Conceptualizer | None = None,
        trust: TrustScorer | None = None,
        class_iou: float = 0.1,
    ) -> None:
        from granvid.track.registry import make_tracker

        self.tracker = tracker if tracker is not None else make_tracker("nrft")
        if conceptualizer is None:  # the main job's default: its own tracks are the objects
            conceptualizer = Conceptualizer(ConceptConfig.tracks(), tracks_from=self.tracker)
        self.concept = conceptualizer
        self.trust = trust if trust is not None else TrustScorer()
        self.class_iou = class_iou
        # objects from tracks: the conceptualizer classes this tracker's tracks (not its own)
        self._give_tracks = (
            getattr(getattr(self.concept, "config", None), "objects", "") == "tracks"
        )

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """The tracker's background, and the conceptualizer's own tracker's and the trust
        scorer's support segmenter's when they have one, start from ``images``
        (:func:`granvid.run.prime`)."""
        return prime(self.tracker, images, self.concept, self.trust)

    def __call__(self, frame: Frame) -> AnalysisFrame:
        return self.update(frame)

    def update(self, frame: Frame) -> AnalysisFrame:
        t0 = time.perf_counter()
        tracks: list[Track] = self.tracker.update(frame)
        t1 = time.perf_counter()
        fc = self.concept.update(frame, tracks) if self._give_tracks else self.concept.update(frame)
        t2 = time.perf_counter()
        visible = {t.id: t.box for t in tracks if t.state.value != "occluded"}
        rows = self.trust.update(frame.image, visible)
        t3 = time.perf_counter()
        by_id = {r["id"]: r for r in rows}
        if tracks and fc.objects:
            iou = iou_matrix(
                np.array([t.box.as_array() for t in tracks]),
                np.array([o.box.as_array() for o in fc.objects]),
            )
            for i, t in enumerate(tracks):
                j = int(np.argmax(iou[i]))
                if iou[i, j] >= self.class_iou:
                    t.motion_class = fc.objects[j].motion_class
                    t.motion_entropy = fc.objects[j].motion_entropy
        for t in tracks:
            if t.id in by_id:
                r = by_id[t.id]
                t.diagnostics.update(k=r["k"], f=r["f"], b=r["b"], trust_flag=r["flagged"])
                t.score = r["k"]
        return AnalysisFrame(
            frame.index,
            frame.timestamp,
            tracks,
            list(fc.events),
            {"track": t1 - t0, "concept": t2 - t1, "trust": t3 - t2},
            concept=fc,
            trust=rows,
        )


def analyze(
    source: Any, *, height: int | None = None, analyzer: Analyzer | None = None
) -> Iterator[AnalysisFrame]:
    """Iterate the main job over a source (anything :func:`granvid.io.open_source` opens)."""
    from granvid.io import open_source

    a = analyzer or Analyzer()
    with open_source(source, height=height) as src:
        for f in src:
            yield a.update(f)
