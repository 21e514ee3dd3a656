"""The book's self-correction (Fig. 5.3, Pal & Chakraborty 2013): a frame the b-index flags as
mis-tracked is tracked again.

The book says only that a flagged frame "gets corrected automatically" and shows its b falling
(0.3625 → 0.208). **[decision]** :class:`SelfCorrecting` wraps a single-object tracker with
``init(frame, box)`` / ``update(frame)`` and a replaceable ``config`` dataclass: before each
update it keeps a copy of the tracker; when the b-index (Eq. 5.5, unequal bins) between the
previous frame's tracked pixels (the target model) and the new box's pixels exceeds ``b_max``,
it restores the copy and re-runs the step once per alternative configuration, keeping the
result of lowest b — the original when no alternative beats it. The configuration goes back to
the base one after the frame.

``index="s"`` (not the book's; issue "Evidence" item 4) flags and chooses by the support index
instead (:func:`granvid.metrics.trust.support_index`: the share of the box on the granular
segmenter's foreground, which the wrapper then runs on every frame): a frame is re-tracked when
``s < s_min`` and the alternative of highest ``s`` is kept. ``docs/results/ch5.md`` measures
both on the three real dev sequences.

For RE-SpTmp the alternatives are the readings its config keeps switchable: the literal refit
to all object pixels, the whole-frame threshold, no trimming and a wider colour deviation
(:data:`RESPTMP_ALTERNATIVES`).
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from granvid.errors import ParameterError, check_choice
from granvid.metrics.trust import b_index, region_pixels, support_index
from granvid.types import Box, Frame, Track, as_image

__all__ = ["SelfCorrecting", "RESPTMP_ALTERNATIVES"]

RESPTMP_ALTERNATIVES: tuple[Mapping[str, Any], ...] = (
    {"refit": "upper"},
    {"spatial_scope": "global"},
    {"trim": 0.0},
    {"dev_margin": 10.0},
)


class SelfCorrecting:
    """Re-track the frames the b-index flags (book Fig. 5.3); see the module docstring.

    ``track.diagnostics`` gains ``b`` (the kept result's b-index), ``b_first`` (before any
    correction) and ``corrected`` (an alternative was kept); with ``index="s"`` also ``s`` and
    ``s_first``. :attr:`corrections` counts the
    frames re-tracked and :attr:`improved` those where an alternative was kept.
    """

    def __init__(
        self,
        tracker: Any,
        *,
        b_max: float = 0.5,
        alternatives: Sequence[Mapping[str, Any]] = RESPTMP_ALTERNATIVES,
        n_bins: int = 16,
        index: str = "b",
        s_min: float = 0.1,
    ) -> None:
        check_choice("index", index, ("b", "s"))
        if not 0 <= s_min <= 1:
            raise ParameterError(f"s_min must be in [0, 1], got {s_min}")
        if not hasattr(tracker, "config") or not dataclasses.is_dataclass(tracker.config):
            raise ParameterError("self-correction needs a tracker with a dataclass .config")
        if not 0 <= b_max <= 1:
            raise ParameterError(f"b_max must be in [0, 1], got {b_max}")
        for alt in alternatives:  # unknown fields fail here, not mid-run
            try:
                dataclasses.replace(tracker.config, **alt)
            except TypeError as e:
                raise ParameterError(f"bad self-correction alternative {dict(alt)}: {e}") from None
        self.tracker = tracker
        self.b_max = b_max
        self.alternatives = tuple(alternatives)
        self.n_bins = n_bins
        self.index, self.s_min = index, s_min
        self._seg: Any = None
        self._fg: np.ndarray | None = None
        if index == "s":
            from granvid.segment.granular import GranularSegmenter

            self._seg = GranularSegmenter()
        self.corrections = 0
        self.improved = 0
        self._model: np.ndarray | None = None

    def prime(self, images: Sequence[np.ndarray]) -> bool:
        """The wrapped tracker's background (when it has one) and, with ``index="s"``, the
        support segmenter's start from ``images``, the first frames of a file
        (:func:`granvid.run.prime`)."""
        from granvid.run import prime

        return prime(self.tracker, images, self._seg)

    def init(self, frame: Frame | np.ndarray, box: Box | tuple[float, ...]) -> Track:
        t = self.tracker.init(frame, box)
        self._model = region_pixels(as_image(frame), t.box)
        if self._seg is not None:
            self._seg.apply(as_image(frame))
        return t

    def _badness(self, img: np.ndarray, t: Track) -> float:
        """What the wrapper flags and minimises: b, or 1 − s."""
        if self.index == "b":
            return self._b(img, t)
        assert self._fg is not None
        return 1.0 - support_index(self._fg, t.box)

    def _b(self, img: np.ndarray, t: Track) -> float:
        roi = region_pixels(img, t.box)
        if self._model is None or self._model.shape[0] == 0 or roi.shape[0] == 0:
            return 1.0
        return b_index(self._model, roi, n_bins=self.n_bins)

    def update(self, frame: Frame | np.ndarray) -> Track:
        img = as_image(frame)
        if self._seg is not None:
            self._fg = self._seg.apply(img) > 0
        base = self.tracker.config
        limit = self.b_max if self.index == "b" else 1.0 - self.s_min
        can_correct = limit < 1 and bool(self.alternatives)  # badness ≤ 1: else never flagged
        saved = copy.deepcopy(self.tracker) if can_correct else None
        best = self.tracker.update(frame)
        first = best_bad = self._badness(img, best)
        corrected = False
        if can_correct and first > limit:
            self.corrections += 1
            best_tracker = self.tracker
            for alt in self.alternatives:
                trial = copy.deepcopy(saved)
                trial.config = dataclasses.replace(base, **alt)
                t = trial.update(frame)
                bad = self._badness(img, t)
                if bad < best_bad:
                    best, best_bad, best_tracker, corrected = t, bad, trial, True
            self.tracker = best_tracker
            self.tracker.config = base
            self.improved += int(corrected)
        if self.index == "b":
            best.diagnostics.update(b=best_bad, b_first=first, corrected=corrected)
        else:
            best.diagnostics.update(s=1.0 - best_bad, s_first=1.0 - first, corrected=corrected,
                                    b=self._b(img, best))  # fmt: skip
        self._model = region_pixels(img, best.box)
        return best
