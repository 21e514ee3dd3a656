"""Measures of prediction files against ground-truth files (``granvid evaluate``): MOT
tracks, OTB rectangles, CDnet masks. Each returns every measure under its usual name and the
headline keys of ``summary.json``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["evaluate_mot", "evaluate_otb", "evaluate_masks"]


def evaluate_mot(
    gt_path: str | Path, pred_path: str | Path, *, length: int | None = None, mot17: bool = False
) -> tuple[dict[str, Any], dict[str, Any]]:
    """CLEAR MOT and identity (py-motmetrics' rules, IoU 0.5) and HOTA (TrackEval's) of a
    MOTChallenge prediction file against a ground-truth file; ``mot17``: TrackEval's MOT17
    preprocessing (distractor classes, the consider flag), else ground-truth rows with
    consider = 0 are dropped. ``length``: the sequence's frames (default: the last frame in
    either file). Returns every measure and the summary.json headline."""
    import numpy as np

    from granvid.io.groundtruth import read_mot
    from granvid.metrics.hota import HOTAAccumulator, mot_preprocess
    from granvid.metrics.mot import MOTAccumulator

    gt = read_mot(gt_path)
    pred = read_mot(pred_path)
    n = length or int(max(gt.frame.max(initial=0), pred.frame.max(initial=0)))
    if mot17:
        frames = mot_preprocess(gt, pred, n)
    else:
        g = gt.select(gt.conf != 0)
        frames = []
        for t in range(1, n + 1):
            gi, gb = g.at(t)
            pi, pb = pred.at(t)
            frames.append((gi, gb, pi, pb))
    acc, hacc = MOTAccumulator(), HOTAAccumulator()
    for gi, gb, pi, pb in frames:
        acc.update(gi, gb, pi, pb)
        hacc.update(gi, gb, pi, pb)
    m = acc.summary()
    h = hacc.summary()
    out = {k: (float(v) if isinstance(v, float | np.floating) else int(v)) for k, v in m.items()}
    for k in ("HOTA", "DetA", "AssA", "DetRe", "DetPr", "AssRe", "AssPr", "LocA"):
        out[k] = float(h[f"{k}_AUC"])
    headline = {
        "MOTA": out["MOTA"],
        "IDF1": out["IDF1"],
        "IDSW": out["IDSW"],
        "HOTA": out["HOTA"],
        "frames": n,
        "tracks": len(set(pred.id.tolist())),
    }
    return out, headline


def evaluate_otb(gt_path: str | Path, pred_path: str | Path):  # noqa: ANN201
    """OTB one-pass evaluation of one-object rectangle files of the same frames."""
    from granvid.errors import ParameterError
    from granvid.io.groundtruth import read_otb
    from granvid.metrics.tracking import otb_ope

    gt, pred = read_otb(gt_path), read_otb(pred_path)
    if len(pred) != len(gt):
        raise ParameterError(
            f"{pred_path} has {len(pred)} boxes, {gt_path} has {len(gt)}; "
            "OTB compares the same frames"
        )
    s = otb_ope(pred, gt).summary()
    return s, {k: s[k] for k in ("mean_iou", "success_auc", "precision_20")} | {"frames": len(gt)}


def evaluate_masks(gt_root: str | Path, pred_dir: str | Path):  # noqa: ANN201
    """CDnet measures of a folder of predicted masks (``bin%06d.png``, 1-based, as ``granvid
    segment`` writes) against a CDnet ground-truth folder, over its temporal ROI."""
    import cv2

    from granvid.errors import SourceError
    from granvid.io.groundtruth import CDnetGroundTruth
    from granvid.io.sources import read_image
    from granvid.metrics import CDnetAccumulator

    gt = CDnetGroundTruth(gt_root)
    pred_dir = Path(pred_dir)
    if not pred_dir.is_dir():
        raise SourceError(f"{pred_dir}: not a folder of predicted masks")
    acc = CDnetAccumulator(gt.roi)
    missing = []
    for f in gt.evaluable_frames():
        p = pred_dir / f"bin{f:06d}.png"
        if not p.is_file():
            missing.append(f)
            continue
        m = read_image(p, cv2.IMREAD_GRAYSCALE)
        if m is None:
            raise SourceError(f"{p}: cannot read mask")
        acc.update(m > 127, gt.labels(f))
    if not acc.per_frame:
        raise SourceError(f"{pred_dir}: no bin%06d.png mask for any evaluated frame")
    s = acc.summary()
    s["frames_missing"] = len(missing)
    return s, {k: float(s[k]) for k in ("F", "Re", "Pr", "PWC")} | {"frames": len(acc.per_frame)}
