"""OpenCV's pretrained HOG people detector as evidence beside the recognizer (**[decision]**,
beyond SPEC §6; ``GrNet(people=True)``, the shipped network; ``granvid train --no-people`` for
the book's image-only one).

The recognizer learns persons from TUD-Campus's lit, upright walkers and from the synthetic
scenes' figures; held back, OTB Crossing's small backlit walker on a road with cars was called
a vehicle in most of his crops (``docs/results/ch6.md``). OpenCV ships a detector trained on
thousands of pedestrians (Dalal & Triggs 2005: histograms of oriented gradients and a linear
SVM, ``cv2.HOGDescriptor_getDefaultPeopleDetector``): its score sees a person's outline, which
neither the road nor the lighting changes much.

* :func:`people_score` — the detector's SVM score of a box: the box is the person's part of
  the detector's 64 × 128 window (the central 48 × 96 of it, as in its training windows), its
  height the larger of the box's and twice its width (a box cut at the knees or wider than a
  person still gets a whole window), the window filled past the frame's edge by replicating
  the edge, resized to 64 × 128.
* :class:`PeopleEvidence` — the score's distribution per class, a normal law fitted on the
  training crops, and its use: **the network's class probabilities times the score's
  likelihood under each class, normalized** — Bayes' rule for the score taken as independent
  evidence given the class (no weight is tuned). Measured on the held-back crops
  (``docs/results/ch6.md``).
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from granvid.errors import FormatError, ParameterError

__all__ = ["people_score", "people_scores", "PeopleEvidence"]

_DETECTOR: tuple | None = None


def _detector() -> tuple:
    global _DETECTOR
    if _DETECTOR is None:
        svm = np.asarray(cv2.HOGDescriptor_getDefaultPeopleDetector(), np.float32).ravel()
        _DETECTOR = (cv2.HOGDescriptor(), svm[:-1], float(svm[-1]))
    return _DETECTOR


def people_score(img: np.ndarray, box: Sequence[float]) -> float:
    """The HOG people detector's SVM score of the ``x y w h`` box of the RGB ``img`` (module
    docstring): > 0 where the detector would report a person, about −4 on cars and roads."""
    hog, w_, b_ = _detector()
    H, W = img.shape[:2]
    x, y, w, h = (float(v) for v in box)
    if not (w > 0 and h > 0):
        raise ParameterError(f"box {tuple(box)} has no area")
    if x >= W or y >= H or x + w <= 0 or y + h <= 0:
        raise ParameterError(f"box {tuple(box)} has no pixels in a {W}×{H} frame")
    cx, cy = x + w / 2, y + h / 2
    wh = max(h, 2.0 * w) * 128.0 / 96.0  # the window's height; its width is half of it
    x0, y0 = int(round(cx - wh / 4)), int(round(cy - wh / 2))
    x1, y1 = max(int(round(cx + wh / 4)), x0 + 2), max(int(round(cy + wh / 2)), y0 + 2)
    pad = max(0, -x0, -y0, x1 - W, y1 - H)
    src = np.ascontiguousarray(img)
    if pad:
        src = cv2.copyMakeBorder(src, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
    win = src[y0 + pad : y1 + pad, x0 + pad : x1 + pad]  # at least 2 × 2 pixels
    win = cv2.resize(win, (64, 128), interpolation=cv2.INTER_LINEAR if win.shape[0] < 128
                     else cv2.INTER_AREA)  # fmt: skip
    f = hog.compute(cv2.cvtColor(win, cv2.COLOR_RGB2BGR)).ravel()  # the detector's BGR order
    return float(f @ w_ + b_)


def people_scores(img: np.ndarray, boxes: Sequence[Sequence[float]]) -> np.ndarray:
    """:func:`people_score` of each box (``N`` float32)."""
    return np.array([people_score(img, b) for b in boxes], np.float32).reshape(-1)


class PeopleEvidence:
    """The people score's normal law per class (``mean``, ``sd``: one per class, fitted by
    :meth:`fit`) and the Bayes combination with a classifier's probabilities (:meth:`fuse`)."""

    def __init__(self, mean: Sequence[float] | None = None, sd: Sequence[float] | None = None):
        if (mean is None) != (sd is None):
            raise ParameterError("give both mean and sd, or neither")
        self.mean = None if mean is None else np.asarray(mean, np.float64)
        self.sd = None if sd is None else np.asarray(sd, np.float64)
        if self.sd is not None and (self.sd.shape != self.mean.shape or not (self.sd > 0).all()):
            raise FormatError(f"people evidence: need one sd > 0 per class, got {self.sd}")

    @property
    def fitted(self) -> bool:
        return self.mean is not None

    def fit(self, scores: np.ndarray, labels: np.ndarray, n_classes: int) -> PeopleEvidence:
        """Fit each class's law on the training crops' ``scores`` (NaN: not scored, left out);
        a class with fewer than two scored crops gets the pooled law of all of them."""
        s, y = np.asarray(scores, np.float64), np.asarray(labels)
        ok = np.isfinite(s)
        if ok.sum() < 2:
            raise ParameterError("people evidence: fewer than two scored crops to fit on")
        pooled = (float(s[ok].mean()), max(float(s[ok].std()), 1e-3))
        mean, sd = np.empty(n_classes), np.empty(n_classes)
        for k in range(n_classes):
            v = s[ok & (y == k)]
            mean[k], sd[k] = (float(v.mean()), max(float(v.std()), 1e-3)) if v.size >= 2 else pooled
        self.mean, self.sd = mean, sd
        return self

    def log_likelihood(self, scores: np.ndarray) -> np.ndarray:
        """``N × classes``: log of each class's normal density at each score (up to a constant)."""
        if not self.fitted:
            raise ParameterError("people evidence not fitted")
        z = (np.asarray(scores, np.float64)[:, None] - self.mean) / self.sd
        return -0.5 * z * z - np.log(self.sd)

    def fuse(self, p: np.ndarray, scores: np.ndarray) -> np.ndarray:
        """The class probabilities ``p`` (``N × classes``) times each score's likelihood under
        each class, normalized per row; a NaN score leaves its row as it is."""
        p = np.asarray(p, np.float64)
        s = np.asarray(scores, np.float64).reshape(-1)
        if len(s) != len(p):
            raise ParameterError(f"{len(s)} people scores for {len(p)} crops")
        ok = np.isfinite(s)
        out = p.copy()
        if ok.any():
            q = np.log(np.maximum(p[ok], 1e-12)) + self.log_likelihood(s[ok])
            q = np.exp(q - q.max(axis=1, keepdims=True))
            out[ok] = q / q.sum(axis=1, keepdims=True)
        return out.astype(np.float32)

    def as_dict(self) -> dict:
        return {"mean": self.mean.tolist(), "sd": self.sd.tolist()}
