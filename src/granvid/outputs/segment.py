"""Segmentation outputs: PNG masks, the per-frame table, CDnet measures, the overlay picture."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from granvid.errors import ParameterError
from granvid.io.writers import MaskWriter
from granvid.run import Step

__all__ = ["MaskFiles", "CDnetMeasures", "SEGMENT_FIELDS", "segment_row", "overlay"]


class MaskFiles:
    """``folder/bin%06d.png`` per frame (1-based, CDnet's naming), foreground 255."""

    def __init__(self, folder: str | Path) -> None:
        self.writer = MaskWriter(folder, prefix="bin")

    def write(self, step: Step) -> None:
        self.writer.write(step.frame.index + 1, step.result)

    def close(self) -> dict[str, Any]:
        return {"files": {"masks": str(self.writer.folder)}}


class CDnetMeasures:
    """F, Re, Pr, PWC against a CDnet-style ground truth (``groundtruth/``, ``temporalROI.txt``)
    over its temporal ROI; the masks must have the ground truth's size (``size``: the
    processing size, checked before any frame). Writes ``cdnet.json`` (``method`` and every
    measure)."""

    def __init__(self, root: str | Path, size: tuple[int, int], out: str | Path, method: str):
        from granvid.io.groundtruth import CDnetGroundTruth
        from granvid.metrics import CDnetAccumulator

        self.gt = CDnetGroundTruth(root)
        gh, gw = self.gt.labels(self.gt.frames[0]).shape
        if size != (gw, gh):
            raise ParameterError(
                f"ground truth is {gw}x{gh} but frames are {size[0]}x{size[1]}; drop --height"
            )
        self.acc = CDnetAccumulator(self.gt.roi)
        self.out, self.method = Path(out), method

    def write(self, step: Step) -> None:
        i = step.frame.index + 1
        a, b = self.gt.temporal_roi
        if a <= i <= b and i in self.gt.frames:
            self.acc.update(step.result, self.gt.labels(i))

    def close(self) -> dict[str, Any]:
        if not self.acc.per_frame:
            return {}
        res = self.acc.summary()
        path = self.out / "cdnet.json"
        path.write_text(json.dumps({"method": self.method, **res}, indent=2) + "\n")
        return {
            "files": {"cdnet": str(path)},
            **{k: round(float(res[k]), 6) for k in ("F", "Re", "Pr", "PWC")},
        }


def segment_row(segmenter: Any):  # noqa: ANN201 - a Table row function
    """The ``frames.csv`` row of ``granvid segment``: the segmenter's threshold (when it has
    one), the β and Davies–Bouldin quality indices (book §2.4; NaN when the mask is all one
    class), the foreground pixels and the milliseconds."""
    from granvid.segment.quality import beta_index, davies_bouldin
    from granvid.types import to_gray

    def row(step: Step) -> dict[str, Any]:
        m = step.result
        g = to_gray(step.frame.image)
        fg = int(np.count_nonzero(m))
        both = 0 < fg < m.size
        return {
            "frame": step.frame.index,
            "threshold": getattr(segmenter, "threshold", None),
            "beta": beta_index(g, m) if both else float("nan"),
            "db": davies_bouldin(g, m) if both else float("nan"),
            "foreground": fg,
            "ms": 1000 * step.seconds,
        }

    return row


SEGMENT_FIELDS = ("frame", "threshold", "beta", "db", "foreground", "ms")


def overlay(label: str):  # noqa: ANN201 - an AnnotatedVideo draw function
    """The mask in red over the frame, with ``label`` and the frame number."""

    def draw(step: Step) -> np.ndarray:
        m = step.result
        vis = step.frame.image.copy()
        vis[m] = (0.45 * vis[m] + 0.55 * np.array([255, 40, 40])).astype(np.uint8)
        cv2.putText(vis, f"{label} frame {step.frame.index}", (4, 12), cv2.FONT_HERSHEY_SIMPLEX,
                    0.4, (255, 255, 255), 1, cv2.LINE_AA)  # fmt: skip
        return vis

    return draw
