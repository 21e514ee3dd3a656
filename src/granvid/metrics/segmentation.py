"""Foreground-segmentation measures with CDnet's rules (Goyette et al. 2012) and pixel P/R/F.

CDnet label semantics: 255 motion (positive), 0 static and 50 hard shadow (negative), 85 outside
the region of interest and 170 unknown motion (not evaluated). Only frames inside the temporal
ROI are evaluated, and only pixels inside ``ROI.bmp`` when it is given. Confusion counts are summed
over all evaluated frames of a video, then the measures are computed from the totals (as the
CDnet comparator does):

``Re = TP/(TP+FN)``, ``Sp = TN/(TN+FP)``, ``FPR = FP/(FP+TN)``, ``FNR = FN/(TP+FN)``,
``PWC = 100·(FN+FP)/(TP+FN+FP+TN)``, ``Pr = TP/(TP+FP)``, ``F = 2·Pr·Re/(Pr+Re)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granvid.errors import ParameterError
from granvid.io.groundtruth import CDNET_MOTION, CDNET_OUTSIDE_ROI, CDNET_UNKNOWN

__all__ = ["ConfusionCounts", "CDnetAccumulator", "pixel_prf", "cdnet_counts"]


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 else float("nan")


@dataclass
class ConfusionCounts:
    """Pixel confusion counts and the CDnet measures computed from them."""

    tp: int = 0
    fp: int = 0
    fn: int = 0
    tn: int = 0

    def __iadd__(self, other: ConfusionCounts) -> ConfusionCounts:
        self.tp += other.tp
        self.fp += other.fp
        self.fn += other.fn
        self.tn += other.tn
        return self

    @property
    def recall(self) -> float:
        return _ratio(self.tp, self.tp + self.fn)

    @property
    def precision(self) -> float:
        return _ratio(self.tp, self.tp + self.fp)

    @property
    def specificity(self) -> float:
        return _ratio(self.tn, self.tn + self.fp)

    @property
    def fpr(self) -> float:
        return _ratio(self.fp, self.fp + self.tn)

    @property
    def fnr(self) -> float:
        return _ratio(self.fn, self.tp + self.fn)

    @property
    def pwc(self) -> float:
        return 100.0 * _ratio(self.fn + self.fp, self.tp + self.fn + self.fp + self.tn)

    @property
    def f_measure(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r > 0 else float("nan")

    def as_dict(self) -> dict[str, float]:
        """Measures under their CDnet names (``Re, Sp, FPR, FNR, PWC, F, Pr``) and the counts."""
        return {
            "Re": self.recall,
            "Sp": self.specificity,
            "FPR": self.fpr,
            "FNR": self.fnr,
            "PWC": self.pwc,
            "F": self.f_measure,
            "Pr": self.precision,
            "TP": self.tp,
            "FP": self.fp,
            "FN": self.fn,
            "TN": self.tn,
        }


def cdnet_counts(
    pred: np.ndarray, labels: np.ndarray, roi: np.ndarray | None = None
) -> ConfusionCounts:
    """Confusion counts of one predicted mask against one CDnet label image."""
    pred = np.asarray(pred, bool)
    if pred.shape != labels.shape:
        raise ParameterError(f"prediction {pred.shape} and ground truth {labels.shape} differ")
    valid = (labels != CDNET_OUTSIDE_ROI) & (labels != CDNET_UNKNOWN)
    if roi is not None:
        valid &= roi
    pos = labels == CDNET_MOTION
    tp = int(np.count_nonzero(pred & pos & valid))
    fn = int(np.count_nonzero(~pred & pos & valid))
    neg = valid & ~pos
    fp = int(np.count_nonzero(pred & neg))
    tn = int(np.count_nonzero(neg)) - fp
    return ConfusionCounts(tp, fp, fn, tn)


class CDnetAccumulator:
    """Accumulate CDnet confusion counts frame by frame (py-motmetrics' accumulator habit).

    >>> acc = CDnetAccumulator(roi=None)
    >>> acc.update(np.array([[1, 0]], bool), np.array([[255, 0]], np.uint8))  # the frame's
    ConfusionCounts(tp=1, fp=0, fn=0, tn=1)
    >>> acc.summary()["F"]
    1.0
    """

    def __init__(self, roi: np.ndarray | None = None) -> None:
        self.roi = roi
        self.total = ConfusionCounts()
        self.per_frame: list[ConfusionCounts] = []

    def update(self, pred: np.ndarray, labels: np.ndarray) -> ConfusionCounts:
        c = cdnet_counts(pred, labels, self.roi)
        self.total += c
        self.per_frame.append(c)
        return c

    def summary(self) -> dict[str, float]:
        return self.total.as_dict()


def pixel_prf(pred: np.ndarray, truth: np.ndarray) -> tuple[float, float, float]:
    """Pixel precision, recall and F-score of a reconstructed object mask (book Table 2.1)."""
    pred = np.asarray(pred, bool)
    truth = np.asarray(truth, bool)
    if pred.shape != truth.shape:
        raise ParameterError(f"prediction {pred.shape} and truth {truth.shape} differ")
    c = ConfusionCounts(
        int(np.count_nonzero(pred & truth)),
        int(np.count_nonzero(pred & ~truth)),
        int(np.count_nonzero(~pred & truth)),
        0,
    )
    return c.precision, c.recall, c.f_measure
