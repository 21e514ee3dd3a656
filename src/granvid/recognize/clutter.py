"""Recognition where it pays (issue: ch. 6, item 5): tracks and events whose regions the
recognizer classes as clutter or background are dropped.

* :class:`TrackLabels` — the label of each object id: class probabilities of its crops
  (:func:`~granvid.recognize.data.crop`, 32 × 32) by the recognizer
  (:class:`~granvid.recognize.network.GrNet`), taken on the id's first frame and every
  ``every`` frames after, averaged over its life; its label is their argmax, its score the
  mean probability of that label. GrDLODT (:mod:`granvid.track.grdl`) labels its tracks so.
* :class:`ClutterFilter` — wraps any tracker (``update(frame) -> list[Track]``): drops the
  tracks labelled one of ``drop`` (default clutter and background) with a mean probability
  of at least ``min_score`` (default 0.75, "likely" in SPEC §6.3's terms) and writes ``label`` and
  ``label_score`` into the others' diagnostics. A tracker with labels of its own (GrDLODT) is
  not recognized twice.
* :class:`ConceptClutterFilter` — wraps a :class:`~granvid.concept.Conceptualizer`: drops the
  objects labelled so and their events (``new``, ``sudden-change``, ``end``).

An id is kept until its first crop is recognized (a one-frame object has no label yet).
Nothing here imports PyTorch: the model is given (:func:`default_model` loads the shipped
weights, which needs the ``dl`` extra).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from granvid.types import Box, Frame, Track, as_image

__all__ = [
    "NOT_OBJECTS",
    "MIN_SCORE",
    "TrackLabels",
    "ClutterFilter",
    "ConceptClutterFilter",
    "default_model",
]

#: the recognizer's classes that are not objects
NOT_OBJECTS = ("background", "clutter")
#: an id is dropped when its label is one of ``drop`` with at least this mean probability:
#: "likely" in the certainty terms of SPEC §6.3 (a doubtful label keeps the object)
MIN_SCORE = 0.75


def default_model(weights: str | None = None) -> Any:
    """The recognizer of ``weights`` (a ``granvid train`` file), or of the shipped weights."""
    from granvid.recognize import require_torch

    require_torch()
    from granvid.recognize import network

    return network.shipped_model() if weights is None else network.load_weights(weights)


class TrackLabels:
    """Each id's label (module docstring)."""

    def __init__(self, model: Any, every: int = 5) -> None:
        from granvid.recognize.data import CLASSES

        self.model, self.every, self.classes = model, int(every), CLASSES
        self._sum: dict[int, np.ndarray] = {}
        self._n: dict[int, int] = {}
        self._last: dict[int, int] = {}

    def update(self, img: np.ndarray, objects: Iterable[tuple[int, Box]], index: int) -> None:
        """Recognize the ``(id, box)`` objects that are due at frame ``index``."""
        from granvid.recognize.data import aspect, crop
        from granvid.recognize.people import people_score

        H, W = img.shape[:2]
        weighs = getattr(self.model, "people", None) is not None  # the HOG people evidence
        due, crops, shapes, people = [], [], [], []
        for tid, box in objects:
            if tid in self._last and index - self._last[tid] < self.every:
                continue
            b = box.clip(W, H)
            if b.w < 2 or b.h < 2:
                continue
            due.append(tid)
            crops.append(crop(img, b.as_array()))
            shapes.append(aspect(b.as_array()))
            if weighs:
                people.append(people_score(img, b.as_array()))
        if not due:
            return
        extra = (np.asarray(people, np.float32),) if weighs else ()
        p = self.model.probabilities(np.stack(crops), np.asarray(shapes, np.float32), *extra)
        for tid, pk in zip(due, p):
            self._sum[tid] = self._sum.get(tid, 0.0) + pk
            self._n[tid] = self._n.get(tid, 0) + 1
            self._last[tid] = index

    def label(self, tid: int) -> tuple[str, float] | None:
        """The id's label and mean probability of it; ``None`` before its first crop."""
        if tid not in self._sum:
            return None
        mean = self._sum[tid] / self._n[tid]
        k = int(np.argmax(mean))
        return self.classes[k], float(mean[k])

    def forget(self, tid: int) -> None:
        for d in (self._sum, self._n, self._last):
            d.pop(tid, None)


class _Dropping:
    """What the two filters share: label ``(id, box)`` objects, keep those not in ``drop``."""

    def __init__(
        self, inner: Any, model: Any, drop: tuple[str, ...], every: int, min_score: float
    ) -> None:
        from granvid.errors import ParameterError
        from granvid.recognize.data import CLASSES

        bad = set(drop) - set(CLASSES)
        if bad:
            raise ParameterError(f"cannot drop {sorted(bad)}: the classes are {list(CLASSES)}")
        if not 0 <= min_score <= 1:
            raise ParameterError(f"min_score must be in [0, 1], got {min_score}")
        self.inner, self.drop, self.min_score = inner, tuple(drop), float(min_score)
        own = getattr(inner, "labels", None)
        self._own = isinstance(own, TrackLabels)  # GrDLODT labels its own tracks
        self.labels = own if self._own else TrackLabels(model or default_model(), every)
        #: ids dropped now, and ever
        self.dropped: set[int] = set()
        self.ever_dropped: set[int] = set()
        self._n = 0

    def __getattr__(self, name: str) -> Any:  # config, detections, … of the wrapped object
        return getattr(self.__dict__["inner"], name)

    def _keep(self, frame: Frame | np.ndarray, objs: list[Track]) -> list[Track]:
        index = frame.index if isinstance(frame, Frame) else self._n
        self._n += 1
        if not self._own:
            self.labels.update(as_image(frame), [(t.id, t.box) for t in objs], index)
        out = []
        for t in objs:
            lab = self.labels.label(t.id)
            if lab is not None:
                if lab[0] in self.drop and lab[1] >= self.min_score:
                    self.dropped.add(t.id)
                    self.ever_dropped.add(t.id)
                    continue
                self.dropped.discard(t.id)
                t.diagnostics.update(label=lab[0], label_score=round(lab[1], 4))
            out.append(t)
        return out


class ClutterFilter(_Dropping):
    """A tracker whose clutter tracks are dropped (module docstring)."""

    def __init__(
        self, tracker: Any, model: Any = None, *, drop: tuple[str, ...] = NOT_OBJECTS,
        every: int = 5, min_score: float = MIN_SCORE,
    ) -> None:  # fmt: skip
        super().__init__(tracker, model, drop, every, min_score)

    def update(self, frame: Frame | np.ndarray) -> list[Track]:
        return self._keep(frame, self.inner.update(frame))


class ConceptClutterFilter(_Dropping):
    """A conceptualizer whose clutter objects and their events are dropped (module
    docstring)."""

    def __init__(
        self, conceptualizer: Any, model: Any = None, *, drop: tuple[str, ...] = NOT_OBJECTS,
        every: int = 5, min_score: float = MIN_SCORE,
    ) -> None:  # fmt: skip
        super().__init__(conceptualizer, model, drop, every, min_score)
        self.config = getattr(conceptualizer, "config", None)  # ConceptConfig, if it has one

    def update(self, frame: Frame | np.ndarray, tracks: Any = None) -> Any:
        fc = self.inner.update(frame) if tracks is None else self.inner.update(frame, tracks)
        fc.objects = self._keep(frame, fc.objects)
        fc.events = self._events(fc.events)
        return fc

    def _events(self, events: list[Any]) -> list[Any]:
        return [e for e in events if e.object_id not in self.dropped]

    def close(self, *args: Any, **kw: Any) -> list[Any]:
        return self._events(self.inner.close(*args, **kw))
