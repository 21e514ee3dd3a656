"""HOTA (Luiten et al., IJCV 2021) with TrackEval's MOTChallenge preprocessing.

For each localisation threshold ``α ∈ {0.05, 0.10, …, 0.95}``:

* every gt/prediction id pair gets a global alignment score — the sum over frames of their
  IoU normalised by the frame's other overlaps, divided by ``|gt id frames| + |pred id frames| −
  that sum`` — and each frame is matched by the Hungarian method on ``alignment × IoU``; pairs
  with ``IoU ≥ α`` are true positives (TP), the rest FN / FP;
* ``DetA = TP / (TP + FN + FP)``; ``AssA`` = mean over TPs of the pair's association Jaccard
  ``TPA / (TPA + FNA + FPA)`` (``AssRe``, ``AssPr`` likewise with one side); ``LocA`` = mean IoU
  of the TPs; ``HOTA = sqrt(DetA · AssA)``, ``RHOTA = sqrt(DetRe · AssA)``.

Fields ending in ``_AUC`` are the means over the 19 thresholds; ``HOTA(0)``/``LocA(0)`` are the
values at the smallest one. :func:`mot_preprocess` applies TrackEval's MOT17 rules: predictions
matched (IoU ≥ 0.5, Hungarian) to a gt box of a distractor class (person on vehicle 2, static
person 7, distractor 8, reflection 12) are removed, then only pedestrian gt (class 1) with the
consider flag set is kept.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from granvid.types import iou_matrix

__all__ = ["ALPHAS", "HOTAAccumulator", "mot_preprocess", "hota_from_tables"]

ALPHAS = np.arange(0.05, 0.99, 0.05)
_EPS = np.finfo(float).eps
DISTRACTOR_CLASSES = (2, 7, 8, 12)


class HOTAAccumulator:
    """Feed frames (``update``), then ``summary()``; ids are any integers."""

    def __init__(self) -> None:
        self._frames: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._gid: dict[int, int] = {}
        self._hid: dict[int, int] = {}

    def update(self, gt_ids, gt_boxes, pred_ids, pred_boxes) -> None:
        g = np.array([self._gid.setdefault(int(i), len(self._gid)) for i in gt_ids], np.int64)
        h = np.array([self._hid.setdefault(int(i), len(self._hid)) for i in pred_ids], np.int64)
        gb = np.asarray(gt_boxes, float).reshape(-1, 4)
        hb = np.asarray(pred_boxes, float).reshape(-1, 4)
        sim = iou_matrix(gb, hb) if g.size and h.size else np.zeros((g.size, h.size))
        self._frames.append((g, h, sim))

    def summary(self) -> dict[str, object]:
        na = ALPHAS.size
        ng, nh = len(self._gid), len(self._hid)
        tp, fn, fp = np.zeros(na), np.zeros(na), np.zeros(na)
        loc = np.zeros(na)
        n_gt = sum(f[0].size for f in self._frames)
        n_pr = sum(f[1].size for f in self._frames)
        if n_pr == 0 or n_gt == 0:
            fn[:] = n_gt
            fp[:] = n_pr
            return _final(tp, fn, fp, np.zeros(na), np.zeros(na), np.zeros(na), np.ones(na))
        pot = np.zeros((ng, nh))
        gcount = np.zeros((ng, 1))
        hcount = np.zeros((1, nh))
        for g, h, sim in self._frames:
            denom = sim.sum(0)[None, :] + sim.sum(1)[:, None] - sim
            norm = np.divide(sim, denom, out=np.zeros_like(sim), where=denom > _EPS)
            pot[g[:, None], h[None, :]] += norm
            gcount[g] += 1
            hcount[0, h] += 1
        align = pot / (gcount + hcount - pot)
        matched = np.zeros((na, ng, nh))
        for g, h, sim in self._frames:
            if g.size == 0 or h.size == 0:
                fp += h.size
                fn += g.size
                continue
            rows, cols = linear_sum_assignment(-(align[g[:, None], h[None, :]] * sim))
            s = sim[rows, cols]
            ok = s[None, :] >= ALPHAS[:, None] - _EPS  # α × matches
            k = ok.sum(1)
            tp += k
            fn += g.size - k
            fp += h.size - k
            loc += np.where(ok, s[None, :], 0.0).sum(1)
            a_i, m_i = np.nonzero(ok)
            np.add.at(matched, (a_i, g[rows[m_i]], h[cols[m_i]]), 1)
        ass_a, ass_re, ass_pr = np.zeros(na), np.zeros(na), np.zeros(na)
        for a in range(na):
            m = matched[a]
            den = np.maximum(1, tp[a])
            ass_a[a] = np.sum(m * m / np.maximum(1, gcount + hcount - m)) / den
            ass_re[a] = np.sum(m * m / np.maximum(1, gcount)) / den
            ass_pr[a] = np.sum(m * m / np.maximum(1, hcount)) / den
        loca = np.maximum(1e-10, loc) / np.maximum(1e-10, tp)
        return _final(tp, fn, fp, ass_a, ass_re, ass_pr, loca)


def _final(tp, fn, fp, ass_a, ass_re, ass_pr, loca) -> dict[str, object]:
    det_re = tp / np.maximum(1, tp + fn)
    det_pr = tp / np.maximum(1, tp + fp)
    det_a = tp / np.maximum(1, tp + fn + fp)
    hota = np.sqrt(det_a * ass_a)
    arrays = {
        "HOTA": hota,
        "DetA": det_a,
        "AssA": ass_a,
        "DetRe": det_re,
        "DetPr": det_pr,
        "AssRe": ass_re,
        "AssPr": ass_pr,
        "LocA": loca,
        "RHOTA": np.sqrt(det_re * ass_a),
        "HOTA_TP": tp,
        "HOTA_FN": fn,
        "HOTA_FP": fp,
    }
    out: dict[str, object] = {k: v for k, v in arrays.items()}
    for k, v in arrays.items():
        out[f"{k}_AUC"] = float(np.mean(v))
    out["HOTA(0)"] = float(hota[0])
    out["LocA(0)"] = float(loca[0])
    out["HOTALocA(0)"] = float(hota[0] * loca[0])
    return out


def mot_preprocess(gt, pred, n_frames: int):
    """Frames ``(gt_ids, gt_boxes, pred_ids, pred_boxes)`` after TrackEval's MOT17 rules
    (module docstring). ``gt``/``pred`` are :class:`~granvid.io.groundtruth.MOTTable` s."""
    frames = []
    gsplit = _by_frame(gt.frame, n_frames)
    psplit = _by_frame(pred.frame, n_frames)
    for t in range(1, n_frames + 1):
        gsel, psel = gsplit[t], psplit[t]
        gi, gb, gc, gz = gt.id[gsel], gt.boxes[gsel], gt.cls[gsel], gt.conf[gsel]
        pi, pb = pred.id[psel], pred.boxes[psel]
        if gi.size and pi.size:
            sim = iou_matrix(gb, pb)
            score = np.where(sim < 0.5 - _EPS, 0.0, sim)
            r, c = linear_sum_assignment(-score)
            ok = score[r, c] > _EPS
            drop = c[ok][np.isin(gc[r[ok]], DISTRACTOR_CLASSES)]
            keep = np.ones(pi.size, bool)
            keep[drop] = False
            pi, pb = pi[keep], pb[keep]
        gkeep = (gz != 0) & (gc == 1)
        frames.append((gi[gkeep], gb[gkeep], pi, pb))
    return frames


def _by_frame(frame: np.ndarray, n_frames: int) -> list[np.ndarray]:
    """Row indices of each frame ``0..n_frames`` (one sort instead of a scan per frame)."""
    order = np.argsort(frame, kind="stable")
    bounds = np.searchsorted(frame[order], np.arange(n_frames + 2))
    return [order[bounds[t] : bounds[t + 1]] for t in range(n_frames + 1)]


def hota_from_tables(gt, pred, n_frames: int) -> dict[str, object]:
    """HOTA of a MOTChallenge prediction against MOT17-style ground truth."""
    acc = HOTAAccumulator()
    for gi, gb, pi, pb in mot_preprocess(gt, pred, n_frames):
        acc.update(gi, gb, pi, pb)
    return acc.summary()
